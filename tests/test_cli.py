"""The command line, end to end (in-process through dextwist.cli.main.main)."""

import numpy as np
import pytest

from dextwist import synth
from dextwist.cli.main import main
from dextwist.recording import RESULT_KEYS, load_result, save_recording


@pytest.fixture(scope="module")
def rec_path(tmp_path_factory):
    p = tmp_path_factory.mktemp("rec") / "twist.npz"
    save_recording(p, synth.make_twist_recording(5, n_grips=2))
    return p


@pytest.mark.parametrize("mode", ["vector", "dextwist"])
def test_retarget_writes_the_result_contract(rec_path, tmp_path, mode, capsys):
    out = tmp_path / "res.npz"
    solver = ["--solver", "fd"] if mode == "dextwist" else ["--vector-solver", "fd"]
    args = ["retarget", str(rec_path), "--robot", "allegro_right", "--mode", mode, *solver, "-o", str(out)]
    assert main(args) == 0
    res = load_result(out)
    assert set(RESULT_KEYS) <= set(res)
    T = len(res["active"])
    assert res["q"].shape == (T, 16) and res["arm_cmd"].shape == (T, 4, 4)
    assert str(res["mode"]) == mode
    assert str(res["solver" if mode == "dextwist" else "vector_solver"]) == "fd"
    assert str(res["strategy"]) == ("fingers" if mode == "dextwist" else "vector")
    assert np.all(np.isnan(res["axis_dev"][~res["active"]]))
    assert "grips" in capsys.readouterr().out


def test_vector_solver_option_changes_the_vector_stage_backend(rec_path, tmp_path):
    pytest.importorskip("casadi")
    q = {}
    for backend in ("gn_qp", "casadi"):
        out = tmp_path / f"{backend}.npz"
        args = ["retarget", str(rec_path), "--mode", "vector", "--vector-solver", backend, "-o", str(out)]
        assert main(args) == 0
        res = load_result(out)
        assert str(res["vector_solver"]) == backend
        q[backend] = res["q"]
    # the same problems, the same Gauss-Newton loop: the same commands up to round-off
    np.testing.assert_allclose(q["casadi"], q["gn_qp"], atol=1e-8)


def test_errors_name_the_problem(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    np.savez(bad, keypoints=np.zeros((3, 21, 3)), timestamps=np.arange(3.0))
    assert main(["retarget", str(bad), "-o", str(tmp_path / "o.npz")]) == 2
    assert "missing required array 'layout'" in capsys.readouterr().err
    assert main(["retarget", str(bad), "--solver", "magic", "-o", str(tmp_path / "o.npz")]) == 2
    err = capsys.readouterr().err
    assert "missing required array" in err or "unknown solver 'magic'" in err


def test_eval_prints_table_one(capsys):
    assert main(["eval", "--suite", "standard", "-n", "2", "--workers", "1", "--solvers", "gn_qp"]) == 0
    out = capsys.readouterr().out
    assert "Vector retargeting" in out and "DexTwist [gn_qp]" in out and "RMSE°" in out
    assert "false activations" in out


def test_eval_per_family_against_the_truth(capsys):
    args = ["eval", "-n", "1", "--workers", "1", "--families", "regrasp_quick,gestures"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "[regrasp_quick]" in out and "[gestures]" in out and "report seeds 1000-1000" in out
    assert "truth RMSE°" in out and "merged" in out and "> v lim %" in out
    assert "false activations (frames): Vector retargeting" in out


def test_demo_runs(tmp_path, capsys):
    assert main(["demo", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "DexTwist" in out and (tmp_path / "result_dextwist.npz").is_file()


def test_demo_without_an_output_folder_leaves_nothing_behind(tmp_path, monkeypatch, capsys):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    assert main(["demo"]) == 0
    assert list(tmp_path.iterdir()) == [] and "-o DIR keeps them" in capsys.readouterr().out


@pytest.mark.parametrize("option", [["--strategy", "ratchet"], ["--solver", "fd"], ["--refine", "warm"]])
def test_a_twist_option_in_vector_mode_is_refused(rec_path, tmp_path, option, capsys):
    args = ["retarget", str(rec_path), "--mode", "vector", *option, "-o", str(tmp_path / "o.npz")]
    assert main(args) == 2
    assert f"{option[0]}: the twist refinement's options" in capsys.readouterr().err
    assert not (tmp_path / "o.npz").exists()


def test_synth_refuses_an_npz_file_name_for_its_folder(tmp_path, capsys):
    assert main(["synth", "-o", str(tmp_path / "x.npz"), "-n", "1"]) == 2
    assert "name a folder" in capsys.readouterr().err and not (tmp_path / "x.npz").exists()


def test_synth_and_hand(tmp_path, capsys):
    assert main(["synth", "-o", str(tmp_path), "-n", "1", "--kind", "gesture"]) == 0
    assert len(list(tmp_path.glob("*.npz"))) == 1
    assert main(["hand", "leap_right"]) == 0
    out = capsys.readouterr().out
    assert "fingers curl toward" in out and "ERROR" not in out and "WARNING" not in out


def test_bench_runs_small(capsys):
    assert main(["bench", "-n", "1", "--solvers", "gn_qp", "--no-peer"]) == 0
    assert "Full pipeline" in capsys.readouterr().out


def test_retarget_with_the_ratchet_strategy_turns_the_arm(rec_path, tmp_path):
    """``--strategy ratchet``: the arm carries the whole twist (theta_arm = theta_robot while active)."""
    outs = {}
    for strategy in ("fingers", "ratchet"):
        out = tmp_path / f"{strategy}.npz"
        args = ["retarget", str(rec_path), "--solver", "gn_qp", "--strategy", strategy, "-o", str(out)]
        assert main(args) == 0
        outs[strategy] = load_result(out)
    r = outs["ratchet"]
    a = r["active"]
    assert a.any()
    np.testing.assert_allclose(r["theta_arm"][a], r["theta_robot"][a], atol=0.01)  # (the relief)
    assert np.abs(outs["fingers"]["theta_arm"][a]).max() < np.abs(r["theta_arm"][a]).max()


def test_a_simulation_runs_the_config_strategy_or_the_object_own():
    from dextwist.cli.common import sim_strategy

    assert sim_strategy("fingers", "cap") == "ratchet"  # a hand on an arm: the ratchet
    assert sim_strategy("fingers", "knob") == "ratchet"
    assert sim_strategy("fingers", "key") == "key" and sim_strategy("fingers", "bolt") == "bolt"
    assert sim_strategy("key", "key") == "key" and sim_strategy("ratchet", "bolt") == "ratchet"


@pytest.mark.parametrize("argv", [["eval", "-n", "0"], ["sim-eval", "-n", "-1"], ["eval", "--workers", "0"]])
def test_counts_below_one_are_refused(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2 and "must be ≥ 1" in capsys.readouterr().err


def test_synth_writes_a_scenario_family(tmp_path, capsys):
    from dextwist.recording import load_recording

    assert main(["synth", "-o", str(tmp_path), "--family", "key_unlock", "-n", "2", "--seeds", "tuning"]) == 0
    files = sorted(tmp_path.glob("key_unlock_*.npz"))
    assert [f.name.split("_")[2] for f in files] == ["0", "1"]
    assert "truth_key_open" in load_recording(files[0]).truth
    assert main(["synth", "-o", str(tmp_path), "--family", "nosuch"]) == 2
    assert "unknown scenario family 'nosuch'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--radius", "abc"], "radius in m or 'auto'"),
        (["--radius", "5"], "object.radius must be in"),
        (["--interference", "-0.01"], "object.interference must be in"),
        (["--time-step", "0"], "time_step must be in"),
        (["--plot", "fig.jpgx"], "a figure is written as"),
    ],
)
def test_sim_refuses_bad_options_before_it_runs(rec_path, tmp_path, extra, message, capsys):
    """Each bad simulation option is refused naming it, before any physics runs (a new user's trial:
    ``--radius abc`` and ``--plot fig.jpgx`` used to end in an internal error, the second after the
    whole simulation; ``--time-step 0`` ran at the default step; a 5 m cap and a negative squeeze ran)."""
    pytest.importorskip("pybullet")
    out = tmp_path / "o.npz"
    try:
        code = main(["sim", str(rec_path), "-o", str(out), "--no-progress", *extra])
    except SystemExit as e:  # argparse's refusal of a value that is not one
        code = e.code
    assert code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_sim_eval_refuses_a_family_without_grips(capsys):
    pytest.importorskip("pybullet")
    assert main(["sim-eval", "--family", "gestures", "-n", "1", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "gestures" in err and "no grip to simulate" in err and "world_cap" in err
