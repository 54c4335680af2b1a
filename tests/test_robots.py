"""The bundled robot descriptions (robots/): URDF kinematics against DESIGN.md §7, role files, PyBullet.

The URDFs are loaded directly with Pinocchio and PyBullet; the reference kinematics below is an
independent numpy chain of homogeneous transforms written straight from the §7 tables.
"""

from __future__ import annotations

import importlib.util
import itertools
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from dextwist.errors import RobotDescriptionError

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

pin = pytest.importorskip("pinocchio")

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


def _robots_module():
    import dextwist.robots as mod

    if not hasattr(mod, "bundled_robots"):
        # A stale editable install (made before robots/__init__.py existed) maps dextwist.robots to a
        # namespace package; load the module from the source tree instead.
        spec = importlib.util.spec_from_file_location(
            "dextwist.robots", ROBOTS / "__init__.py", submodule_search_locations=[str(ROBOTS)]
        )
        mod = importlib.util.module_from_spec(spec)
        sys.modules["dextwist.robots"] = mod
        spec.loader.exec_module(mod)
    return mod


robots = _robots_module()

HANDS = ["allegro_right", "allegro_left", "leap_right"]
M = np.diag([1.0, -1.0, 1.0])  # mirror through the palm's y = 0 plane


# ----------------------------------------------------------------------------- independent numpy chain
def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def hom(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rpy_matrix(*rpy)
    T[:3, 3] = xyz
    return T


def rot(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)
    return T


def chain(steps, q: dict[str, float], start: np.ndarray | None = None) -> np.ndarray:
    """steps: (joint name or None for a fixed offset, xyz, rpy, axis); returns the end pose."""
    T = np.eye(4) if start is None else start.copy()
    for name, xyz, rpy, axis in steps:
        T = T @ hom(xyz, rpy)
        if name is not None:
            T = T @ rot(axis, q.get(name, 0.0))
    return T


# DESIGN.md §7, Allegro right: (joint, xyz, rpy, axis, lower, upper); tips (sphere centre, surface) on z
X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
NX, NZ = (-1.0, 0.0, 0.0), (0.0, 0.0, -1.0)
_FINGER = [
    ((0, 0, 0.0164), Y, -0.196, 1.61),
    ((0, 0, 0.054), Y, -0.174, 1.709),
    ((0, 0, 0.0384), Y, -0.227, 1.618),
]


def _allegro_finger(first: int, base_xyz, base_rpy):
    rows = [(f"joint_{first}.0", base_xyz, base_rpy, Z, -0.47, 0.47)]
    rows += [
        (f"joint_{first + k + 1}.0", xyz, (0, 0, 0), ax, lo, hi)
        for k, (xyz, ax, lo, hi) in enumerate(_FINGER)
    ]
    return rows


ALLEGRO_RIGHT = {
    "index": (_allegro_finger(0, (0, 0.0435, -0.001542), (-0.08727, 0, 0)), 0.0267),
    "middle": (_allegro_finger(4, (0, 0, 0.0007), (0, 0, 0)), 0.0267),
    "ring": (_allegro_finger(8, (0, -0.0435, -0.001542), (0.08727, 0, 0)), 0.0267),
    "thumb": (
        [
            ("joint_12.0", (-0.0182, 0.019333, -0.045987), (0, -1.65806, -1.570796), NX, 0.263, 1.396),
            ("joint_13.0", (-0.027, 0.005, 0.0399), (0, 0, 0), Z, -0.105, 1.163),
            ("joint_14.0", (0, 0, 0.0177), (0, 0, 0), Y, -0.189, 1.644),
            ("joint_15.0", (0, 0, 0.0514), (0, 0, 0), Y, -0.162, 1.719),
        ],
        0.0423,
    ),
}
ALLEGRO_TIP_RADIUS = 0.012
ALLEGRO_CHECK = {  # §7 check values, q = 0, sphere-centre tips, palm frame
    "index": (0.0, 0.0553, 0.1334),
    "middle": (0.0, 0.0, 0.1362),
    "ring": (0.0, -0.0553, 0.1334),
    "thumb": (-0.0132, 0.1677, -0.0861),
}
ALLEGRO_CENTRE_FRAME = {
    "index": "link_3.0_tip",
    "middle": "link_7.0_tip",
    "ring": "link_11.0_tip",
    "thumb": "link_15.0_tip",
}


def allegro_right_tip(finger: str, q: dict[str, float], surface: bool = False) -> np.ndarray:
    rows, tip = ALLEGRO_RIGHT[finger]
    steps = [(n, xyz, rpy, ax) for n, xyz, rpy, ax, _, _ in rows]
    steps.append((None, (0, 0, tip + (ALLEGRO_TIP_RADIUS if surface else 0.0)), (0, 0, 0), None))
    return chain(steps, q)


H = 1.57079
# DESIGN.md §7, LEAP right: joint → (xyz, rpy, lower, upper), all axes −z of the child
_LEAP_REST = [
    ((-0.0122, 0.0381, 0.0145), (-H, 0, H), -1.047, 1.047),
    ((0.015, 0.0143, -0.013), (H, -H, 0), -0.506, 1.885),
]


def _leap_finger(names, mcp_xyz, dip_tip_y):
    flex, side, pip, dip = names
    return [
        (flex, mcp_xyz, (H, H, 0), -0.314, 2.23),
        (side, *_LEAP_REST[0]),
        (pip, *_LEAP_REST[1]),
        (dip, (0, dip_tip_y, 0.0002), (0, 0, 0), -0.366, 2.042),
    ]


LEAP_RIGHT = {
    "index": (_leap_finger(["1", "0", "2", "3"], (-0.0070, 0.0230, -0.0187), -0.0361), (0, -0.048, 0.015)),
    "middle": (_leap_finger(["5", "4", "6", "7"], (-0.0071, -0.0224, -0.0187), -0.0361), (0, -0.048, 0.015)),
    "ring": (
        _leap_finger(["9", "8", "10", "11"], (-0.00709, -0.0678, -0.0187), -0.03609),
        (0, -0.048, 0.015),
    ),
    "thumb": (
        [
            ("12", (-0.0693, -0.0012, -0.0216), (0, H, 0), -0.349, 2.094),
            ("13", (0, 0.0143, -0.013), (H, -H, 0), -0.47, 2.443),
            ("14", (0, 0.0145, -0.017), (-H, 0, 0), -1.20, 1.90),
            ("15", (0, 0.0466, 0.0002), (0, 0, 3.14159), -1.34, 1.88),
        ],
        (0, -0.06, -0.015),
    ),
}
LEAP_BASE_TO_PALM_LOWER = hom((0, 0.038, 0.098), (0, -H, 0))


def leap_tip_in_base(finger: str, q: dict[str, float]) -> np.ndarray:
    rows, tip = LEAP_RIGHT[finger]
    steps = [(n, xyz, rpy, NZ) for n, xyz, rpy, _, _ in rows] + [(None, tip, (0, 0, 0), None)]
    return chain(steps, q, start=LEAP_BASE_TO_PALM_LOWER)


def limits_of(table) -> dict[str, tuple[float, float]]:
    return {row[0]: (row[-2], row[-1]) for rows, _ in table.values() for row in rows}


ALLEGRO_LIMITS = limits_of(ALLEGRO_RIGHT)
LEAP_LIMITS = limits_of(LEAP_RIGHT)


def random_q(limits: dict[str, tuple[float, float]], rng) -> dict[str, float]:
    return {n: float(rng.uniform(lo, hi)) for n, (lo, hi) in limits.items()}


# ------------------------------------------------------------------------------------ Pinocchio helpers
def role(name: str) -> dict:
    return tomllib.loads((ROBOTS / name / "hand.toml").read_text(encoding="utf-8"))


_MODELS: dict[str, tuple] = {}


def model(name: str):
    if name not in _MODELS:
        m = pin.buildModelFromUrdf(str(ROBOTS / name / role(name)["urdf"]))
        _MODELS[name] = (m, m.createData())
    return _MODELS[name]


def poses(name: str, q: dict[str, float], frames: list[str], relative_to: str | None = None) -> dict:
    """Frame poses (4×4) at the joint angles q (by joint name; missing joints at 0)."""
    m, d = model(name)
    qv = np.zeros(m.nq)
    for jname, value in q.items():
        qv[m.idx_qs[m.getJointId(jname)]] = value
    pin.framesForwardKinematics(m, d, qv)
    ref = d.oMf[m.getFrameId(relative_to, pin.BODY)] if relative_to else pin.SE3.Identity()
    return {f: (ref.actInv(d.oMf[m.getFrameId(f, pin.BODY)])).homogeneous for f in frames}


# ----------------------------------------------------------------------------------------------- tests
def test_bundled_robots_and_robot_dir():
    names = robots.bundled_robots()
    assert set(HANDS) <= set(names)
    assert names == sorted(names)
    for name in HANDS:
        d = robots.robot_dir(name)
        assert d.is_dir() and (d / "hand.toml").is_file()
    with pytest.raises(RobotDescriptionError, match="allegro_right"):
        robots.robot_dir("no_such_hand")


def test_allegro_right_check_values_at_zero():
    frames = list(ALLEGRO_CENTRE_FRAME.values())
    got = poses("allegro_right", {}, frames, relative_to="palm")
    for finger, frame in ALLEGRO_CENTRE_FRAME.items():
        np.testing.assert_allclose(got[frame][:3, 3], ALLEGRO_CHECK[finger], atol=5e-4)
        # the reference chain agrees with the check values too
        np.testing.assert_allclose(allegro_right_tip(finger, {})[:3, 3], ALLEGRO_CHECK[finger], atol=5e-4)


def test_allegro_right_matches_numpy_chain():
    rng = np.random.default_rng(0)
    cf = role("allegro_right")["fingers"]
    for _ in range(5):
        q = random_q(ALLEGRO_LIMITS, rng)
        surface = [f"{f}_tip" for f in ALLEGRO_RIGHT]
        frames = list(ALLEGRO_CENTRE_FRAME.values()) + surface
        got = poses("allegro_right", q, frames, relative_to="palm")
        for finger in ALLEGRO_RIGHT:
            np.testing.assert_allclose(
                got[ALLEGRO_CENTRE_FRAME[finger]], allegro_right_tip(finger, q), atol=1e-9
            )
            np.testing.assert_allclose(
                got[f"{finger}_tip"], allegro_right_tip(finger, q, surface=True), atol=1e-9
            )
            # the role file's tips are the sphere centres
            assert cf[finger]["tip"] == ALLEGRO_CENTRE_FRAME[finger]


@pytest.mark.parametrize("name", ["allegro_right", "allegro_left"])
def test_allegro_wrist_below_palm(name):
    T = poses(name, {}, ["wrist"], relative_to="palm")["wrist"]
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(T[:3, 3], [0.0, 0.0, -0.095], atol=1e-12)
    m, _ = model(name)
    assert m.frames[m.getFrameId("palm", pin.BODY)].parentJoint == 0  # rigidly on the root


def test_allegro_left_mirrors_right():
    """Left tips at q_L are the right tips at q_R mirrored through the palm's y = 0 plane (M = diag(1,-1,1)).

    The left thumb frames are M R M of the right ones. A right joint turning by θ about its link-frame axis
    a turns the world by θ about R a; the mirror image of that motion turns by −θ about M R a = R_L (M a),
    i.e. by +θ about −M a in the left link frame. So a left joint keeps the right joint's angle when its
    axis is −M a, and needs the negated angle when its axis is M a:
    - thumb: left axes +x (12; right −x), −z (13; right +z), +y (14, 15; right +y) are all −M a, so the
      thumb angles are EQUAL (checked below too: negating any one thumb angle breaks the mirror);
    - fingers: flexions about y keep their angles (−M y = y); the abduction axis z equals M z on both
      hands, so q_L(abduction) = −q_R(abduction).
    Fingers pair by role: right index 0–3 ↔ left index 8–11, middle ↔ middle, right ring 8–11 ↔ left 0–3.
    """
    rng = np.random.default_rng(1)
    pairs = {"index": (0, 8), "middle": (4, 4), "ring": (8, 0), "thumb": (12, 12)}
    left_roles, right_roles = role("allegro_left")["fingers"], role("allegro_right")["fingers"]
    for _ in range(5):
        q_r = random_q(ALLEGRO_LIMITS, rng)
        q_l = {}
        for finger, (r0, l0) in pairs.items():
            for k in range(4):
                sign = -1.0 if (finger != "thumb" and k == 0) else 1.0
                q_l[f"joint_{l0 + k}.0"] = sign * q_r[f"joint_{r0 + k}.0"]
        right = poses(
            "allegro_right",
            q_r,
            [f"link_{i}.0_tip" for i in (3, 7, 11, 15)] + [v["tip"] for v in right_roles.values()],
            relative_to="palm",
        )
        left = poses(
            "allegro_left",
            q_l,
            [f"link_{i}.0_tip" for i in (3, 7, 11, 15)] + [v["tip"] for v in left_roles.values()],
            relative_to="palm",
        )
        for finger, (r0, l0) in pairs.items():
            for fr, fl in (
                (f"link_{r0 + 3}.0_tip", f"link_{l0 + 3}.0_tip"),
                (right_roles[finger]["tip"], left_roles[finger]["tip"]),
            ):
                np.testing.assert_allclose(left[fl][:3, 3], M @ right[fr][:3, 3], atol=1e-9)
                np.testing.assert_allclose(left[fl][:3, :3], M @ right[fr][:3, :3] @ M, atol=1e-9)
    # the thumb needs equal angles: negating any one thumb joint breaks the mirror
    q_r = {"joint_12.0": 0.8, "joint_13.0": 0.5, "joint_14.0": 0.7, "joint_15.0": 0.6}
    target = M @ poses("allegro_right", q_r, ["thumb_tip"], "palm")["thumb_tip"][:3, 3]
    for j in q_r:
        q_l = dict(q_r)
        q_l[j] = -q_r[j]
        got = poses("allegro_left", q_l, ["thumb_tip"], "palm")["thumb_tip"][:3, 3]
        assert np.linalg.norm(got - target) > 5e-3


def test_leap_matches_numpy_chain():
    rng = np.random.default_rng(2)
    # the public description's tip heads (the role file's tips are the sphere centres behind them)
    tips = {f: f"{f}_tip_head" for f in LEAP_RIGHT}
    for i in range(6):
        q = {} if i == 0 else random_q(LEAP_LIMITS, rng)
        got = poses("leap_right", q, [*tips.values(), *(f"{f}_tip_centre" for f in tips)], "base")
        for finger, frame in tips.items():
            np.testing.assert_allclose(got[frame], leap_tip_in_base(finger, q), atol=1e-9)
            # the role file's tip: the fingertip sphere's centre, 9 mm behind the head along the link
            head, centre = got[frame][:3, 3], got[f"{finger}_tip_centre"][:3, 3]
            assert np.linalg.norm(head - centre) == pytest.approx(0.009, abs=1e-9)
    # the added palm frame: 0.098 m above base on its z axis, axes parallel to base
    T = poses("leap_right", {}, ["palm"], relative_to="base")["palm"]
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-9)
    np.testing.assert_allclose(T[:3, 3], [0.0, 0.0, 0.098], atol=1e-9)


def _tips_in_palm(name: str, q: dict[str, float]) -> dict[str, np.ndarray]:
    r = role(name)
    frames = {f: v["tip"] for f, v in r["fingers"].items()}
    got = poses(name, q, list(frames.values()), relative_to=r["palm_frame"])
    return {f: got[frame][:3, 3] for f, frame in frames.items()}


@pytest.mark.parametrize("name", HANDS)
def test_palm_normal_and_operator_rotation_conventions(name):
    """{O}: x_O palm-side normal, z_O toward the fingers, y_O toward the thumb on a right hand and away
    from it on a left hand (§3.2). Check that R_operator_to_palm and palm_normal say the same on the robot."""
    r = role(name)
    R = np.asarray(r["R_operator_to_palm"], float)
    n = np.asarray(r["palm_normal"], float)
    x_o, y_o, z_o = R[:, 0], R[:, 1], R[:, 2]
    assert float(n @ x_o) > 0.999  # the palm normal is {O}'s palm-side normal
    tips = _tips_in_palm(name, {})
    assert float(tips["middle"] @ z_o) > 0.08  # fingers point along z_O
    # curling a finger (all its joints +0.3 rad) moves the tip toward the palm normal
    for finger in ("index", "middle", "ring"):
        q = dict.fromkeys(r["fingers"][finger]["joints"], 0.3)
        assert float((_tips_in_palm(name, q)[finger] - tips[finger]) @ n) > 0.01
    side = 1.0 if r["hand"] == "right" else -1.0  # y_O toward the thumb (right) / away from it (left)
    assert side * float((tips["thumb"] - tips["middle"]) @ y_o) > 0.05
    assert side * float((tips["index"] - tips["ring"]) @ y_o) > 0.05


def _operator_frame(wrist, index_knuckle, middle_knuckle, hand: str) -> np.ndarray:
    """§3.2 operator frame {O} as columns [x_O y_O z_O] in the input coordinates."""
    u_i, u_m = index_knuckle - wrist, middle_knuckle - wrist
    x = np.cross(u_i, u_m) if hand == "right" else np.cross(u_m, u_i)
    x /= np.linalg.norm(x)
    z = u_m - x * (x @ u_m)
    z /= np.linalg.norm(z)
    return np.column_stack([x, np.cross(z, x), z])


def test_left_operator_mapping():
    """A right human hand and its mirror image (a left hand), each mapped into its robot palm frame with its
    role file's R_operator_to_palm, give mirror-image vectors: the left-hand identity is right."""
    rng = np.random.default_rng(3)
    # a right hand in roughly {O}-like coordinates (fingers +z, palm side +x, thumb +y), metres
    hand = {
        "wrist": np.zeros(3),
        "index_knuckle": np.array([0.0, 0.025, 0.09]),
        "middle_knuckle": np.array([0.0, 0.0, 0.095]),
        "thumb": np.array([0.04, 0.09, 0.06]),
        "index": np.array([0.01, 0.03, 0.17]),
        "middle": np.array([0.01, 0.0, 0.18]),
        "ring": np.array([0.01, -0.025, 0.17]),
    }
    R_right = np.asarray(role("allegro_right")["R_operator_to_palm"], float)
    R_left = np.asarray(role("allegro_left")["R_operator_to_palm"], float)
    for _ in range(5):
        A, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        A *= np.sign(np.linalg.det(A))  # a rotation: the hand somewhere in the world
        t = rng.normal(size=3)
        W = np.diag([-1.0, 1.0, 1.0]) @ A  # a world mirror: right hand → left hand
        right = {k: A @ v + t for k, v in hand.items()}
        left = {k: W @ v + t for k, v in hand.items()}
        O_r = _operator_frame(right["wrist"], right["index_knuckle"], right["middle_knuckle"], "right")
        O_l = _operator_frame(left["wrist"], left["index_knuckle"], left["middle_knuckle"], "left")
        for finger in ("thumb", "index", "middle", "ring"):
            v_r = R_right @ O_r.T @ (right[finger] - right["wrist"])
            v_l = R_left @ O_l.T @ (left[finger] - left["wrist"])
            np.testing.assert_allclose(v_l, M @ v_r, atol=1e-12)
        v_thumb_l = R_left @ O_l.T @ (left["thumb"] - left["wrist"])
        assert v_thumb_l[1] < 0 and v_thumb_l[0] > 0  # left robot thumb side (−y), palm side (+x)


@pytest.mark.parametrize("name", HANDS)
def test_role_file_names_exist_and_chains_are_ordered(name):
    r = role(name)
    assert r["name"] == name and r["hand"] in ("left", "right")
    assert (ROBOTS / name / r["urdf"]).is_file()
    m, _ = model(name)
    for key in ("palm_frame", "mount_frame"):
        assert m.existFrame(r[key], pin.BODY), r[key]
    assert m.existFrame(r["vector"]["origin_frame"], pin.BODY)
    assert set(r["vector"]["fingers"]) <= set(r["fingers"])
    assert float(r["vector"]["scaling"]) == pytest.approx(1.6)
    assert {"thumb", "index", "middle", "ring"} <= set(r["fingers"])
    joint_ids = {}
    for finger, spec in r["fingers"].items():
        assert m.existFrame(spec["tip"], pin.BODY), spec["tip"]
        ids = []
        for j in spec["joints"]:
            assert m.existJointName(j), j
            ids.append(m.getJointId(j))
        joint_ids[finger] = ids
        assert m.parents[ids[0]] == 0  # the first joint hangs from the palm
        for a, b in itertools.pairwise(ids):
            assert m.parents[b] == a, (finger, spec["joints"])
        assert m.frames[m.getFrameId(spec["tip"], pin.BODY)].parentJoint == ids[-1]
    all_ids = [i for ids in joint_ids.values() for i in ids]
    assert len(all_ids) == len(set(all_ids)) == m.nq == 16
    n = np.asarray(r["palm_normal"], float)
    assert n.shape == (3,) and abs(np.linalg.norm(n) - 1.0) < 1e-9
    R = np.asarray(r["R_operator_to_palm"], float)
    assert R.shape == (3, 3)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-9)
    assert np.linalg.det(R) == pytest.approx(1.0)


@pytest.mark.parametrize("name", HANDS)
def test_urdf_inertias_are_physical(name):
    root = ET.parse(ROBOTS / name / f"{name}.urdf").getroot()
    total = 0.0
    for link in root.iter("link"):
        mass = float(link.find("inertial/mass").get("value"))
        assert mass > 0, link.get("name")
        total += mass
        a = link.find("inertial/inertia").attrib
        I = np.array(
            [[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]],
            float,
        )
        ev = np.linalg.eigvalsh(I)
        assert ev.min() > 0, link.get("name")
        assert ev[0] + ev[1] >= ev[2] * (1 - 1e-9), link.get("name")  # triangle inequality
    if name.startswith("allegro"):
        assert total == pytest.approx(0.95, abs=0.02)
        palm = next(x for x in root.iter("link") if x.get("name") == "palm")
        assert float(palm.find("inertial/mass").get("value")) == pytest.approx(0.415)


@pytest.fixture(scope="module")
def bullet():
    pb = pytest.importorskip("pybullet")
    cid = pb.connect(pb.DIRECT)
    yield pb, cid
    pb.disconnect(cid)


@pytest.mark.parametrize("name", HANDS)
def test_pybullet_loads(bullet, name):
    pb, cid = bullet
    path = str(ROBOTS / name / f"{name}.urdf")
    # masses: load with a free base (PyBullet reports a fixed base's mass as 0)
    free = pb.loadURDF(path, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
    n_links = pb.getNumJoints(free, physicsClientId=cid)
    for link in range(-1, n_links):
        assert pb.getDynamicsInfo(free, link, physicsClientId=cid)[0] > 0, link
    pb.removeBody(free, physicsClientId=cid)
    body = pb.loadURDF(path, useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
    limits = ALLEGRO_LIMITS if name.startswith("allegro") else LEAP_LIMITS
    found = {}
    for j in range(pb.getNumJoints(body, physicsClientId=cid)):
        info = pb.getJointInfo(body, j, physicsClientId=cid)
        if info[2] == pb.JOINT_REVOLUTE:
            found[info[1].decode()] = (info[8], info[9])
        else:
            assert info[2] == pb.JOINT_FIXED
    assert set(found) == set(limits)
    for jname, (lo, hi) in limits.items():
        assert found[jname] == pytest.approx((lo, hi), abs=1e-9), jname
    # a short simulation step with gravity stays finite
    pb.setGravity(0, 0, -9.81, physicsClientId=cid)
    for _ in range(10):
        pb.stepSimulation(physicsClientId=cid)
    states = pb.getJointStates(
        body, list(range(pb.getNumJoints(body, physicsClientId=cid))), physicsClientId=cid
    )
    assert all(np.isfinite(s[0]) for s in states)
    pb.removeBody(body, physicsClientId=cid)


def test_a_bundled_name_wins_over_a_folder_of_that_name(tmp_path, monkeypatch):
    import shutil

    from dextwist.robot import load_description
    from dextwist.robots import robot_dir

    local = tmp_path / "leap_right"
    shutil.copytree(robot_dir("leap_right"), local)
    (local / "hand.toml").write_text(
        (local / "hand.toml").read_text().replace('name = "leap_right"', 'name = "mine"')
    )
    monkeypatch.chdir(tmp_path)
    assert load_description("leap_right").source == robot_dir("leap_right") / "hand.toml"
    assert load_description("./leap_right").name == "mine"
