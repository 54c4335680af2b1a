"""Physics evaluation (design §6, the analog of the paper's Table II): the simulated object's angle
against the operator's intent θ_task.

The object's joint angle plays the part of the paper's ArUco marker. It is compared with θ_task while the
tripod gate is active, after aligning it by its value at the first activation (the object is placed
there with angle 0, while θ_task may already be a little off zero): φ(t) = object(t) − object(t0) +
θ_task(t0). Angles in radians in, degrees out; forces in N; slip in mm.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field

import numpy as np

from dextwist.evaluation import Method
from dextwist.evaluation.metrics import concat, nanmean, pearson, render_table
from dextwist.pipeline.retargeter import Retargeter
from dextwist.recording import Recording
from dextwist.sim.config import SimConfig

#: a grip is lost when fewer than this many tripod tips touch ...
LOST_MIN_TIPS = 2
#: ... for more than this share of the grip's frames (a tip touches in a frame when it is in contact for
#: at least half of the frame's physics steps)
LOST_SHARE = 0.5
#: a grip slipped when its tips touch but the object turned less than this share of an intended turn of
#: at least SLIP_MIN_TURN (rad) in the intended direction (touching tips that carry no load: the LEAP's
#: re-grasps on regrasp_quick tuning seed 3 turned the cap 0–6° for 34–56°)
SLIP_SHARE = 0.5
SLIP_MIN_TURN = np.radians(10.0)


def aligned_object_angle(r: dict[str, np.ndarray]) -> np.ndarray:
    """φ (T,) rad: the object angle aligned to θ_task at the placement frame; NaN before placement."""
    t0 = int(r["object_frame"])
    if t0 < 0:
        return np.full(len(r["theta_task"]), np.nan)
    return r["object_angle"] - r["object_angle"][t0] + r["theta_task"][t0]


def true_twist(r: dict[str, np.ndarray]) -> np.ndarray | None:
    """(T,) rad the generator's true twist the object should follow: the operator's cap's own angle in
    the world (``truth_theta_world``, world-fixed caps) or else ``truth_theta``; None without truth."""
    for key in ("truth_theta_world", "truth_theta"):
        if key in r:
            return np.asarray(r[key], dtype=float)
    return None


def aligned_truth_angle(r: dict[str, np.ndarray]) -> np.ndarray:
    """φ_true (T,) rad: the object angle aligned to the true twist (:func:`true_twist`) at the placement
    frame (NaN before placement, or everywhere without truth)."""
    t0 = int(r["object_frame"])
    truth = true_twist(r)
    if t0 < 0 or truth is None:
        return np.full(len(r["theta_task"]), np.nan)
    return r["object_angle"] - r["object_angle"][t0] + truth[t0]


def _forces(r: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(T, 3) mean and (T, 3) peak normal force per frame and tripod finger (N)."""
    f = np.asarray(r["contact_force"])
    return f, np.asarray(r.get("contact_force_peak", f))


@dataclass(frozen=True)
class GripStats:
    """One grip (episode) of one run: its frames, turns (rad) of intent, robot tripod and object,
    whether it was lost, and the normal force per tripod finger (thumb, index, middle; N): ``peak_force``
    (3,) the largest of one physics step, ``mean_force`` (3,) the mean over the grip's frames in which
    that finger touches (0 if it never does)."""

    episode: int
    first: int
    last: int
    d_task: float
    d_robot: float
    d_object: float
    tips_share: float
    lost: bool
    peak_force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    mean_force: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def slipped(self) -> bool:
        """Not lost, but the object turned less than ``SLIP_SHARE`` of the intended turn (of at least
        ``SLIP_MIN_TURN``) in its direction: the tips touch without holding."""
        want = abs(self.d_task)
        turned = self.d_object * np.sign(self.d_task)
        return not self.lost and want >= SLIP_MIN_TURN and turned < SLIP_SHARE * want


def grips(r: dict[str, np.ndarray]) -> list[GripStats]:
    """Per-grip figures of one simulated run (only grips after the object's placement)."""
    a = np.asarray(r["active"], bool)
    ep = np.asarray(r["episode"])
    phi = aligned_object_angle(r)
    touching = np.asarray(r["contact_frac"]) >= 0.5
    f_mean, f_peak = _forces(r)
    out = []
    for k in np.unique(ep[a]):
        idx = np.flatnonzero(a & (ep == k))
        idx = idx[np.isfinite(phi[idx])]  # (the first grip counts from the object's placement on)
        if not len(idx):
            continue
        i0, i1 = idx[0], idx[-1]
        before = i0 - 1 if i0 > 0 and np.isfinite(phi[i0 - 1]) else i0
        share = float(np.mean(touching[idx].sum(axis=1) >= LOST_MIN_TIPS))
        on = touching[idx]
        n_on = on.sum(axis=0)
        mean_f = np.where(n_on > 0, (f_mean[idx] * on).sum(axis=0) / np.maximum(n_on, 1), 0.0)
        out.append(
            GripStats(
                int(k),
                int(i0),
                int(i1),
                float(r["theta_task"][i1] - r["theta_task"][before]),
                float(r["theta_robot"][i1] - r["theta_robot"][before]),
                float(phi[i1] - phi[before]),
                share,
                share < 1.0 - LOST_SHARE,
                f_peak[idx].max(axis=0),
                mean_f,
            )
        )
    return out


@dataclass(frozen=True)
class SimMetrics:
    """Table II figures of one method over several runs (pooled active frames)."""

    rmse_deg: float
    mae_deg: float
    rho: float
    grip_rmse_deg: float
    grip_ratio: float
    robot_rmse_deg: float
    object_vs_robot_rmse_deg: float
    rotation_deg: float
    intent_rotation_deg: float
    net_rotation_deg: float
    grips: int
    lost_grips: int
    contact_pct: float
    force_n: float
    slip_mm_per_grip: float
    tip_travel_mm: float
    idle_turn_deg: float
    q_error_deg: float
    closure_mm: float
    drift_mm: float
    cmd_orbit_ratio: float
    cmd_gap_range_mm: float
    release_jump_deg: float
    runs: int
    truth_rmse_deg: float = float("nan")
    truth_rho: float = float("nan")
    idle_max_deg: float = float("nan")
    tip_travel_max_mm: float = float("nan")
    peak_force_n: float = float("nan")
    grip_force_n: float = float("nan")
    key_unlock_sessions: int = -1
    key_opened: int = -1
    key_pressed: int = -1
    key_press_max_nm: float = float("nan")
    key_open_time_s: float = float("nan")
    slipped_grips: int = 0

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def sim_metrics(results: Sequence[dict[str, np.ndarray]]) -> SimMetrics:
    """Pool several simulated runs (as from :func:`dextwist.sim.episode.run_sim`).

    ``rmse/mae/rho``: the aligned object angle φ against θ_task over the active frames;
    ``grip_rmse``: the same per grip (both counted from the frame before the grip: what a grip turns,
    without what earlier grips and the pauses between them left behind); ``grip_ratio``: Σ of the object's
    turn per grip in the intended direction / Σ |intended turn per grip|;
    ``robot_rmse``: θ_robot against θ_task (the kinematic Table I figure on the same frames);
    ``object_vs_robot_rmse``: φ against θ_robot (what the physics loses);
    ``rotation``: Σ over grips of |object turn| (deg, summed over runs; ``intent_rotation`` the same
    for θ_task); ``net_rotation``: mean |φ(end) − φ(t0)| per run; ``lost_grips``: grips in which fewer
    than 2 tripod tips touch for most of the grip; ``slipped_grips``: grips not lost whose object turned
    less than half of an intended turn of 10° or more (:attr:`GripStats.slipped`); ``contact_pct``:
    active frames with ≥ 2 tips touching;
    ``force_n``: mean normal force of a touching tip; ``slip_mm_per_grip``: tangential sliding summed over
    the three tips per grip (the speed integrated over every physics step: contact jitter counts too);
    ``tip_travel_mm``: how far a tip moves along the rim relative to the object during a grip, by sliding
    or rolling — the largest |Δ tip orbit − Δ object angle| · R from the grip's first frame with ≥ 2
    tips touching (:func:`_first_held`) to its end, mean over grips and the three tips (0 for a rigid
    grip: the tips and the object turn together); ``idle_turn``: mean |object
    turn| between grips (gate off; fingers dragging the object while they let go or come back);
    ``q_error``: mean |q_actual − q_target| of the tripod joints while active;
    ``closure_mm``/``drift_mm``: the kinematic grip figures (§3.11);
    ``cmd_orbit_ratio``: how far the *commanded* tip-sphere centres orbit the object's axis during a grip
    (mean of the three, in the intended direction) per unit of intended turn (1 = the command turns the
    contacts about the object as intended; it is what a rigid grip would give without slip or rolling);
    ``cmd_gap_range_mm``: mean over grips and tips of how much the commanded sphere's gap to the rim
    varies during a grip (a held grip keeps it constant; the servos saturate where it goes negative and
    the tip leaves where it goes positive); ``release_jump_deg``: mean largest tripod-joint step of the
    command in the frame after a grip ends (the refinement's residual dropped at once);
    ``truth_rmse``/``truth_rho``: the object angle aligned to the generator's true twist
    (:func:`aligned_truth_angle`, :func:`true_twist`) against it, over the frames after placement
    in which the gate or the truth says a grip is on (NaN without truth); ``idle_max``: the worst
    run's summed |Δ object angle| over the frames with no grip on (after placement: the pauses and
    the end); ``tip_travel_max``: the worst grip's largest tip travel (mm); ``peak_force``: the
    largest normal force of one tripod finger in one physics step in any grip (N); ``grip_force``:
    the mean over grips of each grip's mean normal force of a touching finger (N); ``key_*``: for
    runs of a key (:func:`dextwist.sim.key.key_metrics`; −1 / NaN otherwise): how many runs unlock,
    how many of those reached the open angle, how many pressed the key against its stop by more than
    the detent torque, the largest press (N·m) and the mean time to open (s).
    """
    e_o, e_r, e_or, phis, tasks, e_g = [], [], [], [], [], []
    g_obj = g_task = 0.0
    orb, orb_task, gap_range, jumps, travel = 0.0, 0.0, [], [], []
    rot = irot = 0.0
    nets, forces, qerr, closure, drift, idle = [], [], [], [], [], []
    n_grips = lost = slipped = 0
    contact_frames = active_frames = 0
    slip_total = 0.0
    e_t, phis_t, truths, idle_runs, peaks, grip_forces = [], [], [], [], [], []
    for r in results:
        a = np.asarray(r["active"], bool)
        phi = aligned_object_angle(r)
        ok = a & np.isfinite(phi)
        th, tr = r["theta_task"], r["theta_robot"]
        e_o.append(phi[ok] - th[ok])
        e_r.append(tr[ok] - th[ok])
        e_or.append(phi[ok] - tr[ok])
        phis.append(phi[ok])
        tasks.append(th[ok])
        touching = np.asarray(r["contact_frac"]) >= 0.5
        contact_frames += int(np.sum(touching[ok].sum(axis=1) >= LOST_MIN_TIPS))
        active_frames += int(ok.sum())
        f = np.asarray(r["contact_force"])[ok]
        forces.append(f[touching[ok]])
        slip_total += float(np.asarray(r["contact_slip"])[ok].sum())
        truth = true_twist(r)
        if truth is not None:
            phi_t = aligned_truth_angle(r)
            sel_t = np.isfinite(phi_t) & (a | np.asarray(r.get("truth_active", a), bool))
            e_t.append(phi_t[sel_t] - truth[sel_t])
            phis_t.append(phi_t[sel_t])
            truths.append(truth[sel_t])
        fin_phi = np.isfinite(phi)
        if fin_phi.any():
            d_phi = np.abs(np.diff(phi))
            idle_on = fin_phi[1:] & fin_phi[:-1] & ~a[1:] & ~a[:-1]
            idle_runs.append(float(np.sum(d_phi[idle_on])))
        gs = grips(r)
        peaks.extend(float(g.peak_force.max()) for g in gs)
        grip_forces.extend(
            float(g.mean_force[g.mean_force > 0].mean()) if np.any(g.mean_force > 0) else 0.0 for g in gs
        )
        n_grips += len(gs)
        lost += sum(g.lost for g in gs)
        slipped += sum(g.slipped for g in gs)
        rot += sum(abs(g.d_object) for g in gs)
        for g in gs:
            sel = slice(g.first, g.last + 1)
            b = g.first - 1 if g.first > 0 and np.isfinite(phi[g.first - 1]) else g.first
            e_g.append((phi[sel] - phi[b]) - (th[sel] - th[b]))
            g_obj += g.d_object * np.sign(g.d_task)
            g_task += abs(g.d_task)
            if "cmd_orbit" in r:
                co = np.asarray(r["cmd_orbit"])
                orb += float(np.mean(co[g.last] - co[g.first])) * np.sign(g.d_task)
                orb_task += abs(float(r["theta_task"][g.last] - r["theta_task"][g.first]))
                cg = np.asarray(r["cmd_gap"])[sel]
                gap_range.append(np.nanmax(cg, axis=0) - np.nanmin(cg, axis=0))
            if "tip_orbit" in r:
                travel.append(_tip_travel(r, phi, _first_held(r, g), g.last))
            if "q" in r and g.last + 1 < len(a):
                tri = _tripod_columns(r)
                q = np.asarray(r["q"])
                jumps.append(float(np.max(np.abs(q[g.last + 1, tri] - q[g.last, tri]))))
        irot += sum(abs(g.d_task) for g in gs)
        for g0, g1 in itertools.pairwise(gs):
            idle.append(abs(phi[g1.first - 1] - phi[g0.last]) if g1.first > 0 else 0.0)
        fin = np.flatnonzero(np.isfinite(phi))
        if len(fin):
            nets.append(abs(phi[fin[-1]] - phi[fin[0]]))
        if "q_actual" in r:
            tri = _tripod_columns(r)
            qerr.append(np.abs(np.asarray(r["q_actual"]) - np.asarray(r["q_target"]))[ok][:, tri].reshape(-1))
        closure.append(np.asarray(r.get("closure_change", np.full(len(a), np.nan)))[ok])
        drift.append(np.asarray(r.get("centroid_drift", np.full(len(a), np.nan)))[ok])
    deg = np.degrees
    eo, er, eor = concat(e_o), concat(e_r), concat(e_or)

    def rms(x: np.ndarray) -> float:
        return float(deg(np.sqrt(np.mean(x**2)))) if len(x) else float("nan")

    key = {}
    if results and all("object_key_limit_press" in r for r in results):
        from dextwist.sim.key import key_metrics

        k = key_metrics(list(results))
        key = {
            "key_unlock_sessions": k.unlock_sessions,
            "key_opened": k.opened,
            "key_pressed": k.pressed,
            "key_press_max_nm": k.press_max_nm,
            "key_open_time_s": k.open_time_s,
        }
    return SimMetrics(
        **key,
        rmse_deg=rms(eo),
        mae_deg=float(deg(np.mean(np.abs(eo)))) if len(eo) else float("nan"),
        rho=pearson(concat(phis), concat(tasks)),
        grip_rmse_deg=rms(concat(e_g)),
        grip_ratio=g_obj / g_task if g_task > 0 else float("nan"),
        robot_rmse_deg=rms(er),
        object_vs_robot_rmse_deg=rms(eor),
        rotation_deg=float(deg(rot)),
        intent_rotation_deg=float(deg(irot)),
        net_rotation_deg=float(deg(np.mean(nets))) if nets else float("nan"),
        grips=n_grips,
        lost_grips=lost,
        slipped_grips=slipped,
        contact_pct=100.0 * contact_frames / active_frames if active_frames else float("nan"),
        force_n=nanmean(concat(forces)),
        slip_mm_per_grip=1e3 * slip_total / n_grips if n_grips else float("nan"),
        tip_travel_mm=1e3 * nanmean(concat(travel)),
        idle_turn_deg=float(deg(np.mean(idle))) if idle else float("nan"),
        q_error_deg=float(deg(nanmean(concat(qerr)))),
        closure_mm=nanmean(concat(closure)) * 1e3,
        drift_mm=nanmean(concat(drift)) * 1e3,
        cmd_orbit_ratio=orb / orb_task if orb_task > 0 else float("nan"),
        cmd_gap_range_mm=1e3 * float(np.mean(gap_range)) if gap_range else float("nan"),
        release_jump_deg=float(deg(np.mean(jumps))) if jumps else float("nan"),
        runs=len(results),
        truth_rmse_deg=rms(concat(e_t)) if e_t else float("nan"),
        truth_rho=pearson(concat(phis_t), concat(truths)) if e_t else float("nan"),
        idle_max_deg=float(deg(max(idle_runs))) if idle_runs else float("nan"),
        tip_travel_max_mm=1e3 * float(np.nanmax(concat(travel))) if travel else float("nan"),
        peak_force_n=max(peaks) if peaks else float("nan"),
        grip_force_n=float(np.mean(grip_forces)) if grip_forces else float("nan"),
    )


def _first_held(r: dict[str, np.ndarray], g: GripStats) -> int:
    """The first frame of grip ``g`` in which at least :data:`LOST_MIN_TIPS` tips touch the object: a
    robot that latches after the operator's grip began (the ratchet still coming back) holds from
    there; before it, its open tips orbit with the returning arm without touching anything."""
    touching = np.asarray(r["contact_frac"])[g.first : g.last + 1] >= 0.5
    held = np.flatnonzero(touching.sum(axis=1) >= LOST_MIN_TIPS)
    return g.first + int(held[0]) if len(held) else g.first


def _tip_travel(r: dict[str, np.ndarray], phi: np.ndarray, first: int, last: int) -> np.ndarray:
    """(3,) m: each tip's largest travel along the rim relative to the object over frames first..last."""
    orbit = np.asarray(r["tip_orbit"])[first : last + 1]
    turn = phi[first : last + 1]
    rel = (orbit - orbit[0]) - (turn - turn[0])[:, None]
    radius = float(np.asarray(r.get("object_radius", np.nan)))
    if not np.all(np.isfinite(rel[0])) or not np.isfinite(radius):
        return np.full(orbit.shape[1], np.nan)
    return np.nanmax(np.abs(rel), axis=0) * radius


_TRIPOD_COLS: dict[str, np.ndarray] = {}


def _tripod_columns(r: dict[str, np.ndarray]) -> np.ndarray:
    """Columns of q of the tripod joints of the result's robot."""
    robot = str(np.asarray(r["robot"]))
    if robot not in _TRIPOD_COLS:
        from dextwist.robot.description import load_description

        desc = load_description(str(np.asarray(r["robot_source"])) if "robot_source" in r else robot)
        names = [str(x) for x in np.asarray(r["joint_names"])]
        _TRIPOD_COLS[robot] = np.array([names.index(j) for j in desc.tripod_joints])
    return _TRIPOD_COLS[robot]


MAIN_COLUMNS = [
    ("RMSE°", "rmse_deg", "{:.1f}"),
    ("MAE°", "mae_deg", "{:.1f}"),
    ("ρ", "rho", "{:.3f}"),
    ("grip RMSE°", "grip_rmse_deg", "{:.1f}"),
    ("ratio", "grip_ratio", "{:.2f}"),
    ("rot°", "rotation_deg", "{:.0f}"),
    ("intent°", "intent_rotation_deg", "{:.0f}"),
    ("grips", "grips", "{:d}"),
    ("lost", "lost_grips", "{:d}"),
    ("kin RMSE°", "robot_rmse_deg", "{:.1f}"),
    ("closure mm", "closure_mm", "{:.1f}"),
    ("drift mm", "drift_mm", "{:.1f}"),
    ("travel mm", "tip_travel_mm", "{:.1f}"),
]
FAMILY_COLUMNS = [
    ("RMSE°", "rmse_deg", "{:.1f}"),
    ("ρ", "rho", "{:.3f}"),
    ("true RMSE°", "truth_rmse_deg", "{:.1f}"),
    ("true ρ", "truth_rho", "{:.3f}"),
    ("idle max°", "idle_max_deg", "{:.1f}"),
    ("travel mm", "tip_travel_mm", "{:.1f}"),
    ("trav max mm", "tip_travel_max_mm", "{:.1f}"),
    ("peak N", "peak_force_n", "{:.1f}"),
    ("grip N", "grip_force_n", "{:.1f}"),
    ("grips", "grips", "{:d}"),
    ("lost", "lost_grips", "{:d}"),
    ("slipped", "slipped_grips", "{:d}"),
]
KEY_COLUMNS = [
    ("unlocks", "key_unlock_sessions", "{:d}"),
    ("opened", "key_opened", "{:d}"),
    ("pressed", "key_pressed", "{:d}"),
    ("press N·m", "key_press_max_nm", "{:.3f}"),
    ("open at s", "key_open_time_s", "{:.1f}"),
]
DIAGNOSTIC_COLUMNS = [
    ("obj-rob°", "object_vs_robot_rmse_deg", "{:.1f}"),
    ("contact%", "contact_pct", "{:.0f}"),
    ("force N", "force_n", "{:.1f}"),
    ("slip mm", "slip_mm_per_grip", "{:.1f}"),
    ("idle°", "idle_turn_deg", "{:.1f}"),
    ("q err°", "q_error_deg", "{:.1f}"),
    ("cmd orbit", "cmd_orbit_ratio", "{:.2f}"),
    ("gap rng mm", "cmd_gap_range_mm", "{:.1f}"),
    ("rel jump°", "release_jump_deg", "{:.1f}"),
    ("net rot°", "net_rotation_deg", "{:.0f}"),
]


def format_sim_table(rows: Sequence[tuple[str, SimMetrics]], title: str = "", columns: str = "main") -> str:
    """Plain-text Table II, one row per method: the ``main`` figures, the per-``family`` figures of the
    operator's world (truth, idle motion, travel, forces), the ``key`` lock's figures or the physics
    ``diagnostics``."""
    cols = {"main": MAIN_COLUMNS, "family": FAMILY_COLUMNS, "key": KEY_COLUMNS}.get(
        columns, DIAGNOSTIC_COLUMNS
    )
    return render_table(rows, cols, title)


# ---- running methods ------------------------------------------------------------------------------
_cache: dict[str, Retargeter] = {}


def _run(task: tuple[Method, Recording, SimConfig]) -> dict[str, np.ndarray]:
    from dextwist.sim.episode import run_sim

    method, rec, cfg = task
    key = repr(method)
    if key not in _cache:
        _cache[key] = Retargeter(method.build())
    return run_sim(_cache[key], rec, cfg, progress=False)


def run_sim_methods(
    methods: Sequence[Method],
    recordings: Sequence[Recording],
    config: SimConfig,
    workers: int = 1,
    progress: bool = False,
) -> dict[str, list[dict[str, np.ndarray]]]:
    """Simulate every method on every recording (``workers`` > 1: a process pool)."""
    tasks = [(m, r, config) for m in methods for r in recordings]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), desc="sim-eval", unit="run", leave=False)
    outs = []
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            for o in ex.map(_run, tasks):
                outs.append(o)
                if bar is not None:
                    bar.update(1)
    else:
        for t in tasks:
            outs.append(_run(t))
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    res: dict[str, list[dict[str, np.ndarray]]] = {m.label: [] for m in methods}
    for (m, _, _), o in zip(tasks, outs, strict=True):
        res[m.label].append(o)
    return res


#: what the columns of :func:`format_sim_table` mean: the main and the diagnostics tables
LEGEND = """
RMSE/MAE/ρ: object angle vs θ_task over the active frames, carried over the grips (aligned at the first
activation); grip RMSE: the same per grip (both counted from the frame before the grip); ratio: Σ object
turn per grip in the intended direction / Σ |intended turn per grip|; rot / intent: Σ |turn per grip| of
the object / of θ_task; lost: grips in which fewer than 2 tripod tips touch for most of the grip; kin RMSE:
θ_robot vs θ_task (Table I on the same frames); closure/drift: the kinematic grip figures (mm); travel:
how far a tip moves along the rim relative to the object in a grip, sliding or rolling (mm; 0 = rigid grip).
obj-rob: object vs θ_robot; contact%: active frames with ≥ 2 tips touching; force: mean normal force of a
touching tip; slip: tangential contact speed integrated per grip (3 tips, jitter included); idle: |object
turn| between grips; q err: tripod joint tracking error while active; cmd orbit: orbit of the commanded
tip-sphere centres about the object's axis per unit intended turn; gap rng: variation of the commanded
tip-to-rim gap within a grip; rel jump: largest tripod-joint step of the command in the frame after a
grip ends; net rot: |final − first| object angle per run."""

#: ... the ``family`` columns
FAMILY_LEGEND = """
RMSE/ρ: object angle vs θ_task over the active frames (aligned at the first activation); true: the
object angle vs the generator's twist of the cap in the world (truth_theta_world, else truth_theta), over
the frames a grip is on by the gate or the truth; idle max: the worst recording's summed |Δ object angle|
while no grip is on; travel / trav max: a tip's travel along the rim relative to the object in a grip,
mean / worst grip (mm); peak N: the largest normal force of one tripod finger in one physics step in a
grip; grip N: mean normal force of a touching finger; lost: grips in which fewer than 2 tips touch for
most of the grip; slipped: grips not lost in which the object turned less than half of an intended turn
of 10° or more (the tips touch without holding)."""

#: ... the ``key`` columns
KEY_LEGEND = """unlocks: runs whose operator turns the key to its open angle (the truth in the world, else the
intent); opened: those of them whose simulated key reached its open angle (object.key_open); pressed: runs
in which the key was pressed against its stop by more than the detent torque (object.key_detent_torque);
press: the largest torque against the stop (N·m); open at: mean time from the start to the key's opening."""
