"""Fingertip–object contacts read from Bullet: which tripod finger touches, how hard, how much it slips.

Units: newtons (forces), metres (slip distance), metres per second (slip speed), world frame {W}.
A finger "touches" when any of its links has a contact point with the object's turning part; its normal
force is the sum over its contact points; its slip speed is the force-weighted mean over those points of
the relative velocity of the two material points at the contact, with the normal component removed
(what actually slides, unlike rolling).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.sim.objects import SimObject
from dextwist.sim.scene import SimScene


@dataclass(frozen=True)
class ContactSample:
    """Contacts at one physics step, per finger role (k roles).

    Attributes:
        force: (k,) normal force (N); tangential: (k,) friction force magnitude (N);
        slip_speed: (k,) tangential relative speed at the contact (m/s), 0 without contact;
        touching: (k,) bool; other_force: normal force (N) from links that are not the given fingers'.
    """

    force: np.ndarray
    tangential: np.ndarray
    slip_speed: np.ndarray
    touching: np.ndarray
    other_force: float


def sample_contacts(scene: SimScene, obj: SimObject, roles: Sequence[str] = TRIPOD_ROLES) -> ContactSample:
    """Read the contacts between the hand and ``obj`` now."""
    k = len(roles)
    force, tang, slip = np.zeros(k), np.zeros(k), np.zeros(k)
    touching = np.zeros(k, bool)
    other = 0.0
    idx = {r: i for i, r in enumerate(roles)}
    for c in scene.bc.getContactPoints(bodyA=scene.body, bodyB=obj.body):
        link, pa, pb, nb, fn = c[3], np.asarray(c[5]), np.asarray(c[6]), np.asarray(c[7]), float(c[9])
        role = scene.link_role.get(link)
        i = idx.get(role) if role is not None else None
        if i is None:
            other += fn
            continue
        touching[i] = True
        force[i] += fn
        ft = c[10] * np.asarray(c[11]) + c[12] * np.asarray(c[13])
        tang[i] += float(np.linalg.norm(ft))
        p = 0.5 * (pa + pb)
        v = scene.link_point_velocity(link, p) - obj.point_velocity(p)
        vt = v - (v @ nb) * nb
        slip[i] += max(fn, 1e-9) * float(np.linalg.norm(vt))
    w = np.where(touching, np.maximum(force, 1e-9 * np.ones(k)), 1.0)
    slip = np.where(touching, slip / w, 0.0)
    return ContactSample(force, tang, slip, touching, other)


@dataclass
class ContactAccumulator:
    """Averages contact samples over the physics steps of one frame.

    ``force``/``tangential``: mean over the steps (N); ``peak``: the largest normal force of one step
    (N); ``slip``: slip distance integrated over the steps (m); ``frac``: the share of steps with
    contact; ``other``: mean force of other links (N).
    """

    k: int = 3
    dt: float = 1.0 / 240.0
    n: int = 0
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    peak: np.ndarray = field(default_factory=lambda: np.zeros(3))
    tangential: np.ndarray = field(default_factory=lambda: np.zeros(3))
    slip: np.ndarray = field(default_factory=lambda: np.zeros(3))
    count: np.ndarray = field(default_factory=lambda: np.zeros(3))
    other: float = 0.0

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        k = self.k
        self.n = 0
        self.force, self.tangential, self.peak = np.zeros(k), np.zeros(k), np.zeros(k)
        self.slip, self.count = np.zeros(k), np.zeros(k)
        self.other = 0.0

    def add(self, s: ContactSample) -> None:
        self.n += 1
        self.force += s.force
        np.maximum(self.peak, s.force, out=self.peak)
        self.tangential += s.tangential
        self.slip += s.slip_speed * self.dt
        self.count += s.touching
        self.other += s.other_force

    def result(self) -> dict[str, np.ndarray | float]:
        n = max(self.n, 1)
        return {
            "force": self.force / n,
            "peak": self.peak.copy(),
            "tangential": self.tangential / n,
            "slip": self.slip.copy(),
            "frac": self.count / n,
            "other": self.other / n,
        }
