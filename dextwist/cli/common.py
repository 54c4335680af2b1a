"""Arguments shared by several sub-commands."""

from __future__ import annotations

import argparse

import numpy as np

from dextwist.errors import ConfigError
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
        help="who turns a grip (twist.grip.strategy): the tripod joints (fingers), the arm while the "
        "fingers hold (ratchet), a face pinch on a key's bow turned by the arm (key), the ratchet "
        "following a bolt's head along its axis (bolt). Default: the config's (fingers in the bundled "
        "ones); for sim, the rule of sim_strategy",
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


def add_recording_arguments(p: argparse.ArgumentParser) -> None:
    """How to read recordings of the formats without a hand label or timestamps (EgoDex, avp-stream)."""
    p.add_argument(
        "--hand",
        choices=["right", "left"],
        default=None,
        help="hand to read from EgoDex / avp-stream files (default right)",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=None,
        help="frame rate (Hz) of files without timestamps (default: EgoDex 30, avp-stream 90)",
    )


def print_held(held: np.ndarray) -> None:
    """Say how many frames of a run held the last command (``held`` (T,) bool), if any: their input
    was unusable (missing, NaN, unseen or glitched keypoints)."""
    n, total = int(np.asarray(held, bool).sum()), len(held)
    if n:
        note = " (every frame: is the hand tracked at all?)" if n == total else ""
        print(f"{n} of {total} frames held the last command: their keypoints were unusable{note}")


#: the command-line options that only the twist refinement reads (an error in mode 'vector')
TWIST_OPTIONS = ("solver", "qp_solver", "refine", "strategy")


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
    cfg = apply_changes(cfg, changes)
    twist_only = [f"--{o.replace('_', '-')}" for o in TWIST_OPTIONS if getattr(args, o, None)]
    if cfg.mode == "vector" and twist_only:
        raise ConfigError(
            f"{', '.join(twist_only)}: the twist refinement's options, but the mode is 'vector' "
            "(--vector-solver sets the vector stage's solver)"
        )
    return cfg


OBJECT_STRATEGIES = {"key": "key", "bolt": "bolt"}


def positive_int(text: str) -> int:
    """An argparse type: an integer ≥ 1 (a count of recordings, workers, frames)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer ≥ 1, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be ≥ 1, got {n}")
    return n


def sim_strategy(configured: str, object_kind: str) -> str:
    """The grip strategy a simulation runs when the command line names none: the config's when it
    names one other than the bundled default ``fingers``; otherwise the object's own (``key`` for a
    key, ``bolt`` for a bolt) and ``ratchet`` for a cap or knob, because the simulated hand is on an
    arm (its base follows the arm command) and the ratchet is the strategy that turns a held object
    there (docs/simulation.md, "Which strategy: the rule")."""
    if configured != "fingers":
        return configured
    return OBJECT_STRATEGIES.get(object_kind, "ratchet")


def method_config_name(args: argparse.Namespace) -> str:
    from dextwist.pipeline.config import bundled_configs

    return args.config or (args.robot if args.robot in bundled_configs() else "default")


__all__ = [
    "Method",
    "add_pipeline_arguments",
    "config_from_args",
    "method_config_name",
    "positive_int",
    "sim_strategy",
]
