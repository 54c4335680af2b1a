"""Fingertip inverse kinematics: joints that put some fingertips (palm frame) at goal positions.

Both grip strategies use it: the release retreat moves the tripod tips away from the grip, and the
ratchet's relief and re-grasp place them at remembered contact points.
"""

from __future__ import annotations

import math

import numpy as np

from dextwist.robot.model import RobotHand

IK_TOL = 5e-4  # m: tips placed to within this
IK_ITERS = 8


def solve_tips(
    hand: RobotHand,
    q0: np.ndarray,
    goal: np.ndarray,
    roles: tuple[str, ...],
    idx: np.ndarray,
    max_iter: int = IK_ITERS,
    adaptive: bool = False,
    tol: float = IK_TOL,
) -> np.ndarray:
    """Joints (n,) close to ``q0`` (n,) that put the ``roles`` tips (palm frame) at ``goal`` (k, 3), m,
    moving the joints ``idx``: damped Gauss-Newton steps until every tip is within ``tol``; the best
    configuration found. Plain (``adaptive`` false, the release retreat): it stops at the first step
    that does not reduce the largest tip error (joint limits). ``adaptive`` (Levenberg-Marquardt): a
    step that does not reduce the squared error is retried with ten times the damping."""
    q, q_best, err_best = q0, q0, math.inf
    lam, cost_best = 1e-4, math.inf
    for i in range(max_iter):
        P, J = hand.tips_jacobian(q, roles)
        e = (goal - P).reshape(-1)
        err = float(np.abs(e).max())
        cost = float(e @ e)
        if adaptive:
            if cost >= cost_best:  # rejected: back to the best, more damping
                q, lam = q_best, lam * 10.0
                if lam > 1.0:
                    break
                P, J = hand.tips_jacobian(q, roles)
                e = (goal - P).reshape(-1)
            else:
                q_best, err_best, cost_best = q, err, cost
                lam = max(lam * 0.3, 1e-6)
        else:
            if err >= err_best:  # no progress (joint limits): the best so far
                break
            q_best, err_best = q, err
        if err_best < tol or i == max_iter - 1:  # (a last step would never be evaluated)
            break
        Jt = J.reshape(-1, hand.n)[:, idx]
        step = np.linalg.solve(Jt.T @ Jt + lam * np.eye(len(idx)), Jt.T @ e)
        q = q.copy()
        q[idx] += np.clip(step, -0.2, 0.2)
        q = hand.clip(q)
    return q_best
