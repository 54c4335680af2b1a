"""``dextwist hand NAME_OR_ROLE_FILE``: check a robot description and print what the pipeline sees."""

from __future__ import annotations

import argparse

import numpy as np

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


def conventions(hand: RobotHand) -> dict[str, object]:
    """Numerical checks of a role file's conventions (all in the palm frame).

    ``curl_along_normal``: for each finger, the share of its tip motion along ``palm_normal`` when
    its joints after the first flex by 0.3 rad (positive: the fingers curl toward the normal);
    ``thumb_side``: the thumb tip's offset from the index–middle midpoint, in palm coordinates.
    """
    q0 = hand.clip(hand.neutral() + 0.1 * (hand.q_upper - hand.q_lower))
    roles = list(hand.desc.fingers)
    P0 = hand.tips_in_palm(q0, roles)
    curl = {}
    for i, r in enumerate(roles):
        if r == "thumb":
            continue
        q = q0.copy()
        idx = hand.finger_joints([r])[1:]
        q[idx] = np.clip(q[idx] + 0.3, hand.q_lower[idx], hand.q_upper[idx])
        d = hand.tips_in_palm(q, [r])[0] - P0[i]
        curl[r] = float(d @ hand.desc.palm_normal / max(np.linalg.norm(d), 1e-12))
    mid = 0.5 * (P0[roles.index("index")] + P0[roles.index("middle")])
    return {
        "tips_at_q0": dict(zip(roles, P0.round(4).tolist())),
        "curl_along_normal": curl,
        "thumb_side": (P0[roles.index("thumb")] - mid).round(4).tolist(),
    }


def run(args: argparse.Namespace) -> int:
    hand = RobotHand.load(args.robot)
    d = hand.desc
    print(f"{d.name}: {d.urdf}")
    print(f"  {hand.n} joints: {', '.join(hand.joint_names)}")
    print(f"  palm frame {d.palm_frame!r}, palm normal {d.palm_normal.tolist()}, mount {d.mount_frame!r}")
    print(f"  vector: {d.vector_origin!r} -> {list(d.vector_fingers)}, scaling {d.vector_scaling}")
    for r, f in d.fingers.items():
        print(f"  {r:7s} tip {f.tip!r}, joints {list(f.joints)}")
    c = conventions(hand)
    print(f"  tips at neutral + 10% of each range (palm frame, m): {c['tips_at_q0']}")
    print(
        f"  fingers curl along the palm normal (1 = exactly): "
        f"{ {k: round(v, 2) for k, v in c['curl_along_normal'].items()} }"
    )
    print(f"  thumb relative to the index–middle midpoint (m): {c['thumb_side']}")
    bad = [k for k, v in c["curl_along_normal"].items() if v < 0.3]
    if bad:
        print(f"  warning: {bad} do not curl toward palm_normal: check palm_normal and the joint order")
    if args.eval:
        from dextwist import synth
        from dextwist.evaluation import Method, evaluate
        from dextwist.evaluation.metrics import format_table

        recs = synth.standard_suite("twist", n=args.eval, hands=(d.hand,))
        methods = [
            Method("Vector retargeting", "default", {"robot": args.robot, "mode": "vector"}),
            Method("DexTwist", "default", {"robot": args.robot}),
        ]
        rows = evaluate(methods, recs)
        print(format_table([(lbl, m) for lbl, m, _ in rows], f"{d.name}: {len(recs)} generated twists"))
    return 0
