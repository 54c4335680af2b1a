"""Recording and result files (design §5): the contract that tools and tests share.

A recording ``.npz`` holds ``keypoints`` (T, J, 3) m, ``layout``, ``timestamps`` (T,) s, ``hand``, and
optionally ``wrist`` (T, 4, 4), ``frame`` (``world`` default, or ``wrist``), ``confidence`` (T, J),
``truth_theta`` (T,) rad and ``truth_active`` (T,) bool.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dextwist.errors import DexTwistError, RecordingError
from dextwist.human.frame import FRAMES, HANDS, HandFrame
from dextwist.human.layouts import Layout, get_layout
from dextwist.human.units import UnitWarning, median_palm_length, palm_length_problem
from dextwist.validation import as_array, as_choice, check_confidence


@dataclass
class Recording:
    """A whole recording in memory; iterating yields :class:`HandFrame` objects in time order.

    Raises :class:`~dextwist.errors.RecordingError` naming the field for wrong types, shapes,
    timestamps that do not increase. Keypoints that are no hand in metres (median palm length outside
    :data:`~dextwist.human.units.PALM_LENGTH_RANGE_M`) give a :class:`~dextwist.human.units.UnitWarning`
    naming the likely unit, or with ``strict_units=True`` (what the file readers use) a
    :class:`~dextwist.errors.RecordingError`.
    """

    keypoints: np.ndarray
    layout: Layout
    timestamps: np.ndarray
    hand: str = "right"
    wrist: np.ndarray | None = None
    frame: str = "world"
    confidence: np.ndarray | None = None
    truth: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = ""
    strict_units: bool = field(default=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        where = self._where()
        try:
            self.layout = get_layout(self.layout)
        except DexTwistError as e:
            raise RecordingError(f"{where}: {e}") from None
        n = self.layout.n
        kp = as_array(
            self.keypoints,
            "keypoints",
            (None, n, 3),
            error=RecordingError,
            where=where,
            shape_hint=f"(T, {n}, 3) for layout {self.layout.name!r}",
        )
        if kp.shape[0] == 0:
            raise RecordingError(f"{where}: keypoints: no frames")
        if not np.isfinite(kp).any():
            raise RecordingError(f"{where}: every keypoint is NaN or infinite (no frame was tracked)")
        self.keypoints = kp
        T = kp.shape[0]
        ts = as_array(self.timestamps, "timestamps", (T,), error=RecordingError, where=where)
        if not np.all(np.isfinite(ts)) or np.any(np.diff(ts) <= 0):
            k = int(np.flatnonzero(~np.isfinite(ts) | np.r_[False, np.diff(ts) <= 0])[0])
            raise RecordingError(
                f"{where}: timestamps must be finite and strictly increasing, "
                f"got {float(ts[k])!r} at frame {k}" + (f" after {float(ts[k - 1])!r}" if k > 0 else "")
            )
        self.timestamps = ts
        as_choice(self.hand, "hand", HANDS, error=RecordingError, where=where)
        as_choice(self.frame, "frame", FRAMES, error=RecordingError, where=where)
        if self.wrist is not None:
            self.wrist = as_array(self.wrist, "wrist", (T, 4, 4), error=RecordingError, where=where)
        if self.confidence is not None:
            c = as_array(self.confidence, "confidence", (T, n), error=RecordingError, where=where)
            self.confidence = check_confidence(c, error=RecordingError, where=where)
        for k, v in self.truth.items():
            if np.shape(v)[:1] != (T,):
                raise RecordingError(f"{where}: {k} must have {T} rows, got {np.shape(v)}")
        problem = palm_length_problem(median_palm_length(kp, self.layout))
        if problem and self.strict_units:
            raise RecordingError(f"{where}: keypoints: {problem}")
        if problem:
            warnings.warn(f"{where}: keypoints: {problem}", UnitWarning, stacklevel=3)

    def _where(self) -> str:
        return f"recording {self.source}" if self.source else "recording"

    def __len__(self) -> int:
        return int(self.keypoints.shape[0])

    def __getitem__(self, t: int) -> HandFrame:
        return HandFrame(
            keypoints=self.keypoints[t],
            layout=self.layout,
            timestamp=float(self.timestamps[t]),
            hand=self.hand,
            T_wrist_to_world=None if self.wrist is None else self.wrist[t],
            frame=self.frame,
            confidence=None if self.confidence is None else self.confidence[t],
        )

    def __iter__(self) -> Iterator[HandFrame]:
        for t in range(len(self)):
            yield self[t]

    @property
    def rate(self) -> float:
        """Median frame rate (Hz)."""
        return 1.0 / float(np.median(np.diff(self.timestamps))) if len(self) > 1 else 30.0

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The arrays of the file contract."""
        out: dict[str, np.ndarray] = {
            "keypoints": self.keypoints,
            "layout": np.array(self.layout.name),
            "timestamps": self.timestamps,
            "hand": np.array(self.hand),
            "frame": np.array(self.frame),
        }
        if self.wrist is not None:
            out["wrist"] = self.wrist
        if self.confidence is not None:
            out["confidence"] = self.confidence
        out.update(self.truth)
        return out


def _str(v: np.ndarray) -> str:
    """The string a 0-d (or 1-element) array holds ("" for an empty one; bytes are decoded)."""
    a = np.asarray(v).reshape(-1)
    if a.size == 0:
        return ""
    x = a[0]
    return x.decode("utf-8", "replace") if isinstance(x, bytes) else str(x)


def recording_from_arrays(data: Mapping[str, np.ndarray], source: str = "") -> Recording:
    """Build a :class:`Recording` from the arrays of the file contract (a loaded npz or a dict)."""
    where = f"recording {source}" if source else "recording"
    for key in ("keypoints", "layout", "timestamps"):
        if key not in data:
            raise RecordingError(f"{where}: missing required array {key!r} (has {sorted(data)})")
    kp = data["keypoints"]
    if np.ndim(kp) >= 1 and np.shape(kp)[0] == 0:
        raise RecordingError(f"{where}: has 0 frames (keypoints of shape {np.shape(kp)})")
    truth = {k: np.asarray(data[k]) for k in data if k.startswith("truth_")}
    return Recording(
        keypoints=np.asarray(data["keypoints"]),
        layout=_str(data["layout"]),
        timestamps=np.asarray(data["timestamps"]),
        hand=_str(data["hand"]) if "hand" in data else "right",
        wrist=np.asarray(data["wrist"]) if "wrist" in data else None,
        frame=_str(data["frame"]) if "frame" in data else "world",
        confidence=np.asarray(data["confidence"]) if "confidence" in data else None,
        truth=truth,
        source=source,
        strict_units=True,
    )


def read_npz(path: str | os.PathLike, what: str = "file") -> dict[str, np.ndarray]:
    """All arrays of an ``.npz`` file; raises :class:`RecordingError` naming the file (``what`` is
    how the message calls it: recording, result, ...) for a missing, foreign, truncated or corrupt
    file."""
    p = Path(path)
    if not p.is_file():
        raise RecordingError(f"{what} {p} does not exist")
    try:
        with p.open("rb") as fh:
            head = fh.read(6)
    except OSError as e:
        raise RecordingError(f"{what} {p} cannot be read: {e}") from None
    if not head.startswith((_ZIP_MAGIC, _ZIP_EMPTY)):
        kind = "a single .npy array" if head.startswith(b"\x93NUMPY") else f"it starts with {head!r}"
        if not head:
            kind = "it is empty"
        raise RecordingError(f"{what} {p} is not an .npz archive (a zip of .npy arrays): {kind}")
    try:
        with np.load(p, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except ValueError as e:
        if "pickle" in str(e):  # an object array: not a file of the contract
            raise RecordingError(
                f"{what} {p} holds an object (pickled) array; a {what} holds numbers and strings only"
            ) from None
        raise RecordingError(f"{what} {p} is not a readable .npz file: {e}") from None
    except Exception as e:  # whatever the damaged bytes make numpy or zipfile raise
        # (BadZipFile, zlib.error, EOFError, OSError, a SyntaxError from a flipped .npy header, ...)
        raise RecordingError(
            f"{what} {p} is not a readable .npz file: truncated or corrupt ({type(e).__name__}: {e})"
        ) from None


def load_recording(path: str | os.PathLike) -> Recording:
    """Load a recording ``.npz`` (design §5); raises :class:`RecordingError` naming the problem."""
    return recording_from_arrays(read_npz(path, "recording"), source=str(Path(path)))


def save_npz_atomic(
    path: str | os.PathLike, arrays: Mapping[str, np.ndarray], *, compress: bool = True
) -> Path:
    """Write ``arrays`` to ``path`` (.npz, zip-deflated unless ``compress=False``) through a temporary
    file and a rename: never half-written."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp.npz", dir=p.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it 0600: give it the mode a plain open() would
    try:
        (np.savez_compressed if compress else np.savez)(tmp, **arrays)
        os.replace(tmp, p)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return p


def _umask() -> int:
    """This process's umask (read from /proc on Linux; else set and restored)."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def save_recording(path: str | os.PathLike, rec: Recording) -> Path:
    """Write a recording ``.npz`` (atomically)."""
    return save_npz_atomic(path, rec.to_arrays())


_ZIP_MAGIC, _ZIP_EMPTY = b"PK\x03\x04", b"PK\x05\x06"

RESULT_KEYS = (
    "q",
    "joint_names",
    "active",
    "theta_task",
    "theta_robot",
    "axis_dev",
    "solve_time",
    "arm_cmd",
    "robot",
    "solver",
    "mode",
)


def load_result(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Load a result ``.npz`` and check the keys of the contract."""
    data = read_npz(path, "result")
    missing = [k for k in RESULT_KEYS if k not in data]
    if missing:
        raise RecordingError(f"result {Path(path)} lacks {missing}")
    return data
