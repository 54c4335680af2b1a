"""Kinematic evaluation (design §6, the analog of the paper's Table I) over sets of recordings."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dextwist.evaluation.metrics import TrackingMetrics, false_activations, tracking_metrics
from dextwist.evaluation.runner import run_recording
from dextwist.pipeline.config import RetargeterConfig, SolverConfig, load_config
from dextwist.pipeline.retargeter import Retargeter
from dextwist.recording import Recording


@dataclass(frozen=True)
class Method:
    """A labelled configuration: a base config plus field changes (nested as dicts)."""

    label: str
    config: str = "default"
    changes: dict[str, Any] = field(default_factory=dict)

    def build(self) -> RetargeterConfig:
        return apply_changes(load_config(self.config), self.changes)


def apply_changes(obj: Any, changes: dict[str, Any]) -> Any:
    """Replace (nested) dataclass fields: ``{"twist": {"refine": "restart"}}``."""
    kw = {}
    for k, v in changes.items():
        cur = getattr(obj, k)
        kw[k] = apply_changes(cur, v) if isinstance(v, dict) and dataclasses.is_dataclass(cur) else v
    return dataclasses.replace(obj, **kw)


_NO_REGRASP = {"place_weight": 0.0, "clear_margin": 0.0, "retreat": 0.0}  # GripConfig's re-grasp levers off
_NO_LEVERS = {
    "vector": {"pinch": {"enabled": False}},
    "twist": {"grip": {"arm_assist": False, "prerotate": 0.0, "closure_ref": "robot", **_NO_REGRASP}},
}


def standard_methods(
    config: str = "default", solvers: Sequence[str] = ("fd",), refine: Sequence[str] = ("warm",)
) -> list[Method]:
    """The vector baseline (AnyTeleop's objective alone: no pinch terms), then DexTwist with each
    solver (and refine mode) in the config's own settings."""
    out = [Method("Vector retargeting", config, {"mode": "vector", **_NO_LEVERS})]
    for s in solvers:
        for r in refine:
            label = f"DexTwist [{s}]" if len(refine) == 1 else f"DexTwist [{s}, {r}]"
            out.append(
                Method(label, config, {"mode": "dextwist", "solver": SolverConfig(s), "twist": {"refine": r}})
            )
    return out


def ablation_methods(config: str = "default", solver: str = "gn_qp") -> list[Method]:
    """Table I rows for each lever of design §3.11 on and off (issue: turn far more without sliding).

    Rows: the vector baseline; the paper's DexTwist (fd, restart, no levers); DexTwist with no
    lever (the chosen solver, warm start); each lever alone; combinations, with and without the
    re-grasp levers (grip memory, release clearance and retreat: :class:`GripConfig`); last, the
    wrist ratchet (``strategy = "ratchet"``: the tripod holds and the arm turns the grip).
    """
    sol = SolverConfig(solver)

    def levers(pinch=False, closure=False, pre=0.0, arm=False, regrasp=False) -> dict[str, Any]:
        grip = {"arm_assist": arm, "prerotate": pre, "closure_ref": "human" if closure else "robot"}
        if not regrasp:
            grip.update(_NO_REGRASP)
        return {
            "solver": sol,
            "vector": {"pinch": {"enabled": pinch}},
            "twist": {"refine": "warm", "grip": grip},
        }

    pre = float(np.radians(20.0))
    ratchet = levers(pinch=True, pre=pre, arm=True, regrasp=True)
    ratchet["twist"]["grip"]["strategy"] = "ratchet"  # the arm turns the whole grip (docs/simulation.md)
    return [
        Method("Vector retargeting", config, {"mode": "vector", **_NO_LEVERS}),
        Method(
            "Paper (fd, restart, no lever)",
            config,
            {
                "solver": SolverConfig("fd"),
                "twist": {"refine": "restart", **_NO_LEVERS["twist"]},
                "vector": _NO_LEVERS["vector"],
            },
        ),
        Method(f"No lever [{solver}]", config, levers()),
        Method("1 pinch-aware nominal", config, levers(pinch=True)),
        Method("2 closed-pinch latch", config, levers(closure=True)),
        Method("3 range-centred grip", config, levers(pre=pre)),
        Method("4 arm-assisted twist", config, levers(arm=True)),
        Method("1+3", config, levers(pinch=True, pre=pre)),
        Method("1+4", config, levers(pinch=True, arm=True)),
        Method("1+3+4", config, levers(pinch=True, pre=pre, arm=True)),
        Method("1+3+4 + re-grasp (default)", config, levers(pinch=True, pre=pre, arm=True, regrasp=True)),
        Method("1+2+3+4", config, levers(pinch=True, closure=True, pre=pre, arm=True)),
        Method("1+3 + wrist ratchet", config, ratchet),
    ]


def robot_for_hand(cfg: RetargeterConfig, hand: str) -> RetargeterConfig:
    """The config for a recording of ``hand``: the robot itself when it is of that hand; else its
    bundled counterpart (``*_right`` ↔ ``*_left``) when there is one; else the robot with the input
    mirrored (``mirror = True``)."""
    from dextwist.robot.description import load_description
    from dextwist.robots import bundled_robots

    if load_description(cfg.robot, check=False).hand == hand:
        return cfg
    other = {"right": "left", "left": "right"}[hand]
    name = str(cfg.robot)
    twin = name[: -len(other)] + hand if name.endswith("_" + other) else None
    if twin in bundled_robots():
        return cfg.replace(robot=twin)
    return cfg.replace(mirror=True)


_cache: dict[str, Retargeter] = {}


def _run(task: tuple[Method, Recording]) -> dict[str, np.ndarray]:
    method, rec = task
    cfg = robot_for_hand(method.build(), rec.hand)
    key = repr(cfg)
    if key not in _cache:
        _cache[key] = Retargeter(cfg)
    return run_recording(_cache[key], rec)


def progress_bar(items, total: int, enabled: bool, desc: str = ""):
    """``items`` under a tqdm bar (on stderr) when ``enabled`` and tqdm is installed, else as they are."""
    if not enabled:
        return items
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm comes with the sim and datasets extras
        return items
    return tqdm(items, total=total, desc=desc, unit="run", leave=False)


def run_methods(
    methods: Sequence[Method], recordings: Sequence[Recording], workers: int = 1, progress: bool = False
) -> dict[str, list[dict[str, np.ndarray]]]:
    """Run every method on every recording; ``workers`` > 1 spreads the runs over processes;
    ``progress`` shows a bar of the (method, recording) runs."""
    tasks = [(m, r) for m in methods for r in recordings]
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            it = ex.map(_run, tasks, chunksize=max(1, len(tasks) // (4 * workers)))
            outs = list(progress_bar(it, len(tasks), progress, "recordings"))
    else:
        outs = [_run(t) for t in progress_bar(tasks, len(tasks), progress, "recordings")]
    res: dict[str, list[dict[str, np.ndarray]]] = {m.label: [] for m in methods}
    for (m, _), o in zip(tasks, outs):
        res[m.label].append(o)
    return res


def evaluate(
    methods: Sequence[Method], recordings: Sequence[Recording], workers: int = 1, progress: bool = False
) -> list[tuple[str, TrackingMetrics, int]]:
    """Table I rows: (label, metrics, false activations) per method."""
    res = run_methods(methods, recordings, workers, progress)
    return [(m.label, tracking_metrics(res[m.label]), false_activations(res[m.label])) for m in methods]


def default_workers() -> int:
    """All cores."""
    return max(1, os.cpu_count() or 1)
