"""The human stage of the pipeline (design §3.2, §3.8): keypoints → palm frames, tripod tips and the
vector stage's targets, for one frame or a whole recording at once.

Everything here depends on a frame alone (no state), so a recording is converted in one vectorised pass
before the sequential part of the pipeline runs (`Retargeter.step_prepared`). The arithmetic is
element-wise (:mod:`dextwist.geometry.elementwise`), so a frame gives bit-for-bit the same inputs
whether it is converted alone (`Retargeter.step`, live) or inside its recording (offline, batch).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from dextwist.geometry.elementwise import (
    circumcentre_offset_one,
    columns_one,
    cross,
    cross_one,
    dot,
    dot_one,
    matmul,
    matmul_one,
    pair_distances,
    scale_one,
    sub_one,
    unit_one,
    vecmat_one,
)
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.human.layouts import Layout
from dextwist.human.palm import operator_frames, palm_frames, palm_lengths
from dextwist.pipeline.pinch import PinchConfig

# m: a keypoint further than this from the origin is no tracked hand (a glitch, or wrong units): the
# frame is unusable (held), and the float arithmetic downstream can never overflow
MAX_COORD_M = 1e3


class HumanInputs(NamedTuple):
    """Per-frame inputs of the sequential pipeline, for T frames (rows of unusable frames are NaN).

    Attributes:
        usable: (T,) the frame has every keypoint it needs (finite, within :data:`MAX_COORD_M`; the
            palm's and the tripod tips' seen: confidence ≥ ``min_confidence``) and proper palm frames.
        tips_in_palm: (T, 3, 3) thumb, index, middle tips in the human palm frame {P} (m).
        bones_in_palm: (T, 3, 3) their distal bones (tip − the finger's last joint) in {P} (m).
        tip_distances: (T, 3) their pairwise distances th–ind, th–mid, ind–mid (m).
        n_tripod_in_robot: (T, 3) the unit normal of the tripod tips in robot palm axes, on the side of
            the robot's palm normal (for the grip's pre-rotation of the pinch targets).
        v_target: (T, V, 3) the vector stage's target vectors in the robot palm frame (m, scaled).
        pinch_target: (T, K, 3) the pinch pairs' tip-to-tip vectors in the robot palm frame (m, scaled).
        T_palm_to_world: (T, 4, 4) the human palm pose in the world (NaN when the frame has no world).
        palm_length: (T,) wrist to middle knuckle (m).
    """

    usable: np.ndarray
    tips_in_palm: np.ndarray
    tip_distances: np.ndarray
    n_tripod_in_robot: np.ndarray
    v_target: np.ndarray
    pinch_target: np.ndarray
    T_palm_to_world: np.ndarray
    palm_length: np.ndarray
    bones_in_palm: np.ndarray

    def watched(self, k: int) -> np.ndarray:
        """(4, 3) what a glitch guard watches in frame ``k`` (m): the tripod's distal bones in {P} (a tip
        jumping alone changes its bone, a fast finger moves it little) and the palm origin in the world."""
        T, B = self.T_palm_to_world[k], self.bones_in_palm[k]
        o = T[None, :3, 3] if np.isfinite(T[0, 3]) else np.zeros((1, 3))  # (no world pose: zeros)
        return np.concatenate([np.where(np.abs(B) <= MAX_COORD_M, B, np.nan), o])


class HumanStage:
    """Converts keypoints of one layout into :class:`HumanInputs` for one robot's vector stage.

    Args:
        vector_fingers: the robot's vector-stage fingers (roles), in the objective's order.
        pinch_pairs: (i, j) indices into ``vector_fingers`` of the pinch terms.
        R_operator_to_palm: (3, 3) the robot's fixed rotation from the operator frame to its palm.
        vector_scaling: human → robot length factor of the vector targets.
        pinch: the pinch terms' configuration (its size factor scales the pinch targets).
        palm_normal: (3,) the robot palm normal (robot palm frame).
        min_confidence: keypoints with a lower confidence count as missing.
    """

    def __init__(
        self,
        vector_fingers: tuple[str, ...],
        pinch_pairs: tuple[tuple[int, int], ...],
        R_operator_to_palm: np.ndarray,
        vector_scaling: float,
        pinch: PinchConfig,
        palm_normal: np.ndarray,
        min_confidence: float,
    ) -> None:
        self.vector_fingers = tuple(vector_fingers)
        self._pi = np.array([i for i, _ in pinch_pairs], dtype=int)
        self._pj = np.array([j for _, j in pinch_pairs], dtype=int)
        self._M = np.asarray(R_operator_to_palm, float).T.copy()
        self.vector_scaling = float(vector_scaling)
        self.pinch = pinch
        self.palm_normal = np.asarray(palm_normal, float)
        self.min_confidence = float(min_confidence)
        # the same, as Python floats and pairs, for convert_one
        self._M_rows = self._M.tolist()
        self._normal = self.palm_normal.tolist()
        self._pairs = list(zip(self._pi.tolist(), self._pj.tolist()))
        self._need: dict[tuple[int, ...], np.ndarray] = {}

    def _needed(self, L: Layout) -> tuple[np.ndarray, np.ndarray]:
        """The keypoint rows a frame must have finite, and those it must have seen (the palm's and the
        tripod tips: another finger's tip that is not seen keeps the tracker's last position)."""
        seen = (L.wrist, L.index_knuckle, L.middle_knuckle, L.little_knuckle)
        seen += tuple(L.tips[r] for r in TRIPOD_ROLES)
        key = seen + tuple(L.tips[r] for r in self.vector_fingers)
        if key not in self._need:
            self._need[key] = (np.unique(key), np.unique(seen))
        return self._need[key]

    def convert(
        self,
        keypoints: np.ndarray,
        layout: Layout,
        hand: str,
        *,
        frame: str = "world",
        T_wrist_to_world: np.ndarray | None = None,
        confidence: np.ndarray | None = None,
    ) -> HumanInputs:
        """Inputs of T frames.

        Args:
            keypoints: (T, J, 3) in ``frame`` (m), NaN rows for missing keypoints.
            layout, hand: the keypoint layout and the side.
            frame: ``world`` or ``wrist`` (keypoints relative to the wrist pose).
            T_wrist_to_world: optional (T, 4, 4) wrist poses (for the arm command of wrist-frame input).
            confidence: optional (T, J) keypoint confidences.
        """
        with np.errstate(all="ignore"):  # missing or absurd keypoints give NaN rows, marked unusable
            return self._convert(
                kp=np.asarray(keypoints, float),
                layout=layout,
                hand=hand,
                frame=frame,
                T_wrist_to_world=T_wrist_to_world,
                confidence=confidence,
            )

    def _convert(self, kp, layout, hand, frame, T_wrist_to_world, confidence) -> HumanInputs:
        need, seen = self._needed(layout)
        ok = (np.abs(kp[:, need]) <= MAX_COORD_M).all(axis=(1, 2))  # NaN compares False
        if confidence is not None:
            ok &= (np.asarray(confidence, float)[:, seen] >= self.min_confidence).all(axis=1)
        T_P = palm_frames(kp, layout, hand)
        T_O = operator_frames(kp, layout, hand)
        ok &= np.isfinite(T_P).all(axis=(1, 2)) & np.isfinite(T_O).all(axis=(1, 2))
        R_P, p_P = T_P[:, :3, :3], T_P[:, :3, 3]
        tips = kp[:, [layout.tips[r] for r in TRIPOD_ROLES]]
        tips_in_palm = matmul(tips - p_P[:, None, :], R_P)
        bones = matmul(tips - kp[:, [layout.chains[r][-2] for r in TRIPOD_ROLES]], R_P)
        R_o2p = matmul(T_O[:, :3, :3], self._M)  # input frame → robot palm axes
        P_vec = kp[:, [layout.tips[r] for r in self.vector_fingers]]
        v_target = self.vector_scaling * matmul(P_vec - kp[:, layout.wrist, None, :], R_o2p)
        k_pinch = self.pinch.size_factors(tips)[:, None, None]
        pinch_target = k_pinch * matmul(P_vec[:, self._pj] - P_vec[:, self._pi], R_o2p)
        t_rob = matmul(tips, R_o2p)
        n = cross(t_rob[:, 1] - t_rob[:, 0], t_rob[:, 2] - t_rob[:, 0])
        nn = np.sqrt(dot(n, n))
        nn = np.where(nn > 1e-9, nn, np.nan)
        sign = np.where(dot(n, self.palm_normal) >= 0, 1.0, -1.0)
        n_tripod = n * (sign / nn)[:, None]
        if frame == "world":
            T_world = T_P
        elif T_wrist_to_world is not None:
            T_world = matmul(np.asarray(T_wrist_to_world, float), T_P)
        else:
            T_world = np.full_like(T_P, np.nan)
        return HumanInputs(
            usable=ok,
            tips_in_palm=tips_in_palm,
            tip_distances=pair_distances(tips_in_palm),
            n_tripod_in_robot=n_tripod,
            v_target=v_target,
            pinch_target=pinch_target,
            T_palm_to_world=T_world,
            palm_length=palm_lengths(kp, layout),
            bones_in_palm=bones,
        )

    def convert_one(
        self,
        keypoints: np.ndarray,
        layout: Layout,
        hand: str,
        *,
        frame: str = "world",
        T_wrist_to_world: np.ndarray | None = None,
        confidence: np.ndarray | None = None,
    ) -> HumanInputs:
        """:meth:`convert` of one frame (keypoints (J, 3), wrist pose (4, 4), confidence (J,)) as inputs
        with T = 1, on Python floats (numpy's per-call overhead would dominate a single frame).

        Every operation is the one :meth:`convert` makes, in the same order, so the result is bit for
        bit the same (``tests/test_human_stage.py`` checks it): a live stream and its recording give
        the same commands.
        """
        kp = np.asarray(keypoints, float)
        need, seen = self._needed(layout)
        ok = bool((np.abs(kp[need]) <= MAX_COORD_M).all())  # NaN compares False
        if confidence is not None:
            ok = ok and bool((np.asarray(confidence, float)[seen] >= self.min_confidence).all())
        K = kp.tolist()
        p_w = K[layout.wrist]
        R_P, R_O, finite = _palm_and_operator_rows(K, layout, hand)
        ok = ok and finite
        tips = [K[layout.tips[r]] for r in TRIPOD_ROLES]
        tips_in_palm = [vecmat_one(sub_one(t, p_w), R_P) for t in tips]
        bones = [vecmat_one(sub_one(t, K[layout.chains[r][-2]]), R_P) for t, r in zip(tips, TRIPOD_ROLES)]
        R_o2p = [vecmat_one(row, self._M_rows) for row in R_O]
        P_vec = [K[layout.tips[r]] for r in self.vector_fingers]
        s, sp = self.vector_scaling, _size_factor(self.pinch, tips)
        v_target = [scale_one(s, vecmat_one(sub_one(p, K[layout.wrist]), R_o2p)) for p in P_vec]
        pinch = [scale_one(sp, vecmat_one(sub_one(P_vec[j], P_vec[i]), R_o2p)) for i, j in self._pairs]
        n_tripod = _tripod_normal_one([vecmat_one(t, R_o2p) for t in tips], self._normal)
        d = sub_one(K[layout.middle_knuckle], K[layout.wrist])
        P = tips_in_palm
        dists = [
            math.sqrt(dot_one(e, e)) for e in (sub_one(P[0], P[1]), sub_one(P[0], P[2]), sub_one(P[1], P[2]))
        ]
        return HumanInputs(
            usable=np.array([ok]),
            tips_in_palm=np.array([tips_in_palm]),
            tip_distances=np.array([dists]),
            n_tripod_in_robot=np.array([n_tripod]),
            v_target=np.array([v_target]).reshape(1, len(P_vec), 3),
            pinch_target=np.array([pinch]).reshape(1, len(pinch), 3),
            T_palm_to_world=_world_pose_one(R_P, p_w, frame, T_wrist_to_world)[None],
            palm_length=np.array([math.sqrt(dot_one(d, d))]),
            bones_in_palm=np.array([bones]),
        )


def _tripod_normal_one(t_rob: list, palm_normal: list) -> list:
    """The unit normal of the tripod tips ``t_rob`` (rows of floats, robot palm axes) on the side of
    ``palm_normal``: the operations of :meth:`HumanStage.convert` (NaN for a degenerate tripod)."""
    n = cross_one(sub_one(t_rob[1], t_rob[0]), sub_one(t_rob[2], t_rob[0]))
    nn = math.sqrt(dot_one(n, n))
    if not nn > 1e-9:
        nn = math.nan
    f = (1.0 if dot_one(n, palm_normal) >= 0 else -1.0) / nn
    return [n[0] * f, n[1] * f, n[2] * f]


def _world_pose_one(R_P: list, p_w: list, frame: str, T_wrist_to_world: np.ndarray | None) -> np.ndarray:
    """(4, 4) the palm pose in the world of one frame: its palm axes ``R_P`` (rows) at the wrist
    ``p_w`` in the input ``frame`` (``world``, or ``wrist`` with the wrist pose when there is one;
    NaN without)."""
    T_P = np.array([[*R_P[0], p_w[0]], [*R_P[1], p_w[1]], [*R_P[2], p_w[2]], [0.0, 0.0, 0.0, 1.0]])
    if frame == "world":
        return T_P
    if T_wrist_to_world is not None:
        return np.array(matmul_one(np.asarray(T_wrist_to_world, float).tolist(), T_P.tolist()))
    return np.full((4, 4), np.nan)


def _size_factor(pinch: PinchConfig, tips) -> float:
    """:meth:`PinchConfig.size_factors` of one tripod (rows of floats), the same operations as
    :func:`dextwist.geometry.elementwise.circumradius`."""
    if pinch.tip_offset == 0.0:
        return pinch.scaling
    o = circumcentre_offset_one(sub_one(tips[1], tips[0]), sub_one(tips[2], tips[0]))
    if o is None:
        return pinch.scaling
    rho = math.sqrt(dot_one(o, o))
    if math.isnan(rho):  # overflowing tips
        return pinch.scaling
    return pinch.scaling * (1.0 + pinch.tip_offset / max(rho, 1e-3))


def _palm_and_operator_rows(K: list, layout: Layout, hand: str) -> tuple[list, list, bool]:
    """The palm and operator frames' rotations (rows of floats) of one frame's keypoints ``K`` (J
    lists of 3 floats), the operations of :func:`dextwist.human.palm.palm_frames` and
    :func:`~dextwist.human.palm.operator_frames`; and whether their axes are finite."""
    p_w = K[layout.wrist]
    x = unit_one(sub_one(K[layout.index_knuckle], p_w))
    v = sub_one(K[layout.little_knuckle], p_w)
    z = unit_one(cross_one(x, v) if hand == "right" else cross_one(v, x))
    R_P = columns_one(x, cross_one(z, x), z)
    u_i, u_m = sub_one(K[layout.index_knuckle], p_w), sub_one(K[layout.middle_knuckle], p_w)
    xo = unit_one(cross_one(u_i, u_m) if hand == "right" else cross_one(u_m, u_i))
    k = dot_one(xo, u_m)
    zo = unit_one((u_m[0] - k * xo[0], u_m[1] - k * xo[1], u_m[2] - k * xo[2]))
    R_O = columns_one(xo, cross_one(zo, xo), zo)
    finite = all(math.isfinite(c) for c in (*x, *z, *xo, *zo))
    return R_P, R_O, finite
