"""The bolt's own Table II columns: how far the head advanced against pitch × turns, and its figure.

Per simulated run of ``object.kind = "bolt"`` (:mod:`dextwist.sim.bolt`), from placement to the end:

- ``turns``: the head's turn (revolutions, signed, counter-clockwise about the object's axis);
- ``advance``: the head's advance along the axis (m, positive into the hole);
- the advance against pitch × the head's own turns (the thread: what the coupling keeps), against
  pitch × the operator's intended turns (θ_task over the same frames: did the robot drive the bolt as
  far as the operator meant) and against the generator's ``truth_advance`` (what the operator's bolt
  did), each as a relative error of the pitch × turns it is compared with.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from dextwist.metrics import render_table


@dataclass(frozen=True)
class BoltRun:
    """One run's figures (module docstring): revolutions and metres; errors as fractions."""

    turns: float
    intent_turns: float
    advance: float
    pitch: float
    truth_advance: float = float("nan")
    lead_sign: float = 1.0  # +1 for a right-hand thread, −1 for a left-hand one

    @property
    def expected(self) -> float:
        """m: pitch × the head's own turns (signed by the thread)."""
        return self.lead_sign * self.pitch * self.turns

    @property
    def intended(self) -> float:
        """m: pitch × the operator's intended turns."""
        return self.lead_sign * self.pitch * self.intent_turns

    def error(self, reference: float) -> float:
        """|advance − reference| / |reference| (NaN for a reference of 0)."""
        return abs(self.advance - reference) / abs(reference) if reference else float("nan")


def bolt_run(r: dict[str, np.ndarray]) -> BoltRun | None:
    """The figures of one simulated result, or None if it has no placed bolt."""
    if "object_advance" not in r or int(np.asarray(r.get("object_frame", -1))) < 0:
        return None
    cfg = json.loads(str(np.asarray(r["sim_config"])))["object"]
    t0 = int(np.asarray(r["object_frame"]))
    phi = np.asarray(r["object_angle"], float)
    adv = np.asarray(r["object_advance"], float)
    fin = np.flatnonzero(np.isfinite(phi) & np.isfinite(adv))
    if not len(fin):
        return None
    t1 = int(fin[-1])
    th = np.asarray(r["theta_task"], float)
    truth = float("nan")
    if "truth_advance" in r:
        ta = np.asarray(r["truth_advance"], float)
        truth = float(ta[t1] - ta[t0])
    return BoltRun(
        turns=float(phi[t1] - phi[t0]) / (2.0 * np.pi),
        intent_turns=float(th[t1] - th[t0]) / (2.0 * np.pi),
        advance=float(adv[t1] - adv[t0]),
        pitch=float(cfg["pitch"]),
        truth_advance=truth,
        lead_sign=1.0 if cfg.get("thread", "right") == "right" else -1.0,
    )


@dataclass(frozen=True)
class BoltMetrics:
    """A method's bolt figures over its runs: mean turns and advance (mm) per run, and the largest
    relative error (%) of the advance against pitch × the head's turns, pitch × the intended turns and
    the generator's truth."""

    turns: float
    intent_turns: float
    advance_mm: float
    expected_mm: float
    intended_mm: float
    truth_mm: float
    error_pct: float
    intent_error_pct: float
    truth_error_pct: float
    runs: int

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def bolt_metrics(results: Sequence[dict[str, np.ndarray]]) -> BoltMetrics:
    """:class:`BoltMetrics` of simulated bolt runs (runs without a placed bolt are left out)."""
    runs = [b for b in (bolt_run(r) for r in results) if b is not None]
    nan = float("nan")

    def mean(x: list[float]) -> float:
        return float(np.mean(x)) if x else nan

    def worst(x: list[float]) -> float:
        x = [v for v in x if np.isfinite(v)]
        return 100.0 * max(x) if x else nan

    return BoltMetrics(
        turns=mean([b.turns for b in runs]),
        intent_turns=mean([b.intent_turns for b in runs]),
        advance_mm=1e3 * mean([b.advance for b in runs]),
        expected_mm=1e3 * mean([b.expected for b in runs]),
        intended_mm=1e3 * mean([b.intended for b in runs]),
        truth_mm=1e3 * mean([b.truth_advance for b in runs]),
        error_pct=worst([b.error(b.expected) for b in runs]),
        intent_error_pct=worst([b.error(b.intended) for b in runs]),
        truth_error_pct=worst([b.error(b.truth_advance) for b in runs]),
        runs=len(runs),
    )


BOLT_COLUMNS = [
    ("turns", "turns", "{:.2f}"),
    ("intent turns", "intent_turns", "{:.2f}"),
    ("advance mm", "advance_mm", "{:.2f}"),
    ("p×turns mm", "expected_mm", "{:.2f}"),
    ("err %", "error_pct", "{:.2f}"),
    ("p×intent mm", "intended_mm", "{:.2f}"),
    ("err %", "intent_error_pct", "{:.1f}"),
    ("truth mm", "truth_mm", "{:.2f}"),
    ("err %", "truth_error_pct", "{:.1f}"),
    ("runs", "runs", "{:d}"),
]

LEGEND = """
turns: the head's turn from placement to the end (revolutions, mean per run); intent turns: θ_task over
the same frames; advance: the head's advance along its axis (mm, mean per run); p×turns: pitch × the
head's turns, err: the worst run's |advance − p×turns| / p×turns (the thread's coupling); p×intent: pitch
× the intended turns and its worst error; truth: the generator's advance of the operator's bolt and its
worst error."""


def format_bolt_table(rows: Sequence[tuple[str, BoltMetrics]], title: str = "") -> str:
    """Plain-text table of the bolt's columns, one row per method."""
    return render_table(rows, BOLT_COLUMNS, title)


def plot_bolt(result: dict[str, np.ndarray], path: str | os.PathLike, title: str | None = None) -> Path:
    """Figure of one bolt run: the head's advance (mm) against pitch × its turns, pitch × the
    intended turns and the truth over time, the gate-on intervals shaded; below, the head's angle and
    θ_task (deg, aligned at placement). Written to ``path`` (PNG, PDF or SVG by suffix)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dextwist.sim.evaluation import aligned_object_angle
    from dextwist.sim.plot import _intervals

    b = bolt_run(result)
    if b is None:
        raise ValueError("the result has no placed bolt (object_advance)")
    t = np.asarray(result["timestamps"], float)
    t = t - t[0]
    t0 = int(np.asarray(result["object_frame"]))
    s = b.lead_sign * b.pitch / (2.0 * np.pi) * 1e3  # mm per rad
    phi = np.asarray(result["object_angle"], float)
    th = np.asarray(result["theta_task"], float)
    adv = 1e3 * (np.asarray(result["object_advance"], float) - result["object_advance"][t0])
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 4.6), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    for i0, i1 in _intervals(np.asarray(result["active"], bool)):
        for a in (ax, ax2):
            a.axvspan(t[i0], t[i1], color="0.9", lw=0)
    ax.plot(t, adv, "k", lw=2, label="head advance")
    ax.plot(t, s * (phi - phi[t0]), "C3--", lw=1.2, label="pitch × head turns")
    sel = np.arange(len(t)) >= t0
    ax.plot(t[sel], s * (th[sel] - th[t0]), "C0", lw=1, label="pitch × intended turns")
    if "truth_advance" in result:
        ta = 1e3 * np.asarray(result["truth_advance"], float)
        ax.plot(t[sel], ta[sel] - ta[t0], "C2:", lw=1.2, label="operator's bolt (truth)")
    ax.set_ylabel("advance (mm)")
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    phi_al = aligned_object_angle(result)
    ax2.plot(t, np.degrees(th), "C0", lw=1, label="θ_task")
    ax2.plot(t, np.degrees(phi_al), "k", lw=1.5, label="head angle")
    ax2.set_ylabel("angle (deg)")
    ax2.set_xlabel("time (s)")
    ax2.legend(loc="upper left", fontsize=8, frameon=False)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
