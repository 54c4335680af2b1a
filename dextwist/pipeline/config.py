"""Configuration of a :class:`~dextwist.pipeline.retargeter.Retargeter`, read from TOML.

Every parameter has a default (documented in docs/config.md); a file needs only what it changes.
Unknown keys fail with their name and the known keys of their section.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dextwist._toml import load_toml
from dextwist.errors import ConfigError
from dextwist.intent.estimator import IntentConfig
from dextwist.intent.filters import CommandConfig
from dextwist.intent.gate import GateConfig
from dextwist.objectives.twist import TwistWeights
from dextwist.pipeline.grip import GripConfig
from dextwist.pipeline.pinch import PinchConfig

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"
MODES = ("vector", "dextwist")
REFINE_MODES = ("restart", "warm")


@dataclass(frozen=True)
class SolverConfig:
    """A backend by registered name, with its options (passed to the backend's constructor)."""

    name: str = "gn_qp"
    options: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class VectorConfig:
    """The vector-retargeting stage (§3.8). ``low_pass_alpha`` = 1 disables the low-pass filter."""

    huber_delta: float = 0.02
    beta: float = 4e-3
    low_pass_alpha: float = 1.0
    step_max: float = 0.6
    solver: SolverConfig = field(default_factory=lambda: SolverConfig("gn_qp", {"max_iter": 5, "tol": 1e-4}))
    pinch: PinchConfig = field(default_factory=PinchConfig)


@dataclass(frozen=True)
class TwistConfig:
    """The residual refinement (§3.9): weights, residual bound (rad), per-iteration step bound (rad)."""

    weights: TwistWeights = field(default_factory=TwistWeights)
    delta_max: float = 0.6
    step_max: float = 0.25
    refine: str = "warm"
    grip: GripConfig = field(default_factory=GripConfig)


@dataclass(frozen=True)
class ArmConfig:
    """Arm command (§3.10): T_cmd = T_headset_to_base · T_scale · T_palm_to_headset · T_palm_to_mount."""

    T_headset_to_base: np.ndarray = field(default_factory=lambda: np.eye(4))
    T_palm_to_mount: np.ndarray = field(default_factory=lambda: np.eye(4))
    translation_scale: float = 1.0


@dataclass(frozen=True)
class RetargeterConfig:
    """Everything a Retargeter needs. ``robot`` is a bundled name or a role-file path (required:
    ``load_config("default")`` gives the bundled default)."""

    robot: str = ""
    mode: str = "dextwist"
    solver: SolverConfig = field(default_factory=SolverConfig)
    vector: VectorConfig = field(default_factory=VectorConfig)
    twist: TwistConfig = field(default_factory=TwistConfig)
    intent: IntentConfig = field(default_factory=IntentConfig)
    arm: ArmConfig = field(default_factory=ArmConfig)
    command: CommandConfig = field(default_factory=CommandConfig)  # glitches, smoothing, velocity limits
    # a tracker's 0 means 'not seen' (the Vision Pro repeats the last position); any positive value is
    # a measurement (docs/intent.md: EgoDex tip confidences have medians 0.2-0.9 in normal tracking)
    min_confidence: float = 0.01
    mirror: bool = False  # mirror an input of the other hand (right ↔ left) instead of rejecting it
    source: str = ""

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ConfigError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.twist.refine not in REFINE_MODES:
            raise ConfigError(f"twist.refine must be one of {REFINE_MODES}, got {self.twist.refine!r}")
        if not 0 < self.vector.low_pass_alpha <= 1:
            raise ConfigError(f"vector.low_pass_alpha must be in (0, 1], got {self.vector.low_pass_alpha}")
        if self.twist.delta_max <= 0 or self.twist.step_max <= 0:
            raise ConfigError("twist.delta_max and twist.step_max must be positive")

    def replace(self, **changes: Any) -> RetargeterConfig:
        """A copy with top-level fields changed."""
        return dataclasses.replace(self, **changes)


# ---- reading ------------------------------------------------------------------------------------
def _build(cls: type, data: dict[str, Any], where: str) -> Any:
    if not isinstance(data, dict):
        raise ConfigError(f"{where} must be a table, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.name != "source"}
    unknown = set(data) - set(fields)
    if unknown:
        raise ConfigError(f"unknown key(s) {sorted(unknown)} in [{where}]; known keys: {sorted(fields)}")
    kw: dict[str, Any] = {}
    nested = {
        "solver": SolverConfig,
        "vector": VectorConfig,
        "twist": TwistConfig,
        "intent": IntentConfig,
        "arm": ArmConfig,
        "command": CommandConfig,
        "weights": TwistWeights,
        "gate": GateConfig,
        "pinch": PinchConfig,
        "grip": GripConfig,
    }
    for k, v in data.items():
        if k in nested and dataclasses.is_dataclass(nested[k]) and k != "options":
            kw[k] = _build(nested[k], v, f"{where}.{k}" if where else k)
        elif k.startswith("T_"):
            T = np.asarray(v, dtype=float)
            if T.shape != (4, 4):
                raise ConfigError(f"{where}.{k} must be a 4x4 matrix")
            kw[k] = T
        else:
            default = fields[k].default
            if isinstance(default, bool) and not isinstance(v, bool):
                raise ConfigError(f"{where}.{k} must be true or false, got {v!r}")
            number = isinstance(default, (int, float)) and not isinstance(default, bool)
            if number and (not isinstance(v, (int, float)) or isinstance(v, bool)):
                raise ConfigError(f"{where}.{k} must be a number, got {v!r}")
            kw[k] = v
    try:
        return cls(**kw)
    except ConfigError as e:
        raise ConfigError(f"[{where or 'top'}]: {e}") from None
    except TypeError as e:
        raise ConfigError(f"[{where or 'top'}]: {e}") from None


def config_from_dict(data: dict[str, Any], source: str = "") -> RetargeterConfig:
    """Build a config from a parsed TOML table; errors name the bad key."""
    try:
        cfg = _build(RetargeterConfig, data, "")
    except ConfigError as e:
        raise ConfigError(f"config {source}: {e}" if source else str(e)) from None
    return dataclasses.replace(cfg, source=source)


def bundled_configs() -> list[str]:
    """Names of the configs shipped with DexTwist."""
    return sorted(p.stem for p in CONFIG_DIR.glob("*.toml"))


def load_config(name_or_path: str | os.PathLike) -> RetargeterConfig:
    """A bundled config by name (``allegro_right``) or a TOML file by path."""
    p = Path(name_or_path)
    if p.suffix != ".toml" and not p.exists():
        cand = CONFIG_DIR / f"{name_or_path}.toml"
        if not cand.is_file():
            raise ConfigError(
                f"unknown config {str(name_or_path)!r}: not a file, and bundled configs are "
                f"{bundled_configs()}"
            )
        p = cand
    return config_from_dict(load_toml(p), source=str(p))
