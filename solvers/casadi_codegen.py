"""CasADi code generation for the solver backends: a symbolic form's residual, Jacobian and normal
equations as dense Functions, compiled to C into a shared library cached on disk (or the SX virtual
machine without a compiler), and called through ``Function.buffer()`` on fixed numpy arrays.

Used by the ``casadi`` backend (its pieces and its whole loop) and by ``gn_qp`` (which evaluates
residuals, Jacobians and its step guess through :class:`GaussNewtonStep` when CasADi is installed).
Compiled pieces are shared by every solver instance of a process, keyed by the structure key and the
build options.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dextwist.errors import SolverError

from .casadi_graphs import gn_step_function, normal_equations_function

try:  # optional dependency (extra "casadi")
    import casadi as ca
except ModuleNotFoundError:  # pragma: no cover - exercised only without casadi
    ca = None

# (structure key, codegen, cflags, cache dir) → (r, (r, J), normal equations, compiled)
_JAC_CACHE: dict[tuple, tuple[Any, Any, Any, bool]] = {}
# the same key → (gn_qp's step Function, compiled)
_STEP_CACHE: dict[tuple, tuple[Any, bool]] = {}


def default_cache_dir() -> Path:
    """Where compiled functions are kept: $DEXTWIST_CACHE_DIR, else $XDG_CACHE_HOME or ~/.cache."""
    env = os.environ.get("DEXTWIST_CACHE_DIR")
    if env:
        return Path(env) / "casadi"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "dextwist" / "casadi"


def _dense_function(fun: Any) -> Any:
    """``fun`` with every output dense (buffers are written nonzero by nonzero)."""
    if all(fun.sparsity_out(i).is_dense() for i in range(fun.n_out())):
        return fun
    ins = [ca.SX.sym(fun.name_in(i), fun.sparsity_in(i)) for i in range(fun.n_in())]
    outs = [ca.densify(o) for o in fun.call(ins)]
    return ca.Function(fun.name(), ins, outs, fun.name_in(), fun.name_out())


def _dense_pieces(sym: Any) -> tuple[Any, Any, Any]:
    """The residual, Jacobian and normal-equation Functions of a symbolic form, with dense outputs."""
    fj = _dense_function(sym.jacobian)
    return _dense_function(sym.function), fj, _dense_function(normal_equations_function(fj))


def compile_functions(
    funs: Sequence[Any],
    cache_dir: Path,
    cflags: Sequence[str] = ("-O1",),
    link: Sequence[str] = (),
) -> list[Any]:
    """``funs`` generated as C into one shared library, cached under a hash of the functions; loaded
    back with ``casadi.external`` (same names, same signatures). ``link``: extra compiler arguments
    (include folders, static libraries) for generated code that calls a solver library.

    The cache key is the functions' serialization (deterministic, and a quarter of the cost of
    generating their C, which is only done on a miss), CasADi's version, the compiler and its flags."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise SolverError("no C compiler found (set $CC) for casadi code generation")
    name = funs[0].name()
    h = hashlib.sha256("\0".join(["codegen-v2", ca.__version__, cc, *cflags, *link]).encode())
    for f in funs:
        ser = f.serialize()
        h.update(ser.encode() if isinstance(ser, str) else bytes(ser))
    digest = h.hexdigest()[:20]
    cache_dir.mkdir(parents=True, exist_ok=True)
    lib = cache_dir / f"{name}_{digest}.so"
    if not lib.exists():
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        for f in funs:
            cg.add(f)
        src = cg.dump()
        with tempfile.TemporaryDirectory(dir=cache_dir) as tmp:
            c_file = Path(tmp) / f"{name}.c"
            c_file.write_text(src)
            out = Path(tmp) / "lib.so"
            cmd = [cc, *cflags, "-fPIC", "-shared", str(c_file), "-o", str(out), *link, "-lm"]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                raise SolverError(f"compiling {name} failed: {' '.join(cmd)}\n{proc.stderr[-2000:]}")
            os.replace(out, lib)  # atomic: concurrent processes see a whole library or none
    return [ca.external(f.name(), str(lib)) for f in funs]


def qp_link_arguments(plugin: str) -> list[str] | None:
    """Compiler arguments to build generated code that calls the conic plugin ``plugin`` (its headers
    and static library as shipped inside the casadi package), or None when that is not possible:
    ``qrqp`` is CasADi's own (nothing to link), ``daqp`` needs ``include/daqp`` and ``libdaqpstat.a``."""
    root = Path(ca.__file__).parent
    if plugin == "qrqp":
        return []
    if plugin == "daqp":
        inc, lib = root / "include", root / "libdaqpstat.a"
        if (inc / "daqp" / "daqp.h").exists() and lib.exists():
            return ["-I", str(inc), "-I", str(inc / "daqp"), str(lib)]
    return None


class Buffered:
    """A casadi Function called through ``Function.buffer()`` on fixed numpy arrays."""

    def __init__(self, fun: Any, inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray]) -> None:
        self.fun = fun
        self._buf, self._trig = fun.buffer()
        self._keep: list[np.ndarray] = []
        for i, nm in enumerate(fun.name_in()):
            if fun.nnz_in(i) == 0:
                continue
            arr = inputs.get(nm)
            if arr is None:
                arr = np.zeros(fun.nnz_in(i))
                self._keep.append(arr)
            self._buf.set_arg(i, memoryview(arr))
        for i, nm in enumerate(fun.name_out()):
            arr = outputs.get(nm)
            if arr is None:
                arr = np.zeros(fun.nnz_out(i))
                self._keep.append(arr)
            self._buf.set_res(i, memoryview(arr))
        self.inputs, self.outputs = inputs, outputs

    def __call__(self) -> None:
        self._trig()


def _compiled_or_vm(
    funs: list[Any], codegen: bool | str, cflags: Sequence[str], cache_dir: Path
) -> tuple[list[Any], bool]:
    """``funs`` compiled to C when ``codegen`` is True or "auto" and a compiler works, and whether
    they are (True: a failed build is an error; "auto": a warning and the SX virtual machine)."""
    if not codegen:
        return funs, False
    try:
        return list(compile_functions(funs, cache_dir, cflags)), True
    except (SolverError, OSError, RuntimeError) as exc:
        if codegen is True:
            raise SolverError(f"casadi code generation failed: {exc}") from exc
        warnings.warn(
            f"casadi code generation unavailable ({exc}); using the SX virtual machine",
            RuntimeWarning,
            stacklevel=5,
        )
        return funs, False


def compiled_pieces(
    sym: Any, codegen: bool | str, cflags: Sequence[str], cache_dir: Path
) -> tuple[Any, Any, Any, bool]:
    """The residual (x, p) → r, Jacobian (x, p) → (r, J) and normal-equation (x, p, λ) → (‖r‖²,
    JᵀJ + λI, Jᵀr) Functions (dense outputs) of a symbolic form's structure, and whether they are
    compiled: C when ``codegen`` is True or "auto" and a compiler works (True: a failed build is an
    error; "auto": a warning and the SX virtual machine), the virtual machine when it is False."""
    ck = (sym.key, codegen, tuple(cflags), str(cache_dir))
    hit = _JAC_CACHE.get(ck)
    if hit is None:
        (fr, fj, fn), compiled = _compiled_or_vm(list(_dense_pieces(sym)), codegen, cflags, cache_dir)
        _JAC_CACHE[ck] = hit = (fr, fj, fn, compiled)
    return hit


class ResidualEvaluator:
    """(r, J) at x for one structure, the parameters set once per problem."""

    def __init__(self, fun: Any, n: int, m: int, n_p: int) -> None:
        self.x = np.zeros(n)
        self.p = np.zeros(n_p)
        self.r = np.zeros(m)
        self.Jt = np.zeros((n, m))  # casadi stores J (m, n) by columns: rows of Jt
        self.compiled = False
        self._call = Buffered(
            fun,
            {fun.name_in(0): self.x, fun.name_in(1): self.p},
            {fun.name_out(0): self.r, fun.name_out(1): self.Jt},
        )

    def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self.x[:] = x
        self._call()
        return self.r.copy(), self.Jt.T.copy()


def compiled_step(sym: Any, codegen: bool | str, cflags: Sequence[str], cache_dir: Path) -> tuple[Any, bool]:
    """gn_qp's step Function of a symbolic form's structure (:func:`gn_step_function`: ‖r‖², JᵀJ, Jᵀr
    and the box QP's solution for a guessed active set, in one call), compiled like
    :func:`compiled_pieces`, and whether it is compiled."""
    ck = (sym.key, codegen, tuple(cflags), str(cache_dir))
    hit = _STEP_CACHE.get(ck)
    if hit is None:
        fun = _dense_function(gn_step_function(_dense_pieces(sym)[2]))
        (fun,), compiled = _compiled_or_vm([fun], codegen, cflags, cache_dir)
        _STEP_CACHE[ck] = hit = (fun, compiled)
    return hit


class GaussNewtonStep:
    """gn_qp's step at x in one buffered call (:func:`gn_step_function`): set :attr:`p`, :attr:`lo`,
    :attr:`hi`, :attr:`sm` once per problem, the guessed active set :attr:`m_lo`, :attr:`m_hi` (0/1)
    and λ before a call; read :attr:`JtJ`, :attr:`Jtr`, :attr:`d`, :attr:`at_lo`, :attr:`at_hi` after
    it (overwritten by the next call)."""

    proposes = True  # its calls propose a step (:attr:`d`, verified when the call returns ok)

    def __init__(self, fun: Any, n: int, n_p: int, compiled: bool) -> None:
        self.compiled = compiled
        self.x, self.p, self.lam = np.zeros(n), np.zeros(n_p), np.zeros(1)
        self.lo, self.hi, self.sm, self.m_lo, self.m_hi = (np.zeros(n) for _ in range(5))
        self._cost, self._ok = np.zeros(1), np.zeros(1)
        self.JtJ, self.Jtr, self.d = np.zeros((n, n)), np.zeros(n), np.zeros(n)
        self.at_lo, self.at_hi = np.zeros(n), np.zeros(n)
        ins = {"x": self.x, "p": self.p, "lam": self.lam, "lo": self.lo, "hi": self.hi, "sm": self.sm}
        ins.update(m_lo=self.m_lo, m_hi=self.m_hi)
        outs = {"cost": self._cost, "JtJ": self.JtJ, "Jtr": self.Jtr, "d": self.d, "ok": self._ok}
        outs.update(at_lo=self.at_lo, at_hi=self.at_hi)
        self._call = Buffered(fun, ins, outs)

    def __call__(self, x: np.ndarray, lam: float) -> tuple[float, bool]:
        """‖r(x)‖² and whether :attr:`d` solves the step's box QP for the guessed active set."""
        self.x[:] = x
        self.lam[0] = lam
        self._call()
        return float(self._cost[0]), bool(self._ok[0])

    def take(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of JᵀJ and Jᵀr of the last call."""
        return self.JtJ.copy(), self.Jtr.copy()
