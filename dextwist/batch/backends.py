"""Execution backends: run batch tasks serially, on a local process pool, or on Ray.

Every backend is an iterator of :class:`~dextwist.batch.tasks.TaskOutcome` in completion order, one per
task, exactly once, whatever happens to the workers:

- :func:`run_serial` — in this process, in order (debugging, and the reference for the others);
- :func:`run_pool` — local worker processes (spawned; every core by default), each a single-process
  ``concurrent.futures.ProcessPoolExecutor`` given one task at a time. When a worker process dies, its
  executor breaks (``BrokenProcessPool``): exactly the task it was running is known, it is resubmitted to
  a fresh process, and after ``retries`` deaths it is reported as failed; the other workers go on;
- :func:`run_ray` — one Ray task per recording (``num_cpus=1``, ``max_retries=retries``: Ray resubmits a
  task whose worker died). ``address="local"`` starts a private local Ray with ``num_cpus`` CPUs (and
  stops it afterwards); any other address (``auto``, ``ray://head:10001``, ``10.0.0.5:6379``) connects to
  a running cluster, to which the recordings are shipped as bytes (the workers need no shared
  filesystem, and the driver writes every result).
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from dextwist.batch import tasks as _tasks
from dextwist.batch.tasks import BatchTask, ProgressFn, TaskOutcome, run_task
from dextwist.pipeline.config import RetargeterConfig

BACKENDS = ("serial", "pool", "ray")
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def default_workers() -> int:
    """Every core this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def failed(task: BatchTask, attempts: int, error: str) -> TaskOutcome:
    """The outcome of a task that did not come back (its worker died, or its result was lost)."""
    return TaskOutcome(task.index, task.name, task.output, "failed", attempts=attempts, error=error)


# ---- serial ----------------------------------------------------------------------------------------
def run_serial(
    tasks: Sequence[BatchTask],
    config: RetargeterConfig,
    *,
    progress: ProgressFn | None = None,
    chunk_frames: int = 0,
) -> Iterator[TaskOutcome]:
    from threadpoolctl import threadpool_limits

    # one BLAS thread during the batch (see tasks.enter_worker); the caller's setting is restored after
    with threadpool_limits(1, user_api="blas"):
        for t in tasks:
            yield run_task(t, config, progress=progress, chunk_frames=chunk_frames)


# ---- local process pool ----------------------------------------------------------------------------
_QUEUE = None


def _init_pool_worker(queue, parent_pid: int) -> None:
    global _QUEUE
    _QUEUE = queue
    _tasks.enter_worker()
    die_with_parent(parent_pid)


def die_with_parent(parent_pid: int, poll: float = 0.25) -> None:
    """Make this (worker) process end when its parent ``parent_pid`` does, however the parent ends
    (SIGKILL included), so no idle worker is left holding the caller's pipes or the multiprocessing
    resource tracker alive: on Linux the kernel sends SIGKILL (``PR_SET_PDEATHSIG``); everywhere a
    daemon thread checks ``getppid()`` every ``poll`` seconds. SIGINT is ignored: a Ctrl-C reaches the
    whole process group, and it is the parent that stops its workers (without a traceback in each)."""
    with contextlib.suppress(ValueError):  # not the main thread
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before the line above took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(poll)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="dextwist-parent-watch", daemon=True).start()


def _pool_progress(index: int, frames: int) -> None:
    _QUEUE.put((index, frames))


def _pool_entry(task: BatchTask, config: RetargeterConfig, chunk_frames: int, attempts: int) -> TaskOutcome:
    return run_task(task, config, progress=_pool_progress, chunk_frames=chunk_frames, attempts=attempts)


class _Slot:
    """One worker process: a single-process executor with its own progress queue.

    A pool of independent single-process executors, each given one task at a time, knows exactly which
    task a dead worker was running (a shared ``ProcessPoolExecutor`` breaks as a whole and cannot say).
    """

    def __init__(self, ctx) -> None:
        # its own queue: a worker killed while writing could leave a shared queue's lock held
        self.queue = ctx.SimpleQueue()
        self.executor = ProcessPoolExecutor(
            1, mp_context=ctx, initializer=_init_pool_worker, initargs=(self.queue, os.getpid())
        )

    def drain(self, progress: ProgressFn | None) -> None:
        while not self.queue.empty():
            index, frames = self.queue.get()
            if progress is not None:
                progress(index, frames)

    def close(self) -> None:
        self.executor.shutdown(wait=True, cancel_futures=True)

    def kill(self) -> None:
        """Stop the worker now (the batch was interrupted): terminate its process, then shut down."""
        procs = list((getattr(self.executor, "_processes", None) or {}).values())
        for p in procs:
            with contextlib.suppress(Exception):
                p.terminate()
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(2.0)
                if p.is_alive():
                    p.kill()
        self.executor.shutdown(wait=True, cancel_futures=True)


def run_pool(
    tasks: Sequence[BatchTask],
    config: RetargeterConfig,
    *,
    workers: int | None = None,
    retries: int = 2,
    progress: ProgressFn | None = None,
    chunk_frames: int = 0,
    start_method: str = "spawn",
) -> Iterator[TaskOutcome]:
    """Run the tasks on ``workers`` local processes (default: every core), one task per process at a time.

    A task whose worker process died (``BrokenProcessPool``) is resubmitted to a fresh process, up to
    ``retries`` times; after that it is reported as failed and the batch goes on.
    """
    ctx = mp.get_context(start_method)
    todo: deque[BatchTask] = deque(tasks)
    died: dict[int, int] = {t.index: 0 for t in tasks}
    slots: list[_Slot | None] = [None] * max(1, min(workers or default_workers(), len(todo)))
    inflight: dict = {}  # future → (slot number, task)

    def fill() -> None:
        """Give every idle slot its next task (a fresh process for a slot whose process died)."""
        busy = {k for k, _ in inflight.values()}
        for k in range(len(slots)):
            if k in busy or not todo:
                continue
            if slots[k] is None:
                slots[k] = _Slot(ctx)
            t = todo.popleft()
            fut = slots[k].executor.submit(_pool_entry, t, config, chunk_frames, died[t.index] + 1)
            inflight[fut] = (k, t)

    try:
        while todo or inflight:
            fill()
            done, _ = wait(list(inflight), timeout=0.2, return_when=FIRST_COMPLETED)
            for slot in slots:
                if slot is not None:
                    slot.drain(progress)
            outcomes: list[TaskOutcome] = []
            for fut in done:
                k, t = inflight.pop(fut)
                try:
                    outcomes.append(fut.result())
                except BrokenProcessPool:
                    slots[k].close()
                    slots[k] = None  # a fresh process next time
                    died[t.index] += 1
                    if died[t.index] > retries:
                        error = f"worker process died while retargeting it ({died[t.index]} attempts)"
                        outcomes.append(failed(t, died[t.index], error))
                    else:
                        todo.appendleft(t)
                except Exception as e:  # e.g. a result that cannot be pickled back
                    outcomes.append(failed(t, died[t.index] + 1, f"{type(e).__name__}: {e}"))
            # the workers get their next task before the caller writes these results: a worker does
            # not wait for the driver's file writes
            fill()
            yield from outcomes
    except BaseException:  # interrupted (SIGTERM/SIGINT in the driver) or closed early: stop the workers
        for slot in slots:
            if slot is not None:
                slot.kill()
        slots[:] = [None] * len(slots)
        raise
    finally:
        for slot in slots:
            if slot is not None:
                slot.close()


# ---- Ray -------------------------------------------------------------------------------------------
def _import_ray():
    try:
        import ray
    except ImportError as e:
        raise ImportError(
            "the Ray backend needs Ray: pip install 'dextwist[ray]' (or pip install 'ray[default]')"
        ) from e
    return ray


def _ray_entry(task: BatchTask, config: RetargeterConfig, chunk_frames: int) -> TaskOutcome:
    _tasks.enter_worker()
    return run_task(task, config, chunk_frames=0)


def run_ray(
    tasks: Sequence[BatchTask],
    config: RetargeterConfig,
    *,
    address: str = "local",
    num_cpus: int | None = None,
    retries: int = 2,
    progress: ProgressFn | None = None,
    chunk_frames: int = 0,
    ship_inputs: bool | None = None,
) -> Iterator[TaskOutcome]:
    """Run the tasks on Ray: ``address="local"`` starts a local Ray with ``num_cpus`` CPUs (default all
    cores); another address connects to that cluster. ``ship_inputs`` (default: only for a cluster) sends
    the recordings' bytes with the tasks instead of their paths."""
    ray = _import_ray()
    started = False
    if not ray.is_initialized():
        if address == "local":
            ray.init(
                num_cpus=num_cpus or default_workers(),
                include_dashboard=False,
                configure_logging=False,
                log_to_driver=False,
            )
        else:
            ray.init(address=address, configure_logging=False, log_to_driver=False)
        started = True
    refs: dict = {}  # object ref → task, for the tasks in flight
    try:
        if ship_inputs is None:
            ship_inputs = address != "local"
        remote = ray.remote(num_cpus=1, max_retries=retries, retry_exceptions=False)(_ray_entry)
        cfg_ref = ray.put(config)
        # a bounded number of tasks in flight: a huge dataset is not read into memory at once
        cpus = int(ray.cluster_resources().get("CPU", 1))
        limit = max(2, 2 * cpus)
        todo = deque(tasks)
        while todo or refs:
            while todo and len(refs) < limit:
                t = todo.popleft()
                refs[remote.remote(t.with_payload() if ship_inputs else t, cfg_ref, chunk_frames)] = t
            done, _ = ray.wait(list(refs), num_returns=1, timeout=1.0)
            for ref in done:
                t = refs.pop(ref)
                try:
                    out = ray.get(ref)
                except Exception as e:  # the worker died more than `retries` times, or Ray failed
                    first = str(e).strip().splitlines()[0] if str(e).strip() else ""
                    out = failed(t, retries + 1, f"{type(e).__name__}: {first}")
                yield out
    except BaseException:  # interrupted (or the consumer stopped): do not leave tasks running
        for ref in refs:
            with contextlib.suppress(Exception):
                ray.cancel(ref)
        raise
    finally:
        if started:
            ray.shutdown()
