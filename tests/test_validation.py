"""The validation layer at the API's edge (issue 19, part 1): frames, recordings, readers and role files
reject bad input with a typed error naming the field and the value; keypoints in another unit are
caught; the CLI prints one line and exits non-zero."""

from __future__ import annotations

import json
import shutil
import warnings
import zipfile

import numpy as np
import pytest
from dextwist.robots import robot_dir

from dextwist import synth
from dextwist.cli.main import main
from dextwist.datasets import open_recording
from dextwist.errors import InputError, LayoutError, RecordingError, RobotDescriptionError
from dextwist.human.frame import HandFrame
from dextwist.human.units import UnitWarning, likely_unit, palm_length_problem
from dextwist.recording import Recording, load_recording, save_recording
from dextwist.robot.description import load_description


@pytest.fixture(scope="module")
def rec():
    return synth.make_twist_recording(2, n_grips=1)


@pytest.fixture
def npz(tmp_path, rec):
    return save_recording(tmp_path / "r.npz", rec)


# ---- HandFrame -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "change,error,msg",
    [
        (dict(timestamp=None), InputError, "timestamp must be a number .* got None"),
        (dict(timestamp="0.5"), InputError, "timestamp must be a number .* got '0.5'"),
        (dict(timestamp=np.array([0.5, 0.6])), InputError, "timestamp must be a number"),
        (dict(timestamp=np.nan), InputError, "timestamp must be finite"),
        (dict(keypoints=[[0.0, 0.0, 0.0]] * 24 + [[0.0, 0.0]]), InputError, "keypoints .* ragged"),
        (
            dict(keypoints=np.full((25, 3), "x")),
            InputError,
            "keypoints must be an array of numbers, got strings",
        ),
        (dict(keypoints=np.zeros((21, 3))), LayoutError, r"keypoints must have shape \(25, 3\)"),
        (dict(confidence=["high"] * 25), InputError, "confidence must be an array of numbers, got strings"),
        (dict(confidence=np.ones(3)), LayoutError, r"confidence must have shape \(25,\)"),
        (dict(hand=np.array(["right", "left"])), InputError, "hand must be one of"),
        (dict(T_wrist_to_world="eye"), InputError, "T_wrist_to_world must be an array of numbers"),
        (dict(layout=None), LayoutError, "unknown keypoint layout None"),
    ],
)
def test_bad_frames_name_the_field(rec, change, error, msg):
    args = dict(keypoints=rec.keypoints[3], layout=rec.layout, timestamp=0.1)
    args.update(change)
    with pytest.raises(error, match=msg):
        HandFrame(**args)


def test_a_0d_array_timestamp_is_a_number(rec):
    assert HandFrame(rec.keypoints[3], rec.layout, np.array(0.25)).timestamp == 0.25


@pytest.mark.parametrize("scale,unit", [(1e3, "millimetres"), (1e6, "micrometres"), (100.0, "centimetres")])
def test_a_frame_in_another_unit_warns_naming_it(rec, scale, unit):
    with pytest.warns(UnitWarning, match=unit):
        HandFrame(rec.keypoints[3] * scale, rec.layout, 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        HandFrame(rec.keypoints[3], rec.layout, 0.1)  # metres: no warning


def test_likely_unit():
    assert palm_length_problem(0.09) is None and palm_length_problem(float("nan")) is None
    assert likely_unit(90.0) == "millimetres" and likely_unit(9e4) == "micrometres"
    assert likely_unit(1e30) is None and "not a hand in metres" in palm_length_problem(1e30)


# ---- Recording and the readers ----------------------------------------------------------------------
@pytest.mark.parametrize("scale,unit", [(1e3, "millimetres"), (1e6, "micrometres")])
def test_recording_files_in_another_unit_are_refused(tmp_path, rec, scale, unit):
    d = rec.to_arrays()
    d["keypoints"] = d["keypoints"] * scale
    p = tmp_path / "mm.npz"
    np.savez(p, **d)
    with pytest.raises(RecordingError, match=f"palm .* in {unit}"):
        load_recording(p)
    with pytest.warns(UnitWarning, match=unit):  # in memory: a loud warning
        Recording(d["keypoints"], rec.layout, rec.timestamps)


def test_truncated_and_bit_flipped_npz_are_recording_errors(tmp_path, npz):
    data = npz.read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(RecordingError, match=r"cut\.npz is not a readable \.npz"):
        load_recording(cut)
    # a flipped bit inside the deflated keypoints: a CRC or zlib error, never leaked
    with zipfile.ZipFile(npz) as z:
        info = z.getinfo("keypoints.npy")
    h = info.header_offset  # the local header's name and extra lengths (its extra is not the central one)
    start = (
        h
        + 30
        + int.from_bytes(data[h + 26 : h + 28], "little")
        + int.from_bytes(data[h + 28 : h + 30], "little")
    )
    for k in (start + 10, start + info.compress_size // 2, start + info.compress_size - 3):
        flipped = bytearray(data)
        flipped[k] ^= 0x10
        p = tmp_path / f"flip{k}.npz"
        p.write_bytes(bytes(flipped))
        with pytest.raises(RecordingError, match=r"not a readable \.npz file: truncated or corrupt"):
            load_recording(p)


def test_text_named_npz_says_it_is_not_an_archive(tmp_path):
    p = tmp_path / "notes.npz"
    p.write_text("these are my notes\n")
    with pytest.raises(RecordingError, match=r"is not an \.npz archive .* starts with b'these"):
        load_recording(p)
    q = tmp_path / "array.npz"
    np.save(q.with_suffix(".npy"), np.zeros(3))
    q.write_bytes(q.with_suffix(".npy").read_bytes())
    with pytest.raises(RecordingError, match=r"a single \.npy array"):
        load_recording(q)


def test_zero_frame_and_string_recordings(tmp_path, rec):
    d = rec.to_arrays()
    p = tmp_path / "empty.npz"
    np.savez(p, **{**d, "keypoints": d["keypoints"][:0], "timestamps": d["timestamps"][:0]})
    with pytest.raises(RecordingError, match="has 0 frames"):
        load_recording(p)
    np.savez(p, **{**d, "timestamps": d["timestamps"].astype(str)})
    with pytest.raises(RecordingError, match="timestamps must be an array of numbers, got strings"):
        load_recording(p)
    np.savez(p, **{**d, "hand": np.array([], dtype=str)})
    with pytest.raises(RecordingError, match="hand must be one of"):
        load_recording(p)


def test_egodex_string_timestamps(tmp_path, rec):
    h5py = pytest.importorskip("h5py")
    from test_datasets import write_egodex

    p = tmp_path / "ego.hdf5"
    ts = np.array([f"{t:.3f}s" for t in rec.timestamps], dtype="S")
    write_egodex(p, rec, extra=lambda f: f.create_dataset("timestamps", data=ts))
    assert h5py.is_hdf5(p)
    with pytest.raises(RecordingError, match="timestamps must be an array of numbers, got bytes"):
        open_recording(p)


def test_avp_jsonl_binary_and_bad_values(tmp_path):
    p = tmp_path / "bin.jsonl"
    p.write_bytes(b'{"a": 1}\n\xff\xfe\x00garbage\n')
    with pytest.raises(RecordingError, match="is not UTF-8 text"):
        open_recording(p)
    q = tmp_path / "str.jsonl"
    q.write_text(json.dumps({"right_wrist": "eye", "right_fingers": [[0]]}) + "\n")
    with pytest.raises(RecordingError, match="line 1"):
        open_recording(q)


# ---- role files ---------------------------------------------------------------------------------------
def _robot_copy(tmp_path, name="allegro_right"):
    d = tmp_path / name
    shutil.copytree(robot_dir(name), d)
    return d


def test_role_file_scaling_must_be_a_number(tmp_path):
    d = _robot_copy(tmp_path)
    t = d / "hand.toml"
    t.write_text(t.read_text().replace("scaling = 1.6", 'scaling = "big"'))
    with pytest.raises(RobotDescriptionError, match=r"vector\.scaling must be a number, got 'big'"):
        load_description(t)


def test_inverted_urdf_limits_are_refused(tmp_path):
    d = _robot_copy(tmp_path)
    u = d / "allegro_right.urdf"
    u.write_text(u.read_text().replace('lower="-0.47" upper="0.47"', 'lower="0.47" upper="-0.47"', 1))
    with pytest.raises(RobotDescriptionError, match=r"limits lower=0.47 > upper=-0.47"):
        load_description(d / "hand.toml")


# ---- the CLI -----------------------------------------------------------------------------------------
def test_cli_prints_one_line_and_exits_non_zero(tmp_path, capsys):
    p = tmp_path / "notes.npz"
    p.write_text("hello\n")
    assert main(["retarget", str(p), "-o", str(tmp_path / "out.npz")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err and "is not an .npz archive" in err
