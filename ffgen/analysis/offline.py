"""The feedforward command for a trajectory known in advance (Section 3.1.1 of the paper).

When the desired displacement is known a priori (earthquake reproduction on a shaking table, a
test played back from a file) the derivatives need not come from the past: they can be smooth
and non-causal. :func:`offline_command` computes, in the frequency domain,

    U(f) = L(f) X(f) / G_zoh(e^{j 2 pi f / fs})

with X the spectrum of the zero-padded reference, G_zoh the plant's exact zero-order-hold
sampled response (so the hold's half sample is compensated exactly) and L a zero-phase
band limit: 1 up to ``cutoff_hz``, a raised-cosine roll-off to twice that, 0 beyond (the
inverse grows like f^(n-m) and must not act on the reference's rounding). The derivatives
x^(k) are (j 2 pi f)^k L X, exact for the band-limited interpolant of the samples.

**Error bound.** With the model exact, the plant driven by u (held, from rest) follows L x,
not x: the error is the band-limit residual (1 - L) x, whose RMS and peak are computed from
the data and reported, plus what the truncation of u to the record leaves, which is measured
by simulating the plant (exact ZOH state space) with the command actually written:
``max|y - x|`` is reported as ``simulated_peak_error``. Without ``cutoff_hz`` the cut-off is
the lowest frequency (not below 1/50 of fs/2) whose residual RMS is at most ``tolerance``
times the reference's RMS.

The reference must be finite and at rest at both ends (the FFT's periodic extension then has
no jump, and a command that starts at rest is what a test can play).

Examples
--------
>>> import numpy as np
>>> from ffgen.derive.plant import Plant
>>> t = np.arange(4000) / 1000.0
>>> x = 1e-3 * np.sin(np.pi * t / 4.0) ** 4 * np.sin(2 * np.pi * 2 * t)
>>> cmd = offline_command(Plant.from_string("1/(0.01*s + 1)"), x, 1000.0, cutoff_hz=50.0)
>>> bool(cmd.error["simulated_peak_error"] < 1e-9)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ffgen.analysis.choices import OFFLINE_TOLERANCE as DEFAULT_TOLERANCE
from ffgen.analysis.plant_sampling import common_state_space, discretize_plant, run_open
from ffgen.analysis.signals import MIN_SAMPLES, rest_problem
from ffgen.analysis.simulate import MAX_DISPLACEMENT_M
from ffgen.checks import positive_number
from ffgen.derive.plant import as_plant
from ffgen.errors import EvaluationError

__all__ = ["OfflineCommand", "offline_command", "METHOD", "DEFAULT_TOLERANCE"]

METHOD = (
    "frequency-domain inverse of the ZOH-sampled plant on the zero-padded reference, "
    "zero-phase band limit (raised cosine from the cut-off to twice it)"
)


@dataclass(frozen=True, eq=False)
class OfflineCommand:
    """The command, the band-limited reference and its derivatives, and the error figures.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times (s).
    x : numpy.ndarray
        The band-limited reference L x (what the plant follows).
    derivatives : numpy.ndarray, (k, N)
        x', x'', ... of L x, up to the plant's relative degree.
    u : numpy.ndarray
        The command.
    cutoff_hz : float
        Where the band limit starts rolling off (1 below, 0 above twice it).
    method : str
    error : dict
        ``band_residual_rms``, ``band_residual_peak`` (of (1 - L) x), ``simulated_peak_error``
        and ``simulated_rms_error`` (the plant driven by u from rest against x),
        ``reference_rms``.
    """

    t: np.ndarray
    x: np.ndarray
    derivatives: np.ndarray
    u: np.ndarray
    fs: float
    cutoff_hz: float
    method: str
    error: dict

    @property
    def peak_command(self) -> float:
        return float(np.max(np.abs(self.u)))

    def summary(self) -> dict:
        return {
            "method": self.method,
            "fs": self.fs,
            "samples": int(self.u.size),
            "cutoff_hz": self.cutoff_hz,
            "rolloff_end_hz": min(2 * self.cutoff_hz, self.fs / 2),
            "peak_command": self.peak_command,
            "error": dict(self.error),
        }


def _check_reference(x, fs):
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < MIN_SAMPLES:
        raise EvaluationError(f"the reference needs at least {MIN_SAMPLES} samples in one column")
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise EvaluationError(f"reference sample {bad[0] + 1} is {x[bad[0]]}: not finite")
    peak = float(np.max(np.abs(x)))
    if peak > MAX_DISPLACEMENT_M:
        raise EvaluationError(
            f"the reference peaks at {peak:.3g} m, beyond {MAX_DISPLACEMENT_M:g} m: its "
            "derivatives and the command would overflow; give the displacement in metres"
        )
    for end, seq in (("start", x), ("end", x[::-1])):
        problem = rest_problem(seq, fs)
        if problem:
            raise EvaluationError(
                f"reference at its {end}: {problem.replace('starts', 'is')}; "
                "a command played from a file must start and end at rest"
            )
    return x


def _band_limit(f, cutoff):
    """1 below the cut-off, raised cosine to 0 at twice it."""
    s = np.clip((np.abs(f) - cutoff) / cutoff, 0.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * s))


def _auto_cutoff(spectrum, f, total, tolerance, f_min):
    """The lowest cut-off whose residual RMS is within tolerance * RMS (by the spectrum)."""
    power = np.abs(spectrum) ** 2
    for cutoff in np.geomspace(f_min, f[-1] / 2, 200):
        resid = np.sum(power * (1 - _band_limit(f, cutoff)) ** 2)
        if math.sqrt(resid / total) <= tolerance:
            return float(cutoff)
    return float(f[-1] / 2)


def offline_command(
    plant, x, fs: float, *, cutoff_hz: float | None = None, tolerance: float = DEFAULT_TOLERANCE
) -> OfflineCommand:
    """The non-causal feedforward command for the known reference ``x`` sampled at ``fs``.

    Parameters
    ----------
    plant : Plant-like
        G(s), stable, proper.
    x : array_like
        Desired displacement at fs, at rest at both ends.
    fs : float
        Sampling rate in Hz.
    cutoff_hz : float, optional
        Start of the band limit's roll-off (below fs/4); default from ``tolerance``.
    tolerance : float
        Residual RMS (relative to the reference's) that picks the default cut-off.

    Raises
    ------
    EvaluationError
        Non-finite or too short reference, not at rest at its ends, a cut-off outside
        (0, fs/4], a plant that is unstable or has a zero where the band needs its inverse.
    """
    fs = positive_number(fs, "fs", EvaluationError)
    x = _check_reference(x, fs)
    tolerance = positive_number(tolerance, "tolerance", EvaluationError)
    plant = as_plant(plant)
    (ss,), _ = common_state_space([plant])
    dplant = discretize_plant(ss, fs, "zoh")
    slowest = float(np.min(np.abs(np.real(np.roots(plant.den_float))))) or 1.0
    pad = int(min(max(10.0 / slowest * fs, 64), 4 * x.size))
    n = x.size + 2 * pad
    n_fft = 1 << int(math.ceil(math.log2(n)))
    xp = np.zeros(n_fft)
    xp[pad : pad + x.size] = x
    spectrum = np.fft.rfft(xp)
    f = np.fft.rfftfreq(n_fft, 1.0 / fs)
    total = float(np.sum(np.abs(spectrum) ** 2))
    if cutoff_hz is None:
        cutoff = _auto_cutoff(spectrum, f, total, tolerance, fs / 100.0) if total > 0 else fs / 4
    else:
        cutoff = positive_number(cutoff_hz, "cut-off", EvaluationError)
        if cutoff > fs / 4:
            raise EvaluationError(
                f"cut-off {cutoff:g} Hz must be at most fs/4 = {fs / 4:g} Hz "
                "(the roll-off ends at twice it, below the Nyquist frequency)"
            )
    band = _band_limit(f, cutoff)
    inside = band > 0
    g = np.ones(f.shape, dtype=complex)
    g[inside] = dplant.freqresp(f[inside], fs)
    if np.any(np.abs(g[inside]) < 1e-300) or not np.all(np.isfinite(g)):
        raise EvaluationError("the sampled plant has a zero inside the band: no inverse there")
    limited = spectrum * band
    u_full = np.fft.irfft(np.where(inside, limited / g, 0.0), n_fft)
    x_full = np.fft.irfft(limited, n_fft)
    degree = max(plant.relative_degree, 0)
    w = 2j * np.pi * f
    ders = np.array(
        [np.fft.irfft(limited * w**k, n_fft)[pad : pad + x.size] for k in range(1, degree + 1)]
    ).reshape(degree, x.size)
    u = u_full[pad : pad + x.size]
    y = run_open([dplant], np.zeros(x.size, dtype=int), u, np.zeros(ss[0].shape[0]))
    resid = x - x_full[pad : pad + x.size]
    error = {
        "reference_rms": float(np.sqrt(np.mean(x**2))),
        "band_residual_rms": float(np.sqrt(np.mean(resid**2))),
        "band_residual_peak": float(np.max(np.abs(resid))),
        "simulated_rms_error": float(np.sqrt(np.mean((y - x) ** 2))),
        "simulated_peak_error": float(np.max(np.abs(y - x))),
    }
    if not all(np.all(np.isfinite(v)) for v in (u, x_full, ders)):  # a double overflowed
        raise EvaluationError(
            "the command or a derivative of the reference overflows a double; scale the "
            "reference (metres) or raise the cut-off's smoothing (lower --cutoff)"
        )
    return OfflineCommand(
        np.arange(x.size) / fs, x_full[pad : pad + x.size], ders, u, fs, cutoff, METHOD, error
    )
