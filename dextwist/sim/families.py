"""Table II per scenario family (issue 15): the simulated object against the intent and the generator's
truth on the named families of :mod:`dextwist.synth.families`, in the operator's world.

Every twist family holds a cap fixed in the world while the operator's wrist approaches, drifts and
leaves; the simulated object is fixed in the world where the first grip puts it. A family's seeds
cycle the operator's hand: a recording of the robot's own hand runs on that robot, one of the other
hand on the robot's mirror twin when one is bundled (``allegro_right`` ↔ ``allegro_left``, with its
config when one is bundled), else mirrored onto the robot (``mirror = true``; the LEAP hand has no left).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from dextwist.errors import InputError
from dextwist.evaluation import Method
from dextwist.recording import Recording
from dextwist.sim.config import SimConfig
from dextwist.sim.evaluation import SimMetrics, run_sim_methods, sim_metrics

SEED_SETS = ("report", "tuning")


def twist_family_names(object_kind: str | None = None) -> list[str]:
    """The families of :mod:`dextwist.synth.families` that have grips (the ones Table II is about);
    with ``object_kind``, only those whose grips hold that kind of object (``cap``, ``bolt``)."""
    from dextwist.synth.families import FAMILIES

    return [n for n, f in FAMILIES.items() if f.twist and object_kind in (None, f.object)]


def require_grips(families: Sequence[str]) -> None:
    """An :class:`InputError` for a family of :mod:`dextwist.synth.families` without grips (nothing to
    simulate; Table I's ``dextwist eval --families`` measures its false activations). An unknown name
    is left to :func:`~dextwist.synth.families.family_suite`, which lists the names."""
    from dextwist.synth.families import FAMILIES

    twist = twist_family_names()
    for name in families:
        if name in FAMILIES and name not in twist:
            raise InputError(
                f"family {name!r} has no grip to simulate (Table I's `dextwist eval --families` measures "
                f"its false activations); the families with grips: {', '.join(twist)}"
            )


def family_seeds(n: int, seeds: str = "report", start: int = 0) -> list[int]:
    """``n`` seeds of the ``report`` set (never used for a choice, the default) or the ``tuning`` set."""
    from dextwist.synth.families import report_seeds, tuning_seeds

    if seeds not in SEED_SETS:
        raise InputError(f"seeds must be one of {SEED_SETS}, got {seeds!r}")
    return report_seeds(n, start) if seeds == "report" else tuning_seeds(n, start)


def mirror_twin(robot: str) -> str | None:
    """The bundled robot of the other hand (``allegro_right`` → ``allegro_left``), or None."""
    from dextwist.errors import DexTwistError
    from dextwist.robot.description import load_description

    for a, b in (("_right", "_left"), ("_left", "_right")):
        if robot.endswith(a):
            twin = robot[: -len(a)] + b
            try:
                load_description(twin, check=False)
            except DexTwistError:
                return None
            return twin
    return None


def method_for_hand(method: Method, robot: str, hand: str) -> Method:
    """``method`` for a recording of the operator's ``hand`` on ``robot`` (its description's hand or
    not): unchanged on the same hand, on the mirror twin (and its bundled config) when one exists, else
    with ``mirror = true``."""
    from dextwist.pipeline.config import bundled_configs
    from dextwist.robot.description import load_description

    if load_description(robot).hand == hand:
        return replace(method, changes={**method.changes, "robot": robot})
    twin = mirror_twin(robot)
    if twin is not None:
        config = twin if method.config in (robot, "default") and twin in bundled_configs() else method.config
        return replace(method, config=config, changes={**method.changes, "robot": twin})
    return replace(method, changes={**method.changes, "robot": robot, "mirror": True})


@dataclass(frozen=True)
class FamilyRun:
    """One family's simulated runs: its recordings and, per method label, the results and Table II."""

    family: str
    recordings: list[Recording]
    results: dict[str, list[dict[str, np.ndarray]]]
    metrics: dict[str, SimMetrics]

    def worst(self, label: str) -> int:
        """Index of the recording with the largest object-vs-intent RMSE for method ``label``."""
        rmse = [sim_metrics([r]).rmse_deg for r in self.results[label]]
        return int(np.nanargmax(rmse)) if np.any(np.isfinite(rmse)) else 0


def run_family(
    family: str,
    methods: Sequence[Method],
    robot: str,
    seeds: Sequence[int],
    config: SimConfig,
    workers: int = 1,
    progress: bool = False,
) -> FamilyRun:
    """Simulate every method on the family's recordings for ``seeds`` (each on the robot of its hand,
    :func:`method_for_hand`); results in seed order per method label."""
    from dextwist.synth.families import family_suite

    require_grips([family])
    recs = family_suite(family, seeds)
    results: dict[str, list] = {m.label: [None] * len(recs) for m in methods}
    for hand in ("right", "left"):
        idx = [i for i, r in enumerate(recs) if r.hand == hand]
        if not idx:
            continue
        ms = [method_for_hand(m, robot, hand) for m in methods]
        res = run_sim_methods(ms, [recs[i] for i in idx], config, workers=workers, progress=progress)
        for m in ms:
            for i, r in zip(idx, res[m.label], strict=True):
                results[m.label][i] = r
    metrics = {label: sim_metrics(rs) for label, rs in results.items()}
    return FamilyRun(family, recs, results, metrics)
