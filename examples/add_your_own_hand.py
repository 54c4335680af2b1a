"""Add your own hand: a URDF plus a role file, checked, then retargeted.

    python examples/add_your_own_hand.py [ROLE_FILE] [--frames 90]

The example hand (examples/my_hand/) has three fingers whose distal joints are URDF ``<mimic>``
joints and a camera joint that belongs to no finger (locked by the role file). The steps are those of
docs/add_your_own_hand.md: load and check the role file (``dextwist hand ROLE_FILE`` prints the same),
then retarget; every output q is complete (every joint, in ``joint_names`` order) and satisfies the
mimic relations.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import dextwist
from dextwist import synth
from dextwist.robot.conventions import check_conventions

HERE = Path(__file__).resolve().parent


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("role_file", nargs="?", default=str(HERE / "my_hand" / "hand.toml"))
    p.add_argument("--frames", type=int, default=90)
    args = p.parse_args(argv)

    hand = dextwist.RobotHand.load(args.role_file)  # every name is checked against the URDF here
    print(f"{hand.name}: {hand.n} joints, driven by the solvers: {', '.join(hand.driven_names)}")
    for m in hand.mimic:
        print(f"  {m.name} = {m.multiplier} * {hand.joint_names[m.primary]} + {m.offset}")
    report = check_conventions(hand)  # palm_normal, R_operator_to_palm and hand against the kinematics
    for msg in report.errors + report.warnings:
        print("  " + msg)
    if report.errors:
        raise SystemExit(f"fix the role file first: {report.errors[0]}")

    rt = dextwist.Retargeter.from_config("default", robot=args.role_file)
    rec = synth.make_twist_recording(0, hand=hand.desc.hand)
    Q = np.array([rt.step(f).q for k, f in zip(range(args.frames), rec)])
    worst = max(
        (np.abs(Q[:, m.index] - (m.multiplier * Q[:, m.primary] + m.offset)).max() for m in hand.mimic),
        default=0.0,
    )
    print(f"retargeted {len(Q)} frames; largest mimic-relation error {worst:.1e} rad")


if __name__ == "__main__":
    main()
