"""The fault table of docs/reliability.md: every bad file, config, role file and frame of issue 19, what
DexTwist must do with it and what it did.

    python benchmarks/fault_table.py [--update docs/reliability.md]

Each case is tried through the API (``open_recording``, ``load_config`` + ``Retargeter``,
``load_description``, ``HandFrame`` + ``Retargeter.step``) and, for files, configs and role files, through
the CLI as well (``dextwist retarget`` / ``dextwist hand``, in this process: an uncaught exception is a
traceback). A case passes when the API raises the expected typed error (or warning) and its message names
the field, and the CLI exits non-zero with a single line on stderr; a frame case passes when the stream
holds with a finite, in-limit, rigid command. It prints a markdown table (case, expected, observed, pass)
and exits non-zero when a case fails.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import shutil
import sys
import tempfile
import traceback
import warnings
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dextwist import synth
from dextwist.arm_math import rigidity_error
from dextwist.cli.main import main as cli_main
from dextwist.datasets import open_recording
from dextwist.errors import (
    ConfigError,
    DexTwistError,
    InputError,
    LayoutError,
    RecordingError,
    RobotDescriptionError,
)
from dextwist.human.frame import HandFrame
from dextwist.human.units import UnitWarning
from dextwist.pipeline.config import load_config
from dextwist.pipeline.retargeter import Retargeter
from dextwist.recording import load_recording, save_recording
from dextwist.robot.description import load_description
from dextwist.robots import robot_dir


@dataclass
class Case:
    """One fault: ``run(tmp)`` returns the API's observation; ``cli`` (optional) the CLI's arguments."""

    group: str
    name: str
    expected: str  # e.g. "RecordingError naming `timestamps`"
    error: type | None  # the expected exception (or warning) class; None: the stream must hold safely
    field: str  # text the message must contain
    run: Callable[[Path], None]
    cli: Callable[[Path], list[str]] | None = None
    cli_report: bool = False  # the CLI prints a report: exit 2 and an ERROR line on stdout


@dataclass
class Observed:
    text: str
    ok: bool


def observe(case: Case, tmp: Path) -> Observed:
    """Run the case through the API."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = case.run(tmp)
        except DexTwistError as e:
            msg = " ".join(str(e).split())
            ok = case.error is not None and isinstance(e, case.error) and case.field in msg
            return Observed(f"{type(e).__name__}: {_short(msg, tmp)}", ok)
        except Exception as e:
            tb = traceback.extract_tb(e.__traceback__)[-1]
            where = f"{Path(tb.filename).name}:{tb.lineno}"
            return Observed(f"untyped {type(e).__name__} at {where}: {_short(str(e), tmp)}", False)
    warned = [w for w in caught if case.error is not None and issubclass(w.category, case.error)]
    if warned:
        msg = " ".join(str(warned[0].message).split())
        return Observed(f"{warned[0].category.__name__}: {_short(msg, tmp)}", case.field in msg)
    if case.error is None:
        return Observed(str(result), True)
    return Observed("accepted silently", False)


def observe_cli(case: Case, tmp: Path) -> Observed | None:
    if case.cli is None:
        return None
    err, out = io.StringIO(), io.StringIO()
    try:
        with (
            contextlib.redirect_stderr(err),
            contextlib.redirect_stdout(out),
            warnings.catch_warnings(),
        ):
            warnings.simplefilter("ignore")
            rc = cli_main(case.cli(tmp))
    except BaseException as e:
        return Observed(f"traceback ({type(e).__name__})", False)
    if case.cli_report:
        n = sum("ERROR" in line for line in out.getvalue().splitlines())
        return Observed(f"exit {rc}, {n} ERROR line(s) in the report", rc == 2 and n > 0)
    lines = [line for line in err.getvalue().splitlines() if line.strip()]
    ok = rc != 0 and len(lines) == 1 and "Traceback" not in err.getvalue()
    return Observed(f"exit {rc}, {len(lines)} line(s) on stderr", ok)


def _short(msg: str, tmp: Path, n: int = 150) -> str:
    msg = msg.replace(str(tmp) + "/", "").replace(str(tmp), "")
    msg = msg.replace("|", "\\|")
    return msg if len(msg) <= n else msg[: n - 1] + "…"


# ---- the inputs ------------------------------------------------------------------------------------
REC = synth.make_twist_recording(9, n_grips=2)


def _npz(tmp: Path, name: str, **changes) -> Path:
    d = REC.to_arrays()
    d.update(changes)
    p = tmp / name
    np.savez(p, **d)
    return p


def _valid_npz(tmp: Path) -> Path:
    return save_recording(tmp / "valid.npz", REC)


def _truncated(tmp: Path) -> Path:
    data = _valid_npz(tmp).read_bytes()
    p = tmp / "truncated.npz"
    p.write_bytes(data[: len(data) // 2])
    return p


def _member_data_offset(data: bytes, info: zipfile.ZipInfo) -> int:
    h = info.header_offset
    return (
        h
        + 30
        + int.from_bytes(data[h + 26 : h + 28], "little")
        + int.from_bytes(data[h + 28 : h + 30], "little")
    )


def _bitflip(tmp: Path) -> Path:
    src = _valid_npz(tmp)
    data = bytearray(src.read_bytes())
    with zipfile.ZipFile(src) as z:
        info = z.getinfo("keypoints.npy")
    data[_member_data_offset(data, info) + info.compress_size // 2] ^= 0x04
    p = tmp / "bitflip.npz"
    p.write_bytes(bytes(data))
    return p


def _bad_deflate(tmp: Path) -> Path:
    src = _valid_npz(tmp)
    data = bytearray(src.read_bytes())
    with zipfile.ZipFile(src) as z:
        info = z.getinfo("keypoints.npy")
    k = _member_data_offset(data, info)
    data[k : k + 8] = b"\xff" * 8  # an invalid deflate block header: zlib.error
    p = tmp / "bad_deflate.npz"
    p.write_bytes(bytes(data))
    return p


def _text_npz(tmp: Path) -> Path:
    p = tmp / "notes.npz"
    p.write_text("my notes about the session\n")
    return p


def _zero_frames(tmp: Path) -> Path:
    return _npz(
        tmp,
        "empty.npz",
        keypoints=REC.keypoints[:0],
        timestamps=REC.timestamps[:0],
        wrist=REC.wrist[:0],
        confidence=REC.confidence[:0] if REC.confidence is not None else None,
    )


def _egodex(tmp: Path, timestamps) -> Path:
    import h5py

    from dextwist.datasets.egodex import egodex_joint_names
    from dextwist.datasets.frames import R_ZUP_FROM_YUP

    p = tmp / "egodex.hdf5"
    T = len(REC)
    names = egodex_joint_names("right", REC.layout.name)
    with h5py.File(p, "w") as f:
        tr = f.create_group("transforms")
        for j, n in enumerate(names):
            P = np.tile(np.eye(4), (T, 1, 1))
            P[:, :3, 3] = REC.keypoints[:, j] @ R_ZUP_FROM_YUP  # z-up → y-up
            tr.create_dataset(n, data=P)
        f.create_dataset("timestamps", data=timestamps)
    return p


def _jsonl(tmp: Path, lines: list[str]) -> Path:
    p = tmp / "stream.jsonl"
    p.write_text("\n".join(lines) + "\n")
    return p


def _avp_line(t: int) -> dict:
    W = REC.wrist[t]
    local = np.repeat(np.eye(4)[None], 25, axis=0)
    local[:, :3, 3] = (REC.keypoints[t, :25] - W[:3, 3]) @ W[:3, :3]
    return {"right_wrist": [W.tolist()], "right_fingers": local.tolist(), "timestamp": t / 90}


def _config(tmp: Path, text: str, name: str = "cfg.toml") -> Path:
    p = tmp / name
    p.write_text('robot = "allegro_right"\n' + text + "\n")
    return p


def _config_run(path: Path) -> None:
    """Load a config, build a retargeter and run 60 frames: a NaN or out-of-limit command is a silently
    wrong result (raised here as an untyped error)."""
    rt = Retargeter(load_config(path))
    for f in list(REC)[:60]:
        res = rt.step(f)
        if not (np.isfinite(res.q).all() and np.isfinite(res.arm_cmd).all()):
            raise ArithmeticError("accepted, then a NaN command")
        if (res.q < rt.hand.q_lower).any() or (res.q > rt.hand.q_upper).any():
            raise ArithmeticError("accepted, then q outside the joint limits")
        if res.held:
            raise ArithmeticError("accepted, then every frame held")


def _robot(tmp: Path, edit_toml=None, edit_urdf=None) -> Path:
    d = tmp / "robot"
    if d.exists():
        shutil.rmtree(d)
    shutil.copytree(robot_dir("allegro_right"), d)
    t, u = d / "hand.toml", d / "allegro_right.urdf"
    if edit_toml:
        t.write_text(edit_toml(t.read_text()))
    if edit_urdf:
        u.write_text(edit_urdf(u.read_text()))
    return t


def _frame(**change) -> Callable[[Path], None]:
    def run(tmp: Path) -> None:
        args = dict(keypoints=REC.keypoints[30], layout=REC.layout, timestamp=1.0, hand="right")
        args.update(change)
        HandFrame(**args)

    return run


_RT: dict[str, Retargeter] = {}


def _stream(edit: Callable[[np.ndarray], None]) -> Callable[[Path], None]:
    """A twist stream whose frames 40–49 are edited; every command must stay finite, in-limit, rigid
    (and the edited frames held)."""

    def run(tmp: Path) -> str:
        rt = _RT.get("allegro") or _RT.setdefault("allegro", Retargeter(load_config("allegro_right")))
        rt.reset()
        held = 0
        for k, f in enumerate(REC):
            kp = f.keypoints.copy()
            if 40 <= k < 50:
                edit(kp)
            res = rt.step(
                HandFrame(kp, f.layout, f.timestamp, f.hand, f.T_wrist_to_world, f.frame, f.confidence)
            )
            if not (np.isfinite(res.q).all() and np.isfinite(res.arm_cmd).all()):
                raise ArithmeticError(f"frame {k}: a non-finite command")
            if (res.q < rt.hand.q_lower).any() or (res.q > rt.hand.q_upper).any():
                raise ArithmeticError(f"frame {k}: q outside the limits")
            if not rigidity_error(res.arm_cmd) <= 1e-6:
                raise ArithmeticError(f"frame {k}: a non-rigid arm command")
            held += 40 <= k < 50 and res.held
        return f"finite, in-limit, rigid commands; {held} of the 10 broken frames held"

    return run


def _retarget(path_fn: Callable[[Path], Path]) -> Callable[[Path], list[str]]:
    return lambda tmp: ["retarget", str(path_fn(tmp)), "-o", str(tmp / "out.npz")]


def _retarget_cfg(text: str) -> Callable[[Path], list[str]]:
    return lambda tmp: [
        "retarget",
        str(_valid_npz(tmp)),
        "--config",
        str(_config(tmp, text)),
        "-o",
        str(tmp / "o.npz"),
    ]


def _hand_cli(**kw) -> Callable[[Path], list[str]]:
    return lambda tmp: ["hand", str(_robot(tmp, **kw))]


def cases() -> list[Case]:
    L = REC.layout
    out: list[Case] = []

    def file(name, fn, field, error=RecordingError):
        out.append(
            Case(
                "file",
                name,
                f"{error.__name__} naming {field}",
                error,
                field,
                lambda t: open_recording(fn(t)),
                _retarget(fn),
            )
        )

    file("npz truncated", _truncated, "truncated.npz")
    file("npz with a flipped bit", _bitflip, "truncated or corrupt")
    file("npz with corrupt deflate data", _bad_deflate, "truncated or corrupt")
    file("npz with 0 frames", _zero_frames, "0 frames")
    file("text file named .npz", _text_npz, "not an .npz archive")
    file(
        "npz without keypoints",
        lambda t: _npz(t, "nokp.npz", keypoints=None) if False else _npz_drop(t, "keypoints"),
        "keypoints",
    )
    file(
        "npz keypoints (T, 20, 3)",
        lambda t: _npz(t, "shape.npz", keypoints=REC.keypoints[:, :20]),
        "keypoints",
    )
    file(
        "npz string timestamps",
        lambda t: _npz(t, "ts.npz", timestamps=REC.timestamps.astype(str)),
        "timestamps",
    )
    file(
        "npz timestamps going back",
        lambda t: _npz(t, "back.npz", timestamps=REC.timestamps[::-1].copy()),
        "timestamps",
    )
    file(
        "npz NaN timestamp",
        lambda t: _npz(t, "nan.npz", timestamps=np.where(np.arange(len(REC)) == 5, np.nan, REC.timestamps)),
        "timestamps",
    )
    file(
        "npz string confidences",
        lambda t: _npz(t, "conf.npz", confidence=np.full(REC.keypoints.shape[:2], "high")),
        "confidence",
    )
    file(
        "npz confidences of 0-100",
        lambda t: _npz(t, "conf100.npz", confidence=np.full(REC.keypoints.shape[:2], 80.0)),
        "confidence must lie in [0, 1]",
    )
    file(
        "npz every keypoint NaN",
        lambda t: _npz(t, "allnan.npz", keypoints=np.full_like(REC.keypoints, np.nan)),
        "every keypoint is NaN",
    )
    file("npz hand = 'both'", lambda t: _npz(t, "hand.npz", hand=np.array("both")), "hand")
    file("npz unknown layout", lambda t: _npz(t, "layout.npz", layout=np.array("kinect")), "layout")
    file("npz object array", lambda t: _npz_object(t), "object (pickled)")
    file(
        "keypoints in millimetres", lambda t: _npz(t, "mm.npz", keypoints=REC.keypoints * 1e3), "millimetres"
    )
    file("keypoints × 1e6", lambda t: _npz(t, "e6.npz", keypoints=REC.keypoints * 1e6), "micrometres")
    file(
        "keypoints in centimetres", lambda t: _npz(t, "cm.npz", keypoints=REC.keypoints * 1e2), "centimetres"
    )
    file(
        "EgoDex string timestamps",
        lambda t: _egodex(t, np.array([f"{x:.3f}" for x in REC.timestamps], dtype="S")),
        "timestamps",
    )
    file("EgoDex truncated", lambda t: _cut(_egodex(t, REC.timestamps)), "egodex")
    file(
        "avp JSON lines: truncated line",
        lambda t: _jsonl(t, [json.dumps(_avp_line(0)), json.dumps(_avp_line(1))[:50]]),
        "line 2",
    )
    file(
        "avp JSON lines: wrist 'eye'",
        lambda t: _jsonl(t, [json.dumps({**_avp_line(0), "right_wrist": "eye"})]),
        "right_wrist",
    )
    file(
        "avp JSON lines: string timestamp",
        lambda t: _jsonl(t, [json.dumps({**_avp_line(0), "timestamp": "noon"})]),
        "line 1",
    )
    file("avp JSON lines: binary", lambda t: _bin(t), "not UTF-8")
    file("avp JSON lines: empty", lambda t: _jsonl(t, [""]), "no frames")

    def config(name, text, field):
        out.append(
            Case(
                "config",
                name,
                f"ConfigError naming {field}",
                ConfigError,
                field,
                lambda t: _config_run(_config(t, text)),
                _retarget_cfg(text),
            )
        )

    config("solver max_iter = 'many'", '[solver]\nname = "gn_qp"\noptions = {max_iter = "many"}', "max_iter")
    config(
        "solver qp_solver not installed",
        '[solver]\nname = "gn_qp"\noptions = {qp_solver = "nosuch"}',
        "qp_solver",
    )
    config("solver max_iter = -3", '[solver]\nname = "gn_qp"\noptions = {max_iter = -3}', "max_iter")
    config("misspelt solver option max_itr", '[solver]\nname = "gn_qp"\noptions = {max_itr = 3}', "max_itr")
    config("vector.beta = -1", "[vector]\nbeta = -1.0", "beta")
    config("vector.huber_delta = -0.01", "[vector]\nhuber_delta = -0.01", "huber_delta")
    config("vector.step_max = 0", "[vector]\nstep_max = 0.0", "step_max")
    config("twist.step_max = nan", "[twist]\nstep_max = nan", "step_max")
    config("twist.delta_max = inf", "[twist]\ndelta_max = inf", "delta_max")
    config("arm.translation_scale = nan", "[arm]\ntranslation_scale = nan", "translation_scale")
    config("negative twist weight", "[twist.weights]\nw_rot = -1.0", "w_rot")
    config(
        "non-rigid T_headset_to_base",
        "[arm]\nT_headset_to_base = [[2.0,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]",
        "T_headset_to_base",
    )
    config("min_confidence = 2", "min_confidence = 2.0", "min_confidence")
    config("unknown top-level key", "robott = 3", "robott")

    def role(name, field, **edits):
        out.append(
            Case(
                "role file",
                name,
                f"RobotDescriptionError naming {field}",
                RobotDescriptionError,
                field,
                lambda t: load_description(_robot(t, **edits)),
                _hand_cli(**edits),
            )
        )

    role(
        "scaling = 'big'", "vector.scaling", edit_toml=lambda s: s.replace("scaling = 1.6", 'scaling = "big"')
    )
    role("scaling = -1", "vector.scaling", edit_toml=lambda s: s.replace("scaling = 1.6", "scaling = -1.0"))
    role(
        "inverted URDF limits",
        "limits lower=0.47 > upper=-0.47",
        edit_urdf=lambda s: s.replace('lower="-0.47" upper="0.47"', 'lower="0.47" upper="-0.47"', 1),
    )

    def conventions(tmp: Path) -> None:
        """Handedness: the hand zoo's convention check, run by ``RobotHand.load`` (and ``dextwist hand``)."""
        from dextwist.robot.model import RobotHand

        RobotHand.load(_robot(tmp, edit_toml=lambda s: s.replace('hand = "right"', 'hand = "left"')))

    out.append(
        Case(
            "role file",
            "hand = 'left' on a right URDF",
            "RobotDescriptionError naming the fix (RobotHand.load); `dextwist hand` exits 2",
            RobotDescriptionError,
            'set hand = "right"',
            conventions,
            _hand_cli(edit_toml=lambda s: s.replace('hand = "right"', 'hand = "left"')),
            cli_report=True,
        )
    )
    role(
        "palm_normal not unit",
        "palm_normal",
        edit_toml=lambda s: s.replace("palm_normal = [1.0, 0.0, 0.0]", "palm_normal = [2.0, 0.0, 0.0]"),
    )
    role(
        "palm_normal strings",
        "palm_normal",
        edit_toml=lambda s: s.replace("palm_normal = [1.0, 0.0, 0.0]", 'palm_normal = ["x", "y", "z"]'),
    )
    role("unknown joint", "joint_99", edit_toml=lambda s: s.replace('"joint_0.0"', '"joint_99"', 1))
    role("tip = 3", "fingers.index.tip", edit_toml=lambda s: s.replace('tip = "link_3.0_tip"', "tip = 3"))
    role("unknown key", "scalng", edit_toml=lambda s: s.replace("[vector]", "scalng = 2\n[vector]"))

    def frame(name, field, error, **change):
        out.append(Case("frame", name, f"{error.__name__} naming {field}", error, field, _frame(**change)))

    frame("timestamp None", "timestamp", InputError, timestamp=None)
    frame("timestamp '0.5'", "timestamp", InputError, timestamp="0.5")
    frame("timestamp array", "timestamp", InputError, timestamp=np.array([0.5, 0.6]))
    frame("ragged keypoint list", "keypoints", InputError, keypoints=[[0.0, 0.0, 0.0]] * (L.n - 1) + [[0.0]])
    frame("string confidences", "confidence", InputError, confidence=["high"] * L.n)
    frame("keypoints (21, 3) for avp25", "keypoints", LayoutError, keypoints=np.zeros((21, 3)))
    frame("hand = 'both'", "hand", InputError, hand="both")
    frame("frame in millimetres", "millimetres", UnitWarning, keypoints=REC.keypoints[30] * 1e3)

    def stream(name, edit):
        out.append(Case("stream", name, "finite, in-limit, rigid commands", None, "", _stream(edit)))

    th, mk = L.tips["thumb"], L.middle_knuckle
    stream("1e300 thumb tip mid-grip", lambda kp: kp.__setitem__((th, 0), 1e300))
    stream("1e300 middle knuckle", lambda kp: kp.__setitem__((mk, 1), 1e300))
    stream("1e155 on every keypoint", lambda kp: kp.__imul__(1e155))
    stream("NaN wrist", lambda kp: kp.__setitem__(L.wrist, np.nan))
    stream("collapsed hand", lambda kp: kp.__setitem__(slice(None), kp[0].copy()))
    stream(
        "tripod tips together",
        lambda kp: kp.__setitem__([th, L.tips["index"], L.tips["middle"]], kp[th].copy()),
    )

    def other_hand(tmp: Path) -> None:
        from dextwist.runner import run_recording

        run_recording(Retargeter(load_config("allegro_left")), REC)

    out.append(
        Case(
            "stream",
            "right recording on a left robot",
            "HandednessError naming --mirror",
            DexTwistError,
            "--mirror",
            other_hand,
            lambda t: ["retarget", str(_valid_npz(t)), "--robot", "allegro_left", "-o", str(t / "o.npz")],
        )
    )

    def _relabelled_npz(tmp: Path) -> Path:
        d = REC.to_arrays()
        d["hand"] = np.array("left")
        p = tmp / "relabelled.npz"
        np.savez(p, **d)
        return p

    def relabelled(tmp: Path) -> None:
        from dextwist.runner import run_recording

        run_recording(Retargeter(load_config("allegro_left")), load_recording(_relabelled_npz(tmp)))

    out.append(
        Case(
            "stream",
            "right recording labelled left",
            "HandednessError naming the label to set",
            DexTwistError,
            "relabel it hand = 'right'",
            relabelled,
            lambda t: ["retarget", str(_relabelled_npz(t)), "--robot", "allegro_left", "-o", f"{t}/o.npz"],
        )
    )
    return out


def _npz_drop(tmp: Path, key: str) -> Path:
    d = REC.to_arrays()
    d.pop(key)
    p = tmp / f"no_{key}.npz"
    np.savez(p, **d)
    return p


def _npz_object(tmp: Path) -> Path:
    d = REC.to_arrays()
    d["hand"] = np.array(["right", None], dtype=object)
    p = tmp / "object.npz"
    np.savez(p, **d)
    return p


def _cut(p: Path) -> Path:
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 3])
    return p


def _bin(tmp: Path) -> Path:
    p = tmp / "binary.jsonl"
    p.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00\x00 not text")
    return p


def table(rows: list[tuple[Case, Observed, Observed | None]]) -> str:
    lines = ["| case | expected | observed (API) | CLI | pass |", "|---|---|---|---|---|"]
    for c, api, cli in rows:
        ok = api.ok and (cli is None or cli.ok)
        cli_text = "—" if cli is None else cli.text
        lines.append(
            f"| {c.group}: {c.name} | {c.expected} | {api.text} | {cli_text} | {'yes' if ok else '**no**'} |"
        )
    n_ok = sum(a.ok and (b is None or b.ok) for _, a, b in rows)
    lines.append("")
    lines.append(f"{n_ok} of {len(rows)} cases pass.")
    return "\n".join(lines)


def update_between(path: Path, marker: str, text: str) -> None:
    """Replace what ``path`` holds between ``<!-- marker -->`` and ``<!-- /marker -->`` by ``text``."""
    doc = path.read_text()
    start, end = f"<!-- {marker} -->", f"<!-- /{marker} -->"
    i, j = doc.index(start) + len(start), doc.index(end)
    path.write_text(doc[:i] + "\n" + text + "\n" + doc[j:])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--update",
        default=None,
        help="also write the table into this markdown file (between its fault-table markers)",
    )
    args = p.parse_args(argv)
    rows = []
    for c in cases():
        with tempfile.TemporaryDirectory() as d:
            tmp = Path(d)
            rows.append((c, observe(c, tmp), observe_cli(c, tmp)))
    text = table(rows)
    print(text)
    if args.update:
        update_between(Path(args.update), "fault-table", text)
    return 0 if all(a.ok and (b is None or b.ok) for _, a, b in rows) else 1


if __name__ == "__main__":
    with np.errstate(all="ignore"):
        sys.exit(main())
