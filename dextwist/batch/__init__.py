"""Retarget whole datasets: one task per recording, run serially, on a local process pool or on Ray.

>>> from dextwist.batch import run_batch, expand_inputs          # doctest: +SKIP
>>> summary = run_batch(expand_inputs(["data/*.hdf5"]), "out", config, backend="pool")
>>> print(summary.table())

See docs/batch.md for the command line (``dextwist batch``), Ray clusters and the design choices
(recordings are never split; ``solve_time`` is the only array that differs between runs).
"""

from dextwist.batch.backends import BACKENDS, default_workers, run_pool, run_ray, run_serial
from dextwist.batch.core import (
    SUMMARY_NAME,
    BatchSummary,
    deterministic_arrays,
    expand_inputs,
    plan_tasks,
    results_identical,
    run_batch,
)
from dextwist.batch.tasks import CRASH_ONCE_ENV, BatchTask, TaskOutcome, config_digest, run_task

__all__ = [
    "BACKENDS",
    "CRASH_ONCE_ENV",
    "SUMMARY_NAME",
    "BatchSummary",
    "BatchTask",
    "TaskOutcome",
    "config_digest",
    "default_workers",
    "deterministic_arrays",
    "expand_inputs",
    "plan_tasks",
    "results_identical",
    "run_batch",
    "run_pool",
    "run_ray",
    "run_serial",
    "run_task",
]
