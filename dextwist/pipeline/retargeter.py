"""The DexTwist pipeline: HandFrame → vector stage → gate/intent → twist refinement → RetargetResult."""

from __future__ import annotations

import math
import operator
import os
import time
from typing import NamedTuple

import numpy as np

from dextwist.arm_math import is_rigid
from dextwist.errors import ConfigError, DegenerateTripodError
from dextwist.geometry.elementwise import all_finite
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.handedness import mirror_frame, mirror_recording, needs_mirror
from dextwist.human.frame import HandFrame
from dextwist.intent.estimator import IntentEstimator, IntentState
from dextwist.intent.filters import CommandFilter, GlitchGuard
from dextwist.objectives.twist import TwistObjective
from dextwist.objectives.vector import VectorObjective
from dextwist.pipeline.arm import ArmCommander
from dextwist.pipeline.config import RetargeterConfig, load_config
from dextwist.pipeline.grip import (
    GripMemory,
    arm_share,
    centroid_offset,
    circumcentre,
    radial_offsets,
    rotate_pair_vectors,
    then_rotate_about_line,
)
from dextwist.pipeline.human_stage import HumanInputs, HumanStage
from dextwist.pipeline.pinch import TRIPOD_PAIRS, PinchSwitch
from dextwist.pipeline.ratchet import solve_tips
from dextwist.pipeline.ratchet_control import RatchetControl
from dextwist.recording import Recording
from dextwist.robot.model import RobotHand
from dextwist.solvers import LeastSquaresProblem, make_solver


class RetargetResult(NamedTuple):
    """Output of one :meth:`Retargeter.step`.

    Attributes:
        q: (n,) joint command (rad), in ``joint_names`` order; always finite and within limits.
        q_vector: (n,) the vector stage's (nominal) configuration.
        intent: the operator's intent state for this frame.
        theta_robot: robot tripod's accumulated turning (rad), comparable with intent.theta_task.
        theta_episode: θ_r(q) of this episode (rad), 0 when inactive.
        axis_dev: arccos|aᵀ a_ref| of the robot tripod (rad), NaN when inactive.
        arm_cmd: (4, 4) pose command of the hand's mounting frame in the robot base frame.
        held: the input was unusable; the last command is held.
        solve_time: wall time of this step (s).
        vector_cost, twist_cost: final objective values (twist_cost NaN when not refined).
        theta_arm: the part of theta_robot turned by the arm (rad), accumulated like it.
        closure_change: largest change of a pairwise robot tip distance since activation (m), NaN
            when inactive.
        centroid_drift: distance of the robot tripod's centroid from where it was at activation (m),
            NaN when inactive.
        at_limit: a tripod joint is within 1e-3 rad of a limit.
    """

    q: np.ndarray
    q_vector: np.ndarray
    joint_names: tuple[str, ...]
    intent: IntentState
    theta_robot: float
    theta_episode: float
    axis_dev: float
    arm_cmd: np.ndarray
    held: bool
    solve_time: float
    vector_cost: float
    twist_cost: float
    theta_arm: float = 0.0
    closure_change: float = float("nan")
    centroid_drift: float = float("nan")
    at_limit: bool = False


class Retargeter:
    """Stateful retargeter of one hand stream onto one robot hand.

    Use :meth:`from_config` with a bundled config name or a TOML path, then call :meth:`step` once per
    frame in time order.
    """

    def __init__(self, config: RetargeterConfig | None = None) -> None:
        self.config = cfg = config or load_config("default")
        if not cfg.robot:
            raise ConfigError("the config names no robot (set `robot = ...`)")
        self.hand = RobotHand.load(cfg.robot)
        self.desc = self.hand.desc
        pairs = TRIPOD_PAIRS if cfg.vector.pinch.enabled else ()
        pairs = tuple(
            p for p in pairs if p[0] in self.desc.vector_fingers and p[1] in self.desc.vector_fingers
        )
        self.vector_objective = VectorObjective(
            self.hand, self.desc.vector_fingers, cfg.vector.huber_delta, cfg.vector.beta, pinch_pairs=pairs
        )
        self.pinch = PinchSwitch(cfg.vector.pinch)
        self.human_stage = HumanStage(
            self.desc.vector_fingers,
            tuple(zip(self.vector_objective._pi.tolist(), self.vector_objective._pj.tolist())),
            self.desc.R_operator_to_palm,
            self.desc.vector_scaling,
            cfg.vector.pinch,
            self.desc.palm_normal,
            cfg.min_confidence,
        )
        self.tripod_idx = self.hand.finger_joints(TRIPOD_ROLES)
        self.twist_objective = TwistObjective(self.hand, self.tripod_idx, cfg.twist.weights)
        self._tripod_lo = self.hand.q_lower[self.tripod_idx] + 1e-3  # "at a joint limit" margins
        self._tripod_hi = self.hand.q_upper[self.tripod_idx] - 1e-3
        self._tripod_lo_list, self._tripod_hi_list = self._tripod_lo.tolist(), self._tripod_hi.tolist()
        self.vector_solver = make_solver(cfg.vector.solver.name, **cfg.vector.solver.options)
        self.twist_solver = make_solver(cfg.solver.name, **cfg.solver.options)
        self.arm = ArmCommander(cfg.arm)
        # the mount frame is fixed to the palm: its pose there, and the inverse (for the arm twist)
        self._T_palm_mount = self.hand.T_frame_to_palm(self.hand.neutral(), self.desc.mount_frame)
        self._T_mount_palm = np.linalg.inv(self._T_palm_mount)
        self._mount_is_palm = bool(np.array_equal(self._T_palm_mount, np.eye(4)))
        self.intent = IntentEstimator(cfg.intent)
        # the command stage (issue 14): glitch frames held, joint commands smoothed and rate-limited
        self.glitch_guard = GlitchGuard(cfg.command.glitch_jump, cfg.command.glitch_frames, anchor=True)
        v_max = self.hand.v_max.copy()  # a primary moves no faster than its mimic joints allow
        for m in getattr(self.hand, "mimic", ()):
            if m.multiplier != 0.0:
                v_max[m.primary] = min(v_max[m.primary], v_max[m.index] / abs(m.multiplier))
        self.command_filter = CommandFilter(cfg.command, v_max, self.hand.q_lower, self.hand.q_upper)
        self.ratchet = RatchetControl(
            self.hand, self.tripod_idx, cfg.twist.grip, cfg.vector.pinch.t_ramp, self._T_mount_palm
        )
        self._key = f"{self.desc.name}:"
        self.reset()

    @classmethod
    def from_config(cls, name_or_path: str | os.PathLike = "default", **overrides) -> Retargeter:
        """A retargeter from a bundled config name or TOML path; keyword overrides replace top-level
        fields (``mode``, ``robot``, ``solver``, ...)."""
        cfg = load_config(name_or_path)
        if overrides:
            cfg = cfg.replace(**overrides)
        return cls(cfg)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.hand.joint_names

    def warm_up(self) -> None:
        """Solve one problem of each stage (at the neutral pose, the robot's own tip vectors as targets)
        so that a compiled backend builds and loads its functions now, not on the first live frames
        (about 0.1 s per stage with casadi); then :meth:`reset`."""
        q = self.hand.neutral()
        obj = self.vector_objective
        P = obj.vectors(q)
        self._vector_stage(P, P[obj._pj] - P[obj._pi], 0.0)  # (0, 3) pinch targets without pinch terms
        try:
            self.twist_objective.latch(self._q_vec)
            self._refine(0.0)
        except DegenerateTripodError:
            pass
        self.reset()

    def reset(self) -> None:
        """Start a new stream: intent, filters, references and warm starts are forgotten."""
        self.intent.reset()
        self.glitch_guard.reset()
        self.command_filter.reset()  # the first command of a stream is where it starts
        self.pinch.reset()
        self._t_prev: float | None = None
        self.arm.reset()
        self.vector_solver.reset()
        self.twist_solver.reset()
        self._q_vec_raw = self.hand.neutral()
        self._q_vec = self.hand.neutral()
        self._q_cmd = self.hand.neutral()
        self._delta = np.zeros(len(self.tripod_idx))
        self._theta_carried = 0.0
        self._theta_episode = 0.0  # fingers' turning in this episode (θ_r)
        self._theta_arm_ep = 0.0  # arm's turning in this episode
        self._theta_arm_carried = 0.0
        self._arm_offset: tuple[np.ndarray, np.ndarray, float] | None = None  # axis, point, angle
        self._direction = 0.0  # expected turning direction for the next grip (+1, −1, 0)
        self._prerotation = 0.0  # pre-rotation of the pinch targets in force
        self._prerotation_next = 0.0  # ... and for the next grip, applied once the pinch let go
        self._e_act = np.zeros(3)
        self._c_act = np.zeros(3)
        self._latched = False
        self._tri = None  # the robot tripod of this frame's command, when active
        self._release: tuple[np.ndarray, float] | None = None  # fading correction after a grip
        self._axis_point = np.zeros(3)  # where the screw axis passes (palm frame), for the arm twist
        self._arm_line: tuple[np.ndarray, ...] | None = None  # (axis, point), that line in the mount frame
        self._grip_mem: GripMemory | None = None  # the last grip's axis (re-grasp place, clearance)
        self._w_place = 0.0  # ramped weights of the re-grasp terms (per m²)
        self._w_clear = 0.0
        self._T_base_palm = np.eye(4)  # the previous frame's commanded palm pose in the robot base frame
        # release retreat: tripod joints where the grip left them, where they retreat to, time elapsed
        self._retreat: tuple[np.ndarray, np.ndarray, float] | None = None
        self.ratchet.reset()  # the wrist ratchet's state (strategy "ratchet")
        self._arm_sent = self.arm.last.copy()  # the last arm command sent

    # ---- stages ----------------------------------------------------------------------------
    def matched(self, rec: Recording) -> Recording:
        """``rec`` itself when its hand is the robot's, its mirror image (truth included) when the config
        says ``mirror``; else :class:`dextwist.errors.HandednessError` naming the fix."""
        if needs_mirror(rec.hand, self.desc.hand, self.config.mirror, self.desc.name):
            return mirror_recording(rec)
        return rec

    def prepare(self, rec: Recording) -> HumanInputs:
        """The human stage of a whole recording in one vectorised pass (for :meth:`step_prepared`).
        A recording of the other hand is mirrored when the config says ``mirror``, else rejected
        (:class:`dextwist.errors.HandednessError`)."""
        rec = self.matched(rec)
        return self.human_stage.convert(
            rec.keypoints,
            rec.layout,
            rec.hand,
            frame=rec.frame,
            T_wrist_to_world=rec.wrist,
            confidence=rec.confidence,
        )

    def _pinch_target(self, inputs: HumanInputs, k: int) -> np.ndarray:
        """The pinch targets of frame k, turned by the grip's pre-rotation when one is in force."""
        pinch_target = inputs.pinch_target[k]
        if self._prerotation != 0.0:
            n = inputs.n_tripod_in_robot[k]
            if math.isfinite(n[0]):
                pinch_target = rotate_pair_vectors(pinch_target, n, self._prerotation)
        return pinch_target

    def _vector_stage(self, v_target: np.ndarray, pinch_target: np.ndarray, pinch_weight: float) -> float:
        cfg = self.config.vector
        obj = self.vector_objective
        obj.set_target(v_target, self._q_vec_raw, pinch_target, pinch_weight)
        prob = LeastSquaresProblem(
            residual=obj.residual,
            residual_jacobian=obj.residual_jacobian,
            x0=self._q_vec_raw,
            lower=self.hand.q_lower,
            upper=self.hand.q_upper,
            step_max=cfg.step_max,
            symbolic=obj.symbolic,
            key=self._key + "vector",
        )
        res = self.vector_solver.solve(prob)
        if all_finite(res.x):
            self._q_vec_raw = self.hand.clip(res.x)
        a = cfg.low_pass_alpha
        self._q_vec = self._q_vec_raw if a >= 1.0 else a * self._q_vec_raw + (1 - a) * self._q_vec
        return res.cost

    def _refine(self, theta_target: float) -> tuple[np.ndarray, float]:
        cfg = self.config.twist
        obj = self.twist_objective
        obj.set_target(theta_target, self._q_vec)
        base = self._q_vec[self.tripod_idx]
        lower = np.maximum(self.hand.q_lower[self.tripod_idx] - base, -cfg.delta_max)
        upper = np.minimum(self.hand.q_upper[self.tripod_idx] - base, cfg.delta_max)
        x0 = np.zeros_like(base) if cfg.refine == "restart" else self._delta
        prob = LeastSquaresProblem(
            residual=obj.residual,
            residual_jacobian=obj.residual_jacobian,
            x0=np.minimum(np.maximum(x0, lower), upper),
            lower=lower,
            upper=upper,
            step_max=cfg.step_max,
            symbolic=obj.symbolic,
            key=self._key + "twist",
            residual_batch=obj.residual_batch,
        )
        res = self.twist_solver.solve(prob)
        delta = res.x if all_finite(res.x) else np.zeros_like(base)
        self._delta = np.minimum(np.maximum(delta, lower), upper)
        return self.hand.clip(obj.q_of(self._delta)), res.cost

    # ---- the step ----------------------------------------------------------------------------
    def step(self, frame: HandFrame) -> RetargetResult:
        """Retarget one frame (in time order)."""
        t0 = time.perf_counter()
        if frame.hand != self.desc.hand and needs_mirror(
            frame.hand, self.desc.hand, self.config.mirror, self.desc.name
        ):
            frame = mirror_frame(frame)
        inputs = self.human_stage.convert_one(
            frame.keypoints,
            frame.layout,
            frame.hand,
            frame=frame.frame,
            T_wrist_to_world=frame.T_wrist_to_world,
            confidence=frame.confidence,
        )
        return self.step_prepared(inputs, 0, frame.timestamp, t0=t0)

    def step_prepared(
        self, inputs: HumanInputs, k: int, timestamp: float, *, t0: float | None = None
    ) -> RetargetResult:
        """Retarget frame ``k`` of inputs made by :meth:`prepare` (in time order); ``timestamp`` (s).
        Gives exactly what :meth:`step` gives for the same frame."""
        t0 = time.perf_counter() if t0 is None else t0
        self._t_frame = timestamp
        if not inputs.usable[k] or self._glitch(inputs, k, timestamp):
            self.command_filter.hold(timestamp)
            intent = self.intent.update(None, timestamp)
            return self._result(
                intent,
                held=True,
                t0=t0,
                vector_cost=float("nan"),
                twist_cost=float("nan"),
                arm_cmd=self._arm_command(None),
            )
        tips_in_palm = inputs.tips_in_palm[k]
        e = inputs.tip_distances[k].tolist()
        dt = timestamp - self._t_prev if self._t_prev is not None else 1.0 / 30.0
        self._t_prev = timestamp
        w_pinch = self.pinch.update(max(e), max(dt, 1e-4))
        if not self.pinch.engaged:  # the fingers have let go: the next grip's pre-rotation applies
            self._prerotation = self._prerotation_next
        pinch_target = self._pinch_target(inputs, k)
        self._grip_terms(pinch_target, w_pinch, max(dt, 1e-4), timestamp)
        vector_cost = self._vector_stage(inputs.v_target[k], pinch_target, w_pinch)
        intent = self.intent.update(
            tips_in_palm, timestamp, float(inputs.palm_length[k]), e_mean_raw=(e[0] + e[1] + e[2]) / 3.0
        )
        q = self._q_vec.copy()
        self._tri = None
        twist_cost = float("nan")
        if intent.deactivated or (not intent.active and self._latched):
            self._end_episode(dt)
        if intent.activated:
            self._begin_episode(intent)
        ratchet = self._ratchet_on
        arm_cmd = None
        if intent.active and self._latched:
            if ratchet:
                q[self.tripod_idx] = self.ratchet.hold(dt)
            elif self.config.mode == "dextwist":
                q, twist_cost = self._refine(intent.theta_target)
            q = self._safe(q)
            self._theta_episode, self._tri = self.twist_objective.measure(q)
            if ratchet:
                self._theta_arm_ep = intent.theta_target - self._theta_episode
                self.arm.command(inputs.T_palm_to_world[k])  # (the operator's pose, kept as the fallback)
                arm_cmd = self.ratchet.arm_turned(self._theta_arm_ep)
            elif self.config.mode == "dextwist" and self.config.twist.grip.arm_assist:
                g = self.config.twist.grip
                self._theta_arm_ep = arm_share(intent.theta_target - self._theta_episode, g.arm_deadband)
                self._arm_offset = (self.twist_objective.ref.a_ref, self._axis_point, self._theta_arm_ep)
        elif ratchet and self.ratchet.engaged:
            T_live = self.arm.command(inputs.T_palm_to_world[k])
            q, arm_cmd = self.ratchet.pause(q, self._q_cmd, dt, T_live, self._arm_sent, self.pinch.engaged)
            q = self._safe(q)
        else:
            if self._arm_offset is not None and not self.pinch.engaged:
                self._return_arm(dt)  # only once the fingers have let go of the object
            if self._retreat is not None:
                q = self._retreat_pose(q, dt)
            elif self._release is not None:
                q = self._fade_release(q, dt)
            q = self._safe(q)  # (the active branch's q is safe already)
        self._q_cmd = q
        if arm_cmd is None:
            arm_cmd = self._arm_command(inputs.T_palm_to_world[k])
        elif not is_rigid(arm_cmd, 1e-9):  # (the ratchet's) never non-rigid, non-finite or absurdly far
            arm_cmd = self._arm_sent.copy()
        self._arm_sent = arm_cmd
        self._T_base_palm = arm_cmd if self._mount_is_palm else arm_cmd @ self._T_mount_palm
        return self._result(
            intent,
            held=False,
            t0=t0,
            vector_cost=vector_cost,
            twist_cost=twist_cost,
            arm_cmd=arm_cmd,
        )

    def _grip_terms(self, pinch_target: np.ndarray, w_pinch: float, dt: float, t: float) -> None:
        """Set the vector stage's re-grasp terms from the last grip's memory (GripConfig): the place
        term while the operator pinches, the clearance after a grip while they do not; both ramp with
        the pinch weight (and at most at ``weight / pinch.t_ramp`` per second)."""
        g = self.config.twist.grip
        obj = self.vector_objective
        mem = self._grip_mem
        if mem is not None and t - mem.t_end > g.memory_time:
            mem = self._grip_mem = None
        if not obj.has_grip_rows:
            return
        pc = self.config.vector.pinch
        frac = min(1.0, w_pinch / pc.weight) if pc.weight > 0 else float(self.pinch.engaged)
        place_goal = g.place_weight * frac if mem is not None else 0.0
        released = mem is not None and not self._latched and math.isfinite(mem.t_end)
        # the clearance fades as the operator closes, or (clear_hold) only once the pinch weight is full
        fade = (0.0 if frac < 1.0 else 1.0) if g.clear_hold else frac
        clear_goal = g.clear_weight * (1.0 - fade) if released and g.clear_margin > 0 else 0.0
        t_ramp = max(pc.t_ramp, 1e-3)

        def ramp(w: float, goal: float, full: float) -> float:
            step = full * dt / t_ramp
            return w + max(-step, min(step, goal - w))

        self._w_place = ramp(self._w_place, place_goal, g.place_weight)
        self._w_clear = ramp(self._w_clear, clear_goal, g.clear_weight)
        if mem is None:
            self._w_place = self._w_clear = 0.0
            obj.set_grip_terms(None, None)
            return
        a, o = mem.in_palm(self._T_base_palm)
        place = (a, o + centroid_offset(pinch_target), self._w_place) if self._w_place > 0 else None
        clear = (a, o, mem.radius + g.clear_margin, self._w_clear) if self._w_clear > 0 else None
        obj.set_grip_terms(place, clear)

    # ---- episodes ----------------------------------------------------------------------------
    @property
    def _ratchet_on(self) -> bool:
        return self.config.mode == "dextwist" and self.config.twist.grip.strategy == "ratchet"

    def _begin_episode(self, intent: IntentState) -> None:
        q_latch = self._q_vec
        if self._ratchet_on:  # a re-grasp under way: the grip is where it closes
            q_latch = self.ratchet.latch_pose(self._q_vec, self._q_cmd, self._T_base_palm)
        try:
            ref = self.twist_objective.latch(q_latch)
        except DegenerateTripodError:
            self._latched = False
            return
        self._latched = True
        self._delta = np.zeros(len(self.tripod_idx))
        self._e_act, self._c_act = ref.e_ref.copy(), ref.c_ref.copy()
        self._release = None
        self._retreat = None
        tips = self.hand.tips_in_palm(q_latch, TRIPOD_ROLES)
        self._axis_point = circumcentre(tips)
        a = ref.a_ref
        _, rho = radial_offsets(tips, a, self._axis_point)
        o, T = self._axis_point.copy(), self._T_base_palm.copy()
        self._grip_mem = GripMemory(a.copy(), o, float(np.mean(rho)), T, radius_max=float(np.max(rho)))
        if self._ratchet_on:
            self.ratchet.begin(self._arm_sent, T, a, o, q_latch, tips)
        g = self.config.twist.grip
        if g.closure_ref == "human" and intent.tips_in_palm is not None:
            P = intent.tips_in_palm
            e_h = np.linalg.norm(P[[0, 0, 1]] - P[[1, 2, 2]], axis=1)
            ref.e_ref = self.config.vector.pinch.size_factor(P) * e_h

    def _end_episode(self, dt: float) -> None:
        g = self.config.twist.grip
        if self._ratchet_on and self.ratchet.engaged:
            self.ratchet.end(self._theta_arm_ep, self._retreat_target(self._q_cmd, adaptive=True))
        elif self.config.mode == "dextwist" and g.retreat > 0 and self._grip_mem is not None:
            self._retreat = self._retreat_target(self._q_cmd)
            if g.resume_from_retreat:
                # the vector stage goes on from where the hand goes (its warm start and smoothing
                # anchor): its pose moves out of the grip continuously, kept off the object by the
                # clearance, instead of being the pose it had beside the grip all along
                q_res = self._q_cmd.copy()
                q_res[self.tripod_idx] = self._retreat[1]
                self._q_vec_raw = q_res
                self._q_vec = q_res.copy()
        elif self.config.mode == "dextwist" and g.release_time > 0:
            self._release = (self._delta.copy(), g.release_time)
        theta_ep = self._theta_episode + self._theta_arm_ep
        self._theta_carried += theta_ep
        self._theta_arm_carried += self._theta_arm_ep
        g = self.config.twist.grip
        if g.direction == "previous" and abs(theta_ep) > np.radians(5.0):
            self._direction = float(np.sign(theta_ep))
        self._prerotation_next = -self._direction * g.prerotate
        self._theta_episode = 0.0
        self._theta_arm_ep = 0.0
        self._latched = False
        if self._grip_mem is not None:
            self._grip_mem.t_end = self._t_prev if self._t_prev is not None else 0.0

    def _retreat_target(
        self, q_end: np.ndarray, adaptive: bool = False
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Tripod joints (k,) at the grip's end and of the retreat: tips (palm frame) moved radially
        away from the grip's screw axis by ``retreat`` and along −a by ``retreat_lift`` (m), by a few
        damped Gauss-Newton steps on the tip positions (to within ``ratchet.IK_TOL``, or the closest the
        joint limits let them come)."""
        g = self.config.twist.grip
        idx = self.tripod_idx
        a, o = self._grip_mem.in_palm(self._T_base_palm)
        tips = self.hand.tips_in_palm(q_end, TRIPOD_ROLES)
        radial, rho = radial_offsets(tips, a, o)
        u = radial / np.maximum(rho, 1e-9)[:, None]
        # out to the grip's circle first (a tip pressed into the object), then by the retreat
        goal = (
            tips
            + (np.maximum(rho, self._grip_mem.radius_max) - rho + g.retreat)[:, None] * u
            - g.retreat_lift * a
        )
        q = solve_tips(self.hand, q_end, goal, TRIPOD_ROLES, idx, 20 if adaptive else 8, adaptive=adaptive)
        return q_end[idx].copy(), q[idx].copy(), 0.0

    def _retreat_pose(self, q: np.ndarray, dt: float) -> np.ndarray:
        """After a grip: the tripod joints move to the retreat over ``retreat_time``, then blend into the
        vector stage's pose ``q`` over as long again."""
        q_end, q_ret, t = self._retreat
        t += dt
        self._retreat = (q_end, q_ret, t)
        T = self.config.twist.grip.retreat_time
        s = min(1.0, t / T) if T > 0 else 1.0
        q_hold = q_end + s * (q_ret - q_end)
        # then, over as long again, into the vector stage's pose (which the clearance keeps off the
        # object while the operator's hand is open)
        b = min(1.0, max(0.0, t / T - 1.0)) if T > 0 else 1.0
        if b >= 1.0:
            self._retreat = None
            return q
        q = q.copy()
        q[self.tripod_idx] = (1.0 - b) * q_hold + b * q[self.tripod_idx]
        return self.hand.clip(q)

    def _fade_release(self, q: np.ndarray, dt: float) -> np.ndarray:
        """After a grip, the last correction of the tripod joints fades out linearly."""
        delta, left = self._release
        left -= dt
        if left <= 0:
            self._release = None
            return q
        self._release = (delta, left)
        q = q.copy()
        q[self.tripod_idx] += delta * (left / self.config.twist.grip.release_time)
        return self.hand.clip(q)

    def _return_arm(self, dt: float) -> None:
        """After a grip, the arm's extra rotation returns to zero at a constant rate."""
        axis, point, angle = self._arm_offset
        T = self.config.twist.grip.arm_return_time
        step = abs(angle) * dt / T if T > 0 else abs(angle)
        angle = angle - np.sign(angle) * min(step, abs(angle))
        self._arm_offset = None if angle == 0.0 else (axis, point, angle)

    def _arm_command(self, T_palm_world: np.ndarray | None) -> np.ndarray:
        """The arm command with the arm-assisted twist (a rotation about the screw axis)."""
        T = self.arm.command(T_palm_world)
        if self._arm_offset is None or self._arm_offset[2] == 0.0:
            return T
        axis, point, angle = self._arm_offset
        if self._arm_line is None or self._arm_line[0] is not axis or self._arm_line[1] is not point:
            # the line in the mount frame (T_mount_palm is rigid: the rotation about the line, seen
            # from the mount, is the rotation about the moved line); cached while axis and point hold
            R, p = self._T_mount_palm[:3, :3], self._T_mount_palm[:3, 3]
            self._arm_line = (axis, point, R @ axis, R @ point + p)
        T = then_rotate_about_line(T, self._arm_line[2], self._arm_line[3], angle)
        return T if is_rigid(T, 1e-9) else self._arm_sent.copy()  # never non-rigid or absurdly far

    def _glitch(self, inputs: HumanInputs, k: int, timestamp: float) -> bool:
        """Frame ``k`` jumps implausibly (GlitchGuard): the palm origin and the tripod tips in the world
        (in the palm frame when the frame has no world pose)."""
        if self.config.command.glitch_jump <= 0:
            return False
        T = inputs.T_palm_to_world[k]
        P = inputs.tips_in_palm[k]
        if math.isfinite(T[0, 3]):
            P = np.concatenate([P @ T[:3, :3].T + T[:3, 3], T[None, :3, 3]])
        else:  # (tips in the palm frame; the palm's origin does not move there)
            P = np.concatenate([P, np.zeros((1, 3))])
        return self.glitch_guard.is_glitch(P, timestamp)

    def _safe(self, q: np.ndarray) -> np.ndarray:
        """Never a NaN, never outside the limits (the last command instead), and through the command
        filter: smoothed, no joint faster than its velocity limit (CommandFilter)."""
        if not all_finite(q):
            q = self._q_cmd.copy()
        return self.hand.complete(self.command_filter(self.hand.clip(q), self._t_frame))

    def _result(
        self,
        intent: IntentState,
        *,
        held: bool,
        t0: float,
        vector_cost: float,
        twist_cost: float,
        arm_cmd: np.ndarray,
    ) -> RetargetResult:
        active = intent.active and self._latched
        nan = float("nan")
        axis_dev, closure, drift = nan, nan, nan
        if active and self._tri is not None:
            tri = self._tri
            ref = self.twist_objective.ref
            if not tri.degenerate:
                axis_dev = math.acos(min(1.0, abs(float(tri.normal @ ref.a_ref))))
                closure = max(abs(a - b) for a, b in zip(tri.closure.tolist(), self._e_act.tolist()))
                dc = tri.centroid - self._c_act
                drift = math.sqrt(float(dc @ dc))
        qt = self._q_cmd[self.tripod_idx].tolist()
        at_limit = any(map(operator.le, qt, self._tripod_lo_list)) or any(
            map(operator.ge, qt, self._tripod_hi_list)
        )
        return RetargetResult(
            q=self._q_cmd.copy(),
            q_vector=self._q_vec.copy(),
            joint_names=self.hand.joint_names,
            intent=intent,
            theta_robot=self._theta_carried + ((self._theta_episode + self._theta_arm_ep) if active else 0.0),
            theta_arm=self._theta_arm_carried + (self._theta_arm_ep if active else 0.0),
            theta_episode=self._theta_episode if active else 0.0,
            axis_dev=axis_dev,
            arm_cmd=arm_cmd,
            held=held,
            solve_time=time.perf_counter() - t0,
            vector_cost=vector_cost,
            twist_cost=twist_cost,
            closure_change=closure,
            centroid_drift=drift,
            at_limit=at_limit,
        )
