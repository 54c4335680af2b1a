"""Batch retargeting: backends agree with the serial run, survive dying workers, report bad inputs and
resume. Results are compared array by array, byte for byte, except ``solve_time`` (wall time)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_datasets import write_avp_jsonl, write_egodex

from dextwist.batch import (
    CRASH_ONCE_ENV,
    SUMMARY_NAME,
    expand_inputs,
    results_identical,
    run_batch,
)
from dextwist.batch import core as batch_core
from dextwist.batch.demo import demo_recording
from dextwist.cli.main import main
from dextwist.pipeline.config import load_config
from dextwist.recording import load_result, save_recording

pytest.importorskip("h5py")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> list[Path]:
    """Four recordings in three formats, in two folders."""
    d = tmp_path_factory.mktemp("inputs")
    (d / "sub").mkdir()
    paths = [
        save_recording(d / "rec0.npz", demo_recording(0, n_grips=1)),
        save_recording(d / "sub" / "rec1.npz", demo_recording(1, n_grips=1)),
    ]
    write_egodex(d / "rec2.hdf5", demo_recording(2, n_grips=1))
    write_avp_jsonl(d / "sub" / "rec3.jsonl", demo_recording(5, n_grips=1))
    return [*paths, d / "rec2.hdf5", d / "sub" / "rec3.jsonl"]


@pytest.fixture(scope="module")
def config():
    return load_config("allegro_right")


@pytest.fixture(scope="module")
def serial(inputs, config, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    summary = run_batch(inputs, out, config, backend="serial", progress=False)
    assert [o.status for o in summary.outcomes] == ["ok"] * 4, summary.table()
    return out, summary


def _results(out: Path) -> dict[str, dict]:
    return {str(p.relative_to(out)): load_result(p) for p in sorted(out.rglob("*.npz"))}


def _assert_same(out: Path, ref: Path) -> None:
    a, b = _results(out), _results(ref)
    assert sorted(a) == sorted(b) == ["rec0.npz", "rec2.npz", "sub/rec1.npz", "sub/rec3.npz"]
    for k in a:
        assert results_identical(a[k], b[k]) == [], k
        assert a[k]["solve_time"].shape == b[k]["solve_time"].shape
    assert not list(out.rglob("*.tmp*"))  # no temporary left behind


def test_serial_results_follow_the_contract(serial, inputs):
    out, summary = serial
    res = _results(out)
    for name, r in res.items():
        T = len(r["active"])
        assert r["q"].shape == (T, 16) and r["arm_cmd"].shape == (T, 4, 4)
        assert Path(str(r["batch_source"])).with_suffix(".npz") == Path(name)  # the input it came from
        assert np.all(np.isfinite(r["solve_time"]))
    o = {x.name: x for x in summary.outcomes}
    assert o["rec0.npz"].frames == len(res["rec0.npz"]["active"])
    assert sum(x.activations for x in summary.outcomes) > 0
    assert "total (4 recordings)" in summary.table()
    assert (out / SUMMARY_NAME).is_file()


def test_results_stored_by_default_deflated_on_request(serial, inputs, config, tmp_path):
    import zipfile

    def kinds(path: Path) -> set[int]:
        with zipfile.ZipFile(path) as z:
            return {i.compress_type for i in z.infolist()}

    assert kinds(serial[0] / "rec0.npz") == {zipfile.ZIP_STORED}
    run_batch(inputs[:1], tmp_path, config, backend="serial", progress=False, compress=True)
    assert kinds(tmp_path / "rec0.npz") == {zipfile.ZIP_DEFLATED}
    a, b = load_result(tmp_path / "rec0.npz"), load_result(serial[0] / "rec0.npz")
    assert results_identical(a, b) == []
    assert (tmp_path / "rec0.npz").stat().st_size < (serial[0] / "rec0.npz").stat().st_size


def test_pool_is_identical_to_serial(serial, inputs, config, tmp_path):
    summary = run_batch(inputs, tmp_path, config, backend="pool", workers=2, progress=False, chunk_frames=20)
    assert [o.status for o in summary.outcomes] == ["ok"] * 4, summary.table()
    _assert_same(tmp_path, serial[0])
    # a different order of work on the workers does not change anything either
    run_batch(inputs[::-1], tmp_path / "rev", config, backend="pool", workers=2, progress=False)
    _assert_same(tmp_path / "rev", serial[0])


def test_pool_survives_a_killed_worker(serial, inputs, config, tmp_path, monkeypatch):
    marker = tmp_path / "crashed"
    monkeypatch.setenv(CRASH_ONCE_ENV, f"rec1::{marker}")
    out = tmp_path / "out"
    summary = run_batch(inputs, out, config, backend="pool", workers=2, progress=False)
    assert marker.exists()  # the worker really died
    assert [o.status for o in summary.outcomes] == ["ok"] * 4, summary.table()
    assert len({o.name for o in summary.outcomes}) == 4  # every result exactly once
    assert {o.name: o.attempts for o in summary.outcomes}["sub/rec1.npz"] == 2
    _assert_same(out, serial[0])


def test_pool_reports_a_recording_that_always_kills_its_worker(inputs, config, tmp_path, monkeypatch):
    monkeypatch.setenv(CRASH_ONCE_ENV, "rec2::")
    summary = run_batch(inputs, tmp_path, config, backend="pool", workers=2, retries=1, progress=False)
    status = {o.name: o for o in summary.outcomes}
    assert status["rec2.hdf5"].status == "failed"
    assert "worker process died" in status["rec2.hdf5"].error and status["rec2.hdf5"].attempts == 2
    assert [status[n].status for n in ("rec0.npz", "sub/rec1.npz", "sub/rec3.jsonl")] == ["ok"] * 3
    assert not (tmp_path / "rec2.npz").exists()
    assert "failed: worker process died" in summary.table()


def test_ray_local_is_identical_and_survives_a_killed_worker(serial, inputs, config, tmp_path, monkeypatch):
    ray = pytest.importorskip("ray")
    marker = tmp_path / "crashed"
    monkeypatch.setenv(CRASH_ONCE_ENV, f"rec0::{marker}")  # set before Ray starts: its workers inherit it
    monkeypatch.setenv("RAY_DEDUP_LOGS", "0")
    out = tmp_path / "out"
    summary = run_batch(inputs, out, config, backend="ray", workers=2, progress=False)
    assert not ray.is_initialized()  # the local Ray it started is stopped again
    assert marker.exists()
    assert [o.status for o in summary.outcomes] == ["ok"] * 4, summary.table()
    _assert_same(out, serial[0])


def test_corrupt_input_is_reported_and_the_batch_goes_on(serial, inputs, tmp_path, capsys):
    d = tmp_path / "in"
    d.mkdir()
    for p in inputs[:2]:
        (d / p.name).write_bytes(p.read_bytes())
    (d / "broken.npz").write_bytes(inputs[0].read_bytes()[:500])  # truncated
    (d / "garbage.hdf5").write_bytes(b"not hdf5 at all")
    out = tmp_path / "out"
    rc = main(
        [
            "batch",
            str(d),
            "-o",
            str(out),
            "--robot",
            "allegro_right",
            "--solver",
            "gn_qp",
            "--workers",
            "2",
            "--no-progress",
        ]
    )
    text = capsys.readouterr().out
    assert rc == 1
    assert "broken.npz" in text and "garbage.hdf5" in text and "2 ok, 0 skipped, 2 failed" in text
    lines = {ln.split()[0]: ln for ln in text.splitlines() if ln.split()}
    assert "failed: RecordingError" in lines["broken.npz"]
    assert "broken.npz" in lines["broken.npz"].split("failed")[1]  # the reason names the file
    assert "not a readable HDF5" in lines["garbage.hdf5"]
    assert sorted(p.name for p in out.glob("*.npz")) == ["rec0.npz", "rec1.npz"]
    for name in ("rec0.npz", "rec1.npz"):
        ref = load_result(serial[0] / ("sub/rec1.npz" if name == "rec1.npz" else name))
        got = load_result(out / name)
        got.pop("batch_source"), ref.pop("batch_source")
        assert results_identical(got, ref) == []


def test_resume_skips_finished_results(inputs, config, tmp_path, monkeypatch):
    out = tmp_path / "out"
    # an interrupted run: stop after the second result has been written
    real_save, calls = batch_core.save_result, []

    def save_then_interrupt(path, res, **kw):
        real_save(path, res, **kw)
        calls.append(path)
        if len(calls) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(batch_core, "save_result", save_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        run_batch(inputs, out, config, backend="serial", progress=False)
    monkeypatch.setattr(batch_core, "save_result", real_save)
    assert len(list(out.rglob("*.npz"))) == 2
    stale = out / "sub" / ".rec3.npz.abc123.tmp.npz"  # what a kill during a write would leave
    stale.parent.mkdir(exist_ok=True)
    stale.write_bytes(b"half")
    mtimes = {p: p.stat().st_mtime_ns for p in out.rglob("*.npz")}

    summary = run_batch(inputs, out, config, backend="serial", progress=False, resume=True)
    status = {o.name: o.status for o in summary.outcomes}
    assert sorted(status.values()) == ["ok", "ok", "skipped", "skipped"]
    for p, t in mtimes.items():  # finished results untouched
        if p.exists():
            assert p.stat().st_mtime_ns == t
    assert not stale.exists()
    assert summary.extra["stale_temporaries_removed"] == 1
    skipped = [o for o in summary.outcomes if o.status == "skipped"]
    assert all(o.frames > 0 for o in skipped)

    again = run_batch(inputs, out, config, backend="serial", progress=False, resume=True)
    assert [o.status for o in again.outcomes] == ["skipped"] * 4
    assert again.frames_run == 0
    # another config is another result: nothing is skipped
    vec = run_batch(
        inputs[:1], out, config.replace(mode="vector"), backend="serial", progress=False, resume=True
    )
    assert [o.status for o in vec.outcomes] == ["ok"]


def test_inputs_and_outputs(inputs, tmp_path):
    root = inputs[0].parent
    found = expand_inputs([root])
    assert sorted(p.name for p in found) == ["rec0.npz", "rec1.npz", "rec2.hdf5", "rec3.jsonl"]
    assert [p.name for p in expand_inputs([str(root / "sub" / "*.npz")])] == ["rec1.npz"]
    # results inside the input tree are not taken for recordings
    assert len(expand_inputs([root], exclude=root / "sub")) == 2
    with pytest.raises(Exception, match="no recording matches"):
        expand_inputs([str(root / "*.nothing")])
    with pytest.raises(Exception, match="would overwrite"):
        batch_core.plan_tasks([inputs[0]], root)


def test_workers_and_serial_batches_run_blas_on_one_thread(inputs, config, tmp_path):
    """A worker process gets one BLAS thread (its idle OpenBLAS threads would spin on the other
    workers' cores); a serial batch limits it while it runs and gives the caller's setting back."""
    import subprocess
    import sys

    from threadpoolctl import threadpool_info

    code = (
        "from threadpoolctl import threadpool_info\n"
        "import numpy, scipy.linalg\n"
        "from dextwist.batch.tasks import enter_worker\n"
        "enter_worker()\n"
        "print(sorted({i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas'}))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[1]"

    def blas_threads() -> set[int]:
        return {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}

    before, seen = blas_threads(), []
    from dextwist.batch.backends import run_serial
    from dextwist.batch.tasks import BatchTask

    tasks = [BatchTask(0, inputs[0].name, str(inputs[0]), str(tmp_path / "r.npz"))]
    for outcome in run_serial(tasks, config):
        seen.append(blas_threads())
        assert outcome.status == "ok"
    assert seen == [{1}] and blas_threads() == before


def test_an_output_folder_given_as_input_is_named_in_the_error(inputs):
    """``dextwist batch recs -o recs``: the recordings inside the output folder are skipped (they could
    be earlier results), and the error says so instead of only 'no recording matches'."""
    root = inputs[0].parent
    with pytest.raises(Exception, match="inside the output folder"):
        expand_inputs([root], exclude=root)


@pytest.mark.parametrize("bad", [["--robot", "nope"], ["--solver", "newton"]])
def test_batch_refuses_an_unknown_robot_or_solver_before_any_work(inputs, tmp_path, bad, capsys):
    out = tmp_path / "out"
    assert main(["batch", str(inputs[0]), "-o", str(out), "--workers", "0", "--no-progress", *bad]) == 2
    assert bad[1] in capsys.readouterr().err
    assert not (out / "batch_summary.json").exists()


def test_retarget_reads_every_recording_format(inputs, tmp_path, capsys):
    """``retarget`` reads what ``batch`` reads: an avp-stream .jsonl and an EgoDex .hdf5 (it used to say
    'not an .npz archive')."""
    for rec in inputs[2:]:
        out = tmp_path / f"{rec.stem}.npz"
        assert main(["retarget", str(rec), "-o", str(out)]) == 0, capsys.readouterr().err
        assert out.exists()
