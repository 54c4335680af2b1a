"""Evaluation metrics (design §6): turning tracking, axis stability, grip holding, limits.

Angles in radians in, degrees out (the table's unit); distances in metres in, millimetres out.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np


def pearson(x: np.ndarray, y: np.ndarray) -> float:
    """Pearson correlation; NaN when either signal is constant or empty."""
    if len(x) < 2 or np.std(x) < 1e-12 or np.std(y) < 1e-12:
        return float("nan")
    return float(np.corrcoef(x, y)[0, 1])


@dataclass(frozen=True)
class TrackingMetrics:
    """Table I figures of one or several runs (while the gate is active)."""

    rmse_deg: float
    mae_deg: float
    rho: float
    axis_dev_deg: float
    grip_rmse_deg: float
    arm_share_pct: float
    closure_mm: float
    drift_mm: float
    at_limit_pct: float
    intent_rmse_deg: float
    active_frames: int
    episodes: int
    solve_ms_median: float
    solve_ms_p95: float
    truth_rmse_deg: float = float("nan")
    true_grips: int = 0
    merged_grips: int = 0
    missed_grips: int = 0
    vel_over_pct: float = float("nan")
    held_pct: float = float("nan")
    carried_deg: float = float("nan")
    carried_robot_deg: float = float("nan")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def concat(xs: list[np.ndarray]) -> np.ndarray:
    """Concatenation of per-run arrays; empty when there are none."""
    return np.concatenate(xs) if xs else np.zeros(0)


def nanmean(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(x.mean()) if len(x) else float("nan")


def tracking_metrics(results: list[dict[str, np.ndarray]]) -> TrackingMetrics:
    """Pool the active frames of several result dicts (as from
    :func:`dextwist.evaluation.runner.run_recording`).

    ``rmse/mae/rho``: θ_robot against θ_task (carried across re-grasps); ``grip_rmse``: the robot's
    turning in each episode (fingers and arm) against that episode's θ_target; ``arm_share_pct``:
    the arm's part of the robot's turning (100·Σ|θ_arm| / Σ|θ_robot| at the end of each episode);
    ``closure_mm``: mean over active frames of the largest
    change of a pairwise tip distance; ``drift_mm``: mean centroid drift; ``intent_rmse``: θ_task
    against the recording's true object angle (``truth_theta``), offset-free at each activation.
    Against the generator's truth (:func:`truth_error`, :func:`grip_counts`): ``truth_rmse``
    θ_robot vs the true twist over each true grip; ``true/merged/missed_grips``. Limits:
    ``vel_over_pct`` the share of frames whose command moves a joint faster than its limit
    (:func:`velocity_over`); ``held_pct`` the share of frames held. ``carried``/``carried_robot``: the
    twist error of θ_task / θ_robot carried to the end of each recording (:func:`carried_error`), RMS
    over the recordings.
    """
    e, g, ax, cl, dr, lim, it, tm, tr = [], [], [], [], [], [], [], [], []
    grips = [0, 0, 0]  # true grips, merged, missed
    over, frames, held = 0, 0, 0
    arm_abs, rob_abs = 0.0, 0.0
    th_r, th_t = [], []
    carried, carried_r = [], []
    episodes = 0
    for r in results:
        a = np.asarray(r["active"], bool)
        th_r.append(r["theta_robot"][a])
        th_t.append(r["theta_task"][a])
        e.append(r["theta_robot"][a] - r["theta_task"][a])
        if "theta_episode" in r:
            arm_ep = _episode_part(r.get("theta_arm", np.zeros(len(a))), a, r["episode"])
            g.append(r["theta_episode"][a] + arm_ep[a] - r["theta_target"][a])
            ends = a & ~np.append(a[1:], False)
            arm_abs += float(np.abs(arm_ep[ends]).sum())
            rob_abs += float(np.abs(r["theta_episode"][ends] + arm_ep[ends]).sum())
        ax.append(r["axis_dev"][a])
        cl.append(r.get("closure_change", np.full(len(a), np.nan))[a])
        dr.append(r.get("centroid_drift", np.full(len(a), np.nan))[a])
        lim.append(r.get("at_limit", np.zeros(len(a), bool))[a])
        tm.append(r["solve_time"])
        if "truth_theta" in r:
            it.append(_intent_error(r))
            tr.append(truth_error(r))
            carried.append(carried_error(r))
            carried_r.append(carried_error(r, "theta_robot"))
            for k, v in enumerate(grip_counts(r)):
                grips[k] += v
        if "q" in r and "timestamps" in r:
            over += int(velocity_over(r).sum())
        frames += len(a)
        held += int(np.sum(r.get("held", np.zeros(len(a), bool))))
        if "episode" in r and len(r["episode"]):
            episodes += int(np.max(r["episode"]))

    cat = concat
    e_all, g_all = cat(e), cat(g)
    t_all = cat(tm) * 1e3
    deg = np.degrees
    return TrackingMetrics(
        rmse_deg=float(deg(np.sqrt(np.mean(e_all**2)))) if len(e_all) else float("nan"),
        mae_deg=float(deg(np.mean(np.abs(e_all)))) if len(e_all) else float("nan"),
        rho=pearson(cat(th_r), cat(th_t)),
        axis_dev_deg=float(deg(nanmean(cat(ax)))),
        grip_rmse_deg=float(deg(np.sqrt(np.mean(g_all**2)))) if len(g_all) else float("nan"),
        arm_share_pct=100.0 * arm_abs / rob_abs if rob_abs > 0 else 0.0,
        closure_mm=nanmean(cat(cl)) * 1e3,
        drift_mm=nanmean(cat(dr)) * 1e3,
        at_limit_pct=float(100.0 * np.mean(cat(lim))) if len(cat(lim)) else float("nan"),
        intent_rmse_deg=float(deg(np.sqrt(np.mean(cat(it) ** 2)))) if len(cat(it)) else float("nan"),
        active_frames=len(e_all),
        episodes=episodes,
        solve_ms_median=float(np.median(t_all)) if len(t_all) else float("nan"),
        solve_ms_p95=float(np.percentile(t_all, 95)) if len(t_all) else float("nan"),
        truth_rmse_deg=float(deg(np.sqrt(np.mean(cat(tr) ** 2)))) if len(cat(tr)) else float("nan"),
        true_grips=grips[0],
        merged_grips=grips[1],
        missed_grips=grips[2],
        vel_over_pct=100.0 * over / frames if frames else float("nan"),
        held_pct=100.0 * held / frames if frames else float("nan"),
        carried_deg=float(deg(np.sqrt(np.mean(np.square(carried))))) if carried else float("nan"),
        carried_robot_deg=float(deg(np.sqrt(np.mean(np.square(carried_r))))) if carried else float("nan"),
    )


def _episode_part(x: np.ndarray, active: np.ndarray, episode: np.ndarray) -> np.ndarray:
    """x minus its value just before each episode began (the part accumulated in the episode)."""
    out = np.zeros(len(x))
    base = 0.0
    prev = False
    for t in range(len(x)):
        if active[t] and not prev:
            base = x[t - 1] if t > 0 else 0.0
        if active[t]:
            out[t] = x[t] - base
        prev = bool(active[t])
    return out


def _intent_error(r: dict[str, np.ndarray]) -> np.ndarray:
    """θ_task − truth over frames where both the gate and the true grip are on.

    Both are compared as increments from the start of each estimated episode, so an estimator that
    is right per grip is not charged for when exactly the gate switched on.
    """
    a = np.asarray(r["active"], bool) & np.asarray(r["truth_active"], bool)
    th, tr = np.asarray(r["theta_task"]), np.asarray(r["truth_theta"])
    ep = np.asarray(r["episode"])
    out = []
    for k in np.unique(ep[a]):
        sel = a & (ep == k)
        i0 = np.argmax(sel)
        out.append((th[sel] - th[i0]) - (tr[sel] - tr[i0]))
    return np.concatenate(out) if out else np.zeros(0)


def _true_grips(r: dict[str, np.ndarray]) -> np.ndarray:
    """(T,) the true grip of each frame (0, 1, ...; −1 outside grips): ``truth_grip`` when the
    recording has it, else the runs of ``truth_active``."""
    if "truth_grip" in r:
        return np.asarray(r["truth_grip"], int)
    a = np.asarray(r["truth_active"], bool)
    starts = a & ~np.concatenate([[False], a[:-1]])
    return np.where(a, np.cumsum(starts) - 1, -1)


def truth_error(r: dict[str, np.ndarray]) -> np.ndarray:
    """θ_robot − truth over the frames of every true grip, both as increments from the grip's first
    frame: the robot's turning against what the operator really did (design §6), charged for a late
    or missing activation too (θ_robot does not move while the gate is off)."""
    gid = _true_grips(r)
    th, tr = np.asarray(r["theta_robot"]), np.asarray(r["truth_theta"])
    out = []
    for k in np.unique(gid[gid >= 0]):
        sel = np.flatnonzero(gid == k)
        i0 = sel[0]
        out.append((th[sel] - th[i0]) - (tr[sel] - tr[i0]))
    return np.concatenate(out) if out else np.zeros(0)


def carried_error(r: dict[str, np.ndarray], key: str = "theta_task") -> float:
    """The twist lost or gained over the whole recording (rad): the change of ``key`` (θ_task, the
    operator's accumulated twist, or θ_robot, the robot's accumulated turning) from the first to the
    last frame minus the true twist's (``truth_theta``). Per-grip errors that are small but of one
    sign add up here (issue 14: the release's first frames read as twist)."""
    th, tr = np.asarray(r[key], float), np.asarray(r["truth_theta"], float)
    if len(th) == 0:
        return 0.0
    return float((th[-1] - th[0]) - (tr[-1] - tr[0]))


def grip_counts(r: dict[str, np.ndarray]) -> tuple[int, int, int]:
    """(true grips, merged, missed): a true grip is merged when the gate's episode that covers it
    also covers an earlier true grip (the gate did not end between them); missed when the gate is
    never on during it."""
    gid = _true_grips(r)
    a = np.asarray(r["active"], bool)
    ep = np.asarray(r["episode"], int)
    n = int(gid.max(initial=-1)) + 1
    merged = missed = 0
    seen: dict[int, int] = {}  # episode → the first true grip it covered
    for k in range(n):
        sel = (gid == k) & a
        if not sel.any():
            missed += 1
            continue
        for e in np.unique(ep[sel]):
            if int(e) in seen and seen[int(e)] != k:
                merged += 1
                break
            seen.setdefault(int(e), k)
    return n, merged, missed


def velocity_over(r: dict[str, np.ndarray]) -> np.ndarray:
    """(T,) bool: the frame's command moves some joint faster than its limit (``v_limit`` (n,)
    rad/s of the result, else 2π) since the previous frame's command."""
    q = np.asarray(r["q"], float)
    t = np.asarray(r["timestamps"], float)
    v_lim = np.asarray(r.get("v_limit", np.full(q.shape[1], 2.0 * np.pi)), float)
    out = np.zeros(len(q), bool)
    if len(q) < 2:
        return out
    dt = np.maximum(np.diff(t), 1e-9)[:, None]
    out[1:] = (np.abs(np.diff(q, axis=0)) > v_lim * dt * (1.0 + 1e-6) + 1e-9).any(axis=1)
    return out


def false_activations(results: list[dict[str, np.ndarray]]) -> int:
    """Frames where the gate is on although the recording's truth says no grip."""
    return int(
        sum(
            np.sum(np.asarray(r["active"], bool) & ~np.asarray(r["truth_active"], bool))
            for r in results
            if "truth_active" in r
        )
    )


def format_table(rows: list[tuple[str, TrackingMetrics]], title: str = "", truth: bool = False) -> str:
    """A plain-text table of Table I figures, one row per method; ``truth`` adds the columns against
    the generator's truth (θ_robot vs the true twist, merged and missed grips) and the share of frames
    faster than the joint velocity limits."""
    cols = [
        ("RMSE°", "rmse_deg", "{:.1f}"),
        ("MAE°", "mae_deg", "{:.1f}"),
        ("ρ", "rho", "{:.3f}"),
        ("AxisDev°", "axis_dev_deg", "{:.2f}"),
        ("grip RMSE°", "grip_rmse_deg", "{:.1f}"),
        ("arm %", "arm_share_pct", "{:.0f}"),
        ("closure mm", "closure_mm", "{:.2f}"),
        ("drift mm", "drift_mm", "{:.2f}"),
        ("at limit %", "at_limit_pct", "{:.1f}"),
        ("ms med", "solve_ms_median", "{:.3f}"),
        ("ms p95", "solve_ms_p95", "{:.3f}"),
    ]
    if truth:
        cols[5:5] = [
            ("truth RMSE°", "truth_rmse_deg", "{:.1f}"),
            ("carry task°", "carried_deg", "{:.1f}"),
            ("carry robot°", "carried_robot_deg", "{:.1f}"),
            ("merged", "merged_grips", "{:d}"),
            ("missed", "missed_grips", "{:d}"),
            ("> v lim %", "vel_over_pct", "{:.2f}"),
        ]
    return render_table(rows, cols, title)


def render_table(
    rows: Sequence[tuple[str, Any]], cols: Sequence[tuple[str, str, str]], title: str = ""
) -> str:
    """Plain-text table, one row per ``(name, metrics)`` (metrics with ``as_dict()``); ``cols`` are
    (heading, key, format) triples."""
    name_w = max([len("method")] + [len(n) for n, _ in rows])
    head = f"{'method':<{name_w}}  " + "  ".join(f"{c:>10}" for c, _, _ in cols)
    lines = [title, head, "-" * len(head)] if title else [head, "-" * len(head)]
    for name, m in rows:
        d = m.as_dict()
        lines.append(f"{name:<{name_w}}  " + "  ".join(f"{fmt.format(d[k]):>10}" for _, k, fmt in cols))
    return "\n".join(lines)
