"""A bolt: a round (knurled) head on a threaded shaft, in PyBullet (``object.kind = "bolt"``).

The body is built with ``createMultiBody`` in the object frame {Ob} of :mod:`dextwist.sim.objects`
(z = the screw axis a_ref, oriented along the robot palm normal, i.e. away from the palm and into the
hole): a static base (the plate, visual only), link 0 the *slider* on a prismatic joint along z (the
shaft, visual only), link 1 the *head* on a revolute joint about z (the only part that collides). The
head angle θ (rad, counter-clockwise about z, 0 at placement) is :meth:`BoltObject.angle` like any
object's; the advance d (m, along +z, 0 at placement) is :meth:`BoltObject.advance`.

**The thread couples them by the pitch**: d = lead · θ with lead = ±pitch / 2π (``+`` for a right-hand
thread: a turn counter-clockwise about an axis pointing into the hole drives the head in).
How it is coupled, and why this way (measured in ``tests/test_bolt.py``):

- Bullet's ``JOINT_GEAR`` constraint does not couple a revolute to a prismatic DOF: with a gear ratio
  of lead between the two links the head did not turn (1.6e-6° in 4 s under 0.01 N·m) and the slider
  fell freely under gravity; it couples the angular rows of two joints only.
- So the slider is driven every physics step by a stiff position motor (``POSITION_CONTROL``, gains
  1, force limit ``SLIDER_FORCE``) to d* = lead · θ with velocity lead · ω, read from the head's joint
  state *before* the step: the coupling error is the head's advance over one step, lead · ω · dt
  (0.4 µm at 480 Hz and 140°/s), and 720° turned by an applied torque advance 2 × pitch within 0.1 %.
- The thread is two-way: the slider motor's force F (last step's, from the joint state) is what the
  thread carries axially, and by virtual work it loads the head with the torque −lead · F (the
  reaction of the constraint d − lead θ = 0). A tip pressing the head axially therefore brakes or
  drives it as a real screw does (with no extra thread friction for the axial load).

**Friction grows as it seats**: the head's joint has a velocity motor with zero target velocity
whose force limit (the Coulomb friction torque, implicit: it holds a static bolt exactly) is updated
every step from the advance: ``friction_torque`` at placement, rising linearly to
``seat_friction_torque`` over ``seat_advance`` into the hole (clipped there; backing out lowers it
again). Viscous damping ``damping`` (Bullet's joint damping) as for the other objects.

The head is round: the robot tripod pinches it like a cap, so the radius comes from the tripod at
placement (:func:`dextwist.sim.objects.place_at_tripod`). A hexagon of that size would put the
three tips at different distances from its flats (the Allegro's thumb opposite index and middle at
±145°: flats every 60°), so no regular hex holds all three with the same interference about the
grip's circumcentre; a knurled thumb-screw head (or a star knob on an M8 shaft) is what a tripod turns.
"""

from __future__ import annotations

import numpy as np

from dextwist.sim.config import ObjectConfig
from dextwist.sim.objects import Placement, SimObject
from dextwist.sim.scene import SimScene, matrix_to_pose, pose_to_matrix

SLIDER = 0  # joint / link index of the prismatic slider
HEAD = 1  # joint / link index of the revolute head
SLIDER_FORCE = 2000.0  # N: the thread's axial strength (the slider motor's force limit)
SLIDER_MASS = 0.005  # kg: the shaft (its weight acts on the thread)
SHAFT_RADIUS = 0.004  # m: M8 (visual only)
SHAFT_LENGTH = 0.03  # m (visual only)


def lead(cfg: ObjectConfig) -> float:
    """The thread's signed lead (m/rad): advance along +z of {Ob} per radian of head turn."""
    return (1.0 if cfg.thread == "right" else -1.0) * cfg.pitch / (2.0 * np.pi)


def friction_torque(cfg: ObjectConfig, advance: float) -> float:
    """Coulomb friction torque (N·m) of the head at an ``advance`` (m, positive into the hole)."""
    s = float(np.clip(advance / cfg.seat_advance, 0.0, 1.0))
    return cfg.friction_torque + s * (cfg.seat_friction_torque - cfg.friction_torque)


class BoltObject(SimObject):
    """The bolt in a :class:`SimScene` (module docstring): the head is link :data:`HEAD`, the slider
    link :data:`SLIDER`; :meth:`before_step` runs the thread and the friction every physics step."""

    def __init__(self, scene: SimScene, cfg: ObjectConfig, placement: Placement) -> None:
        self.scene = scene
        self.config = cfg
        self.placement = placement
        self.lead = lead(cfg)
        self._axial_force = 0.0
        bc, p = scene.bc, scene.p
        r, h = placement.radius, placement.height
        head_col = bc.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=h)
        head_vis = bc.createVisualShape(p.GEOM_CYLINDER, radius=r, length=h, rgbaColor=[0.7, 0.7, 0.75, 1])
        # the shaft goes from the head's far face into the hole (+z)
        shaft_vis = bc.createVisualShape(
            p.GEOM_CYLINDER,
            radius=SHAFT_RADIUS,
            length=SHAFT_LENGTH,
            rgbaColor=[0.5, 0.5, 0.55, 1],
            visualFramePosition=[0.0, 0.0, 0.5 * h + 0.5 * SHAFT_LENGTH],
        )
        plate_vis = bc.createVisualShape(
            p.GEOM_BOX,
            halfExtents=[1.5 * r, 1.5 * r, 0.002],
            rgbaColor=[0.3, 0.5, 0.8, 0.4],
            visualFramePosition=[0.0, 0.0, 0.5 * h + 0.006],
        )
        I = _head_inertia(cfg.mass, r, h)
        pos, quat = matrix_to_pose(placement.T_world_object)
        self.body = bc.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=-1,
            baseVisualShapeIndex=plate_vis,
            basePosition=pos,
            baseOrientation=quat,
            linkMasses=[SLIDER_MASS, cfg.mass],
            linkCollisionShapeIndices=[-1, head_col],
            linkVisualShapeIndices=[shaft_vis, head_vis],
            linkPositions=[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
            linkOrientations=[[0.0, 0.0, 0.0, 1.0]] * 2,
            linkInertialFramePositions=[[0.0, 0.0, 0.0]] * 2,
            linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]] * 2,
            linkParentIndices=[0, 1],
            linkJointTypes=[p.JOINT_PRISMATIC, p.JOINT_REVOLUTE],
            linkJointAxis=[[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]],
        )
        bc.changeDynamics(self.body, HEAD, localInertiaDiagonal=list(I))
        spin, roll = scene.object_surface_friction(cfg.spinning_friction, cfg.rolling_friction)
        for link in (SLIDER, HEAD):
            bc.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0)
        bc.changeDynamics(self.body, HEAD, jointDamping=cfg.damping)
        bc.changeDynamics(
            self.body,
            HEAD,
            lateralFriction=cfg.lateral_friction,
            spinningFriction=spin,
            rollingFriction=roll,
            frictionAnchor=scene.config.hand.friction_anchor,
        )
        scene.objects.append(self)
        self.before_step()

    # ---- the thread and the friction, every physics step ------------------------------------------
    def before_step(self) -> None:
        """Drive the slider to lead · θ, load the head with the thread's reaction torque −lead · F and
        set the head's friction torque from the advance (module docstring)."""
        bc, p, cfg = self.scene.bc, self.scene.p, self.config
        th, om = bc.getJointState(self.body, HEAD)[:2]
        d, _, _, f_axial = bc.getJointState(self.body, SLIDER)
        self._axial_force = float(f_axial)
        bc.setJointMotorControl2(
            self.body,
            SLIDER,
            p.POSITION_CONTROL,
            targetPosition=self.lead * th,
            targetVelocity=self.lead * om,
            force=SLIDER_FORCE,
            positionGain=1.0,
            velocityGain=1.0,
        )
        bc.setJointMotorControl2(
            self.body, HEAD, p.VELOCITY_CONTROL, targetVelocity=0.0, force=friction_torque(cfg, d)
        )
        tau = -self.lead * self._axial_force
        if tau != 0.0:  # (the head's own z is the axis)
            bc.applyExternalTorque(self.body, HEAD, [0.0, 0.0, tau], p.LINK_FRAME)

    # ---- state ------------------------------------------------------------------------------------
    def angle(self) -> float:
        """Head angle (rad): 0 at placement, counter-clockwise positive about :attr:`axis`."""
        return float(self.scene.bc.getJointState(self.body, HEAD)[0])

    def velocity(self) -> float:
        """Head angular velocity (rad/s)."""
        return float(self.scene.bc.getJointState(self.body, HEAD)[1])

    def advance(self) -> float:
        """The head's advance (m) along :attr:`axis` since placement (positive: into the hole)."""
        return float(self.scene.bc.getJointState(self.body, SLIDER)[0])

    def axial_force(self) -> float:
        """The thread's axial force (N) of the last step (the slider motor's)."""
        return self._axial_force

    def friction(self) -> float:
        """The head's friction torque (N·m) now."""
        return friction_torque(self.config, self.advance())

    @property
    def origin(self) -> np.ndarray:
        """The head's centre (3,) in {W}: the placement's, moved along the axis by the advance."""
        return self.placement.origin + self.advance() * self.axis

    def T_world_turning(self) -> np.ndarray:
        st = self.scene.bc.getLinkState(self.body, HEAD, computeForwardKinematics=True)
        return pose_to_matrix(st[4], st[5])

    def point_velocity(self, point: np.ndarray) -> np.ndarray:
        """Velocity (m/s, {W}) of the head's material point at world ``point`` (turn and advance)."""
        om = self.velocity()
        return om * np.cross(self.axis, np.asarray(point) - self.origin) + self.lead * om * self.axis

    def state(self) -> dict[str, float]:
        """Per-frame extras the episode records as ``object_<name>``: the advance (m) and the
        thread's axial force (N)."""
        return {"advance": self.advance(), "axial_force": self._axial_force}


def _head_inertia(m: float, r: float, h: float) -> tuple[float, float, float]:
    ixx = m * (3 * r * r + h * h) / 12.0
    return ixx, ixx, 0.5 * m * r * r
