"""Mimic joints, locked joints and the role file's convention checks (issue 18, parts 1-3).

The test hand is examples/my_hand: three fingers whose distal joints are URDF mimic joints, and a
camera joint that belongs to no finger (locked at 0.2 rad by the role file).
"""

import shutil
from pathlib import Path

import numpy as np
import pytest
from _helpers import fd_jacobian

from dextwist import Retargeter, synth
from dextwist.cli.main import main
from dextwist.errors import RobotDescriptionError
from dextwist.pipeline.config import SolverConfig
from dextwist.robot import RobotHand, load_description
from dextwist.robot.conventions import check_conventions

MY_HAND = Path(__file__).resolve().parents[1] / "examples" / "my_hand"
ROLES = ["thumb", "index", "middle"]


@pytest.fixture(scope="module")
def my_hand() -> RobotHand:
    return RobotHand.load(MY_HAND / "hand.toml")


def _copy(tmp_path: Path) -> Path:
    dst = tmp_path / "my_hand"
    shutil.copytree(MY_HAND, dst)
    return dst / "hand.toml"


def _relations(hand: RobotHand, Q: np.ndarray) -> float:
    """Largest |q_m − (a q_p + b)| over frames and mimic joints (rad)."""
    return max(
        float(np.abs(Q[:, m.index] - (m.multiplier * Q[:, m.primary] + m.offset)).max()) for m in hand.mimic
    )


def test_mimic_relations_read_from_the_urdf(my_hand):
    names = my_hand.joint_names
    rel = {m.name: (names[m.primary], m.multiplier, m.offset) for m in my_hand.mimic}
    assert rel == {
        "index_distal_joint": ("index_flex", 0.9, 0.1),
        "middle_distal_joint": ("middle_flex", 1.1, 0.0),
        "thumb_distal_joint": ("thumb_flex", 0.8, 0.0),
    }
    assert set(my_hand.driven_names) == {"index_flex", "middle_flex", "thumb_rotate", "thumb_flex"}
    # the solvers' joint subsets hold only driven joints
    assert [names[i] for i in my_hand.finger_joints(["index"])] == ["index_flex"]


def test_primary_limits_keep_the_mimic_joint_inside_its_own(my_hand):
    i = my_hand.joint_names.index("index_flex")
    # index_distal = 0.9 q + 0.1 in [0, 1.5]  ->  q in [-0.111, 1.556], inside the URDF's [-0.2, 1.6]
    assert my_hand.q_lower[i] == pytest.approx(-0.1 / 0.9)
    assert my_hand.q_upper[i] == pytest.approx(1.4 / 0.9)
    q = my_hand.clip(np.full(my_hand.n, 5.0))
    assert _relations(my_hand, q[None]) < 1e-12
    urdf = my_hand.model
    assert np.all(q <= urdf.upperPositionLimit + 1e-12) and np.all(q >= urdf.lowerPositionLimit - 1e-12)


def test_kinematics_follow_the_coupling(my_hand, rng):
    q = my_hand.clip(rng.uniform(my_hand.q_lower, my_hand.q_upper))
    wrong = q.copy()
    wrong[[m.index for m in my_hand.mimic]] += 0.7  # stale mimic entries are ignored
    wrong[0] = -0.4  # and so is a value of the locked joint
    np.testing.assert_allclose(my_hand.tips_in_palm(wrong, ROLES), my_hand.tips_in_palm(q, ROLES))
    _, J = my_hand.tips_jacobian(q, ROLES)
    # the Jacobian is that of the coupled map q -> tips: zero columns for coupled joints
    Jfd = fd_jacobian(lambda x: my_hand.tips_in_palm(x, ROLES).ravel(), q)
    np.testing.assert_allclose(J.reshape(-1, my_hand.n), Jfd, atol=1e-6)
    assert np.all(J[:, :, ~my_hand.driven] == 0.0)


def test_symbolic_kinematics_follow_the_coupling(my_hand, rng):
    ca = pytest.importorskip("casadi")
    from dextwist.robot.symbolic import hand_kinematics

    fids = [my_hand.tip_fids[r] for r in ROLES]
    f = hand_kinematics(my_hand).function(fids)
    x = ca.SX.sym("q", my_hand.n)
    fj = ca.Function("j", [x], [ca.jacobian(ca.vec(f(x)), x)])
    for _ in range(3):
        q = rng.uniform(my_hand.q_lower, my_hand.q_upper)  # not completed: the graph completes it
        np.testing.assert_allclose(np.array(f(q)).T, my_hand.tips_in_palm(q, ROLES), atol=1e-12)
        _, J = my_hand.tips_jacobian(q, ROLES)
        Js = np.array(fj(q)).reshape(3, 3, my_hand.n, order="F")  # (xyz, tip, n)
        np.testing.assert_allclose(Js.transpose(1, 0, 2), J, atol=1e-10)


@pytest.mark.parametrize("solver", ["gn_qp", "casadi"])
def test_retargeted_frames_satisfy_the_mimic_relations(my_hand, solver):
    if solver == "casadi":
        pytest.importorskip("casadi")
    rt = Retargeter.from_config("default", robot=str(MY_HAND / "hand.toml"), solver=SolverConfig(solver))
    rec = synth.standard_suite("twist", n=1, hands=("right",))[0]
    Q = np.array([rt.step(f).q for f in rec])
    hand = rt.hand
    assert Q.shape == (len(rec), hand.n) and np.all(np.isfinite(Q))
    assert _relations(hand, Q) < 1e-6
    assert np.all(Q[:, hand.joint_names.index("camera_tilt")] == 0.2)  # locked
    assert np.all(hand.q_lower - 1e-12 <= Q) and np.all(hand.q_upper + 1e-12 >= Q)
    assert np.ptp(Q[:, hand.driven_index], axis=0).min() > 0.05  # the driven joints do move
    assert hand.expand(Q[5, hand.driven_index]) == pytest.approx(Q[5])


def test_joints_not_in_a_finger_stay_put_unless_driven(tmp_path):
    toml = _copy(tmp_path)
    text = toml.read_text().replace("locked = { camera_tilt = 0.2 }", "")
    toml.write_text(text)
    hand = RobotHand.load(toml)
    assert "camera_tilt" not in hand.driven_names and hand.neutral()[0] == 0.0
    toml.write_text(text + '\ndriven = ["camera_tilt"]\n')
    assert "camera_tilt" in RobotHand.load(toml).driven_names


def test_a_locked_finger_joint_is_not_driven(tmp_path):
    toml = _copy(tmp_path)
    toml.write_text(toml.read_text().replace("camera_tilt = 0.2", "camera_tilt = 0.2, thumb_rotate = 0.5"))
    hand = RobotHand.load(toml)
    i = hand.joint_names.index("thumb_rotate")
    assert not hand.driven[i] and hand.clip(np.zeros(hand.n))[i] == 0.5
    assert i not in hand.finger_joints(["thumb"])


@pytest.mark.parametrize(
    "new,msg",
    [
        ("camera_tilt = 0.9", r"joints.locked camera_tilt = 0.9 is outside its limits"),
        ("camera_tlit = 0.2", r"joints.locked names 'camera_tlit'"),
        ('camera_tilt = "up"', r"joints.locked.camera_tilt must be a finite number"),
    ],
)
def test_bad_joint_entries_name_the_field(tmp_path, new, msg):
    toml = _copy(tmp_path)
    toml.write_text(toml.read_text().replace("camera_tilt = 0.2", new))
    with pytest.raises(RobotDescriptionError, match=msg):
        RobotHand.load(toml)


def test_an_external_description_says_how_to_get_it(tmp_path, monkeypatch):
    monkeypatch.setenv("DEXTWIST_DEX_URDF", str(tmp_path))
    monkeypatch.setenv("ROBOT_DESCRIPTIONS_CACHE", str(tmp_path))
    with pytest.raises(RobotDescriptionError, match=r"git clone https://github\.com/dexsuite/dex-urdf"):
        load_description("ability_right")


# ---- convention checks (part 3) ------------------------------------------------------------------
@pytest.mark.parametrize("name", ["allegro_right", "allegro_left", "leap_right", str(MY_HAND / "hand.toml")])
def test_correct_role_files_pass_without_warnings(name):
    rep = check_conventions(RobotHand.load(name))
    assert rep.errors == [] and rep.warnings == []
    assert min(rep.curl.values()) > 0.9  # one-joint fingers (my_hand) included


@pytest.mark.parametrize(
    "old,new,fix",
    [
        ("palm_normal = [1.0, 0.0, 0.0]", "palm_normal = [-1.0, 0.0, 0.0]", "palm_normal = [1, 0, 0]"),
        (  # the operator's palm normal onto the thumb side (the case)
            "R_operator_to_palm = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
            "R_operator_to_palm = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]",
            "R_operator_to_palm = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]",
        ),
        ('hand = "right"', 'hand = "left"', 'set hand = "right"'),
    ],
)
def test_a_wrong_convention_fails_with_the_fix(tmp_path, capsys, old, new, fix):
    toml = _copy(tmp_path)
    text = toml.read_text()
    assert old in text
    toml.write_text(text.replace(old, new))
    assert main(["hand", str(toml)]) == 2
    out = capsys.readouterr().out
    assert "ERROR" in out and fix in out


def test_a_mirrored_hand_is_told_its_label_and_a_rotation_never_a_reflection(tmp_path):
    # mirrored axes (y_O flipped) on a right hand labelled left: no rotation fits a left hand's
    # kinematics, so the fix is the label, with the R that goes with it (det +1)
    toml = _copy(tmp_path)
    text = toml.read_text().replace('hand = "right"', 'hand = "left"')
    toml.write_text(text.replace("[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]", "[0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]"))
    with pytest.raises(RobotDescriptionError, match=r"must be a 3x3 rotation matrix.*det -1.*reflection"):
        RobotHand.load(toml)
    toml.write_text(text)  # the label alone wrong
    rep = check_conventions(RobotHand(load_description(toml)))
    assert np.linalg.det(rep.suggested_R) == pytest.approx(1.0)
    assert len(rep.errors) == 1 and "otherwise" not in rep.errors[0]
    assert (
        'set hand = "right"' in rep.errors[0]
        and "R_operator_to_palm = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]" in rep.errors[0]
    )


def test_a_rotation_written_to_three_decimals_is_taken_as_the_nearest_rotation(tmp_path):
    toml = _copy(tmp_path)
    c, s = round(np.cos(0.1), 3), round(np.sin(0.1), 3)  # a turn of 0.1 rad about x_O, to 3 decimals
    R = f"[[1.0, 0.0, 0.0], [0.0, {c}, {-s}], [0.0, {s}, {c}]]"
    toml.write_text(toml.read_text().replace("[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]", R))
    d = RobotHand.load(toml).desc
    assert np.abs(d.R_operator_to_palm @ d.R_operator_to_palm.T - np.eye(3)).max() < 1e-12
    assert np.abs(d.R_operator_to_palm - np.array(eval(R))).max() < 1e-3
    toml.write_text(toml.read_text().replace(R, "[[1.0, 0.0, 0.0], [0.0, 0.9, 0.1], [0.0, -0.1, 0.9]]"))
    with pytest.raises(RobotDescriptionError, match=r"within 0.002.*max \|R Rᵀ − I\| = 0.18"):
        RobotHand.load(toml)


@pytest.mark.parametrize(
    "old,new,msg",
    [
        (  # the middle finger given the index's tip
            'tip = "middle_tip"',
            'tip = "index_tip"',
            r"fingers.middle.tip 'index_tip' does not move with \['middle_flex', 'middle_distal_joint'\]",
        ),
        (
            'joints = ["middle_flex", "middle_distal_joint"]',
            'joints = ["middle_flex", "index_flex"]',
            "index_flex",
        ),
    ],
)
def test_a_tip_that_its_fingers_joints_do_not_move_is_refused(tmp_path, old, new, msg):
    toml = _copy(tmp_path)
    assert old in toml.read_text()
    toml.write_text(toml.read_text().replace(old, new))
    with pytest.raises(RobotDescriptionError, match=msg):
        RobotHand.load(toml)


def test_the_library_refuses_a_role_file_its_kinematics_contradict(tmp_path):
    # `hand = "left"` on a right hand's URDF: not only `dextwist hand`, every load refuses it (a
    # retargeter would otherwise flip the sign of every twist), naming the fix
    toml = _copy(tmp_path)
    toml.write_text(toml.read_text().replace('hand = "right"', 'hand = "left"'))
    with pytest.raises(RobotDescriptionError, match=r'set hand = "right".*dextwist hand'):
        RobotHand.load(toml)
    with pytest.raises(RobotDescriptionError, match='set hand = "right"'):
        Retargeter.from_config("default", robot=str(toml))
    assert check_conventions(RobotHand.load(toml, check=False)).errors  # the report still reads it


def test_pybullet_moves_the_coupled_joints_together():
    """In the simulation the mimic joints follow their primaries through gear constraints, also when
    the fingertips press on the object (measured on examples/my_hand, 2 grips: median error about
    0.005 rad, largest 0.07 rad; without the gears 0.03-0.09 rad median, up to 0.72 rad). With the
    commands within the joints' velocity limits (issue 14) the largest is 0.175 rad, at a frame
    pressing on the cap (0.124 without the limit on the same recording)."""
    pytest.importorskip("pybullet")
    from dextwist.sim.episode import run_sim

    rt = Retargeter.from_config("default", robot=str(MY_HAND / "hand.toml"))
    rec = synth.make_twist_recording(0, n_grips=2)
    res = run_sim(rt, rec, progress=False)
    Qa, Qt, hand = np.asarray(res["q_actual"]), np.asarray(res["q_target"]), rt.hand
    assert _relations(hand, Qt) < 1e-9  # the targets are coupled exactly
    err = np.concatenate(
        [np.abs(Qa[:, m.index] - (m.multiplier * Qa[:, m.primary] + m.offset)) for m in hand.mimic]
    )
    assert np.median(err) < 0.02 and err.max() < 0.2  # 0.165 rad with the exact cylinder (issue 15)
    assert np.ptp(Qa[:, hand.driven_index], axis=0).max() > 0.3  # and the joints did move


def test_the_shadow_palm_sits_behind_its_locked_wrist(tmp_path):
    rt = Retargeter.from_config("default", robot="shadow_right")
    hand = rt.hand
    assert {"WRJ1", "WRJ2"} <= set(hand.joint_names) and not {"WRJ1", "WRJ2"} & set(hand.driven_names)
    rec = synth.make_twist_recording(0, n_grips=1)
    Q = np.array([rt.step(f).q for _, f in zip(range(90), rec)])
    wrist = [hand.joint_names.index(j) for j in ("WRJ1", "WRJ2")]
    assert np.all(np.isfinite(Q)) and np.all(Q[:, wrist] == 0.0)
    assert np.ptp(Q[:, hand.driven_index], axis=0).max() > 0.2
    # unlocking a wrist joint moves the palm frame: refused, naming the joint and the fix
    from dextwist.robots import robot_dir

    dst = tmp_path / "shadow"
    shutil.copytree(robot_dir("shadow_right"), dst)
    toml = dst / "hand.toml"
    toml.write_text(toml.read_text().replace("locked = { WRJ1 = 0.0, WRJ2 = 0.0 }", 'driven = ["WRJ1"]'))
    with pytest.raises(RobotDescriptionError, match=r"joints \['WRJ1'\] move it; lock them"):
        RobotHand.load(toml)


def test_pybullet_gets_a_urdf_without_the_visuals_it_cannot_read(tmp_path, monkeypatch):
    pb = pytest.importorskip("pybullet")
    from dextwist.robot.meshes import pybullet_urdf

    monkeypatch.setenv("DEXTWIST_CACHE", str(tmp_path / "cache"))
    (tmp_path / "meshes").mkdir()
    shutil.copy(
        MY_HAND.parents[1] / "robots" / "allegro_right" / "meshes" / "link_0.0.obj",
        tmp_path / "meshes" / "a.obj",
    )
    (tmp_path / "meshes" / "b.glb").write_bytes(b"glTF")  # PyBullet reads no .glb
    urdf = tmp_path / "m.urdf"
    urdf.write_text(
        '<robot name="m"><link name="base"><inertial><mass value="0.1"/>'
        '<inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>'
        '<visual><geometry><mesh filename="meshes/b.glb"/></geometry></visual>'
        '<visual><geometry><mesh filename="meshes/a.obj"/></geometry></visual>'
        '<collision><geometry><mesh filename="meshes/a.obj"/></geometry></collision>'
        "</link></robot>"
    )
    assert pybullet_urdf(MY_HAND / "my_hand.urdf") == (MY_HAND / "my_hand.urdf", [])  # nothing to change
    out, dropped = pybullet_urdf(urdf)
    assert dropped == ["base (meshes/b.glb)"] and out.parent == tmp_path / "cache" / "urdf"
    assert "b.glb" not in out.read_text() and str(tmp_path / "meshes" / "a.obj") in out.read_text()
    cid = pb.connect(pb.DIRECT)
    try:
        assert pb.loadURDF(str(out), physicsClientId=cid) >= 0
    finally:
        pb.disconnect(cid)


def test_a_link_without_an_inertial_stays_massless_in_pybullet(tmp_path, monkeypatch):
    """URDF: a link without ``<inertial>`` (a tip frame added as a bare ``<link>``) has no mass;
    PyBullet would give it 1 kg and a unit inertia."""
    pb = pytest.importorskip("pybullet")
    from dextwist.robot.meshes import MASSLESS_KG, pybullet_urdf

    monkeypatch.setenv("DEXTWIST_CACHE", str(tmp_path / "cache"))
    urdf = tmp_path / "m.urdf"
    urdf.write_text(
        '<robot name="m"><link name="base"><inertial><mass value="0.1"/>'
        '<inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<link name="tip"/><joint name="j" type="fixed"><parent link="base"/><child link="tip"/>'
        '<origin xyz="0 0 0.05"/></joint></robot>'
    )
    out, _ = pybullet_urdf(urdf)
    assert out != urdf
    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(out), physicsClientId=cid)
        assert pb.getDynamicsInfo(body, -1, physicsClientId=cid)[0] == pytest.approx(0.1)
        assert pb.getDynamicsInfo(body, 0, physicsClientId=cid)[0] == pytest.approx(MASSLESS_KG)
    finally:
        pb.disconnect(cid)
