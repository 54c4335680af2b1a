"""DexTwist: functional twist retargeting of a tracked human hand onto dexterous robot hands.

import dextwist
rt = dextwist.Retargeter.from_config("allegro_right")
for frame in dextwist.load_recording("take.npz"):
    out = rt.step(frame)   # out.q, out.intent, out.arm_cmd
"""

from dextwist.errors import (
    ConfigError,
    DegenerateTripodError,
    DexTwistError,
    HandednessError,
    InputError,
    LayoutError,
    RecordingError,
    RobotDescriptionError,
    SolverError,
    UnknownSolverError,
)
from dextwist.human import HandFrame, get_layout
from dextwist.pipeline import Retargeter, RetargeterConfig, RetargetResult, load_config
from dextwist.recording import Recording, load_recording, save_recording
from dextwist.robot import RobotHand, load_description

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "DegenerateTripodError",
    "DexTwistError",
    "HandFrame",
    "HandednessError",
    "InputError",
    "LayoutError",
    "Recording",
    "RecordingError",
    "RetargetResult",
    "Retargeter",
    "RetargeterConfig",
    "RobotDescriptionError",
    "RobotHand",
    "SolverError",
    "UnknownSolverError",
    "get_layout",
    "load_config",
    "load_description",
    "load_recording",
    "save_recording",
]
