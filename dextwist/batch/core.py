"""Retarget a whole dataset: plan the tasks, run them on a backend, write results, summarise.

The driver (this module) is the only writer of result files: each successful outcome is written once,
atomically (:func:`dextwist.recording.save_npz_atomic`: a temporary file, then a rename), as it arrives.
An interrupted batch therefore leaves finished results and no half-written one, and ``resume=True``
skips every input whose result is already there, readable and made with the same configuration.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dextwist.batch.backends import BACKENDS, default_workers, run_pool, run_ray, run_serial
from dextwist.batch.tasks import BatchTask, TaskOutcome, config_digest, stats_of
from dextwist.errors import ConfigError, RecordingError
from dextwist.evaluation.runner import save_result
from dextwist.pipeline.config import RetargeterConfig
from dextwist.recording import load_result

SUMMARY_NAME = "batch_summary.json"


@dataclass
class BatchSummary:
    """Outcomes of a batch (in input order) and its wall time."""

    outcomes: list[TaskOutcome]
    wall_time: float = 0.0
    backend: str = ""
    workers: int = 0
    frames_run: int = 0  # frames retargeted by this run (skipped ones excluded)
    extra: dict = field(default_factory=dict)

    @property
    def ok(self) -> list[TaskOutcome]:
        return [o for o in self.outcomes if o.status == "ok"]

    @property
    def failed(self) -> list[TaskOutcome]:
        return [o for o in self.outcomes if o.status == "failed"]

    @property
    def skipped(self) -> list[TaskOutcome]:
        return [o for o in self.outcomes if o.status == "skipped"]

    @property
    def cpu_seconds(self) -> float:
        """CPU time the workers spent on the recordings retargeted by this run (reading included)."""
        return sum(o.cpu_seconds for o in self.outcomes if o.status == "ok")

    @property
    def frames_per_second(self) -> float:
        return self.frames_run / self.wall_time if self.wall_time > 0 else float("nan")

    def table(self) -> str:
        """The per-recording table with a totals row."""
        rows = [("recording", "frames", "activations", "θ_task (deg)", "θ_robot (deg)", "status")]
        for o in self.outcomes:
            status = o.status if o.status != "failed" else f"failed: {o.error}"
            if o.status == "ok" and o.attempts > 1:
                status = f"ok (attempt {o.attempts})"
            if o.status == "skipped":
                status = "skipped (done)"
            num = o.status != "failed"
            rows.append(
                (
                    o.name,
                    str(o.frames) if num else "-",
                    str(o.activations) if num else "-",
                    f"{o.theta_task_deg:.1f}" if num else "-",
                    f"{o.theta_robot_deg:.1f}" if num else "-",
                    status,
                )
            )
        done = [o for o in self.outcomes if o.status != "failed"]
        rows.append(
            (
                f"total ({len(self.outcomes)} recordings)",
                str(sum(o.frames for o in done)),
                str(sum(o.activations for o in done)),
                f"Σ|·| {sum(abs(o.theta_task_deg) for o in done):.1f}",
                f"Σ|·| {sum(abs(o.theta_robot_deg) for o in done):.1f}",
                f"{len(self.ok)} ok, {len(self.skipped)} skipped, {len(self.failed)} failed",
            )
        )
        widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
        lines = []
        for k, r in enumerate(rows):
            mid = [c.rjust(w) for c, w in zip(r[1:-1], widths[1:-1], strict=True)]
            cells = [r[0].ljust(widths[0]), *mid, r[-1]]
            lines.append("  ".join(cells).rstrip())
            if k == 0 or k == len(rows) - 2:
                lines.append("  ".join("-" * w for w in widths))
        fps = self.frames_per_second
        where = f"{self.workers} workers" if self.workers else "a Ray cluster"
        lines.append(
            f"{self.frames_run} frames retargeted in {self.wall_time:.1f} s "
            f"({fps:.0f} frames/s, backend {self.backend}, {where})"
        )
        return "\n".join(lines)

    def to_json(self) -> dict:
        return {
            "backend": self.backend,
            "workers": self.workers,
            "wall_time": self.wall_time,
            "frames_run": self.frames_run,
            "frames_per_second": self.frames_per_second,
            "recordings": [o.summary_dict() for o in self.outcomes],
            **self.extra,
        }


# ---- planning --------------------------------------------------------------------------------------
def expand_inputs(
    patterns: Iterable[str | os.PathLike], exclude: str | os.PathLike | None = None
) -> list[Path]:
    """Files named by paths, folders (every recording file inside, recursively) or glob patterns.

    Files found by a folder or a pattern inside ``exclude`` (the output folder: earlier results and
    summaries are not recordings) are left out.
    """
    import glob

    from dextwist.datasets import RECORDING_EXTENSIONS

    ex = Path(exclude).resolve() if exclude is not None else None

    def keep(q: Path) -> bool:
        if not q.is_file() or q.name == SUMMARY_NAME:
            return False
        return ex is None or not q.resolve().is_relative_to(ex)

    out: list[Path] = []
    for pat in patterns:
        s = str(pat)
        p = Path(s)
        if p.is_dir():
            found = sorted(q for q in p.rglob("*") if q.suffix.lower() in RECORDING_EXTENSIONS and keep(q))
        elif p.is_file():
            found = [p]
        else:
            found = sorted(q for q in map(Path, glob.glob(s, recursive=True)) if keep(q))
        if not found:
            inside = ex is not None and p.resolve().is_relative_to(ex)  # (the folder itself too)
            note = (
                " (it is inside the output folder, whose files are results, not recordings)" if inside else ""
            )
            raise RecordingError(f"no recording matches {s!r}{note}")
        out.extend(found)
    seen: set[Path] = set()
    unique = []
    for p in out:
        r = p.resolve()
        if r not in seen:
            seen.add(r)
            unique.append(p)
    return unique


def plan_tasks(
    inputs: Sequence[str | os.PathLike],
    outdir: str | os.PathLike,
    *,
    hand: str | None = None,
    rate: float | None = None,
) -> list[BatchTask]:
    """One task per input; results mirror the inputs' folders under ``outdir`` as ``<stem>.npz``
    (``<name>.npz`` for inputs whose stems collide, e.g. ``a.npz`` and ``a.hdf5``)."""
    paths = [Path(p) for p in inputs]
    if not paths:
        raise RecordingError("no recordings to retarget")
    resolved = [p.resolve() for p in paths]
    root = Path(os.path.commonpath([str(r.parent) for r in resolved]))
    rels = [r.relative_to(root) for r in resolved]
    out = Path(outdir)
    names = [rel.with_suffix(".npz") for rel in rels]
    counts: dict[Path, int] = {}
    for n in names:
        counts[n] = counts.get(n, 0) + 1
    tasks = []
    for i, (p, r, rel, n) in enumerate(zip(paths, resolved, rels, names, strict=True)):
        if counts[n] > 1:
            n = rel.with_name(rel.name + ".npz")
        dest = out / n
        if dest.resolve() == r:
            raise ConfigError(f"the result for {p} would overwrite it: choose another output folder")
        tasks.append(BatchTask(index=i, name=str(rel), input=str(p), output=str(dest), hand=hand, rate=rate))
    return tasks


def _done_outcome(task: BatchTask, digest: str) -> TaskOutcome | None:
    """A ``skipped`` outcome when the task's result exists, loads and matches the config and input."""
    p = Path(task.output)
    if not p.is_file():
        return None
    try:
        res = load_result(p)
    except Exception:
        return None
    if str(res.get("config_digest", "")) != digest or str(res.get("batch_source", "")) != task.name:
        return None
    return TaskOutcome(task.index, task.name, task.output, "skipped", attempts=0, **stats_of(res))


def _remove_stale_temporaries(tasks: Sequence[BatchTask]) -> int:
    """Temporary files of an interrupted run (``.<result>.*.tmp.npz``, never renamed into place)."""
    n = 0
    for t in tasks:
        out = Path(t.output)
        if out.parent.is_dir():
            for tmp in out.parent.glob(f".{out.name}.*.tmp.npz"):
                try:
                    tmp.unlink()
                    n += 1
                except OSError:
                    pass
    return n


# ---- running ---------------------------------------------------------------------------------------
def run_batch(
    inputs: Sequence[str | os.PathLike],
    outdir: str | os.PathLike,
    config: RetargeterConfig,
    *,
    backend: str = "pool",
    workers: int | None = None,
    ray_address: str = "local",
    resume: bool = False,
    retries: int = 2,
    chunk_frames: int = 500,
    hand: str | None = None,
    rate: float | None = None,
    progress: bool = True,
    write_summary: bool = True,
    compress: bool = False,
) -> BatchSummary:
    """Retarget every recording in ``inputs`` into ``outdir`` (one result ``.npz`` each).

    Args:
        inputs: recording files (any format of :mod:`dextwist.datasets`).
        outdir: folder of the results (created).
        config: the retargeter configuration, the same for every recording.
        backend: ``serial``, ``pool`` or ``ray``.
        workers: pool processes, or local Ray CPUs (default: every core).
        ray_address: ``local`` or the address of a Ray cluster.
        resume: skip inputs whose result is already written (same config).
        compress: deflate the result files (about 30 % smaller, but the driver's zlib then costs
            about 2.5× the write time, CPU taken from the workers on a busy machine).
        retries: how often a task whose worker died is run again before it is reported failed.
        chunk_frames: progress granularity: workers report every this many frames (0: per recording;
            Ray reports per recording). Recordings are never split (see docs/batch.md).
        hand, rate: reading options for EgoDex / avp-stream files.
        progress: show a tqdm progress bar (frames, frames/s).
        write_summary: also write ``batch_summary.json`` into ``outdir``.
    """
    if backend not in BACKENDS:
        raise ConfigError(f"unknown batch backend {backend!r}; known: {BACKENDS}")
    if retries < 0 or chunk_frames < 0:
        raise ConfigError("retries and chunk_frames must be ≥ 0")
    tasks = plan_tasks(inputs, outdir, hand=hand, rate=rate)
    digest = config_digest(config)
    t0 = time.perf_counter()
    outcomes: dict[int, TaskOutcome] = {}
    todo: list[BatchTask] = []
    for t in tasks:
        done = _done_outcome(t, digest) if resume else None
        if done is not None:
            outcomes[t.index] = done
        else:
            todo.append(t)
    removed = _remove_stale_temporaries(tasks) if resume else 0
    Path(outdir).mkdir(parents=True, exist_ok=True)

    from dextwist.datasets import frame_count

    expected = {t.index: frame_count(t.input, t.hand) for t in todo}
    total = sum(v for v in expected.values() if v)
    bar = _progress_bar(total, progress)
    seen = {t.index: 0 for t in todo}

    def on_progress(index: int, frames: int) -> None:
        if frames > seen.get(index, 0):
            bar.update(frames - seen[index])
            seen[index] = frames

    n_workers = 1 if backend == "serial" else (workers or default_workers())
    if not todo:
        stream = iter(())
    elif backend == "serial":
        stream = run_serial(todo, config, progress=on_progress, chunk_frames=chunk_frames)
    elif backend == "pool":
        stream = run_pool(
            todo, config, workers=n_workers, retries=retries, progress=on_progress, chunk_frames=chunk_frames
        )
    else:
        stream = run_ray(
            todo,
            config,
            address=ray_address,
            num_cpus=workers,
            retries=retries,
            progress=on_progress,
            chunk_frames=chunk_frames,
        )
        if ray_address != "local":
            n_workers = workers or 0
    frames_run = 0
    try:
        for out in stream:
            if out.status == "ok" and out.result is not None:
                try:
                    save_result(out.output, out.result, compress=compress)
                except OSError as e:
                    out.status, out.error = "failed", f"cannot write {out.output}: {e}"
                out.result = None
                frames_run += out.frames
            outcomes[out.index] = out
            exp = expected.get(out.index) or 0
            if out.status == "ok":
                if out.frames != exp and bar.total is not None:  # unknown or wrong count beforehand
                    bar.total = max(0, bar.total + out.frames - exp)
                on_progress(out.index, out.frames)
            elif bar.total is not None:
                bar.total = max(0, bar.total - (exp - seen.get(out.index, 0)))
                bar.refresh()
            bar.set_postfix_str(f"{len(outcomes)}/{len(tasks)} recordings", refresh=False)
    finally:
        bar.close()
        close = getattr(stream, "close", None)
        if close is not None:  # interrupted: the backend stops its workers now, not when garbage-collected
            close()
    summary = BatchSummary(
        [outcomes[t.index] for t in tasks if t.index in outcomes],
        wall_time=time.perf_counter() - t0,
        backend=backend,
        workers=n_workers,
        frames_run=frames_run,
        extra={"config_digest": digest, "stale_temporaries_removed": removed},
    )
    if write_summary:
        _write_json_atomic(Path(outdir) / SUMMARY_NAME, summary.to_json())
    return summary


class _NoBar:
    total = None

    def update(self, n: int = 1) -> None: ...
    def refresh(self) -> None: ...
    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None: ...
    def close(self) -> None: ...


def _progress_bar(total: int | None, enabled: bool):
    if not enabled:
        return _NoBar()
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the datasets extra
        return _NoBar()
    return tqdm(
        total=total, unit="frame", unit_scale=True, dynamic_ncols=True, desc="retarget", smoothing=0.1
    )


def _no_nan(v):
    """Standard JSON: NaN and infinities become null."""
    if isinstance(v, float) and not np.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _no_nan(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_no_nan(x) for x in v]
    return v


def _write_json_atomic(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(_no_nan(data), indent=1, default=_json_default, allow_nan=False) + "\n")
    os.replace(tmp, path)


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    raise TypeError(type(v).__name__)


def deterministic_arrays(result: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A result's arrays without ``solve_time`` (wall time, the only non-deterministic array)."""
    return {k: v for k, v in result.items() if k != "solve_time"}


def results_identical(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> list[str]:
    """Keys whose arrays differ in dtype, shape or bytes (``solve_time`` excluded); [] when identical."""
    a, b = deterministic_arrays(a), deterministic_arrays(b)
    bad = sorted(set(a) ^ set(b))
    for k in sorted(set(a) & set(b)):
        x, y = np.asarray(a[k]), np.asarray(b[k])
        if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
            bad.append(k)
    return bad
