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
