"""The human stage of the pipeline (design §3.2, §3.8): keypoints → palm frames, tripod tips and the
vector stage's targets, for one frame or a whole recording at once.

Everything here depends on a frame alone (no state), so a recording is converted in one vectorised pass
before the sequential part of the pipeline runs (`Retargeter.step_prepared`). The arithmetic is
element-wise (:mod:`dextwist.geometry.elementwise`), so a frame gives bit-for-bit the same inputs
whether it is converted alone (`Retargeter.step`, live) or inside its recording (offline, batch).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dextwist.geometry.elementwise import cross, dot, matmul, pair_distances
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.human.layouts import Layout
from dextwist.human.palm import operator_frames, palm_frames, palm_lengths


class HumanInputs(NamedTuple):
    """Per-frame inputs of the sequential pipeline, for T frames (rows of unusable frames are NaN).

    Attributes:
        usable: (T,) the frame has every keypoint it needs (finite, confident) and proper palm frames.
        tips_in_palm: (T, 3, 3) thumb, index, middle tips in the human palm frame {P} (m).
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


class HumanStage:
    """Converts keypoints of one layout into :class:`HumanInputs` for one robot's vector stage.

    Args:
        vector_fingers: the robot's vector-stage fingers (roles), in the objective's order.
        pinch_pairs: (i, j) indices into ``vector_fingers`` of the pinch terms.
        R_operator_to_palm: (3, 3) the robot's fixed rotation from the operator frame to its palm.
        vector_scaling, pinch_scaling: human → robot length factors of the vector and pinch targets.
        palm_normal: (3,) the robot palm normal (robot palm frame).
        min_confidence: keypoints with a lower confidence count as missing.
    """

    def __init__(
        self,
        vector_fingers: tuple[str, ...],
        pinch_pairs: tuple[tuple[int, int], ...],
        R_operator_to_palm: np.ndarray,
        vector_scaling: float,
        pinch_scaling: float,
        palm_normal: np.ndarray,
        min_confidence: float,
    ) -> None:
        self.vector_fingers = tuple(vector_fingers)
        self._pi = np.array([i for i, _ in pinch_pairs], dtype=int)
        self._pj = np.array([j for _, j in pinch_pairs], dtype=int)
        self._M = np.asarray(R_operator_to_palm, float).T.copy()
        self.vector_scaling = float(vector_scaling)
        self.pinch_scaling = float(pinch_scaling)
        self.palm_normal = np.asarray(palm_normal, float)
        self.min_confidence = float(min_confidence)

    def _needed(self, L: Layout) -> np.ndarray:
        rows = [L.wrist, L.index_knuckle, L.middle_knuckle, L.little_knuckle]
        rows += [L.tips[r] for r in TRIPOD_ROLES + self.vector_fingers]
        return np.unique(rows)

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
        kp = np.asarray(keypoints, float)
        need = self._needed(layout)
        ok = np.isfinite(kp[:, need]).all(axis=(1, 2))
        if confidence is not None:
            ok &= (np.asarray(confidence, float)[:, need] >= self.min_confidence).all(axis=1)
        T_P = palm_frames(kp, layout, hand)
        T_O = operator_frames(kp, layout, hand)
        ok &= np.isfinite(T_P).all(axis=(1, 2)) & np.isfinite(T_O).all(axis=(1, 2))
        R_P, p_P = T_P[:, :3, :3], T_P[:, :3, 3]
        tips = kp[:, [layout.tips[r] for r in TRIPOD_ROLES]]
        tips_in_palm = matmul(tips - p_P[:, None, :], R_P)
        R_o2p = matmul(T_O[:, :3, :3], self._M)  # input frame → robot palm axes
        P_vec = kp[:, [layout.tips[r] for r in self.vector_fingers]]
        v_target = self.vector_scaling * matmul(P_vec - kp[:, layout.wrist, None, :], R_o2p)
        pinch_target = self.pinch_scaling * matmul(P_vec[:, self._pj] - P_vec[:, self._pi], R_o2p)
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
        )
