"""Residual terms, one per module, and their stack (:mod:`.base`).

- :class:`~.tip_vectors.TipVectors`: origin→tip vectors under the smooth-L1 loss (the vector stage);
- :class:`~.pinch.PinchPairs`: tip-to-tip vectors of the pinch pairs;
- :class:`~.place.RegraspPlace`, :class:`~.clearance.RegraspClearance`: the re-grasp levers;
- :class:`~.smoothing.Smoothing`: √β (q − q_prev).
"""

from dextwist.objectives.terms.base import Kinematics, Term, TermStack
from dextwist.objectives.terms.clearance import RegraspClearance
from dextwist.objectives.terms.pinch import PinchPairs
from dextwist.objectives.terms.place import RegraspPlace
from dextwist.objectives.terms.smoothing import Smoothing
from dextwist.objectives.terms.tip_vectors import TipVectors

__all__ = [
    "Kinematics",
    "PinchPairs",
    "RegraspClearance",
    "RegraspPlace",
    "Smoothing",
    "Term",
    "TermStack",
    "TipVectors",
]
