"""The DexTwist pipeline: one straight line of stages per frame.

human stage → vector stage → gate and intent → grip strategy → safety → result

- human stage (:mod:`.human_stage`): keypoints → palm frames, tripod tips, the vector targets;
- vector stage (:class:`.stages.VectorStage`): the nominal configuration, with the pinch terms and
  the grip levers that act on it (:mod:`.regrasp`);
- gate and intent (:mod:`dextwist.intent`): whether a grip is held, its axis and target angle; a grip
  is latched when the gate opens and ended when it closes;
- grip strategy (:mod:`.strategies`): who turns a latched grip (fingers, ratchet, or nothing);
- safety (:mod:`.safety`): never a NaN, never outside the joint limits;
- result (:mod:`.result`): the command, the angles and the grip's diagnostics.
"""

from __future__ import annotations

import dataclasses
import os
import time

import numpy as np

from dextwist.errors import DegenerateTripodError, InputError
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.handedness import check_label, mirror_frame, mirror_recording, needs_mirror
from dextwist.human.frame import HandFrame
from dextwist.intent.estimator import IntentEstimator, IntentState
from dextwist.intent.filters import GlitchGuard
from dextwist.pipeline.arm import ArmCommander
from dextwist.pipeline.config import RetargeterConfig, default_robot, load_config
from dextwist.pipeline.gate import GripGate
from dextwist.pipeline.human_stage import HumanInputs, HumanStage
from dextwist.pipeline.pinch import PinchSwitch
from dextwist.pipeline.regrasp import RegraspLevers
from dextwist.pipeline.result import EpisodeMeter, RetargetResult
from dextwist.pipeline.safety import CommandSafety
from dextwist.pipeline.stages import TwistStage, VectorStage
from dextwist.pipeline.strategies import LatchedGrip, StrategyFrame, make_strategy
from dextwist.recording import Recording
from dextwist.robot.model import RobotHand

__all__ = ["RetargetResult", "Retargeter"]


class Retargeter:
    """Stateful retargeter of one hand stream onto one robot hand.

    Use :meth:`from_config` (a bundled config name or a TOML path), then :meth:`step` per frame in order.

    Attributes:
        strategy: the grip strategy (``fingers``, ``ratchet``, or ``vector`` when ``mode = "vector"``).
        vector, twist: the two solving stages; levers: the grip levers on the vector stage;
        safety: the last stage (its ``last`` is the last command sent).
    """

    def __init__(self, config: RetargeterConfig | None = None) -> None:
        cfg = config or load_config("default")
        if not cfg.robot:  # (a config made in code without one) the bundled default's robot
            cfg = dataclasses.replace(cfg, robot=default_robot())
        self.config = cfg
        self.hand = RobotHand.load(cfg.robot)
        self.desc = self.hand.desc
        key = f"{self.desc.name}:"
        self.vector = VectorStage(self.hand, cfg.vector, key)
        self.pinch = PinchSwitch(cfg.vector.pinch)
        obj = self.vector.objective
        self.human_stage = HumanStage(
            self.desc.vector_fingers,
            obj.pinch_index_pairs,
            self.desc.R_operator_to_palm,
            self.desc.vector_scaling,
            cfg.vector.pinch,
            self.desc.palm_normal,
            cfg.min_confidence,
        )
        self.tripod_idx = self.hand.finger_joints(TRIPOD_ROLES)
        self.twist = TwistStage(self.hand, self.tripod_idx, cfg.twist, cfg.solver, key)
        self.intent = IntentEstimator(cfg.intent)
        self.arm = ArmCommander(cfg.arm)
        # the mount frame is fixed to the palm: the palm's pose in the mount frame
        T_palm_mount = self.hand.T_frame_to_palm(self.hand.neutral(), self.desc.mount_frame)
        self.T_mount_palm = np.linalg.inv(T_palm_mount)
        self._mount_is_palm = bool(np.array_equal(T_palm_mount, np.eye(4)))
        self.levers = RegraspLevers(cfg.twist.grip, cfg.vector.pinch)
        self.safety = CommandSafety(self.hand, cfg.command)
        c = cfg.command  # a frame whose tips or palm jump implausibly is held like a missing one
        self.glitch_guard = GlitchGuard(c.glitch_jump, c.glitch_frames, anchor=True, relative=False)
        self._glitch_on = c.glitch_jump > 0
        idx = self.tripod_idx
        self.meter = EpisodeMeter(self.twist.objective, self.hand.q_lower[idx], self.hand.q_upper[idx])
        name = "vector" if cfg.mode == "vector" else cfg.twist.grip.strategy
        self.strategy = make_strategy(name, self)
        grip_parts = (self.meter, self.levers, self.strategy, cfg.twist.grip.closure_ref, cfg.vector.pinch)
        self.gate = GripGate(self.hand, self.twist.objective, *grip_parts)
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

    @property
    def vector_objective(self):
        return self.vector.objective

    @property
    def twist_objective(self):
        return self.twist.objective

    @property
    def twist_solver(self):
        return self.twist.solver

    @property
    def grip(self) -> LatchedGrip | None:
        """The latched grip (None outside a grip)."""
        return self.meter.grip

    @property
    def T_base_palm(self) -> np.ndarray:
        """(4, 4) the commanded palm pose of the last frame in the robot base frame."""
        return self._T_base_palm

    def warm_up(self) -> None:
        """Solve one problem of each stage (at the neutral pose, the robot's own tip vectors as targets)
        so that a compiled backend builds and loads its functions now, not on the first live frames
        (about 0.1 s per stage with casadi); then :meth:`reset`."""
        obj = self.vector.objective
        P = obj.vectors(self.hand.neutral())
        self.vector.solve(P, obj.pair_vectors(P), 0.0)  # (0, 3) pinch targets without pinch terms
        try:
            self.twist.objective.latch(self.vector.q)
            self.twist.refine(self.vector.q, 0.0)
        except DegenerateTripodError:
            pass
        self.reset()

    def reset(self) -> None:
        """Start a new stream: intent, filters, references and warm starts are forgotten."""
        for part in (self.intent, self.pinch, self.arm, self.vector, self.twist, self.levers):
            part.reset()
        for part in (self.safety, self.glitch_guard, self.meter, self.strategy, self.gate):
            part.reset()
        self._t_prev: float | None = None
        self._t_sent: float | None = None  # the last frame a command was sent for (held or not)
        self._T_base_palm = np.eye(4)  # the previous frame's commanded palm pose (robot base frame)
        self._arm_sent = self.arm.last.copy()  # the last arm command sent

    # ---- the human stage -----------------------------------------------------------------------
    def matched(self, rec: Recording) -> Recording:
        """``rec`` itself when its hand is the robot's, its mirror image (truth included) when the config
        says ``mirror``; else :class:`dextwist.errors.HandednessError` naming the fix (also for a
        recording whose keypoints are plainly the other hand's than its label)."""
        check_label(rec)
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

    # ---- the step ----------------------------------------------------------------------------
    def step(self, frame: HandFrame) -> RetargetResult:
        """Retarget one frame (in time order: a frame whose time does not advance is held)."""
        t0 = time.perf_counter()
        if not isinstance(frame, HandFrame):
            raise InputError(f"Retargeter.step takes a dextwist.HandFrame, got {type(frame).__name__}")
        if self._t_sent is not None and not frame.timestamp > self._t_sent:  # repeated, or earlier
            return self._held(self._t_sent, t0)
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
        guard = self.glitch_guard if self._glitch_on else None  # a frame that jumps implausibly is held
        if not inputs.usable[k] or (guard is not None and guard.is_glitch(inputs.watched(k), timestamp)):
            return self._held(timestamp, t0)
        e = inputs.tip_distances[k].tolist()
        dt = timestamp - self._t_prev if self._t_prev is not None else 1.0 / 30.0
        self._t_prev = timestamp
        dt_sent, self._t_sent = (timestamp - self._t_sent if self._t_sent is not None else dt), timestamp
        vector_cost = self._vector_stage(inputs, k, max(e), dt, timestamp)
        intent = self.intent.update(
            inputs.tips_in_palm[k],
            timestamp,
            float(inputs.palm_length[k]),
            e_mean_raw=(e[0] + e[1] + e[2]) / 3.0,
        )
        f = StrategyFrame(
            q_vector=self.vector.q.copy(),
            q_last=self.safety.last,
            dt=dt,
            dt_sent=dt_sent,
            theta_target=intent.theta_target,
            T_live=self.arm.command(inputs.T_palm_to_world[k]),
            T_sent=self._arm_sent,
            T_base_palm=self._T_base_palm,
            pinch_engaged=self.pinch.engaged,
            theta_carry=intent.theta_task - intent.theta_target - self.meter.theta_carried,
        )
        self.gate.update(intent, f, self._t_prev)
        _, arm_cmd, twist_cost = self._strategy_and_safety(intent, f, timestamp)
        arm_cmd = self.safety.arm(arm_cmd, self._arm_sent)
        self._arm_sent = arm_cmd
        self._T_base_palm = arm_cmd if self._mount_is_palm else arm_cmd @ self.T_mount_palm
        return self._result(intent, arm_cmd, t0, vector_cost, twist_cost, held=False)

    # ---- the stages ----------------------------------------------------------------------------
    def _vector_stage(self, inputs: HumanInputs, k: int, e_max: float, dt: float, t: float) -> float:
        """The pinch switch, the grip levers' terms and the vector solve of frame ``k``."""
        dt_pos = max(dt, 1e-4)
        w_pinch = self.pinch.update(e_max, dt_pos)
        engaged = self.pinch.engaged
        pinch_target = self.levers.pinch_target(inputs.pinch_target[k], inputs.n_tripod_in_robot[k], engaged)
        pc = self.config.vector.pinch
        frac = min(1.0, w_pinch / pc.weight) if pc.weight > 0 else float(engaged)
        latched = self.meter.grip is not None
        obj = self.vector.objective
        self.levers.set_terms(obj, pinch_target, frac, dt_pos, t, latched, self._T_base_palm)
        return self.vector.solve(inputs.v_target[k], pinch_target, w_pinch)

    def _strategy_and_safety(
        self, intent: IntentState, f: StrategyFrame, t: float
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """The joint command at ``t`` (s) after the safety stage (the robot tripod is measured on
        it), the arm command and the twist cost."""
        grip = self.meter.grip
        if intent.active and grip is not None:
            cmd = self.strategy.during(f, grip)
            q = self.safety.filter(cmd.q, t)
            turn = self.strategy.turn(f, grip, self.meter.measure(q))
            self.meter.theta_arm = turn.theta_arm
            return q, turn.arm_cmd, cmd.twist_cost
        q, arm_cmd = self.strategy.between(f)
        return self.safety.filter(q, t), arm_cmd, float("nan")

    def _held(self, timestamp: float, t0: float) -> RetargetResult:
        """An unusable frame (missing keypoints or a glitch): the last command is held."""
        self.safety.hold(timestamp)
        self._t_sent = timestamp
        intent = self.intent.update(None, timestamp)
        arm_cmd = self.safety.arm(self.strategy.arm_command(self.arm.command(None)), self._arm_sent)
        nan = float("nan")
        return self._result(intent, arm_cmd, t0, nan, nan, held=True)

    def _result(
        self,
        intent: IntentState,
        arm_cmd: np.ndarray,
        t0: float,
        vector_cost: float,
        twist_cost: float,
        held: bool,
    ) -> RetargetResult:
        return self.meter.result(
            intent,
            self.safety.last,
            self.vector.q,
            self.tripod_idx,
            joint_names=self.hand.joint_names,
            arm_cmd=arm_cmd,
            held=held,
            vector_cost=vector_cost,
            twist_cost=twist_cost,
            solve_time=time.perf_counter() - t0,
        )
