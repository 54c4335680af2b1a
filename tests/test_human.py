import numpy as np
import pytest

from dextwist.errors import InputError, LayoutError
from dextwist.human import HandFrame, get_layout, operator_frame, palm_frame

MIRROR = np.diag([1.0, -1.0, 1.0])


def _flat_right_hand(layout_name="avp25"):
    """A flat right hand in a frame where x runs along the fingers, y toward the little finger and
    the fingers curl toward +z."""
    L = get_layout(layout_name)
    kp = np.zeros((L.n, 3))
    kp[L.index_knuckle] = [0.09, -0.02, 0.0]
    kp[L.middle_knuckle] = [0.095, 0.0, 0.0]
    kp[L.little_knuckle] = [0.08, 0.045, 0.0]
    for f, i in L.tips.items():
        kp[i] = kp[L.index_knuckle] + [0.08, 0.02 * list(L.tips).index(f) - 0.04, 0.02]
    return L, kp


@pytest.mark.parametrize("layout", ["avp25", "avp27", "mano21"])
def test_layouts_name_the_needed_keypoints(layout):
    L = get_layout(layout)
    assert L.n == {"avp25": 25, "avp27": 27, "mano21": 21}[layout]
    assert L.names[L.wrist] == "wrist"
    assert "Tip" in L.names[L.tips["thumb"]] or "tip" in L.names[L.tips["thumb"]]
    assert len(L.bones()) >= 20


def test_unknown_layout_names_the_known_ones():
    with pytest.raises(LayoutError, match="avp25"):
        get_layout("openpose")


def test_palm_frame_right_and_left_mirror():
    L, kp = _flat_right_hand()
    T = palm_frame(kp, L, "right")
    R = T[:3, :3]
    assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1)
    assert R[:, 0] @ [1, 0, 0] > 0.9  # x toward the index knuckle (along the fingers)
    assert R[:, 1] @ [0, 1, 0] > 0.9  # y toward the little finger
    assert R[:, 2] @ [0, 0, 1] > 0.99  # z out of the palm
    TL = palm_frame(kp @ MIRROR, L, "left")
    RL = TL[:3, :3]
    assert np.isclose(np.linalg.det(RL), 1)
    assert RL[:, 2] @ [0, 0, 1] > 0.99  # still out of the palm
    assert np.allclose(RL[:, 0], MIRROR @ R[:, 0])  # the mirror of the right frame's x
    # a right-handed frame cannot mirror all three axes: y = z × x flips (toward the left thumb side)
    assert np.allclose(RL[:, 1], -(MIRROR @ R[:, 1]))


def test_operator_frame_points_to_palm_side_and_thumb():
    L, kp = _flat_right_hand()
    T = operator_frame(kp, L, "right")
    R = T[:3, :3]
    assert np.isclose(np.linalg.det(R), 1)
    assert R[:, 0] @ [0, 0, 1] > 0.99  # x: palm side
    assert R[:, 1] @ [0, -1, 0] > 0.9  # y: toward the thumb (away from the little finger)
    TL = operator_frame(kp @ MIRROR, L, "left")
    assert TL[:3, 0] @ [0, 0, 1] > 0.99


def test_handframe_validates_and_converts():
    _, kp = _flat_right_hand()
    with pytest.raises(LayoutError, match=r"\(25, 3\)"):
        HandFrame(kp[:20], "avp25", 0.0)
    with pytest.raises(InputError, match="hand"):
        HandFrame(kp, "avp25", 0.0, hand="both")
    with pytest.raises(InputError, match=r"confidence must lie in \[0, 1\].*-0.5 at \[2\]"):
        HandFrame(kp, "avp25", 0.0, confidence=np.r_[1.0, 1.0, -0.5, np.ones(22)])
    T = np.eye(4)
    T[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    T[:3, 3] = [0.3, 0.1, 1.0]
    f = HandFrame(kp, "avp25", 0.0, T_wrist_to_world=T, frame="wrist")
    w = f.keypoints_in_world()
    g = HandFrame(w, "avp25", 0.0, T_wrist_to_world=T, frame="world")
    assert np.allclose(g.keypoints_in_wrist(), kp)
    bad = kp.copy()
    bad[4] = np.nan
    assert not HandFrame(bad, "avp25", 0.0).valid_mask()[4]
