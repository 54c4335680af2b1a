"""Arguments shared by several sub-commands."""

from __future__ import annotations

import argparse

from dextwist.evaluation import Method, apply_changes
from dextwist.pipeline.config import RetargeterConfig, SolverConfig, load_config
from dextwist.pipeline.grip import STRATEGIES
from dextwist.solvers import get_solver_class


def add_pipeline_arguments(p: argparse.ArgumentParser, *, mode: bool = True) -> None:
    p.add_argument(
        "--robot", default=None, help="bundled robot name or role-file path (default: the config's robot)"
    )
    p.add_argument(
        "--config",
        default=None,
        help="bundled config name or TOML path "
        "(default: the robot's bundled config, else the bundled default)",
    )
    p.add_argument(
        "--solver",
        default=None,
        help="solver backend for the twist refinement (see `dextwist bench` for the registered ones)",
    )
    p.add_argument(
        "--vector-solver",
        default=None,
        help="solver backend for the vector stage (default: the config's, gn_qp; casadi is the fastest)",
    )
    p.add_argument("--qp-solver", default=None, help="QP solver for gn_qp (daqp, osqp, proxqp, ...)")
    p.add_argument(
        "--refine",
        choices=["restart", "warm"],
        default=None,
        help="restart from the vector pose every frame (the paper) or warm-start",
    )
    p.add_argument(
        "--strategy",
        choices=STRATEGIES,
        default=None,
        help="who turns a grip: the tripod joints (fingers, the default) or the arm while the fingers "
        "hold (ratchet; twist.grip.strategy)",
    )
    p.add_argument(
        "--mirror",
        action="store_true",
        default=None,
        help="mirror an input of the other hand (a left-hand recording onto a right robot hand, or the "
        "reverse) instead of stopping with an error (config: mirror = true)",
    )
    if mode:
        p.add_argument("--mode", choices=["vector", "dextwist"], default="dextwist")


def config_from_args(args: argparse.Namespace) -> RetargeterConfig:
    """The config named by --config/--robot with the command line's changes applied."""
    cfg = load_config(method_config_name(args))
    changes: dict = {}
    if args.robot:
        changes["robot"] = args.robot
    if getattr(args, "mode", None):
        changes["mode"] = args.mode
    if args.solver or args.qp_solver:
        opts = dict(cfg.solver.options)
        if args.qp_solver:
            opts["qp_solver"] = args.qp_solver
        changes["solver"] = SolverConfig(args.solver or cfg.solver.name, opts)
    if getattr(args, "vector_solver", None):
        # the config's vector-stage options that the named backend takes (max_iter, tol: not fd's)
        known = get_solver_class(args.vector_solver).option_defaults()
        opts = {k: v for k, v in cfg.vector.solver.options.items() if known is None or k in known}
        changes["vector"] = {"solver": SolverConfig(args.vector_solver, opts)}
    if getattr(args, "mirror", None):
        changes["mirror"] = True
    if args.refine:
        changes["twist"] = {"refine": args.refine}
    if getattr(args, "strategy", None):
        changes.setdefault("twist", {})["grip"] = {"strategy": args.strategy}
    return apply_changes(cfg, changes)


def method_config_name(args: argparse.Namespace) -> str:
    from dextwist.pipeline.config import bundled_configs

    return args.config or (args.robot if args.robot in bundled_configs() else "default")


__all__ = ["Method", "add_pipeline_arguments", "config_from_args", "method_config_name"]
