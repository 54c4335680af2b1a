"""The Meshcat viewer: robot geometry, the drawn state, standalone HTML, and real browser screenshots."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("meshcat", reason="the viz extra (meshcat) is not installed")

from dextwist.evaluation.runner import run_recording, save_result
from dextwist.pipeline.retargeter import Retargeter
from dextwist.recording import Recording, save_recording
from dextwist.robot.model import RobotHand
from dextwist.viz import (
    BACKGROUND,
    COLORS,
    FrameBuilder,
    HandScene,
    LiveViewer,
    VizFrame,
    animation_html,
    export_html,
    offline_visualizer,
    play_realtime,
)
from dextwist.viz.geometry import robot_visuals

ARTIFACTS = Path(__file__).resolve().parent / "artifacts"
BUNDLED_HANDS = ("allegro_right", "allegro_left", "leap_right", "shadow_right", "shadow_left")


def _recording(rate: float = 30.0) -> Recording:
    try:
        from dextwist.synth import make_twist_recording
    except ImportError:
        make_twist_recording = None
    if make_twist_recording is not None:
        return make_twist_recording(1, n_grips=1, rate=rate)
    from dextwist.synth.skeleton import HandSkeleton, default_pose

    T = 60
    q = np.repeat(default_pose().reshape(1, 20), T, axis=0)
    q[:, 1::4] += np.linspace(0, 0.6, T)[:, None]
    kp = HandSkeleton().keypoints(q)
    return Recording(keypoints=kp, layout="avp25", timestamps=np.arange(T) / rate, hand="right")


@pytest.fixture(scope="module")
def rec() -> Recording:
    return _recording()


@pytest.fixture(scope="module")
def run(rec):
    """Scene, states and results of one retargeted recording (the states made while retargeting)."""
    rt = Retargeter.from_config("allegro_right")
    scene = HandScene(RobotHand.load("allegro_right"), rec.layout)
    fb = FrameBuilder(scene, "virtual")
    frames = []
    res = run_recording(rt, rec, on_frame=lambda t, r: frames.append(fb.from_step(rec[t], r, rt)))
    return scene, frames, res, rt


# ---- geometry and state --------------------------------------------------------------------------


@pytest.mark.parametrize("name", BUNDLED_HANDS)
def test_robot_visuals_are_the_urdf_meshes_and_ride_on_fk(name):
    import pinocchio as pin

    from dextwist.viz.geometry import package_dirs

    hand = RobotHand.load(name)
    root = ET.parse(hand.desc.urdf).getroot()
    files = [m.get("filename") for v in root.iter("visual") for m in v.iter("mesh")]
    assert len(files) > 10 and all((hand.desc.urdf.parent / f).is_file() for f in files)
    vis = robot_visuals(hand.model, hand.desc.urdf)
    n_visual = len(list(root.iter("visual")))
    assert len(vis) == n_visual
    assert sum(type(v.obj.geometry).__name__ == "MeshGeometry" for v in vis) == len(files)
    scene = HandScene(hand, None)
    q = hand.clip(hand.neutral() + 0.15 * (hand.q_upper - hand.q_lower))
    poses = scene.visual_poses(q)
    # each visual sits where Pinocchio's own visual model puts it, in the palm frame
    gm = pin.buildGeomFromUrdf(
        hand.model, str(hand.desc.urdf), pin.GeometryType.VISUAL, package_dirs(hand.desc.urdf)
    )
    gd = gm.createData()
    pin.forwardKinematics(hand.model, hand.data, hand.complete(q))
    pin.updateGeometryPlacements(hand.model, hand.data, gm, gd)
    T_root_palm = np.linalg.inv(hand.T_palm_to_root)
    for g, M in zip(gm.geometryObjects, gd.oMg, strict=True):
        np.testing.assert_allclose(poses[g.name], T_root_palm @ M.homogeneous, atol=1e-9)


def test_meshes_resolve_relative_and_package_paths_and_warn_when_missing(tmp_path):
    """A URDF outside the package whose meshes are given relative to its folder, as package://, and
    one that does not exist: the first two are drawn, the third is named in a warning."""
    import pinocchio as pin

    src = RobotHand.load("allegro_right").desc.urdf.parent / "meshes"
    (tmp_path / "desc" / "meshes").mkdir(parents=True)
    (tmp_path / "pkg" / "my_hand_description" / "meshes").mkdir(parents=True)
    shutil.copy(src / "link_0.0.obj", tmp_path / "desc" / "meshes" / "a.obj")
    shutil.copy(src / "link_1.0.obj", tmp_path / "pkg" / "my_hand_description" / "meshes" / "b.obj")
    urdf = tmp_path / "pkg" / "my_hand.urdf"
    urdf.write_text(
        '<robot name="m"><link name="base">'
        '<visual><geometry><mesh filename="../desc/meshes/a.obj"/></geometry></visual>'
        '<visual><geometry><mesh filename="package://my_hand_description/meshes/b.obj"/></geometry></visual>'
        '<visual><geometry><mesh filename="meshes/missing.obj"/></geometry></visual>'
        '<visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual>'
        "</link></robot>"
    )
    model = pin.buildModelFromUrdf(str(urdf))
    with pytest.warns(UserWarning, match="missing.obj"):
        vis = robot_visuals(model, urdf)
    kinds = sorted(type(v.obj.geometry).__name__ for v in vis)
    assert kinds == ["Box", "MeshGeometry", "MeshGeometry"]


def test_leap_geometry_loads():
    hand = RobotHand.load("leap_right")
    scene = HandScene(hand, "avp25")
    assert len(scene.visuals) > 10
    vis = offline_visualizer()
    scene.setup(vis)


def test_human_is_drawn_as_the_vector_stage_sees_it(rec, run):
    scene, _frames, _res, rt = run
    desc = rt.desc
    f = rec[len(rec) // 2]
    fb = FrameBuilder(scene)
    H, targets, R_P = fb.human(f)
    from dextwist.human.palm import operator_frame, palm_frame

    L = f.layout
    T_O = operator_frame(f.keypoints, L, f.hand)
    for k, r in enumerate(desc.vector_fingers):
        v = f.keypoints[L.tips[r]] - f.keypoints[L.wrist]
        expect = scene.vector_origin + desc.vector_scaling * desc.R_operator_to_palm @ T_O[:3, :3].T @ v
        np.testing.assert_allclose(targets[k], expect, atol=1e-12)
        np.testing.assert_allclose(H[L.tips[r]], expect + scene.human_offset, atol=1e-12)
    # the palm-frame axis maps with the same rotation: z of {P} goes to the drawn palm normal
    T_P = palm_frame(f.keypoints, L, f.hand)
    expect = desc.R_operator_to_palm @ T_O[:3, :3].T @ T_P[:3, 2]
    np.testing.assert_allclose(R_P @ [0, 0, 1.0], expect, atol=1e-12)
    # the default offset is sideways, away from the robot thumb, 0.30 m
    assert abs(np.linalg.norm(scene.human_offset) - 0.30) < 1e-12
    assert scene.human_offset @ rt.hand.tips_in_palm(rt.hand.neutral(), ["thumb"])[0] < 0


def test_states_follow_the_pipeline(run):
    scene, frames, res, _rt = run
    assert len(frames) == len(res["q"])
    np.testing.assert_array_equal(np.array([f.q for f in frames]), res["q"])
    active = np.array([f.active for f in frames])
    np.testing.assert_array_equal(active, res["active"])
    assert active.any(), "the test recording should contain a grip"
    on = [f for f in frames if f.active]
    assert all(f.robot_axis is not None and f.human_axis is not None for f in on)
    assert all(f.object_pose is not None for f in on)
    assert all(f.robot_axis is None and f.object_pose is None for f in frames if not f.active)
    np.testing.assert_allclose([f.theta_robot for f in frames], res["theta_robot"])
    # from the stored result, the same axes are re-latched from q_vector
    fb = FrameBuilder(scene, "virtual")
    stored = list(fb.from_result(res))
    for a, b in zip(frames, stored, strict=True):
        assert (a.robot_axis is None) == (b.robot_axis is None)
        if a.robot_axis is not None:
            np.testing.assert_allclose(a.robot_axis, b.robot_axis, atol=1e-9)
            np.testing.assert_allclose(a.object_angle, b.object_angle, atol=1e-9)


def test_text_lines():
    f = VizFrame(
        t=0.0,
        q=np.zeros(16),
        theta_task=np.radians(12.34),
        theta_robot=np.radians(-3.0),
        active=True,
        episode=2,
        status="stream lost",
    )
    assert f.text_lines() == ["θ_task   +12.3°", "θ_robot   -3.0°", "grip 2 ON", "stream lost"]


# ---- standalone HTML -----------------------------------------------------------------------------


def test_html_is_standalone_and_animated(run, tmp_path):
    scene, frames, _res, _rt = run
    html = animation_html(scene, frames, fps=15, title="unit")
    assert "MeshCat.Viewer" in html and "set_animation" not in html[:1000]
    # no network resource: no external script, stylesheet, image or fetch
    assert not re.search(r"""<(script|link|img|iframe)[^>]+(src|href)\s*=\s*["']?(https?:)?//""", html, re.I)
    assert not re.search(r"""(src|href)\s*=\s*["'](https?:)?//""", html, re.I)
    assert "viewer.connect" not in html.split("</script>")[-2]  # the page does not try to reach a server
    m = re.search(r"var D = (\{.*?\});\n", html)
    assert m, "the overlay's data is embedded"
    import json

    D = json.loads(m.group(1))
    assert len(D["t"]) == len(D["theta_task"]) and 0 < len(D["t"]) <= len(frames)
    assert D["t"][-1] == pytest.approx(frames[-1].t - frames[0].t, abs=1e-3)
    assert np.all(np.diff(D["t"])[:-1] >= 1 / 15 - 1e-3)  # subsampled (the last frame is always kept)
    out = export_html(tmp_path / "a" / "x.html", scene, frames, fps=15)
    assert out.is_file() and out.stat().st_size < 20e6


def test_view_cli_writes_html_for_recordings_and_results(rec, run, tmp_path):
    from dextwist.cli.main import main

    _scene, _frames, res, _rt = run
    r = save_recording(tmp_path / "rec.npz", rec)
    assert main(["view", str(r), "--html", str(tmp_path / "rec.html"), "--object", "virtual"]) == 0
    p = save_result(tmp_path / "res.npz", res)
    assert (
        main(
            [
                "view",
                str(p),
                "--html",
                str(tmp_path / "res.html"),
                "--recording",
                str(r),
                "--start",
                "1.0",
                "--end",
                "3.0",
            ]
        )
        == 0
    )
    assert main(["view", str(p), "--html", str(tmp_path / "robot_only.html")]) == 0
    for name in ("rec.html", "res.html", "robot_only.html"):
        assert "MeshCat.Viewer" in (tmp_path / name).read_text()
    assert main(["view", str(tmp_path / "nothing.npz"), "--html", str(tmp_path / "n.html")]) == 2


# ---- live viewer ---------------------------------------------------------------------------------


def test_live_viewer_plays_in_real_time(run):
    _scene, frames, _res, _rt = run
    live_scene = HandScene(RobotHand.load("allegro_right"), "avp25")
    with LiveViewer(live_scene, quiet=True) as v:
        assert v.url.startswith("http://127.0.0.1:")
        seq = frames[:12]
        t0 = time.perf_counter()
        n = play_realtime(v, seq)
        dt = time.perf_counter() - t0
        assert n >= 1
        assert dt >= 0.9 * (seq[-1].t - seq[0].t)
        proc = v.window.server_proc
    assert proc.poll() is not None  # the server is stopped on close


# ---- real browser ---------------------------------------------------------------------------------

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="chromium is not installed (apt-get install -y chromium) — browser screenshots skipped",
)


def screenshot(url: str, out: Path, tmp: Path, budget_ms: int = 5000) -> np.ndarray:
    """Load ``url`` in headless chromium (software WebGL), save a PNG at ``out``, return RGB pixels."""
    from PIL import Image

    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists():
        out.unlink()
    profile = tmp / f"chromium-profile-{out.stem}"
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        f"--user-data-dir={profile}",
        f"--virtual-time-budget={budget_ms}",
        f"--screenshot={out}",
        "--window-size=800,600",
        url,
    ]
    subprocess.run(cmd, capture_output=True, timeout=90, env={**os.environ, "HOME": str(tmp)})
    assert out.is_file(), "chromium wrote no screenshot"
    return np.asarray(Image.open(out).convert("RGB")).astype(int)


def check_hand_visible(px: np.ndarray, min_robot: int = 1500, min_human: int = 200) -> dict:
    """The canvas is not blank and shows the robot (blue) and the human (orange)."""
    bg = np.array(BACKGROUND) * 255
    differs = np.abs(px - bg).max(axis=2) > 12
    r, g, b = px[..., 0], px[..., 1], px[..., 2]
    blue = (b > r + 40) & (b > g + 15)  # the robot's links (0x3B6BB5 under Phong shading)
    orange = (r > 150) & (r > g + 40) & (g > b + 20)  # the human skeleton (0xFF7F0E / 0xD35400)
    stats = {"differs": int(differs.sum()), "blue": int(blue.sum()), "orange": int(orange.sum())}
    assert stats["differs"] > 0.01 * differs.size, f"the canvas looks blank: {stats}"
    assert stats["blue"] > min_robot, f"no robot hand in the picture: {stats}"
    assert stats["orange"] > min_human, f"no human hand in the picture: {stats}"
    return stats


@needs_chromium
def test_browser_shows_the_exported_html(run, tmp_path):
    scene, frames, _res, _rt = run
    path = export_html(tmp_path / "replay.html", scene, frames, fps=30, title="browser test")
    px = screenshot(path.resolve().as_uri(), ARTIFACTS / "viewer_html.png", tmp_path)
    check_hand_visible(px)


@needs_chromium
def test_browser_shows_the_live_viewer_page(run, tmp_path):
    _scene, frames, _res, _rt = run
    live_scene = HandScene(RobotHand.load("allegro_right"), "avp25")
    k = next((i for i, f in enumerate(frames) if f.active), len(frames) // 2)
    with LiveViewer(live_scene, quiet=True) as v:
        v.show(frames[k])
        px = screenshot(v.url, ARTIFACTS / "viewer_live.png", tmp_path, budget_ms=4000)
    check_hand_visible(px)
    assert COLORS["link"] == 0x3B6BB5  # the colour check above assumes it


def _robot_only_html(hand: RobotHand, path: Path) -> Path:
    scene = HandScene(hand, None, show_targets=False, show_object=False)
    q = hand.clip(hand.neutral() + 0.15 * (hand.q_upper - hand.q_lower))
    return export_html(path, scene, [VizFrame(0.0, q), VizFrame(0.1, q)], fps=10, title=hand.name)


def _robot_pixels(px: np.ndarray) -> tuple[int, int]:
    """Pixels of the robot's blue (0x3B6BB5 under Phong shading), and those of them on a shading edge."""
    r, g, b = px[..., 0], px[..., 1], px[..., 2]
    robot = (b > r + 40) & (b > g + 15)
    grad = np.abs(np.diff(px, axis=0)).sum(axis=2)[:, :-1] + np.abs(np.diff(px, axis=1)).sum(axis=2)[:-1]
    return int(robot.sum()), int(((grad > 24) & robot[:-1, :-1]).sum())


@needs_chromium
@pytest.mark.parametrize("name", ["allegro_right", "leap_right"])
def test_browser_draws_the_robot_meshes_not_boxes(name, tmp_path):
    """The bundled hand drawn with its meshes covers far more of the picture than the same hand with
    the generator's primitive visuals (boxes and spheres), at the same pose and camera."""
    from dextwist.robots import _generate, robot_dir

    prim = tmp_path / "prim"
    shutil.copytree(robot_dir(name), prim)
    text = (
        _generate.leap_right(meshes=False)
        if name == "leap_right"
        else _generate.allegro(name[8:], meshes=False)
    )
    (prim / f"{name}.urdf").write_text(text)
    hand_prim = RobotHand.load(prim / "hand.toml")
    assert not list(ET.parse(prim / f"{name}.urdf").getroot().iter("mesh"))
    mesh_html = _robot_only_html(RobotHand.load(name), tmp_path / "mesh.html")
    prim_html = _robot_only_html(hand_prim, tmp_path / "prim.html")
    n_mesh, e_mesh = _robot_pixels(screenshot(mesh_html.as_uri(), ARTIFACTS / f"{name}_meshes.png", tmp_path))
    n_prim, e_prim = _robot_pixels(
        screenshot(prim_html.as_uri(), ARTIFACTS / f"{name}_primitives.png", tmp_path)
    )
    print(
        f"{name}: robot pixels {n_mesh} (edges {e_mesh}) with meshes, "
        f"{n_prim} (edges {e_prim}) with primitives"
    )
    # the primitives are the meshes' envelopes, so the drawn areas are alike (measured: Allegro 74120 vs
    # 79016 px, LEAP 63408 vs 52390); the meshes' shape detail shows in the shading edges inside the
    # hand (measured 8738 vs 6378 and 15042 vs 6180)
    assert n_mesh > 0.8 * n_prim > 20_000
    assert e_mesh > 1.25 * e_prim


def _write_glb(path: Path, V: np.ndarray, F: np.ndarray) -> None:
    """A minimal glTF 2.0 binary file: one mesh, float32 positions and uint32 triangle indices."""
    import json
    import struct

    bv, bi = np.asarray(V, np.float32).tobytes(), np.asarray(F, np.uint32).tobytes()
    V = np.asarray(V, np.float32)
    gltf = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": len(bv) + len(bi)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(bv), "target": 34962},
            {"buffer": 0, "byteOffset": len(bv), "byteLength": len(bi), "target": 34963},
        ],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": len(V),
                "type": "VEC3",
                "min": V.min(0).tolist(),
                "max": V.max(0).tolist(),
            },
            {"bufferView": 1, "componentType": 5125, "count": int(np.size(F)), "type": "SCALAR"},
        ],
    }
    js = json.dumps(gltf).encode()
    js += b" " * (-len(js) % 4)
    binc = bv + bi + b"\0" * (-(len(bv) + len(bi)) % 4)
    body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(binc), 0x004E4942) + binc
    path.write_bytes(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)


def test_glb_visuals_are_drawn_from_pinocchios_loaded_mesh(tmp_path):
    """meshcat reads no .glb: the viewer draws the triangles Pinocchio's loader read (scale applied)."""
    import pinocchio as pin

    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    _write_glb(tmp_path / "tet.glb", V, F)
    urdf = tmp_path / "m.urdf"
    urdf.write_text(
        '<robot name="m"><link name="base"><visual><geometry>'
        '<mesh filename="tet.glb" scale="0.05 0.05 0.05"/></geometry></visual></link></robot>'
    )
    vis = robot_visuals(pin.buildModelFromUrdf(str(urdf)), urdf)
    assert [type(v.obj.geometry).__name__ for v in vis] == ["TriangularMeshGeometry"]
    np.testing.assert_allclose(
        np.sort(vis[0].obj.geometry.vertices, axis=0), np.sort(0.05 * V, axis=0), atol=1e-7
    )
    assert vis[0].obj.geometry.faces.shape == (4, 3)
