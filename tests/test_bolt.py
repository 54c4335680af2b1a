"""The bolt on its own (dextwist.sim.bolt): the thread couples the head's turn to its advance by the
pitch, and its friction torque grows as it seats."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dextwist.errors import ConfigError
from dextwist.sim.bolt import BoltObject, friction_torque, lead
from dextwist.sim.config import ObjectConfig, sim_config
from dextwist.sim.objects import Placement, add_object
from dextwist.sim.scene import SimScene

DEG = np.pi / 180.0


def _bolt(scene: SimScene, tilt_deg: float = 30.0, y: float = 0.0, **changes) -> BoltObject:
    """A bolt 0.3 m from the hand (nothing touches it) at ``y`` (m), its axis tilted from the vertical."""
    cfg = sim_config("bolt", object=changes).object
    c, s = np.cos(tilt_deg * DEG), np.sin(tilt_deg * DEG)
    T = np.eye(4)
    T[:3, :3] = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    T[:3, 3] = [0.3, y, 0.0]
    obj = add_object(scene, cfg, placement=Placement(T, 0.02, cfg.height, 0.0, np.zeros(3)))
    assert isinstance(obj, BoltObject)
    return obj


def _turn(scene: SimScene, obj: BoltObject, torque: float, until: float, max_steps: int) -> int:
    """Apply ``torque`` (N·m) about the head's axis until it has turned by ``until`` (rad); steps run."""
    for k in range(max_steps):
        scene.bc.applyExternalTorque(obj.body, 1, [0.0, 0.0, torque], scene.p.LINK_FRAME)
        scene.step(1)
        if abs(obj.angle()) >= until:
            return k + 1
    return max_steps


@pytest.fixture
def scene():
    with SimScene("allegro_right", sim_config("bolt")) as sc:
        sc.reset(sc.hand.neutral(), np.eye(4))
        yield sc


@pytest.mark.parametrize(("thread", "sign"), [("right", 1.0), ("left", -1.0)])
def test_turning_720_degrees_advances_two_pitches(scene, thread, sign):
    obj = _bolt(scene, thread=thread)
    pitch = obj.config.pitch
    steps = _turn(scene, obj, 0.1, 720 * DEG, 480 * 10)
    assert steps < 480 * 10, "the head did not turn 720° under 0.1 N·m"
    turns = obj.angle() / (2 * np.pi)
    assert turns == pytest.approx(2.0, abs=0.05)
    # the advance follows the head's own turn by the pitch, in the thread's direction
    assert obj.advance() == pytest.approx(sign * pitch * turns, rel=0.01)
    assert obj.advance() == pytest.approx(sign * 2 * pitch, rel=0.05)
    # and the head is where the advance says: its centre moved along the axis
    p_head = obj.T_world_turning()[:3, 3]
    assert np.linalg.norm(p_head - obj.origin) < 1e-5
    assert (p_head - obj.placement.origin) @ obj.axis == pytest.approx(obj.advance(), abs=1e-5)


def test_turning_back_brings_the_head_back(scene):
    obj = _bolt(scene)
    _turn(scene, obj, 0.1, 360 * DEG, 480 * 5)
    for _ in range(480):  # let it stop (friction)
        scene.step(1)
    a1, d1 = obj.angle(), obj.advance()
    assert abs(obj.velocity()) < 1e-3
    # back out by a negative torque past zero
    for _ in range(480 * 5):
        scene.bc.applyExternalTorque(obj.body, 1, [0.0, 0.0, -0.1], scene.p.LINK_FRAME)
        scene.step(1)
        if obj.angle() < -90 * DEG:
            break
    assert d1 == pytest.approx(lead(obj.config) * a1, rel=0.01)
    assert obj.advance() == pytest.approx(lead(obj.config) * obj.angle(), rel=0.02)
    assert obj.advance() < 0


def test_friction_grows_as_it_seats(scene):
    cfg = ObjectConfig(kind="bolt", friction_torque=0.02, seat_friction_torque=0.06, seat_advance=0.0025)
    assert friction_torque(cfg, 0.0) == pytest.approx(0.02)
    assert friction_torque(cfg, 0.00125) == pytest.approx(0.04)
    assert friction_torque(cfg, 0.0025) == pytest.approx(0.06)
    assert friction_torque(cfg, 0.01) == pytest.approx(0.06)  # seated: no further growth
    assert friction_torque(cfg, -0.001) == pytest.approx(0.02)  # backed out
    # physically: a constant 0.04 N·m turns the head (overdamped: quasi-static) until its friction
    # reaches 0.04 N·m, one turn in (1.25 mm of the 2.5 mm seat), and there it stalls
    obj = _bolt(scene, tilt_deg=0.0, damping=0.01)
    for _ in range(480 * 8):
        scene.bc.applyExternalTorque(obj.body, 1, [0.0, 0.0, 0.04], scene.p.LINK_FRAME)
        scene.step(1)
    assert abs(obj.velocity()) < 0.05
    assert obj.angle() / (2 * np.pi) == pytest.approx(1.0, abs=0.1)
    assert obj.friction() == pytest.approx(0.04, abs=0.004)
    # a torque below the running friction does not move a bolt at rest
    obj2 = _bolt(scene, tilt_deg=0.0, y=0.1)
    for _ in range(480):
        scene.bc.applyExternalTorque(obj2.body, 1, [0.0, 0.0, 0.015], scene.p.LINK_FRAME)
        scene.step(1)
    assert abs(obj2.angle()) < 0.5 * DEG and abs(obj2.advance()) < 1e-6


def test_an_untouched_bolt_does_not_move_under_gravity(scene):
    obj = _bolt(scene, tilt_deg=40.0)
    scene.step(480)
    assert abs(obj.angle()) < 0.1 * DEG
    assert abs(obj.advance()) < 1e-6
    # the thread carries the head's weight along the axis
    g_axial = (obj.config.mass + 0.005) * 9.81 * obj.axis @ np.array([0.0, 0.0, -1.0])
    assert obj.axial_force() == pytest.approx(-g_axial, rel=0.1)


def test_bolt_settings_are_checked():
    with pytest.raises(ConfigError, match="pitch"):
        ObjectConfig(kind="bolt", pitch=0.0)
    with pytest.raises(ConfigError, match="thread"):
        ObjectConfig(kind="bolt", thread="middle")
    assert lead(ObjectConfig(kind="bolt")) == pytest.approx(0.00125 / (2 * np.pi))


def test_a_short_bolt_session_through_the_pipeline():
    """Four or five grips (~300°) of a bolt session on the Allegro with the bolt strategy, in PyBullet: the
    head turns as the operator meant, advances by the pitch, and the hand follows it along the axis."""
    from dextwist.pipeline.config import load_config
    from dextwist.pipeline.retargeter import Retargeter
    from dextwist.pipeline.sections import replace
    from dextwist.sim.bolt_eval import bolt_run
    from dextwist.sim.episode import run_sim
    from dextwist.sim.evaluation import sim_metrics
    from dextwist.synth.bolt import make_bolt_recording

    rec = make_bolt_recording(3, total_deg=(290.0, 310.0), min_grips=4, rate=30.0)
    cfg = replace(load_config("allegro_right"), {"mode": "dextwist", "twist.grip.strategy": "bolt"})
    res = run_sim(Retargeter(cfg), rec, sim_config("bolt"), progress=False)
    m = sim_metrics([res])
    assert m.grips == rec.truth["truth_grip"].max() + 1 >= 4 and m.lost_grips == 0
    assert m.rmse_deg < 8.0 and m.rho > 0.98
    b = bolt_run(res)
    assert b.turns > 0.7  # ~0.8 turns driven in
    assert b.advance == pytest.approx(b.expected, rel=0.02)
    assert b.advance == pytest.approx(b.intended, rel=0.1)
    # the hand followed the head: the arm's pose at the last grip's start moved along the object's
    # axis by the advance so far (within 0.1 mm), and not across it
    a = np.asarray(res["active"], bool)
    starts = np.flatnonzero(a & ~np.r_[False, a[:-1]])
    axis = np.asarray(res["object_pose"])[:3, 2]
    d = res["arm_cmd"][starts[-1], :3, 3] - res["arm_cmd"][starts[0], :3, 3]
    adv = res["object_advance"][starts[-1]]  # (0 at placement, during the first grip's start)
    assert adv > 0.5 * b.advance
    assert d @ axis == pytest.approx(adv, abs=1e-4)
    assert np.linalg.norm(d - (d @ axis) * axis) < 1e-4
