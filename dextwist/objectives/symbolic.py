"""CasADi forms of the objectives, for backends with exact derivatives (design §4, solver ``casadi``;
``gn_qp`` evaluates through them too when CasADi is installed).

:func:`symbolic_form` turns an objective into a :class:`SymbolicResidual`: a ``casadi.Function``
(x, p) → r giving the same residual vector as the objective's numpy :meth:`residual`, its Jacobian
(x, p) → (r, J) by CasADi's AD, and the parameter vector p of the objective's current state. The
expression graphs are built once per (robot, objective type, structure) and cached in this process;
per frame only ``params`` change.

Any objective made of a term stack (:mod:`dextwist.objectives.terms`) has a form: it gives its
``stack``, its frames (``_fids``), the map from x to the terms' kinematics
(``symbolic_kinematics``) and that map's parameters (``context_params``). The parameter vector is the
context's parameters followed by the stack's, term by term (each term's ``params`` and ``symbolic``
side by side), so no layout is kept by hand:

- :class:`~dextwist.objectives.vector.VectorObjective` (x = q, n): no context parameters.
- :class:`~dextwist.objectives.twist.TwistObjective` (x = δ on the refined joints): q_nominal (n) and
  the normal's sign; its terms read the oriented tripod.

The twist residual follows design §3.6–3.7 (:func:`dextwist.geometry.symbolic.tripod_sym`,
:func:`~dextwist.geometry.symbolic.log3_sym`). The symbolic form does not branch on a degenerate tripod
(the numpy objective replaces the residual by a constant there); at a degenerate tripod its values are
not finite, which solvers treat as a rejected step.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from dextwist.geometry.symbolic import log3_sym, tripod_sym
from dextwist.objectives.base import Objective
from dextwist.robot.symbolic import hand_kinematics, require_casadi

__all__ = ["SymbolicResidual", "clear_cache", "log3_sym", "symbolic_form", "tripod_sym"]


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


def _graph(obj: Any) -> tuple[Any, Any, str, int, int]:
    """The objective's graph: its term stack's CasADi forms over the symbolic kinematics."""
    ca = require_casadi()
    hand = obj.hand
    fids = tuple(int(f) for f in obj._fids)
    idx = getattr(obj, "idx", None)
    name = type(obj).__name__.removesuffix("Objective").lower()
    n_ctx = len(obj.context_params())
    skey = (name, _robot_key(hand), fids, None if idx is None else tuple(int(i) for i in idx))
    skey += (n_ctx, obj.stack.structure())
    if skey in _CACHE:
        return _CACHE[skey]
    x = ca.SX.sym("x", obj.n_var)
    p = ca.SX.sym("p", n_ctx + obj.stack.n_params)
    kin = obj.symbolic_kinematics(x, p[:n_ctx], lambda q: hand_kinematics(hand).frame_positions(q, fids))
    r = obj.stack.symbolic(kin, x, p[n_ctx:])
    _CACHE[skey] = out = _finish(name, x, p, r, skey)
    return out


def _params(obj: Any) -> np.ndarray:
    """p of the graph: the context's parameters, then the terms' in stack order (every frame)."""
    ctx = obj.context_params()
    return obj.stack.params() if not len(ctx) else np.concatenate([ctx, obj.stack.params()])


def symbolic_form(objective: Objective) -> SymbolicResidual:
    """The :class:`SymbolicResidual` of an objective made of a term stack (VectorObjective,
    TwistObjective) in its current state."""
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
    for attr in ("stack", "_fids", "context_params", "symbolic_kinematics"):
        if not hasattr(objective, attr):
            raise TypeError(
                f"no symbolic form for {type(objective).__name__}: it is not a stack of terms "
                "(VectorObjective, TwistObjective)"
            )
    objective.context_params()  # (an unlatched twist objective raises here)
    idx = getattr(objective, "idx", None)
    return (objective.hand, objective._fids, idx, _graph(objective), _params, _GENERATION[0])
