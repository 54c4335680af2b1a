"""Pick a solver backend by config, and write your own backend plugin.

    python examples/custom_backend.py [--grips 2]

A backend solves the bounded least-squares problems of the pipeline (``dextwist.solvers.base``:
minimise ‖r(x)‖² for lower ≤ x ≤ upper). This one wraps SciPy's trust-region-reflective solver. It is
registered at run time here; to ship it as a plugin, declare it as an entry point in your package's
pyproject.toml, and ``solver = {name = "scipy_trf"}`` in any config then finds it:

    [project.entry-points."dextwist.solvers"]
    scipy_trf = "my_package.solvers:ScipyTRF"
"""

from __future__ import annotations

import argparse
from typing import ClassVar

from dextwist.solvers import register
from dextwist.solvers.base import LeastSquaresProblem, Solver, SolveResult, clip_box
from scipy.optimize import least_squares

import dextwist
from dextwist import synth
from dextwist.evaluation.metrics import tracking_metrics
from dextwist.evaluation.runner import run_recording
from dextwist.pipeline.config import SolverConfig


class ScipyTRF(Solver):
    """SciPy ``least_squares(method="trf")`` with the problem's bounds; options: max_nfev (10)."""

    name: ClassVar[str] = "scipy_trf"
    needs_jacobian: ClassVar[bool] = True

    def __init__(self, max_nfev: int = 10, **options) -> None:
        super().__init__(**options)
        self.max_nfev = int(max_nfev)

    def solve(self, problem: LeastSquaresProblem) -> SolveResult:
        lo, hi = problem.lower, problem.upper
        free = hi - lo > 1e-12  # least_squares needs lower < upper; fixed coordinates stay put
        x0 = clip_box(problem.x0, lo, hi)

        def full(z):
            x = x0.copy()
            x[free] = z
            return x

        def jac(z):
            return problem.residual_jacobian(full(z))[1][:, free]

        res = least_squares(
            lambda z: problem.residual(full(z)),
            x0[free],
            jac=jac,
            bounds=(lo[free], hi[free]),
            method="trf",
            max_nfev=self.max_nfev,
        )
        x = clip_box(full(res.x), lo, hi)
        return SolveResult(x, problem.cost(x), int(res.nfev), "ok" if res.success else "max_nfev")


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grips", type=int, default=2, help="grips in the generated twist session")
    args = p.parse_args(argv)
    register(ScipyTRF.name, ScipyTRF)
    rec = synth.make_twist_recording(0, n_grips=args.grips)
    for backend in ("gn_qp", "scipy_trf"):
        # the same as `solver = {name = "..."}` in a config TOML, or `--solver NAME` on the CLI
        rt = dextwist.Retargeter.from_config("default", solver=SolverConfig(backend))
        m = tracking_metrics([run_recording(rt, rec)])
        print(
            f"{backend:10s} turning RMSE {m.rmse_deg:.2f} deg over {m.active_frames} active frames, "
            f"solve median {m.solve_ms_median:.2f} ms"
        )


if __name__ == "__main__":
    main()
