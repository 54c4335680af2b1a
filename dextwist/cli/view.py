"""``dextwist view FILE.npz [--html OUT.html] [--robot NAME]``: see a recording or a result in Meshcat.

A recording (design §5: ``keypoints`` …) is retargeted on the fly and shown with the robot; a result
file (``q``, ``joint_names`` …) has its stored joint angles drawn (add ``--recording`` to draw the human
hand it came from). Without ``--html`` a live viewer starts (meshcat's server; its URL is printed),
waits for a browser and plays at real time; Ctrl-C stops. With ``--html`` one standalone HTML file is
written that plays the whole thing offline. What is drawn: docs/viewer.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from dextwist.cli.common import add_pipeline_arguments, config_from_args
from dextwist.errors import InputError, RecordingError
from dextwist.recording import read_npz


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", help="recording .npz (retargeted on the fly) or result .npz (stored q drawn)")
    p.add_argument(
        "--html",
        metavar="OUT.html",
        default=None,
        help="write one standalone HTML file (plays offline) instead of starting the viewer",
    )
    add_pipeline_arguments(p)
    p.add_argument(
        "--recording", default=None, help="with a result file: its recording, to draw the human hand as well"
    )
    p.add_argument(
        "--object",
        choices=["auto", "virtual", "none"],
        default="auto",
        help="auto: the simulated object when the result has one; virtual: a cap held by the "
        "robot tripod during grips, turned by the grip's theta_robot; none",
    )
    p.add_argument(
        "--human-offset",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        default=None,
        help="where the human hand is drawn relative to the vector origin, robot palm frame "
        "(m; default 0.30 m sideways, away from the robot thumb)",
    )
    p.add_argument(
        "--overlay",
        action="store_true",
        help="draw the scaled human hand on the robot (the vector stage's view)",
    )
    p.add_argument("--no-targets", action="store_true", help="do not draw the vector stage's tip targets")
    p.add_argument("--fps", type=float, default=30.0, help="HTML: animation frames per second (default 30)")
    p.add_argument("--start", type=float, default=None, help="first second to show")
    p.add_argument("--end", type=float, default=None, help="last second to show")
    p.add_argument("--speed", type=float, default=1.0, help="live: playback speed (default real time)")
    p.add_argument("--loop", action="store_true", help="live: play again and again until Ctrl-C")
    p.add_argument("--no-wait", action="store_true", help="live: start playing without waiting for a browser")
    p.add_argument(
        "--exit",
        action="store_true",
        help="live: quit when playback ends (default: keep the last frame on screen until Ctrl-C)",
    )
    p.add_argument("--zmq-url", default=None, help="live: draw into a running meshcat server")
    p.add_argument("--no-progress", action="store_true", help="HTML: no progress bar (shown on a terminal)")


def _kind(path: str) -> tuple[str, dict[str, np.ndarray]]:
    p = Path(path)
    data = read_npz(p)
    if "q" in data and "joint_names" in data:
        return "result", data
    if "keypoints" in data:
        return "recording", data
    raise RecordingError(f"{p} is neither a recording (keypoints …) nor a result (q, joint_names …)")


def _window(ts: np.ndarray, start: float | None, end: float | None) -> slice:
    t = ts - ts[0]
    i0 = 0 if start is None else int(np.searchsorted(t, start, side="left"))
    i1 = len(t) if end is None else int(np.searchsorted(t, end, side="right"))
    if i1 <= i0:
        raise InputError(f"no frames between {start} s and {end} s")
    return slice(i0, i1)


def _sliced(rec, sl: slice):
    from dextwist.recording import Recording

    if sl == slice(0, len(rec)):
        return rec
    return Recording(
        keypoints=rec.keypoints[sl],
        layout=rec.layout,
        timestamps=rec.timestamps[sl],
        hand=rec.hand,
        wrist=None if rec.wrist is None else rec.wrist[sl],
        frame=rec.frame,
        confidence=None if rec.confidence is None else rec.confidence[sl],
        truth={k: np.asarray(v)[sl] for k, v in rec.truth.items()},
        source=rec.source,
    )


def run(args: argparse.Namespace) -> int:
    from dextwist.pipeline.retargeter import Retargeter
    from dextwist.recording import load_recording, recording_from_arrays
    from dextwist.robot.model import RobotHand
    from dextwist.viz import FrameBuilder, HandScene

    kind, data = _kind(args.file)
    rec = None
    rt = None
    if kind == "recording":
        rec = recording_from_arrays(data, source=args.file)
        rt = Retargeter(config_from_args(args))
        robot = rt.desc.source
        label = f"{Path(args.file).name}: {rt.desc.name}, {rt.config.mode}, {rt.config.solver.name}"
    else:
        robot = args.robot or str(np.asarray(data["robot"]).reshape(-1)[0])
        if args.recording:
            rec = load_recording(args.recording)
        label = f"{Path(args.file).name}: {robot}"
        for k in ("mode", "solver"):
            if k in data:
                label += f", {np.asarray(data[k]).reshape(-1)[0]}"
    hand = RobotHand.load(robot)  # the scene's own model (the retargeter keeps its own)
    offset = None if args.human_offset is None else np.array(args.human_offset)
    if args.overlay:
        offset = np.zeros(3)
    scene = HandScene(
        hand,
        rec.layout if rec is not None else None,
        human_offset=offset,
        show_targets=not args.no_targets,
        show_object=args.object != "none",
    )
    builder = FrameBuilder(scene, args.object)

    if rec is not None:
        ts = rec.timestamps
    else:
        ts = np.asarray(data.get("timestamps", np.arange(len(data["q"])) / 30.0))
    sl = _window(np.asarray(ts, float), args.start, args.end)

    def frames():
        if kind == "recording":
            rt.reset()
            builder.reset()
            for t, fr in enumerate(rec):
                r = rt.step(fr)  # every frame is retargeted (the pipeline is stateful)
                if sl.start <= t < sl.stop:
                    yield builder.from_step(fr, r, rt)
        else:
            res = data
            if "timestamps" not in res:
                res = {**data, "timestamps": np.asarray(ts)}
            for t, f in enumerate(builder.from_result(res, rec)):
                if sl.start <= t < sl.stop:
                    yield f

    if args.html:
        from dextwist.evaluation.protocol import progress_bar
        from dextwist.viz import export_html

        t0 = time.perf_counter()
        bar = not args.no_progress and sys.stderr.isatty()
        drawn = list(progress_bar(frames(), sl.stop - sl.start, bar, "frames"))
        out = export_html(args.html, scene, drawn, fps=args.fps, title=label)
        print(
            f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB, {sl.stop - sl.start} frames, "
            f"{time.perf_counter() - t0:.1f} s); open it in a browser, no server needed"
        )
        return 0

    from dextwist.viz import LiveViewer, play_realtime

    viewer = LiveViewer(scene, zmq_url=args.zmq_url)
    try:
        if not args.no_wait:
            print("waiting for a browser to open the page (Ctrl-C to stop) ...", flush=True)
            viewer.wait_for_browser()
            time.sleep(0.5)
        while True:
            n = play_realtime(viewer, frames(), speed=args.speed)
            print(f"played {sl.stop - sl.start} frames ({n} drawn)", flush=True)
            if not args.loop:
                break
        if not args.exit:
            print("done; the last frame stays on screen (Ctrl-C to quit)", flush=True)
            while True:
                time.sleep(3600)
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    finally:
        viewer.close()
    return 0
