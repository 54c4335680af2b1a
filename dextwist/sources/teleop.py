"""The real-time teleoperation loop: source → retargeter → (simulation) → (viewer), with timing.

Latency is measured per processed frame from the message's receipt (the source stamps each frame in
its receiving thread as the message arrives) to the joint command (the retargeter's output handed to
the robot interface: the simulation's servo targets, or the end of ``Retargeter.step`` without a
simulation). It includes conversion, queueing and the whole retargeting step.

While the stream is lost the loop processes nothing, holds the last command (a simulation keeps
stepping with it), reports ``stream lost`` once per loss and ``stream back`` when frames resume.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from dextwist.errors import RecordingError
from dextwist.human.frame import HandFrame
from dextwist.recording import Recording


@dataclass
class TeleopReport:
    """Timing and counters of one teleoperation run (times in ms, rates in Hz)."""

    frames: int = 0  # frames retargeted
    held: int = 0  # of which the input was unusable (command held)
    wall_s: float = 0.0
    rate_hz: float = float("nan")  # achieved end-to-end rate over the processed frames
    latency_median_ms: float = float("nan")
    latency_p95_ms: float = float("nan")
    latency_max_ms: float = float("nan")
    step_median_ms: float = float("nan")  # Retargeter.step alone
    step_p95_ms: float = float("nan")
    received: int = 0
    dropped: int = 0
    lost_events: int = 0
    reconnects: int = 0
    untracked: int = 0
    sim_frames: int = 0
    messages: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> str:
        return (
            f"{self.frames} frames in {self.wall_s:.1f} s: {self.rate_hz:.1f} Hz end to end; latency "
            f"(receipt → joint command) median {self.latency_median_ms:.2f} ms, p95 "
            f"{self.latency_p95_ms:.2f} ms, max {self.latency_max_ms:.2f} ms; retarget step median "
            f"{self.step_median_ms:.2f} ms, p95 {self.step_p95_ms:.2f} ms; received {self.received}, "
            f"dropped {self.dropped}, held {self.held}, stream lost {self.lost_events}×, reconnects "
            f"{self.reconnects}"
        )


class FrameRecorder:
    """Collects every received frame (hook it to ``AVPSource.on_frame``) and makes a Recording."""

    def __init__(self) -> None:
        self.frames: list[HandFrame] = []

    def __call__(self, frame: HandFrame) -> None:
        self.frames.append(frame)

    def recording(self) -> Recording:
        fs = list(self.frames)
        if not fs:
            raise RecordingError("no frames were received")
        L = fs[0].layout
        t0 = fs[0].timestamp
        wrist = None
        if any(f.T_wrist_to_world is not None for f in fs):
            nan = np.full((4, 4), np.nan)
            wrist = np.array([nan if f.T_wrist_to_world is None else f.T_wrist_to_world for f in fs])
        return Recording(
            keypoints=np.array([f.keypoints for f in fs]),
            layout=L,
            timestamps=np.array([f.timestamp - t0 for f in fs]),
            hand=fs[0].hand,
            wrist=wrist,
            frame="world",
        )


class LiveSim:
    """The PyBullet simulation (``dextwist.sim``) driven in real time by teleoperation commands.

    Physics advances by the wall time between commands (in steps of the config's ``time_step``, at most
    ``max_substeps`` per call); an object (the config's) is placed at the robot tripod at the first grip.
    """

    def __init__(self, rt, config=None, max_substeps: int = 12) -> None:
        from dextwist.sim.config import SimConfig
        from dextwist.sim.scene import SimScene

        self.rt = rt
        self.config = config or SimConfig()
        self.scene = SimScene(rt.desc, self.config)
        self.obj = None
        self.max_substeps = max_substeps
        self._t = None
        self.frames = 0

    def command(self, r) -> None:
        """Send the joint targets of result ``r`` (the moment the command is issued)."""
        if self._t is None:
            self.scene.reset(r.q, r.arm_cmd)
        hold = self.config.hand.hold_base
        if (
            hold == "never"
            or (hold == "grip" and not r.intent.active)
            or (hold == "object" and self.obj is None)
        ):
            self.scene.set_base_target(r.arm_cmd)
        ref = r.grip.reference if r.grip is not None else None
        if self.obj is None and r.intent.active and ref is not None and np.isfinite(r.axis_dev):
            from dextwist.sim.objects import add_object

            axis = self.scene.T_world_palm()[:3, :3] @ ref.a_ref
            self.obj = add_object(self.scene, self.config.object, axis=axis)
        self.scene.send_targets(r.q)
        self.frames += 1

    def advance(self, q=None) -> None:
        """Step the physics up to now with target q (None: the last target, i.e. hold)."""
        now = time.perf_counter()
        if self._t is None:
            self._t = now
            n = 1
        else:
            n = int((now - self._t) / self.config.time_step)
            if n <= 0:
                return
            self._t += n * self.config.time_step
            if n > self.max_substeps:  # fell behind: do not try to catch up
                n, self._t = self.max_substeps, now
        self.scene.step(n, q)

    def object_state(self) -> tuple[np.ndarray, float] | None:
        """Pose (4, 4) of the object's turning part in the robot palm frame and its radius, or None."""
        if self.obj is None:
            return None
        T = np.linalg.inv(self.scene.T_world_palm()) @ self.obj.T_world_turning()
        return T, float(self.obj.placement.radius)

    def close(self) -> None:
        self.scene.close()


def run_teleop(
    source,
    rt,
    *,
    duration: float | None = None,
    sim: LiveSim | None = None,
    viewer=None,
    builder=None,
    every: bool = False,
    should_stop: Callable[[], bool] | None = None,
    status_every: float = 1.0,
    log: Callable[[str], None] | None = print,
    reset: bool = True,
) -> TeleopReport:
    """Run the loop until ``duration`` s have passed since the start, ``should_stop()`` is true or
    Ctrl-C; returns the timing report.

    Args:
        source: a started :class:`~dextwist.sources.avp.AVPSource` (or anything with ``get``,
            ``latest``, ``lost``, ``stats``).
        rt: the :class:`~dextwist.pipeline.retargeter.Retargeter`.
        sim: a :class:`LiveSim` or None.
        viewer, builder: a :class:`~dextwist.viz.live.BackgroundViewer` and the
            :class:`~dextwist.viz.states.FrameBuilder` of its scene, or None.
        every: process every frame in order (default: always the newest, dropping stale ones, which is
            what real-time control wants when the retargeter falls behind).
    """
    if reset:
        rt.reset()
    rep = TeleopReport()
    lat: list[float] = []
    steps: list[float] = []
    t_cmds: list[float] = []
    start = time.perf_counter()
    last_status = start
    last_wait = start
    lost_reported = False
    last_result = last_frame = None

    def say(msg: str) -> None:
        rep.messages.append(msg)
        if log is not None:
            log(msg)

    def show(frame, r, status: str) -> None:
        if viewer is None or builder is None:
            return
        ref = r.grip.reference if r.grip is not None else None
        obj = sim.object_state() if sim is not None else None

        def make():
            f = builder.from_step(frame, r, status=status, ref=ref)
            if obj is not None:
                f.object_pose, f.object_radius = obj
                f.object_angle = 0.0
            return f

        viewer.submit(make)

    try:
        while True:
            now = time.perf_counter()
            if duration is not None and now - start >= duration:
                break
            if should_stop is not None and should_stop():
                break
            frame = source.get(0.02) if every else source.latest(0.02)
            if frame is None:
                if source.stats.connects == 0 and now - last_wait >= 2.0:
                    last_wait = now
                    err = source.stats.last_error
                    where = getattr(source, "target", "the source")
                    say(f"waiting for the stream at {where}" + (f" ({err})" if err else ""))
                if source.lost and source.stats.connects > 0 and not lost_reported:
                    lost_reported = True
                    say("stream lost: holding the last command")
                    if last_result is not None:
                        show(last_frame, last_result, "stream lost")
                if sim is not None and last_result is not None:
                    sim.advance(None)
                continue
            if lost_reported:
                lost_reported = False
                say("stream back")
            t0 = time.perf_counter()
            r = rt.step(frame)
            t1 = time.perf_counter()
            if sim is not None:
                sim.command(r)
            t_cmd = time.perf_counter()
            lat.append(t_cmd - frame.timestamp)
            steps.append(t1 - t0)
            t_cmds.append(t_cmd)
            rep.held += int(r.held)
            last_result, last_frame = r, frame
            if sim is not None:
                sim.advance(r.q)
            show(frame, r, "")
            if log is not None and status_every and t_cmd - last_status >= status_every:
                last_status = t_cmd
                recent = np.asarray(lat[-240:]) * 1e3
                k = min(len(t_cmds), 240)
                span = t_cmds[-1] - t_cmds[-k]
                rate = (k - 1) / span if k > 1 and span > 0 else float("nan")
                log(
                    f"[teleop] {rate:6.1f} Hz, latency median {np.median(recent):.2f} ms p95 "
                    f"{np.percentile(recent, 95):.2f} ms, theta_task {np.degrees(r.intent.theta_task):+.1f} "
                    f"deg theta_robot {np.degrees(r.theta_robot):+.1f} deg"
                    f"{' (grip)' if r.intent.active else ''}"
                )
    except KeyboardInterrupt:
        say("interrupted")
    rep.wall_s = time.perf_counter() - start
    rep.frames = len(lat)
    if lat:
        L = np.asarray(lat) * 1e3
        S = np.asarray(steps) * 1e3
        rep.latency_median_ms = float(np.median(L))
        rep.latency_p95_ms = float(np.percentile(L, 95))
        rep.latency_max_ms = float(L.max())
        rep.step_median_ms = float(np.median(S))
        rep.step_p95_ms = float(np.percentile(S, 95))
    if len(t_cmds) > 1 and t_cmds[-1] > t_cmds[0]:
        rep.rate_hz = (len(t_cmds) - 1) / (t_cmds[-1] - t_cmds[0])
    st = source.stats
    rep.received, rep.dropped, rep.lost_events = st.received, st.dropped, st.lost_events
    rep.reconnects, rep.untracked = st.reconnects, st.untracked
    rep.sim_frames = sim.frames if sim is not None else 0
    return rep
