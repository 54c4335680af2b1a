"""``dextwist sim REC.npz -o RESULT.npz``: retarget a recording with PyBullet physics (docs/simulation.md).

Writes the result contract of :mod:`dextwist.evaluation.runner` plus the simulation's arrays
(``object_angle``, ``contact_force``, ``contact_slip``, ``q_actual``, ...; see :mod:`dextwist.sim.episode`).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from dextwist.cli.common import (
    add_pipeline_arguments,
    add_recording_arguments,
    config_from_args,
    print_held,
    sim_strategy,
)
from dextwist.sim.config import (
    COLLISIONS,
    FINGERTIPS,
    HOLD_BASE,
    OBJECT_KINDS,
    PAD_KINDS,
    PAD_ROLLING,
    SERVOS,
    SimConfig,
    sim_config,
)


def _radius(text: str) -> str | float:
    """``--radius``: ``auto`` or a radius in m."""
    if text == "auto":
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a radius in m or 'auto', got {text!r}") from None


def add_sim_arguments(p: argparse.ArgumentParser) -> None:
    """Simulation options shared by ``sim`` and ``sim-eval``."""
    g = p.add_argument_group("simulation (defaults: docs/simulation.md)")
    g.add_argument("--object", choices=OBJECT_KINDS, default="cap", help="object to turn (default cap)")
    g.add_argument(
        "--radius", type=_radius, default=None, help="object radius in m, or 'auto' (sized to the tripod)"
    )
    g.add_argument(
        "--centre",
        choices=["centroid", "circumcentre"],
        default=None,
        help="object axis through the tripod's centroid or its tip spheres' circumcentre",
    )
    g.add_argument(
        "--interference", type=float, default=None, help="rim inside the tip spheres at placement (m)"
    )
    g.add_argument(
        "--link-clearance",
        type=float,
        default=None,
        help="lower a cap/knob until the fingers' non-sphere geometry clears it by this much (m; 0: off)",
    )
    g.add_argument(
        "--collision",
        choices=COLLISIONS,
        default=None,
        help="object collision: exact (implicit cylinder, default) or hull (a mesh hull, ~1 mm larger)",
    )
    g.add_argument("--friction-torque", type=float, default=None, help="object joint friction (N·m)")
    g.add_argument("--max-torque", default=None, help="finger servo torque limit: N·m, 'auto' or 'urdf'")
    g.add_argument(
        "--servo",
        choices=SERVOS,
        default=None,
        help="finger joint servo: rigid (Bullet's position servo, default) or pd (compliant PD loop)",
    )
    g.add_argument("--stiffness", type=float, default=None, help="pd servo stiffness kp (N·m/rad)")
    g.add_argument("--damping", type=float, default=None, help="pd servo damping kd (N·m·s/rad)")
    g.add_argument(
        "--gravity-compensation",
        choices=["on", "off"],
        default=None,
        help="pd servo: add the fingers' gravity torque (default on)",
    )
    g.add_argument("--tip-friction", type=float, default=None, help="fingertip lateral friction μ")
    g.add_argument(
        "--pad",
        choices=PAD_KINDS,
        default=None,
        help="fingertip pad: soft (default: Hertz patch, docs/simulation.md) or rigid (Bullet's contact)",
    )
    g.add_argument(
        "--fingertip",
        choices=FINGERTIPS,
        default=None,
        help="fingertip collision: capsule (default: the distal box rounded to the tip sphere) or urdf",
    )
    g.add_argument(
        "--friction-anchor",
        choices=["on", "off"],
        default=None,
        help="Bullet's friction anchors on the fingertips and the object",
    )
    g.add_argument("--pad-modulus", type=float, default=None, help="soft pad: Young's modulus (Pa)")
    g.add_argument("--pad-force", type=float, default=None, help="soft pad: reference normal force (N)")
    g.add_argument(
        "--pad-rolling", choices=PAD_ROLLING, default=None, help="soft pad: rolling resistance model"
    )
    g.add_argument(
        "--pad-stiffness",
        choices=["on", "off"],
        default=None,
        help="soft pad: Hertz contact stiffness and damping (default on)",
    )
    g.add_argument("--spinning-friction", type=float, default=None, help="fingertip spinning friction (m)")
    g.add_argument("--rolling-friction", type=float, default=None, help="fingertip rolling friction (m)")
    g.add_argument(
        "--hold-base",
        choices=HOLD_BASE,
        default=None,
        help="hold the hand's base still: never, during grips, or from the object's placement on",
    )
    g.add_argument("--time-step", type=float, default=None, help="physics step (s), default 1/480")
    g.add_argument(
        "--contact-breaking-threshold",
        type=float,
        default=None,
        help="Bullet's contact breaking threshold, scaled by each shape's size (default 0.05: at most three "
        "manifold points on a rolling fingertip pad; Bullet's own 0.02 keeps up to four)",
    )
    g.add_argument(
        "--squeeze",
        type=float,
        default=None,
        help="retargeter change: the twist objective's "
        "closure squeeze factor (TwistWeights.squeeze, < 1 presses the object)",
    )


def sim_config_from_args(args: argparse.Namespace) -> SimConfig:
    obj: dict = {}
    if args.radius is not None:
        obj["radius"] = args.radius
    if args.centre:
        obj["centre"] = args.centre
    if args.interference is not None:
        obj["interference"] = args.interference
    if args.link_clearance is not None:
        obj["link_clearance"] = args.link_clearance
    if args.friction_torque is not None:
        obj["friction_torque"] = args.friction_torque
    if args.collision:
        obj["collision"] = args.collision
    hand: dict = {}
    if args.max_torque is not None:
        mt = args.max_torque
        hand["max_torque"] = mt if mt in ("auto", "urdf") else float(mt)
    if args.servo:
        hand["servo"] = args.servo
    if args.stiffness is not None:
        hand["stiffness"] = args.stiffness
    if args.damping is not None:
        hand["damping"] = args.damping
    if args.gravity_compensation:
        hand["gravity_compensation"] = args.gravity_compensation == "on"
    if args.tip_friction is not None:
        hand["lateral_friction"] = args.tip_friction
    if args.hold_base:
        hand["hold_base"] = args.hold_base
    for key in (
        "pad",
        "fingertip",
        "pad_modulus",
        "pad_force",
        "pad_rolling",
        "spinning_friction",
        "rolling_friction",
    ):
        if getattr(args, key) is not None:
            hand[key] = getattr(args, key)
    if args.friction_anchor:
        hand["friction_anchor"] = args.friction_anchor == "on"
    if args.pad_stiffness:
        hand["pad_stiffness"] = args.pad_stiffness == "on"
    changes: dict = {
        "object": obj,
        "hand": hand,
        "gui": bool(getattr(args, "gui", False)),
        "realtime": bool(getattr(args, "gui", False)),
    }
    if args.time_step is not None:
        changes["time_step"] = args.time_step
    if args.contact_breaking_threshold is not None:
        changes["contact_breaking_threshold"] = args.contact_breaking_threshold
    return sim_config(args.object, **changes)


def squeeze_changes(args: argparse.Namespace) -> dict:
    """Retargeter changes (as for :func:`dextwist.evaluation.apply_changes`) from ``--squeeze``."""
    return {} if args.squeeze is None else {"twist": {"weights": {"squeeze": float(args.squeeze)}}}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "recording", help="recording: .npz (design §5), EgoDex .hdf5 or avp-stream .jsonl (docs/batch.md)"
    )
    p.add_argument("-o", "--output", required=True, help="result .npz to write")
    p.add_argument("--plot", default=None, help="write the turning-angle figure here (.png/.pdf/.svg)")
    p.add_argument("--gui", action="store_true", help="show Bullet's GUI (real time)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_recording_arguments(p)
    add_pipeline_arguments(p)
    add_sim_arguments(p)


def run(args: argparse.Namespace) -> int:
    from dextwist.datasets import open_recording
    from dextwist.evaluation import apply_changes
    from dextwist.evaluation.runner import save_result
    from dextwist.pipeline.retargeter import Retargeter
    from dextwist.sim.episode import run_sim
    from dextwist.sim.evaluation import FAMILY_LEGEND, LEGEND, format_sim_table, grips, sim_metrics

    if args.plot:
        from dextwist.sim.plot import check_figure_path

        check_figure_path(args.plot)  # before the run, not after it
    rec = open_recording(args.recording, hand=args.hand, rate=args.rate)
    cfg = apply_changes(config_from_args(args), squeeze_changes(args))
    scfg = sim_config_from_args(args)
    if cfg.mode == "dextwist" and not getattr(args, "strategy", None):
        strategy = sim_strategy(cfg.twist.grip.strategy, scfg.object.kind)
        cfg = apply_changes(cfg, {"twist": {"grip": {"strategy": strategy}}})
    rt = Retargeter(cfg)
    res = run_sim(rt, rec, scfg, progress=False if args.no_progress else None)
    save_result(args.output, res)
    m = sim_metrics([res])
    label = "vector"
    if cfg.mode == "dextwist":
        strategy = cfg.twist.grip.strategy
        label = f"{cfg.mode} [{cfg.solver.name}{'' if strategy == 'fingers' else ', ' + strategy}]"
    print(
        format_sim_table(
            [(label, m)], f"{rec.source or args.recording}: {len(rec)} frames, object {scfg.object.kind}"
        )
    )
    print(format_sim_table([(label, m)], columns="diagnostics"))
    print(format_sim_table([(label, m)], columns="family"))
    print(LEGEND.strip() + "\n" + FAMILY_LEGEND.rstrip())
    print(
        "force N (diagnostics) is over every active frame of a touching tip; grip N is each grip's own\n"
        "mean, averaged over the grips (a long grip weighs no more than a short one). The grips below\n"
        "count from the frame the object was placed (the first grip's intent, too)."
    )
    for g in grips(res):
        peak = "/".join(f"{x:.1f}" for x in g.peak_force)
        mean = "/".join(f"{x:.1f}" for x in g.mean_force)
        print(
            f"  grip {g.episode}: frames {g.first}-{g.last}, intent {np.degrees(g.d_task):+.1f}°, robot "
            f"{np.degrees(g.d_robot):+.1f}°, object {np.degrees(g.d_object):+.1f}°, ≥2 tips touching "
            f"{100 * g.tips_share:.0f}%, normal force thumb/index/middle peak {peak} N, mean {mean} N"
            f"{' LOST' if g.lost else ' SLIPPED' if g.slipped else ''}"
        )
    print_held(res["held"])
    if int(res["object_frame"]) < 0:
        print("no grip activated: the object was never placed", file=sys.stderr)
    if args.plot:
        from dextwist.sim.plot import plot_sim

        print(f"plot -> {plot_sim(res, args.plot)}")
    print(f"-> {args.output}")
    return 0
