"""A recording through a Retargeter, with PyBullet physics between its frames.

Per frame t (the recording's own timestamps set the rate): the retargeter turns the human frame into a
joint command q_t and an arm command; the hand's base constraint moves to the arm command (unless held,
:attr:`HandSimConfig.hold_base`); at the frame where the first grip activates the object is placed at the
robot tripod (:func:`dextwist.sim.objects.place_at_tripod`: its axis is the latched a_ref, taken from the
robot palm frame to the world through the hand's actual pose; a first grip that ends as a hover,
``IntentState.restarted``, takes it out again and the next grip places it); then physics runs
round((t_{t+1} − t_t) / time_step) steps (480 Hz by default) with the joint targets ramped from q_{t−1}
to q_t, and the state at the end is recorded.

The result holds every array of :func:`dextwist.evaluation.runner.run_recording` (the §5 result
contract) plus:

- ``object_angle`` (T,) rad: the object's joint angle, 0 at placement, counter-clockwise positive about
  the object's axis (= a_ref, oriented along the robot palm normal, like θ_task and θ_robot); NaN before
  the object is placed; ``object_velocity`` (T,) rad/s;
- ``contact_force`` (T, 3) N: mean normal force over the frame's physics steps per tripod finger (thumb,
  index, middle; all links of the finger); ``contact_force_peak`` (T, 3) N: the largest of one
  physics step in the frame; ``contact_tangential`` (T, 3) N: friction force;
  ``contact_slip`` (T, 3) m: tangential sliding at the contact integrated over the frame's steps;
  ``contact_frac`` (T, 3): the share of the frame's steps with contact; ``contact_other`` (T,) N: force
  from the other links (palm, ring finger);
- ``strategy_phase`` (T,) str: the grip strategy's phase between grips after the frame (the ratchet's
  ``retreat``, ``return``, ``regrasp``, ``undocked``; ``grip`` while a grip is held, ``""`` when it is
  not engaged or the strategy has no phases), to split the object's motion while no grip is on;
- ``q_actual`` (T, n) rad: measured joints; ``q_target`` (T, n): the joint target sent at the frame's
  last physics step (finite and within the limits, always); ``mount_actual`` (T, 4, 4): the mount
  frame's actual pose in the world;
- ``cmd_gap`` (T, 3) m: surface gap between each commanded tip sphere (the retargeter's q through the
  kinematic model, palm at its actual pose) and the object — negative: the command presses into it;
  ``cmd_orbit`` (T, 3) rad: the commanded sphere centre's angle about the object's axis (in the object's
  placement frame, unwrapped; a rigid turn of the tripod about the object's axis moves all three alike);
  ``tip_gap``, ``tip_orbit``: the same for the measured spheres (NaN before placement);
- ``object_key_limit_press`` (T,) N·m: the largest torque a key was pressed against its stop with in the
  frame (:meth:`dextwist.sim.key.KeyObject.state`);
- ``object_advance`` (T,) m, ``object_axial_force`` (T,) N: a bolt's advance along its axis (positive
  into the hole) and its thread's axial force (:meth:`dextwist.sim.bolt.BoltObject.state`);
- ``object_kind``, ``object_frame`` (frame index of the placement, −1 if no grip ever activated),
  ``object_radius`` (m), ``object_height`` (m), ``object_pose`` (4, 4), ``object_tip_gaps`` (3,) m
  (surface gap of each tip sphere at placement, negative = pressed in), ``object_tip_depths`` (3,) m
  (each sphere centre's depth below the object's palm-side face), ``sim_config`` (JSON),
  ``n_substeps`` (T,).
"""

from __future__ import annotations

import dataclasses
import json
import sys

import numpy as np

from dextwist.evaluation.runner import run_recording
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.pipeline.retargeter import Retargeter, RetargetResult
from dextwist.recording import Recording
from dextwist.sim.config import SimConfig
from dextwist.sim.contacts import ContactAccumulator, sample_contacts
from dextwist.sim.objects import SimObject, add_object, place_clear_of_links, remove_object
from dextwist.sim.scene import SimScene


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2 * np.pi) - np.pi


def _settled(scene: SimScene, q_cmd: np.ndarray, cfg: SimConfig, waited: float) -> bool:
    """The first grip may place the object: every tripod tip sphere is within ``object.settle`` (m) of
    where the command — joints and arm — puts it (else the object would appear around a finger that is
    still on its way — measured on the left Allegro at 90 Hz: a middle finger 4–6 mm inside the new cap,
    which turned by 14–90° at once; or around a hand whose base still lags the arm command: on
    ``world_cap`` tuning seed 7, 1.2 mm, and the index never touched the cap in any of its grips), or
    ``object.settle_time`` (s) has passed since the gate opened."""
    if waited >= cfg.object.settle_time:
        return True
    _, C_cmd, _ = scene.commanded_tips_world(q_cmd, TRIPOD_ROLES, palm="target")
    C_act, _ = scene.tip_spheres_world(TRIPOD_ROLES)
    return float(np.max(np.linalg.norm(C_cmd - C_act, axis=1))) <= cfg.object.settle


def _unplace(scene: SimScene, obj: SimObject, out: dict[str, np.ndarray], t0: int, t: int) -> None:
    """The grip that placed ``obj`` at frame ``t0`` ended at ``t`` as a hover (the operator's tripod
    closed further: ``IntentState.restarted``): the object was not there. It is taken out, its frames'
    figures are cleared, and the next grip places it."""
    remove_object(scene, obj)
    for key, arr in out.items():  # the object's own figures (a key's press, ...) and the gaps: NaN
        if key.startswith(("object_", "cmd_", "tip_")):
            arr[t0:t] = np.nan
        elif key.startswith("contact_"):
            arr[t0:t] = 0.0


def _phase(rt: Retargeter, r: RetargetResult) -> str:
    """The strategy's phase after frame ``r`` (see ``strategy_phase`` in the module docstring)."""
    if r.intent.active and rt.grip is not None:
        return "grip"
    if not getattr(rt.strategy, "engaged", False):
        return ""
    return str(getattr(rt.strategy, "phase", ""))


def _config_json(cfg: SimConfig) -> str:
    return json.dumps(dataclasses.asdict(cfg), default=str)


def run_sim(
    rt: Retargeter,
    rec: Recording,
    config: SimConfig | None = None,
    *,
    scene: SimScene | None = None,
    progress: bool | None = None,
    reset: bool = True,
) -> dict[str, np.ndarray]:
    """Retarget ``rec`` with ``rt`` and simulate it; returns the result arrays (module docstring).

    Args:
        rt: the retargeter (its robot is simulated).
        rec: the recording; its timestamps set the control rate.
        config: the simulation parameters (default :class:`SimConfig`).
        scene: an existing scene of the same robot without objects (created and closed here if None).
        progress: show a tqdm bar (default: only on a terminal and for recordings over 300 frames).
        reset: reset the retargeter first.
    """
    cfg = config or SimConfig()
    own = scene is None
    if scene is None:
        scene = SimScene(rt.desc, cfg)
    T, n = len(rec), rt.hand.n
    ts = rec.timestamps
    dt0 = 1.0 / rec.rate
    k = len(TRIPOD_ROLES)
    nan = np.nan
    out: dict[str, np.ndarray] = {
        "object_angle": np.full(T, nan),
        "object_velocity": np.full(T, nan),
        "contact_force": np.zeros((T, k)),
        "contact_force_peak": np.zeros((T, k)),
        "contact_tangential": np.zeros((T, k)),
        "contact_slip": np.zeros((T, k)),
        "contact_frac": np.zeros((T, k)),
        "contact_other": np.zeros(T),
        "q_actual": np.empty((T, n)),
        "q_target": np.empty((T, n)),
        "mount_actual": np.empty((T, 4, 4)),
        "n_substeps": np.zeros(T, int),
        "cmd_gap": np.full((T, k), nan),
        "cmd_orbit": np.full((T, k), nan),
        "tip_gap": np.full((T, k), nan),
        "tip_orbit": np.full((T, k), nan),
        "strategy_phase": np.full(T, "", dtype="<U9"),
    }
    state: dict = {"obj": None, "frame": -1, "episode": -1}
    acc = ContactAccumulator(k=k, dt=cfg.time_step)
    bar = None
    if progress is None:
        progress = sys.stderr.isatty() and T > 300
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=T, desc=f"sim {rt.config.mode}", unit="frame", leave=False)

    def on_frame(t: int, r: RetargetResult) -> None:
        obj: SimObject | None = state["obj"]
        q_cmd = r.q
        if t == 0:
            scene.reset(q_cmd, r.arm_cmd)
        if obj is not None and r.intent.restarted and state["episode"] == r.intent.episode:
            _unplace(scene, obj, out, state["frame"], t)
            obj = state["obj"] = None
            state["frame"] = -1
        hold = cfg.hand.hold_base
        if hold == "never" or (hold == "grip" and not r.intent.active) or (hold == "object" and obj is None):
            scene.set_base_target(r.arm_cmd, ramp=t > 0)
        ref = r.grip.reference if r.grip is not None else None
        if obj is None and r.intent.active and ref is not None and np.isfinite(r.axis_dev):
            state.setdefault("t_active", ts[t])
        else:
            state.pop("t_active", None)
        if "t_active" in state and obj is None and _settled(scene, q_cmd, cfg, ts[t] - state["t_active"]):
            # the palm where the arm command takes it (the object is where the commanded grip is)
            commanded = cfg.object.place_from == "commanded"
            T_wp = scene.T_world_palm_target() if commanded else scene.T_world_palm()
            a_world = T_wp[:3, :3] @ ref.a_ref
            # centroid: the latched c_ref, the point the refinement (and the arm's assisting rotation)
            # turns the tripod about; circumcentre: computed from the actual tip spheres
            origin = T_wp[:3, :3] @ ref.c_ref + T_wp[:3, 3] if cfg.object.centre == "centroid" else None
            q_place = q_cmd if cfg.object.place_from == "commanded" else None
            obj = add_object(scene, cfg.object, axis=a_world, origin=origin, q=q_place)
            obj = state["obj"] = place_clear_of_links(
                scene, cfg.object, obj, a_world, origin=origin, q=q_place
            )
            state["frame"], state["episode"] = t, r.intent.episode
        dt = ts[t] - ts[t - 1] if t > 0 else dt0
        n_sub = max(1, round(dt / cfg.time_step))
        acc.reset()
        cb = None if obj is None else (lambda _k: acc.add(sample_contacts(scene, obj, TRIPOD_ROLES)))
        scene.step(n_sub, q_cmd, on_substep=cb)
        out["n_substeps"][t] = n_sub
        out["strategy_phase"][t] = _phase(rt, r)
        out["q_target"][t] = scene.q_target
        out["q_actual"][t] = scene.q_actual()
        out["mount_actual"][t] = scene.T_world_mount()
        if obj is not None:
            c = acc.result()
            out["object_angle"][t] = obj.angle()
            out["object_velocity"][t] = obj.velocity()
            out["contact_force"][t] = c["force"]
            out["contact_force_peak"][t] = c["peak"]
            out["contact_tangential"][t] = c["tangential"]
            out["contact_slip"][t] = c["slip"]
            out["contact_frac"][t] = c["frac"]
            out["contact_other"][t] = c["other"]
            for name, v in obj.state().items():  # its own figures: a key's press, a bolt's advance
                out.setdefault(f"object_{name}", np.full(T, nan))[t] = v
            _, C_cmd, radii = scene.commanded_tips_world(q_cmd, TRIPOD_ROLES)
            C_act, _ = scene.tip_spheres_world(TRIPOD_ROLES)
            for key, C in (("cmd", C_cmd), ("tip", C_act)):
                gap, orbit = obj.surface_coordinates(C, radii)
                prev = out[f"{key}_orbit"][t - 1] if t > 0 else np.full(k, nan)
                out[f"{key}_gap"][t] = gap
                out[f"{key}_orbit"][t] = np.where(np.isfinite(prev), prev + _wrap(orbit - prev), orbit)
        if bar is not None:
            bar.update(1)

    try:
        res = run_recording(rt, rec, reset=reset, on_frame=on_frame)
    finally:
        if bar is not None:
            bar.close()
        obj = state["obj"]
        meta = {
            "object_kind": np.array(cfg.object.kind),
            "object_frame": np.array(state["frame"]),
            "object_radius": np.array(obj.placement.radius if obj else nan),
            "object_height": np.array(obj.placement.height if obj else nan),
            "object_pose": obj.placement.T_world_object if obj else np.full((4, 4), nan),
            "object_tip_gaps": obj.placement.tip_gaps if obj else np.full(3, nan),
            "object_tip_depths": obj.placement.tip_depths if obj else np.full(3, nan),
            "sim_config": np.array(_config_json(cfg)),
            "tripod_roles": np.array(TRIPOD_ROLES),
        }
        if own:
            scene.close()
    res.update(out)
    res.update(meta)
    return res
