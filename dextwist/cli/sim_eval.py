"""``dextwist sim-eval``: Table II analog — the simulated object's angle against the operator's intent,
vector baseline vs DexTwist per solver, on fixed generated recordings (docs/simulation.md)."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from dextwist.cli.common import OBJECT_STRATEGIES, method_config_name, positive_int
from dextwist.cli.sim import add_sim_arguments, sim_config_from_args, squeeze_changes


def _slug(label: str) -> str:
    return label.lower().replace(" ", "_").replace("[", "").replace("]", "").replace(",", "")


def with_strategies(methods: list, strategies: list[str]) -> list:
    """The methods with each DexTwist method once per grip strategy (``fingers`` keeps the config's
    own; ``ratchet`` is labelled as such)."""
    from dextwist.errors import ConfigError
    from dextwist.evaluation import Method
    from dextwist.pipeline.grip import STRATEGIES

    bad = [s for s in strategies if s not in STRATEGIES]
    if bad or not strategies:
        raise ConfigError(f"--strategies: each must be one of {STRATEGIES}, got {','.join(bad)!r}")
    out = []
    for m in methods:
        if m.changes.get("mode") != "dextwist":
            out.append(m)
            continue
        for s in strategies:
            if s == "fingers":
                out.append(m)
                continue
            twist = dict(m.changes.get("twist", {}))
            twist["grip"] = {**twist.get("grip", {}), "strategy": s}
            label = m.label[:-1] + f", {s}]" if m.label.endswith("]") else f"{m.label} [{s}]"
            out.append(Method(label, m.config, {**m.changes, "twist": twist}))
    return out


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default=None, help="bundled robot or role file (default: the config's robot)")
    p.add_argument("--config", default=None, help="config name or TOML path")
    p.add_argument("--solvers", default="gn_qp", help="comma-separated solver backends (default gn_qp)")
    p.add_argument("--refine", default="warm", help="comma-separated refine modes: restart,warm")
    p.add_argument(
        "--strategies",
        default=None,
        help="comma-separated grip strategies of the DexTwist rows: fingers (the tripod joints turn the "
        "grip), ratchet (the arm turns it while the fingers hold), key (a face pinch on a key's bow, "
        "turned by the arm), bolt (the ratchet following a bolt's head along its axis; docs/simulation.md); "
        "default fingers,ratchet, with --object key: key, with --object bolt: bolt",
    )
    p.add_argument(
        "-n",
        "--recordings",
        type=positive_int,
        default=None,
        help="number of twist recordings of the standard suite (default 9: every direction), or per "
        "family with --family (default 4)",
    )
    p.add_argument(
        "--family",
        default=None,
        help="a scenario family of dextwist.synth.families (world_cap, regrasp_quick, bolt_drive, ...) "
        "or 'all' (every twist family of the --object: cap families for a cap, bolt_drive for a bolt): "
        "Table II per family in the operator's world, -n recordings each (default 4), report seeds; "
        "without it, the standard suite (--object bolt: all)",
    )
    p.add_argument(
        "--seeds",
        choices=["report", "tuning"],
        default="report",
        help="--family: report seeds (1000+, never used for a choice; default) or tuning seeds (0-999)",
    )
    p.add_argument("--no-vector", action="store_true", help="leave out the vector baseline's row")
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="first seed: of the standard suite, or with --family an offset into the report/tuning seeds",
    )
    p.add_argument("--noise-mm", type=float, default=None, help="tracking noise of the suite (mm)")
    p.add_argument("--workers", type=positive_int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--plot-dir", default=None, help="write one figure per method and recording here")
    p.add_argument("--save-dir", default=None, help="write every simulated result .npz here")
    p.add_argument("--no-progress", action="store_true")
    add_sim_arguments(p)


def run(args: argparse.Namespace) -> int:
    import sys

    from dextwist import synth
    from dextwist.evaluation import standard_methods
    from dextwist.robot.description import load_description
    from dextwist.sim.evaluation import LEGEND, format_sim_table, run_sim_methods, sim_metrics

    cfg_name = method_config_name(args)
    kind = getattr(args, "object", None)
    key = kind == "key"
    if args.strategies is None:  # the object's own strategy, or both general ones for a cap or knob
        args.strategies = OBJECT_STRATEGIES.get(kind, "fingers,ratchet")
    if key and not args.family:
        args.family = "key_unlock"  # (the standard suite's 100-250° twists cannot respect a lock's range)
    methods = with_strategies(
        standard_methods(cfg_name, args.solvers.split(","), args.refine.split(",")),
        args.strategies.split(","),
    )
    extra = squeeze_changes(args)
    for m in methods:
        if args.robot:
            m.changes["robot"] = args.robot
        if extra and m.changes.get("mode") == "dextwist":
            m.changes["twist"] = {**m.changes.get("twist", {}), **extra["twist"]}
    if args.no_vector:
        methods = [m for m in methods if m.changes.get("mode") == "dextwist"]
    robot = methods[0].build().robot
    scfg = sim_config_from_args(args)
    t0 = time.perf_counter()
    progress = not args.no_progress and sys.stderr.isatty()
    if scfg.object.kind == "bolt" and not args.family:
        args.family = "all"  # the standard suite twists caps: a bolt is driven by the bolt families
    if args.family:
        return _run_families(args, methods, robot, scfg, progress, t0)
    hand = load_description(robot).hand
    kw = {} if args.noise_mm is None else {"noise_mm": args.noise_mm}
    n = 9 if args.recordings is None else args.recordings
    recs = synth.standard_suite("twist", n=n, seed=args.seed, hands=(hand,), **kw)
    res = run_sim_methods(methods, recs, scfg, workers=args.workers, progress=progress)
    rows = [(m.label, sim_metrics(res[m.label])) for m in methods]
    title = (
        f"Table II analog (PyBullet): {robot}, object {scfg.object.kind}, {len(recs)} generated twist "
        f"recordings ({sum(len(r) for r in recs)} frames), object angle vs θ_task while the gate is on"
    )
    print(format_sim_table(rows, title))
    print()
    print(format_sim_table(rows, "physics diagnostics (same runs)", columns="diagnostics"))
    print(LEGEND)
    if args.save_dir:
        from dextwist.evaluation.runner import save_result

        for m in methods:
            for i, r in enumerate(res[m.label]):
                save_result(Path(args.save_dir) / f"{_slug(m.label)}_{i:02d}.npz", r)
        print(f"results -> {args.save_dir}/")
    if args.plot_dir:
        from dextwist.sim.plot import plot_sim

        out = Path(args.plot_dir)
        for m in methods:
            for i, r in enumerate(res[m.label]):
                plot_sim(
                    r,
                    out / f"{_slug(m.label)}_{i:02d}.png",
                    title=f"{m.label} · recording {i} · {recs[i].source}",
                )
        print(f"figures -> {out}/")
    print(f"({time.perf_counter() - t0:.1f} s, {args.workers} workers)")
    return 0


def _run_families(args, methods, robot, scfg, progress: bool, t0: float) -> int:
    from dextwist.sim.evaluation import FAMILY_LEGEND, KEY_LEGEND, format_sim_table
    from dextwist.sim.families import family_seeds, require_grips, run_family, twist_family_names

    kind = scfg.object.kind  # 'all': the families of this object (the cap's for an object none holds)
    names = (
        (twist_family_names(kind) or twist_family_names("cap"))
        if args.family == "all"
        else args.family.split(",")
    )
    require_grips(names)  # every family, before any is run
    n = 4 if args.recordings is None else args.recordings
    seeds = family_seeds(n, args.seeds, start=args.seed)
    rows = []
    runs = []
    for name in names:
        run = run_family(name, methods, robot, seeds, scfg, workers=args.workers, progress=progress)
        runs.append(run)
        hands = "/".join(sorted({r.hand for r in run.recordings}))
        rows.extend((f"{name} ({hands}) · {label}", m) for label, m in run.metrics.items())
    title = (
        f"Table II per family (PyBullet, operator's world): {robot}, object {scfg.object.kind}, {n} "
        f"{args.seeds} seeds per family ({seeds[0]}–{seeds[-1]})"
    )
    print(format_sim_table(rows, title, columns="family"))
    print()
    print(format_sim_table(rows, "the same runs: Table II's main columns"))
    if scfg.object.kind == "key":
        print()
        print(format_sim_table(rows, "the same runs: the lock", columns="key"))
    print(FAMILY_LEGEND)
    if scfg.object.kind == "key":
        print(KEY_LEGEND)
    if scfg.object.kind == "bolt":
        from dextwist.sim.bolt_eval import LEGEND, bolt_metrics, format_bolt_table

        rows_b = [
            (f"{run.family} · {label}", bolt_metrics(rs)) for run in runs for label, rs in run.results.items()
        ]
        print()
        print(format_bolt_table(rows_b, "the bolt: advance along its axis vs pitch × turns"))
        print(LEGEND)
    if args.save_dir:
        from dextwist.evaluation.runner import save_result

        for run in runs:
            for label, rs in run.results.items():
                for seed, r in zip(seeds, rs, strict=True):
                    save_result(Path(args.save_dir) / f"{run.family}_{_slug(label)}_{seed}.npz", r)
        print(f"results -> {args.save_dir}/")
    if args.plot_dir:
        from dextwist.sim.plot import plot_sim

        out = Path(args.plot_dir)
        for run in runs:
            for label, rs in run.results.items():
                i = run.worst(label)
                plot_sim(
                    rs[i],
                    out / f"{run.family}_{_slug(label)}_worst.png",
                    title=f"{label} · {run.family}, worst recording (seed {seeds[i]}) · "
                    f"{run.recordings[i].source}",
                )
                if scfg.object.kind == "bolt":
                    from dextwist.sim.bolt_eval import plot_bolt

                    plot_bolt(
                        rs[i],
                        out / f"{run.family}_{_slug(label)}_worst_advance.png",
                        title=f"{label} · {run.family}, seed {seeds[i]}: advance",
                    )
        print(f"figures (the worst recording of each family and method) -> {out}/")
    print(f"({time.perf_counter() - t0:.1f} s, {args.workers} workers)")
    return 0
