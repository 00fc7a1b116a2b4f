"""Discrete feedforward controllers fitted in the frequency domain (Eqs. 36-37), with CasADi.

Instead of discretising the improper inverse D(s)/N(s) with difference stencils, the
coefficients of an FIR (Eq. 36) or IIR (Eq. 37) controller

    G_d(z) = (b_0 + b_1 z^-1 + ... + b_nb z^-nb) / (1 + a_1 z^-1 + ... + a_na z^-na)

are chosen so that the relative error

    e_k = G_d(e^{j w_k dt}) / G_t(j w_k) - 1 = G_d(e^{j w_k dt}) H(j w_k) - 1

is small over a band, where G_t is the target controller and H = 1/G_t the plant-side response
(the plant G(s), times e^{-j w tau} when a known delay tau is to be compensated, or a measured
plant FRF). Objectives:

* ``"ls"``: weighted least squares, min sum_k (W_k |e_k|)^2 (stacked over all plants);
* ``"minimax"``: epigraph form, min s subject to (W_k |e_k|)^2 <= s for every k and plant.

Constraints: the DC gain sum(b)/sum(a) equals the target's DC gain exactly (the constraint is
eliminated, so it holds to rounding); IIR poles lie inside the radius rho < 1 by construction
(the denominator is parametrised by the reflection coefficients k_i of A(rho w), bounded by
|k_i| <= 1 - 1e-4; by the Schur-Cohn test every pole of A is then strictly inside |z| < rho;
checked with numpy.roots after the solve); an optional bound on the FIR noise gain sum(b^2).

For an FIR the error is linear in b, so both objectives are convex; they are solved with
CasADi's Opti + Ipopt in an orthonormal basis of the stacked error matrix (QR), which makes
the problem well conditioned although the taps themselves reach 1e3-1e4. The IIR problem is
nonconvex: Steiglitz-McBride (SK) iterations (numpy linear least squares) give a start that is
stabilised into the radius rho, a second start has all poles at 0, and Ipopt refines both on
the true objective; the better result is kept.

The result is the same :class:`~ffgen.derive.feedforward.DiscreteFeedforward` the stencil designs
produce (method ``"fit-fir"`` or ``"fit-iir"``), with the fit record in ``info``.

Examples
--------
>>> from ffgen.derive.plant import Plant
>>> ff = fit(Plant.builtin("fig5"), 2000.0, taps=5, objective="minimax")
>>> ff.method, len(ff.b), ff.info_dict()["max_rel_error"] < 0.005
('fit-fir', 5, True)
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass

from ffgen.errors import FFGenError, FitError
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.plant import Plant, as_plant

__all__ = ["FitTarget", "build_target", "fit", "fit_fir", "fit_iir", "default_band",
           "relative_errors", "OBJECTIVES"]

OBJECTIVES = ("ls", "minimax")
DEFAULT_GRID = 200
DEFAULT_RHO = 0.99
MAX_TAPS = 64
MAX_ORDER = 16
MAX_GRID = 20000
MAX_CONDITION = 1e13      # of the stacked FIR error matrix; beyond it the taps are noise
K_MAX = 1.0 - 1e-4       # reflection-coefficient bound: poles strictly inside rho, with a
                          # margin (~1e-5 relative) that numpy.roots resolves for clustered poles
SK_ITERATIONS = 30
_OK_STATUS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def default_band(fs: float) -> tuple[float, float]:
    """0 to 50 Hz at 2 kHz, scaled with the sampling rate otherwise."""
    return (0.0, 50.0 * fs / 2000.0)


@dataclass(frozen=True)
class FitTarget:
    """What a fit approximates, sampled on its frequency grid.

    Attributes
    ----------
    f_hz : numpy.ndarray, shape (K,)
        Grid frequencies in Hz.
    response : numpy.ndarray, shape (P, K)
        Plant-side response H_p = 1/G_t per plant (delay factor included); the relative error
        of a controller G_d is ``G_d * H_p - 1``.
    weights : numpy.ndarray, shape (P, K)
        Amplitude weights W of the relative error.
    labels : tuple of str
        One label per row of ``response``.
    dc : float or None
        DC gain the controller is constrained to (None: unconstrained).
    dc_each : tuple of float
        DC gain of each target's inverse (empty when unknown).
    plants : tuple of Plant
        The plant models (empty for a measured FRF without a model).
    delay_s : float
        Delay compensated (including the half sample of a zero-order hold).
    kind : str
        "model" or "frf".
    description : str
        One line for the record.
    """

    f_hz: object
    response: object
    weights: object
    labels: tuple
    dc: float | None
    dc_each: tuple
    plants: tuple
    delay_s: float
    kind: str
    description: str

    def dense_response(self, f_hz):
        """H_p on another grid (model targets only): for an independent error check."""
        import numpy as np
        f = np.asarray(f_hz, dtype=float)
        shift = np.exp(-2j * np.pi * f * self.delay_s)
        return np.array([p.freqresp(f) * shift for p in self.plants])


# -- targets ---------------------------------------------------------------------------------
def _check_band(band, fs: float) -> tuple[float, float]:
    if not (isinstance(fs, (int, float)) and math.isfinite(fs) and fs > 0):
        raise FitError(f"fs must be a positive finite number, not {fs!r}")
    if band is None:
        return default_band(fs)
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise FitError(f"band must be two numbers (low, high) in Hz, not {band!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi <= lo:
        raise FitError(f"band {lo:g}..{hi:g} Hz is invalid (need 0 <= low < high)")
    if hi > fs / 2:
        raise FitError(f"band {lo:g}..{hi:g} Hz goes beyond the Nyquist frequency "
                       f"{fs / 2:g} Hz at fs = {fs:g} Hz")
    return lo, hi


def _plant_dc(plant: Plant) -> float:
    if plant.num[-1] == 0:
        raise FitError(f"plant {plant.name} has a zero at s = 0: its inverse has no finite DC gain")
    return float(plant.den[-1] / plant.num[-1])


def _balanced_dc(values) -> float:
    """The DC gain c minimising max_p |c/g_p - 1| over the targets' DC gains g_p."""
    lo, hi = min(values), max(values)
    if lo <= 0 <= hi:
        raise FitError("the plants' DC gains differ in sign (or one is zero); "
                       "a common DC constraint is impossible: pass dc=False")
    return 2.0 / (1.0 / lo + 1.0 / hi)


def _resolve_dc(dc, known: float | None, what: str) -> float | None:
    if dc is False or dc is None:
        return None
    if dc is True or dc == "auto":
        if known is None and dc is True:
            raise FitError(f"the DC gain of {what} is unknown (no 0 Hz point and no model): "
                           "pass dc=False (--no-dc) or a model")
        return known
    try:
        value = float(dc)
    except (TypeError, ValueError):
        raise FitError(f"dc must be True, False, 'auto' or a number, not {dc!r}") from None
    if not math.isfinite(value):
        raise FitError("dc gain must be finite")
    return value


def _weights(weights, shape, f):
    import numpy as np
    if weights is None:
        return np.ones(shape)
    w = weights(f) if callable(weights) else weights
    try:
        w = np.broadcast_to(np.asarray(w, dtype=float), shape).copy()
    except ValueError:
        raise FitError(f"weights must match the grid ({shape[-1]} points)") from None
    if not np.all(np.isfinite(w)) or np.any(w < 0) or not np.any(w > 0):
        raise FitError("weights must be finite, >= 0 and not all zero")
    return w


def build_target(plant=None, fs: float = 2000.0, *, plants=None, frf=None, band=None,
                 grid: int = DEFAULT_GRID, delay: float = 0.0, zoh: bool = False,
                 dc="auto", weights=None) -> FitTarget:
    """Sample the fit target on its grid.

    Parameters
    ----------
    plant : Plant-like or None
        Nominal plant model (first of the robust set; with ``frf`` only the recorded model and
        the DC gain when the FRF has no 0 Hz point).
    fs : float
        Sampling rate in Hz.
    plants : sequence of Plant-like, optional
        Further plants for a robust fit (the set is ``plant`` followed by these).
    frf : FrequencyResponse or path, optional
        Measured PLANT response; its measured frequencies inside the band form the grid.
    band : (float, float), optional
        Band in Hz (default :func:`default_band`).
    grid : int
        Number of equally spaced grid points (model targets).
    delay : float
        Known delay tau (s) to compensate: the target becomes e^{j w tau} D/N.
    zoh : bool
        Also compensate the half-sample delay dt/2 of the DAC's zero-order hold.
    dc : bool, "auto" or float
        Exact DC constraint: "auto" constrains when the target's DC gain is known, True
        insists, False drops it, a number sets it. With several plants of different DC gain
        the constrained value is the one that balances their relative DC errors.
    weights : array or callable, optional
        Amplitude weights W(f) of the relative error (broadcast to (P, K)).
    """
    import numpy as np

    lo, hi = _check_band(band, fs)
    if not (isinstance(delay, (int, float)) and math.isfinite(delay) and delay >= 0):
        raise FitError(f"delay must be a finite number of seconds >= 0, not {delay!r}")
    tau = float(delay) + (0.5 / fs if zoh else 0.0)
    models = [as_plant(p) for p in ([plant] if plant is not None else []) + list(plants or [])]
    if frf is not None:
        return _frf_target(frf, models, lo, hi, tau, dc, weights)
    if not models:
        raise FitError("nothing to fit: give a plant model, several plants or a measured FRF")
    if isinstance(grid, bool) or not isinstance(grid, int) or not 2 <= grid <= MAX_GRID:
        raise FitError(f"grid must be an integer number of points in 2..{MAX_GRID}, not {grid!r}")
    f = np.linspace(lo, hi, grid)
    shift = np.exp(-2j * np.pi * f * tau)
    with np.errstate(divide="ignore", invalid="ignore"):   # poles on the axis: checked below
        response = np.array([p.freqresp(f) * shift for p in models])
    _check_response(response, [p.name for p in models])
    dc_each = tuple(_plant_dc(p) for p in models)
    known = dc_each[0] if len(set(dc_each)) == 1 else _balanced_dc(dc_each)
    names = ", ".join(p.name for p in models)
    what = f"inverse of {names}" + (f" times e^(jw*{tau:g})" if tau else "")
    return FitTarget(f, response, _weights(weights, response.shape, f),
                     tuple(p.name for p in models), _resolve_dc(dc, known, what), dc_each,
                     tuple(models), tau, "model", what)


def _frf_target(frf, models, lo, hi, tau, dc, weights) -> FitTarget:
    import numpy as np

    from ffgen.files.frf import FrequencyResponse, read_frf_csv
    if not isinstance(frf, FrequencyResponse):
        frf = read_frf_csv(frf)
    if len(models) > 1:
        raise FitError("a measured FRF cannot be combined with several plants; "
                       "fit one FRF, or several models")
    f_all, h_all = frf.f, frf.response
    if f_all[-1] < hi * (1 - 1e-9):
        raise FitError(f"FRF {frf.name} reaches only {f_all[-1]:g} Hz but the band goes to "
                       f"{hi:g} Hz: pass a band inside the measured range")
    inside = (f_all >= lo) & (f_all <= hi)
    f = f_all[inside]
    response = (h_all[inside] * np.exp(-2j * np.pi * f * tau))[None, :]
    _check_response(response, [frf.name])
    known = None
    if f_all[0] == 0.0:
        known = 1.0 / float(h_all[0].real) if h_all[0].real != 0 else None
    elif models:
        known = _plant_dc(models[0])
    what = f"inverse of measured FRF {frf.name}" + (f" times e^(jw*{tau:g})" if tau else "")
    return FitTarget(f, response, _weights(weights, response.shape, f), (frf.name,),
                     _resolve_dc(dc, known, what), () if known is None else (known,),
                     tuple(models), tau, "frf", what)


def _check_response(response, labels) -> None:
    import numpy as np
    for row, label in zip(response, labels):
        if not np.all(np.isfinite(row)):
            raise FitError(f"{label}: the plant response is not finite on the band "
                           "(a pole on the imaginary axis?); start the band above it")
        if np.any(np.abs(row) == 0):
            raise FitError(f"{label}: the plant response is zero in the band; its inverse is "
                           "infinite there")


# -- errors ----------------------------------------------------------------------------------
def relative_errors(b, a, fs: float, f_hz, response):
    """|G_d(e^{j w dt}) H(j w) - 1| for b, a (ascending z^-1) against plant-side H, shape (P, K)."""
    import numpy as np
    zinv = np.exp(-2j * np.pi * np.asarray(f_hz, dtype=float) / fs)
    gd = np.polyval(np.asarray(b, float)[::-1], zinv) / np.polyval(np.asarray(a, float)[::-1], zinv)
    return np.abs(gd * np.atleast_2d(response) - 1.0)


# -- CasADi helpers --------------------------------------------------------------------------
def _ipopt_options(max_iter: int, tol: float) -> dict:
    return {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
            "ipopt.max_iter": int(max_iter), "ipopt.tol": float(tol),
            "ipopt.acceptable_tol": max(float(tol) * 100, 1e-9)}


def _solve(opti, what: str):
    """Run Opti; FitError unless Ipopt reports success. Returns (solution, stats)."""
    try:
        sol = opti.solve()
    except RuntimeError:
        stats = opti.stats()
        raise FitError(f"{what}: the solver did not converge "
                       f"(Ipopt status {stats.get('return_status', 'unknown')}, "
                       f"{stats.get('iter_count', '?')} iterations)") from None
    stats = sol.stats()
    if stats.get("return_status") not in _OK_STATUS:
        raise FitError(f"{what}: the solver did not converge "
                       f"(Ipopt status {stats.get('return_status')})")
    return sol, stats


def _stacked(target: FitTarget, n: int, fs: float):
    """Complex matrix V[r, i] = W_r H_r z_r^-i over all rows r = (plant, frequency)."""
    import numpy as np
    zinv = np.exp(-2j * np.pi * target.f_hz / fs)
    powers = zinv[:, None] ** np.arange(n)[None, :]
    v = (target.weights * target.response)[:, :, None] * powers[None, :, :]
    return v.reshape(-1, n), target.weights.reshape(-1)


def _null_basis(n: int):
    """Orthonormal basis of {b : sum(b) = 0}, shape (n, n - 1)."""
    import numpy as np
    q, _ = np.linalg.qr(np.column_stack([np.ones(n), np.eye(n)[:, : n - 1]]))
    return q[:, 1:]


def _fix_dc(b, a, dc):
    """Set the last tap so that sum(b) / sum(a) == dc to rounding (sums taken exactly)."""
    if dc is None:
        return list(b)
    b = [float(v) for v in b]
    b[-1] = float(dc * math.fsum(a) - math.fsum(b[:-1]))
    return b


# -- FIR (Eq. 36) ----------------------------------------------------------------------------
def _fit_fir(target: FitTarget, fs, taps, objective, noise_gain_max, max_iter, tol):
    import casadi as ca
    import numpy as np

    v, w = _stacked(target, taps, fs)
    m = np.vstack([v.real, v.imag])                       # stacked error = m b - rhs
    rhs = np.concatenate([w, np.zeros_like(w)])
    c = target.dc
    if c is not None:
        z_basis, b0 = _null_basis(taps), np.full(taps, c / taps)
    else:
        z_basis, b0 = np.eye(taps), np.zeros(taps)
    if noise_gain_max is not None:
        floor = c * c / taps if c is not None else 0.0
        if noise_gain_max <= floor:
            raise FitError(f"infeasible: the DC gain {c:g} with {taps} taps needs a noise gain "
                           f"sum(b^2) >= {floor:.6g}, above the bound {noise_gain_max:g}")
    if z_basis.shape[1] == 0:                               # one tap, fixed by the DC gain
        return list(b0), {"solver_status": "fixed by the DC constraint", "iterations": 0}
    q, r = np.linalg.qr(m @ z_basis)
    cond = np.linalg.cond(r)
    if not np.isfinite(cond) or cond > MAX_CONDITION:
        raise FitError(f"{taps} taps are too many for the band {target.f_hz[0]:g}.."
                       f"{target.f_hz[-1]:g} Hz at fs = {fs:g} Hz (condition number "
                       f"{cond:.1e}); use fewer taps or a wider band")
    e0 = m @ b0 - rhs
    t_map = z_basis @ np.linalg.inv(r)                      # b = b0 + t_map x, x = R y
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
        opti.subject_to(ca.sumsqr(bx) / noise_gain_max <= 1)
    # Scales from the flat start b0 (an O(1) relative error), floored so that a target the
    # FIR reproduces exactly (optimum 0) stays well posed.
    e_ls2 = (qr_ @ x_ls + er0) ** 2 + (qi_ @ x_ls + ei0) ** 2
    e_flat2 = er0 ** 2 + ei0 ** 2
    scale = max(float(np.max(e_ls2)), 1e-14 * float(np.max(e_flat2)), 1e-300)
    if objective == "ls":
        # Q is orthonormal: the Hessian is the identity and Newton's first step is exact.
        opti.minimize(ca.sumsqr(ca.vertcat(er, ei)) / max(float(np.sum(e_flat2)), 1e-300))
    else:
        s = opti.variable()
        opti.subject_to(er ** 2 + ei ** 2 <= s * scale)
        opti.minimize(s)
        opti.set_initial(x, x_ls)
        opti.set_initial(s, 1.0)
    opti.solver("ipopt", _ipopt_options(max_iter, tol))
    sol, stats = _solve(opti, f"FIR fit ({taps} taps, {objective})")
    xs = np.atleast_1d(np.asarray(sol.value(x), dtype=float)).reshape(-1)
    b = b0 + t_map @ xs
    if noise_gain_max is not None:
        b = _pull_inside(b, b0, noise_gain_max)
    return list(b), {"solver_status": stats["return_status"],
                     "iterations": int(stats["iter_count"])}


def _pull_inside(b, b0, bound):
    """Shrink b toward b0 so sum(b^2) <= bound despite Ipopt's constraint tolerance.

    b - b0 is orthogonal to b0 (b0 is the minimum-norm point with the DC gain), so the noise
    gain is |b0|^2 + t^2 |b - b0|^2 and t < 1 keeps the DC gain.
    """
    import numpy as np
    d = b - b0
    base, spread = float(b0 @ b0), float(d @ d)
    if float(b @ b) <= bound * (1 - 1e-12) or spread == 0:
        return b
    t = math.sqrt(max(bound * (1 - 1e-12) - base, 0.0) / spread)
    return b0 + min(t, 1.0) * d


# -- IIR (Eq. 37) ----------------------------------------------------------------------------
def _step_up(k):
    """Reflection coefficients -> monic polynomial (ascending powers), Levinson step-up."""
    a = [1.0]
    for m, km in enumerate(k, start=1):
        prev = a + [0.0]
        a = [prev[i] + km * prev[m - i] for i in range(m + 1)]
    return a


def _step_down(a):
    """Monic polynomial (ascending) -> reflection coefficients, or None if not Schur-stable."""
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
    import numpy as np
    aw = [coef / rho ** i for i, coef in enumerate(a)]
    k = _step_down(aw)
    if k is None:
        raise FitError("internal: start denominator is not inside the pole radius")
    return np.clip(k, -K_MAX, K_MAX)


def _stabilise(a, rho):
    """Move poles of a (ascending z^-1) to at most 0.95 rho (reflected if outside)."""
    import numpy as np
    poles = np.roots(a) if len(a) > 1 else np.zeros(0)
    limit = 0.95 * rho
    fixed = []
    for p in poles:
        r = abs(p)
        if r > rho:
            p = p * (rho * rho / r) / r if r > 0 else p     # reflect into the circle rho
            r = abs(p)
        fixed.append(p * (limit / r) if r > limit else p)
    out = np.real(np.poly(fixed)) if fixed else np.ones(1)
    return list(out / out[0])


def _lstsq_dc(m, rhs, c_row, c_val):
    """min ||m u - rhs|| subject to c_row . u = c_val (or unconstrained when c_row is None)."""
    import numpy as np
    if c_row is None:
        return np.linalg.lstsq(m, rhs, rcond=None)[0]
    u0 = c_row * (c_val / float(c_row @ c_row))
    q, _ = np.linalg.qr(np.column_stack([c_row, np.eye(len(c_row))]))
    z = q[:, 1: len(c_row)]
    y = np.linalg.lstsq(m @ z, rhs - m @ u0, rcond=None)[0]
    return u0 + z @ y


def _b_for_a(target, fs, nb, a, c):
    """Best numerator (LS of the relative error) for a fixed denominator a."""
    import numpy as np
    vb, w = _stacked(target, nb + 1, fs)
    zinv = np.exp(-2j * np.pi * target.f_hz / fs)
    den = np.tile(np.polyval(np.asarray(a)[::-1], zinv), len(target.labels))
    mc = vb / den[:, None]
    m = np.vstack([mc.real, mc.imag])
    rhs = np.concatenate([w, np.zeros_like(w)])
    row = np.ones(nb + 1) if c is not None else None
    return _lstsq_dc(m, rhs, row, (c * math.fsum(a)) if c is not None else 0.0)


def _sk_start(target, fs, nb, na, rho):
    """Steiglitz-McBride (SK) iterations: min |W (B H - A) / A_prev|^2 with a_0 = 1."""
    import numpy as np
    vb, w = _stacked(target, nb + 1, fs)
    zinv = np.exp(-2j * np.pi * target.f_hz / fs)
    va = np.tile(zinv[:, None] ** np.arange(na + 1)[None, :], (len(target.labels), 1))
    c = target.dc
    row = np.r_[np.ones(nb + 1), -c * np.ones(na)] if c is not None else None
    a = np.r_[1.0, np.zeros(na)]
    for _ in range(SK_ITERATIONS):
        scale = 1.0 / np.maximum(np.abs(va @ a), 1e-12)
        mc = np.column_stack([vb, -(w[:, None] * va[:, 1:])]) * scale[:, None]
        rc = w * va[:, 0] * scale
        u = _lstsq_dc(np.vstack([mc.real, mc.imag]), np.concatenate([rc.real, rc.imag]),
                      row, c if c is not None else 0.0)
        a_new = np.r_[1.0, u[nb + 1:]]
        if not np.all(np.isfinite(a_new)):
            break
        done = np.max(np.abs(a_new - a)) < 1e-10 * max(1.0, float(np.max(np.abs(a_new))))
        a = a_new
        if done:
            break
    return _stabilise(list(a), rho)


def _iir_solve(target, fs, nb, na, rho, objective, a_start, max_iter, tol):
    import casadi as ca
    import numpy as np

    c = target.dc
    b_start = _b_for_a(target, fs, nb, a_start, c)
    vb, w = _stacked(target, nb + 1, fs)
    zinv = np.exp(-2j * np.pi * target.f_hz / fs)
    va = np.tile(zinv[:, None] ** np.arange(na + 1)[None, :], (len(target.labels), 1))
    n_free = nb if c is not None else nb + 1
    sb = np.maximum(np.abs(b_start[:n_free]), 1e-6 * max(1.0, float(np.max(np.abs(b_start)))))

    opti = ca.Opti()
    kvar = opti.variable(na)
    yb = opti.variable(n_free) if n_free else None
    k = [kvar[i] for i in range(na)]
    a = ca.vertcat(*[coef * rho ** i for i, coef in enumerate(_step_up(k))])
    b_free = [sb[i] * yb[i] for i in range(n_free)]
    if c is not None:
        b_free.append(c * ca.sum1(a) - (sum(b_free) if b_free else 0))
    b = ca.vertcat(*b_free)
    ar = ca.mtimes(ca.DM(va.real), a)
    ai = ca.mtimes(ca.DM(va.imag), a)
    nr = ca.mtimes(ca.DM(vb.real), b) - ar * ca.DM(w)
    ni = ca.mtimes(ca.DM(vb.imag), b) - ai * ca.DM(w)
    num2 = nr ** 2 + ni ** 2
    den2 = ar ** 2 + ai ** 2
    start_err = relative_errors(_fix_dc(b_start, a_start, c), a_start, fs, target.f_hz,
                                target.response) * target.weights
    opti.subject_to(opti.bounded(-K_MAX, kvar, K_MAX))
    if objective == "ls":
        opti.minimize(ca.sum1(num2 / den2) / max(float(np.sum(start_err ** 2)), 1e-24))
    else:
        s = opti.variable()
        scale = max(float(np.max(start_err)) ** 2, 1e-24)
        opti.subject_to(num2 <= s * scale * den2)
        opti.minimize(s)
        opti.set_initial(s, 1.01)
    opti.set_initial(kvar, _k_from_a(a_start, rho))
    if n_free:
        opti.set_initial(yb, b_start[:n_free] / sb)
    opti.solver("ipopt", _ipopt_options(max_iter, tol))
    sol, stats = _solve(opti, f"IIR fit ({nb},{na}, {objective})")
    a_val = [float(v) for v in np.atleast_1d(sol.value(a))]
    b_val = [float(v) for v in np.atleast_1d(sol.value(b))]
    a_val[0] = 1.0
    return b_val, a_val, stats


def _fit_iir(target, fs, nb, na, rho, objective, max_iter, tol):
    """Ipopt from several starts; the best local solution for the objective is kept.

    Starts: Steiglitz-McBride (stabilised into rho), all poles at 0, and for minimax the
    least-squares optimum (which is also a candidate: minimax is never worse than it).
    """
    import numpy as np

    def score(b, a):
        err = relative_errors(_fix_dc(b, a, target.dc), a, fs, target.f_hz,
                              target.response) * target.weights
        return float(np.max(err)) if objective == "minimax" else float(np.sum(err ** 2))

    starts = [("steiglitz-mcbride", _sk_start(target, fs, nb, na, rho)),
              ("zero poles", [1.0] + [0.0] * na)]
    candidates, failures, iterations = [], [], 0
    if objective == "minimax":
        try:
            b, a, record = _fit_iir(target, fs, nb, na, rho, "ls", max_iter, tol)
        except FitError as exc:
            failures.append(str(exc))
        else:
            iterations += record["iterations"]
            starts.append(("least-squares optimum", a))
            candidates.append((score(b, a), b, a, record["solver_status"], "least squares"))
    for label, a_start in starts:
        try:
            b, a, stats = _iir_solve(target, fs, nb, na, rho, objective, a_start, max_iter, tol)
        except FitError as exc:
            failures.append(str(exc))
            continue
        iterations += int(stats["iter_count"])
        candidates.append((score(b, a), b, a, stats["return_status"], label))
    if not candidates:
        raise FitError(failures[0])
    _, b, a, status, label = min(candidates, key=lambda c: c[0])
    return b, a, {"solver_status": status, "iterations": iterations, "start": label}


# -- public API ------------------------------------------------------------------------------
def _default_name(target: FitTarget, shape: str) -> str:
    base = target.labels[0] if target.labels else "fit"
    base = re.sub(r"[^A-Za-z0-9_]", "_", base.replace(".", "p"))
    robust = "_robust" if len(target.labels) > 1 else ""
    return f"ff_{base}{robust}_{shape}"


def _check_order(value, what: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise FitError(f"{what} must be an integer in {low}..{high}, not {value!r}")
    return value


def _check_shape(taps, iir, rho, noise_gain_max) -> tuple[int, int]:
    """(nb, na) of the request; FitError for bad orders, rho or noise bound."""
    if (taps is None) == (iir is None):
        raise FitError("give exactly one of taps (FIR) or iir=(nb, na) (IIR)")
    if noise_gain_max is not None and not (isinstance(noise_gain_max, (int, float))
                                           and math.isfinite(noise_gain_max)
                                           and noise_gain_max > 0):
        raise FitError(f"noise_gain_max must be a positive number, not {noise_gain_max!r}")
    if taps is not None:
        return _check_order(taps, "taps", 1, MAX_TAPS) - 1, 0
    try:
        nb, na = iir
    except (TypeError, ValueError):
        raise FitError(f"iir must be a pair (nb, na), not {iir!r}") from None
    nb = _check_order(nb, "IIR numerator order", 0, MAX_ORDER)
    na = _check_order(na, "IIR denominator order", 1, MAX_ORDER)
    if not (isinstance(rho, (int, float)) and 0 < rho < 1):
        raise FitError(f"pole radius rho must be in (0, 1), not {rho!r}")
    if noise_gain_max is not None:
        raise FitError("the noise-gain bound sum(b^2) is for FIR fits only")
    return nb, na


def fit(plant=None, fs: float = 2000.0, *, taps: int | None = None, iir=None,
        objective: str = "ls", band=None, grid: int = DEFAULT_GRID, delay: float = 0.0,
        zoh: bool = False, frf=None, plants=None, rho: float = DEFAULT_RHO,
        noise_gain_max: float | None = None, dc="auto", weights=None, name: str | None = None,
        max_iter: int = 1000, tol: float = 1e-10) -> DiscreteFeedforward:
    """Fit an FIR (``taps``) or IIR (``iir=(nb, na)``) feedforward controller.

    Parameters
    ----------
    plant, plants, frf, band, grid, delay, zoh, dc, weights
        The target; see :func:`build_target`.
    fs : float
        Sampling rate in Hz.
    taps : int, optional
        Number of FIR taps b_0..b_{taps-1} (Eq. 36).
    iir : (int, int), optional
        Numerator and denominator orders (nb, na) of an IIR (Eq. 37): nb + 1 + na coefficients.
    objective : {"ls", "minimax"}
        Weighted least squares or minimax of the relative error.
    rho : float
        IIR pole radius bound, 0 < rho < 1.
    noise_gain_max : float, optional
        Bound on the FIR noise gain sum(b^2).
    name : str, optional
        Design name (a C identifier); default like ``ff_fig5_fir5``.
    max_iter, tol : int, float
        Ipopt's iteration limit and tolerance.

    Returns
    -------
    DiscreteFeedforward
        Method "fit-fir" or "fit-iir"; ``info`` holds the fit record.

    Raises
    ------
    FitError
        Bad orders or band, too few frequencies, infeasible constraints, a solver that did not
        converge, or poles outside rho after the solve.
    """
    import numpy as np

    started = time.perf_counter()
    nb, na = _check_shape(taps, iir, rho, noise_gain_max)
    if objective not in OBJECTIVES:
        raise FitError(f"objective must be one of {', '.join(OBJECTIVES)}, not {objective!r}")
    if name is not None:
        from ffgen.derive.naming import check_name
        try:
            check_name(name)
        except FFGenError as exc:
            raise FitError(str(exc)) from None
    target = build_target(plant, fs, plants=plants, frf=frf, band=band, grid=grid, delay=delay,
                          zoh=zoh, dc=dc, weights=weights)
    if len(target.f_hz) < nb + 1 + na:
        raise FitError(f"{len(target.f_hz)} frequencies in the band are fewer than the "
                       f"{nb + 1 + na} unknowns; use a finer grid or fewer coefficients")
    if na == 0:
        b, record = _fit_fir(target, fs, nb + 1, objective, noise_gain_max, max_iter, tol)
        a = [1.0]
    else:
        b, a, record = _fit_iir(target, fs, nb, na, rho, objective, max_iter, tol)
    b = _fix_dc(b, a, target.dc)
    if not (np.all(np.isfinite(b)) and np.all(np.isfinite(a))):
        raise FitError("the fit produced non-finite coefficients")
    if noise_gain_max is not None and math.fsum(v * v for v in b) > noise_gain_max:
        raise FitError(f"the fit misses the noise-gain bound {noise_gain_max:g}")
    pole_radius = float(np.max(np.abs(np.roots(a)))) if na else 0.0
    if na and not pole_radius < rho:
        raise FitError(f"IIR fit has a pole at radius {pole_radius:.6g}, not inside rho = {rho:g}")
    elapsed = time.perf_counter() - started
    info = _record(target, fs, b, a, objective, record, elapsed, rho if na else None,
                   pole_radius if na else None, noise_gain_max)
    first = target.plants[0] if target.plants else None
    shape = f"fir{nb + 1}" if na == 0 else f"iir{nb}x{na}"
    return DiscreteFeedforward(
        b=tuple(float(v) for v in b), a=tuple(float(v) for v in a), fs=float(fs),
        method="fit-fir" if na == 0 else "fit-iir", plant=first,
        name=name or _default_name(target, shape),
        target_num=first.den if first is not None else None,
        target_den=first.num if first is not None else None,
        info=tuple(info.items()))


def _record(target, fs, b, a, objective, record, elapsed, rho, pole_radius, noise_max):
    """The fit record stored in DiscreteFeedforward.info."""
    import numpy as np
    err = relative_errors(b, a, fs, target.f_hz, target.response)
    per_plant = np.max(err, axis=1)
    if target.kind == "model":     # independent check between the grid points
        f_dense = np.linspace(target.f_hz[0], target.f_hz[-1], max(1001, 5 * len(target.f_hz)))
        dense = relative_errors(b, a, fs, f_dense, target.dense_response(f_dense))
        per_plant = np.maximum(per_plant, np.max(dense, axis=1))
    info = {
        "fit": "fir" if len(a) == 1 else "iir",
        "objective": objective,
        "target": target.description,
        "plants": list(target.labels),
        "band_hz": [float(target.f_hz[0]), float(target.f_hz[-1])],
        "grid_points": int(len(target.f_hz)),
        "grid": "linear" if target.kind == "model" else "measured frequencies",
        "delay_s": target.delay_s,
        "dc_gain": target.dc,
        "max_rel_error": float(np.max(per_plant)),
        "max_rel_error_grid": float(np.max(err)),
        "rms_rel_error": float(np.sqrt(np.mean(err ** 2))),
        "max_rel_error_per_plant": [float(v) for v in per_plant],
        "noise_gain": float(math.fsum(v * v for v in b)) if len(a) == 1 else None,
        "noise_gain_max": noise_max,
        "solver": "casadi.Opti + ipopt",
        "solver_status": record["solver_status"],
        "iterations": record["iterations"],
        "solve_time_s": elapsed,
    }
    if rho is not None:
        info.update(rho=rho, pole_radius=pole_radius, start=record.get("start"))
    return info


def fit_fir(plant=None, fs: float = 2000.0, taps: int = 5, **options) -> DiscreteFeedforward:
    """FIR fit (Eq. 36); see :func:`fit`."""
    return fit(plant, fs, taps=taps, **options)


def fit_iir(plant=None, fs: float = 2000.0, nb: int = 2, na: int = 2,
            **options) -> DiscreteFeedforward:
    """IIR fit (Eq. 37) with numerator order nb and denominator order na; see :func:`fit`."""
    return fit(plant, fs, iir=(nb, na), **options)
