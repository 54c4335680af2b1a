"""Benchmarks (issue: backends and the peer): per-frame time of the full pipeline per backend, the
objective values reached and Table I on generated recordings; and the vector stage alone on a real
recording, side by side with dex-retargeting on the same frames in the same process.

Times are wall times of ``Retargeter.step`` (all stages). Compare ratios from one run: the machine is
shared and its absolute speed varies.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dextwist.evaluation import apply_changes
from dextwist.evaluation.metrics import TrackingMetrics, tracking_metrics
from dextwist.evaluation.runner import run_recording
from dextwist.objectives.vector import VectorObjective
from dextwist.pipeline.config import RetargeterConfig, SolverConfig, load_config
from dextwist.pipeline.retargeter import Retargeter
from dextwist.recording import Recording


@dataclass(frozen=True)
class Backend:
    """A benchmark row: a label and the solvers of both stages."""

    label: str
    vector: SolverConfig
    twist: SolverConfig
    refine: str = "warm"

    def config(self, base: RetargeterConfig) -> RetargeterConfig:
        return apply_changes(
            base, {"solver": self.twist, "vector": {"solver": self.vector}, "twist": {"refine": self.refine}}
        )


def default_backends(names: Sequence[str], qp_solvers: Sequence[str] = ()) -> list[Backend]:
    """Each backend on both stages; ``fd`` also in the paper's mode (restart, refinement only, with
    the default vector stage); ``gn_qp`` once per extra QP solver."""
    out = []
    base_vec = RetargeterConfig().vector.solver
    for n in names:
        if n == "fd":
            out.append(Backend("fd (paper: restart)", base_vec, SolverConfig("fd"), "restart"))
            out.append(Backend("fd (warm)", base_vec, SolverConfig("fd"), "warm"))
            continue
        out.append(Backend(n, SolverConfig(n, dict(base_vec.options)), SolverConfig(n)))
    for qp in qp_solvers:
        out.append(
            Backend(
                f"gn_qp/{qp}",
                SolverConfig("gn_qp", {**base_vec.options, "qp_solver": qp}),
                SolverConfig("gn_qp", {"qp_solver": qp}),
            )
        )
    return out


@dataclass(frozen=True)
class PipelineRow:
    label: str
    ms_median: float
    ms_p95: float
    ms_active_median: float
    vector_cost: float
    twist_cost: float
    metrics: TrackingMetrics


def bench_pipeline(
    backends: Sequence[Backend], recordings: Sequence[Recording], config: str = "default", repeats: int = 1
) -> list[PipelineRow]:
    """Full pipeline per backend, interleaved recording by recording so load affects all alike."""
    base = load_config(config)
    rts = {b.label: Retargeter(b.config(base)) for b in backends}
    runs: dict[str, list[dict[str, np.ndarray]]] = {b.label: [] for b in backends}
    for rt in rts.values():  # warm-up: compile/caches outside the measurement
        run_recording(rt, recordings[0])
    for rec in recordings:
        for _ in range(repeats):
            for b in backends:
                runs[b.label].append(run_recording(rts[b.label], rec))
    rows = []
    for b in backends:
        rs = runs[b.label]
        t = np.concatenate([r["solve_time"] for r in rs]) * 1e3
        ta = np.concatenate([r["solve_time"][r["active"]] for r in rs]) * 1e3
        vc = np.concatenate([r["vector_cost"] for r in rs])
        tc = np.concatenate([r["twist_cost"][r["active"]] for r in rs])
        rows.append(
            PipelineRow(
                b.label,
                float(np.median(t)),
                float(np.percentile(t, 95)),
                float(np.median(ta)) if len(ta) else float("nan"),
                float(np.nanmean(vc)),
                float(np.nanmean(tc)) if len(tc) else float("nan"),
                tracking_metrics(rs),
            )
        )
    return rows


@dataclass(frozen=True)
class VectorRow:
    label: str
    ms_median: float
    ms_p95: float
    loss: float


def bench_vector(
    backends: Sequence[Backend],
    rec: Recording,
    config: str = "default",
    peer: bool = True,
    full: bool = True,
) -> tuple[list[VectorRow], dict[str, float]]:
    """The vector stage alone (mode ``vector``) on every frame of ``rec``, and the peer on the same
    target vectors, frame by frame in the same loop; with ``full``, also each backend's full pipeline
    (the config's own mode: pinch, gate, grip strategy, safety; rows labelled "... full pipeline") on
    the same frames. Loss: dex-retargeting's vector loss (mean smooth-L1 over the vectors) of each
    method's q (the vector stage's, for the full pipeline) on the same targets."""
    cfg = load_config(config)
    base = apply_changes(cfg, {"mode": "vector", "vector": {"pinch": {"enabled": False}}})
    rts = {b.label: Retargeter(apply_changes(b.config(base), {"mode": "vector"})) for b in backends}
    if full:
        rts.update({f"{b.label} full pipeline": Retargeter(b.config(cfg)) for b in backends})
    any_rt = next(iter(rts.values()))
    loss_obj = VectorObjective(any_rt.hand, any_rt.desc.vector_fingers, any_rt.config.vector.huber_delta)
    peer_rt = None
    if peer:
        from dextwist.evaluation.peer import PeerVectorRetargeter, peer_available

        if peer_available():
            peer_rt = PeerVectorRetargeter(any_rt)
    times: dict[str, list[float]] = {k: [] for k in rts}
    losses: dict[str, list[float]] = {k: [] for k in rts}
    peer_t, peer_l = [], []
    # the human stage (palm frames, target vectors) is made once for the recording, outside the clock
    # (the peer, too, is handed ready target vectors): what is timed is each method's vector stage
    inputs = {k: rt.prepare(rec) for k, rt in rts.items()}
    for rt in rts.values():
        rt.reset()
    ts = rec.timestamps.tolist()
    common = inputs[next(iter(rts))]  # every method sees the same frames and targets
    for t in range(len(rec)):
        usable, target = bool(common.usable[t]), common.v_target[t]
        for k, rt in rts.items():
            t0 = time.perf_counter()
            out = rt.step_prepared(inputs[k], t, ts[t])
            times[k].append(time.perf_counter() - t0)
            if usable:
                loss_obj.target = target
                losses[k].append(loss_obj.vector_loss(out.q_vector))
        if peer_rt is not None and usable:
            q, dt = peer_rt.retarget(target)
            peer_t.append(dt)
            loss_obj.target = target
            peer_l.append(loss_obj.vector_loss(q))
    rows = [
        VectorRow(
            k,
            float(np.median(times[k]) * 1e3),
            float(np.percentile(times[k], 95) * 1e3),
            float(np.mean(losses[k])),
        )
        for k in rts
    ]
    peer_row = {}
    if peer_t:
        peer_row = {
            "ms_median": float(np.median(peer_t) * 1e3),
            "ms_p95": float(np.percentile(peer_t, 95) * 1e3),
            "loss": float(np.mean(peer_l)),
        }
    return rows, peer_row
