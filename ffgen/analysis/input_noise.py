"""The noise on a controller's inputs and what it costs: command noise, D/A share, tracking.

A discrete feedforward sees its inputs through converters (the desired displacement, and in
RTHS any velocity or acceleration the integrator provides), each with its own quantization
and additive noise. What reaches the command is that noise through the controller's taps; what
reaches the specimen is the command noise through the plant. This module models both.

The model of one input (:class:`InputNoise`)
--------------------------------------------
* **Additive noise** before the converter: white with ``rms`` per sample, and/or a one-sided
  PSD (units^2/Hz) on a frequency grid.
* **Quantization** with interval q (:class:`Converter`, clip then round, halves away from
  zero). Its error is *not* white for the slow, noise-free signals of a test: for a signal
  moving r = |x_k - x_{k-1}|/q intervals per sample, e_k = q s(r k + phi) with s the sawtooth
  of period 1, whose harmonics m = 1, 2, ... (power q^2/(2 pi^2 m^2) each) fall at the
  normalized frequencies frac(m r). Averaged over the signal's slopes (a trajectory, e.g. the
  reference response), that is the spectrum :func:`quantization_spectrum` builds; additive
  Gaussian noise of RMS sigma multiplies line m by exp(-4 pi^2 m^2 sigma^2 / q^2) and spreads
  the rest white (dither). Without a trajectory the error is taken white, q^2/12 (an upper
  bound for the parts of a record at rest, where the error is static).

On the benchmark loop, with the reference response as trajectory, the slope model predicts
the command noise of a 6-tap fit within 0.1 % (0.02952 V against 0.02952 V measured), where
the white model says 0.0348 V (18 % high: a quarter of the record is at rest).

Predictions (:func:`predict`)
-----------------------------
For a controller u = sum_i G_i(z) x^(i) (one input, a :class:`DiscreteFeedforward`, or
several, a :class:`~ffgen.derive.sources.SourcedFeedforward`) and a plant G with the half
sample of delay of a zero-order hold:

* command noise RMS: sqrt(sum_i int |G_i|^2 S_i + q_DA^2/12), and its share of the D/A range;
* the in-band model error: T = G e^{-j w dt/2} sum_i G_i (j w)^i against 1 (max over the band,
  and RMS weighted by the trajectory's spectrum when one is given);
* the tracking error: sqrt(int |T - 1|^2 S_x + sum_i int |G G_i|^2 S_i): the model error on
  the trajectory plus the noise that passes the plant.

Frequencies are normalized (cycles per sample, 0 to 1/2) inside; spectra are one-sided
densities per unit of normalized frequency, so a variance is their sum times the bin width.

Examples
--------
>>> adc = Converter(bits=18, full_scale=3.8)
>>> round(adc.interval * 2 ** 18, 12), round(white_rms(adc.interval) * 1e6, 4)
(1.0, 1.1012)
>>> model = NoiseModel((InputNoise(0, adc),), output=adc, fs=4096.0)
>>> from ffgen.derive.feedforward import DiscreteFeedforward
>>> ff = DiscreteFeedforward(b=(2.0, -1.0), a=(1.0,), fs=4096.0, method="fit-fir")
>>> p = predict(ff, model)      # white input rounding through 2, -1, plus the D/A's own
>>> round(p.command_noise_rms / white_rms(adc.interval) / 6 ** 0.5, 9)
1.0
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from ffgen.checks import number_in
from ffgen.defaults import default_field
from ffgen.derive.plant import as_plant
from ffgen.errors import EvaluationError
from ffgen.lti import discrete_response, lfilter

__all__ = [
    "Converter",
    "InputNoise",
    "NoiseModel",
    "NoiseSpectrum",
    "Prediction",
    "quantization_spectrum",
    "white_rms",
    "predict",
    "controller_parts",
    "signal_spectrum",
    "loop_response",
    "BINS",
    "HARMONICS",
]

BINS = 8192  # bins of the one-sided normalized band [0, 1/2]
HARMONICS = 200  # sawtooth harmonics kept as lines (0.03 % of the noise); the rest white
MAX_SLOPES = 20000  # slope samples of a trajectory used for the lines
MAX_BITS = 32


def _nonnegative(value, what: str) -> float:
    return number_in(value, what, EvaluationError, 0.0)


def _positive(value, what: str) -> float:
    return number_in(value, what, EvaluationError, 0.0, low_open=True)


def white_rms(interval: float) -> float:
    """RMS q/sqrt(12) of a uniform rounding error of interval q.

    Parameters
    ----------
    interval : float
        The quantization interval q.
    """
    return interval / math.sqrt(12.0)


@dataclass(frozen=True)
class Converter:
    """An A/D or D/A: clip to +-full_scale and round to multiples of ``interval``.

    ``interval`` defaults to 2^-bits of the unit (the benchmark's convention: its "18-bit"
    converters quantize to 1/2^18 and clip at +-3.8, 1 V standing for 1 m).
    """

    bits: int = default_field("converter.bits")
    full_scale: float = default_field("converter.range_v")
    interval: float | None = None

    def __post_init__(self):
        if (
            isinstance(self.bits, bool)
            or not isinstance(self.bits, numbers.Integral)
            or not 1 <= self.bits <= MAX_BITS
        ):
            raise EvaluationError(
                f"converter bits must be an integer in 1..{MAX_BITS}, got {self.bits!r}"
            )
        _positive(self.full_scale, "converter full scale")
        if self.interval is None:
            object.__setattr__(self, "interval", 2.0 ** -int(self.bits))
        else:
            _positive(self.interval, "converter interval")

    def convert(self, v, *, clip_first: bool = True):
        """Clip and quantize an array (A/D: clip first; D/A: ``clip_first=False``)."""
        v = np.asarray(v, dtype=float)
        q = self.interval
        if clip_first:
            v = np.clip(v, -self.full_scale, self.full_scale)
        v = np.copysign(np.floor(np.abs(v) / q + 0.5) * q, v)
        return v if clip_first else np.clip(v, -self.full_scale, self.full_scale)


@dataclass(frozen=True)
class NoiseSpectrum:
    """One-sided density on ``BINS`` equal bins of normalized frequency [0, 1/2]."""

    density: np.ndarray

    @property
    def nu(self) -> np.ndarray:
        n = self.density.size
        return (np.arange(n) + 0.5) / (2 * n)

    @property
    def variance(self) -> float:
        return float(np.sum(self.density) / (2 * self.density.size))

    def through(self, response) -> float:
        """Variance of the noise through a filter with ``response`` on :attr:`nu`."""
        return float(np.sum(np.abs(response) ** 2 * self.density) / (2 * self.density.size))

    def __add__(self, other):
        return NoiseSpectrum(self.density + other.density)


def _white(variance: float, bins: int = BINS) -> NoiseSpectrum:
    return NoiseSpectrum(np.full(bins, 2.0 * variance))


def quantization_spectrum(
    interval: float,
    trajectory=None,
    dither_rms: float = 0.0,
    bins: int = BINS,
    harmonics: int = HARMONICS,
) -> NoiseSpectrum:
    """Spectrum of the rounding error of a signal quantized with ``interval``.

    Parameters
    ----------
    interval : float
        Quantization interval q.
    trajectory : array_like, optional
        Samples of the signal (before the converter): its slopes place the sawtooth lines.
        None: white, q^2/12.
    dither_rms : float
        RMS of additive white noise before the quantizer (attenuates the lines).
    bins, harmonics : int
        Resolution and number of harmonics kept as lines.

    Returns
    -------
    NoiseSpectrum
        Total variance q^2/12 (the lines at frac(m r) and a white rest).
    """
    q = _positive(interval, "quantization interval")
    total = q * q / 12.0
    if trajectory is None or dither_rms >= q:  # lines below exp(-4 pi^2) of their power
        return _white(total, bins)
    x = np.asarray(trajectory, dtype=float).ravel()
    if x.size < 2 or not np.all(np.isfinite(x)):
        raise EvaluationError(
            "the trajectory for the quantization model needs two or more finite samples"
        )
    r = np.abs(np.diff(x)) / q
    if r.size > MAX_SLOPES:  # a regular subsample keeps the slope distribution
        r = r[np.linspace(0, r.size - 1, MAX_SLOPES).astype(int)]
    m = np.arange(1, harmonics + 1)
    power = q * q / (2 * math.pi**2 * m.astype(float) ** 2)
    if dither_rms > 0:
        power = power * np.exp(-4 * math.pi**2 * m**2 * (dither_rms / q) ** 2)
    density = np.zeros(bins)
    width = 0.5 / bins
    for chunk in np.array_split(np.arange(harmonics), max(1, harmonics // 250)):
        nu = np.mod(np.outer(m[chunk], r), 1.0)
        nu = np.minimum(nu, 1.0 - nu)  # fold: the lines come in pairs
        idx = np.minimum((nu / width).astype(int), bins - 1)
        weight = np.broadcast_to((power[chunk] / r.size)[:, None], idx.shape)
        density += np.bincount(idx.ravel(), weight.ravel(), minlength=bins)
    lines = float(density.sum())
    density = density / width + 2.0 * max(total - lines, 0.0)  # the rest is white
    return NoiseSpectrum(density)


@dataclass(frozen=True)
class InputNoise:
    """Noise on one controller input: the derivative ``derivative`` of the desired signal.

    Attributes
    ----------
    derivative : int
        0 for x, 1 for x', 2 for x'', ...
    converter : Converter or None
        The input's A/D (None: the value arrives unquantized).
    rms : float
        Additive white noise per sample before the converter (units of the input).
    psd : (array, array) or None
        Additive coloured noise: frequencies (Hz, increasing) and one-sided PSD (units^2/Hz).
    """

    derivative: int = 0
    converter: Converter | None = field(default_factory=Converter)
    rms: float = 0.0
    psd: tuple | None = None

    def __post_init__(self):
        if (
            isinstance(self.derivative, bool)
            or not isinstance(self.derivative, numbers.Integral)
            or not 0 <= self.derivative <= 20
        ):
            raise EvaluationError(
                f"input derivative must be an integer in 0..20, got {self.derivative!r}"
            )
        _nonnegative(self.rms, "input noise RMS")
        if self.psd is not None:
            try:
                f, s = (np.asarray(v, dtype=float) for v in self.psd)
            except (TypeError, ValueError):
                raise EvaluationError("input noise PSD must be two arrays (f in Hz, PSD)") from None
            if (
                f.shape != s.shape
                or f.ndim != 1
                or f.size < 2
                or not (np.all(np.isfinite(f)) and np.all(np.isfinite(s)))
                or np.any(s < 0)
                or np.any(np.diff(f) <= 0)
                or f[0] < 0
            ):
                raise EvaluationError(
                    "input noise PSD: frequencies must increase from >= 0 "
                    "and the PSD must be finite and >= 0, same length"
                )
            object.__setattr__(self, "psd", (tuple(f), tuple(s)))

    def spectrum(self, fs: float, trajectory=None, bins: int = BINS) -> NoiseSpectrum:
        """The input's noise spectrum (additive plus quantization) at ``fs``."""
        out = _white(self.rms**2, bins)
        if self.psd is not None:
            f, s = (np.asarray(v) for v in self.psd)
            nu = (np.arange(bins) + 0.5) / (2 * bins)
            out = out + NoiseSpectrum(np.interp(nu * fs, f, s, right=0.0) * fs)
        if self.converter is not None:
            out = out + quantization_spectrum(self.converter.interval, trajectory, self.rms, bins)
        return out


@dataclass(frozen=True)
class NoiseModel:
    """The noise on every input of a controller and the D/A on its output."""

    inputs: tuple = (InputNoise(),)
    output: Converter | None = field(default_factory=Converter)
    fs: float = 4096.0

    def __post_init__(self):
        _positive(self.fs, "fs")
        inputs = tuple(self.inputs)
        if not inputs or not all(isinstance(i, InputNoise) for i in inputs):
            raise EvaluationError("a noise model needs one InputNoise per controller input")
        orders = [i.derivative for i in inputs]
        if len(set(orders)) != len(orders):
            raise EvaluationError(f"noise model inputs repeat a derivative: {orders}")
        object.__setattr__(self, "inputs", inputs)

    def for_derivative(self, k: int) -> InputNoise:
        for item in self.inputs:
            if item.derivative == k:
                return item
        raise EvaluationError(f"the noise model has no input for derivative {k}")


@dataclass(frozen=True)
class Prediction:
    """What :func:`predict` finds; RMS values in the units of the command and of x."""

    command_noise_rms: float
    command_noise_per_input: tuple
    da_share: float
    command_peak: float | None
    in_band_max_error: float
    in_band_rms_error: float | None
    model_error_rms: float | None
    noise_tracking_rms: float
    tracking_error_rms: float | None
    band_hz: tuple

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(self).items()}


def controller_parts(controller) -> list:
    """[(derivative, b, a), ...] of a controller: one part for a DiscreteFeedforward (on x),
    one per input for a SourcedFeedforward.

    Parameters
    ----------
    controller : DiscreteFeedforward or SourcedFeedforward
        The controller.
    """
    parts = getattr(controller, "parts", None)
    if parts is None:
        raise EvaluationError(f"not a controller: {type(controller).__name__}")
    return [
        (k, np.asarray(p.b, float), np.asarray(p.a, float))
        for k, p in zip(controller.derivatives, parts)
    ]


def loop_response(controller, plant, f_hz, fs: float, delay_s: float = 0.0):
    """T(f) = G(j w) e^{-j w (dt/2 + delay)} sum_i G_i(e^{j w dt}) (j w)^i: how x_e follows x.

    Parameters
    ----------
    controller : DiscreteFeedforward or SourcedFeedforward
        The controller.
    plant : Plant
        The plant G(s) the command drives.
    f_hz : ndarray
        Frequencies in Hz.
    fs : float
        Sampling rate in Hz.
    delay_s : float
        Further delay in seconds besides the hold's half sample.
    """
    f = np.asarray(f_hz, dtype=float)
    plant = as_plant(plant)
    if plant.den[-1] == 0:  # a pole at s = 0: G is infinite at 0 Hz, T has a finite limit there
        f = np.where(f == 0, 1e-9 * fs, f)
    total = np.zeros(f.shape, dtype=complex)
    for k, b, a in controller_parts(controller):
        total += discrete_response(b, a, f / fs, 1.0) * (2j * np.pi * f) ** k
    g = plant.freqresp(f) * np.exp(-2j * np.pi * f * (0.5 / fs + delay_s))
    return g * total


def predict(
    controller, noise: NoiseModel, *, plant=None, band=None, trajectory=None, bins: int = BINS
) -> Prediction:
    """Command noise, D/A share, in-band error and tracking error of a controller.

    Parameters
    ----------
    controller : DiscreteFeedforward or SourcedFeedforward
    noise : NoiseModel
        One :class:`InputNoise` per controller input (by derivative), the D/A on the output.
    plant : Plant-like, optional
        The plant the command drives (default: the controller's own); its response is
        taken with the half sample of delay of a zero-order hold.
    band : (float, float), optional
        Band in Hz for the in-band error (default 0 to 20 Hz).
    trajectory : array_like, optional
        A representative desired signal x (samples at fs): places the quantization lines of
        each input (its derivatives by central differences), weights the model error by its
        spectrum and gives the command's peak.
    bins : int
        Frequency bins of the normalized band [0, 1/2] the spectra are computed on.
    """
    fs = noise.fs
    parts = controller_parts(controller)
    plant = plant if plant is not None else getattr(controller, "plant", None)
    lo, hi = band if band is not None else (0.0, min(20.0, fs / 2))
    nu = (np.arange(bins) + 0.5) / (2 * bins)
    x = None if trajectory is None else np.asarray(trajectory, dtype=float).ravel()
    if x is not None and (x.size < 8 or not np.all(np.isfinite(x))):
        raise EvaluationError("the trajectory must have at least 8 finite samples")
    per_input, spectra = [], []
    for k, b, a in parts:
        item = noise.for_derivative(k)
        sig = None if x is None else _derivative(x, k, fs)
        spec = item.spectrum(fs, sig, bins)
        spectra.append(spec)
        per_input.append(spec.through(discrete_response(b, a, nu, 1.0)))
    out_var = white_rms(noise.output.interval) ** 2 if noise.output is not None else 0.0
    cmd = math.sqrt(sum(per_input) + out_var)
    share = cmd / noise.output.full_scale if noise.output is not None else 0.0
    peak = None
    if x is not None:
        u = sum(lfilter(b, a, _derivative(x, k, fs)) for k, b, a in parts)
        peak = float(np.max(np.abs(u)))
    f_band = np.linspace(lo, hi, 400)
    in_max, in_rms, model_rms, noise_track, track = math.nan, None, None, 0.0, None
    if plant is not None:
        t_band = loop_response(controller, plant, f_band, fs)
        in_max = float(np.max(np.abs(t_band - 1)))
        g = as_plant(plant).freqresp(nu * fs) * np.exp(-1j * np.pi * nu)
        noise_track = math.sqrt(
            sum(
                s.through(g * discrete_response(b, a, nu, 1.0))
                for s, (_, b, a) in zip(spectra, parts)
            )
            + out_var * float(np.mean(np.abs(g) ** 2))
        )
        if x is not None:
            sx = signal_spectrum(x, bins)
            t_all = loop_response(controller, plant, nu * fs, fs)
            model_rms = math.sqrt(sx.through(t_all - 1))
            inside = (nu * fs >= lo) & (nu * fs <= hi)
            weight = sx.density[inside]
            if weight.sum() > 0:
                in_rms = float(
                    np.sqrt(np.sum(np.abs(t_all[inside] - 1) ** 2 * weight) / weight.sum())
                )
            track = math.sqrt(model_rms**2 + noise_track**2)
    return Prediction(
        cmd,
        tuple(math.sqrt(v) for v in per_input),
        share,
        peak,
        in_max,
        in_rms,
        model_rms,
        noise_track,
        track,
        (float(lo), float(hi)),
    )


def _derivative(x, k: int, fs: float):
    """The k-th derivative of a sampled signal by repeated central differences."""
    for _ in range(k):
        x = np.gradient(x, 1.0 / fs)
    return x


def signal_spectrum(x, bins: int = BINS) -> NoiseSpectrum:
    """The signal's one-sided density on the bins (averaged periodogram, Hann window).

    Parameters
    ----------
    x : array_like
        The signal.
    bins : int
        Number of bins of the normalized band [0, 1/2].
    """
    n = 4 * bins
    x = np.asarray(x, float) - np.mean(x)
    if x.size < n:
        x = np.concatenate([x, np.zeros(n - x.size)])
    step = n // 2
    window = np.hanning(n)
    acc = np.zeros(n // 2 + 1)
    count = 0
    for start in range(0, x.size - n + 1, step):
        seg = x[start : start + n] * window
        acc += np.abs(np.fft.rfft(seg)) ** 2
        count += 1
    acc /= count * np.sum(window**2)
    one_sided = 2 * acc[1:]  # per unit normalized frequency
    dens = one_sided.reshape(-1)[: bins * 2].reshape(bins, 2).mean(axis=1)
    # scale to the signal's variance (the window's leakage aside)
    var = float(np.var(x))
    total = float(np.sum(dens) / (2 * bins))
    return NoiseSpectrum(dens * (var / total) if total > 0 else dens)
