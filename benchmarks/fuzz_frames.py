"""Fuzzed frames through `Retargeter.step`: every input gives a typed error or a safe command.

    python benchmarks/fuzz_frames.py [--frames 10000] [--seed 0] [--backends fd,gn_qp,casadi]
                                     [--hands allegro_right,leap_right]

For each solver backend (twist refinement and vector stage alike) and robot hand it streams ``--frames``
frames of :func:`dextwist.synth.fuzz.fuzz_frames` (a generated twist recording with about half its
frames broken: special values, noise, collapsed tips, another unit, timestamps that go back or jump,
odd confidences, broken wrist poses, values of the wrong type) through one retargeter and counts:

- ``typed``: frames refused by ``HandFrame`` with a :class:`~dextwist.errors.DexTwistError` (the
  wrong-type frames: expected);
- ``untyped``: any other exception, while building the frame or inside ``step`` (must be 0);
- ``step errors``: typed errors raised by ``step`` itself on a frame that ``HandFrame`` accepted (a
  frame of the other hand than the robot's: :class:`~dextwist.errors.HandednessError`, by design; the
  stream goes on with the next frame);
- ``non-finite``, ``out of limit``, ``non-rigid``: commands with a NaN/inf in ``q`` or ``arm_cmd``, a
  joint outside ``[q_lower, q_upper]``, or an ``arm_cmd`` that is not a rigid transform to 1e-6 (must
  be 0);
- ``held``, ``active``: frames held (unusable input) and frames in a grip (the fuzzing must not keep the
  pipeline from gripping at all).

It exits non-zero when a must-be-0 count is not.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import sys
import time
import traceback
import warnings

import numpy as np

from dextwist import synth
from dextwist.arm_math import rigidity_error
from dextwist.errors import DexTwistError
from dextwist.human.frame import HandFrame
from dextwist.pipeline.config import SolverConfig, load_config
from dextwist.pipeline.retargeter import Retargeter
from dextwist.synth.fuzz import fuzz_frames

MUST_BE_ZERO = ("untyped", "non-finite", "out of limit", "non-rigid")


def retargeter(hand: str, backend: str) -> Retargeter:
    cfg = load_config(hand)
    opts = dict(cfg.solver.options) if backend == cfg.solver.name else {}
    vopts = dict(cfg.vector.solver.options) if backend == cfg.vector.solver.name else {}
    cfg = cfg.replace(
        solver=SolverConfig(backend, opts),
        vector=dataclasses.replace(cfg.vector, solver=SolverConfig(backend, vopts)),
    )
    return Retargeter(cfg)


def run(hand: str, backend: str, frames: int, seed: int) -> tuple[collections.Counter, collections.Counter]:
    """Counts (see the module doc) and the untyped exceptions by type and place."""
    rt = retargeter(hand, backend)
    rt.warm_up()
    lo, hi = rt.hand.q_lower, rt.hand.q_upper
    rec = synth.make_twist_recording(seed + 11, n_grips=6, noise_mm=1.0)
    c: collections.Counter = collections.Counter()
    where: collections.Counter = collections.Counter()
    for _, args in fuzz_frames(rec, frames, seed):
        c["frames"] += 1
        try:
            frame = HandFrame(**args)
        except DexTwistError:
            c["typed"] += 1
            continue
        except Exception as e:
            c["untyped"] += 1
            where[_where(e)] += 1
            continue
        try:
            res = rt.step(frame)
        except DexTwistError as e:
            c["step errors"] += 1
            where[f"typed in step: {type(e).__name__}"] += 1
            continue
        except Exception as e:
            c["untyped"] += 1
            where[_where(e)] += 1
            continue
        if not (np.isfinite(res.q).all() and np.isfinite(res.arm_cmd).all()):
            c["non-finite"] += 1
        elif (res.q < lo).any() or (res.q > hi).any():
            c["out of limit"] += 1
        if not rigidity_error(res.arm_cmd) <= 1e-6:
            c["non-rigid"] += 1
        c["held"] += bool(res.held)
        c["active"] += bool(res.intent.active)
    return c, where


def _where(e: BaseException) -> str:
    tb = traceback.extract_tb(e.__traceback__)
    last = tb[-1] if tb else None
    at = f"{last.filename.split('dextwist/')[-1]}:{last.lineno}" if last else "?"
    return f"{type(e).__name__} at {at}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=10_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--backends", default="fd,gn_qp,casadi")
    p.add_argument("--hands", default="allegro_right,leap_right")
    args = p.parse_args(argv)
    cols = ("frames", "typed", "step errors", *MUST_BE_ZERO, "held", "active")
    print("| backend | hand | " + " | ".join(cols) + " | s |")
    print("|---|---|" + "---:|" * (len(cols) + 1))
    bad = 0
    notes = []
    for backend in args.backends.split(","):
        for hand in args.hands.split(","):
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # unit warnings and numpy's overflow warnings
                c, where = run(hand, backend, args.frames, args.seed)
            dt = time.perf_counter() - t0
            print(f"| {backend} | {hand} | " + " | ".join(str(c[k]) for k in cols) + f" | {dt:.0f} |")
            sys.stdout.flush()
            bad += sum(c[k] for k in MUST_BE_ZERO)
            notes += [f"{backend}/{hand}: {n}× {w}" for w, n in where.most_common()]
    for n in notes:
        print(n)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
