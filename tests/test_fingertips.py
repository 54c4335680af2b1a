"""The simulated fingertip's collision shape (``hand.fingertip``, :mod:`dextwist.sim.fingertips`)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from dextwist.robot.description import load_description
from dextwist.sim.config import SimConfig, sim_config
from dextwist.sim.fingertips import RECESS, capsule_fingertips
from dextwist.sim.scene import SimScene, matrix_to_pose


def _distal(urdf, link: str) -> list[ET.Element]:
    root = ET.parse(urdf).getroot()
    (el,) = [e for e in root.iter("link") if e.get("name") == link]
    return [c.find("geometry")[0] for c in el.findall("collision")]


@pytest.mark.parametrize(
    ("robot", "links", "radius"),
    [
        ("allegro_right", ["link_3.0", "link_7.0", "link_11.0", "link_15.0"], 0.012),
        ("leap_right", ["fingertip", "fingertip_2", "fingertip_3", "thumb_fingertip"], 0.009),
    ],
)
def test_each_distal_box_becomes_a_capsule_thinner_than_its_sphere(robot, links, radius):
    urdf = load_description(robot).urdf
    out, n = capsule_fingertips(urdf)
    assert n == len(links) and out != urdf
    for link in links:
        before, after = _distal(urdf, link), _distal(out, link)
        assert sorted(g.tag for g in before) == ["box", "sphere"]
        assert sorted(g.tag for g in after) == ["capsule", "sphere"]
        (box,) = [g for g in before if g.tag == "box"]
        (cap,) = [g for g in after if g.tag == "capsule"]
        assert float(cap.get("radius")) == pytest.approx(radius - RECESS)
        assert float(cap.get("length")) == pytest.approx(float(box.get("size").split()[2]))
    assert capsule_fingertips(out) == (out, 0)  # nothing left to replace


def test_a_description_without_tip_spheres_is_left_as_it_is():
    urdf = load_description("shadow_right").urdf
    assert capsule_fingertips(urdf) == (urdf, 0)


def test_the_scene_loads_capsules_by_default_and_boxes_on_request():
    import pybullet as p

    for tip, shape in (("capsule", p.GEOM_CAPSULE), ("urdf", p.GEOM_BOX)):
        cfg = sim_config("cap", hand={"fingertip": tip})
        with SimScene("allegro_right", cfg) as scene:
            sphere = scene.tip_sphere["index"]
            kinds = [s[2] for s in scene.bc.getCollisionShapeData(scene.body, sphere.link)]
            assert sorted(kinds) == sorted([p.GEOM_SPHERE, shape])
            assert sphere.radius == pytest.approx(0.012)
    assert SimConfig().hand.fingertip == "capsule"


def test_a_side_press_touches_the_capsule_only_beyond_the_recess():
    """A wall beside the finger's distal link, 1 mm outside its tip sphere's side: the URDF's box
    (its edge 1.75 mm out of the sphere) touches it, the capsule (1 mm inside the sphere) does not."""
    import pybullet as p

    for tip, touches in (("urdf", True), ("capsule", False)):
        cfg = sim_config("cap", hand={"fingertip": tip}, gravity=(0.0, 0.0, 0.0))
        with SimScene("allegro_right", cfg) as scene:
            q = scene.hand.neutral()
            scene.reset(q, np.eye(4))
            s = scene.tip_sphere["index"]
            T = scene.link_com_pose(s.link)
            centre = T[:3, :3] @ s.local + T[:3, 3]
            y = T[:3, 1]  # the box's 27.5 mm side: 13.75 mm from the link's axis
            # a thin wall whose face is 13 mm from the axis, beside the link (behind the sphere)
            half = np.array([0.02, 0.0005, 0.02])
            pos = centre + y * (0.013 + half[1]) - T[:3, 2] * 0.012
            col = scene.bc.createCollisionShape(p.GEOM_BOX, halfExtents=half.tolist())
            _, orn = matrix_to_pose(T)
            wall = scene.bc.createMultiBody(0, col, basePosition=pos.tolist(), baseOrientation=orn)
            scene.bc.performCollisionDetection()
            hit = scene.bc.getContactPoints(bodyA=scene.body, bodyB=wall, linkIndexA=s.link)
            assert bool(hit) == touches, tip


def test_the_cli_sets_the_fingertip_and_the_friction_anchors():
    import argparse

    from dextwist.cli.sim import add_sim_arguments, sim_config_from_args

    p = argparse.ArgumentParser()
    add_sim_arguments(p)
    hand = sim_config_from_args(p.parse_args([])).hand
    assert (hand.fingertip, hand.friction_anchor) == ("capsule", True)
    hand = sim_config_from_args(p.parse_args(["--fingertip", "urdf", "--friction-anchor", "off"])).hand
    assert (hand.fingertip, hand.friction_anchor) == ("urdf", False)
    from dextwist.errors import ConfigError

    with pytest.raises(ConfigError, match=r"hand\.fingertip"):
        sim_config("cap", hand={"fingertip": "mesh"})
