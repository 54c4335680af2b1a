"""Retarget real recordings of any supported format and print, per recording, what a user would see.

    python benchmarks/real_recordings.py PATHS... [--hand right|left|both] [--config default]

Columns: frames; ``held %`` (the last command held: the input was unusable); ``held seen %`` (held
although every keypoint the pipeline needs was finite and reported with a confidence above 0, i.e.
during normal tracking); ``> v lim %`` (a joint command faster than its velocity limit, RobotHand.v_max);
``peak rad/s`` (the fastest joint command); ``episodes`` (tripod gate activations); ``θ_task`` at the
end and its largest magnitude (deg); ``ms/frame`` median and 95th percentile of ``Retargeter.step``.
A left hand is retargeted onto the robot's left counterpart when one is bundled (else mirrored).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from dextwist.datasets import open_recording
from dextwist.errors import RecordingError
from dextwist.evaluation.metrics import velocity_over
from dextwist.evaluation.protocol import robot_for_hand
from dextwist.evaluation.runner import run_recording
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.pipeline.config import load_config
from dextwist.pipeline.retargeter import Retargeter


def seen_mask(rt: Retargeter, rec) -> np.ndarray:
    """(T,) every keypoint the pipeline needs is finite and has a confidence above 0."""
    L = rec.layout
    need = [L.wrist, L.index_knuckle, L.middle_knuckle, L.little_knuckle]
    need += [L.tips[r] for r in TRIPOD_ROLES + tuple(rt.desc.vector_fingers)]
    ok = np.isfinite(rec.keypoints[:, need]).all(axis=(1, 2))
    if rec.confidence is not None:
        ok &= (rec.confidence[:, need] > 0).all(axis=1)
    return ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("paths", nargs="+", type=Path)
    ap.add_argument("--hand", default="right", choices=("right", "left", "both"))
    ap.add_argument("--config", default="default", help="config name or TOML path")
    args = ap.parse_args(argv)
    hands = ("right", "left") if args.hand == "both" else (args.hand,)
    base = load_config(args.config)
    cache: dict[str, Retargeter] = {}
    head = (
        f"{'recording':<44} {'hand':>5} {'frames':>6} {'held %':>7} {'held seen %':>11} {'> v lim %':>9} "
        f"{'peak rad/s':>10} {'episodes':>8} {'θ_task°':>8} {'|θ|max°':>8} {'ms med':>7} {'ms p95':>7}"
    )
    print(f"config {args.config}, robot {base.robot} (left hands: {robot_for_hand(base, 'left').robot})")
    print(head)
    print("-" * len(head))
    tot = np.zeros(5)  # frames, held, held seen, over, episodes
    t0 = time.perf_counter()
    for p in args.paths:
        for hand in hands:
            try:
                rec = open_recording(p, hand=hand)
            except RecordingError as e:  # --hand both on a recording of one hand
                if args.hand != "both":
                    raise
                print(f"{p.name[:44]:44s} {hand:>5s}  skipped: {e}")
                continue
            cfg = robot_for_hand(base, rec.hand)
            key = repr(cfg)
            rt = cache.get(key) or cache.setdefault(key, Retargeter(cfg))
            res = run_recording(rt, rec)
            held = res["held"]
            seen = seen_mask(rt, rt.matched(rec))
            over = velocity_over(res)
            dq = np.abs(np.diff(res["q"], axis=0)) / np.maximum(np.diff(res["timestamps"]), 1e-9)[:, None]
            th = np.degrees(res["theta_task"])
            ms = res["solve_time"] * 1e3
            eps = int(res["episode"].max(initial=0))
            T = len(held)
            print(
                f"{str(p.name)[:44]:<44} {hand:>5} {T:>6} {100 * held.mean():>7.2f} "
                f"{100 * (held & seen).mean():>11.2f} {100 * over.mean():>9.2f} "
                f"{dq.max(initial=0.0):>10.2f} {eps:>8} {th[-1]:>8.1f} {np.abs(th).max():>8.1f} "
                f"{np.median(ms):>7.2f} {np.percentile(ms, 95):>7.2f}"
            )
            tot += (T, held.sum(), (held & seen).sum(), over.sum(), eps)
    n = max(tot[0], 1)
    print("-" * len(head))
    print(
        f"{'all':<44} {'':>5} {int(tot[0]):>6} {100 * tot[1] / n:>7.2f} {100 * tot[2] / n:>11.2f} "
        f"{100 * tot[3] / n:>9.2f} {'':>10} {int(tot[4]):>8}"
    )
    print(f"({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
