"""``dextwist retarget REC.npz -o RESULT.npz``: retarget one recording, write the result contract."""

from __future__ import annotations

import argparse

import numpy as np

from dextwist.cli.common import add_pipeline_arguments, add_recording_arguments, config_from_args, print_held
from dextwist.datasets import open_recording
from dextwist.evaluation.runner import run_recording, save_result
from dextwist.pipeline.retargeter import Retargeter


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "recording", help="recording: .npz (design §5), EgoDex .hdf5 or avp-stream .jsonl (docs/batch.md)"
    )
    p.add_argument("-o", "--output", required=True, help="result .npz to write")
    add_recording_arguments(p)
    add_pipeline_arguments(p)


def run(args: argparse.Namespace) -> int:
    rec = open_recording(args.recording, hand=args.hand, rate=args.rate)
    rt = Retargeter(config_from_args(args))
    res = run_recording(rt, rec)
    save_result(args.output, res)
    a = res["active"]
    ms = np.median(res["solve_time"]) * 1e3
    n_hover = int(np.asarray(res["restarted"], bool).sum())
    grips = int(res["episode"].max(initial=0)) - n_hover
    hovers = f" (and {n_hover} hover{'s' * (n_hover != 1)}, not grips)" if n_hover else ""
    print(
        f"{len(rec)} frames, {int(a.sum())} active in {grips} grips{hovers}; "
        f"theta_task {np.degrees(res['theta_task'][-1]):.1f} deg, theta_robot "
        f"{np.degrees(res['theta_robot'][-1]):.1f} deg; median {ms:.3f} ms/frame -> {args.output}"
    )
    print_held(res["held"])
    return 0
