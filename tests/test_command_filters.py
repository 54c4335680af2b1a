"""The command stage's filters: glitch frames flagged, joint commands smoothed within velocity limits."""

from __future__ import annotations

import numpy as np
import pytest

from dextwist.errors import ConfigError
from dextwist.intent.filters import CommandConfig, CommandFilter, GlitchGuard


@pytest.mark.parametrize("rate", [30.0, 90.0])
def test_glitch_guard_flags_single_jumps_not_noise_or_fast_motion(rate):
    rng = np.random.default_rng(0)
    t = np.arange(int(4 * rate)) / rate
    # a hand waving at 2 Hz by ±8 cm (1 m/s, 13 m/s² at the tips) with 2 mm of tracking noise
    base = np.array([[0.3, 0.0, 1.1], [0.32, 0.02, 1.1], [0.33, -0.02, 1.1]])
    wave = 0.08 * np.sin(2 * np.pi * 2.0 * t)[:, None, None] * np.array([0.0, 1.0, 0.0])
    P = base + wave + rng.normal(0.0, 0.002, (len(t), 3, 3))
    P = np.concatenate([P, 0.7 * wave[:, :1] + np.array([0.2, 0.0, 1.1])], axis=1)  # the palm
    jumps = {len(t) // 3: 0.035, 2 * len(t) // 3: 0.08}
    for k, d in jumps.items():
        P[k, 1] += d * np.array([0.6, 0.0, 0.8])
    g = GlitchGuard(0.03, 1, anchor=True)
    flagged = [k for k in range(len(t)) if g.is_glitch(P[k], t[k])]
    assert flagged == sorted(jumps)


def test_glitch_guard_takes_a_jump_that_stays_as_real():
    g = GlitchGuard(0.03, 1)
    P = np.zeros((2, 3))
    t = 0.0
    for _ in range(5):
        assert not g.is_glitch(P, t)
        t += 1 / 30
    P = P + np.array([0.05, 0.0, 0.0])
    assert g.is_glitch(P, t)
    assert not g.is_glitch(P, t + 1 / 30) and not g.is_glitch(P, t + 2 / 30)


def test_command_filter_keeps_every_joint_within_its_velocity_limit():
    v = np.array([7.0, 2.0])
    f = CommandFilter(CommandConfig(), v, np.full(2, -3.0), np.full(2, 3.0))
    f.reset(np.zeros(2))
    rng = np.random.default_rng(1)
    t, q_prev = 0.0, np.zeros(2)
    for _ in range(300):
        t += 1 / 90
        q = f(rng.normal(0.0, 1.0, 2), t)  # wild proposals
        assert np.all(np.abs(q - q_prev) <= v / 90 + 1e-12) and np.all(np.abs(q) <= 3.0)
        q_prev = q
    f.hold(t + 1 / 90)  # a held frame: the next one is one frame later again
    q = f(np.full(2, 3.0), t + 2 / 90)
    assert np.all(np.abs(q - q_prev) <= v / 90 + 1e-12)


def test_command_filter_follows_a_smooth_command_closely():
    f = CommandFilter(CommandConfig(), np.full(1, 7.0), np.full(1, -3.0), np.full(1, 3.0))
    t = np.arange(90) / 30.0
    target = 0.5 * np.sin(2 * np.pi * 0.5 * t)  # 1.6 rad/s peak
    out = np.array([f(np.array([x]), s)[0] for x, s in zip(target, t)])
    assert np.abs(out - target).max() < 0.05


def test_command_config_is_checked():
    with pytest.raises(ConfigError):
        CommandConfig(rate_limit=-1.0)


@pytest.mark.parametrize("what", ["whole hand", "thumb tip"])
def test_a_stream_starting_unusable_ramps_from_the_held_pose(what):
    """A stream whose first frames are held (NaN keypoints) sends the neutral pose for them; its
    first usable frame is rate-limited from there (it jumped 0.9 rad in one 33 ms frame, 27 rad/s
    against 7 rad/s)."""
    from dextwist.evaluation.metrics import velocity_over
    from dextwist.evaluation.runner import run_recording
    from dextwist.pipeline.config import load_config
    from dextwist.pipeline.retargeter import Retargeter
    from dextwist.recording import recording_from_arrays
    from dextwist.synth.world import make_world_twist_recording

    data = make_world_twist_recording(3, n_grips=1).to_arrays()
    kp = data["keypoints"].copy()
    tip = ... if what == "whole hand" else 4  # avp25 and mano21 both put the thumb tip at 4
    kp[:3, tip] = np.nan
    rec = recording_from_arrays({**data, "keypoints": kp})
    rt = Retargeter(load_config("default"))
    res = run_recording(rt, rec)
    assert res["held"][:3].all() and not res["held"][3:10].all()
    assert np.allclose(res["q"][:3], rt.hand.neutral())
    assert not velocity_over(res).any()


@pytest.mark.parametrize("key, value", [("rate_limit", -1.0), ("beta", -0.1), ("d_cutoff", 0.0)])
def test_a_bad_command_value_is_named_with_its_key(key, value):
    with pytest.raises(ConfigError, match=rf"command\.{key} must be .*, got {value}"):
        CommandConfig(**{key: value})
