"""Run a recording through a Retargeter and collect the result arrays of the file contract (§5)."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from dextwist.pipeline.retargeter import Retargeter, RetargetResult
from dextwist.recording import Recording, save_npz_atomic


def run_recording(
    rt: Retargeter,
    rec: Recording,
    *,
    reset: bool = True,
    on_frame: Callable[[int, RetargetResult], None] | None = None,
) -> dict[str, np.ndarray]:
    """Retarget every frame of ``rec``; returns the result arrays (contract of §5 plus diagnostics).

    Extra arrays beyond the contract: ``theta_arm`` (the arm-assisted part of ``theta_robot``),
    ``theta_target``, ``closure_change``, ``centroid_drift`` (m, NaN
    when inactive), ``at_limit``, ``held``, ``vector_cost``, ``twist_cost``, ``episode``, ``q_vector``,
    ``timestamps`` and the recording's truth arrays.
    """
    if reset:
        rt.reset()
    T, n = len(rec), rt.hand.n
    out: dict[str, np.ndarray] = {
        "q": np.empty((T, n)),
        "q_vector": np.empty((T, n)),
        "active": np.zeros(T, bool),
        "theta_task": np.empty(T),
        "theta_target": np.empty(T),
        "theta_robot": np.empty(T),
        "theta_episode": np.empty(T),
        "theta_arm": np.empty(T),
        "axis_dev": np.empty(T),
        "closure_change": np.empty(T),
        "centroid_drift": np.empty(T),
        "at_limit": np.zeros(T, bool),
        "held": np.zeros(T, bool),
        "solve_time": np.empty(T),
        "vector_cost": np.empty(T),
        "twist_cost": np.empty(T),
        "episode": np.zeros(T, int),
        "arm_cmd": np.empty((T, 4, 4)),
    }
    inputs = rt.prepare(rec)  # the stateless human stage of every frame, vectorised
    timestamps = rec.timestamps.tolist()
    for t in range(T):
        r = rt.step_prepared(inputs, t, timestamps[t])
        out["q"][t] = r.q
        out["q_vector"][t] = r.q_vector
        out["active"][t] = r.intent.active
        out["theta_task"][t] = r.intent.theta_task
        out["theta_target"][t] = r.intent.theta_target
        out["theta_robot"][t] = r.theta_robot
        out["theta_episode"][t] = r.theta_episode
        out["theta_arm"][t] = r.theta_arm
        out["axis_dev"][t] = r.axis_dev
        out["closure_change"][t] = r.closure_change
        out["centroid_drift"][t] = r.centroid_drift
        out["at_limit"][t] = r.at_limit
        out["held"][t] = r.held
        out["solve_time"][t] = r.solve_time
        out["vector_cost"][t] = r.vector_cost
        out["twist_cost"][t] = r.twist_cost
        out["episode"][t] = r.intent.episode
        out["arm_cmd"][t] = r.arm_cmd
        if on_frame is not None:
            on_frame(t, r)
    out["joint_names"] = np.array(rt.joint_names)
    out["timestamps"] = rec.timestamps.copy()
    out["robot"] = np.array(rt.desc.name)
    out["solver"] = np.array(rt.config.solver.name)
    out["vector_solver"] = np.array(rt.config.vector.solver.name)
    out["mode"] = np.array(rt.config.mode)
    out["refine"] = np.array(rt.config.twist.refine)
    for k, v in rec.truth.items():
        out[k] = np.asarray(v)
    return out


def save_result(path: str | os.PathLike, result: dict[str, np.ndarray], *, compress: bool = True) -> Path:
    """Write a result ``.npz`` atomically (deflated unless ``compress=False``)."""
    return save_npz_atomic(path, result, compress=compress)
