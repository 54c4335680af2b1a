"""Evaluation: the kinematic protocol (Table I, design §6), its metrics, the runner that retargets a
recording into the §5 result arrays, the speed/accuracy bench and the dex-retargeting peer.

Modules: :mod:`.protocol` (methods and :func:`evaluate`), :mod:`.metrics`, :mod:`.runner`,
:mod:`.bench`, :mod:`.peer`. The protocol's names are re-exported here.
"""

from dextwist.evaluation.protocol import (
    Method,
    ablation_methods,
    apply_changes,
    default_workers,
    evaluate,
    run_methods,
    standard_methods,
)

__all__ = [
    "Method",
    "ablation_methods",
    "apply_changes",
    "default_workers",
    "evaluate",
    "run_methods",
    "standard_methods",
]
