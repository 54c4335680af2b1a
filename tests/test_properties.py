"""Property-based tests (hypothesis, issue 19 part 4): any input gives a typed error, or finite, in-limit,
rigid commands; any file gives a recording or a RecordingError; any role-file value gives a description
or a RobotDescriptionError. A fixed, derandomised budget keeps them fast and reproducible in CI."""

from __future__ import annotations

import contextlib
import json
import math
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from dextwist import synth
from dextwist.arm_math import rigidity_error
from dextwist.datasets import open_recording
from dextwist.errors import DexTwistError, HandednessError, RecordingError, RobotDescriptionError
from dextwist.human.frame import HandFrame
from dextwist.pipeline.config import load_config
from dextwist.pipeline.retargeter import Retargeter
from dextwist.recording import Recording, save_recording
from dextwist.robot.description import load_description
from dextwist.robots import robot_dir

BUDGET = settings(
    max_examples=150,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

REC = synth.make_twist_recording(6, n_grips=2)
L = REC.layout

# ---- the frame path -----------------------------------------------------------------------------------
special = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e155, 1e6, 0.0, -0.0, 5e-324])
coordinate = st.one_of(st.floats(allow_nan=True, allow_infinity=True), special, st.floats(-2.0, 2.0))
wrong_type = st.one_of(st.none(), st.text(max_size=4), st.booleans(), st.lists(st.integers(), max_size=3))


@st.composite
def frame_args(draw) -> dict:
    """Keyword arguments of a HandFrame: a frame of a twist recording, with some of it broken."""
    k = draw(st.integers(0, len(REC) - 1))
    kp = REC.keypoints[k].copy()
    n_bad = draw(st.integers(0, 4))
    for _ in range(n_bad):
        j, c = draw(st.integers(0, L.n - 1)), draw(st.integers(0, 2))
        kp[j, c] = draw(coordinate)
    if draw(st.booleans()):
        kp = kp * draw(st.sampled_from([1.0, 1e-3, 1e3, 1e6, -1.0]))
    args = dict(keypoints=kp, layout=L, timestamp=float(REC.timestamps[k]), hand=REC.hand, frame="world")
    args["T_wrist_to_world"] = REC.wrist[k]
    what = draw(st.sampled_from(["none", "timestamp", "confidence", "wrist", "hand", "keypoints", "types"]))
    if what == "timestamp":
        args["timestamp"] = draw(st.one_of(st.floats(), st.just(1e15), st.just(-5.0)))
    elif what == "confidence":
        args["confidence"] = draw(hnp.arrays(float, L.n, elements=st.floats(allow_nan=True)))
    elif what == "wrist":
        args["T_wrist_to_world"] = draw(hnp.arrays(float, (4, 4), elements=coordinate))
        args["frame"] = draw(st.sampled_from(["world", "wrist"]))
    elif what == "hand":
        args["hand"] = draw(st.one_of(st.sampled_from(["left", "right"]), wrong_type))
    elif what == "keypoints":
        args["keypoints"] = draw(
            st.one_of(
                hnp.arrays(
                    float,
                    draw(st.sampled_from([(L.n, 3), (L.n, 2), (3,), (L.n + 1, 3)])),
                    elements=coordinate,
                ),
                st.lists(st.lists(st.floats(-1, 1), min_size=2, max_size=3), min_size=L.n, max_size=L.n),
                wrong_type,
            )
        )
    elif what == "types":
        key = draw(st.sampled_from(["timestamp", "confidence", "T_wrist_to_world", "frame", "layout"]))
        args[key] = draw(wrong_type)
    return args


@pytest.fixture(scope="module", params=["allegro_right", "leap_right"])
def rt(request) -> Retargeter:
    return Retargeter(load_config(request.param))


def _check_command(rt: Retargeter, res) -> None:
    assert np.isfinite(res.q).all() and np.isfinite(res.arm_cmd).all()
    assert (res.q >= rt.hand.q_lower).all() and (res.q <= rt.hand.q_upper).all()
    assert rigidity_error(res.arm_cmd) <= 1e-6


@settings(BUDGET, max_examples=100)  # x 2 robots, 30 clean frames each first
@given(stream=st.lists(frame_args(), min_size=1, max_size=6))
def test_any_frame_gives_a_typed_error_or_a_safe_command(rt, stream):
    rt.reset()
    # a clean grip first, so the broken frames land in the middle of a twist
    for f in list(REC)[40:70]:
        rt.step(f)
    t_last = float(REC.timestamps[69])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for args in stream:
            if isinstance(args.get("timestamp"), float) and math.isfinite(args["timestamp"]):
                args["timestamp"] += t_last
            try:
                frame = HandFrame(**args)
            except DexTwistError:
                continue
            try:
                res = rt.step(frame)
            except HandednessError:  # the one typed refusal of step: a frame of the other hand
                assert frame.hand != rt.desc.hand
                continue
            _check_command(rt, res)


# ---- the readers --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, bytes]:
    d = tmp_path_factory.mktemp("valid")
    rec = synth.make_twist_recording(7, n_grips=1)
    short = Recording(rec.keypoints[:20], rec.layout, rec.timestamps[:20], wrist=rec.wrist[:20])
    out = {"npz": save_recording(d / "r.npz", short).read_bytes()}
    lines = []
    for t in range(len(short)):
        W = short.wrist[t]
        local = np.repeat(np.eye(4)[None], 25, axis=0)
        local[:, :3, 3] = (short.keypoints[t, :25] - W[:3, 3]) @ W[:3, :3]
        lines.append(
            json.dumps({"right_wrist": [W.tolist()], "right_fingers": local.tolist(), "timestamp": t / 90})
        )
    out["jsonl"] = ("\n".join(lines) + "\n").encode()
    return out


def _read(tmp_path: Path, name: str, data: bytes) -> None:
    p = tmp_path / name
    p.write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            rec = open_recording(p)
        except RecordingError:
            return
    assert isinstance(rec, Recording) and len(rec) > 0


@BUDGET
@given(data=st.data())
def test_any_damaged_file_gives_a_recording_or_a_recording_error(tmp_path, files, data):
    kind = data.draw(st.sampled_from(sorted(files)))
    raw = bytearray(files[kind])
    how = data.draw(st.sampled_from(["truncate", "flip", "splice", "random"]))
    if how == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw) - 1))]
    elif how == "flip":
        for _ in range(data.draw(st.integers(1, 4))):
            k = data.draw(st.integers(0, len(raw) - 1))
            raw[k] ^= 1 << data.draw(st.integers(0, 7))
    elif how == "splice":
        k = data.draw(st.integers(0, len(raw)))
        raw[k:k] = data.draw(st.binary(min_size=1, max_size=64))
    else:
        raw = bytearray(data.draw(st.binary(max_size=256)))
    _read(tmp_path, f"f.{kind}", bytes(raw))


json_value = st.recursive(
    st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=5),
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=5), children, max_size=4)
    ),
    max_leaves=20,
)


@BUDGET
@given(data=st.data())
def test_any_json_line_gives_a_recording_or_a_recording_error(tmp_path, files, data):
    lines = files["jsonl"].decode().splitlines()
    k = data.draw(st.integers(0, len(lines) - 1))
    obj = json.loads(lines[k])
    key = data.draw(st.sampled_from(["right_wrist", "right_fingers", "timestamp", "rightHand", "new"]))
    obj[key] = data.draw(json_value)
    lines[k] = json.dumps(obj)
    _read(tmp_path, "f.jsonl", ("\n".join(lines) + "\n").encode())


# ---- the role files -----------------------------------------------------------------------------------
def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    return "[" + ", ".join(_toml(x) for x in v) + "]"


toml_value = st.recursive(
    st.booleans() | st.floats() | st.integers(-(2**63), 2**63 - 1) | st.text(max_size=8),
    lambda children: st.lists(children, max_size=4),
    max_leaves=10,
)
ROLE_KEYS = (
    "name",
    "urdf",
    "hand",
    "palm_frame",
    "palm_normal",
    "R_operator_to_palm",
    "mount_frame",
    "motor_torque",
    "scaling",
    "origin_frame",
    "tip",
    "joints",
    "fingers",
)


@pytest.fixture(scope="module")
def robot_copy(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("robot") / "allegro_right"
    shutil.copytree(robot_dir("allegro_right"), d)
    return d


@BUDGET
@given(key=st.sampled_from(ROLE_KEYS), value=toml_value, nth=st.integers(0, 3))
def test_any_role_file_value_gives_a_description_or_a_typed_error(robot_copy, key, value, nth):
    text = (robot_dir("allegro_right") / "hand.toml").read_text().splitlines()
    hits = [i for i, line in enumerate(text) if line.split("=")[0].strip() == key]
    if not hits:
        return
    i = hits[nth % len(hits)]
    text[i] = f"{key} = {_toml(value)}"
    t = robot_copy / "hand.toml"
    t.write_text("\n".join(text) + "\n")
    with contextlib.suppress(RobotDescriptionError):
        load_description(t)
