"""Batch-retarget a folder of recordings on Ray (a local Ray, or a cluster's address).

    python examples/batch_on_ray.py [FOLDER] [-o results/] [--address local] [--workers 2]

Without a folder, two generated recordings are written to a temporary one first (``dextwist synth``).
The same as ``dextwist batch FOLDER -o results/ --backend ray``. Each result file holds the joint
commands and diagnostics of one recording (docs/batch.md); a second run with ``resume=True`` skips
the ones already done.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from dextwist import synth
from dextwist.batch import run_batch
from dextwist.pipeline import load_config


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", nargs="?", help="folder of recordings (default: two generated ones)")
    p.add_argument("-o", "--output", default="results")
    p.add_argument("--address", default="local", help="'local' or a Ray cluster address")
    p.add_argument("--workers", type=int, default=2, help="local Ray CPUs")
    p.add_argument("-n", type=int, default=2, help="generated recordings when no folder is given")
    args = p.parse_args(argv)

    folder = args.folder
    if folder is None:
        folder = tempfile.mkdtemp(prefix="dextwist_recs_")
        synth.write_suite(folder, "twist", n=args.n, hands=("right",))  # the default robot: right
    inputs = sorted(Path(folder).glob("*.npz"))
    summary = run_batch(
        inputs,
        args.output,
        load_config("default"),
        backend="ray",
        workers=args.workers,
        ray_address=args.address,
        progress=False,
    )
    print(summary.table())
    print(f"{summary.frames_run} frames in {summary.wall_time:.1f} s on {summary.workers} Ray workers")


if __name__ == "__main__":
    main()
