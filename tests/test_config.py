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
