"""The exceptions DexTwist raises: one small tree, rooted at :class:`DexTwistError`."""

from __future__ import annotations


class DexTwistError(Exception):
    """Base of every error raised on purpose by DexTwist."""


class ConfigError(DexTwistError, ValueError):
    """A configuration file or value is wrong (unknown key, bad type, out of range)."""


class LayoutError(DexTwistError, ValueError):
    """An unknown keypoint layout, or keypoints whose shape does not match their layout."""


class InputError(DexTwistError, ValueError):
    """Human-hand input that cannot be used (NaN where a value is required, wrong shape or frame)."""


class HandednessError(InputError):
    """The input hand (right/left) is not the robot hand's, and mirroring was not asked for."""


class RecordingError(DexTwistError, ValueError):
    """A recording or result file that is missing, malformed or breaks the file contract."""


class RobotDescriptionError(DexTwistError, ValueError):
    """A robot description (URDF or role file) that names something that does not exist."""


class DegenerateTripodError(DexTwistError, ValueError):
    """Three fingertips too close together or collinear: the tripod normal is undefined."""


class SolverError(DexTwistError, RuntimeError):
    """A solver backend failed in a way that its caller must know about."""


class UnknownSolverError(DexTwistError, KeyError):
    """A solver name that no registered backend answers to."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable
        return str(self.args[0]) if self.args else "unknown solver"


class SourceError(DexTwistError, RuntimeError):
    """A live source (e.g. the Vision Pro stream) that cannot deliver frames."""


class SimError(DexTwistError, RuntimeError):
    """The physics simulator cannot do what was asked (e.g. open its GUI without a display)."""
