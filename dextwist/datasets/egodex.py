"""EgoDex HDF5 files (Apple's egocentric dexterous-manipulation dataset, recorded on a Vision Pro).

One file holds one episode at 30 Hz:

- ``transforms/<side><Joint>``: (T, 4, 4) pose of every tracked joint in the ARKit world frame (y up),
  ``<side>`` = ``left`` or ``right`` and ``<Joint>`` an ARKit joint name: ``Hand`` (the wrist),
  ``ThumbKnuckle``, ``ThumbIntermediateBase``, ``ThumbIntermediateTip``, ``ThumbTip``, and for the
  fingers ``IndexFinger``, ``MiddleFinger``, ``RingFinger``, ``LittleFinger`` followed by
  ``Metacarpal``, ``Knuckle``, ``IntermediateBase``, ``IntermediateTip``, ``Tip``; optionally
  ``ForearmWrist`` and ``ForearmArm``. Other entries (camera, upper body) are ignored.
- ``confidences/<side><Joint>``: (T,) tracking confidence in [0, 1] (optional here).

The reader turns one hand into a :class:`~dextwist.recording.Recording` of layout ``avp25`` (``avp27``
when both forearm joints exist), keypoints in DexTwist's z-up world frame
(:data:`~dextwist.datasets.frames.R_ZUP_FROM_YUP`, translation parts of the transforms), the wrist pose
from ``<side>Hand``, the confidences, and timestamps from a root ``timestamps`` dataset when the file has
one, else at the file's ``fps`` attribute, else at 30 Hz.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from dextwist.datasets.frames import yup_to_zup
from dextwist.errors import RecordingError
from dextwist.human.layouts import get_layout
from dextwist.recording import Recording
from dextwist.validation import as_array, as_number

EGODEX_RATE = 30.0
_FINGER = {
    "thumb": "Thumb",
    "index": "IndexFinger",
    "middle": "MiddleFinger",
    "ring": "RingFinger",
    "little": "LittleFinger",
    "forearm": "Forearm",
}
HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"


def _h5py():
    try:
        import h5py
    except ImportError as e:  # pragma: no cover - h5py is in the datasets extra
        raise ImportError("reading EgoDex HDF5 files needs h5py: pip install 'dextwist[datasets]'") from e
    return h5py


def egodex_joint_name(avp_name: str, hand: str) -> str:
    """The EgoDex name of an avp25/avp27 keypoint: ``indexKnuckle`` → ``rightIndexFingerKnuckle``."""
    side = "right" if hand == "right" else "left"
    if avp_name == "wrist":
        return f"{side}Hand"
    for finger, arkit in _FINGER.items():
        if avp_name.startswith(finger):
            return f"{side}{arkit}{avp_name[len(finger) :]}"
    raise RecordingError(f"no EgoDex joint for keypoint {avp_name!r}")  # pragma: no cover


def egodex_joint_names(hand: str = "right", layout: str = "avp25") -> list[str]:
    """EgoDex joint names in the keypoint order of ``layout`` (``avp25`` or ``avp27``)."""
    return [egodex_joint_name(n, hand) for n in get_layout(layout).names]


def read_egodex(
    path: str | os.PathLike, hand: str = "right", *, layout: str = "auto", rate: float | None = None
) -> Recording:
    """Read one hand of an EgoDex HDF5 file as a z-up world-frame recording.

    Args:
        path: the ``.hdf5`` file.
        hand: ``right`` or ``left``.
        layout: ``auto`` (``avp27`` when the forearm joints exist, else ``avp25``), ``avp25`` or ``avp27``.
        rate: frame rate (Hz) used when the file has no ``timestamps`` (default: the file's ``fps``
            attribute, else 30 Hz).

    Raises:
        RecordingError: naming the file and the problem (not HDF5 or truncated, no such hand, missing
            joints, wrong shapes, no finite keypoint).
    """
    p = Path(path)
    where = f"EgoDex file {p}"
    if hand not in ("right", "left"):
        raise RecordingError(f"{where}: hand must be 'right' or 'left', got {hand!r}")
    if layout not in ("auto", "avp25", "avp27"):
        raise RecordingError(f"{where}: layout must be auto, avp25 or avp27, got {layout!r}")
    if not p.is_file():
        raise RecordingError(f"{where} does not exist")
    h5py = _h5py()
    try:
        f = h5py.File(p, "r")
    except OSError as e:
        raise RecordingError(
            f"{where} is not a readable HDF5 file (truncated or another format?): {e}"
        ) from None
    try:
        with f:
            return _read(f, p, where, hand, layout, rate)
    except OSError as e:  # a dataset whose bytes are cut off
        raise RecordingError(f"{where}: cannot read its data (truncated file?): {e}") from None


def _read(f, p: Path, where: str, hand: str, layout: str, rate: float | None) -> Recording:
    h5py = _h5py()
    tr = f.get("transforms")
    if not isinstance(tr, h5py.Group):
        raise RecordingError(f"{where}: no 'transforms' group (top-level entries: {sorted(f.keys())})")
    side = hand
    if f"{side}Hand" not in tr:
        present = [s for s in ("left", "right") if f"{s}Hand" in tr]
        raise RecordingError(
            f"{where}: no {hand} hand: transforms/{side}Hand is missing "
            f"(hands in the file: {present or 'none'})"
        )
    forearm = [egodex_joint_name(n, hand) for n in ("forearmWrist", "forearmArm")]
    has_forearm = all(n in tr for n in forearm)
    if layout == "auto":
        layout = "avp27" if has_forearm else "avp25"
    names = egodex_joint_names(hand, layout)
    missing = [n for n in names if n not in tr]
    if missing:
        raise RecordingError(
            f"{where}: missing transforms for the {hand} hand ({layout}): {', '.join(missing)}"
        )
    poses = []
    T = None
    for n in names:
        ds = tr[n]
        if not isinstance(ds, h5py.Dataset):
            raise RecordingError(f"{where}: transforms/{n} is not a dataset")
        a = as_array(
            ds[()], f"transforms/{n}", (None, 4, 4), error=RecordingError, where=where, shape_hint="(T, 4, 4)"
        )
        if T is None:
            T = a.shape[0]
        elif a.shape[0] != T:
            raise RecordingError(
                f"{where}: transforms/{n} has {a.shape[0]} frames, transforms/{names[0]} has {T}"
            )
        poses.append(a)
    assert T is not None
    if T == 0:
        raise RecordingError(f"{where}: the {hand} hand has no frames")
    P = yup_to_zup(np.stack(poses, axis=1))  # (T, J, 4, 4) in the z-up world
    keypoints = P[:, :, :3, 3].copy()
    if not np.isfinite(keypoints).any():
        raise RecordingError(f"{where}: every keypoint of the {hand} hand is NaN or infinite")
    wrist = P[:, 0].copy()

    confidence = None
    cg = f.get("confidences")
    if isinstance(cg, h5py.Group):
        confidence = np.ones((T, len(names)))
        for j, n in enumerate(names):
            if n not in cg:
                continue  # no confidence for this joint: trust the tracker
            ds = cg[n]
            if not isinstance(ds, h5py.Dataset):
                raise RecordingError(f"{where}: confidences/{n} is not a dataset")
            c = as_array(ds[()], f"confidences/{n}", (T,), error=RecordingError, where=where)
            confidence[:, j] = c

    timestamps = None
    for key in ("timestamps", "timestamp", "time"):
        ds = f.get(key)
        if isinstance(ds, h5py.Dataset):
            ts = as_array(np.reshape(ds[()], -1), key, (None,), error=RecordingError, where=where)
            if ts.shape != (T,):
                raise RecordingError(f"{where}: {key} must have shape ({T},), got {ts.shape}")
            if not np.all(np.isfinite(ts)) or np.any(np.diff(ts) <= 0):
                raise RecordingError(f"{where}: {key} must be finite and strictly increasing")
            timestamps = ts
            break
    if timestamps is None:
        fps = rate if rate is not None else f.attrs.get("fps", EGODEX_RATE)
        fps = as_number(
            fps, "rate" if rate is not None else "attribute fps", error=RecordingError, where=where
        )
        if not (np.isfinite(fps) and fps > 0):
            raise RecordingError(f"{where}: frame rate must be positive, got {fps}")
        timestamps = np.arange(T) / fps
    return Recording(
        keypoints=keypoints,
        layout=layout,
        timestamps=timestamps,
        hand=hand,
        wrist=wrist,
        frame="world",
        confidence=confidence,
        source=str(p),
        strict_units=True,
    )


def egodex_frame_count(path: str | os.PathLike, hand: str = "right") -> int | None:
    """Frames of ``hand`` in an EgoDex file without reading the data (None when it cannot tell)."""
    try:
        h5py = _h5py()
        with h5py.File(path, "r") as f:
            return int(f["transforms"][f"{hand}Hand"].shape[0])
    except Exception:
        return None
