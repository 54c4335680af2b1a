import numpy as np
import pytest

from dextwist.errors import ConfigError
from dextwist.intent import GateConfig, TripodGate


def _run(gate, seq, dt):
    return [gate.update(d, 0.02 if d is not None else None, dt) for d in seq]


@pytest.mark.parametrize("rate", [30.0, 90.0])
def test_activation_and_release_take_the_same_time_at_any_rate(rate):
    cfg = GateConfig(d_on=0.06, d_off=0.08, t_on=0.1, t_off=0.1, release_ratio=0.0)
    gate = TripodGate(cfg)
    dt = 1.0 / rate
    n_on = round(0.1 * rate)
    ev = _run(gate, [0.04] * (n_on - 1), dt)
    assert not any(e.active for e in ev)
    e = gate.update(0.04, 0.02, dt)
    assert e.active and e.activated
    # between d_on and d_off: hysteresis keeps it on
    assert all(e.active for e in _run(gate, [0.07] * 50, dt))
    ev = _run(gate, [0.09] * n_on, dt)
    assert ev[-1].deactivated and not ev[-1].active and all(e.active for e in ev[:-1])


def test_missing_frames_leave_counters_alone():
    gate = TripodGate(GateConfig(t_on=0.1))
    dt = 1 / 30
    _run(gate, [0.04, 0.04], dt)
    _run(gate, [None] * 5, dt)
    assert gate.update(0.04, 0.02, dt).activated


def test_collapsed_tripod_does_not_activate():
    gate = TripodGate(GateConfig(d_min=0.008))
    for _ in range(30):
        assert not gate.update(0.03, 0.003, 1 / 30).active  # fist: tips close, tripod collapsed


def test_relative_thresholds_scale_with_palm_length():
    gate = TripodGate(GateConfig(d_on=0.6, d_off=0.8, d_min=0.05, t_on=0.0, relative=True))
    assert not gate.update(0.06, 0.02, 1 / 30, scale=0.09).active  # 0.06 > 0.6 * 0.09
    assert gate.update(0.06, 0.02, 1 / 30, scale=0.11).active  # 0.06 < 0.6 * 0.11


def test_bad_thresholds_are_refused():
    with pytest.raises(ConfigError, match="d_on"):
        GateConfig(d_on=0.09, d_off=0.08)


@pytest.mark.parametrize("rate", [30.0, 90.0])
@pytest.mark.parametrize("nan_burst", [False, True])
@pytest.mark.parametrize(("grip", "opened", "hover"), [(0.035, 0.078, 0.070), (0.025, 0.055, 0.048)])
def test_a_regrasp_below_d_off_ends_the_episode_and_the_return_is_no_grip(
    rate, nan_burst, grip, opened, hover
):
    """Issue 14: a grip that opens to 2.2x its size but below d_off = 80 mm (even below d_on) is
    released; while the fingers hover open and turn back the gate stays off; it re-activates only
    once they close again. NaN frames during the release change nothing."""
    gate = TripodGate(GateConfig(d_on=0.06, d_off=0.08, t_on=0.1, t_off=0.1, v_settle=0.0))
    dt = 1.0 / rate
    n = round(0.3 * rate)
    ev = _run(gate, [grip] * n, dt)
    assert ev[-1].active
    opening = list(np.linspace(grip, opened, n))
    if nan_burst:
        opening[n // 2 : n // 2 + max(2, n // 6)] = [None] * max(2, n // 6)
    ev = _run(gate, opening + [opened] * n, dt)
    off = [i for i, e in enumerate(ev) if e.deactivated]
    assert len(off) == 1 and ev[off[0]].released
    assert off[0] * dt < 0.3 + 0.1 + 2 * dt  # within t_off of crossing 1.3x / +10 mm
    # hovering open (less than release_margin closed) while turning back: no grip
    assert not any(e.active for e in _run(gate, list(np.linspace(opened, hover, n)) + [hover] * n, dt))
    # closing back onto the object: one new episode (without v_settle it may first open on the way
    # down, at d_on, and then restart as a hover once the tripod has closed further)
    ev = _run(gate, list(np.linspace(hover, grip, n)) + [grip] * n, dt)
    assert sum(e.activated for e in ev) - sum(e.restarted for e in ev) == 1 and ev[-1].active


@pytest.mark.parametrize("rate", [30.0, 90.0])
def test_a_hover_that_closes_onto_the_object_restarts_the_episode(rate):
    """A tripod settled at 57 mm (a pre-grasp pause) opens the gate; closing to 31 mm ends that
    episode as restarted (not released) and the gate opens again once settled; a grip that closes 8 mm
    further (below d_act / 1.3 only for a grip over 35 mm) stays one episode; restart_on_close off
    keeps the hover's episode."""
    dt = 1.0 / rate
    n = round(0.3 * rate)
    hover, grip = 0.057, 0.031
    for restart in (True, False):
        gate = TripodGate(GateConfig(t_on=0.1, t_off=0.1, v_settle=0.0, restart_on_close=restart))
        ev = _run(gate, [hover] * n + list(np.linspace(hover, grip, n)) + [grip] * n, dt)
        assert ev[n - 1].active
        ends = [e for e in ev if e.deactivated]
        if restart:
            assert len(ends) == 1 and ends[0].restarted and not ends[0].released
            assert sum(e.activated for e in ev) == 2 and ev[-1].active
            assert gate.restart_threshold() == pytest.approx(grip - 0.010)  # min(d/1.3, d − 10 mm)
        else:
            assert not ends and sum(e.activated for e in ev) == 1 and ev[-1].active
    gate = TripodGate(GateConfig(t_on=0.1, t_off=0.1, v_settle=0.0))
    ev = _run(gate, [0.036] * n + list(np.linspace(0.036, 0.028, n)) + [0.028] * n, dt)
    assert sum(e.activated for e in ev) == 1 and not any(e.deactivated for e in ev)


def test_release_threshold_is_relative_to_the_grip():
    gate = TripodGate(GateConfig(t_on=0.0, v_settle=0.0))
    gate.update(0.025, 0.02, 1 / 30)
    assert gate.release_threshold() == pytest.approx(0.035)  # small grip: +10 mm
    gate.reset()
    gate.update(0.050, 0.02, 1 / 30)
    assert gate.release_threshold() == pytest.approx(0.065)  # large grip: 1.3x
    # a grip held with 6 mm of jitter stays on
    rng = np.random.default_rng(0)
    assert all(gate.update(0.050 + d, 0.02, 1 / 30).active for d in rng.uniform(-0.006, 0.006, 200))


def test_release_parameters_are_checked():
    with pytest.raises(ConfigError, match="release_ratio"):
        GateConfig(release_ratio=0.9)
