"""``dextwist bench``: speed and accuracy of every solver backend, and the peer (dex-retargeting)."""

from __future__ import annotations

import argparse

from dextwist.cli.common import positive_int
from dextwist.evaluation.bench import bench_pipeline, bench_vector, default_backends
from dextwist.recording import load_recording
from dextwist.solvers import available


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--solvers", default=None, help="comma-separated backends (default: all registered)")
    p.add_argument(
        "--qp-solvers",
        default="",
        help="extra gn_qp rows with these QP solvers, e.g. osqp,proxqp,quadprog,clarabel",
    )
    p.add_argument("-n", "--recordings", type=positive_int, default=4, help="generated twist recordings")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--config", default="default")
    p.add_argument(
        "--real",
        default=None,
        help="a real recording for the vector stage alone, e.g. ../shared/data/mediapipe_right_hand_621.npz",
    )
    p.add_argument("--no-peer", action="store_true", help="skip dex-retargeting even if installed")


def run(args: argparse.Namespace) -> int:
    from dextwist import synth

    names = args.solvers.split(",") if args.solvers else available()
    qps = [q for q in args.qp_solvers.split(",") if q]
    backends = default_backends(names, qps)
    recs = synth.standard_suite("twist", n=args.recordings, seed=args.seed)
    rows = bench_pipeline(backends, recs, args.config)
    nfr = sum(len(r) for r in recs)
    print(
        f"Full pipeline (vector stage + twist refinement), {len(recs)} generated twist recordings, "
        f"{nfr} frames each backend; times per frame of Retargeter.step"
    )
    head = (
        f"{'backend':<22} {'ms med':>8} {'ms p95':>8} {'ms act':>8} {'vec cost':>10} {'twist cost':>11} "
        f"{'RMSE°':>7} {'AxisDev°':>9} {'closure mm':>11} {'drift mm':>9}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        m = r.metrics
        print(
            f"{r.label:<22} {r.ms_median:8.3f} {r.ms_p95:8.3f} {r.ms_active_median:8.3f} "
            f"{r.vector_cost:10.5f} "
            f"{r.twist_cost:11.6f} {m.rmse_deg:7.2f} {m.axis_dev_deg:9.2f} {m.closure_mm:11.2f} "
            f"{m.drift_mm:9.2f}"
        )
    if args.real:
        rec = load_recording(args.real)
        vrows, peer = bench_vector(
            [b for b in backends if b.refine == "warm" and "fd" not in b.label] or backends,
            rec,
            args.config,
            peer=not args.no_peer,
        )
        print(
            f"\nOn {args.real} ({len(rec)} frames), same frames and target vectors: each backend's vector "
            "stage alone (mode vector) and its full pipeline (the config's mode), and the peer's vector stage"
        )
        head = (
            f"{'method':<28} {'ms med':>8} {'ms p95':>8} {'vector loss':>12} {'peer/ours time':>15} "
            f"{'loss - peer':>12}"
        )
        print(head)
        print("-" * len(head))
        for r in vrows:
            ratio = peer["ms_median"] / r.ms_median if peer else float("nan")
            dl = r.loss - peer["loss"] if peer else float("nan")
            print(f"{r.label:<28} {r.ms_median:8.3f} {r.ms_p95:8.3f} {r.loss:12.6f} {ratio:15.1f} {dl:12.6f}")
        if peer:
            print(
                f"{'dex-retargeting 0.5':<28} {peer['ms_median']:8.3f} {peer['ms_p95']:8.3f} "
                f"{peer['loss']:12.6f}"
            )
        else:
            print("(dex-retargeting not installed: pip install 'dextwist[peer]' for the side-by-side row)")
    return 0
