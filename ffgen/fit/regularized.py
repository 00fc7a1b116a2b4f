"""Noise-aware least-squares fits: accuracy in band against the noise the taps amplify.

A feedforward with many taps reproduces the inverse 1/G in a narrow band in many ways; the
taps of most of them are huge, and they multiply the noise of the input (an 18-bit converter
on the desired displacement gives 1.1 um RMS that BDM3 on the RTHS benchmark plant turns into
volts). The fits here pick, among the accurate ones, those whose command noise is small:

    minimize   mean_p,k w_k^2 |T_p(f_k) - 1|^2            T = H_p sum_i G_i (j w)^d_i
             + lambda * (command noise variance)         sum_i int |G_i|^2 S_i
    subject to DC gain exact, |T_p| <= out_gain_max out of band (optional),
               command noise RMS <= noise_max (optional; lambda is then found by bisection)

with H_p = G_p(j w) e^{-j w (delay + dt/2)} the plant with the loop's known delays (the
zero-order hold's half sample with ``zoh=True``) and S_i the noise spectrum of input i (white
with ``noise_rms``, or a density). The relative error is linear in the taps, so the problem
is a linear least squares, solved with :func:`numpy.linalg.lstsq` (QR/SVD) on columns scaled to
unit norm; the DC constraint is eliminated. Without a penalty the truncated SVD gives, among
the fits the band determines, the one of least noise (for white noise that is the smallest
sum of squared taps), so the fit is well posed for any number of taps.

Shapes: an FIR on x (``derivatives=(0,)``, a :class:`DiscreteFeedforward`), a fixed-pole IIR
(``poles=(order, cutoff_hz)``: a Butterworth denominator by pole matching, the numerator
fitted), and FIRs on x and the derivatives an integrator provides (``derivatives=(0, 1, 2)``,
a :class:`~ffgen.derive.sources.SourcedFeedforward`).

Examples
--------
>>> from ffgen.derive.plant import Plant
>>> ff = fit_regularized(Plant.builtin("fig5"), 2000.0, taps=5, band=(0.0, 50.0), zoh=False)
>>> ff.method, ff.n_taps, ff.info_dict()["max_rel_error"] < 0.01
('fit-fir', 5, True)
"""

from __future__ import annotations

import functools
import math
import numbers

import numpy as np
from threadpoolctl import threadpool_limits

from ffgen.checks import integer_in, positive_number
from ffgen.defaults import defaults
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.naming import check_name
from ffgen.derive.sources import SourcedFeedforward
from ffgen.errors import FFGenError, FitError
from ffgen.fit.target import build_target
from ffgen.lti import discrete_response, matched_butterworth, noise_gain

__all__ = ["fit_regularized", "MAX_TAPS", "NOISE_BINS"]

MAX_TAPS = 256
NOISE_BINS = 2048  # resolution of a noise density (normalized frequency 0..1/2)
RCOND = 1e-13  # singular values below this (relative) are the band's null space
OUT_ITERATIONS = 40
MAX_OUT_WEIGHT = 1e6  # an out-of-band point may weigh this many band points, no more
MAX_BAND_ERROR = 0.5  # a bound that leaves more relative error in the band is refused


def _fixed_denominator(order: int, cutoff_hz: float, fs: float) -> tuple:
    """The fixed denominator of an IIR fit, ``poles=(order, cutoff_hz)``: the matched
    Butterworth low-pass (:func:`ffgen.lti.matched_butterworth`), its arguments checked here.

    Parameters
    ----------
    order : int
        Number of poles, 1..12.
    cutoff_hz : float
        The low-pass cut-off in Hz, below fs/2.
    fs : float
        Sampling rate in Hz.
    """
    order = integer_in(order, "pole order", 1, 12, FitError)
    positive_number(cutoff_hz, "pole cut-off", FitError)
    if cutoff_hz >= fs / 2:
        raise FitError("the pole cut-off must be below the Nyquist frequency")
    return matched_butterworth(order, cutoff_hz, fs)


def _per_input(value, n: int, what: str, check):
    items = list(value) if isinstance(value, (list, tuple)) else [value] * n
    if len(items) != n:
        raise FitError(f"{what}: one value per input ({n}), got {len(items)}")
    return [check(v) for v in items]


def _noise_covariances(noise_rms, noise_density, taps, a, n_in):
    """Per input the covariance of its noise on the taps: R[l, m] = E[n_{k-l} n_{k-m}] filtered
    by 1/A (so that theta^T R theta is the command-noise variance)."""
    out = []
    if noise_density is not None:
        dens = _per_input(noise_density, n_in, "noise_density", lambda d: np.asarray(d, float))
        for d in dens:
            if d.ndim != 1 or d.size < 8 or not np.all(np.isfinite(d)) or np.any(d < 0):
                raise FitError(
                    "noise_density: one-sided densities on a uniform grid of "
                    "normalized frequency 0..1/2, finite and >= 0"
                )
    else:
        rms = _per_input(
            1.0 if noise_rms is None else noise_rms,
            n_in,
            "noise_rms",
            lambda v: _nonneg(v, "noise_rms"),
        )
        dens = [np.full(NOISE_BINS, 2.0 * r * r) for r in rms]
    for d, n in zip(dens, taps):
        nu = (np.arange(d.size) + 0.5) / (2 * d.size)
        shaped = d / np.abs(np.polyval(np.asarray(a)[::-1], np.exp(-2j * np.pi * nu))) ** 2
        lags = np.arange(n)
        r = (np.cos(2 * np.pi * np.outer(lags, nu)) @ shaped) / (2 * d.size)
        out.append(r[np.abs(lags[:, None] - lags[None, :])])
    return out


def _nonneg(v, what):
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) or v < 0:
        raise FitError(f"{what} must be a finite number >= 0, got {v!r}")
    return float(v)


class _Problem:
    """The stacked linear least squares of one fit (see the module docstring)."""

    def __init__(self, target, fs, derivatives, taps, a):
        self.fs, self.derivatives, self.taps, self.a = fs, derivatives, taps, np.asarray(a)
        self.target = target
        self.cols = self.columns(target.f_hz, target.response)  # (P, K, n) complex
        self.w = target.weights / math.sqrt(float(np.mean(target.weights**2)))
        n = sum(taps)
        self.dc_mask = np.zeros(n)
        self.dc_mask[: taps[0]] = 1.0 if derivatives[0] == 0 else 0.0
        self.extra_rows, self.extra_rhs = [], []

    def columns(self, f_hz, response):
        """Basis responses: plant x (j w)^d x z^-l / A for every input and tap."""
        f = np.asarray(f_hz, float)
        zinv = np.exp(-2j * np.pi * f / self.fs)
        inv_a = discrete_response((1.0,), self.a, f, self.fs)
        blocks = [
            ((2j * np.pi * f) ** d * inv_a)[:, None] * zinv[:, None] ** np.arange(n)
            for d, n in zip(self.derivatives, self.taps)
        ]
        basis = np.hstack(blocks)
        return np.atleast_2d(response)[:, :, None] * basis[None, :, :]

    def rows(self, plant_weights):
        k = self.cols.shape[1]
        # objective: sum_p (weight_p / sum weight) mean_k w_k^2 |T_pk - 1|^2
        scale = np.sqrt(plant_weights / (k * np.sum(plant_weights)))[:, None]
        m = (scale * self.w)[:, :, None] * self.cols
        m = m.reshape(-1, m.shape[-1])
        rhs = ((scale * self.w) * np.ones(self.cols.shape[:2])).reshape(-1)
        a = np.vstack([m.real, m.imag] + self.extra_rows)
        b = np.concatenate([rhs.real, rhs.imag] + self.extra_rhs)
        return a, b

    def solve(self, lam, covs, dc, plant_weights):
        a_mat, rhs = self.rows(plant_weights)
        n = a_mat.shape[1]
        if dc is not None and self.dc_mask.any():
            c = self.dc_mask * 1.0
            theta0 = c * (dc * float(np.sum(self.a)) / float(c @ c))
            q, _ = np.linalg.qr(np.column_stack([c, np.eye(n)]))
            z = q[:, 1:n]
        else:
            theta0, z = np.zeros(n), np.eye(n)
        rows, rhs_all = [a_mat @ z], [rhs - a_mat @ theta0]
        if lam > 0:
            chol = _block_sqrt(covs)
            rows.append(math.sqrt(lam) * chol @ z)
            rhs_all.append(-math.sqrt(lam) * chol @ theta0)
        big = np.vstack(rows)
        norms = np.linalg.norm(big, axis=0)
        norms[norms == 0] = 1.0
        y, *_ = np.linalg.lstsq(big / norms, np.concatenate(rhs_all), rcond=RCOND)
        return theta0 + z @ (y / norms)


def _block_sqrt(covs):
    """A matrix L with L^T L = blockdiag(covs) (eigen square roots: R may be singular)."""
    blocks = []
    for r in covs:
        vals, vecs = np.linalg.eigh(r)
        blocks.append((vecs * np.sqrt(np.clip(vals, 0, None))).T)
    n = sum(b.shape[1] for b in blocks)
    out = np.zeros((n, n))
    i = 0
    for b in blocks:
        out[i : i + b.shape[0], i : i + b.shape[1]] = b
        i += b.shape[1]
    return out


def _noise_var(theta, covs, taps):
    out, i = 0.0, 0
    for r, n in zip(covs, taps):
        t = theta[i : i + n]
        out += float(t @ r @ t)
        i += n
    return out


def _one_blas_thread(func):
    """Run ``func`` with one BLAS thread: the problems are small, threads only cost."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with threadpool_limits(limits=1, user_api="blas"):
            return func(*args, **kwargs)

    return wrapper


@_one_blas_thread
def fit_regularized(
    plant=None,
    fs: float | None = None,
    *,
    taps=8,
    derivatives=(0,),
    poles=None,
    band=None,
    weights=None,
    delay: float = 0.0,
    zoh: bool = True,
    plants=None,
    robust: str = "mean",
    out_gain_max: float | None = None,
    noise_rms=None,
    noise_density=None,
    noise_max: float | None = None,
    noise_weight: float | None = None,
    dc="auto",
    grid: int = 400,
    name: str | None = None,
):
    """Fit a feedforward that trades in-band accuracy against command noise.

    Parameters
    ----------
    plant, plants : Plant-like
        The plant, and further plants for a robust fit.
    robust : {"mean", "minimax"}
        With several plants: least squares over all, or reweighted toward the worst plant.
    fs : float, optional
        Sampling rate in Hz (default ``defaults["ffgen.fs"]``, 2000).
    taps : int or sequence of int
        Taps per input (FIR numerator length; with ``poles``, numerator length).
    derivatives : sequence of int
        The inputs: 0 for x, 1 for x', 2 for x''. ``(0,)`` returns a DiscreteFeedforward,
        several a SourcedFeedforward (method "sources-fit").
    poles : (int, float), optional
        Fixed denominator: a Butterworth of that order and cut-off (Hz), pole-matched.
    band : (float, float)
        Band of the fit in Hz (default as :func:`ffgen.fit.fit`).
    weights : array or callable, optional
        Amplitude weight W(f) of the relative error in the band.
    delay : float
        Known delay (s) to compensate besides the hold's (e.g. a transport delay).
    zoh : bool
        Compensate the half sample of the zero-order hold (default True).
    out_gain_max : float, optional
        Bound on |T| from the band's upper edge to the Nyquist frequency (|T| = |G_FF G|).
    noise_rms, noise_density
        The input noise: white RMS per sample (per input or one for all; default 1, so the
        noise is the gain sqrt(sum b^2)), or one-sided densities on a uniform normalized grid
        (as :class:`ffgen.analysis.input_noise.NoiseSpectrum` holds them).
    noise_max : float, optional
        Bound on the command-noise RMS (found by bisection of the penalty).
    noise_weight : float, optional
        Fixed penalty lambda on the command-noise variance (relative error^2 per unit^2).
    dc : "auto", bool or float
        Exact DC gain (see :func:`ffgen.fit.target.build_target`).
    grid : int
        Band grid points.
    name : str, optional
        Design name (C identifier).

    Returns
    -------
    DiscreteFeedforward or SourcedFeedforward
        With the fit record in ``info`` (errors, noise, out-of-band gain, lambda).

    Raises
    ------
    FitError
        Bad orders, band or noise description; a noise bound below what the DC gain needs;
        an out-of-band bound the taps cannot meet.
    """
    fs = defaults["ffgen.fs"] if fs is None else fs
    fs = positive_number(fs, "fs", FitError)
    derivatives = tuple(integer_in(d, "input derivative", 0, 3, FitError) for d in derivatives)
    if not derivatives or list(derivatives) != sorted(set(derivatives)) or derivatives[0]:
        raise FitError(
            f"derivatives must be distinct, increasing and start with x (0), got {derivatives}"
        )
    taps = tuple(
        _per_input(
            taps, len(derivatives), "taps", lambda v: integer_in(v, "taps", 1, MAX_TAPS, FitError)
        )
    )
    if robust not in ("mean", "minimax"):
        raise FitError(f"robust must be 'mean' or 'minimax', got {robust!r}")
    if name is not None:
        try:
            check_name(name)
        except FFGenError as exc:
            raise FitError(str(exc)) from None
    a = (1.0,) if poles is None else _fixed_denominator(*poles, fs)
    target = build_target(
        plant, fs, plants=plants, band=band, grid=grid, delay=delay, zoh=zoh, dc=dc, weights=weights
    )
    if target.kind != "model":
        raise FitError("noise-aware fits need plant models")
    covs = _noise_covariances(noise_rms, noise_density, taps, a, len(derivatives))
    prob = _Problem(target, fs, derivatives, taps, a)
    hi = float(target.f_hz[-1])
    f_out = np.linspace(hi, fs / 2, max(512, 8 * sum(taps)))[1:]
    out_cols = prob.columns(f_out, target.dense_response(f_out)) if hi < fs / 2 else None
    plant_w = np.ones(len(target.labels))
    for _ in range(12 if robust == "minimax" and len(plant_w) > 1 else 1):
        theta, lam = _solve_noise(
            prob,
            covs,
            target.dc,
            plant_w,
            noise_max,
            _nonneg(noise_weight, "noise_weight") if noise_weight else 0.0,
        )
        if out_gain_max is not None and out_cols is not None:
            theta, _ = _bound_out(
                prob,
                theta,
                lam,
                covs,
                target.dc,
                plant_w,
                out_cols,
                positive_number(out_gain_max, "out_gain_max", FitError),
            )
        err = np.abs(np.einsum("pkn,n->pk", prob.cols, theta) - 1)
        per_plant = np.sqrt(np.mean((prob.w * err) ** 2, axis=1))
        plant_w = plant_w * (per_plant / per_plant.max()) ** 2
    return _result(
        prob,
        theta,
        lam,
        covs,
        target,
        fs,
        derivatives,
        taps,
        a,
        out_cols,
        f_out,
        noise_max,
        out_gain_max,
        poles,
        name,
    )


def _solve_noise(prob, covs, dc, plant_w, noise_max, lam0):
    """Taps for the penalty lam0, or the smallest penalty that meets ``noise_max``."""
    theta = prob.solve(lam0, covs, dc, plant_w)
    if noise_max is None:
        return theta, lam0
    bound = positive_number(noise_max, "noise_max", FitError) ** 2
    if _noise_var(theta, covs, prob.taps) <= bound:
        return theta, lam0
    # start where the penalty is a small fraction of an O(1) relative error
    lam = max(lam0, 1e-12 / max(_noise_var(theta, covs, prob.taps), 1e-300))
    lo, hi = math.log(lam), None
    for _ in range(80):  # bracket: grow until the bound holds
        lam *= 10.0
        theta = prob.solve(lam, covs, dc, plant_w)
        if _noise_var(theta, covs, prob.taps) <= bound:
            hi = math.log(lam)
            break
        lo = math.log(lam)
    if hi is None:
        raise FitError(
            f"infeasible: the command noise cannot go below {math.sqrt(bound):g} "
            "with this DC gain and these taps"
        )
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        trial = prob.solve(math.exp(mid), covs, dc, plant_w)
        if _noise_var(trial, covs, prob.taps) <= bound:
            hi, theta = mid, trial
        else:
            lo = mid
    return theta, math.exp(hi)


def _bound_out(prob, theta, lam, covs, dc, plant_w, out_cols, gamma):
    """Reweighted penalties |T_k|^2 where |T| > gamma out of band, grown until it holds."""
    n_band = prob.cols.shape[1]
    v = np.zeros(out_cols.shape[:2])
    for _ in range(OUT_ITERATIONS):
        t = np.abs(np.einsum("pkn,n->pk", out_cols, theta))
        over = t > gamma * (1 + 1e-3)
        if not over.any() or v.max() > MAX_OUT_WEIGHT / n_band:
            break
        # a first penalty of a tenth of a band point, then grown by the excess (squared)
        v = np.where(over, np.maximum(v * (t / gamma) ** 2, 0.1 / n_band), v)
        rows = (np.sqrt(v)[:, :, None] * out_cols).reshape(-1, out_cols.shape[-1])
        keep = v.reshape(-1) > 0
        prob.extra_rows = [rows[keep].real, rows[keep].imag]
        prob.extra_rhs = [np.zeros(int(keep.sum()))] * 2
        theta = prob.solve(lam, covs, dc, plant_w)
    prob.extra_rows, prob.extra_rhs = [], []
    peak = float(np.max(np.abs(np.einsum("pkn,n->pk", out_cols, theta))))
    band_error = float(np.max(np.abs(np.einsum("pkn,n->pk", prob.cols, theta) - 1)))
    if peak > gamma * 1.01 or band_error > MAX_BAND_ERROR:
        raise FitError(
            f"the out-of-band bound {gamma:g} on |G_FF G| is not met without losing "
            f"the band (peak {peak:.3g}, in-band error {band_error:.3g}): use more "
            "taps, a narrower band or a looser bound"
        )
    return theta, v


def _result(
    prob,
    theta,
    lam,
    covs,
    target,
    fs,
    derivatives,
    taps,
    a,
    out_cols,
    f_out,
    noise_max,
    out_gain_max,
    poles,
    name,
):
    f_dense = np.linspace(target.f_hz[0], target.f_hz[-1], max(1001, 5 * len(target.f_hz)))
    err = np.abs(
        np.einsum("pkn,n->pk", prob.columns(f_dense, target.dense_response(f_dense)), theta) - 1
    )
    if not np.all(np.isfinite(theta)):
        raise FitError("the fit produced non-finite coefficients")
    parts, i = [], 0
    for n in taps:
        parts.append(theta[i : i + n])
        i += n
    if target.dc is not None and derivatives[0] == 0:  # DC to rounding, summed exactly
        b0 = [float(v) for v in parts[0]]
        b0[-1] = float(target.dc * math.fsum(a) - math.fsum(b0[:-1]))
        parts[0] = np.array(b0)
    out_peak = None
    if out_cols is not None:
        out_peak = float(np.max(np.abs(np.einsum("pkn,n->pk", out_cols, np.concatenate(parts)))))
    info = {
        "fit": "regularized least squares",
        "shape": "fir" if poles is None else "iir",
        "inputs": ["x" + "'" * d for d in derivatives],
        "taps": list(taps),
        "poles": None if poles is None else list(poles),
        "target": target.description,
        "plants": list(target.labels),
        "band_hz": [float(target.f_hz[0]), float(target.f_hz[-1])],
        "delay_s": target.delay_s,
        "dc_gain": target.dc,
        "max_rel_error": float(np.max(err)),
        "rms_rel_error": float(np.sqrt(np.mean(err**2))),
        "max_rel_error_per_plant": [float(v) for v in np.max(err, axis=1)],
        "noise_rms": math.sqrt(_noise_var(np.concatenate(parts), covs, taps)),
        "noise_gain": [noise_gain(p) for p in parts],
        "noise_max": noise_max,
        "noise_weight": lam,
        "out_gain_max": out_gain_max,
        "out_gain_peak": out_peak,
        "out_band_hz": [float(f_out[0]), float(f_out[-1])] if out_cols is not None else None,
        "solver": "numpy.linalg.lstsq (scaled columns, DC eliminated)",
    }
    label = target.labels[0] if target.labels else "fit"
    base = (
        name
        or "ff_"
        + "".join(ch if ch.isalnum() else "_" for ch in label)
        + ("_robust" if len(target.labels) > 1 else "")
        + f"_ls{sum(taps)}"
    )
    first = target.plants[0] if target.plants else None
    made = [
        DiscreteFeedforward(
            b=tuple(float(v) for v in p),
            a=tuple(a),
            fs=float(fs),
            method="fit-fir" if poles is None else "fit-iir",
            plant=first,
            name=base if len(derivatives) == 1 else f"{base}_d{d}",
            target_num=first.den if first is not None and len(derivatives) == 1 else None,
            target_den=first.num if first is not None and len(derivatives) == 1 else None,
            info=tuple(info.items()) if len(derivatives) == 1 else (("input", "x" + "'" * d),),
        )
        for p, d in zip(parts, derivatives)
    ]
    if len(derivatives) == 1:
        return made[0]
    return SourcedFeedforward(
        derivatives, tuple(made), float(fs), "sources-fit", first, base, None, tuple(info.items())
    )
