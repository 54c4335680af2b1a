"""Tests of the synthetic hand-motion generator (dextwist.synth)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dextwist.human.layouts import get_layout
from dextwist.human.palm import palm_frame
from dextwist.recording import load_recording, save_recording
from dextwist.synth import (
    gesture_motion,
    make_gesture_recording,
    make_twist_recording,
    standard_suite,
    suite_params,
    twist_motion,
    write_suite,
)
from dextwist.synth.gestures import GESTURE_CODE, GESTURES
from dextwist.synth.noise import GLITCH_CONFIDENCE, NoiseModel, apply_noise
from dextwist.synth.scripts import PHASE_RETURN, TIP_ANGLES_DEG, TRIPOD, place_cap
from dextwist.synth.skeleton import BONES_MM, DIP_PER_PIP, FINGER_ORDER, MIRROR, HandSkeleton, default_pose

DEG = np.pi / 180.0
AVP = get_layout("avp25")
TIPS = [AVP.tips[f] for f in TRIPOD]


def _in_palm(rec) -> np.ndarray:
    """(T, J, 3) keypoints in the palm frame of each frame."""
    out = np.empty_like(rec.keypoints)
    for t in range(len(rec)):
        T = palm_frame(rec.keypoints[t], rec.layout, rec.hand)
        out[t] = (rec.keypoints[t] - T[:3, 3]) @ T[:3, :3]
    return out


def _pair_distances(tips: np.ndarray) -> np.ndarray:
    """(T, 3) thumb–index, thumb–middle, index–middle distances from tips (T, 3, 3)."""
    return np.stack([np.linalg.norm(tips[:, i] - tips[:, j], axis=1) for i, j in ((0, 1), (0, 2), (1, 2))], 1)


def _tool_frame(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tool frame R_T (3, 3) and normal a (3,) of tips (3, 3) in the palm frame, a · z_P ≥ 0 (§3.3)."""
    c = p.mean(0)
    a = np.cross(p[1] - p[0], p[2] - p[0])
    a = a / np.linalg.norm(a) * np.sign(a[2])
    x = p[0] - c - a * ((p[0] - c) @ a)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(a, x), a]), a


def _episodes(active: np.ndarray) -> list[np.ndarray]:
    edges = np.diff(np.concatenate([[0], active.astype(int), [0]]))
    return [
        np.arange(a, b) for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True)
    ]


@pytest.fixture(scope="module")
def twists() -> dict[str, object]:
    return {
        "right": make_twist_recording(
            1, hand="right", hand_scale=0.85, direction="mixed", axis_tilt_deg=20.0
        ),
        "left": make_twist_recording(2, hand="left", hand_scale=1.15, direction="positive", cap_radius=0.024),
    }


# ---- skeleton ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("layout", ["avp25", "avp27", "mano21"])
def test_bone_lengths_exact_in_every_frame(layout: str) -> None:
    for rec in (
        make_twist_recording(3, hand="left", hand_scale=1.15, layout=layout),
        make_gesture_recording(4, hand_scale=0.85, layout=layout, duration=6.0),
    ):
        kp = rec.keypoints
        for a, b in rec.layout.bones():
            L = np.linalg.norm(kp[:, a] - kp[:, b], axis=1)
            assert np.ptp(L) < 1e-9, (layout, a, b)
    # avp25 bones are exactly the ARKit table × scale
    rec = make_twist_recording(3, hand_scale=1.15)
    lay = rec.layout
    for f in FINGER_ORDER:
        chain = lay.chains[f]
        L = [
            np.linalg.norm(rec.keypoints[:, i] - rec.keypoints[:, j], axis=1)
            for i, j in itertools.pairwise(chain)
        ]
        np.testing.assert_allclose(
            np.array(L).T, np.tile(np.array(BONES_MM[f]) * 1.15e-3, (len(rec), 1)), atol=1e-12
        )


@pytest.mark.parametrize("hand", ["right", "left"])
def test_palm_frame_as_designed(hand: str) -> None:
    sk = HandSkeleton(1.0, hand)
    q = default_pose().reshape(-1)
    kp = sk.keypoints(q)
    T = palm_frame(kp, AVP, hand)
    x, y, z = T[:3, 0], T[:3, 1], T[:3, 2]
    assert np.allclose(T[:3, 3], 0.0)  # origin at the wrist = wrist frame origin
    np.testing.assert_allclose(x, kp[6] / np.linalg.norm(kp[6]))  # toward the index knuckle
    assert x[0] > 0.95 and z[2] > 0.98  # along the fingers, normal ≈ wrist +z for both hands
    assert np.isclose(np.linalg.det(T[:3, :3]), 1.0)
    # y = z × x: toward the little finger on a right hand; on a left hand (x, z mirrored) toward the thumb
    side = 1.0 if hand == "right" else -1.0
    assert (
        side * (kp[21] @ y) > 0.03 and side * (kp[AVP.tips["thumb"]] @ y) < -0.03 and side * (kp[1] @ y) < 0
    )
    # z out of the palm, the side the fingers curl toward: flexing a straight finger moves its tip to +z
    q_straight = np.zeros((5, 4))
    q_flexed = q_straight.copy()
    q_flexed[1:, 1] = 30 * DEG
    for f in FINGER_ORDER[1:]:
        delta = (
            sk.keypoints(q_flexed.reshape(-1))[AVP.tips[f]]
            - sk.keypoints(q_straight.reshape(-1))[AVP.tips[f]]
        )
        assert delta @ z > 0.02
    # the left hand is the mirror image of the right
    if hand == "left":
        kp_r = HandSkeleton(1.0, "right").keypoints(q)
        np.testing.assert_allclose(kp, kp_r @ MIRROR)
        T_r = palm_frame(kp_r, AVP, "right")
        np.testing.assert_allclose(x, MIRROR @ T_r[:3, 0], atol=1e-12)
        np.testing.assert_allclose(z, MIRROR @ T_r[:3, 2], atol=1e-12)
        np.testing.assert_allclose(y, -(MIRROR @ T_r[:3, 1]), atol=1e-12)


def test_palm_faces_down_in_the_world(twists) -> None:
    for rec in twists.values():
        z_world = [palm_frame(k, rec.layout, rec.hand)[2, 2] for k in rec.keypoints[::10]]
        assert max(z_world) < -0.8
        assert rec.keypoints[..., 2].min() > 1.0 and rec.keypoints[..., 2].max() < 1.2
        # wrist keypoint = wrist pose; the pose is a rotation
        np.testing.assert_allclose(rec.keypoints[:, 0], rec.wrist[:, :3, 3], atol=1e-12)
        R = rec.wrist[:, :3, :3]
        np.testing.assert_allclose(R @ R.transpose(0, 2, 1), np.tile(np.eye(3), (len(rec), 1, 1)), atol=1e-9)


def test_fingertip_ik_reaches_within_half_a_millimetre() -> None:
    rng = np.random.default_rng(0)
    sk = HandSkeleton(1.0, "left")
    for f in FINGER_ORDER:
        lim = sk.chains[f].limits
        q = rng.uniform(lim[:, 0] + 0.1, lim[:, 1] - 0.1, (8, 4))
        if f != "thumb":
            q[:, 3] = DIP_PER_PIP * q[:, 2]
        targets = sk.tip(f, q)
        q0 = None
        for p in targets:
            qs, err = sk.solve_tip(f, p, q0)
            assert err < 0.5e-3
            assert np.all(qs >= lim[:, 0] - 1e-9) and np.all(qs <= lim[:, 1] + 1e-9)
            np.testing.assert_allclose(sk.tip(f, qs), p, atol=0.5e-3)
            q0 = qs


@pytest.mark.parametrize("scale", [0.85, 1.0, 1.15])
def test_cap_is_reachable_for_every_size(scale: float) -> None:
    """The rim holds through ±45° about the nominal hold (grips up to 80° centred, jitter 4°)."""
    sk = HandSkeleton(scale, "right")
    phis = np.concatenate([np.linspace(0, 45, 16), np.linspace(45, -45, 31)]) * DEG
    for radius in (0.014, 0.024):
        for tilt, az in ((0.0, 0.0), (20.0, 0.0), (20.0, 0.5 * np.pi), (20.0, np.pi), (20.0, 1.5 * np.pi)):
            cap = place_cap(scale, radius, tilt, az)
            for f in TRIPOD:
                _, err = sk.solve_tip_path(f, cap.rim(TIP_ANGLES_DEG[f] * DEG + phis))
                assert err.max() < 0.5e-3, (scale, radius, tilt, az, f)


# ---- twist sessions ------------------------------------------------------------------------------------


@pytest.mark.parametrize("hand", ["right", "left"])
def test_tips_on_rim_during_grips(hand: str) -> None:
    kw = dict(hand=hand, hand_scale=0.85, cap_radius=0.02, axis_tilt_deg=15.0)
    m, _ = twist_motion(5, **kw)
    rec = make_twist_recording(5, **kw)
    kp = HandSkeleton(0.85, "right").keypoints(m.q)  # right-hand coordinates of the generator
    tips = kp[:, TIPS] - m.cap.center
    axial = tips @ m.cap.axis
    radial = np.linalg.norm(tips - axial[..., None] * m.cap.axis, axis=-1)
    act = rec.truth["truth_active"]
    np.testing.assert_array_equal(act, m.active)
    assert np.abs(axial[act]).max() < 0.5e-3 and np.abs(radial[act] - 0.02).max() < 0.5e-3
    assert np.abs(radial[~act] - 0.02).max() > 0.01  # released tips are well off the rim


@pytest.mark.parametrize("hand", ["right", "left"])
def test_rigid_rotation_between_grip_frames_equals_truth(twists, hand: str) -> None:
    rec = twists[hand]
    tips = _in_palm(rec)[:, TIPS]
    theta, axis = rec.truth["truth_theta"], rec.truth["truth_axis_in_palm"]
    episodes = _episodes(rec.truth["truth_active"])
    assert len(episodes) == 4
    for ep in episodes:
        i, j = ep[0], ep[-1]
        A, B = tips[i] - tips[i].mean(0), tips[j] - tips[j].mean(0)
        U, _, Vt = np.linalg.svd(B.T @ A)
        R = U @ np.diag([1, 1, np.linalg.det(U @ Vt)]) @ Vt  # B ≈ R A
        np.testing.assert_allclose(R @ A.T, B.T, atol=1e-6)  # rigid
        rv = Rotation.from_matrix(R).as_rotvec()
        assert abs(rv @ axis[i] - (theta[j] - theta[i])) < 0.1 * DEG
        assert np.linalg.norm(rv - (rv @ axis[i]) * axis[i]) < 0.1 * DEG  # about the cap axis
        # the tripod normal of design §3.3 (flipped onto +z_P) is the cap axis
        a = np.cross(tips[i, 1] - tips[i, 0], tips[i, 2] - tips[i, 0])
        a = a / np.linalg.norm(a) * np.sign(a[2])
        assert np.arccos(min(1.0, a @ axis[i])) < 0.5 * DEG
        assert axis[i, 2] > np.cos(21 * DEG)
    # design §3.5 done independently: tool-frame increments about the tripod normal, summed over the
    # grips, give the truth (sign convention included, for both hands)
    est = 0.0
    for ep in episodes:
        for t0, t1 in itertools.pairwise(ep):
            (R0, _), (R1, a1) = _tool_frame(tips[t0]), _tool_frame(tips[t1])
            est += a1 @ Rotation.from_matrix(R1 @ R0.T).as_rotvec()
    assert abs(est - theta[-1]) < 1e-6


def test_truth_ratchets_and_follows_direction() -> None:
    for direction, sign in (("positive", 1), ("negative", -1), ("mixed", 0)):
        for hand in ("right", "left"):
            rec = make_twist_recording(7, hand=hand, direction=direction, n_grips=5, grip_deg=(30.0, 70.0))
            th, act = rec.truth["truth_theta"], rec.truth["truth_active"]
            assert th[0] == 0.0
            both = act[1:] & act[:-1]
            np.testing.assert_array_equal(np.diff(th)[~both], 0.0)  # constant unless gripped
            steps = [th[ep[-1]] - th[ep[0]] for ep in _episodes(act)]
            assert len(steps) == 5
            assert all(30 * DEG - 1e-9 <= abs(s) <= 70 * DEG + 1e-9 for s in steps)
            if sign:
                assert all(np.sign(s) == sign for s in steps)
            else:
                assert {np.sign(s) for s in steps} == {-1.0, 1.0}


def test_tripod_distances_grip_and_release() -> None:
    for p in suite_params("twist", n=6):
        s = p["hand_scale"]
        m, _ = twist_motion(**{k: v for k, v in p.items() if k != "hand"}, hand=p["hand"])
        d = _pair_distances(HandSkeleton(s, "right").keypoints(m.q)[:, TIPS]).max(axis=1)
        assert d[m.phase == PHASE_RETURN].min() > 0.08 * s, p
        assert d[m.active].max() < 0.055 * s, p


def test_rates_and_layouts() -> None:
    r30 = make_twist_recording(9, rate=30.0)
    r90 = make_twist_recording(9, rate=90.0, layout="mano21")
    np.testing.assert_allclose(np.diff(r90.timestamps), 1 / 90.0)
    assert r90.timestamps[0] == 0.0 and abs(r90.timestamps[-1] - r30.timestamps[-1]) < 0.2
    assert r90.keypoints.shape[1:] == (21, 3)
    np.testing.assert_allclose(r90.truth["truth_theta"][-1], r30.truth["truth_theta"][-1])
    r27 = make_twist_recording(9, layout="avp27")
    np.testing.assert_allclose(r27.keypoints[:, :25], r30.keypoints)
    behind = [(r27.keypoints[t, 26] - r27.wrist[t, :3, 3]) @ r27.wrist[t, :3, 0] for t in range(len(r27))]
    assert max(behind) < -0.2  # the forearm lies behind the wrist


# ---- gestures ------------------------------------------------------------------------------------------


def test_gestures_never_make_a_tripod() -> None:
    seen_close = 0
    for seed, hand, scale in ((0, "right", 0.85), (1, "left", 1.0), (2, "right", 1.15)):
        rec = make_gesture_recording(seed, hand=hand, hand_scale=scale, duration=15.0)
        assert not rec.truth["truth_active"].any() and not rec.truth["truth_theta"].any()
        assert set(np.unique(rec.truth["truth_gesture"])) == set(GESTURE_CODE.values())
        tips = rec.keypoints[:, TIPS]
        d = _pair_distances(tips)
        area = 0.5 * np.linalg.norm(np.cross(tips[:, 1] - tips[:, 0], tips[:, 2] - tips[:, 0]), axis=1)
        close = d.max(axis=1) < 0.05
        collapsed = (d.min(axis=1) < 0.005) | (area < 1e-5)
        run = longest = 0
        for bad in close & ~collapsed:
            run = run + 1 if bad else 0
            longest = max(longest, run)
        assert longest <= 2
        # the fist really brings the three tips together (so the check above bites)
        fist = rec.truth["truth_gesture"] == GESTURE_CODE["fist"]
        assert (close & fist).sum() >= 5
        seen_close += close.sum()
        # the pinch: thumb and index meet, the middle stays away
        pinch = rec.truth["truth_gesture"] == GESTURE_CODE["pinch"]
        assert d[pinch, 0].min() < 0.01 and d[pinch & (d[:, 0] < 0.01), 2].min() > 0.04
    assert seen_close > 0


def test_gesture_duration_and_determinism() -> None:
    m, _ = gesture_motion(3, duration=8.0)
    assert len(m.q) == 240
    assert len(set(np.unique(m.gesture)) - {0}) >= 2
    a, b = make_gesture_recording(3, noise_mm=1.0), make_gesture_recording(3, noise_mm=1.0)
    np.testing.assert_array_equal(a.keypoints, b.keypoints)
    assert len(GESTURES) == 5


# ---- noise ---------------------------------------------------------------------------------------------


def test_noise_deterministic_and_independent_of_the_motion() -> None:
    kw = dict(noise_mm=2.0, dropout=0.05, glitch_rate=0.02)
    a, b = make_twist_recording(11, **kw), make_twist_recording(11, **kw)
    np.testing.assert_array_equal(a.keypoints, b.keypoints)
    np.testing.assert_array_equal(a.confidence, b.confidence)
    c = make_twist_recording(12, **kw)
    assert len(c) != len(a) or not np.allclose(np.nan_to_num(c.keypoints), np.nan_to_num(a.keypoints))
    clean = make_twist_recording(11)
    np.testing.assert_array_equal(clean.truth["truth_theta"], a.truth["truth_theta"])
    assert np.all(clean.confidence == 1.0) and np.isfinite(clean.keypoints).all()
    only_noise = make_twist_recording(11, noise_mm=2.0)
    res = (only_noise.keypoints - clean.keypoints).reshape(-1)
    assert abs(res.std() / 2e-3 - 1) < 0.05 and abs(res.mean()) < 1e-4
    # the same noise draws whether or not dropout/glitches are on (kept keypoints, no glitch)
    ok = (a.confidence == 1.0)[..., None] & np.ones(3, bool)
    np.testing.assert_array_equal(a.keypoints[ok], only_noise.keypoints[ok])


def test_dropout_and_glitch_statistics() -> None:
    T, J = 40000, AVP.n
    clean = np.random.default_rng(0).normal(size=(T, J, 3))
    model = NoiseModel(noise_mm=0.0, dropout=0.1, glitch_rate=0.02, burst_mean=2.0)
    kp, conf, ev = apply_noise(clean, AVP, model, seed=3)
    kp2, conf2, _ = apply_noise(clean, AVP, model, seed=3)
    np.testing.assert_array_equal(kp, kp2)
    np.testing.assert_array_equal(conf, conf2)
    assert abs(ev.dropped.mean() - 0.1) < 0.01
    starts = ev.dropped & ~np.concatenate([[False], ev.dropped[:-1]])
    assert 1.7 < ev.dropped.sum() / starts.sum() < 2.3  # short bursts, mean ≈ 2 frames
    assert 0.4 < ev.tips_only[ev.dropped].mean() < 0.6
    tip_idx = list(AVP.tips.values())
    full = ev.dropped & ~ev.tips_only
    assert np.isnan(kp[full]).all() and (conf[full] == 0).all()
    assert np.isnan(kp[ev.tips_only][:, tip_idx]).all()
    others = np.setdiff1d(np.arange(J), tip_idx)
    assert np.isfinite(kp[ev.tips_only][:, others]).all() and (conf[ev.tips_only][:, others] == 1).all()
    assert np.isfinite(kp[~ev.dropped]).all()
    # glitches: one tripod tip per frame, 3–8 cm, for a single frame, low confidence
    g = ev.glitch >= 0
    kept = ~ev.dropped
    assert abs(g[kept].mean() - 0.02) < 0.004
    jump = np.linalg.norm(kp - clean, axis=-1)
    rows = np.flatnonzero(g)
    assert set(np.unique(ev.glitch[rows])) <= {AVP.tips[f] for f in TRIPOD}
    jj = jump[rows, ev.glitch[rows]]
    assert jj.min() >= 0.03 - 1e-12 and jj.max() <= 0.08 + 1e-12
    assert (conf[rows, ev.glitch[rows]] == GLITCH_CONFIDENCE).all()
    clean_rows = kept & ~g
    assert np.allclose(jump[clean_rows], 0.0)
    # Gaussian noise: σ as specified
    kp_n, _, _ = apply_noise(clean[:2000], AVP, NoiseModel(noise_mm=3.0), seed=1)
    assert abs((kp_n - clean[:2000]).std() / 3e-3 - 1) < 0.02


# ---- suites and files ----------------------------------------------------------------------------------


def test_suite_spans_the_parameters() -> None:
    ps = suite_params("twist", n=20)
    assert {p["hand_scale"] for p in ps} == {0.85, 1.0, 1.15}
    assert {p["direction"] for p in ps} == {"positive", "negative", "mixed"}
    assert {(p["hand_scale"], p["direction"]) for p in ps} >= {
        (s, d) for s in (0.85, 1.0, 1.15) for d in ("positive", "negative", "mixed")
    }
    assert len({p["cap_radius"] for p in ps}) >= 5 and len({p["axis_tilt_deg"] for p in ps}) >= 4
    assert {p["hand"] for p in ps} == {"right"}
    assert {p["hand"] for p in suite_params("twist", n=4, hands=("right", "left"))} == {"right", "left"}
    assert all(p["noise_mm"] == 2.0 for p in suite_params("twist", n=3, noise_mm=2.0))
    assert all(p["cap_radius"] <= 0.018 for p in ps if p["hand_scale"] == 0.85)
    a = standard_suite("gesture", n=2, duration=4.0)
    b = standard_suite("gesture", n=2, duration=4.0)
    assert all(np.array_equal(x.keypoints, y.keypoints) for x, y in zip(a, b, strict=True))


def test_written_recordings_round_trip(tmp_path) -> None:
    paths = write_suite(tmp_path, "twist", n=2, noise_mm=1.0, dropout=0.05, hands=("right", "left"))
    assert [p.name for p in paths] == ["twist_000_right.npz", "twist_001_left.npz"]
    recs = standard_suite("twist", n=2, noise_mm=1.0, dropout=0.05, hands=("right", "left"))
    for path, rec in zip(paths, recs, strict=True):
        back = load_recording(path)
        assert back.hand == rec.hand and back.layout.name == "avp25" and back.frame == "world"
        np.testing.assert_array_equal(back.keypoints, rec.keypoints)
        np.testing.assert_array_equal(back.wrist, rec.wrist)
        np.testing.assert_array_equal(back.confidence, rec.confidence)
        np.testing.assert_array_equal(back.timestamps, rec.timestamps)
        assert set(back.truth) == set(rec.truth) >= {"truth_theta", "truth_active", "truth_axis_in_palm"}
        for k in rec.truth:
            np.testing.assert_array_equal(back.truth[k], rec.truth[k])
        assert back.truth["truth_active"].dtype == bool
    g = make_gesture_recording(0, duration=3.0, layout="mano21")
    back = load_recording(save_recording(tmp_path / "g.npz", g))
    np.testing.assert_array_equal(back.keypoints, g.keypoints)
    assert np.isnan(back.truth["truth_axis_in_palm"]).all()
