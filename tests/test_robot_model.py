import shutil

import numpy as np
import pytest
from _helpers import fd_jacobian, random_q

from dextwist.errors import RobotDescriptionError
from dextwist.robot import RobotHand, load_description
from dextwist.robots import robot_dir


def test_tip_jacobians_match_finite_differences(any_robot, rng):
    hand = any_robot
    roles = list(hand.desc.fingers)
    for _ in range(3):
        q = random_q(hand, rng)
        P, J = hand.tips_jacobian(q, roles)
        assert np.allclose(P, hand.tips_in_palm(q, roles))
        Jn = fd_jacobian(lambda x: hand.tips_in_palm(x, roles).ravel(), q)
        assert np.allclose(J.reshape(-1, hand.n), Jn, atol=1e-7)


def test_joint_subsets_by_role(any_robot):
    hand = any_robot
    idx = hand.finger_joints(["thumb", "index", "middle"])
    assert len(idx) == 12 and len(set(idx.tolist())) == 12
    names = [hand.joint_names[i] for i in idx]
    assert names == list(hand.desc.tripod_joints)
    with pytest.raises(RobotDescriptionError, match="no joint"):
        hand.joint_index(["nope"])


def test_limits_and_clip(allegro):
    q = allegro.clip(np.full(allegro.n, 10.0))
    assert np.all(q == allegro.q_upper)
    assert np.all(allegro.neutral() >= allegro.q_lower)


def _copy_hand(tmp_path, name="allegro_right"):
    src = robot_dir(name)
    dst = tmp_path / name
    shutil.copytree(src, dst)
    return dst / "hand.toml"


@pytest.mark.parametrize(
    "old,new,msg",
    [
        ('tip = "link_3.0_tip"', 'tip = "link_3.0_tipp"', "fingers.index.tip 'link_3.0_tipp'"),
        ('"joint_5.0"', '"joint_55.0"', "joint_55.0"),
        ('palm_frame = "palm"', 'palm_frame = "hand"', "palm_frame 'hand'"),
        ('tip = "link_7.0_tip"\n', "\n", "fingers.middle has no 'tip'"),
        ("scaling = 1.6", "scaling = 1.6\nscale = 2", "unknown keys ['scale']"),
    ],
)
def test_bad_role_file_names_the_wrong_entry(tmp_path, old, new, msg):
    toml = _copy_hand(tmp_path)
    text = toml.read_text()
    assert old in text
    toml.write_text(text.replace(old, new, 1))
    with pytest.raises(RobotDescriptionError, match=msg.replace("[", r"\[").replace("]", r"\]")):
        load_description(toml)


def test_hand_from_outside_the_package(tmp_path, allegro):
    toml = _copy_hand(tmp_path)
    hand = RobotHand.load(toml)
    q = allegro.neutral() + 0.1
    assert np.allclose(hand.tips_in_palm(q, ["thumb"]), allegro.tips_in_palm(q, ["thumb"]))


def test_velocity_limits_from_urdf_role_file_or_default(tmp_path):
    """v_max: the URDF's velocity (Allegro 7, LEAP 8.48 rad/s), a role-file override (one number or
    per joint), 2π where the URDF gives none."""
    from dextwist.robot.model import DEFAULT_VELOCITY_LIMIT

    assert np.allclose(RobotHand.load("allegro_right").v_max, 7.0)
    assert np.allclose(RobotHand.load("leap_right").v_max, 8.48)
    src = robot_dir("allegro_right")
    for f in src.iterdir():
        if f.suffix in (".urdf", ".toml"):
            shutil.copy(f, tmp_path / f.name)
    role = tmp_path / "hand.toml"
    text = role.read_text()
    role.write_text(text.replace('mount_frame = "wrist"', 'mount_frame = "wrist"\nvelocity_limit = 3.0'))
    assert np.allclose(RobotHand.load(role).v_max, 3.0)
    role.write_text(
        text.replace('mount_frame = "wrist"', 'mount_frame = "wrist"\nvelocity_limit = { "joint_0.0" = 2.0 }')
    )
    v = RobotHand.load(role).v_max
    assert v[0] == 2.0 and np.allclose(v[1:], 7.0)
    urdf = next(tmp_path.glob("*.urdf"))
    urdf.write_text(urdf.read_text().replace('velocity="7"', 'velocity="0"'))
    role.write_text(text)
    assert np.allclose(RobotHand.load(role).v_max, DEFAULT_VELOCITY_LIMIT)
