"""FIR controllers b_0 + b_1 z^-1 + ... + b_{n-1} z^-(n-1) (Eq. 36) fitted with CasADi.

The relative error is linear in b, so least squares and minimax are both convex. The DC
constraint sum(b) = c is eliminated (b = b0 + Z y with Z an orthonormal basis of sum = 0), and
the problem is posed in an orthonormal basis Q of the stacked error matrix (QR), which keeps it
well conditioned although the taps themselves reach 1e3-1e4. An optional bound on the noise
gain sqrt(sum b^2) (the RMS of the command for white input noise of unit RMS, as in
:mod:`ffgen.analysis.precision`) is a convex constraint.
"""

from __future__ import annotations

import math

import numpy as np

from ffgen.errors import FitError
from ffgen.fit.solver import solve
from ffgen.fit.target import FitTarget, weighted_rows

__all__ = ["solve_fir", "MAX_TAPS", "MAX_CONDITION"]

MAX_TAPS = 64
MAX_CONDITION = 1e13  # of the stacked FIR error matrix; beyond it the taps are noise


def _null_basis(n: int):
    """Orthonormal basis of {b : sum(b) = 0}, shape (n, n - 1)."""
    q, _ = np.linalg.qr(np.column_stack([np.ones(n), np.eye(n)[:, : n - 1]]))
    return q[:, 1:]


def solve_fir(
    target: FitTarget,
    fs: float,
    taps: int,
    objective: str,
    noise_gain_max: float | None,
    max_iter: int,
    tol: float,
    runs=None,
    progress=None,
):
    """The FIR taps for ``objective`` ("ls" or "minimax") and the solver record.

    ``noise_gain_max`` bounds the noise gain sqrt(sum b^2). The Ipopt run is appended to
    ``runs`` (see :func:`ffgen.fit.solver.solve`).

    Parameters
    ----------
    target : FitTarget
        What is fitted, on its grid.
    fs : float
        Sampling rate in Hz.
    taps : int
        Number of taps.
    objective : {"ls", "minimax"}
        Least squares or minimax of the relative error.
    noise_gain_max : float or None
        Bound on sqrt(sum b^2); None: unbounded.
    max_iter : int
        Ipopt's iteration limit.
    tol : float
        Ipopt's tolerance.
    runs : list, optional
        Receives the :class:`~ffgen.fit.solver.SolverRun` of the Ipopt run.
    progress : Progress, optional
        Hears of every iteration.

    Returns
    -------
    (list of float, dict)
        The taps and ``{"solver_status", "iterations"}``.

    Raises
    ------
    FitError
        Infeasible noise-gain bound, too many taps for the band (ill-conditioned), or a solver
        that did not converge.
    """
    import casadi as ca  # casadi costs 0.15 s to import: only fits need it

    v, w = weighted_rows(target, taps, fs)
    m = np.vstack([v.real, v.imag])  # stacked error = m b - rhs
    rhs = np.concatenate([w, np.zeros_like(w)])
    c = target.dc
    if c is not None:
        z_basis, b0 = _null_basis(taps), np.full(taps, c / taps)
    else:
        z_basis, b0 = np.eye(taps), np.zeros(taps)
    if noise_gain_max is not None:
        floor = abs(c) / math.sqrt(taps) if c is not None else 0.0  # Cauchy-Schwarz
        if noise_gain_max <= floor:
            raise FitError(
                f"infeasible: the DC gain {c:g} with {taps} taps needs a noise gain "
                f"sqrt(sum b^2) >= {floor:.6g}, above the bound {noise_gain_max:g}"
            )
    if z_basis.shape[1] == 0:  # one tap, fixed by the DC gain
        return list(b0), {"solver_status": "fixed by the DC constraint", "iterations": 0}
    q, r = np.linalg.qr(m @ z_basis)
    cond = np.linalg.cond(r)
    if not np.isfinite(cond) or cond > MAX_CONDITION:
        raise FitError(
            f"{taps} taps are too many for the band {target.f_hz[0]:g}.."
            f"{target.f_hz[-1]:g} Hz at fs = {fs:g} Hz (condition number "
            f"{cond:.1e}); use fewer taps or a wider band"
        )
    e0 = m @ b0 - rhs
    t_map = z_basis @ np.linalg.inv(r)  # b = b0 + t_map x, x = R y
    x_ls = -q.T @ e0
    k_rows = len(w)
    qr_, qi_ = q[:k_rows], q[k_rows:]
    er0, ei0 = e0[:k_rows], e0[k_rows:]
    opti = ca.Opti()
    x = opti.variable(q.shape[1])
    er = ca.mtimes(ca.DM(qr_), x) + ca.DM(er0)
    ei = ca.mtimes(ca.DM(qi_), x) + ca.DM(ei0)
    if noise_gain_max is not None:
        bx = ca.mtimes(ca.DM(t_map), x) + ca.DM(b0)
        opti.subject_to(ca.sumsqr(bx) / noise_gain_max**2 <= 1)
    # Scales from the flat start b0 (an O(1) relative error), floored so that a target the
    # FIR reproduces exactly (optimum 0) stays well posed.
    e_ls2 = (qr_ @ x_ls + er0) ** 2 + (qi_ @ x_ls + ei0) ** 2
    e_flat2 = er0**2 + ei0**2
    scale = max(float(np.max(e_ls2)), 1e-14 * float(np.max(e_flat2)), 1e-300)
    if objective == "ls":
        # Q is orthonormal: the Hessian is the identity and Newton's first step is exact.
        opti.minimize(ca.sumsqr(ca.vertcat(er, ei)) / max(float(np.sum(e_flat2)), 1e-300))
        stage, start = "least squares", "flat taps"
    else:
        stage, start = "minimax", "least-squares taps"
        s = opti.variable()
        opti.subject_to(er**2 + ei**2 <= s * scale)
        opti.minimize(s)
        opti.set_initial(x, x_ls)
        opti.set_initial(s, 1.0)
    value, stats = solve(
        opti, f"FIR fit ({taps} taps, {objective})", max_iter, tol, runs, stage, start, progress
    )
    xs = np.atleast_1d(np.asarray(value(x), dtype=float)).reshape(-1)
    b = b0 + t_map @ xs
    if noise_gain_max is not None:
        b = _pull_inside(b, b0, noise_gain_max**2)
    return list(b), {
        "solver_status": stats["return_status"],
        "iterations": int(stats["iter_count"]),
    }


def _pull_inside(b, b0, bound):
    """Shrink b toward b0 so sum(b^2) <= bound despite Ipopt's constraint tolerance.

    b - b0 is orthogonal to b0 (b0 is the minimum-norm point with the DC gain), so the noise
    gain is |b0|^2 + t^2 |b - b0|^2 and t < 1 keeps the DC gain.
    """
    d = b - b0
    base, spread = float(b0 @ b0), float(d @ d)
    if float(b @ b) <= bound * (1 - 1e-12) or spread == 0:
        return b
    t = math.sqrt(max(bound * (1 - 1e-12) - base, 0.0) / spread)
    return b0 + min(t, 1.0) * d
