"""Scripted tripod twisting of a virtual cap, with known truth (design §3.3–3.5).

Everything here is in the wrist frame of a *right* hand (see :mod:`dextwist.synth.skeleton`); a left
hand is generated as the mirror image by the caller (:func:`dextwist.synth.make_twist_recording`).

The cap (radius r, m) is fixed in the wrist frame: centre ``CAP_CENTER_MM`` × hand scale, about 3 cm
beyond the knuckle line and 5.5 cm out of the palm, its axis the palm normal (+z) tilted by
``axis_tilt_deg`` toward a random azimuth. The thumb, index and middle tips hold the rim at
180°, −35°, +35° (jittered by ~2° per grip) from a reference direction ``CAP_REF_YAW_DEG`` about the
axis; angles are counter-clockwise about the axis oriented along +palm normal (design §3.5).
In a grip the tips turn rigidly with the cap; the cap's accumulated angle is the truth. Grips are
centred on the nominal hold (``windup``: a grip of g starts at −g·windup), which keeps the tips
within ±(g/2 + jitter) of it, inside the skeleton's reach for r/scale in 12–28 mm, tilts up to 20°
and |g| up to 80° (checked in tests/test_synth.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dextwist.errors import InputError
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.synth.motion import DEG, hold, n_frames, ramp, rotation
from dextwist.synth.skeleton import FINGER_ORDER, HandSkeleton

CAP_CENTER_MM = np.array([125.0, -12.0, 55.0])  # right-hand wrist frame, at hand scale 1
CAP_REF_YAW_DEG = -10.0  # the 0° reference on the rim: +x turned by this about +z, then projected
TIP_ANGLES_DEG = {"thumb": 180.0, "index": -35.0, "middle": 35.0}
TRIPOD = TRIPOD_ROLES  # the tripod fingers, defined once in dextwist.geometry.tripod
OPEN_SPAN_M = 0.100  # released: the largest tripod distance opens to this × hand scale
LIFT_M = 0.004  # released tips also back off the rim plane by this × scale, toward the palm
# Released tips leave the rim outward, each along its radial direction turned in the cap plane by this
# (deg): the thumb toward the wrist and its own side, the index a little more distally.
RELEASE_TURN_DEG = {"thumb": 30.0, "index": 15.0, "middle": -5.0}
RELEASE_SHARE = {"thumb": 1.0, "index": 0.6, "middle": 0.6}  # relative lengths of the release moves

# Phase codes of ``truth_phase``.
PHASE_OPEN, PHASE_APPROACH, PHASE_CLOSE, PHASE_HOLD, PHASE_TWIST, PHASE_RELEASE, PHASE_RETURN = range(7)

# Joint-space poses (deg), rows thumb, index, middle, ring, little (see skeleton.FINGER_ORDER).
OPEN_POSE_DEG = np.array(
    [
        [-12.0, -5.0, 5.0, 5.0],
        [-6.0, 8.0, 10.0, 7.0],
        [0.0, 8.0, 10.0, 7.0],
        [5.0, 10.0, 12.0, 8.0],
        [10.0, 12.0, 12.0, 8.0],
    ]
)
RING_LITTLE_GRIP_DEG = np.array([[4.0, 45.0, 60.0, 40.0], [8.0, 50.0, 60.0, 40.0]])
GRIP_GUESS_DEG = {
    "thumb": (32.0, -8.0, 45.0, 42.0),
    "index": (-8.0, 15.0, 65.0, 43.0),
    "middle": (8.0, 15.0, 65.0, 43.0),
}


@dataclass(frozen=True)
class Cap:
    """The virtual cap in the (right-hand) wrist frame: centre (3,) m, unit axis (3,), rim radius m.

    ``e0``, ``e1`` (3,): in-plane unit vectors; a rim point at angle α is c + r (cos α e0 + sin α e1).
    """

    center: np.ndarray
    axis: np.ndarray
    e0: np.ndarray
    e1: np.ndarray
    radius: float

    def rim(self, angle: np.ndarray) -> np.ndarray:
        """(..., 3) rim points at angles (...,) rad."""
        a = np.asarray(angle, float)[..., None]
        return self.center + self.radius * (np.cos(a) * self.e0 + np.sin(a) * self.e1)

    def radial(self, angle: np.ndarray) -> np.ndarray:
        """(..., 3) outward unit vectors at angles (...,) rad."""
        a = np.asarray(angle, float)[..., None]
        return np.cos(a) * self.e0 + np.sin(a) * self.e1


def place_cap(scale: float, radius: float, tilt_deg: float, tilt_azimuth: float) -> Cap:
    """The cap for a hand of ``scale``: radius m, axis tilted by ``tilt_deg`` toward ``tilt_azimuth`` rad."""
    z = np.array([0.0, 0.0, 1.0])
    tilt_dir = np.array([np.cos(tilt_azimuth), np.sin(tilt_azimuth), 0.0])
    axis = rotation(tilt_dir, tilt_deg * DEG) @ z
    ref = rotation(z, CAP_REF_YAW_DEG * DEG) @ np.array([1.0, 0.0, 0.0])
    e0 = ref - axis * float(axis @ ref)
    e0 /= np.linalg.norm(e0)
    return Cap(CAP_CENTER_MM * scale * 1e-3, axis, e0, np.cross(axis, e0), float(radius))


def release_offsets(cap: Cap, base: np.ndarray, span: float, lift: float) -> np.ndarray:
    """(3, 3) wrist-frame offsets (m) of the released thumb, index, middle tips from their rim points.

    Outward along ``RELEASE_TURN_DEG``-turned radial directions at the nominal hold angles ``base``
    (3,) rad, by one length found so that the largest tripod distance becomes ``span`` m; plus
    ``lift`` m back off the rim plane (toward the palm).
    """
    dirs = cap.radial(base + np.array([RELEASE_TURN_DEG[f] for f in TRIPOD]) * DEG)
    dirs *= np.array([RELEASE_SHARE[f] for f in TRIPOD])[:, None]
    rim = cap.rim(base)
    lo, hi = 0.0, 4.0 * span
    for _ in range(50):
        m = 0.5 * (lo + hi)
        p = rim + m * dirs
        d = max(np.linalg.norm(p[i] - p[j]) for i, j in ((0, 1), (0, 2), (1, 2)))
        lo, hi = (m, hi) if d < span else (lo, m)
    return hi * dirs - lift * cap.axis


def grip_angles(
    rng: np.random.Generator, n_grips: int, grip_deg: tuple[float, float], direction: str
) -> np.ndarray:
    """(n_grips,) signed grip angles (rad): magnitudes uniform in ``grip_deg``, signs by ``direction``.

    ``mixed`` draws random signs and makes sure both occur when there are two grips or more.
    """
    if direction not in ("positive", "negative", "mixed"):
        raise InputError(f"direction must be 'positive', 'negative' or 'mixed', got {direction!r}")
    if n_grips < 1:
        raise InputError(f"n_grips must be at least 1, got {n_grips}")
    mag = rng.uniform(grip_deg[0], grip_deg[1], n_grips) * DEG
    if direction == "positive":
        sign = np.ones(n_grips)
    elif direction == "negative":
        sign = -np.ones(n_grips)
    else:
        sign = rng.choice([-1.0, 1.0], n_grips)
        if n_grips >= 2 and abs(sign.sum()) == n_grips:
            sign[rng.integers(n_grips)] *= -1.0
    return sign * mag


@dataclass
class TwistMotion:
    """A twist session in the right-hand wrist frame.

    q (T, 20) rad hand poses; theta (T,) rad cap angle; active (T,) bool tips on the rim;
    phase (T,) int8 (``PHASE_*``); grips (G,) rad signed grip angles; cap; tip_error (T, 3) m of
    thumb, index, middle against their targets (0 where the pose is interpolated in joint space);
    targets (T, 3, 3) m tip targets (NaN where interpolated in joint space); cap_pose (T, 4, 4) the
    pose of the cap's reference wrist frame in each frame's wrist frame (identity: a cap fixed to
    the hand); open_spans (G,) m the largest tripod distance of each release.
    """

    q: np.ndarray
    theta: np.ndarray
    active: np.ndarray
    phase: np.ndarray
    grips: np.ndarray
    cap: Cap
    tip_error: np.ndarray
    targets: np.ndarray
    cap_pose: np.ndarray | None = None
    open_spans: np.ndarray | None = None


def twist_session(
    rng: np.random.Generator,
    skeleton: HandSkeleton,
    rate: float,
    grips: np.ndarray,
    cap: Cap,
    windup: float = 0.5,
    twist_speed_dps: tuple[float, float] = (70.0, 140.0),
    *,
    open_span_m: tuple[float, float] | None = None,
    open_time_s: tuple[float, float] | None = None,
    cap_motion: Callable[[np.ndarray], np.ndarray] | None = None,
    hold_s: tuple[float, float] = (0.1, 0.3),
    advance_per_rad: float = 0.0,
) -> TwistMotion:
    """Script a twist session (see the module docstring) for the signed grip angles ``grips`` (rad).

    ``open_span_m``: the range (m, absolute) of the largest tripod distance each release opens to,
    drawn per release (default ``OPEN_SPAN_M`` × scale every time). ``open_time_s``: the range of
    the time (s) from leaving the rim to starting to close again in a re-grasp (release and return;
    default 0.25–0.35 s of release, then a return at up to 150°/s and a 0.05–0.25 s pause).
    ``cap_motion(phase)`` → (T, 4, 4): for a cap fixed in the world while the wrist moves, the pose
    of the reference wrist frame (where the cap is placed) in the wrist frame of each frame; the
    tips' targets follow it (``TwistMotion.cap_pose``). ``hold_s``: the range (s) of the hold after
    each twist, before the release (a key held open). ``advance_per_rad`` (m/rad): the cap
    moves along its axis by this times its angle (a bolt's head on its thread, :mod:`dextwist.synth.bolt`).
    """
    if skeleton.hand != "right":
        raise InputError("twist_session works in right-hand coordinates; mirror the result for a left hand")
    s = skeleton.scale
    base = np.array([TIP_ANGLES_DEG[f] for f in TRIPOD]) * DEG
    n_rel = len(grips)
    spans = np.full(n_rel, OPEN_SPAN_M * s) if open_span_m is None else rng.uniform(*open_span_m, n_rel)
    offsets_k = [release_offsets(cap, base, float(d), LIFT_M * s) for d in spans]

    def jitter() -> np.ndarray:
        return base + np.clip(rng.normal(0.0, 2.0, 3), -4.0, 4.0) * DEG

    # per-frame state: phi (hand angle about the axis), b (0 on the rim … 1 released), alpha (3,)
    phis: list[np.ndarray] = []
    bs: list[np.ndarray] = []
    alphas: list[np.ndarray] = []
    thetas: list[np.ndarray] = []
    phases: list[np.ndarray] = []

    rel_ids: list[np.ndarray] = []
    rel = [0]  # the release (index into spans) whose offsets the frames use

    def add(n: int, phi, b, alpha, theta, phase: int) -> None:
        rel_ids.append(np.full(n, rel[0], int))
        phis.append(np.broadcast_to(phi, (n,)).astype(float))
        bs.append(np.broadcast_to(b, (n,)).astype(float))
        alphas.append(np.broadcast_to(alpha, (n, 3)).astype(float))
        thetas.append(np.broadcast_to(theta, (n,)).astype(float))
        phases.append(np.full(n, phase, np.int8))

    def dur(lo: float, hi: float) -> int:
        return n_frames(rng.uniform(lo, hi), rate)

    theta = 0.0
    alpha = jitter()
    phi = -windup * grips[0]
    n_open0, n_app = dur(0.4, 0.8), dur(0.6, 0.8)
    add(n_open0, phi, 1.0, alpha, theta, PHASE_OPEN)  # joint space (open hand)
    add(n_app, phi, 1.0, alpha, theta, PHASE_APPROACH)  # joint space, last frame = pre-grasp
    for k, g in enumerate(grips):
        rel[0] = max(k - 1, 0)  # a close comes from the previous release's opening (the first: the 1st)
        n = dur(0.35, 0.45)
        add(n, phi, 1.0 - ramp(0.0, 1.0, n), alpha, theta, PHASE_CLOSE)
        phases[-1][-1] = PHASE_HOLD  # the frame the tips reach the rim
        add(dur(0.1, 0.3), phi, 0.0, alpha, theta, PHASE_HOLD)
        n = n_frames(max(0.35, abs(g) / (rng.uniform(*twist_speed_dps) * DEG)), rate)
        add(n, phi + ramp(0.0, g, n), 0.0, alpha, theta + ramp(0.0, g, n), PHASE_TWIST)
        phi, theta = phi + g, theta + g
        add(dur(*hold_s), phi, 0.0, alpha, theta, PHASE_HOLD)
        rel[0] = k  # the release, its return and the next close: this opening
        t_open = rng.uniform(*open_time_s) if open_time_s is not None else None
        n = dur(0.25, 0.35) if t_open is None else n_frames(0.45 * t_open, rate)
        add(n, phi, ramp(0.0, 1.0, n), alpha, theta, PHASE_RELEASE)
        if k + 1 < len(grips):
            phi_next, alpha_next = -windup * grips[k + 1], jitter()
            if t_open is None:
                n = n_frames(max(0.3, abs(phi_next - phi) / (150 * DEG)), rate)
                n_pause = dur(0.05, 0.25)
            else:
                n = n_frames(0.4 * t_open, rate)
                n_pause = n_frames(0.15 * t_open, rate)
            add(n, ramp(phi, phi_next, n), 1.0, ramp(alpha, alpha_next, n), theta, PHASE_RETURN)
            phi, alpha = phi_next, alpha_next
            add(n_pause, phi, 1.0, alpha, theta, PHASE_RETURN)
    n_back, n_end = dur(0.6, 0.8), dur(0.4, 0.7)
    add(n_back, phi, 1.0, alpha, theta, PHASE_OPEN)
    add(n_end, phi, 1.0, alpha, theta, PHASE_OPEN)

    phi_t, b_t, alpha_t = np.concatenate(phis), np.concatenate(bs), np.concatenate(alphas)
    theta_t, phase_t = np.concatenate(thetas), np.concatenate(phases)
    rel_t = np.concatenate(rel_ids)
    T = len(phi_t)
    i0 = n_open0 + n_app - 1  # first Cartesian frame (the pre-grasp)
    i1 = T - n_back - n_end  # one past the last Cartesian frame
    cart = np.zeros(T, bool)
    cart[i0:i1] = True

    # tip targets: rim points turned with the hand angle, plus the release offsets
    targets = np.full((T, 3, 3), np.nan)
    ang = phi_t[cart, None] + alpha_t[cart]  # (Tc, 3)
    offsets = np.array(offsets_k)[rel_t[cart]]  # (Tc, 3, 3)
    targets[cart] = cap.rim(ang) + b_t[cart, None, None] * offsets
    if advance_per_rad:  # a head advancing on its thread: the rim moves along the axis with the angle
        targets[cart] += (advance_per_rad * theta_t[cart])[:, None, None] * cap.axis
    on_rim = cart & (b_t == 0.0)
    cap_pose = np.tile(np.eye(4), (T, 1, 1)) if cap_motion is None else np.asarray(cap_motion(phase_t))
    if cap_motion is not None:  # the cap stays in the world: its targets move with the wrist
        R, p = cap_pose[cart, :3, :3], cap_pose[cart, :3, 3]
        targets[cart] = np.einsum("tij,tkj->tki", R, targets[cart]) + p[:, None, :]

    q = np.zeros((T, 20))
    err = np.zeros((T, 3))
    for k, f in enumerate(TRIPOD):
        j = FINGER_ORDER.index(f)
        qf, e = skeleton.solve_tip_path(
            f, targets[cart, k], np.array(GRIP_GUESS_DEG[f]) * DEG, tol=np.where(on_rim[cart], 5e-5, np.inf)
        )
        q[cart, 4 * j : 4 * j + 4] = qf
        err[cart, k] = e
    q_open = OPEN_POSE_DEG.reshape(-1) * DEG
    q_ring_little = RING_LITTLE_GRIP_DEG.reshape(-1) * DEG + rng.normal(0.0, 3.0 * DEG, 8)
    q[cart, 12:] = q_ring_little
    q_pre, q_last = q[i0].copy(), q[i1 - 1].copy()
    q_pre[12:] = q_last[12:] = q_ring_little
    q[:n_open0] = hold(q_open, n_open0)
    q[n_open0 : i0 + 1] = ramp(q_open, q_pre, n_app)
    q[i1 : i1 + n_back] = ramp(q_last, q_open, n_back)
    q[i1 + n_back :] = hold(q_open, n_end)
    active = on_rim & np.isin(phase_t, (PHASE_HOLD, PHASE_TWIST))
    return TwistMotion(
        q, theta_t, active, phase_t, np.asarray(grips, float), cap, err, targets, cap_pose, spans
    )
