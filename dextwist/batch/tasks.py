"""One batch task = one whole recording; what a worker runs for it, wherever it runs.

A worker opens the recording (any format of :mod:`dextwist.datasets`), retargets every frame with a
:class:`~dextwist.pipeline.retargeter.Retargeter` (built once per worker process and config, and
:meth:`~dextwist.pipeline.retargeter.Retargeter.reset` before every recording, so a result does not
depend on which worker ran it or what it ran before) and returns the result arrays to the driver,
which writes them. A failure inside a task (an unreadable file, a bad recording) comes back as a
``failed`` :class:`TaskOutcome` with the reason; only the death of the worker process itself is left to
the backend (which retries the task).
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dextwist.pipeline.config import RetargeterConfig

#: Test hook: ``NAME::MARKER`` makes a *worker process* (never the driver) die with ``os._exit`` when it
#: starts a task whose name contains NAME, the first time only (it creates the file MARKER); with an
#: empty MARKER (``NAME::``) every time.
CRASH_ONCE_ENV = "DEXTWIST_BATCH_CRASH_ONCE"

ProgressFn = Callable[[int, int], None]  # (task index, frames done so far)


@dataclass(frozen=True)
class BatchTask:
    """A recording to retarget.

    Attributes:
        index: position in the batch (stable across retries).
        name: display name (the input path relative to the inputs' common folder).
        input: path of the recording file.
        output: path of the result ``.npz`` the driver writes.
        hand, rate: reading options (see :func:`dextwist.datasets.open_recording`).
        payload: the file's bytes, shipped to workers that cannot see the input path (Ray clusters).
    """

    index: int
    name: str
    input: str
    output: str
    hand: str | None = None
    rate: float | None = None
    payload: bytes | None = None

    def with_payload(self) -> BatchTask:
        return dataclasses.replace(self, payload=Path(self.input).read_bytes())


@dataclass
class TaskOutcome:
    """What became of one task (the ``result`` arrays travel to the driver and are then dropped)."""

    index: int
    name: str
    output: str
    status: str  # ok, failed, skipped
    frames: int = 0
    activations: int = 0
    theta_task_deg: float = float("nan")
    theta_robot_deg: float = float("nan")
    seconds: float = 0.0
    cpu_seconds: float = 0.0
    error: str = ""
    attempts: int = 1
    result: dict[str, np.ndarray] | None = field(default=None, repr=False)

    def summary_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d.pop("result")
        return d


def config_digest(config: RetargeterConfig) -> str:
    """A stable digest of everything in ``config`` that changes results (its source path excluded)."""
    hit = _DIGESTS.get(id(config))
    if hit is not None and hit[0] is config:  # configs are frozen: one digest per object
        return hit[1]
    with np.printoptions(precision=17, threshold=1 << 30, floatmode="maxprec"):
        text = repr(dataclasses.replace(config, source=""))
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    _DIGESTS.clear()  # a batch has one configuration
    _DIGESTS[id(config)] = (config, digest)
    return digest


_DIGESTS: dict[int, tuple[RetargeterConfig, str]] = {}


def stats_of(result: dict[str, np.ndarray]) -> dict:
    """frames, activations (gate rising edges), final θ_task and θ_robot (deg) of a result."""
    active = np.asarray(result["active"], bool)
    frames = int(active.shape[0])
    rises = int(np.count_nonzero(active[1:] & ~active[:-1]) + (1 if frames and active[0] else 0))

    def last(key: str) -> float:
        return float(np.degrees(result[key][-1])) if frames else float("nan")

    return {
        "frames": frames,
        "activations": rises,
        "theta_task_deg": last("theta_task"),
        "theta_robot_deg": last("theta_robot"),
    }


# ---- inside a worker process -----------------------------------------------------------------------
_RETARGETERS: dict[str, object] = {}
IN_WORKER = False  # set by the pool initializer and the Ray entry point
_BLAS_LIMITED = False


def enter_worker() -> None:
    """Make this process a batch worker (idempotent): one task runs at a time on one core, so the
    BLAS libraries (numpy's and scipy's OpenBLAS) get one thread. Their thread pools only ever see
    3×3 to 16×16 products here, and their idle threads spin on the other cores, taking CPU from the
    other workers (measured: 4 % of a worker's CPU time)."""
    global IN_WORKER, _BLAS_LIMITED
    IN_WORKER = True
    if not _BLAS_LIMITED:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1, user_api="blas")
        _BLAS_LIMITED = True


def _retargeter(config: RetargeterConfig, digest: str):
    from dextwist.pipeline.retargeter import Retargeter

    rt = _RETARGETERS.get(digest)
    if rt is None:
        _RETARGETERS.clear()  # one config at a time is all a batch needs
        rt = _RETARGETERS[digest] = Retargeter(config)
    return rt


def _maybe_crash(task: BatchTask) -> None:
    spec = os.environ.get(CRASH_ONCE_ENV)
    if not (IN_WORKER and spec and "::" in spec):
        return
    name, marker = spec.split("::", 1)
    if name and name in task.name:
        if not marker:
            os._exit(17)
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return
        os.close(fd)
        os._exit(17)


def _open(task: BatchTask):
    from dextwist.datasets import open_recording

    if task.payload is None:
        return open_recording(task.input, hand=task.hand, rate=task.rate)
    suffix = "".join(Path(task.input).suffixes[-1:])
    fd, tmp = tempfile.mkstemp(prefix="dextwist-batch-", suffix=suffix)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(task.payload)
        rec = open_recording(tmp, hand=task.hand, rate=task.rate)
        rec.source = task.input
        return rec
    finally:
        os.unlink(tmp)


def run_task(
    task: BatchTask,
    config: RetargeterConfig,
    *,
    progress: ProgressFn | None = None,
    chunk_frames: int = 0,
    attempts: int = 1,
) -> TaskOutcome:
    """Retarget one recording; never raises for a bad input (the outcome says ``failed`` and why).

    ``progress(index, frames_done)`` is called every ``chunk_frames`` frames (0: only at the end).
    """
    from dextwist.evaluation.runner import run_recording

    _maybe_crash(task)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        digest = config_digest(config)
        rec = _open(task)
        rt = _retargeter(config, digest)
        on_frame = None
        if progress is not None and chunk_frames > 0:

            def on_frame(t: int, _r, _n=chunk_frames) -> None:
                if (t + 1) % _n == 0:
                    progress(task.index, t + 1)

        res = run_recording(rt, rec, reset=True, on_frame=on_frame)
        res["batch_source"] = np.array(task.name)
        res["config_digest"] = np.array(digest)
    except Exception as e:  # a bad input must not stop the batch
        msg = str(e).strip().splitlines()[0] if str(e).strip() else ""
        return TaskOutcome(
            task.index,
            task.name,
            task.output,
            "failed",
            seconds=time.perf_counter() - t0,
            error=f"{type(e).__name__}: {msg}",
            attempts=attempts,
        )
    return TaskOutcome(
        task.index,
        task.name,
        task.output,
        "ok",
        seconds=time.perf_counter() - t0,
        cpu_seconds=time.process_time() - c0,
        attempts=attempts,
        result=res,
        **stats_of(res),
    )
