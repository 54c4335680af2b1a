"""Handedness (issue 18, part 7): a recording of the other hand is an error, or is mirrored on request."""

import numpy as np
import pytest
from _helpers import REAL_RECORDING, shared_data

from dextwist import Retargeter, synth
from dextwist.cli.main import main
from dextwist.errors import HandednessError, InputError
from dextwist.evaluation.metrics import tracking_metrics
from dextwist.evaluation.runner import run_recording
from dextwist.handedness import mirror_frame, mirror_recording
from dextwist.recording import save_recording


@pytest.fixture(scope="module")
def right_rec():
    return synth.make_twist_recording(3, hand="right", n_grips=2)


def test_the_other_hand_is_a_typed_error_naming_the_fix(right_rec):
    rt = Retargeter.from_config("default", robot="allegro_left")
    with pytest.raises(HandednessError, match=r"right hand but allegro_left is a left hand.*--mirror"):
        run_recording(rt, right_rec)
    with pytest.raises(InputError, match="mirror"):  # the live stream too
        rt.step(next(iter(right_rec)))


def test_mirroring_twice_is_the_identity(right_rec):
    back = mirror_recording(mirror_recording(right_rec))
    np.testing.assert_array_equal(back.keypoints, right_rec.keypoints)
    np.testing.assert_array_equal(back.wrist, right_rec.wrist)
    assert back.hand == "right" and mirror_recording(right_rec).hand == "left"
    W = mirror_recording(right_rec).wrist[:, :3, :3]
    np.testing.assert_allclose(np.linalg.det(W), 1.0)  # the mirrored wrist is still a rotation


def test_a_mirrored_recording_drives_the_mirrored_robot_the_same(right_rec):
    """The Allegro left description is the right one mirrored through y = 0, so the mirrored recording
    on it must give the same metrics, and turning of the opposite sign in its own frame."""
    a = run_recording(Retargeter.from_config("default", robot="allegro_right"), right_rec)
    b = run_recording(Retargeter.from_config("default", robot="allegro_left", mirror=True), right_rec)
    np.testing.assert_allclose(b["theta_robot"], -a["theta_robot"], atol=1e-9)
    np.testing.assert_allclose(b["truth_theta"], -a["truth_theta"])
    ma, mb = tracking_metrics([a]), tracking_metrics([b])
    assert ma.rmse_deg == pytest.approx(mb.rmse_deg, abs=1e-6) and ma.active_frames == mb.active_frames


def test_the_live_stream_mirrors_frame_by_frame(right_rec):
    rt = Retargeter.from_config("default", robot="allegro_left", mirror=True)
    ref = Retargeter.from_config("default", robot="allegro_left")
    mirrored = mirror_recording(right_rec)
    for k, (f, g) in enumerate(zip(right_rec, mirrored, strict=True)):
        assert mirror_frame(f).hand == "left"
        np.testing.assert_allclose(rt.step(f).q, ref.step(g).q, atol=1e-9)
        if k == 60:
            break


def test_cli_mirror_flag(tmp_path, capsys):
    rec = synth.make_twist_recording(1, hand="right", n_grips=1)
    path = save_recording(tmp_path / "right.npz", rec)
    assert main(["retarget", str(path), "--robot", "allegro_left", "-o", str(tmp_path / "out.npz")]) != 0
    assert "--mirror" in capsys.readouterr().err
    assert (
        main(["retarget", str(path), "--robot", "allegro_left", "--mirror", "-o", str(tmp_path / "o.npz")])
        == 0
    )


def test_a_recording_labelled_the_other_hand_is_refused_naming_the_fix(right_rec, tmp_path):
    # issue 19: a right recording labelled left was retargeted with every twist's sign flipped
    import dataclasses

    from dextwist.handedness import LABEL_CURL_MIN, curl_height
    from dextwist.recording import load_recording

    assert curl_height(right_rec) > 0.3 > -0.3 > curl_height(right_rec, "left")
    real = load_recording(shared_data(REAL_RECORDING))  # a real hand, free motion: far from the threshold
    assert curl_height(real) > 0.3 and curl_height(real, "left") < LABEL_CURL_MIN
    wrong = dataclasses.replace(right_rec, hand="left")
    rt = Retargeter.from_config("allegro_left")
    with pytest.raises(HandednessError, match="relabel it hand = 'right'"):
        run_recording(rt, wrong)
    save_recording(tmp_path / "wrong.npz", wrong)
    assert (
        main(
            [
                "retarget",
                str(tmp_path / "wrong.npz"),
                "--robot",
                "allegro_left",
                "-o",
                str(tmp_path / "o.npz"),
            ]
        )
        != 0
    )
    run_recording(rt, mirror_recording(right_rec))  # the true left hand passes


def test_a_mirrored_world_cap_turns_the_other_way_in_the_world_too():
    """A world-fixed cap (issue 15's families) carries its own angle in the world
    (``truth_theta_world``): the mirror image turns it the other way, as it does the palm-frame
    truth (unmirrored, the LEAP hand's left recordings were scored against a twist of the wrong
    sign: true ρ down to −0.66 in the last round's Table II)."""
    from dextwist.synth.families import FAMILIES

    rec = FAMILIES["world_cap"].make(1)
    m = mirror_recording(rec)
    for key in ("truth_theta", "truth_theta_world"):
        np.testing.assert_allclose(m.truth[key], -np.asarray(rec.truth[key]))
    act = np.asarray(m.truth["truth_active"], bool)
    assert np.corrcoef(m.truth["truth_theta"][act], m.truth["truth_theta_world"][act])[0, 1] > 0.99
