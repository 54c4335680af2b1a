"""Robot role files (``hand.toml``): which frames and joints play which role (docs/robot_description.md).

:func:`load_description` takes a bundled name (``allegro_right``) or a path to a role file and checks
every name it gives against the URDF, so a wrong entry fails at load time with its name in the message.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dextwist._toml import load_toml
from dextwist.errors import DexTwistError, RobotDescriptionError
from dextwist.geometry.tripod import TRIPOD_ROLES

ROLES = ("thumb", "index", "middle", "ring", "little")
TRIPOD = TRIPOD_ROLES  # the roles of the tripod, defined once in dextwist.geometry.tripod

_TOP_KEYS = {
    "name",
    "urdf",
    "hand",
    "palm_frame",
    "palm_normal",
    "R_operator_to_palm",
    "mount_frame",
    "vector",
    "fingers",
    "description",
    "motor_torque",
}
_VECTOR_KEYS = {"origin_frame", "fingers", "scaling"}
_FINGER_KEYS = {"tip", "joints"}


@dataclass(frozen=True)
class FingerRole:
    """One finger: its tip frame and its joints in chain order from the palm outward."""

    tip: str
    joints: tuple[str, ...]


@dataclass(frozen=True)
class RobotDescription:
    """A robot hand: URDF path plus the roles of its frames and joints."""

    name: str
    urdf: Path
    hand: str
    palm_frame: str
    palm_normal: np.ndarray
    R_operator_to_palm: np.ndarray
    mount_frame: str
    vector_origin: str
    vector_fingers: tuple[str, ...]
    vector_scaling: float
    fingers: dict[str, FingerRole]
    motor_torque: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    source: Path | None = None

    @property
    def tripod_joints(self) -> tuple[str, ...]:
        """Joint names of thumb, index and middle, in that order."""
        return tuple(j for r in TRIPOD for j in self.fingers[r].joints)


def _err(src: Path, msg: str) -> RobotDescriptionError:
    return RobotDescriptionError(f"role file {src}: {msg}")


def _resolve(name_or_path: str | os.PathLike) -> Path:
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if p.is_dir():
            p = p / "hand.toml"
        if not p.is_file():
            raise RobotDescriptionError(f"role file {p} does not exist")
        return p
    from dextwist.robots import robot_dir

    return robot_dir(str(name_or_path)) / "hand.toml"


def load_description(name_or_path: str | os.PathLike, *, check: bool = True) -> RobotDescription:
    """Load a role file by bundled robot name or by path; ``check`` validates it against the URDF."""
    src = _resolve(name_or_path)
    try:
        raw = load_toml(src)
    except DexTwistError as e:
        raise RobotDescriptionError(str(e)) from None
    unknown = set(raw) - _TOP_KEYS
    if unknown:
        raise _err(src, f"unknown keys {sorted(unknown)}; known keys: {sorted(_TOP_KEYS)}")
    for key in ("name", "urdf", "palm_frame", "fingers", "vector"):
        if key not in raw:
            raise _err(src, f"missing required key {key!r}")
    urdf = (src.parent / raw["urdf"]).resolve()
    if not urdf.is_file():
        raise _err(src, f"urdf {raw['urdf']!r} not found at {urdf}")
    hand = raw.get("hand", "right")
    if hand not in ("right", "left"):
        raise _err(src, f"hand must be 'right' or 'left', got {hand!r}")
    normal = np.asarray(raw.get("palm_normal", [1.0, 0.0, 0.0]), dtype=float)
    if normal.shape != (3,) or abs(np.linalg.norm(normal) - 1.0) > 1e-6:
        raise _err(src, f"palm_normal must be a unit 3-vector, got {raw.get('palm_normal')}")
    R = np.asarray(raw.get("R_operator_to_palm", np.eye(3).tolist()), dtype=float)
    if R.shape != (3, 3) or np.abs(R @ R.T - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
        raise _err(src, "R_operator_to_palm must be a 3x3 rotation matrix")
    fingers: dict[str, FingerRole] = {}
    for role, spec in raw["fingers"].items():
        if role not in ROLES:
            raise _err(src, f"unknown finger role {role!r}; roles are {ROLES}")
        if not isinstance(spec, dict):
            raise _err(src, f"fingers.{role} must be a table with 'tip' and 'joints'")
        bad = set(spec) - _FINGER_KEYS
        if bad:
            raise _err(src, f"fingers.{role}: unknown keys {sorted(bad)}")
        if "tip" not in spec:
            raise _err(src, f"fingers.{role} has no 'tip' frame")
        if not spec.get("joints"):
            raise _err(src, f"fingers.{role} has no 'joints'")
        fingers[role] = FingerRole(tip=str(spec["tip"]), joints=tuple(str(j) for j in spec["joints"]))
    missing = [r for r in TRIPOD if r not in fingers]
    if missing:
        raise _err(src, f"the tripod needs fingers {missing}")
    vec = raw["vector"]
    bad = set(vec) - _VECTOR_KEYS
    if bad:
        raise _err(src, f"vector: unknown keys {sorted(bad)}; known keys: {sorted(_VECTOR_KEYS)}")
    vfingers = tuple(vec.get("fingers", [r for r in ROLES if r in fingers]))
    for r in vfingers:
        if r not in fingers:
            raise _err(src, f"vector.fingers names {r!r}, which has no [fingers.{r}] entry")
    scaling = float(vec.get("scaling", 1.0))
    if not scaling > 0:
        raise _err(src, f"vector.scaling must be positive, got {scaling}")
    desc = RobotDescription(
        name=str(raw["name"]),
        urdf=urdf,
        hand=hand,
        palm_frame=str(raw["palm_frame"]),
        palm_normal=normal,
        R_operator_to_palm=R,
        mount_frame=str(raw.get("mount_frame", raw["palm_frame"])),
        vector_origin=str(vec.get("origin_frame", raw["palm_frame"])),
        vector_fingers=vfingers,
        vector_scaling=scaling,
        fingers=fingers,
        motor_torque=_motor_torque(src, raw.get("motor_torque")),
        extra={k: raw[k] for k in ("description",) if k in raw},
        source=src,
    )
    if check:
        _check_against_urdf(desc)
    return desc


def _motor_torque(src: Path, v: Any) -> float | None:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or v <= 0:
        raise _err(src, f"motor_torque must be a positive number (N·m), got {v!r}")
    return float(v)


def _check_against_urdf(desc: RobotDescription) -> None:
    import pinocchio as pin

    src = desc.source
    try:
        model = pin.buildModelFromUrdf(str(desc.urdf))
    except Exception as e:  # pinocchio raises plain exceptions for broken URDFs
        raise _err(src, f"urdf {desc.urdf} does not load: {e}") from None
    frames = {f.name for f in model.frames}
    joints = set(model.names[1:])
    for key, frame in (
        ("palm_frame", desc.palm_frame),
        ("mount_frame", desc.mount_frame),
        ("vector.origin_frame", desc.vector_origin),
    ):
        if frame not in frames:
            raise _err(src, f"{key} {frame!r} is not a frame of {desc.urdf.name}")
    for role, f in desc.fingers.items():
        if f.tip not in frames:
            raise _err(src, f"fingers.{role}.tip {f.tip!r} is not a frame of {desc.urdf.name}")
        for j in f.joints:
            if j not in joints:
                raise _err(
                    src, f"fingers.{role}.joints names {j!r}, which is not a joint of {desc.urdf.name}"
                )
    used = [j for f in desc.fingers.values() for j in f.joints]
    dup = sorted({j for j in used if used.count(j) > 1})
    if dup:
        raise _err(src, f"joints {dup} belong to more than one finger")
