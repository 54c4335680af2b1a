"""The key in its lock (dextwist.sim.key, issue 16): limits and detent on their own, no hand on it."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dextwist.errors import ConfigError
from dextwist.sim.config import ObjectConfig, sim_config
from dextwist.sim.key import STOP_STIFFNESS, KeyObject, detent_torque, stop_torque
from dextwist.sim.objects import Placement, add_object
from dextwist.sim.scene import SimScene

DEG = np.pi / 180.0


def _key_scene(axis=(0.0, 0.0, 1.0)):
    """A scene with the hand at its neutral pose and a key 0.3 m away (nothing touches it)."""
    cfg = sim_config("key")
    scene = SimScene("allegro_right", cfg)
    scene.reset(scene.hand.neutral(), np.eye(4))
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    x = np.cross(a, [0.0, 1.0, 0.0]) if abs(a[1]) < 0.9 else np.cross(a, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(a, x), a, [0.3, 0.0, 0.0]
    pl = Placement(T, 0.0015, cfg.object.height, cfg.object.key_width, np.zeros(3))
    obj = add_object(scene, cfg.object, placement=pl)
    assert isinstance(obj, KeyObject)
    return scene, obj, cfg.object


def _apply(scene, obj, torque: float, seconds: float) -> np.ndarray:
    """Apply ``torque`` (N·m) about the key's axis for ``seconds``; the angle (rad) after every step."""
    out = []
    for _ in range(round(seconds / scene.config.time_step)):
        scene.bc.applyExternalTorque(obj.body, 0, (obj.axis * torque).tolist(), scene.p.WORLD_FRAME)
        scene.step(1)
        out.append(obj.angle())
    return np.array(out)


def test_detent_profile():
    c = ObjectConfig(kind="key")
    assert detent_torque(0.0, c) == 0.0
    assert detent_torque(0.5 * c.key_detent, c) == pytest.approx(-0.5 * c.key_detent_torque)
    assert detent_torque(-0.99 * c.key_detent, c) == pytest.approx(0.99 * c.key_detent_torque)
    assert detent_torque(1.01 * c.key_detent, c) == 0.0  # past the click nothing resists
    assert stop_torque(0.99 * c.key_limit, 0.0, c.key_limit) == 0.0
    assert stop_torque(-c.key_limit - 0.01, 0.0, c.key_limit) == pytest.approx(STOP_STIFFNESS * 0.01)
    with pytest.raises(ConfigError, match="key_detent"):
        ObjectConfig(kind="key", key_detent=1.2, key_open=1.0)


@pytest.mark.parametrize("sign", [+1, -1])
def test_torque_below_the_detent_does_not_open_the_key_and_it_springs_back(sign):
    scene, obj, c = _key_scene(axis=(0.3, 0.2, 1.0))
    with scene:
        assert abs(_apply(scene, obj, 0.0, 0.5)[-1]) < 0.1 * DEG  # gravity on a tilted key: nothing
        tau = sign * 0.7 * c.key_detent_torque
        ang = _apply(scene, obj, tau, 1.0)
        # it yields to the spring (beyond the joint's Coulomb friction) but stays inside the detent
        assert np.abs(ang).max() < c.key_detent
        # at rest where the spring and the friction balance the torque: k θ within τ ± τ_friction
        k = c.key_detent_torque / c.key_detent
        lo, hi = (0.7 * c.key_detent_torque - c.friction_torque) / k, (0.7 * c.key_detent_torque) / k
        assert lo - 0.5 * DEG <= sign * ang[-1] <= hi + 0.5 * DEG
        assert sign * ang[-1] > 5 * DEG
        back = _apply(scene, obj, 0.0, 1.0)
        # let go inside the detent it springs back toward 0 (held off it by friction / the spring)
        assert abs(back[-1]) <= c.friction_torque / c.key_detent_torque * c.key_detent + 0.5 * DEG


@pytest.mark.parametrize("sign", [+1, -1])
def test_torque_past_the_detent_opens_the_key_and_the_limit_stops_it(sign):
    scene, obj, c = _key_scene()
    with scene:
        ang = _apply(scene, obj, sign * 1.5 * c.key_detent_torque, 1.5)
        assert np.abs(ang).max() >= c.key_open  # it clicked past the detent and opened
        # the stop holds it: τ / k beyond the limit (0.3° for the 0.045 N·m less the 0.01 of friction)
        tau = 1.5 * c.key_detent_torque
        assert np.abs(ang).max() < c.key_limit + tau / STOP_STIFFNESS + 0.5 * DEG
        assert sign * ang[-1] == pytest.approx(c.key_limit, abs=tau / STOP_STIFFNESS + 0.2 * DEG)
        # and measures the press: the applied torque less the joint's friction, give or take it
        obj.state()
        _apply(scene, obj, sign * tau, 0.2)
        press = obj.state()["key_limit_press"]
        assert tau - 2 * c.friction_torque <= press <= tau + 0.005
        # past the detent nothing pulls it back: let go, it stays open
        rest = _apply(scene, obj, 0.0, 0.5)
        assert np.abs(rest).min() >= c.key_open
