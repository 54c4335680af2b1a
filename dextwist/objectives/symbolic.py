"""CasADi forms of the objectives, for backends with exact derivatives (design §4, solver ``casadi``).

:func:`symbolic_form` turns an objective into a :class:`SymbolicResidual`: a ``casadi.Function``
(x, p) → r giving the same residual vector as the objective's numpy :meth:`residual`, its Jacobian
(x, p) → (r, J) by CasADi's AD, and the parameter vector p of the objective's current state. The
expression graphs are built once per (robot, objective type, structure) and cached in this process;
per frame only ``params`` change. Parameter layouts (all float, in this order):

- :class:`~dextwist.objectives.vector.VectorObjective` (x = q, n): its term stack's parameters, term
  by term (:mod:`dextwist.objectives.terms`: each term's ``params`` and ``symbolic`` side by side).
- :class:`~dextwist.objectives.twist.TwistObjective` (x = δ on the refined joints):
  q_nominal (n), θ_target, R_ref (9, row-major), a_ref (3), e_ref (3), c_ref (3), sign,
  √w_rot, √w_conn, √w_axis, √w_pos, √w_reg, squeeze.

The twist residual follows design §3.6–3.7: the tripod of the thumb, index and middle tips (§3.3), its
normal oriented by ``ref.sign``, the tool frame [x, y, z] with z = a, x = unit of (p_th − c) projected
off a and y = z × x, θ_r = a_refᵀ log(R_T R_refᵀ) with an SO(3) log that is smooth at the identity
(series below ‖v‖ = 1e-4) and exact elsewhere short of π. The symbolic form does not branch on a
degenerate tripod (the numpy objective replaces the residual by a constant there); at a degenerate
tripod its values are not finite, which solvers treat as a rejected step.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.objectives.base import Objective
from dextwist.objectives.twist import TwistObjective
from dextwist.objectives.vector import VectorObjective
from dextwist.robot.symbolic import hand_kinematics, require_casadi

_LOG_EPS = 1e-4  # ‖v‖ (= sin θ) below which log3 uses its series
_TWIST_NP = 26  # twist parameters after q_nominal


@dataclass
class SymbolicResidual:
    """The AD form of an objective in its current state.

    Attributes:
        function: casadi.Function (x (n,), p (m_p,)) → r (m,), equal to the objective's ``residual``.
        jacobian: casadi.Function (x, p) → (r (m,), J (m, n)) by automatic differentiation.
        params: p (m_p,) for the objective's current targets, references and weights.
        key: identifies the expression graph (same key ⇒ same functions); backends cache on it.
        n_x, n_r: sizes of x and r.
    """

    function: Any
    jacobian: Any
    params: np.ndarray
    key: str
    n_x: int = -1  # number of variables (read from ``function`` when not given)
    n_r: int = -1  # number of residuals

    def __post_init__(self) -> None:
        if self.n_x < 0:
            self.n_x = int(self.function.size1_in(0))
        if self.n_r < 0:
            self.n_r = int(self.function.size1_out(0))

    def residual(self, x: np.ndarray) -> np.ndarray:
        """r(x) (m,) for the stored params (numpy in, numpy out)."""
        return np.asarray(self.function(x, self.params)).ravel()

    def residual_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """r(x) (m,) and J(x) (m, n) for the stored params."""
        r, J = self.jacobian(x, self.params)
        return np.asarray(r).ravel(), np.asarray(J)


# structure key → (function, jacobian, key string, n_x, n_r)
_CACHE: dict[tuple, tuple[Any, Any, str, int, int]] = {}
# bumped by clear_cache: an objective's own reference to its structure (``_symbolic_structure``,
# set by symbolic_form) is then stale
_GENERATION = [0]


def clear_cache() -> None:
    """Forget the built expression graphs (tests)."""
    _CACHE.clear()
    _GENERATION[0] += 1


def _robot_key(hand: Any) -> tuple:
    d = hand.desc
    return (str(d.urdf), d.palm_frame, hand.n, hand.coupling_key)


def _finish(name: str, x: Any, p: Any, r: Any, skey: tuple) -> tuple[Any, Any, str, int, int]:
    ca = require_casadi()
    f = ca.Function(f"{name}_residual", [x, p], [r], ["x", "p"], ["r"])
    J = ca.jacobian(r, x)
    fj = ca.Function(f"{name}_residual_jacobian", [x, p], [r, J], ["x", "p"], ["r", "J"])
    key = f"{name}:" + hashlib.sha1(repr(skey).encode()).hexdigest()[:16]
    return f, fj, key, int(x.numel()), int(r.numel())


# ---------------------------------------------------------------------------------- building blocks
def _dot(a: Any, b: Any) -> Any:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Any, b: Any) -> Any:
    ca = require_casadi()
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def log3_sym(R: Any) -> Any:
    """Rotation vector (3, 1) of a symbolic rotation matrix R (3, 3), smooth at the identity.

    log R = θ/sin θ · v with v = vee(R − Rᵀ)/2 = sin θ · k and θ = atan2(‖v‖, (tr R − 1)/2); below
    ‖v‖ = 1e-4 the factor is the series asin(s)/s = 1 + s²/6 + 3s⁴/40 in s² = ‖v‖² (exact to
    rounding there, and with finite derivatives at R = I). Both branches are safe to differentiate
    everywhere, so a masked branch never feeds a NaN into the AD graph. Accurate for any angle short of
    π (at 179° the error is ~1e-14); at π itself the axis is undefined.
    """
    ca = require_casadi()
    v = 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    vv = _dot(v, v)
    s = ca.sqrt(ca.fmax(vv, _LOG_EPS**2))
    far = ca.atan2(s, c) / s
    near = 1.0 + vv / 6.0 + 3.0 * vv * vv / 40.0
    return ca.if_else(vv < _LOG_EPS**2, near, far) * v


def tripod_sym(p_th: Any, p_ind: Any, p_mid: Any, sign: Any = 1.0) -> dict[str, Any]:
    """Symbolic tripod (design §3.3) with the normal multiplied by ``sign`` (±1, may be symbolic).

    Returns centroid c, oriented normal a, closure e (th–ind, th–mid, ind–mid) and the oriented tool
    frame R (columns x, y = a × x, a), all (3, 1) / (3, 3) expressions. Flipping the normal keeps x and
    negates y and z, as :func:`dextwist.objectives.twist.oriented` does.
    """
    ca = require_casadi()
    c = (p_th + p_ind + p_mid) / 3.0
    n = _cross(p_ind - p_th, p_mid - p_th)
    a0 = n / ca.sqrt(_dot(n, n))
    e = ca.vertcat(*[ca.sqrt(_dot(d, d)) for d in (p_th - p_ind, p_th - p_mid, p_ind - p_mid)])
    w = p_th - c
    w_perp = w - a0 * _dot(a0, w)
    x = w_perp / ca.sqrt(_dot(w_perp, w_perp))
    a = sign * a0
    y = _cross(a, x)
    return {"c": c, "a": a, "e": e, "R": ca.horzcat(x, y, a)}


# ---------------------------------------------------------------------------------- the objectives
def _vector_graph(obj: Any) -> tuple[Any, Any, str, int, int]:
    """The vector objective's graph: its term stack's CasADi forms over the symbolic frame positions."""
    ca = require_casadi()
    hand = obj.hand
    fids = tuple(int(f) for f in obj._fids)
    skey = ("vector", _robot_key(hand), fids, obj.stack.structure())
    if skey in _CACHE:
        return _CACHE[skey]
    q = ca.SX.sym("q", hand.n)
    p = ca.SX.sym("p", obj.stack.n_params)
    P = hand_kinematics(hand).frame_positions(q, fids)
    r = obj.stack.symbolic(P, q, p)
    _CACHE[skey] = out = _finish("vector", q, p, r, skey)
    return out


def _vector_params(obj: Any) -> np.ndarray:
    """p of the vector graph: the terms' parameters in stack order (this runs every frame)."""
    return obj.stack.params()


def _twist_graph(obj: Any) -> tuple[Any, Any, str, int, int]:
    ca = require_casadi()
    hand = obj.hand
    fids = tuple(int(f) for f in obj._fids)
    idx = tuple(int(i) for i in obj.idx)
    skey = ("twist", _robot_key(hand), fids, idx)
    if skey in _CACHE:
        return _CACHE[skey]
    n, m = hand.n, len(idx)
    x = ca.SX.sym("delta", m)
    p = ca.SX.sym("p", n + _TWIST_NP)
    q_nom = p[:n]
    o = n
    theta_target = p[o]
    R_ref = ca.reshape(p[o + 1 : o + 10], 3, 3).T  # row-major in p
    a_ref = p[o + 10 : o + 13]
    e_ref = p[o + 13 : o + 16]
    c_ref = p[o + 16 : o + 19]
    sign = p[o + 19]
    s_rot, s_conn, s_axis, s_pos, s_reg = (p[o + 20 + i] for i in range(5))
    squeeze = p[o + 25]
    where = {j: i for i, j in enumerate(idx)}
    q = ca.vertcat(*[q_nom[j] + x[where[j]] if j in where else q_nom[j] for j in range(n)])
    P = hand_kinematics(hand).frame_positions(q, fids)
    tri = tripod_sym(P[0], P[1], P[2], sign)
    th = _dot(a_ref, log3_sym(ca.mtimes(tri["R"], R_ref.T)))
    r = ca.vertcat(
        s_rot * (th - theta_target),
        s_conn * (tri["e"] - squeeze * e_ref),
        s_axis * _cross(tri["a"], a_ref),
        s_pos * (tri["c"] - c_ref),
        s_reg * x,
    )
    _CACHE[skey] = out = _finish("twist", x, p, r, skey)
    return out


def _twist_params(obj: Any) -> np.ndarray:
    """p of the twist graph: q_nominal, θ_target, R_ref (row-major), a_ref, e_ref, c_ref, the normal's
    sign, the square roots of the weights and the squeeze. Filled into one array (every frame)."""
    if obj.ref is None:
        raise RuntimeError("TwistObjective.latch() must be called before solving")
    ref, w = obj.ref, obj.weights
    n = obj.q_nominal.size
    p = np.empty(n + _TWIST_NP)
    p[:n] = obj.q_nominal
    p[n] = obj.theta_target
    p[n + 1 : n + 10] = ref.R_ref.ravel()
    p[n + 10 : n + 13], p[n + 13 : n + 16], p[n + 16 : n + 19] = ref.a_ref, ref.e_ref, ref.c_ref
    p[n + 19 :] = (
        float(ref.sign),
        math.sqrt(w.w_rot),
        math.sqrt(w.w_conn),
        math.sqrt(w.w_axis),
        math.sqrt(w.w_pos),
        math.sqrt(w.w_reg),
        float(w.squeeze),
    )
    return p


def symbolic_form(objective: Objective) -> SymbolicResidual:
    """The :class:`SymbolicResidual` of a VectorObjective or TwistObjective in its current state."""
    # the objective keeps its structure's graphs and parameter function (read once, not per frame)
    hit = objective.__dict__.get("_symbolic_structure")
    if (
        hit is None
        or hit[0] is not objective.hand
        or hit[1] is not objective._fids
        or hit[2] is not getattr(objective, "idx", None)
        or hit[5] != _GENERATION[0]
    ):
        hit = objective._symbolic_structure = _structure(objective)
    f, fj, key, n_x, n_r = hit[3]
    return SymbolicResidual(f, fj, hit[4](objective), key, n_x, n_r)


def _structure(objective: Objective) -> tuple:
    require_casadi()
    if isinstance(objective, VectorObjective):
        build, params = _vector_graph, _vector_params
    elif isinstance(objective, TwistObjective):
        if tuple(TRIPOD_ROLES) != ("thumb", "index", "middle"):  # pragma: no cover - a fixed contract
            raise RuntimeError("the twist objective expects the tips in thumb, index, middle order")
        build, params = _twist_graph, _twist_params
    else:
        raise TypeError(
            f"no symbolic form for {type(objective).__name__}; supported: VectorObjective, TwistObjective"
        )
    idx = getattr(objective, "idx", None)
    return (objective.hand, objective._fids, idx, build(objective), params, _GENERATION[0])
