import numpy as np
import pytest
from _helpers import REAL_RECORDING, shared_data

from dextwist.errors import RecordingError
from dextwist.recording import Recording, load_recording, save_recording


def _rec(T=5):
    kp = np.random.default_rng(0).normal(size=(T, 25, 3)) * 0.05
    return Recording(kp, "avp25", np.arange(T) / 30.0, truth={"truth_theta": np.zeros(T)})


def test_round_trip(tmp_path):
    rec = _rec()
    p = save_recording(tmp_path / "r.npz", rec)
    back = load_recording(p)
    assert np.array_equal(back.keypoints, rec.keypoints) and back.layout.name == "avp25"
    assert np.array_equal(back.truth["truth_theta"], rec.truth["truth_theta"])
    frames = list(back)
    assert len(frames) == 5 and frames[2].timestamp == pytest.approx(2 / 30)


def test_real_recording_loads():
    rec = load_recording(shared_data(REAL_RECORDING))
    assert rec.layout.name == "mano21" and len(rec) == 621 and rec.frame == "wrist"


@pytest.mark.parametrize(
    "change,msg",
    [
        (lambda d: d.pop("layout"), "missing required array 'layout'"),
        (lambda d: d.update(layout=np.array("kinect")), "unknown keypoint layout 'kinect'"),
        (lambda d: d.update(keypoints=d["keypoints"][:, :20]), r"shape \(T, 25, 3\)"),
        (lambda d: d.update(timestamps=d["timestamps"][::-1]), "strictly increasing"),
        (lambda d: d.update(hand=np.array("both")), "hand must be"),
        (lambda d: d.update(wrist=np.zeros((5, 3, 3))), r"wrist must have shape \(5, 4, 4\)"),
        (
            lambda d: d.update(confidence=np.full(d["keypoints"].shape[:2], 5.0)),
            r"confidence must lie in \[0, 1\]",
        ),
        (lambda d: d.update(keypoints=np.full_like(d["keypoints"], np.nan)), "every keypoint is NaN"),
    ],
)
def test_malformed_recordings_name_the_problem(tmp_path, change, msg):
    d = _rec().to_arrays()
    change(d)
    p = tmp_path / "bad.npz"
    np.savez(p, **d)
    with pytest.raises(RecordingError, match=msg):
        load_recording(p)


def test_unreadable_files(tmp_path):
    with pytest.raises(RecordingError, match="does not exist"):
        load_recording(tmp_path / "none.npz")
    p = tmp_path / "junk.npz"
    p.write_bytes(b"not a zip")
    with pytest.raises(RecordingError, match=r"is not an \.npz archive"):
        load_recording(p)


def test_a_nan_confidence_marks_a_missing_keypoint_and_passes():
    rec = _rec()
    c = np.ones(rec.keypoints.shape[:2])
    c[0, 3] = np.nan
    rec = Recording(keypoints=rec.keypoints, layout=rec.layout, timestamps=rec.timestamps, confidence=c)
    assert np.isnan(rec.confidence[0, 3]) and rec.confidence[1, 3] == 1.0
