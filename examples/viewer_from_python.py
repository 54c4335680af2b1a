"""Meshcat live view and a standalone HTML export, from Python.

    python examples/viewer_from_python.py [--robot allegro_right] [--html replay.html] [--live]

The HTML file is self-contained (three.js, the meshes and the animation in one file): open it in any
browser, no server. ``--live`` also starts a Meshcat server and plays the retargeting in real time at
the printed URL (``--zmq-url`` to use a running one). The same as ``dextwist view REC --html out.html``.
"""

from __future__ import annotations

import argparse

import dextwist
from dextwist import synth
from dextwist.viz import FrameBuilder, HandScene, LiveViewer, export_html, play_realtime


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="allegro_right")
    p.add_argument("--html", default="replay.html")
    p.add_argument("--grips", type=int, default=1)
    p.add_argument("--live", action="store_true", help="also play it in a live Meshcat viewer")
    p.add_argument("--zmq-url", default=None)
    args = p.parse_args(argv)

    rt = dextwist.Retargeter.from_config("default", robot=args.robot)
    rec = synth.make_twist_recording(0, n_grips=args.grips, hand=rt.desc.hand)
    scene = HandScene(dextwist.RobotHand.load(args.robot), rec.layout)  # robot meshes + human skeleton
    builder = FrameBuilder(scene, "virtual")  # "virtual": draw the object the tripod holds
    frames = [builder.from_step(frame, rt.step(frame), rt) for frame in rec]

    out = export_html(args.html, scene, frames, fps=30, title=f"{rt.desc.name}: a generated twist")
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB, {len(frames)} frames)")

    if args.live:
        with LiveViewer(scene, zmq_url=args.zmq_url) as viewer:  # prints the URL to open
            n = play_realtime(viewer, frames)
            print(f"played {len(frames)} frames live ({n} drawn)")


if __name__ == "__main__":
    main()
