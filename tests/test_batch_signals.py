"""`dextwist batch` and its processes (issue 19, part 5): a killed batch leaves no process behind (no pool
worker, no multiprocessing resource tracker), SIGTERM and SIGINT end it without a traceback, and the
result files get the umask's mode."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from dextwist import synth
from dextwist.recording import save_npz_atomic, save_recording


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("recs")
    rec = synth.make_twist_recording(4, n_grips=6)
    for k in range(16):
        save_recording(d / f"r{k:02d}.npz", rec)
    return d


def _descendants(p: psutil.Process) -> list[psutil.Process]:
    try:
        return p.children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _alive(procs: list[psutil.Process]) -> list[psutil.Process]:
    out = []
    for c in procs:
        try:
            if c.is_running() and c.status() != psutil.STATUS_ZOMBIE:
                out.append(c)
        except psutil.NoSuchProcess:
            pass
    return out


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_no_process_survives_a_killed_batch(inputs, tmp_path, sig):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "dextwist.cli.main", "batch", str(inputs), "-o", str(out), "--workers", "2"]
    cmd.append("--no-progress")
    # SIGINT with its default disposition, as in a terminal (a harness or shell may start the tests
    # with SIGINT ignored, which Python would then leave ignored in the batch)
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    parent = psutil.Process(proc.pid)
    try:
        # wait until both workers run (and the resource tracker, on Pythons that start one for the
        # pool's queues) and a first result is written
        t_end = time.monotonic() + 60
        kids: list[psutil.Process] = []
        while time.monotonic() < t_end:
            kids = _descendants(parent)
            if len(kids) >= 2 and out.is_dir() and any(out.glob("*.npz")):
                break
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        assert len(kids) >= 2, [k.cmdline() for k in kids]
        kids = _descendants(parent)
        os.kill(proc.pid, sig)
        _, err = proc.communicate(timeout=60)  # (a loaded 2-core machine: the driver's exit is slow)
        t_end = time.monotonic() + 5
        while _alive(kids) and time.monotonic() < t_end:
            time.sleep(0.1)
        survivors = _alive(kids)
        assert not survivors, [(c.pid, c.cmdline()) for c in survivors]
        if sig != signal.SIGKILL:
            text = err.decode()
            assert "Traceback" not in text, text
            assert proc.returncode != 0
    finally:
        for c in _alive(_descendants(parent)):
            c.kill()
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_result_files_get_the_umask_mode(tmp_path):
    old = os.umask(0o022)
    try:
        p = save_npz_atomic(tmp_path / "r.npz", {"x": np.zeros(3)})
        assert stat.S_IMODE(p.stat().st_mode) == 0o644
        os.umask(0o027)
        q = save_npz_atomic(tmp_path / "q.npz", {"x": np.zeros(3)})
        assert stat.S_IMODE(q.stat().st_mode) == 0o640
    finally:
        os.umask(old)
