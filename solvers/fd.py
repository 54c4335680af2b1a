"""``fd``: the paper's solver — gradient descent on J = ‖r‖² with central-difference gradients.

Each iteration estimates ∇J by central differences (2n residual evaluations), takes the step
−lr·∇J, clipped (scaled as a whole, so the direction is kept) to at most ``step_max`` per
coordinate, and projected onto the bounds. Five iterations by default, as in the paper. With
``backtrack`` (default on) a step that does not lower J is halved up to ``max_halvings`` times (a
step that never lowers J is not taken), so one large ``lr`` serves problems of any scale: the
objectives here are badly conditioned (closure and centroid weigh millimetres, turning radians),
and a fixed small step would barely move in five iterations.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from dextwist.solvers.base import LeastSquaresProblem, Solver, SolveResult, clip_box


class FiniteDifferenceSolver(Solver):
    """Options: iterations (5), lr (step per unit gradient), eps (difference step), backtrack,
    max_halvings."""

    name: ClassVar[str] = "fd"
    option_ranges: ClassVar[dict] = {
        "iterations": (1, None),
        "lr": (0.0, None),
        "eps": (1e-12, 1.0),
        "max_halvings": (0, 64),
    }

    def __init__(
        self,
        iterations: int = 5,
        lr: float = 10.0,
        eps: float = 1e-5,
        backtrack: bool = True,
        max_halvings: int = 12,
        **options: Any,
    ) -> None:
        super().__init__(**options)
        self.iterations = int(iterations)
        self.lr = float(lr)
        self.eps = float(eps)
        self.backtrack = bool(backtrack)
        self.max_halvings = int(max_halvings)

    def gradient(self, problem: LeastSquaresProblem, x: np.ndarray) -> np.ndarray:
        """Central-difference gradient of J at x (n,) (2n evaluations, batched when the problem
        offers ``residual_batch``)."""
        if problem.residual_batch is not None:
            n = len(x)
            E = np.eye(n) * self.eps
            R = problem.residual_batch(np.concatenate([x + E, x - E]))
            J = (R * R).sum(axis=1)
            return (J[:n] - J[n:]) / (2.0 * self.eps)
        g = np.empty_like(x)
        for i in range(len(x)):
            xp = x.copy()
            xm = x.copy()
            xp[i] += self.eps
            xm[i] -= self.eps
            g[i] = (problem.cost(xp) - problem.cost(xm)) / (2.0 * self.eps)
        return g

    def solve(self, problem: LeastSquaresProblem) -> SolveResult:
        x = clip_box(np.asarray(problem.x0, dtype=float).copy(), problem.lower, problem.upper)
        cost = problem.cost(x)
        step_max = np.broadcast_to(np.asarray(problem.step_max, dtype=float), x.shape)
        it = 0
        for it in range(1, self.iterations + 1):  # noqa: B007 - the count is reported
            g = self.gradient(problem, x)
            step = -self.lr * g
            over = np.max(np.abs(step) / step_max)
            if over > 1.0:
                step = step / over
            for _ in range(self.max_halvings + 1 if self.backtrack else 1):
                x_new = clip_box(x + step, problem.lower, problem.upper)
                c_new = problem.cost(x_new)
                if not self.backtrack or c_new <= cost:
                    break
                step *= 0.5
            else:
                continue  # no decrease found along this gradient: keep x
            if np.all(np.isfinite(x_new)) and np.isfinite(c_new):
                x, cost = x_new, c_new
        return SolveResult(x=x, cost=cost, iterations=it)
