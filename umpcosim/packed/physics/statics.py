"""The cable's static shape: every free node at rest in equilibrium (docs/physics.md section 9.5).

For a given fairlead (and the model's anchor, gravity, buoyancy, uniform current and seabed),
the free-node positions r (n-1, 3) solve

    F_i(r) = 0,   i = 1 .. n-1,

with F the net node force of the dynamic model at zero velocity (CableModel.node_forces:
tension only when stretched, wet weight, Morison drag of the current on the resting line,
MoorDyn's seabed contact). So the static line is exactly a rest state of the dynamic one.

A slack line makes Newton's method fragile (a slack segment has no axial stiffness, a straight
vertical line none across it, the seabed contact a kink), so the shape is found in two stages:

1. from the guess (default: the straight line fairlead-anchor) a Newton solve
   (scipy.optimize.root, MINPACK hybrd); accepted if the residual is below `tolerance`;
2. otherwise an overdamped pseudo-time flow c dr/dtau = F(r) (scipy's BDF, the Jacobian's
   block-tridiagonal sparsity declared) until the largest node force is below `tolerance`,
   then the same Newton polish from there (kept if it lowers the residual: usually to ~1e-10 N).

`tolerance` (N) is 1e-8 EA by default (2e-4 N for the default line, 2e-5 of a node's wet
weight). StaticsError (a ValueError) if neither stage reaches it.
"""
from __future__ import annotations

import atexit
import gc
import sys

import numpy as np

RELATIVE_TOLERANCE = 1e-8      # of EA: the largest node force accepted as equilibrium (N)
MAX_FLOW_EVALUATIONS = 60_000  # force evaluations of the pseudo-time flow before giving up


class StaticsError(ValueError):
    """No static shape found for these ends."""


def node_residual(model, fairlead: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Net force (n-1, 3) on the free nodes at rest at positions r (N)."""
    rr, vv = model._full(np.asarray(fairlead, dtype=float), np.zeros(3), r, np.zeros_like(r))
    return model.node_forces(rr, vv)[1:-1]


_EXIT_GUARD = []


def _guard_the_exit() -> None:
    """Before SciPy's solvers are imported: in an interpreter that no Python command started (a
    host that is not Python, where pythonfmu's binary starts the interpreter and finalises it
    when the host unloads the FMU, in its own thread), move the objects alive at exit out of the
    final garbage collection (gc.freeze, registered with atexit). That collection crashed the
    process there, with a corrupted heap, in the tp_clear of SciPy's uarray extension, which
    scipy.optimize and scipy.integrate import (docs/hosts.md); the process ends anyway, so
    nothing is lost. A Python host's interpreter (its sys.orig_argv is its command line) is left
    as it is. Once per process."""
    if not _EXIT_GUARD and not getattr(sys, "orig_argv", None):
        atexit.register(gc.freeze)
        _EXIT_GUARD.append(True)


def _without_scipy(e: ImportError) -> StaticsError:
    """The error of a static start in a Python without SciPy: what to install, and where."""
    python = f"the Python {sys.version.split()[0]} at {sys.executable or sys.prefix}"
    return StaticsError(f"static_start needs SciPy (scipy>=1.10), which {python} cannot import ({e.name or e}): "
                        f"install it there ({sys.executable or 'python'} -m pip install 'scipy>=1.10'), or start "
                        "the line straight (static_start = false)")


def _sparsity(nf: int):
    from scipy.sparse import lil_matrix
    s = lil_matrix((3 * nf, 3 * nf), dtype=bool)
    for i in range(nf):
        for j in (i - 1, i, i + 1):
            if 0 <= j < nf:
                s[3 * i:3 * i + 3, 3 * j:3 * j + 3] = True
    return s.tocsr()


def static_shape(model, fairlead, guess: np.ndarray | None = None, tolerance: float | None = None):
    """Free-node positions (n-1, 3) of the line at rest with its top node at `fairlead` (m).

    Returns (r, residual): residual is the largest net node force left (N). StaticsError if no
    shape with a residual below `tolerance` (N; default RELATIVE_TOLERANCE * EA) is found."""
    _guard_the_exit()
    try:                                 # here, not at the import: Cable.fmu loads this module always
        from scipy.optimize import root
    except ImportError as e:
        raise _without_scipy(e) from None
    fairlead = np.asarray(fairlead, dtype=float)
    nf = model.n - 1
    tol = RELATIVE_TOLERANCE * model.ea if tolerance is None else float(tolerance)
    q0 = (model.straight_line(fairlead) if guess is None else np.asarray(guess, dtype=float)).reshape(-1)

    def residual(q):
        return node_residual(model, fairlead, q.reshape(nf, 3)).reshape(-1)

    def worst(q):
        return float(np.abs(residual(q)).max())

    def newton(q):
        try:
            with np.errstate(all="ignore"):
                sol = root(residual, q, method="hybr", options={"xtol": 1e-13})
            return sol.x if np.all(np.isfinite(sol.x)) else q
        except (ArithmeticError, RuntimeError, ValueError):   # two nodes met: CableDivergence
            return q

    try:
        q = newton(q0)
        if worst(q) <= tol:
            return q.reshape(nf, 3), worst(q)
        try:
            from scipy.integrate import solve_ivp
            from scipy.sparse import lil_matrix  # noqa: F401 (for _sparsity)
        except ImportError as e:
            raise _without_scipy(e) from None
        c = model.ea / model.l0          # pseudo-time in seconds for the axial stiffness
        count = [0]

        def flow(_tau, y):
            count[0] += 1
            if count[0] > MAX_FLOW_EVALUATIONS:
                raise StaticsError("the pseudo-time flow did not settle")
            return residual(y) / c

        def settled(_tau, y):            # at half the tolerance: the event's root is located only
            return worst(y) - 0.5 * tol   # approximately, and may end just short of the tolerance
        settled.terminal = True
        sol = solve_ivp(flow, (0.0, 1e12), q0, method="BDF", rtol=1e-6, atol=1e-9 * model.l0,
                        jac_sparsity=_sparsity(nf), events=settled)
        q = sol.y[:, -1]
        polished = newton(q)
        q = polished if worst(polished) < worst(q) else q
    except (ArithmeticError, RuntimeError) as e:     # CableDivergence: two nodes coincide
        raise StaticsError(f"no static shape of the line found ({e})") from None
    left = worst(q)
    if not left <= tol:
        raise StaticsError(f"no static shape of the line found: the largest node force left is {left:.3g} N "
                           f"(tolerance {tol:.3g} N)")
    return q.reshape(nf, 3), left
