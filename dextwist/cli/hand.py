"""``dextwist hand NAME_OR_ROLE_FILE``: check a robot description and print what the pipeline sees."""

from __future__ import annotations

import argparse
import sys

from dextwist.robot.conventions import check_conventions
from dextwist.robot.model import RobotHand


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", help="bundled robot name or path of a role file (hand.toml)")
    p.add_argument(
        "--eval",
        type=int,
        default=0,
        metavar="N",
        help="also run the Table I evaluation on N generated twist recordings",
    )


def run(args: argparse.Namespace) -> int:
    hand = RobotHand.load(args.robot, check=False)  # the report below names every problem
    d = hand.desc
    print(f"{d.name}: {d.urdf}")
    print(f"  {hand.n} joints: {', '.join(hand.joint_names)}")
    print(f"  palm frame {d.palm_frame!r}, palm normal {d.palm_normal.tolist()}, mount {d.mount_frame!r}")
    print(f"  vector: {d.vector_origin!r} -> {list(d.vector_fingers)}, scaling {d.vector_scaling}")
    for r, f in d.fingers.items():
        print(f"  {r:7s} tip {f.tip!r}, joints {list(f.joints)}")
    if hand.mimic:
        rel = ", ".join(
            f"{m.name} = {m.multiplier:g}·{hand.joint_names[m.primary]} {m.offset:+g}" for m in hand.mimic
        )
        print(f"  mimic joints (follow their primaries): {rel}")
    if hand.locked:
        print(
            f"  locked / not driven: { {hand.joint_names[i]: round(v, 4) for i, v in hand.locked.items()} }"
        )
    print(f"  driven by the solvers ({len(hand.driven_index)}): {', '.join(hand.driven_names)}")
    c = check_conventions(hand)
    print(
        f"  fingers curl toward (palm frame): {c.curl_direction.round(3).tolist()}, share along "
        f"palm_normal { {k: round(v, 2) for k, v in c.curl.items()} }"
    )
    print(
        f"  fingers point along {c.finger_direction.round(3).tolist()}, "
        f"thumb side {c.thumb_direction.round(3).tolist()}"
    )
    for w in c.warnings:
        print(f"  WARNING: {w}")
    for e in c.errors:
        print(f"  ERROR: {e}")
    if c.errors:
        print(f"{d.name}: {len(c.errors)} convention error(s); the role file {d.source} needs the fix above")
        return 2
    w = f", {len(c.warnings)} warning(s) above" if c.warnings else ""
    print(f"{d.name}: OK: the role file loads and its conventions match the kinematics{w}")
    if args.eval:
        from dextwist import synth
        from dextwist.evaluation import evaluate, standard_methods
        from dextwist.evaluation.metrics import format_table
        from dextwist.pipeline import load_config
        from dextwist.pipeline.config import bundled_configs

        recs = synth.standard_suite("twist", n=args.eval, hands=(d.hand,))
        # the same rows, names and config as `dextwist eval --robot NAME` (one name per method)
        cfg = args.robot if args.robot in bundled_configs() else "default"
        methods = standard_methods(cfg, [load_config(cfg).solver.name])
        for m in methods:
            m.changes["robot"] = args.robot
        rows = evaluate(methods, recs, progress=sys.stderr.isatty())
        print(format_table([(lbl, m) for lbl, m, _ in rows], f"{d.name}: {len(recs)} generated twists"))
    return 0
