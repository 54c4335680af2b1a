"""A live teleoperation loop over the loopback server (no headset needed).

    python examples/live_teleop_loopback.py [--robot allegro_right] [--seconds 3]

:class:`~dextwist.sources.loopback.LoopbackServer` serves a recording over the same gRPC protocol as
the Vision Pro's Tracking Streamer app; :class:`~dextwist.sources.avp.AVPSource` is the client you would
point at the headset's IP. The loop reads the newest frame, retargets it and sends the joint command
(here: prints a few). With a headset, replace the server by ``AVPSource("<headset ip>")``, or run
``dextwist teleop --host <headset ip>``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import dextwist
from dextwist import synth
from dextwist.sources.avp import AVPSource
from dextwist.sources.loopback import LoopbackServer


def send_to_robot(joint_names: tuple[str, ...], q: np.ndarray) -> None:
    """Where a real robot interface would take the command (rad, in joint_names order)."""


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="allegro_right")
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--rate", type=float, default=60.0, help="messages per second the server sends")
    args = p.parse_args(argv)

    rt = dextwist.Retargeter.from_config("default", robot=args.robot)
    rt.warm_up()  # build the solvers' functions now, not on the first live frames
    server = LoopbackServer(synth.make_twist_recording(0, hand=rt.desc.hand), rate=args.rate, loop=True)
    server.start()
    source = AVPSource("127.0.0.1", server.port, hand=rt.desc.hand).start()
    steps, held, t_end = 0, 0, time.monotonic() + args.seconds
    try:
        while time.monotonic() < t_end:
            frame = source.latest(timeout=0.5)  # the newest frame; stale ones are dropped
            if frame is None:
                continue  # stream lost: the robot keeps the last command
            out = rt.step(frame)
            send_to_robot(rt.joint_names, out.q)
            steps += 1
            held += out.held
            if steps % 60 == 1:
                print(
                    f"frame {steps:4d}  active={out.intent.active!s:5}  θ_robot="
                    f"{np.degrees(out.theta_robot):7.1f}°  q[:4]={np.round(out.q[:4], 3)}"
                )
    finally:
        source.stop()
        server.stop()
    print(f"{steps} frames retargeted live in {args.seconds:.1f} s ({held} held)")


if __name__ == "__main__":
    main()
