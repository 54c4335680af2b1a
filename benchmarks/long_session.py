"""Long sessions: is |θ_robot − θ_task| bounded over 10⁵ frames, and is memory flat?

    python benchmarks/long_session.py [--frames 100000] [--solver casadi] [--strategy fingers]
                                      [--robot allegro_right] [--every 10000] [--seed 0]

One retargeter runs generated twist sessions (``dextwist.synth.standard_suite``, 6 recordings of 4 grips,
looped end to end with 0.5 s between them, timestamps continuing) without a reset, as one hour of
teleoperation would (30 Hz × 3600 s = 108 000 frames). At every ``--every`` frames it prints the gap
θ_robot − θ_task (deg) at that frame, the largest |gap| so far, how many grips have passed, the resident
memory (MiB) and the wall time. Both stages run on ``--solver``.
"""

from __future__ import annotations

import argparse
import math
import time

from dextwist.pipeline.config import load_config, replace_config
from dextwist.pipeline.retargeter import Retargeter
from dextwist.synth import standard_suite


def rss_mib() -> float:
    """Resident memory of this process (MiB), from /proc (Linux)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100_000)
    ap.add_argument("--every", type=int, default=10_000)
    ap.add_argument("--solver", default="casadi")
    ap.add_argument("--strategy", default="fingers", choices=("fingers", "ratchet"))
    ap.add_argument("--robot", default="allegro_right")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    cfg = replace_config(
        load_config(args.robot),
        {
            "solver": {"name": args.solver, "options": {}},
            "vector": {"solver": {"name": args.solver, "options": {}}},
            "twist": {"grip": {"strategy": args.strategy}},
        },
    )
    rt = Retargeter(cfg)
    recs = standard_suite("twist", n=6, seed=args.seed)
    prepared = [(rt.prepare(r), (r.timestamps - r.timestamps[0]).tolist()) for r in recs]

    print(
        f"{args.robot}, {args.solver}, strategy {args.strategy}: {args.frames} frames of looped "
        f"generated sessions (seed {args.seed})\n"
    )
    print("| frames | gap θ_robot − θ_task ° | max abs gap so far ° | grips | RSS MiB | wall s |")
    print("|---|---|---|---|---|---|")
    k, i, t_off, grips, worst = 0, 0, 0.0, 0, 0.0
    was_active = False
    t0 = time.perf_counter()
    while k < args.frames:
        inputs, ts = prepared[i % len(prepared)]
        for j, t in enumerate(ts):
            r = rt.step_prepared(inputs, j, t_off + t)
            k += 1
            gap = math.degrees(r.theta_robot - r.intent.theta_task)
            worst = max(worst, abs(gap))
            grips += int(r.intent.active and not was_active)
            was_active = r.intent.active
            if k % args.every == 0:
                print(
                    f"| {k} | {gap:.2f} | {worst:.2f} | {grips} | {rss_mib():.0f} | "
                    f"{time.perf_counter() - t0:.0f} |",
                    flush=True,
                )
            if k >= args.frames:
                break
        t_off += ts[-1] + 0.5
        i += 1


if __name__ == "__main__":
    main()
