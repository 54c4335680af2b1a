"""``dextwist synth -o DIR``: write generated recordings (design §5 contract, with their truth): the
standard suite (``--kind``), or a scenario family's recordings (``--family NAME``, its report seeds
unless ``--seeds tuning``)."""

from __future__ import annotations

import argparse

from dextwist.cli.common import positive_int
from dextwist.synth.families import family_names


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--out-dir", required=True, help="folder to write the .npz recordings into")
    p.add_argument("--kind", choices=["twist", "gesture"], default="twist")
    p.add_argument(
        "--family",
        default=None,
        help="write -n recordings of this scenario family of dextwist.synth.families instead (their own "
        "hands, rates and noise; the options below are ignored): " + ", ".join(family_names()),
    )
    p.add_argument(
        "--seeds", choices=["report", "tuning"], default="report", help="--family: which seeds (from --seed)"
    )
    p.add_argument("-n", "--recordings", type=positive_int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--hands", default="right", help="comma-separated: right,left")
    p.add_argument("--rate", type=float, default=30.0, help="frame rate (Hz)")
    p.add_argument("--noise-mm", type=float, default=0.0, help="tracking noise (mm)")
    p.add_argument("--dropout", type=float, default=0.0, help="share of dropped frames")
    p.add_argument("--glitch-rate", type=float, default=0.0, help="glitches per frame")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dextwist import synth
    from dextwist.errors import InputError

    if Path(args.out_dir).suffix == ".npz" and not Path(args.out_dir).is_dir():
        raise InputError(f"-o {args.out_dir}: synth writes a folder of .npz recordings; name a folder")
    if args.family:
        return _write_family(args)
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


def _write_family(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dextwist.recording import save_recording
    from dextwist.synth.families import get_family, report_seeds, tuning_seeds

    family = get_family(args.family)  # an unknown name: an InputError listing the families
    pick = report_seeds if args.seeds == "report" else tuning_seeds
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for seed in pick(args.recordings, args.seed):
        rec = family.make(seed)
        save_recording(out / f"{family.name}_{seed}_{rec.hand}.npz", rec)
    print(f"wrote {args.recordings} {family.name} recordings ({args.seeds} seeds) to {args.out_dir}")
    return 0
