"""Result digest: SHA-256 of every result array over a fixed set of recordings and every backend.

    python benchmarks/digest.py                 # print the digests and compare with the baseline
    python benchmarks/digest.py --write         # record them as the baseline
    python benchmarks/digest.py --diff OLD.npz  # max |difference| per case and array against a dump
    python benchmarks/digest.py --dump OUT.npz  # keep the arrays (for --diff after a change)

A refactor that does not change the arithmetic must reproduce the baseline bit for bit. The cases:
generated twist recordings (fixed seeds, several grips, so re-grasps happen) and the real MediaPipe
recording ``/work/shared/data/mediapipe_right_hand_621.npz`` (when present), on the Allegro and the
LEAP Hand, with both grip strategies (``fingers``, ``ratchet``) and the vector-only mode, through
the backends fd, gn_qp and casadi (each case's backend solves both stages). The arrays hashed per
case: ``q``, ``q_vector``, ``arm_cmd``, ``theta_task``, ``theta_target``, ``theta_robot``,
``theta_episode``, ``theta_arm``, ``axis_dev``, ``closure_change``, ``centroid_drift``, ``active``,
``at_limit``, ``held``, ``vector_cost``, ``twist_cost``, ``episode``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

from dextwist.evaluation.runner import run_recording
from dextwist.pipeline.config import SolverConfig, load_config
from dextwist.pipeline.retargeter import Retargeter
from dextwist.recording import load_recording
from dextwist.synth import make_twist_recording

BASELINE = Path(__file__).with_name("digest_baseline.json")
REAL = Path("/work/shared/data/mediapipe_right_hand_621.npz")
KEYS = (
    "q",
    "q_vector",
    "arm_cmd",
    "theta_task",
    "theta_target",
    "theta_robot",
    "theta_episode",
    "theta_arm",
    "axis_dev",
    "closure_change",
    "centroid_drift",
    "active",
    "at_limit",
    "held",
    "vector_cost",
    "twist_cost",
    "episode",
)
BACKENDS = ("fd", "gn_qp", "casadi")
# (config, mode, strategy); each with every backend
SETUPS = (
    ("allegro_right", "dextwist", "fingers"),
    ("allegro_right", "dextwist", "ratchet"),
    ("allegro_right", "vector", "fingers"),
    ("leap_right", "dextwist", "fingers"),
    ("leap_right", "dextwist", "ratchet"),
)
VECTOR_OPTIONS = {"fd": {}, "gn_qp": {"max_iter": 5, "tol": 1e-4}, "casadi": {"max_iter": 5, "tol": 1e-4}}


def recordings() -> dict[str, object]:
    """The fixed recordings: name → Recording."""
    out = {
        "synth_s3_g3": make_twist_recording(3, n_grips=3, noise_mm=1.0),
        "synth_s11_g4_neg": make_twist_recording(11, n_grips=4, direction="negative"),
    }
    if REAL.is_file():
        out["mediapipe_621"] = load_recording(REAL)
    return out


def retargeter(config: str, mode: str, strategy: str, backend: str) -> Retargeter:
    cfg = load_config(config)
    grip = {"strategy": strategy}
    cfg = _replace(
        cfg,
        {
            "mode": mode,
            "solver": SolverConfig(backend),
            "vector": {"solver": SolverConfig(backend, VECTOR_OPTIONS[backend])},
            "twist": {"grip": grip},
        },
    )
    return Retargeter(cfg)


def _replace(obj, changes):
    """Nested dataclass replace (written here so the tool does not depend on the code under test)."""
    import dataclasses

    kw = {}
    for k, v in changes.items():
        cur = getattr(obj, k)
        kw[k] = _replace(cur, v) if isinstance(v, dict) and dataclasses.is_dataclass(cur) else v
    return dataclasses.replace(obj, **kw)


def sha(a: np.ndarray) -> str:
    a = np.ascontiguousarray(a)
    h = hashlib.sha256(str(a.dtype).encode() + str(a.shape).encode())
    h.update(a.tobytes())
    return h.hexdigest()


def run(backends: tuple[str, ...] = BACKENDS) -> tuple[dict[str, dict[str, str]], dict[str, np.ndarray]]:
    recs = recordings()
    digests: dict[str, dict[str, str]] = {}
    arrays: dict[str, np.ndarray] = {}
    for config, mode, strategy in SETUPS:
        for backend in backends:
            rt = retargeter(config, mode, strategy, backend)
            for name, rec in recs.items():
                case = f"{config}/{mode}/{strategy}/{backend}/{name}"
                out = run_recording(rt, rec)
                digests[case] = {k: sha(np.asarray(out[k])) for k in KEYS}
                for k in KEYS:
                    arrays[f"{case}|{k}"] = np.asarray(out[k])
            if backend == "gn_qp" and mode == "dextwist":  # the live path, frame by frame
                rec = recs["synth_s3_g3"]
                case = f"{config}/{mode}/{strategy}/{backend}/synth_s3_g3/live_step"
                rt.reset()
                res = [rt.step(f) for f in rec]
                live = {
                    "q": np.array([r.q for r in res]),
                    "arm_cmd": np.array([r.arm_cmd for r in res]),
                    "theta_robot": np.array([r.theta_robot for r in res]),
                    "axis_dev": np.array([r.axis_dev for r in res]),
                }
                digests[case] = {k: sha(v) for k, v in live.items()}
                for k, v in live.items():
                    arrays[f"{case}|{k}"] = v
    return digests, arrays


def overall(digests: dict[str, dict[str, str]]) -> str:
    h = hashlib.sha256()
    for case in sorted(digests):
        for k in sorted(digests[case]):
            h.update(f"{case}|{k}|{digests[case][k]}\n".encode())
    return h.hexdigest()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--write", action="store_true", help="record the digests as the baseline")
    ap.add_argument("--dump", type=Path, help="save the arrays to this .npz")
    ap.add_argument("--diff", type=Path, help="max |difference| per case and array against a dump")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    digests, arrays = run()
    total = overall(digests)
    for case in sorted(digests):
        case_sha = hashlib.sha256(json.dumps(digests[case], sort_keys=True).encode()).hexdigest()
        print(f"{case_sha[:16]}  {case}")
    print(f"overall {total}  ({len(digests)} cases, {time.perf_counter() - t0:.0f} s)")
    if a.dump:
        np.savez_compressed(a.dump, **arrays)
    if a.diff:
        old = np.load(a.diff)
        worst = 0.0
        for k in sorted(arrays):
            if k not in old:
                print(f"  new   {k}")
                continue
            x, y = np.asarray(arrays[k], float), np.asarray(old[k], float)
            if x.shape != y.shape:
                print(f"  shape {k}: {y.shape} -> {x.shape}")
                continue
            both_nan = np.isnan(x) & np.isnan(y)
            d = np.where(both_nan, 0.0, np.abs(x - y))
            d = np.where(np.isnan(d), np.inf, d)
            m = float(d.max()) if d.size else 0.0
            worst = max(worst, m)
            if m > 0:
                print(f"  {m:.3g}  {k}")
        print(f"max abs difference {worst:.3g}")
    if a.write:
        BASELINE.write_text(json.dumps({"overall": total, "cases": digests}, indent=1, sort_keys=True) + "\n")
        print(f"wrote {BASELINE}")
        return 0
    if BASELINE.is_file():
        base = json.loads(BASELINE.read_text())
        bad = [c for c in sorted(base["cases"]) if digests.get(c) != base["cases"][c]]
        if total == base["overall"]:
            print("digest matches the baseline")
            return 0
        for c in bad:
            keys = [k for k in base["cases"][c] if digests.get(c, {}).get(k) != base["cases"][c][k]]
            print(f"  differs: {c}: {', '.join(keys)}")
        print("DIGEST DIFFERS from the baseline")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
