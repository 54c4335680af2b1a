"""CasADi twins of the geometry helpers (for the residual terms' symbolic forms): 3-vector products,
the SO(3) log and the oriented tripod, on (3, 1) / (3, 3) SX or MX expressions. CasADi is imported
on first use (it is optional)."""

from __future__ import annotations

from typing import Any

LOG_EPS = 1e-4  # ‖v‖ (= sin θ) below which log3_sym uses its series


def _ca() -> Any:
    from dextwist.robot.symbolic import require_casadi

    return require_casadi()


def sym_dot(a: Any, b: Any) -> Any:
    """a · b of two (3, 1) expressions, summed in index order."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def sym_cross(a: Any, b: Any) -> Any:
    """a × b (3, 1) of two (3, 1) expressions."""
    return _ca().vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def log3_sym(R: Any) -> Any:
    """Rotation vector (3, 1) of a symbolic rotation matrix R (3, 3), smooth at the identity.

    log R = θ/sin θ · v with v = vee(R − Rᵀ)/2 = sin θ · k and θ = atan2(‖v‖, (tr R − 1)/2); below
    ‖v‖ = 1e-4 the factor is the series asin(s)/s = 1 + s²/6 + 3s⁴/40 in s² = ‖v‖² (exact to
    rounding there, and with finite derivatives at R = I). Both branches are safe to differentiate
    everywhere, so a masked branch never feeds a NaN into the AD graph. Accurate for any angle short of
    π (at 179° the error is ~1e-14); at π itself the axis is undefined.
    """
    ca = _ca()
    v = 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    vv = sym_dot(v, v)
    s = ca.sqrt(ca.fmax(vv, LOG_EPS**2))
    far = ca.atan2(s, c) / s
    near = 1.0 + vv / 6.0 + 3.0 * vv * vv / 40.0
    return ca.if_else(vv < LOG_EPS**2, near, far) * v


def tripod_sym(p_th: Any, p_ind: Any, p_mid: Any, sign: Any = 1.0) -> dict[str, Any]:
    """Symbolic tripod (design §3.3) with the normal multiplied by ``sign`` (±1, may be symbolic).

    Returns centroid c, oriented normal a, closure e (th–ind, th–mid, ind–mid) and the oriented tool
    frame R (columns x, y = a × x, a), all (3, 1) / (3, 3) expressions. Flipping the normal keeps x and
    negates y and z, as :func:`dextwist.objectives.twist.oriented` does. No branch on a degenerate
    tripod: there its values are not finite.
    """
    ca = _ca()
    c = (p_th + p_ind + p_mid) / 3.0
    n = sym_cross(p_ind - p_th, p_mid - p_th)
    a0 = n / ca.sqrt(sym_dot(n, n))
    e = ca.vertcat(*[ca.sqrt(sym_dot(d, d)) for d in (p_th - p_ind, p_th - p_mid, p_ind - p_mid)])
    w = p_th - c
    w_perp = w - a0 * sym_dot(a0, w)
    x = w_perp / ca.sqrt(sym_dot(w_perp, w_perp))
    a = sign * a0
    y = sym_cross(a, x)
    return {"c": c, "a": a, "e": e, "R": ca.horzcat(x, y, a)}
