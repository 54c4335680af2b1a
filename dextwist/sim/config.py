"""Parameters of the PyBullet validation (docs/simulation.md lists them with their defaults).

Units: SI throughout — metres, kilograms, seconds, newtons, N·m, radians. Friction coefficients are
Bullet's: ``lateral_friction`` is Coulomb's μ (Bullet multiplies the two bodies' values), and
``spinning_friction`` / ``rolling_friction`` are lengths (m): the torsional / rolling resistance torque is
that length times the normal force.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dextwist.errors import ConfigError

OBJECT_KINDS = ("cap", "key", "knob", "bolt")
THREADS = ("right", "left")
COLLISIONS = ("exact", "hull")
HOLD_BASE = ("never", "grip", "object")
SERVOS = ("rigid", "pd")
PAD_KINDS = ("rigid", "soft")
FINGERTIPS = ("capsule", "urdf")
PAD_ROLLING = ("patch", "hysteresis")
#: ``pad = "rigid"``: the rigid fingertip's coefficients (per body; Bullet adds the object's)
RIGID_SPINNING = 0.003
RIGID_ROLLING = 0.0001

#: ``max_torque="auto"`` uses the role file's ``motor_torque`` (the real motors' torque, N·m, where the
#: URDF's ``effort`` is a placeholder: the Allegro descriptions say 15, Wonik's motors deliver about
#: 0.7) and the URDF's effort when the role file gives none (LEAP: 0.95, already realistic).


@dataclass(frozen=True)
class HandSimConfig:
    """The robot hand in the simulation.

    Attributes:
        servo: the joint servo model. ``"rigid"``: Bullet's ``POSITION_CONTROL`` servo (a velocity-level
            constraint, rigid until ``max_torque``; ``position_gain`` / ``velocity_gain`` apply).
            ``"pd"``: a compliant joint PD loop, τ = clip(kp (q_target − q) − kd q̇ [+ gravity], ±max_torque)
            with kp = ``stiffness``, kd = ``damping``, realised stably at any step by a force-limited
            velocity motor (see :class:`dextwist.sim.scene.SimScene`); ``position_gain`` /
            ``velocity_gain`` are then unused.
        stiffness: kp of the ``pd`` servo (N·m/rad). Default 3.0: the LEAP hand's and the older Isaac
            Lab Allegro actuator model's value (the current Isaac Lab Allegro model has 1.0).
        damping: kd of the ``pd`` servo (N·m·s/rad); 0.1 as in the Isaac Lab Allegro and LEAP models.
            Unloaded, a joint then follows a step with a time constant of about kd/kp + dt (38 ms at
            kp = 3, 104 ms at kp = 1).
        gravity_compensation: ``pd`` only: add the fingers' gravity torque (from the kinematic model, at
            the measured q and the hand's actual orientation) to the PD torque, as the Allegro's own
            controller does; without it a compliant finger sags by its gravity torque / kp.
        max_torque: joint torque limit (N·m) of the servos: a number, ``"urdf"`` (the URDF's
            ``effort``) or ``"auto"`` (the role file's ``motor_torque`` if it gives one, else the URDF).
        position_gain, velocity_gain: Bullet's POSITION_CONTROL gains (dimensionless: the fraction of the
            position error the servo tries to remove per time step, and the weight of the velocity error).
            With 240 Hz steps, 0.1/1.0 gives an unloaded joint a time constant of about 40 ms (0.05: 80 ms,
            0.3: 12 ms). Bullet's servo is a velocity-level constraint: it is rigid until ``max_torque``
            saturates it, so a target inside an object presses with the saturated torque.
        interpolate: ramp the joint targets linearly from the previous frame's command to this frame's
            over the physics steps of one frame (what a hand controller at a higher rate does), instead of
            jumping.
        interpolate_base: ramp the hand's base (the arm) the same way, from its last target to the new
            arm command over the physics steps of a frame (off: the constraint's target moves once per
            frame, so a 30 Hz arm command reaches the hand as a step, every frame).
        base_lead_steps: the ramped target runs this many physics steps ahead: Bullet's fixed
            constraint removes a quarter of its error per step, so it follows a moving target 4 steps
            behind (measured, independent of the hand's mass and of ``erp``: 2.5 mm at 0.3 m/s, 5.8 mm
            of lag at the fingertips in a ratchet turn; 0.2 mm with the lead).
        base_max_force: the largest force (N) the fixed constraint that carries the hand may apply.
        hold_base: ``"never"`` the hand's base follows the arm command every frame; ``"grip"`` it is held
            still while the tripod gate is on; ``"object"`` it is held still from the frame the object is
            placed (the first grip) onward.
        lateral_friction, spinning_friction, rolling_friction: friction of the fingertip links (the
            tripod's distal links). ``spinning_friction`` / ``rolling_friction`` None: from ``pad``.
        contact_stiffness, contact_damping: soft-contact parameters of the fingertips (N/m, N·s/m); None
            keeps Bullet's rigid contact (or, with ``pad_stiffness``, the pad's Hertz stiffness).
        pad: fingertip pad model. ``"rigid"``: spinning 0.003 m and rolling 0.0001 m per body (Bullet
            adds the object's own 0.003 / 0.0001: pair values 0.006 / 0.0002 m).
            ``"soft"``: an elastomer hemisphere, Hertz patch radius a = (3 N R*/(4 E*))^(1/3) at
            ``pad_force`` (:func:`pad_contact`); the pair's torsional length (3π/16) μ a and rolling length
            a (``pad_rolling = "patch"``: the pressure centre at the patch edge) or (3/16) α a
            (``"hysteresis"``: Tabor's viscoelastic rolling loss, α = ``pad_hysteresis``), all carried by
            the pad (the object's spinning and rolling coefficients are not added, see
            :meth:`object_surface_friction`).
        pad_modulus: Young's modulus E of the pad (Pa); pad_poisson: its Poisson ratio ν.
        pad_force: normal force (N) at which the patch is sized (Bullet's torques are linear in N).
        pad_counter_radius: radius (m) of the convex object the pad presses (the cap's rim), for R*.
        pad_hysteresis: viscoelastic loss fraction α (``pad_rolling = "hysteresis"``).
        pad_stiffness: with ``pad = "soft"`` and no explicit ``contact_stiffness``, use the pad's Hertz
            contact stiffness 2 E* a and the damping ``pad_damping_ratio`` × critical for ``pad_mass``.
        pad_mass: effective moving mass (kg) behind the pad, for the contact damping.
        pad_damping_ratio: damping ratio of the pad contact (1: critical).
        self_collision: collide the hand's links with each other.
        friction_anchor: Bullet's friction anchors on the fingertips and the objects (positional
            friction: a held contact point keeps its anchor instead of being replaced as the contact
            rolls). Each anchored point stays in the contact manifold, up to 4 points on one pad
            within 0.5 mm, each a spring of the pad's whole stiffness: the patch's force counted up
            to four times (measured: a sphere rolling on the cap's rim, 1 point without, 1–4 with).
        fingertip: collision shape of the fingertips' distal links (:mod:`dextwist.sim.fingertips`):
            ``"capsule"`` a box that ends at the tip sphere's centre becomes the capsule of the
            sphere's radius (a rounded finger, no box edges beside the tip); ``"urdf"`` as described.
    """

    servo: str = "rigid"
    stiffness: float = 3.0
    damping: float = 0.1
    gravity_compensation: bool = True
    max_torque: float | str = "auto"
    position_gain: float = 0.1
    velocity_gain: float = 1.0
    interpolate: bool = True
    interpolate_base: bool = True
    base_max_force: float = 500.0
    base_lead_steps: int = 4
    hold_base: str = "never"
    lateral_friction: float = 1.0
    spinning_friction: float | None = None
    rolling_friction: float | None = None
    contact_stiffness: float | None = None
    contact_damping: float | None = None
    self_collision: bool = False
    fingertip: str = "capsule"
    friction_anchor: bool = True
    pad: str = "soft"
    pad_modulus: float = 4.0e6
    pad_poisson: float = 0.5
    pad_force: float = 10.0
    pad_counter_radius: float = 0.020
    pad_rolling: str = "patch"
    pad_hysteresis: float = 0.2
    pad_stiffness: bool = True
    pad_mass: float = 0.05
    pad_damping_ratio: float = 1.0

    def __post_init__(self) -> None:
        if self.servo not in SERVOS:
            raise ConfigError(f"hand.servo must be one of {SERVOS}, got {self.servo!r}")
        if not (isinstance(self.stiffness, (int, float)) and self.stiffness > 0):
            raise ConfigError(f"hand.stiffness must be a positive number (N·m/rad), got {self.stiffness!r}")
        if not (isinstance(self.damping, (int, float)) and self.damping >= 0):
            raise ConfigError(f"hand.damping must be a number ≥ 0 (N·m·s/rad), got {self.damping!r}")
        if self.hold_base not in HOLD_BASE:
            raise ConfigError(f"hand.hold_base must be one of {HOLD_BASE}, got {self.hold_base!r}")
        if isinstance(self.max_torque, str):
            if self.max_torque not in ("auto", "urdf"):
                raise ConfigError(
                    f"hand.max_torque must be a number, 'auto' or 'urdf', got {self.max_torque!r}"
                )
        elif not self.max_torque > 0:
            raise ConfigError(f"hand.max_torque must be positive, got {self.max_torque}")
        if not (0 < self.position_gain <= 1 and self.velocity_gain >= 0):
            raise ConfigError("hand: need 0 < position_gain ≤ 1 and velocity_gain ≥ 0")
        if self.lateral_friction < 0 or any(
            v is not None and v < 0 for v in (self.spinning_friction, self.rolling_friction)
        ):
            raise ConfigError("hand: friction coefficients must be ≥ 0")
        if self.fingertip not in FINGERTIPS:
            raise ConfigError(f"hand.fingertip must be one of {FINGERTIPS}, got {self.fingertip!r}")
        if self.pad not in PAD_KINDS:
            raise ConfigError(f"hand.pad must be one of {PAD_KINDS}, got {self.pad!r}")
        if self.pad_rolling not in PAD_ROLLING:
            raise ConfigError(f"hand.pad_rolling must be one of {PAD_ROLLING}, got {self.pad_rolling!r}")
        if not (
            self.pad_modulus > 0
            and 0 <= self.pad_poisson <= 0.5
            and self.pad_force > 0
            and self.pad_counter_radius > 0
            and 0 <= self.pad_hysteresis <= 1
            and self.pad_mass > 0
            and self.pad_damping_ratio >= 0
        ):
            raise ConfigError(
                "hand: need pad_modulus > 0, 0 ≤ pad_poisson ≤ 0.5, pad_force > 0, pad_counter_radius > 0, "
                "0 ≤ pad_hysteresis ≤ 1, pad_mass > 0, pad_damping_ratio ≥ 0"
            )
        if (self.contact_stiffness is None) != (self.contact_damping is None):
            raise ConfigError("hand: give both contact_stiffness and contact_damping, or neither")
        stiff, damp = self.contact_stiffness, self.contact_damping
        if stiff is not None and not (stiff > 0 and damp is not None and damp >= 0):
            raise ConfigError("hand: need contact_stiffness > 0 and contact_damping ≥ 0")

    def contact(self, sphere_radius: float = 0.012) -> PadContact:
        """The fingertip contact this configuration gives a tip sphere of ``sphere_radius`` (m)."""
        return pad_contact(self, sphere_radius)


@dataclass(frozen=True)
class PadContact:
    """Fingertip contact parameters as Bullet gets them.

    Attributes:
        patch_radius: Hertz contact radius a (m) at the reference force (0 for the rigid pad).
        spinning, rolling: the pad body's Bullet coefficients (m).
        pair: True if they are the whole pair's values (the object adds no spinning/rolling of its own).
        stiffness, damping: Bullet's contactStiffness (N/m) / contactDamping (N·s/m), or None (rigid).
    """

    patch_radius: float
    spinning: float
    rolling: float
    pair: bool
    stiffness: float | None
    damping: float | None


def hertz_patch_radius(
    force: float, sphere_radius: float, counter_radius: float, modulus: float, poisson: float
) -> float:
    """Contact radius a (m) of an elastic sphere (radius m, modulus Pa) pressed with ``force`` (N) on a
    rigid convex cylinder of ``counter_radius`` (m): a = (3 N R*/(4 E*))^(1/3), E* = E/(1 − ν²), R* the
    geometric mean of the two principal relative radii (r R/(r + R) across the cylinder, r along it)."""
    r_across = sphere_radius * counter_radius / (sphere_radius + counter_radius)
    r_eq = (r_across * sphere_radius) ** 0.5
    e_star = modulus / (1.0 - poisson**2)
    return (3.0 * force * r_eq / (4.0 * e_star)) ** (1.0 / 3.0)


def pad_contact(c: HandSimConfig, sphere_radius: float = 0.012) -> PadContact:
    """Resolve the fingertip contact of ``c`` (explicit raw keys win over the ``pad`` model)."""
    stiff, damp = c.contact_stiffness, c.contact_damping
    if c.pad == "rigid":
        spin, roll, a, pair = RIGID_SPINNING, RIGID_ROLLING, 0.0, False
    else:
        a = hertz_patch_radius(c.pad_force, sphere_radius, c.pad_counter_radius, c.pad_modulus, c.pad_poisson)
        spin = 3.0 * np.pi / 16.0 * c.lateral_friction * a
        roll = a if c.pad_rolling == "patch" else 3.0 / 16.0 * c.pad_hysteresis * a
        pair = True
        if c.pad_stiffness and stiff is None:
            stiff = 2.0 * c.pad_modulus / (1.0 - c.pad_poisson**2) * a
            damp = 2.0 * c.pad_damping_ratio * float(np.sqrt(stiff * c.pad_mass))
    if c.spinning_friction is not None:
        spin = c.spinning_friction
    if c.rolling_friction is not None:
        roll = c.rolling_friction
    return PadContact(a, float(spin), float(roll), pair, stiff, damp)


@dataclass(frozen=True)
class ObjectConfig:
    """The object the tripod turns: ``cap``, ``key``, ``knob`` (see :mod:`dextwist.sim.objects`) or
    ``bolt`` (:mod:`dextwist.sim.bolt`).

    Placement happens when the first grip activates: the object's revolute axis is the robot tripod's
    latched screw axis a_ref (robot palm frame → world through the hand's actual pose), through the
    tripod's centre (``centre``), and the object is static in the world from then on (only its joint
    turns).

    Attributes:
        kind: ``cap`` (cylinder, free to turn, Coulomb friction), ``key`` (thin plate, limited to
            ±``key_limit``), ``knob`` (short, wider-friction cylinder).
        radius: ``"auto"`` sizes the object so that the tip spheres touch its rim (from the tripod's actual
            tip-sphere centres at placement: mean distance from the axis minus the sphere radius, clipped
            to ``radius_range``); a number (m) fixes it.
        radius_rule: automatic size from the ``"mean"`` distance of the three tip spheres from the axis
            (each tip reaches the rim by the interference on average) or the ``"min"`` (only the nearest
            reaches it by the interference, the others are further out).
        place_from: size and centre the object from the ``"commanded"`` grip at the activation frame
            (the retargeter's q through the kinematic model, with the palm at its actual pose: where the
            fingers are going) or the ``"measured"`` tips (where the lagging servos are).
        radius_range: (min, max) radius (m) of the automatic sizing.
        interference: how far (m) the rim reaches into the tip spheres at placement, so that the position
            servos press the object (a human presses the cap; the vector stage does not know it is there).
            0.8 mm: the default soft pad's Hertz indentation a²/R_eq at about 15 N (0.6 mm at 10 N,
            0.9 mm at 20 N, on a 20 mm cap); 1.5 mm suits the rigid pad, and the soft pad's contact
            stiffness turns it into 35–60 N on a thumb pressing along its own length.
        centre: ``"circumcentre"`` (default: the axis through the centre of the circle through the
            three tip-sphere centres, projected on the plane ⊥ a_ref, so that all three touch a round rim)
            or ``"centroid"`` (through the tip frames' centroid, about which the kinematic objective turns
            the tripod; with the vector stage's wide-open robot triangle at activation — thumb 80–100 mm
            from index and middle — no round rim centred there touches all three tips: measured, the
            thumb stays 20–30 mm off while index and middle are pushed 15–18 mm into the rim).
        link_clearance: a cap or knob is lowered (its palm-side face moved away from the palm, the
            radius kept so that every tip sphere still reaches ``interference`` into its rim's edge) until
            the tripod fingers' other collision geometry (the distal links' boxes, wider than the tip
            spheres on the Allegro) clears it by this much (m; 0: off, the default); else a box corner
            may rest on the face's edge and hold the cap instead of the sphere (measured: 25 N on a
            middle-finger box, 0 N on its sphere, the cap kicked by 5–6° at every release and
            re-grasp). Off by default: on 24 tuning recordings 1 mm halved the recordings over 30 N
            and over 3° of idle motion, but the releases of 3 dragged the lowered cap 25–108°
            (docs/simulation.md).
        height: object length along the axis (m); ``top_margin``: how far (m) its palm-side face is above
            the tip-sphere centres (toward the palm); negative: below them, so the rim meets the lower
            half of the tip spheres and the distal links' boxes (wider than the spheres on the Allegro
            description) stay clear of the object. ``top_from``: measure that from the ``"mean"`` axial
            position of the three sphere centres or from the ``"highest"`` (nearest the palm) one.
        mass: mass of the turning part (kg).
        friction_torque: Coulomb friction (N·m) of the object's joint (a velocity motor with zero target
            and this force limit).
        damping: viscous damping (N·m·s/rad) of the object's joint (explicit in Bullet: keep it below
            2·I/dt).
        lateral_friction, spinning_friction, rolling_friction: friction of the object's surface.
        key_limit: joint limit (rad) of the key, both directions; key_width: plate width (m) across the
            axis; key_thickness: ``"auto"`` (the gap between the thumb and the fingers) or a number (m);
            key_detent, key_detent_torque: the lock's detent (:mod:`dextwist.sim.key`): a spring-like
            torque growing to ``key_detent_torque`` (N·m) at ``key_detent`` (rad), nothing beyond;
            key_open: the angle (rad) beyond which the key is open; key_inertia: the lock plug's
            inertia about the axis (kg·m²), added to the plate's.
        settle, settle_time: the first grip places the object once every tip sphere is within
            ``settle`` (m) of its commanded position, or ``settle_time`` (s) after the gate opened
            (``settle_time`` 0: at the activation frame).
        pitch: the bolt's thread pitch (m per turn; M8 coarse: 1.25 mm), ``thread`` its hand (``right``:
            a turn counter-clockwise about the object's axis, which points away from the palm into the
            hole, drives the head into it; see :mod:`dextwist.sim.bolt`).
        seat_friction_torque, seat_advance: the bolt's friction torque grows linearly from
            ``friction_torque`` at placement to ``seat_friction_torque`` (N·m) once the head has advanced
            ``seat_advance`` (m) into the hole (and back down as it is backed out).
        collision: ``"exact"`` (Bullet's implicit cylinder: contacts where the geometry is) or ``"hull"``
            (Bullet's default for a URDF cylinder, a convex mesh hull whose contacts begin 0.9–1.0 mm
            outside the geometry, measured, so that its real interference is ``interference`` + ~1
            mm).
    """

    kind: str = "cap"
    radius: float | str = "auto"
    radius_rule: str = "mean"
    place_from: str = "commanded"
    radius_range: tuple[float, float] = (0.010, 0.060)
    interference: float = 0.0006
    centre: str = "circumcentre"
    height: float = 0.025
    top_margin: float = 0.0
    top_from: str = "highest"
    link_clearance: float = 0.0
    mass: float = 0.05
    friction_torque: float = 0.02
    damping: float = 1e-4
    lateral_friction: float = 1.0
    spinning_friction: float = 0.003
    rolling_friction: float = 0.0001
    key_limit: float = 1.5708
    key_width: float = 0.03
    key_thickness: float | str = "auto"
    key_detent: float = 0.349
    key_detent_torque: float = 0.03
    key_open: float = 0.96
    key_inertia: float = 2e-5
    collision: str = "exact"
    settle: float = 0.002
    settle_time: float = 0.3
    pitch: float = 0.00125
    thread: str = "right"
    seat_friction_torque: float = 0.06
    seat_advance: float = 0.0025

    def __post_init__(self) -> None:
        if self.collision not in COLLISIONS:
            raise ConfigError(f"object.collision must be one of {COLLISIONS}, got {self.collision!r}")
        if self.kind not in OBJECT_KINDS:
            raise ConfigError(f"object.kind must be one of {OBJECT_KINDS}, got {self.kind!r}")
        if self.centre not in ("centroid", "circumcentre"):
            raise ConfigError(f"object.centre must be 'centroid' or 'circumcentre', got {self.centre!r}")
        if self.top_from not in ("mean", "highest"):
            raise ConfigError(f"object.top_from must be 'mean' or 'highest', got {self.top_from!r}")
        if self.radius_rule not in ("mean", "min"):
            raise ConfigError(f"object.radius_rule must be 'mean' or 'min', got {self.radius_rule!r}")
        if self.place_from not in ("commanded", "measured"):
            raise ConfigError(f"object.place_from must be 'commanded' or 'measured', got {self.place_from!r}")
        if isinstance(self.radius, str):
            if self.radius != "auto":
                raise ConfigError(f"object.radius must be a number or 'auto', got {self.radius!r}")
        elif not 0.002 <= self.radius <= 0.2:
            raise ConfigError(f"object.radius must be in [0.002, 0.2] m or 'auto', got {self.radius}")
        lo, hi = self.radius_range
        if not 0.002 <= lo <= hi <= 0.2:
            raise ConfigError(
                f"object.radius_range must be (min, max) within [0.002, 0.2] m, got {self.radius_range}"
            )
        if not 0.0 <= self.interference <= 0.005:
            raise ConfigError(
                f"object.interference must be in [0, 0.005] m (the rim's reach into the tip spheres), "
                f"got {self.interference}"
            )
        if not 0.0 <= self.link_clearance <= 0.01:
            raise ConfigError(f"object.link_clearance must be in [0, 0.01] m, got {self.link_clearance}")
        if not (0 <= self.key_detent < self.key_open <= self.key_limit) or self.key_detent_torque < 0:
            raise ConfigError(
                "object: need 0 ≤ key_detent < key_open ≤ key_limit and key_detent_torque ≥ 0, got "
                f"{self.key_detent}, {self.key_open}, {self.key_limit}, {self.key_detent_torque}"
            )
        if self.key_inertia < 0:
            raise ConfigError(f"object.key_inertia must be ≥ 0, got {self.key_inertia}")
        if self.friction_torque < 0 or self.damping < 0 or self.mass <= 0 or self.height <= 0:
            raise ConfigError("object: need friction_torque ≥ 0, damping ≥ 0, mass > 0, height > 0")
        if self.thread not in THREADS:
            raise ConfigError(f"object.thread must be one of {THREADS}, got {self.thread!r}")
        if not 0 < self.pitch <= 0.01:
            raise ConfigError(f"object.pitch must be in (0, 0.01] m per turn, got {self.pitch!r}")
        if self.seat_friction_torque < 0 or not self.seat_advance > 0:
            raise ConfigError(
                f"object: need seat_friction_torque ≥ 0 and seat_advance > 0, got "
                f"{self.seat_friction_torque!r}, {self.seat_advance!r}"
            )


def object_defaults(kind: str) -> ObjectConfig:
    """The default object of a kind: the knob is short, stiffer and more damped than the cap."""
    if kind == "knob":
        return ObjectConfig(kind="knob", height=0.012, friction_torque=0.04, damping=2e-4, mass=0.08)
    if kind == "key":
        return ObjectConfig(
            kind="key", height=0.025, mass=0.02, friction_torque=0.01, damping=5e-3, top_margin=0.003
        )
    if kind == "bolt":  # a knurled head on an M8 shaft (dextwist.sim.bolt)
        # the head's palm-side face 2 mm below the highest tip-sphere centre: the rim meets the spheres
        # below their equator, clear of the distal links (measured on bolt_drive tuning seeds 0-3 with
        # the bolt strategy: carried RMSE 4.8 / 14.0 / 3.3 / 4.2° at 0 mm, 4.0 / 4.4 / 3.4 / 2.9° at
        # -2 mm; at -4 mm the spheres slip over the edge, 180-290°; +2 mm: 10.8 / 20.1 / 3.3 / 9.5°)
        return ObjectConfig(
            kind="bolt", height=0.015, mass=0.03, friction_torque=0.02, damping=1e-4, top_margin=-0.002
        )
    return ObjectConfig(kind=kind)


@dataclass(frozen=True)
class SimConfig:
    """The whole simulation.

    Attributes:
        time_step: physics step (s); 1/480 by default: at Bullet's own 1/240 its friction creeps
            (measured: a tripod held rigidly and turned by the arm lets a cap lag 7 % behind, 3 % at
            1/480; docs/simulation.md).
        solver_iterations: Bullet's constraint-solver iterations per step.
        gravity: (3,) m/s² in the world (= robot base) frame.
        hand, object: see :class:`HandSimConfig` and :class:`ObjectConfig`.
        contact_breaking_threshold: Bullet's ``contactBreakingThreshold``, which its dispatcher scales by
            each shape's size (the radius of its bounding sphere): a contact manifold's new point within
            that distance of a kept one replaces it, and a kept point is dropped once it drifts further.
            Bullet's own 0.02 gives a 12 mm tip sphere 0.24 mm, so a friction-anchored pad rolling on
            the rim keeps up to four points where its patch (Hertz radius ~2 mm) is one, each a spring
            of the pad's whole stiffness: 1.9 times the pad's force on average and 3.3 times at the peak.
            0.05 (0.6 mm) keeps at most three (peak 2.0 times, mean 1.4). A larger value lets a kept
            anchored point stay after the pad has rolled off it, pressing nothing while the pad sinks
            into the object: from 0.06 on the compliant servo's scripted twist no longer turns the cap,
            and at 0.2 the rigid hand's grips have such points (docs/simulation.md, round 11;
            tests/test_sim.py).
        gui: open Bullet's GUI (else headless ``p.DIRECT``); ``realtime``: in the GUI, sleep so that the
            simulation runs at wall-clock speed.
    """

    time_step: float = 1.0 / 480.0
    solver_iterations: int = 100
    contact_breaking_threshold: float = 0.05
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    hand: HandSimConfig = field(default_factory=HandSimConfig)
    object: ObjectConfig = field(default_factory=ObjectConfig)
    gui: bool = False
    realtime: bool = False

    def __post_init__(self) -> None:
        if not 0 < self.time_step <= 0.05:
            raise ConfigError(f"time_step must be in (0, 0.05] s, got {self.time_step}")
        if self.solver_iterations < 1:
            raise ConfigError("solver_iterations must be ≥ 1")
        if not 0 < self.contact_breaking_threshold <= 1:
            raise ConfigError(
                f"contact_breaking_threshold must be in (0, 1] (Bullet's, scaled by each shape's size), "
                f"got {self.contact_breaking_threshold}"
            )

    def replace(self, **changes: Any) -> SimConfig:
        """A copy with (nested, as dicts) fields changed: ``cfg.replace(object={"kind": "key"})`` (the
        one nested :func:`dextwist.pipeline.sections.replace`)."""
        from dextwist.pipeline.sections import replace

        return replace(self, changes)


def sim_config(kind: str = "cap", **changes: Any) -> SimConfig:
    """The default simulation for an object kind, with (nested) changes."""
    return SimConfig(object=object_defaults(kind)).replace(**changes)
