"""``dextwist synth -o DIR``: write generated recordings (design §5 contract, with their truth)."""

from __future__ import annotations

import argparse

from dextwist.cli.common import positive_int


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--out-dir", required=True, help="folder to write the .npz recordings into")
    p.add_argument("--kind", choices=["twist", "gesture"], default="twist")
    p.add_argument("-n", "--recordings", type=positive_int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--hands", default="right", help="comma-separated: right,left")
    p.add_argument("--rate", type=float, default=30.0, help="frame rate (Hz)")
    p.add_argument("--noise-mm", type=float, default=0.0, help="tracking noise (mm)")
    p.add_argument("--dropout", type=float, default=0.0, help="share of dropped frames")
    p.add_argument("--glitch-rate", type=float, default=0.0, help="glitches per frame")


def run(args: argparse.Namespace) -> int:
    from dextwist import synth

    kw = {"rate": args.rate, "noise_mm": args.noise_mm}
    if args.kind == "twist":
        kw.update(dropout=args.dropout, glitch_rate=args.glitch_rate)
    paths = synth.write_suite(
        args.out_dir,
        kind=args.kind,
        n=args.recordings,
        seed=args.seed,
        hands=tuple(args.hands.split(",")),
        **kw,
    )
    print(f"wrote {len(paths)} {args.kind} recordings to {args.out_dir}")
    return 0
