"""Residual terms, one per module, and their stack (:mod:`.base`).

The vector stage's (over the joints q):

- :class:`~.tip_vectors.TipVectors`: origin→tip vectors under the smooth-L1 loss;
- :class:`~.pinch.PinchPairs`: tip-to-tip vectors of the pinch pairs;
- :class:`~.place.RegraspPlace`, :class:`~.clearance.RegraspClearance`: the re-grasp levers;
- :class:`~.smoothing.Smoothing`: √β (x − x_prev) (also the twist stage's regularisation).

The twist stage's (over the refinement δ of the tripod joints; they read the oriented tripod):

- :class:`~.twist_rotation.TwistRotation`: θ_r − θ_target;
- :class:`~.closure.TripodClosure`, :class:`~.axis.AxisAlignment`, :class:`~.centroid.CentroidHold`:
  the tripod's closure, axis and centroid held at their latched values.

:data:`TERMS` lists every term class, in the order they were defined: every module of this package
is imported, and every :class:`~.base.Term` subclass registers itself, so a new term is one new module
(the term tests loop over :data:`TERMS`).
"""

import importlib
import pkgutil

from dextwist.objectives.terms.axis import AxisAlignment
from dextwist.objectives.terms.base import (
    BatchKinematics,
    Kinematics,
    SymbolicKinematics,
    Term,
    TermStack,
    TripodKinematics,
)
from dextwist.objectives.terms.centroid import CentroidHold
from dextwist.objectives.terms.clearance import RegraspClearance
from dextwist.objectives.terms.closure import TripodClosure
from dextwist.objectives.terms.pinch import PinchPairs
from dextwist.objectives.terms.place import RegraspPlace
from dextwist.objectives.terms.smoothing import Smoothing
from dextwist.objectives.terms.tip_vectors import TipVectors
from dextwist.objectives.terms.twist_rotation import TwistRotation

for _m in pkgutil.iter_modules(__path__):  # a term module not imported above registers its terms too
    importlib.import_module(f"{__name__}.{_m.name}")

TERMS: tuple[type[Term], ...] = tuple(Term.registry)

__all__ = [
    "TERMS",
    "AxisAlignment",
    "BatchKinematics",
    "CentroidHold",
    "Kinematics",
    "PinchPairs",
    "RegraspClearance",
    "RegraspPlace",
    "Smoothing",
    "SymbolicKinematics",
    "Term",
    "TermStack",
    "TipVectors",
    "TripodClosure",
    "TripodKinematics",
    "TwistRotation",
]
