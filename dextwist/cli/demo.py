"""``dextwist demo``: the README's main job on an embedded default — generate, retarget, evaluate."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from dextwist.evaluation import standard_methods
from dextwist.evaluation.metrics import format_table, tracking_metrics
from dextwist.evaluation.runner import run_recording, save_result
from dextwist.pipeline.retargeter import Retargeter
from dextwist.recording import load_recording, save_recording


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default=None, help="bundled robot (default: the default config's)")
    p.add_argument("--solver", default="gn_qp")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "-o",
        "--out-dir",
        default=None,
        help="where to keep the recording and results (default: a temporary folder, removed at the end)",
    )


def run(args: argparse.Namespace) -> int:
    if args.out_dir:
        return _run(args, Path(args.out_dir))
    with tempfile.TemporaryDirectory(prefix="dextwist-demo-") as tmp:
        code = _run(args, Path(tmp))
    print("(the recording and results were in a temporary folder, now removed: -o DIR keeps them)")
    return code


def _run(args: argparse.Namespace, out: Path) -> int:
    from dextwist import synth

    out.mkdir(parents=True, exist_ok=True)
    rec = synth.make_twist_recording(args.seed, noise_mm=1.0, n_grips=4)
    rec_path = save_recording(out / "twist.npz", rec)
    rec = load_recording(rec_path)
    print(
        f"generated {rec_path}: {len(rec)} frames at {rec.rate:.0f} Hz, "
        f"true total twist {np.degrees(rec.truth['truth_theta'][-1]):.1f} deg over 4 grips"
    )
    methods = standard_methods("default", (args.solver,))
    rows = []
    for m in methods:
        if args.robot:
            m.changes["robot"] = args.robot
        rt = Retargeter(m.build())
        res = run_recording(rt, rec)
        path = save_result(
            out / f"result_{'vector' if m.changes['mode'] == 'vector' else 'dextwist'}.npz", res
        )
        rows.append((m.label, tracking_metrics([res])))
        print(
            f"  {m.label:22s}: theta_task {np.degrees(res['theta_task'][-1]):7.1f} deg, "
            f"theta_robot {np.degrees(res['theta_robot'][-1]):7.1f} deg, "
            f"median {np.median(res['solve_time']) * 1e3:.3f} ms/frame -> {path}"
        )
    print()
    print(format_table(rows, f"{rt.desc.name}, this recording, while the tripod gate is active"))
    return 0
