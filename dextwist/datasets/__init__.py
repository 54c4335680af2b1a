"""Readers of recorded hand-tracking datasets, each returning a :class:`~dextwist.recording.Recording`.

- :func:`read_npz` — DexTwist's own recording ``.npz`` (design §5);
- :func:`read_egodex` — EgoDex HDF5 episodes (``transforms/<side><Joint>``, ARKit y-up world, 30 Hz);
- :func:`read_avp_jsonl` — avp-stream JSON lines (streamer samples or Tracking Streamer app recordings).

:func:`open_recording` picks the reader by the file's extension, or by its first bytes when the
extension says nothing, and fails with a :class:`~dextwist.errors.RecordingError` naming the file and
the problem.
"""

from __future__ import annotations

import os
from pathlib import Path

from dextwist.datasets.avp_jsonl import AVP_RATE, avp_jsonl_frame_count, read_avp_jsonl
from dextwist.datasets.egodex import (
    EGODEX_RATE,
    HDF5_MAGIC,
    egodex_frame_count,
    egodex_joint_name,
    egodex_joint_names,
    read_egodex,
)
from dextwist.datasets.frames import R_ZUP_FROM_YUP, T_ZUP_FROM_YUP, yup_to_zup
from dextwist.datasets.npz import NPZ_MAGIC, npz_frame_count, read_npz
from dextwist.errors import RecordingError
from dextwist.recording import Recording

#: format name → file extensions (lower case, with the dot)
FORMATS: dict[str, tuple[str, ...]] = {
    "npz": (".npz",),
    "egodex": (".hdf5", ".h5", ".he5"),
    "avp_jsonl": (".jsonl", ".ndjson", ".json"),
}
#: every extension a reader answers to (for globbing a folder)
RECORDING_EXTENSIONS: tuple[str, ...] = tuple(e for exts in FORMATS.values() for e in exts)


def detect_format(path: str | os.PathLike) -> str:
    """``npz``, ``egodex`` or ``avp_jsonl`` for ``path``, from its extension, else from its first bytes."""
    p = Path(path)
    ext = p.suffix.lower()
    for name, exts in FORMATS.items():
        if ext in exts:
            return name
    try:
        with p.open("rb") as fh:
            head = fh.read(8)
    except OSError as e:
        raise RecordingError(f"recording {p}: cannot open: {e}") from None
    if head.startswith(NPZ_MAGIC):
        return "npz"
    if head.startswith(HDF5_MAGIC):
        return "egodex"
    if head.lstrip()[:1] == b"{":
        return "avp_jsonl"
    raise RecordingError(
        f"recording {p}: cannot tell its format: the extension {ext or '(none)'!r} is not one of "
        f"{list(RECORDING_EXTENSIONS)} and the content is neither a zip (.npz), HDF5 nor JSON lines"
    )


def open_recording(
    path: str | os.PathLike, *, hand: str | None = None, rate: float | None = None, fmt: str | None = None
) -> Recording:
    """Read a recording of any supported format.

    Args:
        path: the file.
        hand: which hand to read from files holding both (EgoDex, avp-stream; default ``right``); for a
            recording ``.npz`` it must match the recording's hand when given.
        rate: frame rate (Hz) for files without timestamps (defaults: EgoDex 30 Hz, avp-stream 90 Hz).
        fmt: force a reader (``npz``, ``egodex``, ``avp_jsonl``) instead of detecting it.
    """
    p = Path(path)
    if not p.is_file():
        raise RecordingError(
            f"recording {p} does not exist" if not p.exists() else f"recording {p} is not a file"
        )
    fmt = fmt or detect_format(p)
    if fmt == "npz":
        return read_npz(p, hand)
    if fmt == "egodex":
        return read_egodex(p, hand or "right", rate=rate)
    if fmt == "avp_jsonl":
        return read_avp_jsonl(p, hand or "right", rate=rate)
    raise RecordingError(f"recording {p}: unknown format {fmt!r}; known: {sorted(FORMATS)}")


def frame_count(path: str | os.PathLike, hand: str | None = None) -> int | None:
    """Frames in a recording without loading it (for progress bars); None when it cannot tell cheaply."""
    try:
        fmt = detect_format(path)
    except RecordingError:
        return None
    if fmt == "npz":
        return npz_frame_count(path)
    if fmt == "egodex":
        return egodex_frame_count(path, hand or "right")
    return avp_jsonl_frame_count(path)


__all__ = [
    "AVP_RATE",
    "EGODEX_RATE",
    "FORMATS",
    "RECORDING_EXTENSIONS",
    "R_ZUP_FROM_YUP",
    "T_ZUP_FROM_YUP",
    "Recording",
    "detect_format",
    "egodex_joint_name",
    "egodex_joint_names",
    "frame_count",
    "open_recording",
    "read_avp_jsonl",
    "read_egodex",
    "read_npz",
    "yup_to_zup",
]
