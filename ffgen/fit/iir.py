"""IIR controllers B(z^-1)/A(z^-1) (Eq. 37) fitted with CasADi, poles inside a radius rho.

The denominator is parametrized by the reflection coefficients k_i of A(rho w), bounded by
|k_i| <= K_MAX < 1: by the Schur-Cohn test every pole of A is then strictly inside |z| < rho,
without a constraint (checked again with numpy.roots after the solve). The problem is
nonconvex: Ipopt refines several starts -- Steiglitz-McBride (the shared Sanathanan-Koerner
core, stabilized into rho), all poles at 0, and for minimax the least-squares optimum -- and
the best local solution for the objective is kept.
"""

from __future__ import annotations

import numpy as np

from ffgen.errors import FitError
from ffgen.fit.sanathanan_koerner import SK_ITERATIONS, DCConstraint, numerator_for, sk_denominator
from ffgen.fit.solver import solve
from ffgen.fit.target import FitTarget, fix_dc, relative_errors, weighted_rows, z_powers

__all__ = [
    "solve_iir",
    "step_up",
    "step_down",
    "stabilize",
    "MAX_ORDER",
    "DEFAULT_RHO",
    "K_MAX",
    "STAGES",
]

MAX_ORDER = 16
DEFAULT_RHO = 0.99
STAGES = {"ls": "least squares", "minimax": "minimax"}  # stage names in the fit record
K_MAX = 1.0 - 1e-4  # reflection-coefficient bound: poles strictly inside rho, with a
# margin (~1e-5 relative) that numpy.roots resolves for clustered poles


# -- the stable parametrization --------------------------------------------------------------
def step_up(k):
    """Reflection coefficients -> monic polynomial (ascending powers), Levinson step-up.

    Parameters
    ----------
    k : sequence of float
        Reflection coefficients.
    """
    a = [1.0]
    for m, km in enumerate(k, start=1):
        prev = a + [0.0]
        a = [prev[i] + km * prev[m - i] for i in range(m + 1)]
    return a


def step_down(a):
    """Monic polynomial (ascending) -> reflection coefficients, or None if not Schur-stable.

    Parameters
    ----------
    a : sequence of float
        A monic polynomial, ascending powers (a[0] = 1).
    """
    a = [float(v) for v in a]
    k = []
    for m in range(len(a) - 1, 0, -1):
        km = a[m]
        if not abs(km) < 1:
            return None
        k.append(km)
        a = [(a[i] - km * a[m - i]) / (1 - km * km) for i in range(m)]
    return k[::-1]


def _k_from_a(a, rho):
    """Reflection coefficients of A(rho w) for a denominator whose poles are inside rho."""
    aw = [coef / rho**i for i, coef in enumerate(a)]
    k = step_down(aw)
    if k is None:
        raise FitError("internal: start denominator is not inside the pole radius")
    return np.clip(k, -K_MAX, K_MAX)


def stabilize(a, rho):
    """Move poles of a (ascending z^-1) to at most 0.95 rho (reflected if outside).

    Parameters
    ----------
    a : sequence of float
        A monic denominator, ascending powers of z^-1.
    rho : float
        The pole radius bound.
    """
    poles = np.roots(a) if len(a) > 1 else np.zeros(0)
    limit = 0.95 * rho
    fixed = []
    for p in poles:
        r = abs(p)
        if r > rho:
            p = p * (rho * rho / r) / r if r > 0 else p  # reflect into the circle rho
            r = abs(p)
        fixed.append(p * (limit / r) if r > limit else p)
    out = np.real(np.poly(fixed)) if fixed else np.ones(1)
    return list(out / out[0])


# -- linear starts (the Sanathanan-Koerner core) ---------------------------------------------
def _linear_problem(target: FitTarget, fs: float, nb: int, na: int):
    """Rows of the error W (H B - A) for the shared core, and the DC constraint."""
    num_cols, w = weighted_rows(target, nb + 1, fs)
    den_basis = z_powers(target, na + 1, fs)
    dc = None
    if target.dc is not None:  # z = 1: B(1) = sum(b), A(1) = sum(a)
        dc = DCConstraint(np.ones(nb + 1), np.ones(na + 1), target.dc)
    return num_cols, w[:, None] * den_basis, den_basis, dc


def _b_for_a(target, fs, nb, a):
    """Best numerator (least squares of the relative error) for a fixed denominator a."""
    num_cols, den_cols, den_basis, dc = _linear_problem(target, fs, nb, len(a) - 1)
    return numerator_for(num_cols, den_cols, den_basis, a, dc)


def _sk_start(target, fs, nb, na, rho):
    """Steiglitz-McBride denominator (a_0 = 1), stabilized into rho."""
    num_cols, den_cols, den_basis, dc = _linear_problem(target, fs, nb, na)
    _, a, _ = sk_denominator(
        num_cols, den_cols, den_basis, fixed=0, dc=dc, iterations=SK_ITERATIONS
    )
    return stabilize(list(a), rho)


# -- the nonlinear refinement ----------------------------------------------------------------
def _refine_start(
    target, fs, nb, na, rho, objective, a_start, max_iter, tol, label, runs, progress
):
    """Ipopt from one start denominator (``label`` names it): (b, a, stats)."""
    import casadi as ca  # casadi costs 0.15 s to import: only fits need it

    c = target.dc
    b_start = _b_for_a(target, fs, nb, a_start)
    vb, w = weighted_rows(target, nb + 1, fs)
    va = z_powers(target, na + 1, fs)
    n_free = nb if c is not None else nb + 1
    sb = np.maximum(np.abs(b_start[:n_free]), 1e-6 * max(1.0, float(np.max(np.abs(b_start)))))

    opti = ca.Opti()
    kvar = opti.variable(na)
    yb = opti.variable(n_free) if n_free else None
    k = [kvar[i] for i in range(na)]
    a = ca.vertcat(*[coef * rho**i for i, coef in enumerate(step_up(k))])
    b_free = [sb[i] * yb[i] for i in range(n_free)]
    if c is not None:
        b_free.append(c * ca.sum1(a) - (sum(b_free) if b_free else 0))
    b = ca.vertcat(*b_free)
    ar = ca.mtimes(ca.DM(va.real), a)
    ai = ca.mtimes(ca.DM(va.imag), a)
    nr = ca.mtimes(ca.DM(vb.real), b) - ar * ca.DM(w)
    ni = ca.mtimes(ca.DM(vb.imag), b) - ai * ca.DM(w)
    num2 = nr**2 + ni**2
    den2 = ar**2 + ai**2
    start_err = (
        relative_errors(fix_dc(b_start, a_start, c), a_start, fs, target.f_hz, target.response)
        * target.weights
    )
    opti.subject_to(opti.bounded(-K_MAX, kvar, K_MAX))
    if objective == "ls":
        opti.minimize(ca.sum1(num2 / den2) / max(float(np.sum(start_err**2)), 1e-24))
    else:
        s = opti.variable()
        scale = max(float(np.max(start_err)) ** 2, 1e-24)
        opti.subject_to(num2 <= s * scale * den2)
        opti.minimize(s)
        opti.set_initial(s, 1.01)
    opti.set_initial(kvar, _k_from_a(a_start, rho))
    if n_free:
        opti.set_initial(yb, b_start[:n_free] / sb)
    value, stats = solve(
        opti,
        f"IIR fit ({nb},{na}, {objective})",
        max_iter,
        tol,
        runs,
        STAGES[objective],
        label,
        progress,
    )
    a_val = [float(v) for v in np.atleast_1d(value(a))]
    b_val = [float(v) for v in np.atleast_1d(value(b))]
    a_val[0] = 1.0
    return b_val, a_val, stats


def solve_iir(
    target: FitTarget,
    fs: float,
    nb: int,
    na: int,
    rho: float,
    objective: str,
    max_iter: int,
    tol: float,
    runs: list | None = None,
    progress=None,
):
    """Ipopt from several starts; the best local solution for the objective is kept.

    Starts: Steiglitz-McBride (stabilized into rho) and all poles at 0; for minimax first the
    least-squares stage from those two, whose optimum is one more start (and a candidate:
    minimax is never worse than it). Every Ipopt run, converged or not, is appended to
    ``runs`` (:class:`ffgen.fit.solver.SolverRun`), each limited to ``max_iter`` iterations.

    Parameters
    ----------
    target : FitTarget
        What is fitted, on its grid.
    fs : float
        Sampling rate in Hz.
    nb, na : int
        Numerator and denominator orders.
    rho : float
        Pole radius bound.
    objective : {"ls", "minimax"}
        Least squares or minimax of the relative error.
    max_iter : int
        Ipopt's iteration limit per run.
    tol : float
        Ipopt's tolerance.
    runs : list, optional
        Receives every :class:`~ffgen.fit.solver.SolverRun`.
    progress : Progress, optional
        Hears of every iteration.

    Returns
    -------
    (list of float, list of float, dict)
        b, a (ascending z^-1, a_0 = 1) and ``{"solver_status", "iterations", "start"}``;
        the iterations are those of every run.

    Raises
    ------
    FitError
        When no start converged, naming every run (stage, start, status, iterations).
    """
    runs = [] if runs is None else runs
    first = len(runs)
    starts = [
        ("steiglitz-mcbride", _sk_start(target, fs, nb, na, rho)),
        ("zero poles", [1.0] + [0.0] * na),
    ]
    candidates = []
    if objective == "minimax":
        ls = _candidates(target, fs, nb, na, rho, "ls", starts, max_iter, tol, runs, progress)
        if ls:
            _, b, a, status, _ = min(ls, key=lambda c: c[0])
            starts.append(("least-squares optimum", a))
            candidates.append((_score(target, fs, b, a, objective), b, a, status, "least squares"))
    candidates += _candidates(
        target, fs, nb, na, rho, objective, starts, max_iter, tol, runs, progress
    )
    mine = runs[first:]
    if not candidates:
        raise FitError(
            f"IIR fit ({nb},{na}, {objective}): no start converged: "
            + "; ".join(r.line() for r in mine)
            + "; use fewer coefficients, objective ls or a larger max_iter"
        )
    _, b, a, status, label = min(candidates, key=lambda c: c[0])
    return (
        b,
        a,
        {"solver_status": status, "iterations": sum(r.iterations for r in mine), "start": label},
    )


def _score(target, fs, b, a, objective) -> float:
    """The objective of a candidate: largest or summed squared weighted relative error."""
    err = (
        relative_errors(fix_dc(b, a, target.dc), a, fs, target.f_hz, target.response)
        * target.weights
    )
    return float(np.max(err)) if objective == "minimax" else float(np.sum(err**2))


def _candidates(target, fs, nb, na, rho, objective, starts, max_iter, tol, runs, progress):
    """(score, b, a, status, start) of every start that converged for ``objective``."""
    out = []
    for label, a_start in starts:
        try:
            b, a, stats = _refine_start(
                target, fs, nb, na, rho, objective, a_start, max_iter, tol, label, runs, progress
            )
        except FitError:
            continue  # recorded in runs; the message lists them all
        out.append((_score(target, fs, b, a, objective), b, a, stats["return_status"], label))
    return out
