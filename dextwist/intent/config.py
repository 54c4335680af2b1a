"""Parameters of the intent estimator (:class:`IntentConfig`; ``[intent]`` in a config file,
docs/config.md)."""

from __future__ import annotations

from dataclasses import dataclass, field

from dextwist.intent.gate import GateConfig


@dataclass(frozen=True)
class IntentConfig:
    """Parameters of the intent estimator.

    Attributes:
        dtheta_max: largest twist rate (rad/s) integrated; faster increments are clipped, per frame
            (after frames that were not measured θ catches up at this rate over the next frames, not
            at once: the one frame let through at a release's end would otherwise carry all of it).
        axis_smoothing: EMA weight of a new normal in the stabilised axis a_task (0 = latched).
        outlier_deg: a normal further than this from a_task adds no twist.
        glitch_speed: a tip faster than this (m/s) for one frame is a glitch and is ignored.
        glitch_frames: after this many consecutive glitch frames the jump is accepted as real.
        twist_q: spectral density (rad²/s³) of the white angular acceleration of the twist's Kalman
            filter (:mod:`dextwist.intent.twist_filter`): the twist is measured once per frame as the
            least-squares in-plane rotation of the raw tips against the reference taken at activation
            (one reference per grip: no re-anchoring, so noise does not accumulate) and filtered by a
            constant-rate model (no lag on a steady twist); larger follows changes of rate faster.
        angle_sigma0: the per-frame angle noise (rad) assumed until the stream has shown its own
            (estimated online from the measurements' second differences, kept across grips).
        anchor_window: the grip's start is anchored on the frames of up to this long (s) before
            activation in which the tripod was already closed and settled (the gate's condition),
            measured by the same filter, not on the activation frame alone; the frames of the next
            ``anchor_window`` s refine the anchor too (fixed-point smoothing, :class:`TwistKalman`).
        rate_sigma0: σ (rad/s) of the twist rate at the reference frame.
        settle_noise: the gate's settling test (``v_settle``) never asks for a closure rate below
            this many times the rate the tips' tracking noise alone gives (0: the fixed threshold).
        open_tol: a tripod whose mean pairwise distance is further than this (m) from the grip's
            settled value is opening or closing, not turning: such frames are not measured (0
            disables this, and the release freeze with it). While the tripod closes further the
            settled value follows it; while it holds the settled value follows slowly
            (``open_follow``).
        filter_min_cutoff, filter_beta: One-Euro filter of the tips for the gate and the axis
            (``filter=False`` disables it; the twist is measured on the raw tips, see ``twist_q``).
        default_rate: frame rate (Hz) assumed for the first frame's interval.
        freeze_tol, freeze_noise: the release freeze (issue 14): while the mean raw tip distance is
            above the grip's settled value by more than ``max(freeze_tol, freeze_noise × tracking
            noise)`` m (well below ``open_tol``), the frame is not measured and θ is held; it resumes
            when the tripod comes back (the twist is measured against the grip's reference, so a
            held frame loses nothing). ``freeze_noise = 0`` disables.
        freeze_resume: once frozen (or skipped as opening), θ resumes only when the tripod is back
            within this share of the freeze threshold (hysteresis): under 4–6 mm of noise a release's
            distances cross the threshold back and forth, and each frame let through measured the
            release's turn (docs/intent.md "The release is not twist").
        rollback_tol, rollback_noise, rollback_window: the release roll-back (issue 14, docs/intent.md
            "Release roll-back"). When an episode ends, the frames just before it in which the tripod
            was already open wider than the grip (mean raw tip distance above the grip's settled value
            by more than ``max(rollback_tol, rollback_noise × tracking noise)`` m, in one unbroken run
            up to the end) were the release beginning, not twist: θ_task is set back to its value at
            the last frame before that run, looking back at most ``rollback_window`` s (0, the
            default, disables it: the robot then makes up the rolled-back twist in the next grip,
            which raised the per-grip truth RMSE; 0.3 s is the tuned value when it is on).
    """

    dtheta_max: float = 6.0
    axis_smoothing: float = 0.05
    outlier_deg: float = 45.0
    glitch_speed: float = 1.5
    glitch_frames: int = 3
    open_tol: float = 0.006
    open_follow: float = 0.05
    open_raw: bool = True
    twist_q: float = 30.0
    angle_sigma0: float = 0.05
    anchor_window: float = 0.2
    rate_sigma0: float = 0.3
    settle_noise: float = 1.5
    filter: bool = True
    filter_min_cutoff: float = 1.5
    filter_beta: float = 100.0
    default_rate: float = 30.0
    freeze_tol: float = 0.0025
    freeze_noise: float = 1.5
    freeze_resume: float = 0.5
    rollback_tol: float = 0.001
    rollback_noise: float = 0.5
    rollback_window: float = 0.0
    gate: GateConfig = field(default_factory=GateConfig)

    def __post_init__(self) -> None:
        from dextwist.pipeline.sections import check_range  # (here: the pipeline imports this module)

        for name, lo, hi, lo_open, hi_open in (
            ("dtheta_max", 0.0, None, True, False),
            ("axis_smoothing", 0.0, 1.0, False, False),
            ("outlier_deg", 0.0, 90.0, True, True),
            ("glitch_speed", 0.0, None, True, False),
            ("glitch_frames", 0, None, False, False),
            ("open_tol", 0.0, None, False, False),
            ("open_follow", 0.0, 1.0, False, False),
            ("twist_q", 0.0, None, True, False),
            ("angle_sigma0", 0.0, None, True, False),
            ("anchor_window", 0.0, None, False, False),
            ("rate_sigma0", 0.0, None, True, False),
            ("settle_noise", 0.0, None, False, False),
            ("filter_min_cutoff", 0.0, None, True, False),
            ("filter_beta", 0.0, None, False, False),
            ("default_rate", 0.0, None, True, False),
            ("freeze_tol", 0.0, None, False, False),
            ("freeze_noise", 0.0, None, False, False),
            ("freeze_resume", 0.0, 1.0, False, False),
            ("rollback_tol", 0.0, None, False, False),
            ("rollback_noise", 0.0, None, False, False),
            ("rollback_window", 0.0, None, False, False),
        ):
            check_range("intent", name, getattr(self, name), lo, hi, lo_open=lo_open, hi_open=hi_open)
