"""Objectives as residual vectors with Jacobians: vector retargeting and the twist objective."""

from dextwist.objectives.base import Objective
from dextwist.objectives.twist import TwistObjective, TwistReference, TwistWeights
from dextwist.objectives.vector import VectorObjective, smooth_l1

__all__ = ["Objective", "TwistObjective", "TwistReference", "TwistWeights", "VectorObjective", "smooth_l1"]
