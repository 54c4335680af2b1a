"""``dextwist demo``: the README's main job on an embedded default — generate, retarget, evaluate."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from dextwist.evaluation import evaluate, standard_methods
from dextwist.metrics import format_table
from dextwist.pipeline.config import load_config
from dextwist.pipeline.retargeter import Retargeter
from dextwist.recording import load_recording, save_recording
from dextwist.runner import run_recording, save_result


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default=None, help="bundled robot (default: the default config's)")
    p.add_argument("--solver", default="gn_qp")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "-o",
        "--out-dir",
        default=None,
        help="where to keep the recording and result (default: a temporary folder)",
    )


def run(args: argparse.Namespace) -> int:
    from dextwist import synth

    out = Path(args.out_dir or tempfile.mkdtemp(prefix="dextwist-demo-"))
    out.mkdir(parents=True, exist_ok=True)
    rec = synth.make_twist_recording(args.seed, noise_mm=1.0, n_grips=4)
    rec_path = save_recording(out / "twist.npz", rec)
    rec = load_recording(rec_path)
    print(
        f"generated {rec_path}: {len(rec)} frames at {rec.rate:.0f} Hz, "
        f"true total twist {np.degrees(rec.truth['truth_theta'][-1]):.1f} deg over 4 grips"
    )
    cfg = load_config(args.robot or "default")
    if args.robot and cfg.robot != args.robot:
        cfg = cfg.replace(robot=args.robot)
    for mode in ("vector", "dextwist"):
        from dextwist.evaluation import apply_changes
        from dextwist.pipeline.config import SolverConfig

        rt = Retargeter(apply_changes(cfg, {"mode": mode, "solver": SolverConfig(args.solver)}))
        res = run_recording(rt, rec)
        path = save_result(out / f"result_{mode}.npz", res)
        print(
            f"  {mode:9s}: theta_task {np.degrees(res['theta_task'][-1]):7.1f} deg, "
            f"theta_robot {np.degrees(res['theta_robot'][-1]):7.1f} deg, "
            f"median {np.median(res['solve_time']) * 1e3:.3f} ms/frame -> {path}"
        )
    methods = standard_methods(args.robot or "default", (args.solver,))
    rows = evaluate(methods, [rec])
    print()
    print(format_table([(lbl, m) for lbl, m, _ in rows], f"{cfg.robot}, this recording, gate active"))
    return 0
