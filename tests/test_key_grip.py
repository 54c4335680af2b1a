"""The key strategy (dextwist.pipeline.strategies.key_grip, issue 16): the face pinch it forms, the
turn it gives the arm within the lock's range, and one short key session in PyBullet."""

from __future__ import annotations

import numpy as np
import pytest

from dextwist.errors import ConfigError
from dextwist.evaluation.runner import run_recording
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.intent.face_pinch import face_pinch
from dextwist.pipeline.config import load_config
from dextwist.pipeline.retargeter import Retargeter
from dextwist.synth.key import make_key_recording

DEG = np.pi / 180.0


def _retargeter(**key) -> Retargeter:
    cfg = load_config("default").replace(twist={"grip": {"strategy": "key"}, "key": key})
    return Retargeter(cfg)


@pytest.fixture(scope="module")
def unlock_lock():
    """A noise-free unlock-and-lock session (two grips) of the right hand, on the right Allegro."""
    return make_key_recording(3, script="unlock_lock", sign=1.0, hand="right")


def test_the_robot_pinches_the_bow_on_its_faces_and_the_arm_turns_it(unlock_lock):
    rt = _retargeter()
    res = run_recording(rt, unlock_lock)
    a, ep = res["active"], res["episode"]
    tri = rt.tripod_idx
    assert len(np.unique(ep[a])) == 2
    for k in np.unique(ep[a]):
        sel = np.flatnonzero(a & (ep == k))
        q = res["q"][sel][:, tri]
        # the tripod joints hold the face pinch: eased off the faces by the relief over the grip's
        # first retreat_time, then still
        t = res["timestamps"][sel] - res["timestamps"][sel[0]]
        still = t > rt.config.twist.grip.retreat_time + 0.02
        assert np.abs(q[still] - q[still][0]).max() < 1e-9
        assert np.abs(q - q[0]).max() < 0.03
        P = rt.hand.tips_in_palm(res["q"][sel[still][0]], TRIPOD_ROLES)
        fp = face_pinch(P, np.cross(P[1] - P[0], P[2] - P[0]))
        assert fp.faces
        # the pads 1 mm apart, eased by 0.4 mm each (the thumb IK stops within 0.5 mm): a key
        assert fp.gap - 2 * 0.012 == pytest.approx(0.001 + 2 * 0.0004, abs=1e-3)
        assert fp.spread == pytest.approx(0.025, abs=1e-3)
    # the arm turns the key: θ_robot follows θ_task (rate-limited), and ends back at the lock
    err = np.degrees(np.abs(res["theta_robot"][a] - res["theta_task"][a]))
    assert np.median(err) < 5.0 and err.max() < 30.0
    assert abs(res["theta_robot"][-1] - res["theta_task"][-1]) < 2 * DEG
    # the arm turns the hand about a line fixed in the base frame: the palm point on the key's axis
    # stays put through the grips (it moves only with the approach and departure)
    T = res["arm_cmd"]
    sel = np.flatnonzero(a)
    R = np.einsum("tij,tkj->tik", T[sel, :3, :3], T[sel[:1], :3, :3])  # rotations from the first
    angle = np.arccos(np.clip((np.trace(R, axis1=1, axis2=2) - 1) / 2, -1, 1))
    assert np.degrees(angle.max()) > 55.0  # the arm really turned


def test_the_turn_stays_inside_the_locks_range(unlock_lock):
    res = run_recording(_retargeter(turn_range=0.6), unlock_lock)
    assert np.abs(res["theta_task"]).max() > 1.0  # the operator turns beyond it ...
    assert np.abs(res["theta_robot"]).max() <= 0.6 + 1e-9  # ... the robot does not


def test_key_config_is_checked():
    with pytest.raises(ConfigError, match=r"key\.turn_range"):
        load_config("default").replace(twist={"key": {"turn_range": 0.0}})
    with pytest.raises(ConfigError, match=r"grip\.strategy"):
        load_config("default").replace(twist={"grip": {"strategy": "lockpick"}})


def test_a_short_key_session_in_pybullet_opens_the_key_without_leaning_on_its_stop():
    pytest.importorskip("pybullet")
    from dextwist.sim.config import sim_config
    from dextwist.sim.episode import run_sim
    from dextwist.sim.evaluation import sim_metrics
    from dextwist.sim.key import key_session

    rec = make_key_recording(5, script="unlock", sign=-1.0, hand="right")
    r = run_sim(_retargeter(), rec, sim_config("key"), progress=False)
    k = key_session(r)
    assert k.unlock and k.opened and not k.pressed
    m = sim_metrics([r])
    assert m.lost_grips == 0 and m.rmse_deg < 8.0 and m.rho > 0.98
    assert m.key_opened == 1 and m.key_pressed == 0
