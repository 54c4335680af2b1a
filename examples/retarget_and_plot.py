"""Retarget a recording from Python and plot the joint angles and the turning.

    python examples/retarget_and_plot.py [RECORDING.npz] [--robot allegro_right] [-o angles.png]

Without a recording, a generated twist session is used (``dextwist synth`` writes the same ones to
files). A first real recording: ``dextwist synth -o recs/`` (generated), the shared MediaPipe file, or
your own Vision Pro stream recorded with ``dextwist teleop --record``.
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt
import numpy as np

import dextwist
from dextwist import synth


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("recording", nargs="?", help="recording .npz (default: a generated twist session)")
    p.add_argument("--robot", default="allegro_right")
    p.add_argument("--frames", type=int, default=None, help="only the first N frames")
    p.add_argument("-o", "--output", default="angles.png")
    args = p.parse_args(argv)

    rec = dextwist.load_recording(args.recording) if args.recording else synth.make_twist_recording(0)
    rt = dextwist.Retargeter.from_config("default", robot=args.robot)
    q, theta, t = [], [], []
    for k, frame in enumerate(rec):
        if args.frames is not None and k >= args.frames:
            break
        out = rt.step(frame)  # out.q: joint command (n,) in rt.joint_names order (rad)
        q.append(out.q)
        theta.append(out.theta_robot)
        t.append(frame.timestamp)
    q = np.degrees(np.array(q))

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i, name in enumerate(rt.joint_names):
        ax1.plot(t, q[:, i], lw=0.8, label=name)
    ax1.set_ylabel("joint angle (deg)")
    ax1.legend(ncol=4, fontsize=6)
    ax2.plot(t, np.degrees(theta), label="robot turning θ_robot")
    if "truth_theta" in rec.truth:
        ax2.plot(
            rec.timestamps[: len(t)], np.degrees(rec.truth["truth_theta"][: len(t)]), "--", label="truth"
        )
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("deg")
    ax2.legend()
    fig.tight_layout()
    fig.savefig(args.output, dpi=100)
    print(f"{len(t)} frames on {rt.desc.name}: wrote {args.output}")


if __name__ == "__main__":
    main()
