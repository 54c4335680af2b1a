"""Recorded playback as ONE standalone HTML file (meshcat Animation + ``Visualizer.static_html()``).

The file inlines meshcat's viewer JavaScript and every drawing command, so it plays offline from disk
with no server and no network resource. A small read-out (θ_task, θ_robot, grip state, time) is
injected as an HTML overlay that follows the animation's clock.

No meshcat server is needed either: :class:`OfflineWindow` stands in for meshcat's ``ViewerWindow``
and keeps the scene tree exactly as meshcat's ZMQ server does, then builds the same standalone page.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np

from dextwist.viz.geometry import mg  # noqa: F401  (raises the install hint without meshcat)
from dextwist.viz.scene import HandScene, VizFrame, live_sink

_HTML = """<!DOCTYPE html>
<html>
    <head> <meta charset=utf-8> <title>{title}</title> </head>
    <body>
        <div id="meshcat-pane">
        </div>
        <script>
            {mainminjs}
        </script>
        <script>
            var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
            {commands}
        </script>
         <style>
            body {{margin: 0; }}
            #meshcat-pane {{
                width: 100vw;
                height: 100vh;
                overflow: hidden;
            }}
        </style>
        <script id="embedded-json"></script>
    </body>
</html>
"""


class OfflineWindow:
    """A meshcat window without a server: records the scene like meshcat's ZMQ server and serves its
    standalone HTML through :meth:`get_scene` (so ``Visualizer(window=OfflineWindow()).static_html()``
    works)."""

    def __init__(self, title: str = "DexTwist") -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.title = title
        self.web_url = None

    def send(self, command) -> None:
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        cmd = data["type"]
        path = [p for p in data["path"].split("/") if p]
        packed = umsgpack.packb(data)
        if cmd == "set_transform":
            find_node(self.tree, path).transform = packed
        elif cmd == "set_object":
            node = find_node(self.tree, path)
            node.object = packed
            node.properties = []
        elif cmd == "set_property":
            find_node(self.tree, path).properties.append(packed)
        elif cmd == "set_animation":
            find_node(self.tree, path).animation = packed
        elif cmd == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                if path[-1] in parent:
                    del parent[path[-1]]
            else:
                self.tree = SceneTree()

    def get_scene(self) -> str:
        from meshcat.servers.tree import walk
        from meshcat.servers.zmqserver import VIEWER_ROOT, create_command

        commands = []
        for node in walk(self.tree):
            if node.object is not None:
                commands.append(create_command(node.object))
            for p in node.properties:
                commands.append(create_command(p))
            if node.transform is not None:
                commands.append(create_command(node.transform))
            if node.animation is not None:
                commands.append(create_command(node.animation))
        js = Path(VIEWER_ROOT, "main.min.js").read_text(encoding="utf-8")
        return _HTML.format(title=self.title, mainminjs=js, commands="".join(commands))

    def close(self) -> None:
        pass


def offline_visualizer(title: str = "DexTwist"):
    """A ``meshcat.Visualizer`` drawing into an :class:`OfflineWindow`."""
    import meshcat

    return meshcat.Visualizer(window=OfflineWindow(title))


def quat_xyzw(R: np.ndarray) -> list[float]:
    """Unit quaternion (x, y, z, w) of a rotation matrix (Shepperd's method)."""
    m00, m01, m02 = float(R[0, 0]), float(R[0, 1]), float(R[0, 2])
    m10, m11, m12 = float(R[1, 0]), float(R[1, 1]), float(R[1, 2])
    m20, m21, m22 = float(R[2, 0]), float(R[2, 1]), float(R[2, 2])
    tr = m00 + m11 + m22
    if tr > 0:
        s = 2.0 * (tr + 1.0) ** 0.5
        q = [(m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s]
    elif m00 > m11 and m00 > m22:
        s = 2.0 * max(1.0 + m00 - m11 - m22, 1e-12) ** 0.5
        q = [0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s]
    elif m11 > m22:
        s = 2.0 * max(1.0 + m11 - m00 - m22, 1e-12) ** 0.5
        q = [(m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s]
    else:
        s = 2.0 * max(1.0 + m22 - m00 - m11, 1e-12) ** 0.5
        q = [(m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s]
    n = (q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2) ** 0.5
    return [v / n for v in q]


def _f32(a) -> object:
    import umsgpack

    return umsgpack.Ext(0x17, np.ascontiguousarray(a, dtype=np.float32).tobytes())


class TrackAnimation:
    """A meshcat animation (``set_animation`` command) whose tracks are packed as typed arrays.

    meshcat-python's :class:`meshcat.animation.Animation` writes one msgpack map per keyframe, which
    costs seconds to pack for a few hundred frames of a hand; three.js also accepts a track as
    ``times`` and ``values`` arrays, sent here as Float32Array blobs (meshcat's msgpack extension 0x17).
    Position, quaternion and scale keys that repeat their neighbours are dropped (linear interpolation
    gives the same values); visibility tracks (discrete) keep only their changes.
    """

    def __init__(self, fps: float) -> None:
        self.fps = float(fps)
        self.tracks: dict[str, dict[str, tuple[str, list[float], list]]] = {}

    def add(self, path: str, prop: str, jstype: str, frame: float, value) -> None:
        node = self.tracks.setdefault(path, {})
        if prop not in node:
            node[prop] = (jstype, [], [])
        _, times, values = node[prop]
        if jstype == "boolean" and values and values[-1] == value:
            return
        if jstype == "quaternion" and values:
            prev = values[-1]
            if sum(a * b for a, b in zip(prev, value, strict=True)) < 0:
                value = [-v for v in value]
        times.append(float(frame))
        values.append(value)

    def lower(self) -> list[dict]:
        from meshcat.path import Path as MPath

        out = []
        for path, props in self.tracks.items():
            tracks = []
            for prop, (jstype, times, values) in props.items():
                if jstype == "boolean":
                    tracks.append(
                        {
                            "name": "." + prop,
                            "type": "boolean",
                            "times": _f32(times),
                            "values": [bool(v) for v in values],
                        }
                    )
                    continue
                t = np.asarray(times, float)
                V = np.asarray(values, float).reshape(len(times), -1)
                keep = np.ones(len(t), bool)
                if len(t) > 2:
                    same_prev = np.all(V[1:-1] == V[:-2], axis=1)
                    same_next = np.all(V[1:-1] == V[2:], axis=1)
                    keep[1:-1] = ~(same_prev & same_next)
                tracks.append(
                    {
                        "name": "." + prop,
                        "type": jstype,
                        "times": _f32(t[keep]),
                        "values": _f32(V[keep].ravel()),
                    }
                )
            out.append(
                {
                    "path": MPath(("meshcat",)).append(path).lower(),
                    "clip": {"fps": self.fps, "name": "default", "tracks": tracks},
                }
            )
        return out


class _SetTrackAnimation:
    def __init__(self, anim: TrackAnimation, play: bool, repetitions: int) -> None:
        self.anim, self.play, self.repetitions = anim, play, repetitions

    def lower(self) -> dict:
        return {
            "type": "set_animation",
            "animations": self.anim.lower(),
            "options": {"play": self.play, "repetitions": self.repetitions},
            "path": "",
        }


class _TrackSink:
    """The :class:`~dextwist.viz.scene.HandScene` sink writing one keyframe into a TrackAnimation."""

    def __init__(self, anim: TrackAnimation, frame: float) -> None:
        self.anim, self.frame = anim, frame

    def pose(self, path: str, T: np.ndarray, scale: np.ndarray | None = None) -> None:
        a, k = self.anim, self.frame
        a.add(path, "position", "vector3", k, [float(T[0, 3]), float(T[1, 3]), float(T[2, 3])])
        a.add(path, "quaternion", "quaternion", k, quat_xyzw(T))
        if scale is not None:
            a.add(path, "scale", "vector3", k, [float(s) for s in scale])

    def visible(self, path: str, flag: bool) -> None:
        self.anim.add(path, "visible", "boolean", self.frame, bool(flag))


def subsample(frames: Sequence[VizFrame], fps: float) -> list[VizFrame]:
    """Frames at most ``fps`` per second apart (the first and the last always kept)."""
    if not frames:
        return []
    out = [frames[0]]
    for f in frames[1:-1]:
        if f.t - out[-1].t >= 1.0 / fps - 1e-9:
            out.append(f)
    if len(frames) > 1:
        out.append(frames[-1])
    return out


def _num(x: float) -> float | None:
    return round(float(np.degrees(x)), 2) if np.isfinite(x) else None


def animation_html(
    scene: HandScene,
    frames: Sequence[VizFrame],
    *,
    fps: float = 30.0,
    title: str = "",
    loop: bool = True,
    collapse_controls: bool = True,
) -> str:
    """The standalone HTML of an animation of ``frames`` (subsampled to ``fps``)."""
    if not frames:
        raise ValueError("nothing to export: no frames")
    kept = subsample(list(frames), fps)
    vis = offline_visualizer(title or "DexTwist")
    scene.setup(vis)
    scene.draw(live_sink(vis), kept[0])  # the still scene before the animation starts
    anim = TrackAnimation(fps)
    t0 = kept[0].t
    for f in kept:
        scene.draw(_TrackSink(anim, (f.t - t0) * fps), f)
    vis.window.send(_SetTrackAnimation(anim, play=True, repetitions=10**6 if loop else 1))
    html = vis.static_html()
    data = {
        "title": title or "DexTwist",
        "t": [round(f.t - t0, 4) for f in kept],
        "t_show": [round(f.t, 3) for f in kept],
        "theta_task": [_num(f.theta_task) for f in kept],
        "theta_robot": [_num(f.theta_robot) for f in kept],
        "active": [bool(f.active) for f in kept],
        "held": [bool(f.held) for f in kept],
        "episode": [int(f.episode) for f in kept],
        "collapse_controls": bool(collapse_controls),
    }
    overlay = resources.files("dextwist.viz").joinpath("overlay.html").read_text(encoding="utf-8")
    overlay = overlay.replace("__DEXTWIST_DATA__", json.dumps(data).replace("</", "<\\/"))
    i = html.rfind("</body>")
    return html[:i] + overlay + html[i:]


def export_html(path: str | os.PathLike, scene: HandScene, frames: Sequence[VizFrame], **kw) -> Path:
    """Write :func:`animation_html` to ``path`` (atomically); returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.name}.tmp")
    tmp.write_text(animation_html(scene, frames, **kw), encoding="utf-8")
    os.replace(tmp, p)
    return p
