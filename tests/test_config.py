import pytest

from dextwist.errors import ConfigError
from dextwist.pipeline.config import SolverConfig, bundled_configs, config_from_dict, load_config


def test_bundled_configs_load():
    names = bundled_configs()
    assert {"default", "allegro_right", "allegro_left", "leap_right"} <= set(names)
    for n in names:
        cfg = load_config(n)
        assert cfg.robot


def test_file_overrides_only_what_it_names(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(
        'robot = "allegro_right"\n[twist]\ndelta_max = 0.3\n[twist.weights]\nw_rot = 3.0\n'
        '[intent.gate]\nd_on = 0.05\n[solver]\nname = "fd"\n[solver.options]\niterations = 7\n'
    )
    cfg = load_config(p)
    assert cfg.twist.delta_max == 0.3 and cfg.twist.weights.w_rot == 3.0
    assert cfg.twist.weights.w_conn == load_config("default").twist.weights.w_conn
    assert cfg.intent.gate.d_on == 0.05
    assert cfg.solver.name == "fd" and cfg.solver.options == {"iterations": 7}


@pytest.mark.parametrize(
    "data,msg",
    [
        ({"robot": "x", "twist": {"delta_mx": 0.3}}, r"unknown key\(s\) \['delta_mx'\] in \[twist\]"),
        ({"robot": "x", "mode": "shape"}, "mode must be one of"),
        ({"robot": "x", "intent": {"gate": {"d_on": "far"}}}, "intent.gate.d_on must be a number"),
        ({"robot": "x", "intent": {"gate": {"d_on": 0.2}}}, "d_on < d_off"),
        ({"robot": "x", "twist": {"refine": "sometimes"}}, "twist.refine"),
        ({"robot": "x", "arm": {"T_headset_to_base": [[1, 0], [0, 1]]}}, "4x4"),
        ({"robot": "x", "twist": {"grip": {"retreat": 0.2}}}, "grip.retreat must be in"),
        ({"robot": "x", "twist": {"grip": {"clear_margin": -0.01}}}, "grip.clear_margin must be"),
        ({"robot": "x", "twist": {"grip": {"place_weight": "high"}}}, "grip.place_weight must be a number"),
        ({"robot": "x", "twist": {"grip": {"retreat_speed": 1.0}}}, r"unknown key\(s\) \['retreat_speed'\]"),
        ({"robot": "x", "vector": {"pinch": {"tip_offset": -0.001}}}, "pinch.tip_offset must be in"),
    ],
)
def test_bad_config_names_the_problem(data, msg):
    with pytest.raises(ConfigError, match=msg):
        config_from_dict(data)


def test_unknown_config_name_lists_bundled(tmp_path):
    with pytest.raises(ConfigError, match="bundled configs are"):
        load_config("no_such_hand")
    bad = tmp_path / "bad.toml"
    bad.write_text("robot = [")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(bad)


def test_pinch_tip_offset_enlarges_the_pinch_about_its_circumcentre():
    import numpy as np

    from dextwist.pipeline.pinch import PinchConfig

    rho = 0.02
    ang = np.radians([180.0, -35.0, 35.0])
    tips = rho * np.stack([np.cos(ang), np.sin(ang), np.zeros(3)], axis=1)
    assert PinchConfig(scaling=1.2).size_factor(tips) == 1.2
    np.testing.assert_allclose(PinchConfig(tip_offset=0.012).size_factor(tips), 1.0 + 0.012 / rho)
    collinear = np.array([[0.0, 0, 0], [0.01, 0, 0], [0.03, 0, 0]])
    assert PinchConfig(tip_offset=0.012).size_factor(collinear) == 1.0


NAN, INF = float("nan"), float("inf")
_SKEW = [[2.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]


@pytest.mark.parametrize(
    "data,msg",
    [
        (
            {"solver": {"options": {"max_iter": "many"}}},
            "option max_iter of solver 'gn_qp' must be an integer",
        ),
        ({"solver": {"options": {"max_iter": -3}}}, r"option max_iter .* must be in \[1, inf\)"),
        (
            {"solver": {"options": {"max_itr": 3}}},
            r"unknown option\(s\) \['max_itr'\].*valid options: .*max_iter",
        ),
        ({"solver": {"name": "fd", "options": {"max_iter": 3}}}, r"valid options: \['backtrack', 'eps'"),
        ({"vector": {"solver": {"options": {"tol": NAN}}}}, r"\[vector.solver\]: option tol"),
        ({"solver": {"options": 3}}, "solver.options must be a table"),
        ({"vector": {"beta": -1}}, r"vector.beta must be in \[0.0, inf\), got -1"),
        ({"vector": {"huber_delta": -0.01}}, r"vector.huber_delta must be in \(0.0, inf\)"),
        ({"vector": {"step_max": 0}}, r"vector.step_max must be in \(0.0"),
        ({"vector": {"step_max": NAN}}, "vector.step_max must be finite, got nan"),
        ({"twist": {"delta_max": INF}}, "twist.delta_max must be finite, got inf"),
        ({"arm": {"translation_scale": NAN}}, "arm.translation_scale must be finite"),
        ({"arm": {"translation_scale": -1.0}}, "arm.translation_scale must be in"),
        ({"twist": {"weights": {"w_rot": -1.0}}}, r"twist.weights.w_rot must be a finite number ≥ 0, got -1"),
        ({"twist": {"weights": {"w_conn": INF}}}, "twist.weights.w_conn must be finite"),
        ({"arm": {"T_headset_to_base": _SKEW}}, "arm.T_headset_to_base must be a rigid transform"),
        ({"min_confidence": 2}, r"min_confidence must be in \[0.0, 1.0\], got 2"),
        (
            {"bogus": 1},
            r"unknown key\(s\) \['bogus'\] in the top level; valid keys: \['arm', 'command', 'intent'",
        ),
        ({"twist": {"ratchet": {"dock": 0.5}}}, r"ratchet.dock must be in \[0.0, 0.2\]"),
        ({"twist": {"fingers": {"arm_assist": 1}}}, "twist.fingers.arm_assist must be true or false"),
        ({"intent": {"glitch_frames": 2.5}}, "intent.glitch_frames must be an integer"),
        ({"twist": "strong"}, r"\[twist\] must be a table"),
    ],
)
def test_every_section_checks_types_and_ranges(data, msg):
    """Issue 19: bad values are a ConfigError naming the key and the value (never a traceback or a
    silently wrong result)."""
    with pytest.raises(ConfigError, match=msg):
        config_from_dict(data)


def test_a_config_with_only_a_solver_section_works(tmp_path):
    import dextwist

    p = tmp_path / "only_solver.toml"
    p.write_text('[solver]\nname = "fd"\n')
    cfg = load_config(p)
    assert cfg.robot == "allegro_right" and cfg.solver.name == "fd"
    assert dextwist.Retargeter(cfg).hand.desc.name.startswith("allegro")


def test_one_nested_replace():
    """Nested tables and dotted keys change nested fields; everything else is kept; the result is
    checked like a file."""
    from dextwist.pipeline.config import SolverConfig, replace

    cfg = load_config("default")
    a = replace(cfg, {"twist": {"grip": {"retreat": 0.0}, "refine": "restart"}, "mode": "vector"})
    b = replace(cfg, {"twist.grip.retreat": 0.0, "twist.refine": "restart"}, mode="vector")
    assert a == b or repr(a) == repr(b)
    assert a.twist.grip.retreat == 0.0 and a.twist.refine == "restart" and a.mode == "vector"
    assert a.twist.grip.place_weight == cfg.twist.grip.place_weight and a.vector == cfg.vector
    assert cfg.replace(solver=SolverConfig("fd")).solver.name == "fd"  # the method is the same function
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['retreet'\] in \[twist.grip\]"):
        replace(cfg, {"twist": {"grip": {"retreet": 0.0}}})
    with pytest.raises(ConfigError, match=r"grip\.retreat must be in"):
        replace(cfg, {"twist.grip.retreat": 1.0})
    with pytest.raises(ConfigError, match=r"twist\.delta_max must be a number"):
        replace(cfg, {"twist": {"delta_max": "wide"}})


def test_strategy_settings_have_their_own_sections_and_old_keys_still_read():
    from dextwist.pipeline.config import replace

    new = config_from_dict({"twist": {"fingers": {"arm_assist": False}, "ratchet": {"dock": 0.0}}})
    old = config_from_dict({"twist": {"grip": {"arm_assist": False, "ratchet_dock": 0.0}}})
    assert new.twist.fingers == old.twist.fingers and new.twist.ratchet == old.twist.ratchet
    assert not new.twist.fingers.arm_assist and new.twist.ratchet.dock == 0.0
    cfg = replace(load_config("default"), {"twist": {"grip": {"ratchet_relief": 0.001, "retreat": 0.01}}})
    assert cfg.twist.ratchet.relief == 0.001 and cfg.twist.grip.retreat == 0.01


def test_nested_section_types_come_from_the_fields():
    import dataclasses

    from dextwist.pipeline.config import RetargeterConfig
    from dextwist.pipeline.sections import section_type

    cfg = RetargeterConfig()
    for f in dataclasses.fields(RetargeterConfig):
        value = getattr(cfg, f.name)
        assert section_type(RetargeterConfig, f.name) is (
            type(value) if dataclasses.is_dataclass(value) else None
        )
    assert section_type(type(cfg.twist), "ratchet").__name__ == "RatchetConfig"


def test_solvers_check_their_options_when_built():
    from dextwist.solvers import make_solver

    with pytest.raises(ConfigError, match=r"unknown option\(s\) \['max_itr'\] for solver 'gn_qp'"):
        make_solver("gn_qp", max_itr=3)
    with pytest.raises(ConfigError, match="lr of solver 'fd' must be a finite number"):
        make_solver("fd", lr="fast")
    assert make_solver("fd", iterations=2).iterations == 2


def test_a_solver_option_with_named_choices_is_checked_when_the_config_loads(tmp_path):
    import qpsolvers

    path = tmp_path / "c.toml"
    path.write_text('[vector.solver]\nname = "gn_qp"\n[vector.solver.options]\nqp_solver = "nosuch"\n')
    with pytest.raises(
        ConfigError, match=r"\[vector.solver\].*option qp_solver of solver 'gn_qp' must be one of"
    ):
        load_config(path)
    assert SolverConfig("gn_qp", {"qp_solver": qpsolvers.available_solvers[0]}).options
    with pytest.raises(ConfigError, match="option mode of solver 'casadi' must be one of"):
        SolverConfig("casadi", {"mode": "newton"})


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("dtheta_max", 0.0),
        ("default_rate", 0.0),
        ("open_tol", -0.01),
        ("freeze_tol", -1.0),
        ("freeze_noise", -1.0),
        ("freeze_resume", 2.0),
        ("freeze_resume", float("nan")),
        ("glitch_frames", -3),
        ("twist_q", -1.0),
        ("axis_smoothing", 1.5),
    ],
)
def test_an_intent_value_out_of_range_is_refused_naming_key_and_value(key, value):
    """Out-of-range ``[intent]`` values fail when the config is made, with the key and the value in
    the message (``default_rate = 0`` used to load and then divide by zero at the first frame)."""
    from dextwist.intent import IntentConfig

    with pytest.raises(ConfigError, match=rf"intent\.{key} must be in .*got {value!r}"):
        IntentConfig(**{key: value})
