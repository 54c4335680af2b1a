"""Robot role files (``hand.toml``): which frames and joints play which role (docs/robot_description.md).

:func:`load_description` takes a bundled name (``allegro_right``) or a path to a role file and checks
every name it gives against the URDF, so a wrong entry fails at load time with its name in the message.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dextwist._toml import load_toml
from dextwist.errors import DexTwistError, RobotDescriptionError
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.validation import as_array, as_choice, as_number, describe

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
    "velocity_limit",
    "joints",
}
_JOINTS_KEYS = {"locked", "driven"}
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
    velocity_limit: float | dict[str, float] | None = None
    locked_joints: dict[str, float] = field(default_factory=dict)
    driven_joints: tuple[str, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)
    source: Path | None = None

    @property
    def tripod_joints(self) -> tuple[str, ...]:
        """Joint names of thumb, index and middle, in that order."""
        return tuple(j for r in TRIPOD for j in self.fingers[r].joints)


#: how far a unit vector's length or a rotation's R Rᵀ may be off (values written to 3 decimals)
ROUNDING_TOL = 2e-3


def _err(src: Path, msg: str) -> RobotDescriptionError:
    return RobotDescriptionError(f"role file {src}: {msg}")


def _resolve(name_or_path: str | os.PathLike) -> Path:
    """The role file of a bundled robot's name, else of a path (a role file, or a folder holding
    ``hand.toml``). A bundled name wins over a folder of the same name in the working directory:
    ``./NAME`` names the folder."""
    from dextwist.robots import bundled_robots, robot_dir

    p = Path(name_or_path)
    if isinstance(name_or_path, str) and name_or_path in bundled_robots():
        return robot_dir(name_or_path) / "hand.toml"
    if p.suffix == ".toml" or p.exists():
        if p.is_dir():
            p = p / "hand.toml"
        if not p.is_file():
            raise RobotDescriptionError(f"role file {p} does not exist")
        return p
    return robot_dir(str(name_or_path)) / "hand.toml"


def load_description(name_or_path: str | os.PathLike, *, check: bool = True) -> RobotDescription:
    """Load a role file by bundled robot name or by path; ``check`` validates it against the URDF."""
    src = _resolve(name_or_path)
    w = f"role file {src}"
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
    for key in ("name", "urdf", "palm_frame", "mount_frame", "description"):
        if key in raw and not isinstance(raw[key], str):
            raise _err(src, f"{key} must be a string, got {describe(raw[key])}")
    for key in ("fingers", "vector"):
        if not isinstance(raw[key], dict):
            raise _err(src, f"{key} must be a table ([{key}]), got {describe(raw[key])}")
    urdf = _urdf_path(src, raw["urdf"])
    hand = as_choice(
        raw.get("hand", "right"), "hand", ("right", "left"), error=RobotDescriptionError, where=w
    )
    normal = as_array(
        raw.get("palm_normal", [1.0, 0.0, 0.0]), "palm_normal", (3,), error=RobotDescriptionError, where=w
    )
    if not abs(np.linalg.norm(normal) - 1.0) <= ROUNDING_TOL:
        raise _err(
            src,
            f"palm_normal must be a unit 3-vector (length 1 within {ROUNDING_TOL:g}), got "
            f"{raw.get('palm_normal')} of length {np.linalg.norm(normal):.6g}",
        )
    normal = normal / np.linalg.norm(normal)  # (values written to 3 decimals)
    R = as_array(
        raw.get("R_operator_to_palm", np.eye(3).tolist()),
        "R_operator_to_palm",
        (3, 3),
        error=RobotDescriptionError,
        where=w,
    )
    off, det = float(np.abs(R @ R.T - np.eye(3)).max()), float(np.linalg.det(R))
    if not (off <= ROUNDING_TOL and det > 0):
        raise _err(
            src,
            f"R_operator_to_palm must be a 3x3 rotation matrix (R Rᵀ = I within {ROUNDING_TOL:g}, det +1), "
            f"got {R.tolist()}: max |R Rᵀ − I| = {off:.3g}, det {det:+.3g}"
            + (" (a reflection: a left hand's axes for a right hand, or the reverse?)" if det < 0 else ""),
        )
    U, _, Vt = np.linalg.svd(R)
    R = U @ Vt  # the nearest rotation (values written to 3 decimals)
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
        if not isinstance(spec["tip"], str):
            raise _err(src, f"fingers.{role}.tip must be a frame name (string), got {describe(spec['tip'])}")
        joints = spec["joints"]
        if not isinstance(joints, list) or not all(isinstance(j, str) for j in joints):
            raise _err(src, f"fingers.{role}.joints must be a list of joint names, got {describe(joints)}")
        fingers[role] = FingerRole(tip=spec["tip"], joints=tuple(joints))
    missing = [r for r in TRIPOD if r not in fingers]
    if missing:
        raise _err(src, f"the tripod needs fingers {missing}")
    vec = raw["vector"]
    bad = set(vec) - _VECTOR_KEYS
    if bad:
        raise _err(src, f"vector: unknown keys {sorted(bad)}; known keys: {sorted(_VECTOR_KEYS)}")
    vf = vec.get("fingers", [r for r in ROLES if r in fingers])
    if not isinstance(vf, list) or not all(isinstance(r, str) for r in vf):
        raise _err(src, f"vector.fingers must be a list of finger roles, got {describe(vf)}")
    vfingers = tuple(vf)
    for r in vfingers:
        if r not in fingers:
            raise _err(src, f"vector.fingers names {r!r}, which has no [fingers.{r}] entry")
    scaling = as_number(vec.get("scaling", 1.0), "vector.scaling", error=RobotDescriptionError, where=w)
    if not scaling > 0:
        raise _err(src, f"vector.scaling must be positive, got {scaling}")
    locked, driven = _joints_table(src, raw.get("joints", {}))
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
        velocity_limit=_velocity_limit(src, raw.get("velocity_limit")),
        locked_joints=locked,
        driven_joints=driven,
        extra={k: raw[k] for k in ("description",) if k in raw},
        source=src,
    )
    if check:
        _check_against_urdf(desc)
    return desc


DEX_URDF_ENV = "DEXTWIST_DEX_URDF"
DEX_URDF_REPO = "https://github.com/dexsuite/dex-urdf"


def dex_urdf_roots() -> list[Path]:
    """Where a ``dex-urdf:`` URDF is looked for: ``$DEXTWIST_DEX_URDF``, then the checkout the
    ``robot_descriptions`` package keeps in its cache (``~/.cache/robot_descriptions/dex-urdf``)."""
    roots = [Path(os.environ[DEX_URDF_ENV]).expanduser()] if os.environ.get(DEX_URDF_ENV) else []
    cache = Path(os.environ.get("ROBOT_DESCRIPTIONS_CACHE", "~/.cache/robot_descriptions")).expanduser()
    return [*roots, cache / "dex-urdf"]


def _urdf_path(src: Path, value: str) -> Path:
    """The role file's ``urdf``: relative to the role file, or ``dex-urdf:PATH`` inside a checkout of
    the dex-urdf collection (for hands whose description is not bundled)."""
    if value.startswith("dex-urdf:"):
        rel = value.split(":", 1)[1]
        for root in dex_urdf_roots():
            if (root / rel).is_file():
                return (root / rel).resolve()
        raise _err(
            src,
            f"the description {rel} is not bundled (its licence does not allow it) and was not found "
            f"under {[str(r) for r in dex_urdf_roots()]}; get it with `git clone {DEX_URDF_REPO}` "
            f"and `export {DEX_URDF_ENV}=/path/to/dex-urdf`, or copy this role file and set its urdf "
            "to the URDF's path",
        )
    urdf = (src.parent / value).resolve()
    if not urdf.is_file():
        raise _err(src, f"urdf {value!r} not found at {urdf}")
    return urdf


def _joints_table(src: Path, v: Any) -> tuple[dict[str, float], tuple[str, ...]]:
    """``[joints]``: ``locked = {name = value}`` (rad or m, held there) and ``driven = [names]`` (joints
    outside the fingers that the solvers may move; every other such joint stays at its neutral value)."""
    if not isinstance(v, dict):
        raise _err(src, "joints must be a table with 'locked' and/or 'driven'")
    bad = set(v) - _JOINTS_KEYS
    if bad:
        raise _err(src, f"joints: unknown keys {sorted(bad)}; known keys: {sorted(_JOINTS_KEYS)}")
    locked = v.get("locked", {})
    if not isinstance(locked, dict):
        raise _err(src, f"joints.locked must be a table name = value, got {locked!r}")
    out: dict[str, float] = {}
    for nm, x in locked.items():
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not np.isfinite(x):
            raise _err(src, f"joints.locked.{nm} must be a finite number (rad or m), got {x!r}")
        out[str(nm)] = float(x)
    driven = v.get("driven", [])
    if not isinstance(driven, list) or not all(isinstance(j, str) for j in driven):
        raise _err(src, f"joints.driven must be a list of joint names, got {driven!r}")
    both = sorted(set(out) & set(driven))
    if both:
        raise _err(src, f"joints {both} are both locked and driven")
    return out, tuple(driven)


def _motor_torque(src: Path, v: Any) -> float | None:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or v <= 0:
        raise _err(src, f"motor_torque must be a positive number (N·m), got {v!r}")
    return float(v)


def _velocity_limit(src: Path, v: Any) -> float | dict[str, float] | None:
    """``velocity_limit``: rad/s for every joint, or a table of joint name → rad/s (overrides the
    URDF's ``velocity``)."""
    if v is None:
        return None

    def positive(x: Any, key: str) -> float:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not x > 0:
            raise _err(src, f"{key} must be a positive number (rad/s), got {x!r}")
        return float(x)

    if isinstance(v, dict):
        return {str(j): positive(x, f"velocity_limit.{j}") for j, x in v.items()}
    return positive(v, "velocity_limit")


def _check_against_urdf(desc: RobotDescription) -> None:
    import pinocchio as pin

    src = desc.source
    try:
        model = pin.buildModelFromUrdf(str(desc.urdf))
    except Exception as e:  # pinocchio raises plain exceptions for broken URDFs
        raise _err(src, f"urdf {desc.urdf} does not load: {e}") from None
    fid = {f.name: i for i, f in enumerate(model.frames)}
    frames = set(fid)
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
        parent = model.frames[fid[f.tip]].parentJoint  # (a name may be a joint's and a body's frame)
        moved_by = {model.names[i] for i in model.supports[parent]}
        stray = [j for j in f.joints if j not in moved_by]
        if stray:
            raise _err(
                src,
                f"fingers.{role}.tip {f.tip!r} does not move with {stray} of fingers.{role}.joints: "
                "the tip of another finger, or a joint of another chain?",
            )
    tips = [f.tip for f in desc.fingers.values()]
    shared = sorted({t for t in tips if tips.count(t) > 1})
    if shared:
        raise _err(src, f"tip frames {shared} belong to more than one finger")
    for key, names in (("joints.locked", desc.locked_joints), ("joints.driven", desc.driven_joints)):
        for j in names:
            if j not in joints:
                raise _err(src, f"{key} names {j!r}, which is not a joint of {desc.urdf.name}")
    used = [j for f in desc.fingers.values() for j in f.joints]
    dup = sorted({j for j in used if used.count(j) > 1})
    if dup:
        raise _err(src, f"joints {dup} belong to more than one finger")
    for j in used:
        jm = model.joints[model.getJointId(j)]
        if jm.nq != 1:
            raise _err(src, f"joint {j!r} of {desc.urdf.name} is not a revolute or prismatic joint")
        lo, hi = float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise _err(
                src,
                f"joint {j!r} of {desc.urdf.name} has limits lower={lo!r} > upper={hi!r} (inverted or "
                "not finite): every command would leave them",
            )


def format_vector(v: np.ndarray) -> str:
    """A vector as a role file writes it (``[1, 0, 0]``; 3 significant digits)."""
    return "[" + ", ".join(f"{x:.3g}" for x in np.asarray(v).round(3) + 0.0) + "]"


def format_matrix(R: np.ndarray) -> str:
    """A matrix as a role file writes it, row by row."""
    return "[" + ", ".join(format_vector(r) for r in R) + "]"
