"""The Retargeter pipeline, its configuration and the arm command."""

from dextwist.pipeline.arm import ArmCommander
from dextwist.pipeline.config import RetargeterConfig, SolverConfig, bundled_configs, load_config
from dextwist.pipeline.retargeter import Retargeter, RetargetResult

__all__ = [
    "ArmCommander",
    "RetargetResult",
    "Retargeter",
    "RetargeterConfig",
    "SolverConfig",
    "bundled_configs",
    "load_config",
]
