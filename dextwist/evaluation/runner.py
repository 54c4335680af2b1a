"""Run a recording through a Retargeter and collect the result arrays of the file contract (§5)."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from dextwist.pipeline.retargeter import Retargeter, RetargetResult
from dextwist.recording import Recording, save_npz_atomic

# the per-frame result arrays: name, dtype, shape after the frame axis ("n": the joints)
_COLUMNS: tuple[tuple[str, type, tuple], ...] = (
    ("q", float, ("n",)),
    ("q_vector", float, ("n",)),
    ("active", bool, ()),
    ("theta_task", float, ()),
    ("theta_target", float, ()),
    ("theta_robot", float, ()),
    ("theta_episode", float, ()),
    ("theta_arm", float, ()),
    ("axis_dev", float, ()),
    ("closure_change", float, ()),
    ("centroid_drift", float, ()),
    ("at_limit", bool, ()),
    ("held", bool, ()),
    ("solve_time", float, ()),
    ("vector_cost", float, ()),
    ("twist_cost", float, ()),
    ("episode", int, ()),
    ("restarted", bool, ()),
    ("arm_cmd", float, (4, 4)),
)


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
    when inactive), ``at_limit``, ``held``, ``vector_cost``, ``twist_cost``, ``episode``, ``restarted``
    (the frame ended an episode that was a hover, ``IntentState.restarted``), ``q_vector``,
    ``timestamps``, ``v_limit`` (n,) the joints' velocity limits (rad/s) and the recording's truth
    arrays.
    """
    if reset:
        rt.reset()
    rec = rt.matched(rec)  # mirrored (with its truth) when the config says so, else checked
    T, n = len(rec), rt.hand.n
    inputs = rt.prepare(rec)  # the stateless human stage of every frame, vectorised
    timestamps = rec.timestamps.tolist()
    # per frame one row of the values kept (not the results themselves, whose intent states carry
    # arrays that are not kept); made into arrays once at the end
    rows: list[tuple] = []
    for t in range(T):
        r = rt.step_prepared(inputs, t, timestamps[t])
        i = r.intent
        rows.append(
            (
                r.q,
                r.q_vector,
                i.active,
                i.theta_task,
                i.theta_target,
                r.theta_robot,
                r.theta_episode,
                r.theta_arm,
                r.axis_dev,
                r.closure_change,
                r.centroid_drift,
                r.at_limit,
                r.held,
                r.solve_time,
                r.vector_cost,
                r.twist_cost,
                i.episode,
                i.restarted,
                r.arm_cmd,
            )
        )
        if on_frame is not None:
            on_frame(t, r)
    columns = list(zip(*rows)) if rows else [()] * len(_COLUMNS)
    out: dict[str, np.ndarray] = {}
    for (name, dtype, shape), col in zip(_COLUMNS, columns):
        out[name] = np.array(col, dtype=dtype).reshape(T, *[n if d == "n" else d for d in shape])
    out["joint_names"] = np.array(rt.joint_names)
    out["timestamps"] = rec.timestamps.copy()
    out["v_limit"] = np.asarray(rt.hand.v_max, float).copy()
    out["robot"] = np.array(rt.desc.name)
    out["robot_source"] = np.array(str(rt.desc.source))  # the role file (a robot need not be bundled)
    out["solver"] = np.array(rt.config.solver.name)
    out["vector_solver"] = np.array(rt.config.vector.solver.name)
    out["mode"] = np.array(rt.config.mode)
    out["refine"] = np.array(rt.config.twist.refine)
    out["strategy"] = np.array(rt.config.twist.grip.strategy if rt.config.mode == "dextwist" else "vector")
    for k, v in rec.truth.items():
        out[k] = np.asarray(v)
    return out


def save_result(path: str | os.PathLike, result: dict[str, np.ndarray], *, compress: bool = True) -> Path:
    """Write a result ``.npz`` atomically (deflated unless ``compress=False``)."""
    return save_npz_atomic(path, result, compress=compress)
