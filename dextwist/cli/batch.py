"""``dextwist batch INPUT... --robot NAME --solver NAME -o OUTDIR``: retarget a whole dataset.

One result ``.npz`` per recording (the result contract of design §5, written atomically), a progress
bar in frames and frames per second, and a summary table at the end (also written to
``OUTDIR/batch_summary.json``). Inputs are files, folders (every recording inside, recursively) or glob
patterns (quote them so the shell leaves them alone): DexTwist ``.npz``, EgoDex ``.hdf5`` and
avp-stream ``.jsonl``. Exit status 0 when every recording was retargeted (or skipped by --resume),
1 when some failed.
"""

from __future__ import annotations

import argparse

from dextwist.cli.common import add_pipeline_arguments, add_recording_arguments, config_from_args


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "inputs",
        nargs="+",
        metavar="INPUT",
        help="recording files, folders or glob patterns (e.g. 'data/**/*.hdf5')",
    )
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="folder of the result files")
    add_pipeline_arguments(p)
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="worker processes (local Ray: CPUs); default every core; 0 runs serially in this process",
    )
    p.add_argument(
        "--ray",
        default=None,
        metavar="ADDRESS|local",
        help="run on Ray: 'local' starts a local Ray with --workers CPUs, anything else is the "
        "address of a running cluster (auto, ray://head:10001, host:6379)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="skip recordings whose result is already in OUTDIR (made with the same config)",
    )
    p.add_argument(
        "--retries",
        type=int,
        default=2,
        metavar="N",
        help="times a recording is re-run after its worker process died (default 2)",
    )
    p.add_argument(
        "--chunk-frames",
        type=int,
        default=500,
        metavar="N",
        help="workers report progress every N frames (0: per recording). Recordings are "
        "never split: the retargeter's state is sequential (docs/batch.md)",
    )
    add_recording_arguments(p)
    p.add_argument(
        "--compress",
        action="store_true",
        help="deflate the result files (~30 %% smaller; the driver spends ~2.5x longer writing each)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from dextwist.batch import expand_inputs, run_batch
    from dextwist.errors import ConfigError

    if args.workers is not None and args.workers < 0:
        raise ConfigError("--workers must be ≥ 0")
    cfg = config_from_args(args)
    from dextwist.pipeline.retargeter import Retargeter

    Retargeter(cfg)  # an unknown robot or solver is refused here, not once per recording
    inputs = expand_inputs(args.inputs, exclude=args.output)
    _stop_on_sigterm()
    if args.ray:
        backend, workers = "ray", args.workers or None
    elif args.workers == 0:
        backend, workers = "serial", 1
    else:
        backend, workers = "pool", args.workers
    summary = run_batch(
        inputs,
        args.output,
        cfg,
        backend=backend,
        workers=workers,
        ray_address=args.ray or "local",
        resume=args.resume,
        retries=args.retries,
        chunk_frames=args.chunk_frames,
        hand=args.hand,
        rate=args.rate,
        progress=not args.no_progress,
        compress=args.compress,
    )
    print(summary.table())
    return 1 if summary.failed else 0


def _stop_on_sigterm() -> None:
    """SIGTERM ends the batch like Ctrl-C: the workers are stopped, finished results stay, no traceback."""
    import signal

    def stop(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        raise KeyboardInterrupt(f"signal {signal.Signals(signum).name}")

    signal.signal(signal.SIGTERM, stop)
