"""Turning-angle figures of a simulated run (matplotlib, Agg backend): intent θ_task, robot tripod
θ_robot and the object's aligned angle over time, with the active (gate-on) intervals shaded, like the
paper's figure; below, the normal force of each tripod fingertip. Angles in degrees, forces in N.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from dextwist.errors import InputError
from dextwist.sim.evaluation import aligned_object_angle

#: the figure formats by file suffix
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def check_figure_path(path: str | os.PathLike) -> Path:
    """``path`` as a :class:`Path`, or an :class:`InputError` if its suffix is not a figure format."""
    out = Path(path)
    if out.suffix.lower() not in FIGURE_SUFFIXES:
        raise InputError(f"a figure is written as {'/'.join(FIGURE_SUFFIXES)}, got {str(path)!r}")
    return out


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.diff(m.astype(int))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1, strict=True))


def plot_sim(
    result: dict[str, np.ndarray], path: str | os.PathLike, title: str | None = None, forces: bool = True
) -> Path:
    """Write the figure of one simulated run to ``path`` (PNG, PDF or SVG by suffix); returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(result["timestamps"], dtype=float)
    t = t - t[0]
    deg = np.degrees
    rows = 2 if forces and "contact_force" in result else 1
    fig, axes = plt.subplots(
        rows,
        1,
        figsize=(10, 5.5 if rows == 2 else 3.8),
        sharex=True,
        gridspec_kw={"height_ratios": [3, 1.3][:rows]},
        squeeze=False,
    )
    ax = axes[0, 0]
    for i0, i1 in _intervals(result["active"]):
        for a in axes[:, 0]:
            a.axvspan(t[i0], t[i1], color="0.88", lw=0, zorder=0)
    ax.plot(t, deg(result["theta_task"]), color="k", lw=1.8, label="intent θ_task")
    ax.plot(t, deg(result["theta_robot"]), color="tab:blue", lw=1.3, ls="--", label="robot tripod θ_robot")
    if "object_angle" in result:
        ax.plot(t, deg(aligned_object_angle(result)), color="tab:red", lw=1.6, label="object angle")
    if str(np.asarray(result.get("object_kind", ""))) == "key" and "truth_theta_world" in result:
        from dextwist.sim.key import draw_lock

        draw_lock(ax, result, t)
    elif "truth_theta" in result:
        ax.plot(t, deg(result["truth_theta"]), color="0.5", lw=0.8, ls=":", label="true (human) cap angle")
    ax.set_ylabel("turning angle (deg)")
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    if title is None:
        title = (
            f"{result.get('robot', '')} · {result.get('mode', '')} · {result.get('solver', '')} · "
            f"{result.get('object_kind', '')}"
        )
    ax.set_title(str(title), fontsize=10)
    if rows == 2:
        axf = axes[1, 0]
        f = np.asarray(result["contact_force"])
        roles = [str(x) for x in np.asarray(result.get("tripod_roles", ["thumb", "index", "middle"]))]
        for j, (role, c) in enumerate(zip(roles, ["tab:green", "tab:orange", "tab:purple"], strict=False)):
            axf.plot(t, f[:, j], color=c, lw=1.0, label=role)
        axf.set_ylabel("normal force (N)")
        axf.legend(loc="upper left", fontsize=8, frameon=False, ncol=3)
        axf.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s); shaded: tripod gate active")
    fig.tight_layout()
    out = check_figure_path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return out
