"""A synthetic human hand with the ARKit skeleton (design §3.1): forward and fingertip inverse kinematics.

Wrist frame {W} (the frame of every position in this module), right hand:
origin at the wrist keypoint; +x from the wrist along the middle finger's metacarpal (the middle
knuckle lies exactly on +x); +z normal to the palm, out of the palm side (the side the fingers curl
toward); +y = z × x, toward the little finger. A left hand is the mirror image through the x–z plane
(keypoints y → −y): its +x and +z mean the same, and its +y points toward the thumb. Both frames are
right-handed. Units: metres and radians (the bone table is in mm at hand scale 1).

Joint angles of a hand pose are an array (..., 20) = 5 fingers × 4 (see :data:`FINGER_ORDER`):
thumb (CMC abduction, CMC flexion, MCP, IP); index, middle, ring, little (MCP abduction, MCP flexion,
PIP, DIP). Abduction turns about the finger's palm normal (+ toward the little finger, in right-hand
coordinates); flexions curl toward +z. The palm (wrist→metacarpal→knuckle bones) is rigid.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from dextwist.errors import InputError
from dextwist.human.layouts import get_layout

FINGER_ORDER: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
N_JOINTS = 20
MIRROR = np.diag([1.0, -1.0, 1.0])  # right-hand wrist coordinates ↔ left-hand wrist coordinates

#: ARKit bone lengths (mm), successive bones from the wrist (design §3.1).
BONES_MM: dict[str, tuple[float, ...]] = {
    "thumb": (32.1, 52.7, 32.1, 29.6),
    "index": (29.9, 69.9, 43.9, 24.4, 22.3),
    "middle": (26.9, 65.1, 49.7, 29.0, 22.9),
    "ring": (28.0, 62.9, 42.3, 27.1, 22.1),
    "little": (34.9, 54.4, 33.8, 19.4, 20.3),
}

# Palm layout (right hand, mm at scale 1): direction wrist→metacarpal point, and the knuckle's (y, z);
# the knuckle's x follows from the metacarpal bone length. Knuckles span 65 mm (index y −25 … little
# y +40), with a slight palmar arch (z > 0 at the sides).
_META_DIR = {
    "index": (28.5, -9.0, 0.0),
    "middle": (1.0, 0.0, 0.0),
    "ring": (26.8, 8.0, 1.0),
    "little": (31.0, 16.0, 2.0),
}
_KNUCKLE_YZ = {"index": (-25.0, 3.0), "middle": (0.0, 0.0), "ring": (21.0, 3.0), "little": (40.0, 8.0)}
# Direction of each finger at zero abduction, in the palm plane (deg about +z from +x): the fingers
# fan slightly, unlike the strongly diverging metacarpals.
_FINGER_YAW_DEG = {"index": -4.0, "middle": 0.0, "ring": 5.0, "little": 11.0}
# Thumb: the CMC (ARKit thumbKnuckle) beside the index side of the palm, a little palmar; the thumb's
# base frame: x_b its metacarpal at zero angles, z_b the side it curls toward.
_THUMB_CMC_DIR = (22.0, -20.0, 12.0)
_THUMB_XB = (0.72, -0.62, 0.30)
_THUMB_ZB = (0.0, 0.55, 0.83)

DEG = np.pi / 180.0
#: Joint limits (rad), (lower, upper) per angle of each finger (abd, flex1, flex2, flex3).
LIMITS: dict[str, np.ndarray] = {
    "thumb": np.array([[-50, 50], [-35, 75], [-15, 80], [-25, 90]], float) * DEG,
    **{f: np.array([[-25, 25], [-20, 95], [0, 115], [0, 85]], float) * DEG for f in FINGER_ORDER[1:]},
}
DIP_PER_PIP = 2.0 / 3.0  # DIP ≈ 2/3 PIP in the fingers' inverse kinematics


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _frame(x: np.ndarray, z_hint: np.ndarray) -> np.ndarray:
    """(3, 3) columns [x, y, z] with x given, z the part of ``z_hint`` orthogonal to x, y = z × x."""
    x = _unit(np.asarray(x, float))
    z = _unit(z_hint - x * float(x @ z_hint))
    return np.column_stack([x, np.cross(z, x), z])


@dataclass(frozen=True)
class Chain:
    """One finger's moving chain: three bones from ``base`` (the knuckle; the thumb's CMC).

    ``R_base`` (3, 3) columns: along the finger at zero angles, lateral, curl direction (wrist frame).
    ``lengths`` (3,) m. Angles (abd, flex1, flex2, flex3): the bone directions are
    ``R_base @ (cos Θ cos abd, cos Θ sin abd, sin Θ)`` with Θ the cumulated flexions.
    """

    base: np.ndarray
    R_base: np.ndarray
    lengths: np.ndarray
    limits: np.ndarray

    def points(self, angles: np.ndarray) -> np.ndarray:
        """(..., 3, 3) wrist-frame points (m) at the ends of the three bones for angles (..., 4) rad."""
        a = np.asarray(angles, float)
        abd = a[..., 0:1]
        theta = np.cumsum(a[..., 1:4], axis=-1)  # (..., 3)
        c = np.cos(theta)
        d_local = np.stack([c * np.cos(abd), c * np.sin(abd), np.sin(theta)], axis=-1)  # (..., 3, 3)
        bones = (d_local @ self.R_base.T) * self.lengths[:, None]
        return self.base + np.cumsum(bones, axis=-2)

    def tip(self, angles: np.ndarray) -> np.ndarray:
        """(..., 3) wrist-frame tip position (m)."""
        return self.points(angles)[..., 2, :]

    def tip_jacobian(self, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tip (..., 3) m and its Jacobian (..., 3, 4) m/rad with respect to (abd, flex1, flex2, flex3)."""
        a = np.asarray(angles, float)
        abd = a[..., 0:1]
        theta = np.cumsum(a[..., 1:4], axis=-1)
        c, s = np.cos(theta) * self.lengths, np.sin(theta) * self.lengths  # (..., 3) scaled by L
        ca, sa = np.cos(abd), np.sin(abd)
        tip_local = np.stack([c.sum(-1) * ca[..., 0], c.sum(-1) * sa[..., 0], s.sum(-1)], axis=-1)
        d_abd = np.stack([-tip_local[..., 1], tip_local[..., 0], np.zeros_like(tip_local[..., 0])], axis=-1)
        # flex_k moves every bone j ≥ k: reversed cumulative sums of the bones' derivatives
        sr = np.cumsum(s[..., ::-1], axis=-1)[..., ::-1]
        cr = np.cumsum(c[..., ::-1], axis=-1)[..., ::-1]
        d_flex = np.stack([-sr * ca, -sr * sa, cr], axis=-2)  # (..., 3 xyz, 3 flexions)
        J_local = np.concatenate([d_abd[..., None], d_flex], axis=-1)
        return self.base + tip_local @ self.R_base.T, self.R_base @ J_local


@dataclass(frozen=True)
class HandSkeleton:
    """An ARKit-proportioned hand: ``scale`` × the bone table, ``hand`` right or left (mirror)."""

    scale: float = 1.0
    hand: str = "right"
    chains: dict[str, Chain] = field(init=False, repr=False)
    palm_points: dict[str, np.ndarray] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.hand not in ("right", "left"):
            raise InputError(f"hand must be 'right' or 'left', got {self.hand!r}")
        if not (0.3 < self.scale < 3.0):
            raise InputError(f"hand scale {self.scale} is implausible")
        s = self.scale * 1e-3
        palm: dict[str, np.ndarray] = {}
        chains: dict[str, Chain] = {}
        z = np.array([0.0, 0.0, 1.0])
        for f in FINGER_ORDER[1:]:
            L = BONES_MM[f]
            p_meta = L[0] * _unit(np.array(_META_DIR[f]))
            dy, dz = _KNUCKLE_YZ[f][0] - p_meta[1], _KNUCKLE_YZ[f][1] - p_meta[2]
            p_knuckle = p_meta + np.array([np.sqrt(L[1] ** 2 - dy**2 - dz**2), dy, dz])
            palm[f + "Metacarpal"] = p_meta * s
            palm[f + "Knuckle"] = p_knuckle * s
            yaw = _FINGER_YAW_DEG[f] * DEG
            along = np.array([np.cos(yaw), np.sin(yaw), 0.0])
            chains[f] = Chain(p_knuckle * s, _frame(along, z), np.array(L[2:]) * s, LIMITS[f])
        L = BONES_MM["thumb"]
        p_cmc = L[0] * _unit(np.array(_THUMB_CMC_DIR))
        palm["thumbKnuckle"] = p_cmc * s
        chains["thumb"] = Chain(
            p_cmc * s, _frame(np.array(_THUMB_XB), np.array(_THUMB_ZB)), np.array(L[1:]) * s, LIMITS["thumb"]
        )
        object.__setattr__(self, "chains", chains)
        object.__setattr__(self, "palm_points", palm)

    # ---- forward kinematics -------------------------------------------------------------------

    def keypoints(self, q: np.ndarray, layout: str = "avp25") -> np.ndarray:
        """(..., J, 3) keypoints in this hand's wrist frame (m) for a pose q (..., 20) rad."""
        q = np.asarray(q, float)
        if q.shape[-1] != N_JOINTS:
            raise InputError(f"a hand pose has {N_JOINTS} angles, got shape {q.shape}")
        lead = q.shape[:-1]
        kp = np.zeros((*lead, 25, 3))
        qf = q.reshape(*lead, 5, 4)
        kp[..., 1, :] = self.palm_points["thumbKnuckle"]
        kp[..., 2:5, :] = self.chains["thumb"].points(qf[..., 0, :])
        for k, f in enumerate(FINGER_ORDER[1:]):
            b = 5 + 5 * k
            kp[..., b, :] = self.palm_points[f + "Metacarpal"]
            kp[..., b + 1, :] = self.palm_points[f + "Knuckle"]
            kp[..., b + 2 : b + 5, :] = self.chains[f].points(qf[..., k + 1, :])
        if self.hand == "left":
            kp = kp @ MIRROR
        return to_layout(kp, layout, self.scale)

    def tip(self, finger: str, angles: np.ndarray) -> np.ndarray:
        """(..., 3) tip of one finger in this hand's wrist frame for its angles (..., 4)."""
        p = self.chains[finger].tip(angles)
        return p @ MIRROR if self.hand == "left" else p

    # ---- fingertip inverse kinematics ---------------------------------------------------------

    def solve_tip(
        self, finger: str, p_tip_in_wrist: np.ndarray, q0: np.ndarray | None = None, reg: float = 1e-3
    ) -> tuple[np.ndarray, float]:
        """Angles (4,) rad of ``finger`` putting its tip at ``p_tip_in_wrist`` (3,) m, and the error (m).

        scipy bounded least squares from ``q0`` (warm start; default a relaxed pose) within
        :data:`LIMITS`; fingers couple DIP = 2/3 PIP; ``reg`` (m/rad) pulls gently toward ``q0``.
        """
        q, err = self.solve_tip_path(finger, np.asarray(p_tip_in_wrist, float)[None], q0, reg=reg)
        return q[0], float(err[0])

    def solve_tip_path(
        self,
        finger: str,
        p_tips_in_wrist: np.ndarray,
        q0: np.ndarray | None = None,
        *,
        reg: float = 1e-3,
        chunk: int = 64,
        tol: float | np.ndarray = 1e-5,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Angles (N, 4) rad for a path of tip targets (N, 3) m (wrist frame), and the tip errors (N,) m.

        Warm-started along the path: chunks of ``chunk`` frames are solved together by a projected
        Levenberg–Marquardt (analytic Jacobians; ``reg`` m/rad pulls toward ``q0``, which settles the
        thumb's redundant degree of freedom), started from the previous chunk's last solution, then
        polished by minimum-norm Gauss–Newton steps on the tip alone. Frames still above ``tol`` (m;
        scalar or (N,); ``inf`` accepts the result as is, for targets only roughly wanted) are re-solved
        by ``scipy.optimize.least_squares`` (bounded), warm-started from their neighbour.
        """
        targets = np.asarray(p_tips_in_wrist, float).reshape(-1, 3)
        if self.hand == "left":
            targets = targets @ MIRROR
        chain = self.chains[finger]
        free = _free_mask(finger)
        lo, hi = chain.limits[free, 0], chain.limits[free, 1]
        q_prev = _reduce(finger, default_pose()[FINGER_ORDER.index(finger)] if q0 is None else q0)
        q_prev = np.clip(q_prev, lo, hi)
        q_ref = q_prev.copy()
        n = len(targets)
        tols = np.broadcast_to(np.asarray(tol, float), (n,))
        out = np.zeros((n, int(free.sum())))
        err = np.zeros(n)
        for s0 in range(0, n, chunk):
            tg = targets[s0 : s0 + chunk]
            q = np.repeat(q_prev[None], len(tg), axis=0)
            q, e = _lm_batch(chain, finger, tg, q, q_ref, lo, hi, reg)
            for i in np.flatnonzero(e > tols[s0 : s0 + len(tg)]):
                start = q[i - 1] if i > 0 else q_prev
                q[i], e[i] = _scipy_solve(chain, finger, tg[i], start, q_ref, lo, hi, reg)
            out[s0 : s0 + len(tg)] = q
            err[s0 : s0 + len(tg)] = e
            q_prev = q[-1]
        return _expand(finger, out), err


# ---- helpers for the inverse kinematics ------------------------------------------------------------


def _free_mask(finger: str) -> np.ndarray:
    """Which of the 4 angles are free in the IK (the fingers' DIP follows the PIP)."""
    return np.array([True, True, True, finger == "thumb"])


def _reduce(finger: str, q4: np.ndarray) -> np.ndarray:
    return np.asarray(q4, float)[_free_mask(finger)]


def _expand(finger: str, q: np.ndarray) -> np.ndarray:
    if finger == "thumb":
        return q
    return np.concatenate([q, DIP_PER_PIP * q[..., 2:3]], axis=-1)


def _tip_jac(chain: Chain, finger: str, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tip (..., 3) and Jacobian (..., 3, m) with respect to the free angles."""
    p, J = chain.tip_jacobian(_expand(finger, q))
    if finger != "thumb":
        J = J[..., :3] + np.concatenate([np.zeros((*J.shape[:-1], 2)), DIP_PER_PIP * J[..., 3:4]], axis=-1)
    return p, J


def _residual(chain: Chain, finger: str, q: np.ndarray, tg: np.ndarray, q_ref: np.ndarray, reg: float):
    r_tip = chain.tip(_expand(finger, q)) - tg
    return np.concatenate([r_tip, reg * (q - q_ref)], axis=-1)


def _lm_batch(chain, finger, tg, q, q_ref, lo, hi, reg, iters=30, polish=3, eps=1e-7):
    """Projected Levenberg–Marquardt on N problems at once, then minimum-norm polishing; (q, tip errors)."""
    m = q.shape[1]
    eye = np.eye(m)
    lam = np.full(len(q), 1e-4)
    p, J = _tip_jac(chain, finger, q)
    r = p - tg
    cost = np.sum(r**2, axis=1) + reg**2 * np.sum((q - q_ref) ** 2, axis=1)
    for _ in range(iters):
        g = np.einsum("nri,nr->ni", J, r) + reg**2 * (q - q_ref)
        A = np.einsum("nri,nrj->nij", J, J) + (reg**2 + lam)[:, None, None] * eye
        q_new = np.clip(q - np.linalg.solve(A, g[..., None])[..., 0], lo, hi)
        p_new, J_new = _tip_jac(chain, finger, q_new)
        r_new = p_new - tg
        cost_new = np.sum(r_new**2, axis=1) + reg**2 * np.sum((q_new - q_ref) ** 2, axis=1)
        better = cost_new < cost
        moved = np.max(np.abs(q_new - q), axis=1)
        q[better], r[better], J[better], cost[better] = (
            q_new[better],
            r_new[better],
            J_new[better],
            cost_new[better],
        )
        lam = np.where(better, np.maximum(lam * 0.3, 1e-9), lam * 10.0)
        if np.all(~better | (moved < eps)):
            break
    for _ in range(polish):  # Gauss–Newton on the tip alone, minimum-norm steps (no drift in the null space)
        JJt = np.einsum("nri,nsi->nrs", J, J) + 1e-12 * np.eye(3)
        step = np.einsum("nri,nr->ni", J, np.linalg.solve(JJt, r[..., None])[..., 0])
        q_new = np.clip(q - step, lo, hi)
        p_new, J_new = _tip_jac(chain, finger, q_new)
        r_new = p_new - tg
        better = np.sum(r_new**2, axis=1) < np.sum(r**2, axis=1)
        q[better], r[better], J[better] = q_new[better], r_new[better], J_new[better]
    return q, np.linalg.norm(r, axis=1)


def _scipy_solve(chain, finger, tg, q0, q_ref, lo, hi, reg) -> tuple[np.ndarray, float]:
    x0 = np.clip(q0, lo + 1e-9, hi - 1e-9)
    sol = least_squares(
        lambda x: _residual(chain, finger, x, tg, q_ref, reg),
        x0,
        jac=lambda x: np.vstack([_tip_jac(chain, finger, x)[1], reg * np.eye(len(x))]),
        bounds=(lo, hi),
        xtol=1e-12,
        ftol=1e-12,
    )
    x = sol.x
    q, e = _lm_batch(chain, finger, tg[None], x[None].copy(), q_ref, lo, hi, reg, iters=0)
    if e[0] < np.linalg.norm(chain.tip(_expand(finger, x)) - tg):
        x = q[0]
    return x, float(np.linalg.norm(chain.tip(_expand(finger, x)) - tg))


# ---- poses and layouts ---------------------------------------------------------------------------


def default_pose() -> np.ndarray:
    """(5, 4) rad: a relaxed, slightly open hand (the IK's default warm start)."""
    return (
        np.array(
            [
                [0.0, 10.0, 10.0, 10.0],
                [-4.0, 20.0, 25.0, 17.0],
                [0.0, 20.0, 25.0, 17.0],
                [4.0, 20.0, 25.0, 17.0],
                [8.0, 20.0, 25.0, 17.0],
            ]
        )
        * DEG
    )


def to_layout(kp25: np.ndarray, layout: str, scale: float = 1.0) -> np.ndarray:
    """(..., J, 3) keypoints of ``layout`` from avp25 keypoints (..., 25, 3) in the wrist frame.

    avp27 adds forearmWrist (15 mm behind the wrist, 5 mm toward the back of the hand) and forearmArm
    (220 mm behind), both × scale; mano21 takes the wrist, the thumb's four joints and each finger's
    Knuckle, IntermediateBase, IntermediateTip, Tip.
    """
    lay = get_layout(layout)
    if lay.name == "avp25":
        return kp25
    if lay.name == "avp27":
        extra = np.array([[-15.0, 0.0, -5.0], [-220.0, 0.0, -10.0]]) * scale * 1e-3
        extra = np.broadcast_to(extra, (*kp25.shape[:-2], 2, 3))
        return np.concatenate([kp25, extra], axis=-2)
    if lay.name == "mano21":
        idx = [0, 1, 2, 3, 4] + [b + j for b in (5, 10, 15, 20) for j in (1, 2, 3, 4)]
        return kp25[..., idx, :]
    raise InputError(f"no synthetic mapping for layout {lay.name!r}")  # pragma: no cover


def bone_pairs(layout: str = "avp25") -> list[tuple[int, int]]:
    """Parent–child keypoint pairs whose lengths the skeleton keeps fixed (the layout's chains)."""
    return get_layout(layout).bones()
