"""Every script in examples/ runs, on short inputs, as a user would run it (a subprocess)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(tmp_path: Path, script: str, *args: str, timeout: float = 240) -> str:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert proc.returncode == 0, f"{script} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def test_every_example_has_a_test():
    tested = {
        "retarget_and_plot.py",
        "custom_backend.py",
        "add_your_own_hand.py",
        "viewer_from_python.py",
        "live_teleop_loopback.py",
        "batch_on_ray.py",
    }
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


def test_retarget_and_plot(tmp_path):
    out = _run(tmp_path, "retarget_and_plot.py", "--frames", "60", "-o", "angles.png")
    assert "60 frames on allegro_right" in out
    assert (tmp_path / "angles.png").stat().st_size > 10_000


def test_custom_backend(tmp_path):
    out = _run(tmp_path, "custom_backend.py", "--grips", "1")
    lines = {ln.split()[0]: ln for ln in out.splitlines()}
    assert "gn_qp" in lines and "scipy_trf" in lines
    rmse = float(lines["scipy_trf"].split("RMSE")[1].split()[0])
    assert rmse < 5.0  # the plugin really turns the tripod


def test_add_your_own_hand(tmp_path):
    out = _run(tmp_path, "add_your_own_hand.py", "--frames", "60")
    assert "driven by the solvers: index_flex, middle_flex, thumb_rotate, thumb_flex" in out
    assert "largest mimic-relation error 0.0e+00 rad" in out


def test_viewer_from_python(tmp_path):
    pytest.importorskip("meshcat")
    out = _run(tmp_path, "viewer_from_python.py", "--html", "r.html", "--live")
    html = tmp_path / "r.html"
    assert html.stat().st_size > 100_000 and "wrote" in out and "played" in out
    assert "<script" in html.read_text()[:2_000_000]


def test_live_teleop_loopback(tmp_path):
    pytest.importorskip("grpc")
    out = _run(tmp_path, "live_teleop_loopback.py", "--seconds", "1.5")
    n = int(out.strip().splitlines()[-1].split()[0])
    assert n > 20  # frames really arrived over the loopback stream and were retargeted


def test_batch_on_ray(tmp_path):
    pytest.importorskip("ray")
    out = _run(tmp_path, "batch_on_ray.py", "-o", "res", "-n", "1", "--workers", "1", timeout=400)
    assert "1 ok, 0 skipped, 0 failed" in out
    assert len(list((tmp_path / "res").glob("*.npz"))) == 1
