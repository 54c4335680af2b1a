"""Vision Pro hand-tracking recordings as JSON lines (one JSON object per frame), from avp-stream.

Two flavours are read, told apart line by line:

1. **Streamer samples** — what ``avp_stream.VisionProStreamer.get_latest()`` / ``get_recording()`` return,
   dumped with the arrays as nested lists: ``head`` (1, 4, 4), ``right_wrist`` (1, 4, 4) (or (4, 4)) the
   wrist pose in the z-up world (the streamer has already applied its y-up → z-up ``YUP2ZUP``),
   ``right_fingers`` (25, 4, 4) joint poses *relative to the wrist* in the avp25 order, the same for
   ``left_*``, and optionally ``right_pinch_distance``, ``right_wrist_roll`` and ``timestamp`` (s).
2. **Tracking Streamer app recordings** (``tracking.jsonl``, what ``avp_stream.load_jsonl`` parses):
   ``rightHand`` / ``leftHand`` objects mapping ARKit joint names (``wrist``, ``thumbKnuckle``, …,
   ``littleTip``) to 16 floats in column-major order, the ``wrist`` entry in the ARKit y-up world and
   the others relative to the wrist, plus ``headMatrix`` and ``timestamp``. The wrist is turned z-up with
   :data:`~dextwist.datasets.frames.R_ZUP_FROM_YUP` (the same ``YUP2ZUP`` as avp-stream).

Keypoints are the translations of the finger poses mapped to the world with the wrist pose
(``frame = "world"``, layout ``avp25``); keypoint 0 is the wrist pose's origin (the stream's own wrist
entry of the finger array is the identity, or in the app's format the wrist's world pose, so it is not
used). A frame whose hand is missing (null, non-finite, or all joints collapsed onto one point, which
is how an untracked hand comes through) becomes a row of NaN keypoints: the pipeline holds its last
command there. Timestamps come from ``timestamp`` when every line has one, else frames are spaced at
``rate`` (default 90 Hz, the Vision Pro hand-tracking rate).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from dextwist.datasets.frames import T_ZUP_FROM_YUP
from dextwist.errors import InputError, RecordingError
from dextwist.human.layouts import get_layout
from dextwist.recording import Recording
from dextwist.validation import as_array, as_number

AVP_RATE = 90.0
_AVP25 = get_layout("avp25")


def _mat_colmajor(v: Any, what: str) -> np.ndarray:
    a = as_array(v, what, None, error=InputError).reshape(-1)
    if a.shape != (16,):
        raise ValueError(f"{what}: a joint matrix has 16 numbers, got {a.size}")
    return a.reshape(4, 4).T


def _pose(v: Any, what: str) -> np.ndarray:
    a = as_array(v, what, None, error=InputError)
    if a.shape == (1, 4, 4):
        a = a[0]
    if a.shape != (4, 4):
        raise ValueError(f"{what} must have shape (1, 4, 4) or (4, 4), got {a.shape}")
    return a


def _streamer_sample(obj: dict, hand: str) -> tuple[np.ndarray, np.ndarray] | None:
    w, fng = obj.get(f"{hand}_wrist"), obj.get(f"{hand}_fingers")
    if w is None or fng is None:
        return None
    wrist = _pose(w, f"{hand}_wrist")
    fingers = as_array(fng, f"{hand}_fingers", None, error=InputError)
    if fingers.ndim != 3 or fingers.shape[1:] != (4, 4) or fingers.shape[0] not in (25, 27):
        raise ValueError(f"{hand}_fingers must have shape (25, 4, 4), got {fingers.shape}")
    return wrist, fingers[:25]


def _app_sample(obj: dict, hand: str) -> tuple[np.ndarray, np.ndarray] | None:
    h = obj.get(f"{hand}Hand")
    if h is None:
        return None
    if not isinstance(h, dict):
        raise ValueError(f"{hand}Hand must be an object of joint matrices, got {type(h).__name__}")
    missing = [n for n in _AVP25.names if h.get(n) is None]
    if "wrist" in missing:
        return None
    if missing:
        raise ValueError(f"{hand}Hand lacks joints {', '.join(missing)}")
    wrist = T_ZUP_FROM_YUP @ _mat_colmajor(h["wrist"], f"{hand}Hand.wrist")
    fingers = np.stack([np.eye(4)] + [_mat_colmajor(h[n], f"{hand}Hand.{n}") for n in _AVP25.names[1:]])
    return wrist, fingers


def read_avp_jsonl(path: str | os.PathLike, hand: str = "right", *, rate: float | None = None) -> Recording:
    """Read one hand of an avp-stream JSON-lines recording (either flavour, see the module doc).

    Raises:
        RecordingError: naming the file, the line and the problem (invalid or truncated JSON, missing
            keys, wrong shapes, timestamps not increasing, no tracked frame at all).
    """
    p = Path(path)
    where = f"avp-stream recording {p}"
    if hand not in ("right", "left"):
        raise RecordingError(f"{where}: hand must be 'right' or 'left', got {hand!r}")
    if not p.is_file():
        raise RecordingError(f"{where} does not exist")
    wrists: list[np.ndarray] = []
    kps: list[np.ndarray] = []
    stamps: list[float | None] = []
    lines: list[int] = []
    try:
        fh = p.open("r", encoding="utf-8")
    except OSError as e:
        raise RecordingError(f"{where}: cannot open: {e}") from None
    with fh:
        try:
            _read_lines(fh, hand, where, wrists, kps, stamps, lines)
        except UnicodeDecodeError:
            raise RecordingError(f"{where}: is not UTF-8 text; is it a JSON-lines file?") from None
    return _recording(p, where, hand, rate, wrists, kps, stamps, lines)


def _read_lines(fh, hand: str, where: str, wrists: list, kps: list, stamps: list, lines: list) -> None:
    """Parse the lines of ``fh`` into the lists (one entry per non-empty line)."""
    nan_kp = np.full((25, 3), np.nan)
    nan_T = np.full((4, 4), np.nan)
    for n, line in enumerate(fh, start=1):
        line = line.strip()
        if not line:
            continue
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as e:
            raise RecordingError(
                f"{where}, line {n}: not valid JSON ({e.msg} at column {e.colno}); is the file truncated?"
            ) from None
        if not isinstance(obj, dict):
            raise RecordingError(
                f"{where}, line {n}: expected one JSON object per line, got {type(obj).__name__}"
            )
        try:
            if f"{hand}_wrist" in obj or f"{hand}_fingers" in obj:
                sample = _streamer_sample(obj, hand)
            elif f"{hand}Hand" in obj:
                sample = _app_sample(obj, hand)
            else:
                raise ValueError(
                    f"no {hand}_wrist/{hand}_fingers (streamer samples) nor {hand}Hand "
                    f"(app recording); keys: {sorted(obj)[:12]}"
                )
            ts = obj.get("timestamp")
            ts = None if ts is None else as_number(ts, "timestamp", error=InputError, finite=False)
        except (ValueError, TypeError) as e:
            raise RecordingError(f"{where}, line {n}: {e}") from None
        if sample is None:
            wrists.append(nan_T)
            kps.append(nan_kp)
        else:
            wrist, fingers = sample
            local = fingers[:, :3, 3].copy()
            local[0] = 0.0
            world = local @ wrist[:3, :3].T + wrist[:3, 3]
            if (
                not np.all(np.isfinite(world))
                or not np.all(np.isfinite(wrist))
                or np.ptp(local[1:], axis=0).max() < 1e-6
            ):
                wrists.append(nan_T)
                kps.append(nan_kp)
            else:
                wrists.append(wrist)
                kps.append(world)
        stamps.append(ts)
        lines.append(n)


def _recording(p: Path, where: str, hand: str, rate: float | None, wrists, kps, stamps, lines) -> Recording:
    """The recording of the parsed lines (timestamps from the lines, or spaced at ``rate``)."""
    if not kps:
        raise RecordingError(f"{where}: no frames (empty file)")
    keypoints = np.stack(kps)
    if not np.isfinite(keypoints).any():
        raise RecordingError(f"{where}: the {hand} hand is never tracked (every frame is missing or NaN)")
    have = [s is not None for s in stamps]
    if all(have):
        timestamps = np.asarray(stamps, dtype=float)
        bad = np.flatnonzero(~np.isfinite(timestamps))
        if bad.size:
            raise RecordingError(f"{where}, line {lines[bad[0]]}: timestamp is not finite")
        step = np.diff(timestamps)
        if np.any(step <= 0):
            k = int(np.flatnonzero(step <= 0)[0]) + 1
            raise RecordingError(
                f"{where}, line {lines[k]}: timestamp {timestamps[k]} does not increase "
                f"(previous {timestamps[k - 1]})"
            )
    elif any(have):
        k = have.index(False)
        raise RecordingError(f"{where}, line {lines[k]}: has no timestamp while other lines have one")
    else:
        fps = AVP_RATE if rate is None else float(rate)
        if not (np.isfinite(fps) and fps > 0):
            raise RecordingError(f"{where}: frame rate must be positive, got {fps}")
        timestamps = np.arange(len(kps)) / fps
    return Recording(
        keypoints=keypoints,
        layout="avp25",
        timestamps=timestamps,
        hand=hand,
        wrist=np.stack(wrists),
        frame="world",
        source=str(p),
        strict_units=True,
    )


def avp_jsonl_frame_count(path: str | os.PathLike) -> int | None:
    """Number of non-empty lines (frames) of a JSON-lines file, None when it cannot be read."""
    try:
        with open(path, "rb") as fh:
            return sum(1 for line in fh if line.strip())
    except OSError:
        return None
