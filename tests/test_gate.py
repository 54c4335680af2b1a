import pytest

from dextwist.errors import ConfigError
from dextwist.intent import GateConfig, TripodGate


def _run(gate, seq, dt):
    return [gate.update(d, 0.02 if d is not None else None, dt) for d in seq]


@pytest.mark.parametrize("rate", [30.0, 90.0])
def test_activation_and_release_take_the_same_time_at_any_rate(rate):
    cfg = GateConfig(d_on=0.06, d_off=0.08, t_on=0.1, t_off=0.1)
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
