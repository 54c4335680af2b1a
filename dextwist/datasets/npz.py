"""DexTwist's own recording ``.npz`` (design §5), read by :func:`dextwist.recording.load_recording`."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np

from dextwist.errors import RecordingError
from dextwist.recording import Recording, load_recording

NPZ_MAGIC = b"PK\x03\x04"


def read_npz(path: str | os.PathLike, hand: str | None = None) -> Recording:
    """Load a recording ``.npz``; ``hand``, when given, must match the recording's own hand."""
    try:
        rec = load_recording(path)
    except (zipfile.BadZipFile, KeyError) as e:
        raise RecordingError(
            f"recording {path} is not a readable .npz file (truncated or another format?): {e}"
        ) from None
    if hand is not None and hand != rec.hand:
        raise RecordingError(f"recording {path} is of the {rec.hand} hand, but the {hand} hand was asked for")
    return rec


def npz_frame_count(path: str | os.PathLike) -> int | None:
    """Frames of a recording ``.npz`` from the header of its ``keypoints`` array (None if unknown)."""
    try:
        with zipfile.ZipFile(Path(path)) as z, z.open("keypoints.npy") as fh:
            major, _ = np.lib.format.read_magic(fh)
            read = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
            return int(read(fh)[0][0])
    except Exception:
        return None
