"""``dextwist eval``: Table I (vector baseline vs DexTwist per solver) on generated recordings.

By default, one table per scenario family of :mod:`dextwist.synth.families` on its **report seeds**
(never used for a choice), with the columns against the generator's truth: θ_robot vs the true twist,
merged and missed grips, and the share of frames whose joint command is faster than the velocity
limit; gestures report their false activations. ``--suite standard`` runs the older fixed suite."""

from __future__ import annotations

import argparse
import sys
import time

from dextwist.cli.common import method_config_name, positive_int
from dextwist.evaluation import ablation_methods, default_workers, evaluate, standard_methods
from dextwist.evaluation.metrics import format_table
from dextwist.synth.families import family_names


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default=None, help="bundled robot or role file (default: the default config's)")
    p.add_argument("--config", default=None, help="config name or TOML path")
    p.add_argument(
        "--solvers",
        default=None,
        help="comma-separated solver backends (default: the config's own solver, gn_qp in the default)",
    )
    p.add_argument("--refine", default="warm", help="comma-separated refine modes: restart,warm")
    p.add_argument(
        "-n",
        "--recordings",
        type=positive_int,
        default=None,
        help="recordings per family (default 6; standard: 20)",
    )
    p.add_argument("--suite", default="families", choices=("families", "standard"))
    p.add_argument(
        "--families",
        default=None,
        help="comma-separated scenario families of dextwist.synth.families (default: all): "
        + ", ".join(family_names()),
    )
    p.add_argument(
        "--seeds",
        default="report",
        choices=("report", "tuning"),
        help="the families' report seeds (default) or tuning seeds (the only ones to choose parameters on)",
    )
    p.add_argument("--seed", type=int, default=0, help="first seed (offset into the report/tuning seeds)")
    p.add_argument("--noise-mm", type=float, default=None, help="tracking noise of the standard suite (mm)")
    p.add_argument("--workers", type=positive_int, default=default_workers())
    p.add_argument("--no-progress", action="store_true", help="no progress bar (shown on a terminal)")
    p.add_argument(
        "--ablation",
        action="store_true",
        help="one row per lever of the grip (design §3.11)"
        " on and off, with the first solver of --solvers (default gn_qp for the ablation)",
    )


def suites(n: int, seed: int, hand: str, noise_mm: float | None):
    from dextwist import synth

    kw = {} if noise_mm is None else {"noise_mm": noise_mm}
    twist = synth.standard_suite("twist", n=n, seed=seed, hands=(hand,), **kw)
    gestures = synth.standard_suite("gesture", n=max(4, n // 4), seed=seed, hands=(hand,), **kw)
    return twist, gestures


def run(args: argparse.Namespace) -> int:
    from dextwist.pipeline import load_config
    from dextwist.robot.description import load_description

    cfg_name = method_config_name(args)
    solvers = args.solvers.split(",") if args.solvers else [load_config(cfg_name).solver.name]
    if args.ablation:
        methods = ablation_methods(cfg_name, solvers[0])
    else:
        methods = standard_methods(cfg_name, solvers, args.refine.split(","))
    if args.robot:
        for m in methods:
            m.changes["robot"] = args.robot
    if args.suite == "families":
        return run_families(args, methods)
    hand = load_description(args.robot or methods[0].build().robot).hand
    t0 = time.perf_counter()
    twist, gestures = suites(args.recordings or 20, args.seed, hand, args.noise_mm)
    bar = not args.no_progress and sys.stderr.isatty()
    rows = evaluate(methods, twist, args.workers, progress=bar)
    g_rows = evaluate(methods[:1], gestures, args.workers, progress=bar)
    robot = args.robot or methods[0].build().robot
    title = (
        f"Table I analog: {robot}, {len(twist)} generated twist recordings "
        f"({sum(len(r) for r in twist)} frames), while the tripod gate is active"
    )
    print(format_table([(lbl, m) for lbl, m, _ in rows], title))
    m0 = rows[0][1]
    print(
        f"\nintent vs true object angle: RMSE {m0.intent_rmse_deg:.2f} deg over {m0.active_frames} "
        f"active frames, {m0.episodes} grips; false activations on {len(gestures)} gesture "
        f"recordings: {g_rows[0][2]} frames"
    )
    print(f"({time.perf_counter() - t0:.1f} s, {args.workers} workers)")
    return 0


def run_families(args: argparse.Namespace, methods) -> int:
    """Table I per scenario family (report seeds unless ``--seeds tuning``)."""
    from dextwist.synth.families import FAMILIES, get_family, report_seeds, tuning_seeds

    names = args.families.split(",") if args.families else list(FAMILIES)
    fams = [get_family(n) for n in names]
    n = args.recordings or 6
    seeds = (report_seeds if args.seeds == "report" else tuning_seeds)(n, start=args.seed)
    robot = args.robot or methods[0].build().robot
    t0 = time.perf_counter()
    print(
        f"Table I per scenario family: {robot} (left hands on its left counterpart), {args.seeds} seeds "
        f"{seeds[0]}-{seeds[-1]}; RMSE/MAE/rho: theta_robot vs theta_task while active; truth RMSE: "
        f"theta_robot vs the true twist over each true grip; > v lim %: frames with a joint command "
        f"faster than its velocity limit"
    )
    for fam in fams:
        recs = [fam.make(s) for s in seeds]
        frames = sum(len(r) for r in recs)
        rows = evaluate(methods, recs, args.workers, progress=not args.no_progress and sys.stderr.isatty())
        title = f"\n[{fam.name}] {fam.description}: {len(recs)} recordings, {frames} frames"
        print(format_table([(lbl, m) for lbl, m, _ in rows], title, truth=True))
        if not fam.twist:
            print("false activations (frames): " + ", ".join(f"{lbl} {fa}" for lbl, _, fa in rows))
    print(f"({time.perf_counter() - t0:.1f} s, {args.workers} workers)")
    return 0
