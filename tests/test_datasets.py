"""Dataset readers: EgoDex HDF5, avp-stream JSON lines, DexTwist .npz, and open_recording's dispatch.

Every file is written here from a generated recording (no third-party data): the writers below produce
each format as its documentation describes it, and the readers must give the recording back.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from dextwist.batch.demo import demo_recording
from dextwist.datasets import (
    R_ZUP_FROM_YUP,
    T_ZUP_FROM_YUP,
    detect_format,
    egodex_joint_names,
    frame_count,
    open_recording,
    read_avp_jsonl,
    read_egodex,
)
from dextwist.errors import RecordingError
from dextwist.human.palm import palm_frame
from dextwist.recording import Recording, save_recording

h5py = pytest.importorskip("h5py")

T_YUP_FROM_ZUP = np.linalg.inv(T_ZUP_FROM_YUP)


@pytest.fixture(scope="module")
def rec() -> Recording:
    return demo_recording(3, n_grips=1)


@pytest.fixture(scope="module")
def rec27() -> Recording:
    return demo_recording(4, n_grips=1, layout="avp27")


# ---- writers (the formats as documented) ----------------------------------------------------------
def _joint_poses_world(rec: Recording) -> np.ndarray:
    """(T, J, 4, 4) z-up world joint poses: the wrist's orientation, the keypoints as translations."""
    T, J = len(rec), rec.layout.n
    P = np.tile(np.eye(4), (T, J, 1, 1))
    P[:, :, :3, :3] = rec.wrist[:, None, :3, :3]
    P[:, :, :3, 3] = rec.keypoints
    P[:, 0] = rec.wrist
    return P


def write_egodex(
    path,
    rec: Recording,
    *,
    side: str = "right",
    drop: tuple[str, ...] = (),
    confidences: bool = True,
    other_hand: bool = True,
    extra=None,
) -> np.ndarray:
    """An EgoDex-like file (ARKit y-up world) for ``rec``; returns the confidences written."""
    P = np.einsum("ij,tkjl->tkil", T_YUP_FROM_ZUP, _joint_poses_world(rec))
    names = egodex_joint_names(side, rec.layout.name)
    rng = np.random.default_rng(0)
    conf = rng.uniform(0.5, 1.0, (len(rec), len(names)))
    with h5py.File(path, "w") as f:
        tr, cg = f.create_group("transforms"), f.create_group("confidences")
        tr.create_dataset("camera", data=np.tile(np.eye(4), (len(rec), 1, 1)))
        for j, n in enumerate(names):
            if n in drop:
                continue
            tr.create_dataset(n, data=P[:, j])
            if confidences:
                cg.create_dataset(n, data=conf[:, j])
            if other_hand:  # the other hand somewhere else, so a wrong pick would be noticed
                o = n.replace(side, "left" if side == "right" else "right", 1)
                Q = P[:, j].copy()
                Q[:, :3, 3] += 0.3
                tr.create_dataset(o, data=Q)
        f.attrs["llm_description"] = "twist a cap"
        if extra is not None:
            extra(f)
    return conf


def _colmajor(M: np.ndarray) -> list[float]:
    return M.T.reshape(-1).tolist()


def write_avp_jsonl(
    path,
    rec: Recording,
    *,
    side: str = "right",
    flavour: str = "streamer",
    timestamps: bool = True,
    edit=None,
) -> None:
    """avp-stream JSON lines: streamer samples (get_latest() dicts) or the app's tracking.jsonl."""
    P = _joint_poses_world(rec)
    names = rec.layout.names[:25]
    with open(path, "w") as fh:
        for t in range(len(rec)):
            W = rec.wrist[t]
            local = np.linalg.inv(W) @ P[t, :25]  # joints relative to the wrist
            local[0] = np.eye(4)
            if flavour == "streamer":
                obj = {
                    "head": [np.eye(4).tolist()],
                    f"{side}_wrist": [W.tolist()],
                    f"{side}_fingers": local.tolist(),
                    f"{side}_pinch_distance": 0.05,
                    f"{side}_wrist_roll": 0.0,
                }
            else:
                hand = {"wrist": _colmajor(T_YUP_FROM_ZUP @ W)}
                hand.update({n: _colmajor(local[j]) for j, n in enumerate(names) if j})
                obj = {"headMatrix": _colmajor(np.eye(4)), f"{side}Hand": hand}
            if timestamps:
                obj["timestamp"] = float(rec.timestamps[t])
            if edit is not None:
                obj = edit(t, obj)
            fh.write(json.dumps(obj) + "\n")


# ---- the frame conversion --------------------------------------------------------------------------
def test_yup_to_zup_rotation_is_proper_and_puts_up_on_z():
    R = R_ZUP_FROM_YUP
    np.testing.assert_allclose(R @ R.T, np.eye(3))
    assert np.linalg.det(R) == pytest.approx(1.0)  # right-handed stays right-handed
    np.testing.assert_array_equal(R @ [0, 1, 0], [0, 0, 1])  # ARKit up → +z
    np.testing.assert_array_equal(R @ [0, 0, -1], [0, 1, 0])  # ARKit forward (−z) → +y
    np.testing.assert_array_equal(R @ [1, 0, 0], [1, 0, 0])  # right stays +x
    # the same matrix as avp-stream's YUP2ZUP
    np.testing.assert_array_equal(T_ZUP_FROM_YUP, [[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def test_egodex_height_becomes_z_and_the_hand_keeps_its_handedness(tmp_path, rec):
    path = tmp_path / "ep.hdf5"
    write_egodex(path, rec)
    with h5py.File(path, "r") as f:
        y_up_wrist = f["transforms/rightHand"][:, :3, 3]
    got = read_egodex(path)
    # ARKit height (y) is our z
    np.testing.assert_array_equal(got.keypoints[:, 0, 2], y_up_wrist[:, 1])
    # a proper rotation: the palm frame of the converted keypoints is the rotated palm frame
    # (a reflection would flip the right-hand palm normal)
    with h5py.File(path, "r") as f:
        kp_yup = np.stack([f["transforms"][n][0, :3, 3] for n in egodex_joint_names("right")])
    P_yup = palm_frame(kp_yup, rec.layout, "right")
    P_zup = palm_frame(got.keypoints[0], rec.layout, "right")
    np.testing.assert_allclose(P_zup[:3, :3], R_ZUP_FROM_YUP @ P_yup[:3, :3], atol=1e-12)
    assert np.linalg.det(P_zup[:3, :3]) == pytest.approx(1.0)


# ---- EgoDex ----------------------------------------------------------------------------------------
def test_egodex_round_trip(tmp_path, rec):
    path = tmp_path / "ep.hdf5"
    conf = write_egodex(path, rec)
    got = open_recording(path)
    assert got.layout.name == "avp25" and got.hand == "right" and got.frame == "world"
    np.testing.assert_array_equal(got.keypoints, rec.keypoints)  # signed permutation: exact
    np.testing.assert_array_equal(got.wrist, rec.wrist)
    np.testing.assert_array_equal(got.confidence, conf)
    np.testing.assert_allclose(got.timestamps, np.arange(len(rec)) / 30.0)
    assert frame_count(path) == len(rec)
    assert detect_format(path) == "egodex"


def test_egodex_forearm_gives_avp27_and_left_hand(tmp_path, rec27):
    path = tmp_path / "ep27.hdf5"
    write_egodex(path, rec27, side="left", other_hand=False)
    got = read_egodex(path, hand="left")
    assert got.layout.name == "avp27" and got.hand == "left"
    np.testing.assert_array_equal(got.keypoints, rec27.keypoints)
    assert read_egodex(path, hand="left", layout="avp25").layout.name == "avp25"
    with pytest.raises(RecordingError, match=r"no right hand.*hands in the file: \['left'\]"):
        read_egodex(path, hand="right")


def test_egodex_timestamps_and_rate(tmp_path, rec):
    path = tmp_path / "ts.hdf5"
    ts = 100.0 + np.arange(len(rec)) / 29.0
    write_egodex(path, rec, extra=lambda f: f.create_dataset("timestamps", data=ts))
    np.testing.assert_array_equal(read_egodex(path).timestamps, ts)
    path2 = tmp_path / "rate.hdf5"
    write_egodex(path2, rec)
    np.testing.assert_allclose(read_egodex(path2, rate=60.0).timestamps, np.arange(len(rec)) / 60.0)


def test_egodex_without_confidences(tmp_path, rec):
    path = tmp_path / "noconf.hdf5"
    write_egodex(path, rec, confidences=False)
    got = read_egodex(path)
    assert got.confidence is None or np.all(got.confidence == 1.0)


def test_egodex_missing_joint(tmp_path, rec):
    path = tmp_path / "missing.hdf5"
    write_egodex(path, rec, drop=("rightIndexFingerTip", "rightThumbKnuckle"))
    with pytest.raises(RecordingError) as e:
        open_recording(path)
    msg = str(e.value)
    assert str(path) in msg and "rightIndexFingerTip" in msg and "rightThumbKnuckle" in msg


def test_egodex_wrong_shape(tmp_path, rec):
    path = tmp_path / "shape.hdf5"

    def bad(f):
        del f["transforms/rightThumbTip"]
        f["transforms"].create_dataset("rightThumbTip", data=np.zeros((len(rec), 3, 4)))

    write_egodex(path, rec, extra=bad)
    with pytest.raises(RecordingError, match=r"transforms/rightThumbTip must have shape \(T, 4, 4\)"):
        read_egodex(path)
    path2 = tmp_path / "frames.hdf5"

    def short(f):
        del f["transforms/rightThumbTip"]
        f["transforms"].create_dataset("rightThumbTip", data=np.tile(np.eye(4), (3, 1, 1)))

    write_egodex(path2, rec, extra=short)
    with pytest.raises(RecordingError, match="has 3 frames"):
        read_egodex(path2)


def test_egodex_nan_only(tmp_path, rec):
    path = tmp_path / "nan.hdf5"

    def nan(f):
        for n in egodex_joint_names("right"):
            f["transforms"][n][...] = np.nan

    write_egodex(path, rec, extra=nan)
    with pytest.raises(RecordingError, match=f"{path}.*every keypoint of the right hand is NaN"):
        read_egodex(path)


def test_egodex_not_egodex_and_truncated(tmp_path, rec):
    path = tmp_path / "other.hdf5"
    with h5py.File(path, "w") as f:
        f.create_dataset("poses", data=np.zeros(3))
    with pytest.raises(RecordingError, match="no 'transforms' group"):
        read_egodex(path)
    full = tmp_path / "full.hdf5"
    write_egodex(full, rec)
    data = full.read_bytes()
    cut = tmp_path / "cut.hdf5"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(RecordingError, match=f"{cut}.*(truncated|not a readable HDF5)"):
        open_recording(cut)


# ---- avp-stream JSON lines --------------------------------------------------------------------------
@pytest.mark.parametrize("flavour", ["streamer", "app"])
def test_avp_jsonl_round_trip(tmp_path, rec, flavour):
    path = tmp_path / f"{flavour}.jsonl"
    write_avp_jsonl(path, rec, flavour=flavour)
    got = open_recording(path)
    assert got.layout.name == "avp25" and got.frame == "world" and got.hand == "right"
    np.testing.assert_allclose(got.keypoints, rec.keypoints, atol=1e-12)
    np.testing.assert_allclose(got.wrist, rec.wrist, atol=1e-12)
    np.testing.assert_array_equal(got.timestamps, rec.timestamps)
    assert frame_count(path) == len(rec)


def test_avp_jsonl_left_hand_and_rate(tmp_path, rec):
    path = tmp_path / "left.jsonl"
    write_avp_jsonl(path, rec, side="left", timestamps=False)
    got = read_avp_jsonl(path, hand="left")
    np.testing.assert_allclose(got.keypoints, rec.keypoints, atol=1e-12)
    np.testing.assert_allclose(got.timestamps, np.arange(len(rec)) / 90.0)
    got30 = read_avp_jsonl(path, hand="left", rate=30)
    np.testing.assert_allclose(got30.timestamps, np.arange(len(rec)) / 30)
    with pytest.raises(RecordingError, match="line 1: no right_wrist"):
        read_avp_jsonl(path, hand="right")


def test_avp_jsonl_untracked_frames_become_nan(tmp_path, rec):
    path = tmp_path / "gaps.jsonl"

    def edit(t, obj):
        if t == 5:
            obj["right_wrist"] = None
        if t == 6:  # untracked: every joint collapsed onto the wrist
            obj["right_fingers"] = np.tile(np.eye(4), (25, 1, 1)).tolist()
        return obj

    write_avp_jsonl(path, rec, edit=edit)
    got = read_avp_jsonl(path)
    assert np.all(np.isnan(got.keypoints[5:7]))
    np.testing.assert_allclose(got.keypoints[7], rec.keypoints[7], atol=1e-12)


def test_avp_jsonl_truncated(tmp_path, rec):
    path = tmp_path / "cut.jsonl"
    write_avp_jsonl(path, rec)
    text = path.read_text()
    path.write_text(text[: len(text) - 200])
    with pytest.raises(RecordingError, match=rf"{path}, line {len(rec)}: not valid JSON.*truncated"):
        open_recording(path)


def test_avp_jsonl_wrong_shape_and_nan_only(tmp_path, rec):
    path = tmp_path / "shape.jsonl"
    write_avp_jsonl(
        path, rec, edit=lambda t, o: {**o, "right_fingers": o["right_fingers"][:24]} if t == 3 else o
    )
    with pytest.raises(RecordingError, match=r"line 4: right_fingers must have shape \(25, 4, 4\)"):
        read_avp_jsonl(path)
    nan = tmp_path / "nan.jsonl"
    write_avp_jsonl(nan, rec, edit=lambda t, o: {**o, "right_wrist": [np.full((4, 4), np.nan).tolist()]})
    with pytest.raises(RecordingError, match="never tracked"):
        read_avp_jsonl(nan)


def test_avp_jsonl_bad_timestamps(tmp_path, rec):
    path = tmp_path / "ts.jsonl"
    write_avp_jsonl(path, rec, edit=lambda t, o: {**o, "timestamp": 1.0} if t in (4, 5) else o)
    with pytest.raises(RecordingError, match=r"line 6: timestamp .* does not increase"):
        read_avp_jsonl(path)
    path2 = tmp_path / "some_ts.jsonl"
    write_avp_jsonl(path2, rec, edit=lambda t, o: {k: v for k, v in o.items() if k != "timestamp" or t})
    with pytest.raises(RecordingError, match="line 1: has no timestamp"):
        read_avp_jsonl(path2)


# ---- npz and dispatch -------------------------------------------------------------------------------
def test_npz_and_content_sniffing(tmp_path, rec):
    npz = save_recording(tmp_path / "r.npz", rec)
    got = open_recording(npz)
    np.testing.assert_array_equal(got.keypoints, rec.keypoints)
    assert frame_count(npz) == len(rec)
    with pytest.raises(RecordingError, match="right hand, but the left hand was asked"):
        open_recording(npz, hand="left")
    # no extension: told by the first bytes
    writers = (("egodex", lambda p: write_egodex(p, rec)), ("avp_jsonl", lambda p: write_avp_jsonl(p, rec)))
    for name, writer in writers:
        p = tmp_path / f"noext_{name}"
        writer(p)
        assert detect_format(p) == name
        np.testing.assert_allclose(open_recording(p).keypoints, rec.keypoints, atol=1e-12)
    bare = tmp_path / "noext_npz"
    bare.write_bytes(npz.read_bytes())
    assert detect_format(bare) == "npz"


def test_unreadable_files_name_the_file(tmp_path):
    junk = tmp_path / "junk.bin"
    junk.write_bytes(b"\x00\x01garbage")
    with pytest.raises(RecordingError, match=f"{junk}: cannot tell its format"):
        open_recording(junk)
    with pytest.raises(RecordingError, match="does not exist"):
        open_recording(tmp_path / "nope.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(RecordingError, match=f"{bad} is not a readable .npz"):
        open_recording(bad)
    empty = tmp_path / "empty.jsonl"
    empty.write_text("\n")
    with pytest.raises(RecordingError, match="no frames"):
        open_recording(empty)
