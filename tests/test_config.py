import pytest

from dextwist.errors import ConfigError
from dextwist.pipeline.config import bundled_configs, config_from_dict, load_config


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
