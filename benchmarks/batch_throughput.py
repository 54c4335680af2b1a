"""Batch throughput: frames per second of `dextwist batch` backends on generated recordings.

    python benchmarks/batch_throughput.py [--recordings 96] [--grips 8] [--workers N] [--solver casadi]
                                          [--vector-solver NAME] [--backends serial,pool,ray] [--profile]

For each backend it times a whole batch (wall clock, from submitting the first task to the last result
written; the best of ``--repeat`` runs) with 1 worker and with N workers (default: every core), and
prints frames/s, frames/s per worker, the speedup from 1 to N workers and the scaling efficiency
(speedup / N). The pool's time includes starting its worker processes (spawn + imports + building the
retargeter); Ray is started (and its workers warmed) before the clock, since a cluster is started
once for many batches (its start-up is printed separately). ``--profile`` runs one recording under
cProfile in this process and prints the top entries.

The default batch (96 recordings of 8 grips, about 54 000 frames, some 16 s of work per core) is long
enough that a pool's start-up (about half a second per worker: spawning, imports, building the
retargeter and its first solves) is a small part of it, as it is for a dataset; with a few short
recordings the speedup mostly measures start-up (``--recordings 48`` shows the effect).
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import io
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

from dextwist.batch import default_workers, run_batch
from dextwist.batch.demo import demo_recording
from dextwist.pipeline.config import SolverConfig, load_config
from dextwist.recording import load_recording, save_recording


def make_inputs(folder: Path, n: int, grips: int) -> tuple[list[Path], int]:
    paths, frames = [], 0
    for s in range(n):
        rec = demo_recording(100 + s, n_grips=grips)
        paths.append(save_recording(folder / f"rec{s:03d}.npz", rec))
        frames += len(rec)
    return paths, frames


def time_batch(paths, out: Path, cfg, backend: str, workers: int) -> tuple[float, int, float]:
    """(wall seconds, frames, worker CPU seconds) of one batch."""
    t0 = time.perf_counter()
    s = run_batch(paths, out, cfg, backend=backend, workers=workers, progress=False, write_summary=False)
    dt = time.perf_counter() - t0
    if s.failed:
        raise SystemExit(f"{backend} x{workers}: failures:\n{s.table()}")
    return dt, s.frames_run, s.cpu_seconds


def profile_one(path: Path, cfg, top: int) -> str:
    from dextwist.evaluation.runner import run_recording
    from dextwist.pipeline.retargeter import Retargeter

    rec = load_recording(path)
    rt = Retargeter(cfg)
    run_recording(rt, rec)  # warm (caches, imports)
    pr = cProfile.Profile()
    t0 = time.perf_counter()
    pr.enable()
    run_recording(rt, rec)
    pr.disable()
    dt = time.perf_counter() - t0
    buf = io.StringIO()
    buf.write(
        f"cProfile of one worker: {len(rec)} frames in {dt:.2f} s under the profiler "
        f"({len(rec) / dt:.0f} frames/s profiled)\n"
    )
    st = pstats.Stats(pr, stream=buf)
    st.sort_stats("tottime").print_stats(top)
    st.sort_stats("cumulative").print_stats(top)
    return buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--recordings", type=int, default=96)
    ap.add_argument("--grips", type=int, default=8, help="grips per generated recording (~70 frames each)")
    ap.add_argument("--workers", type=int, default=default_workers(), help="the 'all cores' worker count")
    ap.add_argument("--solver", default="casadi", help="backend of the twist refinement")
    ap.add_argument(
        "--vector-solver", default=None, help="backend of the vector stage (default: the same as --solver)"
    )
    ap.add_argument("--config", default="allegro_right")
    ap.add_argument("--backends", default="serial,pool,ray")
    ap.add_argument("--profile", action="store_true", help="cProfile one recording and print the top entries")
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument(
        "--repeat",
        type=int,
        default=1,
        help="time each case this many times, keep the best (the machine may be shared)",
    )
    args = ap.parse_args(argv)

    cfg = load_config(args.config)
    vector_solver = args.vector_solver or args.solver
    cfg = cfg.replace(
        solver=SolverConfig(args.solver, dict(cfg.solver.options)),
        vector=dataclasses.replace(
            cfg.vector, solver=SolverConfig(vector_solver, dict(cfg.vector.solver.options))
        ),
    )
    backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    rows = []
    with tempfile.TemporaryDirectory(prefix="dextwist-bench-") as tmp:
        tmp = Path(tmp)
        paths, frames = make_inputs(tmp / "in", args.recordings, args.grips)
        print(
            f"{len(paths)} generated recordings, {frames} frames; solvers: vector stage {vector_solver}, "
            f"twist {args.solver}; "
            f"{os.cpu_count()} CPUs visible, {default_workers()} usable; python {sys.version.split()[0]}; "
            f"load average {os.getloadavg()[0]:.2f} at the start"
        )
        ray_init = []
        for backend in backends:
            counts = [1] if backend == "serial" else sorted({1, args.workers})
            if backend == "ray":
                try:
                    import ray
                except ImportError:
                    print("ray: not installed, skipped")
                    continue
            base = None
            for n in counts:
                if backend == "ray":  # a local Ray with n CPUs, started and warmed outside the clock
                    t0 = time.perf_counter()
                    ray.init(
                        num_cpus=n, include_dashboard=False, configure_logging=False, log_to_driver=False
                    )
                    ray_init.append(time.perf_counter() - t0)
                    time_batch(paths[:n], tmp / f"warm-{n}", cfg, backend, n)
                try:
                    dt, fr, cpu = min(
                        time_batch(paths, tmp / f"out-{backend}-{n}-{r}", cfg, backend, n)
                        for r in range(args.repeat)
                    )
                finally:
                    if backend == "ray":
                        ray.shutdown()
                fps = fr / dt
                base = base or fps
                rows.append((backend, n, fr, dt, fps, fps / n, fr / cpu, fps / base, fps / base / n))
                print(
                    f"  {backend:6s} x{n}: {fr} frames in {dt:.2f} s = {fps:.0f} frames/s "
                    f"({fr / cpu:.0f} frames per worker CPU-second)",
                    flush=True,
                )
        print()
        head = (
            "backend",
            "workers",
            "frames",
            "wall (s)",
            "frames/s",
            "frames/s/worker",
            "frames/CPU-s",
            "speedup",
            "efficiency",
        )
        table = [head] + [
            (
                b,
                str(n),
                str(fr),
                f"{dt:.2f}",
                f"{fps:.0f}",
                f"{pw:.0f}",
                f"{pc:.0f}",
                f"{sp:.2f}x",
                f"{eff:.0%}",
            )
            for b, n, fr, dt, fps, pw, pc, sp, eff in rows
        ]
        w = [max(len(r[i]) for r in table) for i in range(len(head))]
        for k, r in enumerate(table):
            print("  ".join(c.ljust(w[0]) if i == 0 else c.rjust(w[i]) for i, c in enumerate(r)))
            if k == 0:
                print("  ".join("-" * x for x in w))
        if ray_init:
            print(
                f"(Ray start-up, not in the table: {max(ray_init):.1f} s at most; the pool's times include "
                "spawning its workers)"
            )
        print(
            f"frames/CPU-s: frames per CPU-second spent in the workers' tasks (reading + retargeting), "
            f"unaffected by other load; load average {os.getloadavg()[0]:.2f} at the end"
        )
        if args.profile:
            print()
            print(profile_one(paths[0], cfg, args.top))
    return 0


if __name__ == "__main__":
    sys.exit(main())
