"""The operator's intent: tripod gate, fingertip filter and twist estimator."""

from dextwist.intent.config import IntentConfig
from dextwist.intent.estimator import IntentEstimator, IntentState
from dextwist.intent.filters import OneEuroFilter
from dextwist.intent.gate import GateConfig, GateEvent, TripodGate

__all__ = [
    "GateConfig",
    "GateEvent",
    "IntentConfig",
    "IntentEstimator",
    "IntentState",
    "OneEuroFilter",
    "TripodGate",
]
