"""Discrete feedforward controllers fitted in the frequency domain (Eqs. 36-37): :func:`fit`.

Instead of discretizing the improper inverse D(s)/N(s) with difference stencils, the
coefficients of an FIR (Eq. 36) or IIR (Eq. 37) controller

    G_d(z) = (b_0 + b_1 z^-1 + ... + b_nb z^-nb) / (1 + a_1 z^-1 + ... + a_na z^-na)

are chosen so that the relative error

    e_k = G_d(e^{j w_k dt}) / G_t(j w_k) - 1 = G_d(e^{j w_k dt}) H(j w_k) - 1

is small over a band, where G_t is the target controller and H = 1/G_t the plant-side response
(:mod:`ffgen.fit.target`). Objectives:

* ``"ls"``: weighted least squares, min sum_k (W_k |e_k|)^2 (stacked over all plants);
* ``"minimax"``: epigraph form, min s subject to (W_k |e_k|)^2 <= s for every k and plant.

Constraints: the DC gain sum(b)/sum(a) equals the target's DC gain exactly (the constraint is
eliminated, so it holds to rounding); IIR poles lie inside the radius rho < 1 by construction
(:mod:`ffgen.fit.iir`); an optional bound on the FIR noise gain sqrt(sum b^2), the factor from
white input noise (RMS) to command noise (RMS), as the precision report defines it
(:mod:`ffgen.fit.fir`).

Before any solve, the work the fit may need is estimated and a fit that could not finish in
reasonable time and memory is refused (:mod:`ffgen.fit.budget`). Every Ipopt run (each start
of each stage) is limited to ``max_iter`` iterations and recorded in ``info["runs"]``; the
solves run single-threaded (:func:`ffgen.fit.solver.single_threaded`), and with ``progress``
a bar shows on stderr for fits that take more than 2 s. A fit that misses its target by 100 %
or more somewhere in the band is returned with an :class:`~ffgen.errors.FFGenWarning`.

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

import re
import time
import warnings

import numpy as np

from ffgen.checks import integer_in, positive_number
from ffgen.defaults import defaults
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.naming import check_name
from ffgen.errors import FFGenError, FFGenWarning, FitError
from ffgen.fit.budget import Progress, check_work, planned_runs
from ffgen.fit.fir import MAX_TAPS, solve_fir
from ffgen.fit.iir import DEFAULT_RHO, MAX_ORDER, solve_iir
from ffgen.fit.solver import single_threaded
from ffgen.fit.target import DEFAULT_GRID, FitTarget, build_target, fix_dc, relative_errors
from ffgen.lti import noise_gain

__all__ = ["fit", "fit_fir", "fit_iir", "OBJECTIVES"]

OBJECTIVES = ("ls", "minimax")
MAX_ITER = 100000
"""Largest iteration limit a fit accepts (per Ipopt run)."""
MAX_DELAY_PERIODS = 5.0
"""Largest delay to compensate, in periods of the band's top frequency."""
MIN_RHO = 1e-3
"""Smallest IIR pole radius bound (the parametrization divides by rho^k; below this the
poles are at the origin in all but name: fit an FIR)."""


def _default_name(target: FitTarget, shape: str) -> str:
    base = target.labels[0] if target.labels else "fit"
    base = re.sub(r"[^A-Za-z0-9_]", "_", base.replace(".", "p"))
    robust = "_robust" if len(target.labels) > 1 else ""
    return f"ff_{base}{robust}_{shape}"


def _check_shape(taps, iir, rho, noise_gain_max) -> tuple[int, int, float | None]:
    """(nb, na, noise bound) of the request; FitError for bad orders, rho or noise bound."""
    if (taps is None) == (iir is None):
        raise FitError("give exactly one of taps (FIR) or iir=(nb, na) (IIR)")
    if noise_gain_max is not None:
        noise_gain_max = positive_number(noise_gain_max, "noise_gain_max", FitError)
    if taps is not None:
        return integer_in(taps, "taps", 1, MAX_TAPS, FitError) - 1, 0, noise_gain_max
    try:
        nb, na = iir
    except (TypeError, ValueError):
        raise FitError(f"iir must be a pair (nb, na), not {iir!r}") from None
    nb = integer_in(nb, "IIR numerator order", 0, MAX_ORDER, FitError)
    na = integer_in(na, "IIR denominator order", 1, MAX_ORDER, FitError)
    if not (isinstance(rho, (int, float)) and MIN_RHO <= rho < 1):
        raise FitError(f"pole radius rho must be in [{MIN_RHO:g}, 1), not {rho!r}")
    if noise_gain_max is not None:
        raise FitError("the noise-gain bound sum(b^2) is for FIR fits only")
    return nb, na, None


def fit(
    plant=None,
    fs: float | None = None,
    *,
    taps: int | None = None,
    iir=None,
    objective: str = "ls",
    band=None,
    grid: int = DEFAULT_GRID,
    delay: float = 0.0,
    zoh: bool = False,
    frf=None,
    plants=None,
    rho: float = DEFAULT_RHO,
    noise_gain_max: float | None = None,
    dc="auto",
    weights=None,
    name: str | None = None,
    max_iter: int = 1000,
    tol: float = 1e-10,
    progress: bool = False,
) -> DiscreteFeedforward:
    """Fit an FIR (``taps``) or IIR (``iir=(nb, na)``) feedforward controller.

    Parameters
    ----------
    plant, plants, frf, band, grid, delay, zoh, dc, weights
        The target; see :func:`ffgen.fit.target.build_target`.
    fs : float, optional
        Sampling rate in Hz (default ``defaults["ffgen.fs"]``, 2000).
    taps : int, optional
        Number of FIR taps b_0..b_{taps-1} (Eq. 36).
    iir : (int, int), optional
        Numerator and denominator orders (nb, na) of an IIR (Eq. 37): nb + 1 + na coefficients.
    objective : {"ls", "minimax"}
        Weighted least squares or minimax of the relative error.
    rho : float
        IIR pole radius bound, 0.001 <= rho < 1.
    noise_gain_max : float, optional
        Bound on the FIR noise gain sqrt(sum b^2) (the RMS of the command for white input
        noise of RMS 1).
    name : str, optional
        Design name (a C identifier); default like ``ff_fig5_fir5``.
    max_iter, tol : int, float
        Ipopt's iteration limit (of every run: each start of each stage) and tolerance.
    progress : bool
        Show a progress bar on stderr (:func:`ffgen.progress.progress`) while the fit runs
        (drawn after 2 s).

    Returns
    -------
    DiscreteFeedforward
        Method "fit-fir" or "fit-iir"; ``info`` holds the fit record.

    Raises
    ------
    FitError
        Bad orders or band, too few frequencies, a delay of many periods of the band, work
        beyond the limits of :mod:`ffgen.fit.budget`, infeasible constraints, a solver that did
        not converge (naming the stage and start), or poles outside rho after the solve.
    """
    started = time.perf_counter()
    nb, na, noise_gain_max = _check_shape(taps, iir, rho, noise_gain_max)
    if objective not in OBJECTIVES:
        raise FitError(f"objective must be one of {', '.join(OBJECTIVES)}, not {objective!r}")
    if name is not None:
        try:
            check_name(name)
        except FFGenError as exc:
            raise FitError(str(exc)) from None
    fs = defaults["ffgen.fs"] if fs is None else fs
    fs = positive_number(fs, "fs", FitError)
    target = build_target(
        plant,
        fs,
        plants=plants,
        frf=frf,
        band=band,
        grid=grid,
        delay=delay,
        zoh=zoh,
        dc=dc,
        weights=weights,
    )
    if len(target.f_hz) < nb + 1 + na:
        raise FitError(
            f"{len(target.f_hz)} frequencies in the band are fewer than the "
            f"{nb + 1 + na} unknowns; use a finer grid or fewer coefficients"
        )
    _check_delay(target)
    max_iter = integer_in(max_iter, "max_iter", 1, MAX_ITER, FitError)
    tol = positive_number(tol, "tol", FitError)
    check_work(
        int(target.response.size),
        nb,
        na,
        objective,
        target.dc is not None,
        max_iter,
        plants=len(target.labels),
    )
    runs = []
    shape = f"fir{nb + 1}" if na == 0 else f"iir{nb}x{na}"
    bar = Progress(f"fit {shape}", len(planned_runs(na, objective)), enabled=progress)
    try:
        with single_threaded():
            if na == 0:
                b, record = solve_fir(
                    target, fs, nb + 1, objective, noise_gain_max, max_iter, tol, runs, bar
                )
                a = [1.0]
            else:
                b, a, record = solve_iir(
                    target, fs, nb, na, rho, objective, max_iter, tol, runs, bar
                )
    finally:
        bar.close()
    b = fix_dc(b, a, target.dc)
    if not (np.all(np.isfinite(b)) and np.all(np.isfinite(a))):
        raise FitError("the fit produced non-finite coefficients")
    if noise_gain_max is not None and noise_gain(b) > noise_gain_max:
        raise FitError(f"the fit misses the noise-gain bound {noise_gain_max:g}")
    pole_radius = float(np.max(np.abs(np.roots(a)))) if na else 0.0
    if na and not pole_radius < rho:
        raise FitError(f"IIR fit has a pole at radius {pole_radius:.6g}, not inside rho = {rho:g}")
    elapsed = time.perf_counter() - started
    info = _record(
        target,
        fs,
        b,
        a,
        objective,
        record,
        elapsed,
        rho if na else None,
        pole_radius if na else None,
        noise_gain_max,
        runs,
    )
    _warn_if_useless(info)
    first = target.plants[0] if target.plants else None
    return DiscreteFeedforward(
        b=tuple(float(v) for v in b),
        a=tuple(float(v) for v in a),
        fs=float(fs),
        method="fit-fir" if na == 0 else "fit-iir",
        plant=first,
        name=name or _default_name(target, shape),
        target_num=first.den if first is not None else None,
        target_den=first.num if first is not None else None,
        info=tuple(info.items()),
    )


def _check_delay(target: FitTarget) -> None:
    """FitError for a delay of many periods of the band's top frequency: no causal controller
    predicts that far (the fit would return a useless controller)."""
    periods = target.delay_s * float(target.f_hz[-1])
    if periods > MAX_DELAY_PERIODS:
        raise FitError(
            f"a delay of {target.delay_s:g} s is {periods:.3g} periods of the band's "
            f"top frequency {float(target.f_hz[-1]):g} Hz; a causal controller cannot "
            f"predict that far (at most {MAX_DELAY_PERIODS:g} periods, "
            f"{MAX_DELAY_PERIODS / float(target.f_hz[-1]):.3g} s here); give the "
            "delay in seconds (a few ms for a servo-hydraulic actuator)"
        )


def _warn_if_useless(info: dict) -> None:
    """An FFGenWarning when the controller misses the target by 100 % or more in the band."""
    worst = info["max_rel_error"]
    if not worst < 1.0:
        hint = (
            f"; the delay of {info['delay_s']:g} s is more than it can predict"
            if info["delay_s"] * info["band_hz"][1] > 0.5
            else "; try other orders, objective, band or rho"
        )
        warnings.warn(
            f"the fitted controller misses its target by up to {100 * worst:.4g}% "
            f"in the band {info['band_hz'][0]:g}..{info['band_hz'][1]:g} Hz: it does "
            f"not track" + hint,
            FFGenWarning,
            stacklevel=3,
        )


def _record(target, fs, b, a, objective, record, elapsed, rho, pole_radius, noise_max, runs):
    """The fit record stored in DiscreteFeedforward.info."""
    err = relative_errors(b, a, fs, target.f_hz, target.response)
    per_plant = np.max(err, axis=1)
    if target.kind == "model":  # independent check between the grid points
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
        "rms_rel_error": float(np.sqrt(np.mean(err**2))),
        "max_rel_error_per_plant": [float(v) for v in per_plant],
        "noise_gain": noise_gain(b) if len(a) == 1 else None,
        "noise_gain_max": noise_max,
        "solver": "casadi.Opti + ipopt",
        "solver_status": record["solver_status"],
        "iterations": sum(r.iterations for r in runs),
        "runs": [r.as_dict() for r in runs],
        "solve_time_s": elapsed,
    }
    if rho is not None:
        info.update(rho=rho, pole_radius=pole_radius, start=record.get("start"))
    return info


def fit_fir(plant=None, fs: float | None = None, taps: int = 5, **options) -> DiscreteFeedforward:
    """FIR fit (Eq. 36); see :func:`fit`.

    Parameters
    ----------
    plant : Plant-like, optional
        The plant whose inverse is fitted (see :func:`fit`).
    fs : float, optional
        Sampling rate in Hz (default ``defaults["ffgen.fs"]``).
    taps : int
        Number of FIR taps.
    **options
        Any other keyword of :func:`fit` (an unknown one is a TypeError).
    """
    return fit(plant, fs, taps=taps, **options)


def fit_iir(
    plant=None, fs: float | None = None, nb: int = 2, na: int = 2, **options
) -> DiscreteFeedforward:
    """IIR fit (Eq. 37) with numerator order nb and denominator order na; see :func:`fit`.

    Parameters
    ----------
    plant : Plant-like, optional
        The plant whose inverse is fitted (see :func:`fit`).
    fs : float
        Sampling rate in Hz.
    nb, na : int
        Numerator and denominator orders.
    **options
        Any other keyword of :func:`fit` (an unknown one is a TypeError).
    """
    return fit(plant, fs, iir=(nb, na), **options)
