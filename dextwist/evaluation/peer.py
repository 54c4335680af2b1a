"""The peer: dex-retargeting's vector retargeting (AnyTeleop's objective, nlopt SLSQP), run on the same
robot URDF and the same target vectors as DexTwist's vector stage, for side-by-side benchmarks.

Optional: needs ``pip install dex-retargeting torch six`` (the ``peer`` extra).
"""

from __future__ import annotations

import time

import numpy as np

from dextwist.objectives.vector import VectorObjective
from dextwist.pipeline.retargeter import Retargeter


def peer_available() -> bool:
    try:
        import dex_retargeting  # noqa: F401
    except Exception:
        return False
    return True


class PeerVectorRetargeter:
    """dex-retargeting's ``VectorOptimizer`` + ``SeqRetargeting`` configured like our vector stage."""

    def __init__(self, rt: Retargeter, low_pass_alpha: float | None = None) -> None:
        from dex_retargeting.retargeting_config import RetargetingConfig

        desc = rt.desc
        vc = rt.config.vector
        roles = list(desc.vector_fingers)
        cfg = {
            "type": "vector",
            "urdf_path": str(desc.urdf),
            "target_origin_link_names": [desc.vector_origin] * len(roles),
            "target_task_link_names": [desc.fingers[r].tip for r in roles],
            # the human indices are unused: we pass the human vectors ourselves
            "target_link_human_indices": [[0] * len(roles), list(range(1, len(roles) + 1))],
            "scaling_factor": 1.0,  # our targets are already scaled into the robot palm frame
            "low_pass_alpha": vc.low_pass_alpha if low_pass_alpha is None else low_pass_alpha,
            "huber_delta": vc.huber_delta,
            "normal_delta": vc.beta,
            "add_dummy_free_joint": False,
        }
        RetargetingConfig.set_default_urdf_dir(str(desc.urdf.parent))
        self.retargeting = RetargetingConfig.from_dict(cfg).build()
        names = list(self.retargeting.joint_names)
        self._to_ours = np.array([names.index(n) for n in rt.joint_names])

    def retarget(self, v_target: np.ndarray) -> tuple[np.ndarray, float]:
        """q (n,) in DexTwist's joint order for target vectors (k, 3), and the wall time (s)."""
        t0 = time.perf_counter()
        q = self.retargeting.retarget(np.asarray(v_target, dtype=np.float32))
        dt = time.perf_counter() - t0
        return np.asarray(q, dtype=float)[self._to_ours], dt


def vector_loss(obj: VectorObjective, q: np.ndarray, v_target: np.ndarray) -> float:
    """Our smooth-L1 vector loss of q against targets (k, 3)."""
    obj.target = np.asarray(v_target, dtype=float)
    return obj.vector_loss(q)
