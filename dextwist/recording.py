"""Recording and result files (design §5): the contract that tools and tests share.

A recording ``.npz`` holds ``keypoints`` (T, J, 3) m, ``layout``, ``timestamps`` (T,) s, ``hand``, and
optionally ``wrist`` (T, 4, 4), ``frame`` (``world`` default, or ``wrist``), ``confidence`` (T, J),
``truth_theta`` (T,) rad and ``truth_active`` (T,) bool.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dextwist.errors import DexTwistError, RecordingError
from dextwist.human.frame import FRAMES, HANDS, HandFrame
from dextwist.human.layouts import Layout, get_layout


@dataclass
class Recording:
    """A whole recording in memory; iterating yields :class:`HandFrame` objects in time order."""

    keypoints: np.ndarray
    layout: Layout
    timestamps: np.ndarray
    hand: str = "right"
    wrist: np.ndarray | None = None
    frame: str = "world"
    confidence: np.ndarray | None = None
    truth: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = ""

    def __post_init__(self) -> None:
        try:
            self.layout = get_layout(self.layout)
        except DexTwistError as e:
            raise RecordingError(f"{self._where()}: {e}") from None
        kp = np.asarray(self.keypoints, dtype=float)
        if kp.ndim != 3 or kp.shape[1:] != (self.layout.n, 3):
            raise RecordingError(
                f"{self._where()}: keypoints must have shape (T, {self.layout.n}, 3) for layout "
                f"{self.layout.name!r}, got {kp.shape}"
            )
        self.keypoints = kp
        T = kp.shape[0]
        ts = np.asarray(self.timestamps, dtype=float)
        if ts.shape != (T,):
            raise RecordingError(f"{self._where()}: timestamps must have shape ({T},), got {ts.shape}")
        if not np.all(np.isfinite(ts)) or np.any(np.diff(ts) <= 0):
            raise RecordingError(f"{self._where()}: timestamps must be finite and strictly increasing")
        self.timestamps = ts
        if self.hand not in HANDS:
            raise RecordingError(f"{self._where()}: hand must be one of {HANDS}, got {self.hand!r}")
        if self.frame not in FRAMES:
            raise RecordingError(f"{self._where()}: frame must be one of {FRAMES}, got {self.frame!r}")
        if self.wrist is not None:
            w = np.asarray(self.wrist, dtype=float)
            if w.shape != (T, 4, 4):
                raise RecordingError(f"{self._where()}: wrist must have shape ({T}, 4, 4), got {w.shape}")
            self.wrist = w
        if self.confidence is not None:
            c = np.asarray(self.confidence, dtype=float)
            if c.shape != (T, self.layout.n):
                raise RecordingError(
                    f"{self._where()}: confidence must have shape ({T}, {self.layout.n}), got {c.shape}"
                )
            self.confidence = c
        for k, v in self.truth.items():
            if np.shape(v)[:1] != (T,):
                raise RecordingError(f"{self._where()}: {k} must have {T} rows, got {np.shape(v)}")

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
    return str(np.asarray(v).item() if np.ndim(v) == 0 else np.asarray(v).reshape(-1)[0])


def recording_from_arrays(data: Mapping[str, np.ndarray], source: str = "") -> Recording:
    """Build a :class:`Recording` from the arrays of the file contract (a loaded npz or a dict)."""
    where = f"recording {source}" if source else "recording"
    for key in ("keypoints", "layout", "timestamps"):
        if key not in data:
            raise RecordingError(f"{where}: missing required array {key!r} (has {sorted(data)})")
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
    )


def read_npz(path: str | os.PathLike, what: str = "file") -> dict[str, np.ndarray]:
    """All arrays of an ``.npz`` file; raises :class:`RecordingError` naming the file (``what`` is
    how the message calls it: recording, result, ...)."""
    p = Path(path)
    if not p.is_file():
        raise RecordingError(f"{what} {p} does not exist")
    try:
        with np.load(p, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError) as e:
        raise RecordingError(f"{what} {p} is not a readable .npz file: {e}") from None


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
    try:
        (np.savez_compressed if compress else np.savez)(tmp, **arrays)
        os.replace(tmp, p)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return p


def save_recording(path: str | os.PathLike, rec: Recording) -> Path:
    """Write a recording ``.npz`` (atomically)."""
    return save_npz_atomic(path, rec.to_arrays())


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
