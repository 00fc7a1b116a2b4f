"""What a fit approximates: the plant-side response on a frequency grid, and how a controller
is judged against it.

The target controller is G_t = e^{j w tau} D(s)/N(s), the inverse of the plant (or plants, for
a robust fit) with an optional known delay tau to compensate, or the inverse of a measured
plant FRF. A fit works with the plant-side response H = 1/G_t, so the relative error of a
discrete controller G_d is

    e_k = G_d(e^{j w_k dt}) H(j w_k) - 1.

:func:`build_target` samples H on the grid (linear for models, the measured frequencies for an
FRF), with the weights W and the DC gain the fit must meet exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ffgen.checks import frequency_band, integer_in, positive_number
from ffgen.defaults import defaults
from ffgen.derive.plant import Plant, as_plant
from ffgen.errors import FitError
from ffgen.files.frf import FrequencyResponse, read_frf_csv
from ffgen.lti import discrete_response

__all__ = [
    "FitTarget",
    "build_target",
    "default_band",
    "relative_errors",
    "fix_dc",
    "z_powers",
    "weighted_rows",
    "DEFAULT_GRID",
    "MAX_GRID",
]

DEFAULT_GRID = 200
MAX_GRID = 20000


def default_band(fs: float) -> tuple[float, float]:
    """0 to ``defaults["fit.band_hz"]`` (50 Hz) at ``defaults["ffgen.fs"]`` (2 kHz), scaled
    with the sampling rate otherwise.

    Parameters
    ----------
    fs : float
        Sampling rate in Hz.
    """
    return (0.0, defaults["fit.band_hz"] * fs / defaults["ffgen.fs"])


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
        f = np.asarray(f_hz, dtype=float)
        shift = np.exp(-2j * np.pi * f * self.delay_s)
        return np.array([p.freqresp(f) * shift for p in self.plants])


# -- checks of the request -------------------------------------------------------------------
def _plant_dc(plant: Plant) -> float:
    if plant.num[-1] == 0:
        raise FitError(f"plant {plant.name} has a zero at s = 0: its inverse has no finite DC gain")
    return float(plant.den[-1] / plant.num[-1])


def _balanced_dc(values) -> float:
    """The DC gain c minimizing max_p |c/g_p - 1| over the targets' DC gains g_p."""
    lo, hi = min(values), max(values)
    if lo <= 0 <= hi:
        raise FitError(
            "the plants' DC gains differ in sign (or one is zero); "
            "a common DC constraint is impossible: pass dc=False"
        )
    return 2.0 / (1.0 / lo + 1.0 / hi)


def _resolve_dc(dc, known: float | None, what: str) -> float | None:
    if dc is False or dc is None:
        return None
    if dc is True or dc == "auto":
        if known is None and dc is True:
            raise FitError(
                f"the DC gain of {what} is unknown (no 0 Hz point and no model): "
                "pass dc=False (--no-dc) or a model"
            )
        return known
    try:
        value = float(dc)
    except (TypeError, ValueError):
        raise FitError(f"dc must be True, False, 'auto' or a number, not {dc!r}") from None
    if not math.isfinite(value):
        raise FitError("dc gain must be finite")
    return value


def _weights(weights, shape, f):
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


def _check_response(response, labels) -> None:
    for row, label in zip(response, labels):
        if not np.all(np.isfinite(row)):
            raise FitError(
                f"{label}: the plant response is not finite on the band (a pole "
                "on the imaginary axis, or values beyond the range of a double?); "
                "start the band above the pole, or rescale the model or the band"
            )
        if np.any(np.abs(row) == 0):
            raise FitError(
                f"{label}: the plant response is zero in the band; its inverse is infinite there"
            )


# -- the target ------------------------------------------------------------------------------
def build_target(
    plant=None,
    fs: float | None = None,
    *,
    plants=None,
    frf=None,
    band=None,
    grid: int = DEFAULT_GRID,
    delay: float = 0.0,
    zoh: bool = False,
    dc="auto",
    weights=None,
) -> FitTarget:
    """Sample the fit target on its grid.

    Parameters
    ----------
    plant : Plant-like or None
        Nominal plant model (first of the robust set; with ``frf`` only the recorded model and
        the DC gain when the FRF has no 0 Hz point).
    fs : float, optional
        Sampling rate in Hz (default ``defaults["ffgen.fs"]``, 2000).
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

    Returns
    -------
    FitTarget

    Raises
    ------
    FitError
        Bad fs, band, grid, delay, DC request or weights; nothing to fit; a response that is
        not finite or zero on the band.
    """
    fs = defaults["ffgen.fs"] if fs is None else fs
    fs = positive_number(fs, "fs", FitError)
    lo, hi = default_band(fs) if band is None else frequency_band(band, fs / 2, FitError)
    if not (isinstance(delay, (int, float)) and math.isfinite(delay) and delay >= 0):
        raise FitError(f"delay must be a finite number of seconds >= 0, not {delay!r}")
    tau = float(delay) + (0.5 / fs if zoh else 0.0)
    models = [as_plant(p) for p in ([plant] if plant is not None else []) + list(plants or [])]
    if frf is not None:
        return _frf_target(frf, models, lo, hi, tau, dc, weights)
    if not models:
        raise FitError("nothing to fit: give a plant model, several plants or a measured FRF")
    grid = integer_in(grid, "grid (number of points)", 2, MAX_GRID, FitError)
    f = np.linspace(lo, hi, grid)
    shift = np.exp(-2j * np.pi * f * tau)
    # poles on the axis (division by zero) or coefficients near the double range (overflow):
    # both leave values that are not finite, refused below
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        response = np.array([p.freqresp(f) * shift for p in models])
    _check_response(response, [p.name for p in models])
    dc_each = tuple(_plant_dc(p) for p in models)
    known = dc_each[0] if len(set(dc_each)) == 1 else _balanced_dc(dc_each)
    names = ", ".join(p.name for p in models)
    what = f"inverse of {names}" + (f" times e^(jw*{tau:g})" if tau else "")
    return FitTarget(
        f,
        response,
        _weights(weights, response.shape, f),
        tuple(p.name for p in models),
        _resolve_dc(dc, known, what),
        dc_each,
        tuple(models),
        tau,
        "model",
        what,
    )


def _frf_target(frf, models, lo, hi, tau, dc, weights) -> FitTarget:
    if not isinstance(frf, FrequencyResponse):
        frf = read_frf_csv(frf)
    if len(models) > 1:
        raise FitError(
            "a measured FRF cannot be combined with several plants; fit one FRF, or several models"
        )
    f_all, h_all = frf.f, frf.response
    if f_all[-1] < hi * (1 - 1e-9):
        raise FitError(
            f"FRF {frf.name} reaches only {f_all[-1]:g} Hz but the band goes to "
            f"{hi:g} Hz: pass a band inside the measured range"
        )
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
    return FitTarget(
        f,
        response,
        _weights(weights, response.shape, f),
        (frf.name,),
        _resolve_dc(dc, known, what),
        () if known is None else (known,),
        tuple(models),
        tau,
        "frf",
        what,
    )


# -- a controller against the target ---------------------------------------------------------
def relative_errors(b, a, fs: float, f_hz, response):
    """|G_d(e^{j w dt}) H(j w) - 1| for b, a (ascending z^-1) against plant-side H, shape (P, K).

    Parameters
    ----------
    b, a : sequence of float
        The controller, ascending powers of z^-1.
    fs : float
        Sampling rate in Hz.
    f_hz : ndarray
        Frequencies in Hz (K).
    response : ndarray
        Plant-side responses H, shape (P, K).
    """
    gd = discrete_response(b, a, f_hz, fs)
    return np.abs(gd * np.atleast_2d(response) - 1.0)


def fix_dc(b, a, dc):
    """Set the last tap so that sum(b) / sum(a) == dc to rounding (sums taken exactly).

    Parameters
    ----------
    b, a : sequence of float
        The controller, ascending powers of z^-1.
    dc : float
        The DC gain wanted.
    """
    if dc is None:
        return list(b)
    b = [float(v) for v in b]
    b[-1] = float(dc * math.fsum(a) - math.fsum(b[:-1]))
    return b


def z_powers(target: FitTarget, n: int, fs: float):
    """z^-i, i = 0..n-1, on the grid, repeated for every plant: shape (P K, n).

    Parameters
    ----------
    target : FitTarget
        The target's grid and plants.
    n : int
        Number of powers.
    fs : float
        Sampling rate in Hz.
    """
    zinv = np.exp(-2j * np.pi * target.f_hz / fs)
    return np.tile(zinv[:, None] ** np.arange(n)[None, :], (len(target.labels), 1))


def weighted_rows(target: FitTarget, n: int, fs: float):
    """Complex matrix V[r, i] = W_r H_r z_r^-i over all rows r = (plant, frequency), and W_r.

    The relative error of an FIR b is W (H B - 1) = V b - W, stacked over the plants.

    Parameters
    ----------
    target : FitTarget
        The target: grid, plants, responses and weights.
    n : int
        Number of taps.
    fs : float
        Sampling rate in Hz.
    """
    zinv = np.exp(-2j * np.pi * target.f_hz / fs)
    powers = zinv[:, None] ** np.arange(n)[None, :]
    v = (target.weights * target.response)[:, :, None] * powers[None, :, :]
    return v.reshape(-1, n), target.weights.reshape(-1)
