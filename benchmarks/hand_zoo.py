"""The hand zoo: Table I on each hand, its mimic relations on every frame, and one simulated recording.

    DEXTWIST_DEX_URDF=/path/to/dex-urdf python benchmarks/hand_zoo.py [-n 4] [--sim] [--hands a b ...]

Per hand: the rows of ``dextwist eval --robot NAME -n N`` (the vector baseline and DexTwist with the
config's solver, gn_qp, on the same N generated twist recordings of the hand's side), the largest
violation of a URDF mimic relation over every frame of both methods (rad), and with ``--sim`` one
recording of that suite in PyBullet (``dextwist sim``: the object's turning against the robot's, and
the grips lost). A hand whose description is not found is listed with the reason.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from dextwist import synth
from dextwist.errors import RobotDescriptionError
from dextwist.evaluation import run_methods, standard_methods
from dextwist.evaluation.metrics import tracking_metrics
from dextwist.pipeline import load_config
from dextwist.pipeline.config import bundled_configs
from dextwist.robot.model import RobotHand

ZOO = (
    "allegro_right",
    "allegro_left",
    "leap_right",
    "shadow_right",
    "shadow_left",
    "ability_right",
    "ability_left",
    "inspire_right",
    "inspire_left",
    "svh_right",
    "svh_left",
)


def mimic_error(hand: RobotHand, results: list[dict]) -> float:
    """Largest |q_m − (a q_p + b)| (rad) over the results' frames; 0 without mimic joints."""
    err = 0.0
    for r in results:
        Q = np.asarray(r["q"])
        for m in hand.mimic:
            err = max(err, float(np.abs(Q[:, m.index] - (m.multiplier * Q[:, m.primary] + m.offset)).max()))
    return err


def sim_row(name: str, rec) -> str:
    """Turning of the simulated object against the robot's commanded turning, over the active frames."""
    from dextwist.pipeline.retargeter import Retargeter
    from dextwist.sim.episode import run_sim

    rt = Retargeter.from_config("default", robot=name)
    res = run_sim(rt, rec, progress=False)
    act = np.asarray(res["active"])[1:] & np.asarray(res["active"])[:-1]
    obj = np.unwrap(np.nan_to_num(np.asarray(res["object_angle"], float)))
    rob = np.asarray(res["theta_robot"], float)
    d_obj = float(np.degrees(np.abs(np.diff(obj))[act].sum()))
    d_rob = float(np.degrees(np.abs(np.diff(rob))[act].sum()))
    return f"object {d_obj:.0f}° of {d_rob:.0f}°"


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("-n", type=int, default=4, help="generated twist recordings per hand")
    p.add_argument("--hands", nargs="*", default=list(ZOO))
    p.add_argument("--sim", action="store_true", help="also simulate the first recording")
    p.add_argument("--workers", type=int, default=1)
    args = p.parse_args(argv)
    print(
        f"| hand | joints (driven) | mimic | Vector RMSE° | DexTwist RMSE° | ρ | at limit % | mimic err rad |"
        f"{' sim |' if args.sim else ''}"
    )
    print(f"|---|---|---|---|---|---|---|---|{'---|' if args.sim else ''}")
    for name in args.hands:
        t0 = time.perf_counter()
        try:
            hand = RobotHand.load(name)
        except RobotDescriptionError as e:
            print(f"| {name} | not found: {str(e).split(';')[0][-90:]} |")
            continue
        cfg = name if name in bundled_configs() else "default"
        methods = standard_methods(cfg, [load_config(cfg).solver.name])
        for m in methods:
            m.changes["robot"] = name
        recs = synth.standard_suite("twist", n=args.n, hands=(hand.desc.hand,))
        res = run_methods(methods, recs, args.workers)
        vec, dt = (tracking_metrics(res[m.label]) for m in methods)
        err = max(mimic_error(hand, res[m.label]) for m in methods)
        row = (
            f"| {name} | {hand.n} ({len(hand.driven_index)}) | {len(hand.mimic)} | {vec.rmse_deg:.1f} | "
            f"{dt.rmse_deg:.1f} | {dt.rho:.3f} | {dt.at_limit_pct:.0f} | {err:.1e} |"
        )
        if args.sim:
            try:
                row += f" {sim_row(name, recs[0])} |"
            except Exception as e:  # the simulation's own error, reported in the table
                row += f" fails: {type(e).__name__}: {str(e)[:60]} |"
        print(row + f"  <!-- {time.perf_counter() - t0:.0f} s -->", flush=True)


if __name__ == "__main__":
    main()
