"""``dextwist sim-eval``: Table II analog — the simulated object's angle against the operator's intent,
vector baseline vs DexTwist per solver, on fixed generated recordings (docs/simulation.md)."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from dextwist.cli.common import method_config_name
from dextwist.cli.sim import add_sim_arguments, sim_config_from_args, squeeze_changes


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default=None, help="bundled robot (default allegro_right)")
    p.add_argument("--config", default=None, help="config name or TOML path")
    p.add_argument("--solvers", default="gn_qp", help="comma-separated solver backends (default gn_qp)")
    p.add_argument("--refine", default="warm", help="comma-separated refine modes: restart,warm")
    p.add_argument("-n", "--recordings", type=int, default=9,
                   help="number of twist recordings of the standard suite (default 9: every direction)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--noise-mm", type=float, default=None, help="tracking noise of the suite (mm)")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--plot-dir", default=None, help="write one figure per method and recording here")
    p.add_argument("--no-progress", action="store_true")
    add_sim_arguments(p)


def run(args: argparse.Namespace) -> int:
    import sys

    from dextwist import synth
    from dextwist.evaluation import standard_methods
    from dextwist.robot.description import load_description
    from dextwist.sim.evaluation import format_sim_table, run_sim_methods, sim_metrics

    cfg_name = method_config_name(args)
    methods = standard_methods(cfg_name, args.solvers.split(","), args.refine.split(","))
    extra = squeeze_changes(args)
    for m in methods:
        if args.robot:
            m.changes["robot"] = args.robot
        if extra and m.changes.get("mode") == "dextwist":
            m.changes["twist"] = {**m.changes.get("twist", {}), **extra["twist"]}
    robot = methods[0].build().robot
    hand = load_description(robot).hand
    kw = {} if args.noise_mm is None else {"noise_mm": args.noise_mm}
    recs = synth.standard_suite("twist", n=args.recordings, seed=args.seed, hands=(hand,), **kw)
    scfg = sim_config_from_args(args)
    t0 = time.perf_counter()
    progress = not args.no_progress and sys.stderr.isatty()
    res = run_sim_methods(methods, recs, scfg, workers=args.workers, progress=progress)
    rows = [(m.label, sim_metrics(res[m.label])) for m in methods]
    title = (f"Table II analog (PyBullet): {robot}, object {scfg.object.kind}, {len(recs)} generated twist "
             f"recordings ({sum(len(r) for r in recs)} frames), object angle vs θ_task while the gate is on")
    print(format_sim_table(rows, title))
    print("columns: RMSE/MAE/ρ object vs intent (carried over grips); grip RMSE the same per grip; ratio: "
          "object turn / intended turn per grip; kin RMSE θ_robot vs intent; obj-rob object vs θ_robot; rot/"
          "intent Σ|turn per grip| of object/intent; lost: grips with < 2 tips touching most of the grip; "
          "contact%: active frames with ≥ 2 tips touching; force: mean normal force of a touching tip; slip: "
          "sliding per grip (3 tips); idle: object turn between grips; q err: tripod joint tracking error")
    if args.plot_dir:
        from dextwist.sim.plot import plot_sim

        out = Path(args.plot_dir)
        for m in methods:
            for i, r in enumerate(res[m.label]):
                slug = m.label.lower().replace(" ", "_").replace("[", "").replace("]", "").replace(",", "")
                plot_sim(r, out / f"{slug}_{i:02d}.png",
                         title=f"{m.label} · recording {i} · {recs[i].source}")
        print(f"figures -> {out}/")
    print(f"({time.perf_counter() - t0:.1f} s, {args.workers} workers)")
    return 0
