"""``dextwist teleop --avp IP``: live teleoperation from the Vision Pro (Tracking Streamer app).

Source (gRPC, avp-stream's protocol) → Retargeter → simulation (``--sim``, PyBullet) and/or viewer
(``--view``, Meshcat), in real time; prints the achieved rate and the latency from message receipt to
joint command (median and p95). ``--record out.npz`` writes every received frame as a recording.
``--loopback REC.npz`` serves a recording over the same protocol on ``--avp``'s address (default
127.0.0.1, an ephemeral port) at ``--rate`` Hz and runs the loop against it: the end-to-end benchmark.
Details: docs/teleop.md.
"""

from __future__ import annotations

import argparse
import json
import sys

from dextwist.cli.common import add_pipeline_arguments, config_from_args
from dextwist.errors import InputError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--avp",
        metavar="IP",
        default=None,
        help="the Vision Pro's IP address (with --loopback: the address to serve on)",
    )
    p.add_argument(
        "--port",
        type=int,
        default=None,
        help="the app's port (default 12345; with --loopback an ephemeral port)",
    )
    p.add_argument("--hand", choices=["right", "left"], default="right")
    add_pipeline_arguments(p)
    p.add_argument("--sim", action="store_true", help="drive the PyBullet simulation (dextwist.sim)")
    p.add_argument("--view", action="store_true", help="show the Meshcat viewer (its URL is printed)")
    p.add_argument("--view-rate", type=float, default=20.0, help="viewer updates per second (default 20)")
    p.add_argument(
        "--record", metavar="OUT.npz", default=None, help="write the received frames as a recording"
    )
    p.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    p.add_argument(
        "--loopback",
        metavar="REC.npz",
        default=None,
        help="serve this recording over the protocol locally and teleoperate from it",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=None,
        help="with --loopback: messages per second (default: the recording's rate)",
    )
    p.add_argument(
        "--every",
        action="store_true",
        help="process every frame in order (default: the newest, dropping stale frames)",
    )
    p.add_argument(
        "--lost-after",
        type=float,
        default=0.5,
        help="seconds without a message before the stream counts as lost (default 0.5)",
    )
    p.add_argument("--json", default=None, metavar="OUT.json", help="also write the timing report as JSON")
    p.add_argument("--quiet", action="store_true", help="no per-second status lines (events are still shown)")


def run(args: argparse.Namespace) -> int:
    from dextwist.pipeline.retargeter import Retargeter
    from dextwist.sources.avp import DEFAULT_PORT, AVPSource
    from dextwist.sources.teleop import FrameRecorder, LiveSim, run_teleop

    if not args.avp and not args.loopback:
        raise InputError("give the Vision Pro's address with --avp IP (or a recording with --loopback)")
    rt = Retargeter(config_from_args(args))
    rt.warm_up()  # compiled solvers built and loaded before the first frame, not during the stream
    server = None
    host = args.avp or "127.0.0.1"
    port = args.port
    if args.loopback:
        from dextwist.recording import load_recording
        from dextwist.sources.loopback import LoopbackServer

        rec = load_recording(args.loopback)
        server = LoopbackServer(rec, rate=args.rate, host=host, port=port or 0).start()
        port = server.port
        print(
            f"loopback: serving {len(rec)} frames of {args.loopback} at {server.rate:.0f} Hz on "
            f"{server.address}",
            flush=True,
        )
    elif port is None:
        port = DEFAULT_PORT

    sim = viewer = bg = builder = None
    if args.sim:
        try:
            sim = LiveSim(rt)
        except ImportError as e:
            print(f"--sim skipped: the simulation is not available ({e})", file=sys.stderr)
    if args.view:
        from dextwist.robot.model import RobotHand
        from dextwist.viz import BackgroundViewer, FrameBuilder, HandScene, LiveViewer

        scene = HandScene(RobotHand.load(rt.desc.source), "avp25")  # the stream's layout
        viewer = LiveViewer(scene)
        bg = BackgroundViewer(viewer, rate=args.view_rate)
        builder = FrameBuilder(scene, "auto" if sim is not None else "virtual")

    source = AVPSource(host, port, hand=args.hand, lost_after=args.lost_after)
    recorder = FrameRecorder() if args.record else None
    if recorder is not None:
        source.on_frame = recorder
    print(
        f"teleop: {rt.desc.name}, {rt.config.mode}, solver {rt.config.solver.name}; "
        f"source {source.target} ({args.hand} hand); Ctrl-C to stop",
        flush=True,
    )

    def done() -> bool:
        # loopback: stop once the recording has been served and every frame handled
        return (
            server is not None
            and server.done.is_set()
            and source.pending() == 0
            and source.seconds_since_message > 0.3
        )

    source.start()
    try:
        rep = run_teleop(
            source,
            rt,
            duration=args.duration,
            sim=sim,
            viewer=bg,
            builder=builder,
            every=args.every,
            should_stop=done,
            log=print,
            status_every=0.0 if args.quiet else 1.0,
        )
    finally:
        source.stop()
        if server is not None:
            server.stop()
        if bg is not None:
            bg.close()
        if viewer is not None:
            viewer.close()
        if sim is not None:
            sim.close()
    print(rep.summary())
    if rep.frames == 0:
        print(
            f"no frames were received from {source.target}"
            + (f": {source.stats.last_error}" if source.stats.last_error else ""),
            file=sys.stderr,
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rep.as_dict(), f, indent=2)
    if recorder is not None:
        from dextwist.errors import RecordingError
        from dextwist.recording import save_recording

        try:  # none received, or none tracked: the session's report stands, without a recording
            out = save_recording(args.record, recorder.recording())
            print(f"recorded {len(recorder.frames)} frames -> {out}")
        except RecordingError as e:
            print(f"no recording written: {e}", file=sys.stderr)
    return 0 if rep.frames > 0 else 1
