"""The key in its lock (issue 16): a thin plate on a revolute joint with limits and a detent.

The key is a plate (``key_width`` across the axis, ``height`` along it, its thickness from the gap
between the thumb and the fingers, or fixed) placed between the robot's thumb and its index and
middle fingers: the tripod with contacts on the plate's two faces (docs/simulation.md "Key"). Its
frame is the object frame {Ob} of :mod:`dextwist.sim.objects` (z the turning axis, x across the
plate's thickness toward the thumb at placement); its angle is 0 at placement (the locked position).

The lock, symmetric in both directions (a lock that opens either way):

- **limits**: a stop at ±``key_limit`` (90°): past it a stiff spring-damper (:data:`STOP_STIFFNESS`,
  :data:`STOP_DAMPING`) pushes the key back, so a hand pressing the key against its stop with a torque
  τ holds it τ / 2 N·m/rad beyond (0.9° at the detent torque) and that torque is measured exactly (the
  stop's own); the URDF joint's hard limits sit :data:`HARD_MARGIN` further out as a backstop;
- **detent**: a spring-like torque resisting the turn, −``key_detent_torque`` · θ / ``key_detent``
  while |θ| < ``key_detent`` (20°), nothing beyond (the click: the resistance drops at once); a torque
  below ``key_detent_torque`` therefore never turns the key past the detent, and when it is let go
  inside the detent it springs back to 0. It is applied every physics step (:meth:`KeyObject.before_step`);
- **Coulomb friction** ``friction_torque`` as every object (the joint's velocity motor);
- **open**: the key is unlocked once |θ| ≥ ``key_open`` (55°).

The stop's torque is the **limit press** (N·m): what the hand leans on the lock's stop with, which
a grip should keep below the detent torque. (The hand's torque summed from Bullet's contact points
was tried and is not used: its normal and friction parts nearly cancel and their sum missed the
key's measured friction and damping torque by 0.01–0.03 N·m, as large as what it was to measure.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dextwist.sim.config import ObjectConfig
from dextwist.sim.objects import Placement, SimObject
from dextwist.sim.scene import SimScene

#: N·m/rad, N·m·s/rad: the stop beyond ±key_limit (explicit: stable while k dt² / I < 1 with the
#: plug's 2e-5 kg·m² at 480 Hz: k < 4.6)
STOP_STIFFNESS = 2.0
STOP_DAMPING = 0.01
#: rad: the URDF's hard limits beyond the stop
HARD_MARGIN = np.radians(3.0)


def stop_torque(theta: float, omega: float, limit: float) -> float:
    """The stop's torque (N·m) at angle ``theta`` (rad) and speed ``omega`` (rad/s) beyond ±``limit``:
    a spring-damper pushing back (the damper only while it moves further in); 0 inside."""
    over = abs(theta) - limit
    if over <= 0.0:
        return 0.0
    s = 1.0 if theta > 0 else -1.0
    return -s * (STOP_STIFFNESS * over + STOP_DAMPING * max(0.0, s * omega))


def detent_torque(theta: float, cfg: ObjectConfig) -> float:
    """The detent's torque (N·m) on the key at angle ``theta`` (rad): −τ_d θ/θ_d inside ±θ_d, 0 beyond."""
    if cfg.key_detent <= 0 or abs(theta) >= cfg.key_detent:
        return 0.0
    return -cfg.key_detent_torque * theta / cfg.key_detent


@dataclass(frozen=True)
class KeyShape:
    """A key's placement quantities: its centre ``origin`` (3,) ({W}), half ``radius`` of its thickness
    (m), ``width`` (m), the tip spheres' surface gaps ``tip_gaps`` (3,) m and ``across`` (3,) the unit
    direction across the plate toward the thumb (the object frame's x)."""

    origin: np.ndarray
    radius: float
    width: float
    tip_gaps: np.ndarray
    across: np.ndarray


def place_key(
    cfg: ObjectConfig, o: np.ndarray, u: np.ndarray, radial: np.ndarray, rs: np.ndarray
) -> KeyShape:
    """A plate between the thumb and the fingers: its fingers' face along the line through the index's
    and the middle's sphere centres (both touch it alike: a plate across the thumb–fingers line
    instead would be pressed harder by one of them and turned at once by the difference), its
    mid-plane midway between that line and the thumb's sphere, its axis centred between index and
    middle along its width (as :func:`dextwist.intent.face_pinch.face_pinch` estimates it).

    Args:
        cfg: the key's parameters (``key_thickness``, ``key_width``, ``interference``).
        o: (3,) the axis point of the tripod (circumcentre), {W}.
        u: (3,) unit direction from the axis toward the thumb, ⊥ the axis.
        radial: (3, 3) in-plane offsets of the thumb, index, middle sphere centres from ``o``.
        rs: (3,) the spheres' radii.

    Returns the shape; its ``origin`` is the plate's centre and the caller's x axis must be
    :attr:`KeyShape.across`.
    """
    line = radial[1] - radial[2]
    a = np.cross(line, u)
    a /= np.linalg.norm(a)
    n = np.cross(line, a)  # in-plane, ⊥ the fingers' line
    n /= np.linalg.norm(n)
    if n @ u < 0:
        n = -n
    f = 0.5 * (radial[1] + radial[2])  # the fingers' mean, in-plane, relative to o
    t = radial[0]
    r_f = 0.5 * (rs[1] + rs[2])
    gap = float((t - f) @ n) - rs[0] - r_f
    mid = 0.5 * float((t + f) @ n)
    if isinstance(cfg.key_thickness, str):
        thick = float(np.clip(gap + 2 * cfg.interference, 0.002, 0.03))
    else:
        thick = float(cfg.key_thickness)
    half = 0.5 * thick
    # the plate's centre: on the mid-plane, centred between index and middle along the width
    w = np.cross(a, n)
    centre = o + n * mid + w * float(f @ w)
    finger = (mid - f @ n) - half - r_f
    gaps = np.array([(t @ n - mid) - half - rs[0], finger, finger])
    return KeyShape(centre, half, cfg.key_width, gaps, n)


def key_urdf_parts(cfg: ObjectConfig, pl: Placement) -> dict[str, str | tuple[float, float, float]]:
    """The key's URDF pieces for :func:`dextwist.sim.objects.object_urdf`: its ``geom``, ``inertia``
    (the plate's plus the lock's plug, ``key_inertia`` about the axis), joint ``limit`` and ``jtype``,
    the lock's ``base_vis`` and the ``colour``."""
    size = (2 * pl.radius, pl.width, pl.height)
    hard = cfg.key_limit + HARD_MARGIN
    m = cfg.mass
    sx, sy, sz = size
    inertia = (m * (sy * sy + sz * sz) / 12.0, m * (sx * sx + sz * sz) / 12.0, m * (sx * sx + sy * sy) / 12.0)
    k = cfg.key_inertia  # the plug: a cylinder about the axis (half of it about the cross axes)
    inertia = (inertia[0] + 0.5 * k, inertia[1] + 0.5 * k, inertia[2] + k)
    return {
        "geom": f'<box size="{size[0]:.6f} {size[1]:.6f} {size[2]:.6f}"/>',
        "inertia": inertia,
        "limit": (f'<limit lower="{-hard:.6f}" upper="{hard:.6f}" effort="100" velocity="20"/>'),
        "jtype": "revolute",
        # the lock: a short cylinder behind the key (visual only)
        "base_vis": (
            f'<visual><origin xyz="0 0 {0.5 * pl.height + 0.004:.6f}"/><geometry><cylinder '
            f'radius="{max(pl.width, 0.02):.6f}" length="0.008"/></geometry>'
            f'<material name="lock"><color rgba="0.6 0.5 0.2 1"/></material></visual>'
        ),
        "colour": "0.8 0.7 0.3 1",
    }


def key_face_gaps(rel: np.ndarray, angle: float, half: float, radii: np.ndarray) -> np.ndarray:
    """Gap (k,) m between spheres at ``rel`` (k, 3) in {Ob} (radii (k,)) and the key's faces, the key
    at ``angle`` (rad): across the plate's thickness."""
    across = rel[:, 0] * np.cos(angle) + rel[:, 1] * np.sin(angle)
    return np.abs(across) - half - np.asarray(radii)


class KeyObject(SimObject):
    """A key in its lock (module docstring): the detent applied before every physics step, the hand's
    torque and the limit press measured after it; :meth:`state` gives a frame's figures."""

    def __init__(self, scene: SimScene, cfg: ObjectConfig, placement: Placement) -> None:
        super().__init__(scene, cfg, placement)
        self._reset_frame()

    def _reset_frame(self) -> None:
        self._press = 0.0  # the largest stop torque of the frame's steps (N·m)

    def before_step(self) -> None:
        """Apply the detent's and the stop's torques for the next physics step (Bullet clears external
        forces after a step) and keep the largest stop torque of the frame."""
        theta, omega = self.angle(), self.velocity()
        stop = stop_torque(theta, omega, self.config.key_limit)
        if stop != 0.0:
            # (the spring part: what holds the key against a steady push)
            over = abs(theta) - self.config.key_limit
            self._press = max(self._press, STOP_STIFFNESS * over)
        tau = detent_torque(theta, self.config) + stop
        if tau != 0.0:
            self.scene.bc.applyExternalTorque(
                self.body, 0, (self.axis * tau).tolist(), self.scene.p.WORLD_FRAME
            )

    def state(self) -> dict[str, float]:
        """The figures of the physics steps since the last call, recorded by the episode as
        ``object_<name>``: ``key_limit_press`` (N·m), the largest torque the key was pressed against its
        stop with (0 if it was not)."""
        out = {"key_limit_press": self._press}
        self._reset_frame()
        return out


@dataclass(frozen=True)
class KeySession:
    """A simulated key session's lock figures: ``open_frame`` the first frame the key is open
    (|angle| ≥ ``key_open``; −1 never), ``open_time`` (s, NaN never), ``max_angle_deg`` the largest
    |angle|, ``limit_press_nm`` the largest press against a limit (N·m), ``detent_nm`` the detent torque,
    ``unlock`` whether the operator's session unlocks the key (its truth, else the intent, reaches the
    open angle)."""

    open_frame: int
    open_time: float
    max_angle_deg: float
    limit_press_nm: float
    detent_nm: float
    unlock: bool

    @property
    def opened(self) -> bool:
        return self.open_frame >= 0

    @property
    def pressed(self) -> bool:
        """Pressed against a limit by more than the detent torque."""
        return self.limit_press_nm > self.detent_nm


def key_session(r: dict[str, np.ndarray]) -> KeySession:
    """The lock figures of one simulated key run (from :func:`dextwist.sim.episode.run_sim`)."""
    import json

    cfg = json.loads(str(np.asarray(r["sim_config"])))["object"]
    ang = np.asarray(r["object_angle"], float)
    fin = np.isfinite(ang)
    open_at = np.flatnonzero(fin & (np.abs(np.where(fin, ang, 0.0)) >= cfg["key_open"]))
    open_frame = int(open_at[0]) if len(open_at) else -1
    ts = np.asarray(r["timestamps"]) if "timestamps" in r else None
    open_time = float(ts[open_frame] - ts[0]) if open_frame >= 0 and ts is not None else float("nan")
    press = np.asarray(r.get("object_key_limit_press", np.zeros(len(ang))), float)
    ref = r.get("truth_theta_world", r["theta_task"])
    unlock = bool(np.nanmax(np.abs(np.asarray(ref, float))) >= cfg["key_open"])
    return KeySession(
        open_frame,
        open_time,
        float(np.degrees(np.nanmax(np.abs(ang)))) if fin.any() else float("nan"),
        float(np.nanmax(press)) if len(press) else 0.0,
        float(cfg["key_detent_torque"]),
        unlock,
    )


@dataclass(frozen=True)
class KeyMetrics:
    """The lock's figures over several key runs: ``unlock_sessions`` runs whose operator unlocks the
    key, ``opened`` of them whose simulated key reached its open angle, ``pressed`` runs in which the
    key was pressed against its stop by more than the detent torque, ``press_max_nm`` the largest such
    press (N·m), ``open_time_s`` the mean time from the start to the key's opening (s, opened runs)."""

    unlock_sessions: int
    opened: int
    pressed: int
    press_max_nm: float
    open_time_s: float


def key_metrics(results: list[dict[str, np.ndarray]]) -> KeyMetrics:
    """Pool :func:`key_session` over simulated key runs."""
    ss = [key_session(r) for r in results]
    times = [s.open_time for s in ss if s.opened and np.isfinite(s.open_time)]
    return KeyMetrics(
        sum(s.unlock for s in ss),
        sum(s.unlock and s.opened for s in ss),
        sum(s.pressed for s in ss),
        max((s.limit_press_nm for s in ss), default=float("nan")),
        float(np.mean(times)) if times else float("nan"),
    )


def draw_lock(ax, r: dict[str, np.ndarray], t: np.ndarray) -> None:
    """On a matplotlib axis of angles (deg) over ``t`` (s): the key's true angle in the world, its open
    angle and its stops (±), and the moment it opened."""
    import json

    cfg = json.loads(str(np.asarray(r["sim_config"])))["object"]
    ax.plot(
        t, np.degrees(r["truth_theta_world"]), color="0.5", lw=0.8, ls=":", label="true key angle (world)"
    )
    for v, style, name in ((cfg["key_open"], "--", "open"), (cfg["key_limit"], "-", "stop")):
        for s in (1.0, -1.0):
            ax.axhline(s * np.degrees(v), color="tab:brown", lw=0.7, ls=style, label=name if s > 0 else None)
    k = key_session(r)
    if k.opened:
        ax.axvline(
            t[k.open_frame], color="tab:brown", lw=0.8, ls=":", label=f"opened ({t[k.open_frame]:.1f} s)"
        )
