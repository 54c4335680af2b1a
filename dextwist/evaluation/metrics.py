"""Evaluation metrics (design §6): turning tracking, axis stability, grip holding, limits.

Angles in radians in, degrees out (the table's unit); distances in metres in, millimetres out.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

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
    """
    e, g, ax, cl, dr, lim, it, tm = [], [], [], [], [], [], [], []
    arm_abs, rob_abs = 0.0, 0.0
    th_r, th_t = [], []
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


def false_activations(results: list[dict[str, np.ndarray]]) -> int:
    """Frames where the gate is on although the recording's truth says no grip."""
    return int(
        sum(
            np.sum(np.asarray(r["active"], bool) & ~np.asarray(r["truth_active"], bool))
            for r in results
            if "truth_active" in r
        )
    )


def format_table(rows: list[tuple[str, TrackingMetrics]], title: str = "") -> str:
    """A plain-text table of Table I figures, one row per method."""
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
    name_w = max([len("method")] + [len(n) for n, _ in rows])
    head = f"{'method':<{name_w}}  " + "  ".join(f"{c:>10}" for c, _, _ in cols)
    lines = [title, head, "-" * len(head)] if title else [head, "-" * len(head)]
    for name, m in rows:
        d = m.as_dict()
        lines.append(f"{name:<{name_w}}  " + "  ".join(f"{fmt.format(d[k]):>10}" for _, k, fmt in cols))
    return "\n".join(lines)
