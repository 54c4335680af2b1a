"""Configuration of a :class:`~dextwist.pipeline.retargeter.Retargeter`, read from TOML.

Every parameter has a default (documented in docs/config.md); a file needs only what it changes.
Unknown keys fail with their name and the valid keys of their section; every value is checked for
its type and range (:mod:`dextwist.pipeline.sections`). Change a config with :func:`replace`
(nested tables or dotted keys).
"""

from __future__ import annotations

import dataclasses
import functools
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dextwist._toml import load_toml
from dextwist.errors import ConfigError, UnknownSolverError
from dextwist.intent.config import IntentConfig
from dextwist.intent.filters import CommandConfig
from dextwist.objectives.twist import TwistWeights
from dextwist.pipeline.grip import FingersConfig, GripConfig, RatchetConfig
from dextwist.pipeline.grip_tasks import BoltConfig, KeyConfig
from dextwist.pipeline.pinch import PinchConfig
from dextwist.pipeline.sections import build, check_choice, check_range, replace

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"
MODES = ("vector", "dextwist")
REFINE_MODES = ("restart", "warm")

__all__ = [
    "ArmConfig",
    "RetargeterConfig",
    "SolverConfig",
    "TwistConfig",
    "VectorConfig",
    "bundled_configs",
    "config_from_dict",
    "default_robot",
    "load_config",
    "replace",
]


@dataclass(frozen=True)
class SolverConfig:
    """A backend by registered name, with its options (passed to the backend's constructor; checked
    against the options the backend takes when it is installed)."""

    name: str = "gn_qp"
    options: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"solver name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.options, dict):
            raise ConfigError(f"solver options must be a table, got {self.options!r}")
        from dextwist.solvers.registry import get_solver_class

        try:
            cls = get_solver_class(self.name)
        except UnknownSolverError:
            return  # (a backend registered later, or a typo reported when the retargeter is built)
        cls.check_options(self.options)


@dataclass(frozen=True)
class VectorConfig:
    """The vector-retargeting stage (§3.8). ``low_pass_alpha`` = 1 disables the low-pass filter."""

    huber_delta: float = 0.02
    beta: float = 4e-3
    low_pass_alpha: float = 1.0
    step_max: float = 0.6
    solver: SolverConfig = field(default_factory=lambda: SolverConfig("gn_qp", {"max_iter": 5, "tol": 1e-4}))
    pinch: PinchConfig = field(default_factory=PinchConfig)

    def __post_init__(self) -> None:
        check_range("vector", "huber_delta", self.huber_delta, 0.0, lo_open=True)
        check_range("vector", "beta", self.beta, 0.0)
        check_range("vector", "low_pass_alpha", self.low_pass_alpha, 0.0, 1.0, lo_open=True)
        check_range("vector", "step_max", self.step_max, 0.0, lo_open=True)


@dataclass(frozen=True)
class TwistConfig:
    """The residual refinement (§3.9): weights, residual bound (rad), per-iteration step bound (rad);
    the grip levers (``grip``) and each strategy's own settings (``fingers``, ``ratchet``, ``key``,
    ``bolt``)."""

    weights: TwistWeights = field(default_factory=TwistWeights)
    delta_max: float = 0.6
    step_max: float = 0.25
    refine: str = "warm"
    grip: GripConfig = field(default_factory=GripConfig)
    fingers: FingersConfig = field(default_factory=FingersConfig)
    ratchet: RatchetConfig = field(default_factory=RatchetConfig)
    key: KeyConfig = field(default_factory=KeyConfig)
    bolt: BoltConfig = field(default_factory=BoltConfig)

    def __post_init__(self) -> None:
        check_range("twist", "delta_max", self.delta_max, 0.0, lo_open=True)
        check_range("twist", "step_max", self.step_max, 0.0, lo_open=True)
        check_choice("twist", "refine", self.refine, REFINE_MODES)


@dataclass(frozen=True)
class ArmConfig:
    """Arm command (§3.10): T_cmd = T_headset_to_base · T_scale · T_palm_to_headset · T_palm_to_mount.
    Both transforms must be rigid; ``translation_scale`` > 0."""

    T_headset_to_base: np.ndarray = field(default_factory=lambda: np.eye(4))
    T_palm_to_mount: np.ndarray = field(default_factory=lambda: np.eye(4))
    translation_scale: float = 1.0

    def __post_init__(self) -> None:
        for k in ("T_headset_to_base", "T_palm_to_mount"):
            _check_rigid(f"arm.{k}", getattr(self, k))
        check_range("arm", "translation_scale", self.translation_scale, 0.0, lo_open=True)


def _check_rigid(key: str, T: Any) -> None:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise ConfigError(f"{key} must be a finite 4x4 matrix, got {T.tolist()}")
    R = T[:3, :3]
    rigid = np.allclose(R @ R.T, np.eye(3), atol=1e-6) and np.linalg.det(R) > 0
    if not rigid or not np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0]):
        raise ConfigError(f"{key} must be a rigid transform (rotation, translation, last row 0 0 0 1)")


@dataclass(frozen=True)
class RetargeterConfig:
    """Everything a Retargeter needs. ``robot`` is a bundled name or a role-file path (empty: the
    bundled ``default`` config's robot, :func:`default_robot`)."""

    robot: str = ""
    mode: str = "dextwist"
    solver: SolverConfig = field(default_factory=SolverConfig)
    vector: VectorConfig = field(default_factory=VectorConfig)
    twist: TwistConfig = field(default_factory=TwistConfig)
    intent: IntentConfig = field(default_factory=IntentConfig)
    arm: ArmConfig = field(default_factory=ArmConfig)
    command: CommandConfig = field(default_factory=CommandConfig)  # glitches, smoothing, velocity limits
    # a tracker's 0 means 'not seen' (the Vision Pro repeats the last position); any positive value is
    # a measurement (docs/intent.md: EgoDex tip confidences have medians 0.2-0.9 in normal tracking)
    min_confidence: float = 0.01
    mirror: bool = False  # mirror an input of the other hand (right ↔ left) instead of rejecting it
    source: str = ""

    def __post_init__(self) -> None:
        check_choice("", "mode", self.mode, MODES)
        check_range("", "min_confidence", self.min_confidence, 0.0, 1.0)

    def replace(self, changes: dict[str, Any] | None = None, /, **kw: Any) -> RetargeterConfig:
        """A copy with fields changed (nested tables or dotted keys): see :func:`replace`."""
        return replace(self, changes, **kw)


# ---- reading ------------------------------------------------------------------------------------
@functools.cache
def default_robot() -> str:
    """The robot of the bundled ``default`` config (a file that names none gets it)."""
    return str(load_toml(CONFIG_DIR / "default.toml")["robot"])


def config_from_dict(data: dict[str, Any], source: str = "") -> RetargeterConfig:
    """Build a config from a parsed TOML table (without ``robot``: :func:`default_robot`); errors name
    the bad key."""
    try:
        cfg = build(RetargeterConfig, data, "")
    except ConfigError as e:
        raise ConfigError(f"config {source}: {e}" if source else str(e)) from None
    return dataclasses.replace(cfg, source=source, robot=cfg.robot or default_robot())


def bundled_configs() -> list[str]:
    """Names of the configs shipped with DexTwist."""
    return sorted(p.stem for p in CONFIG_DIR.glob("*.toml"))


def load_config(name_or_path: str | os.PathLike) -> RetargeterConfig:
    """A bundled config by name (``allegro_right``) or a TOML file by path."""
    p = Path(name_or_path)
    if p.suffix != ".toml" and not p.exists():
        cand = CONFIG_DIR / f"{name_or_path}.toml"
        if not cand.is_file():
            raise ConfigError(
                f"unknown config {str(name_or_path)!r}: not a file, and bundled configs are "
                f"{bundled_configs()}"
            )
        p = cand
    return config_from_dict(load_toml(p), source=str(p))
