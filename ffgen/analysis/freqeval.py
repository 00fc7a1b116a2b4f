"""Frequency-domain evidence for a discrete feedforward controller (Figs. 5, 6, 9, 10).

Two comparisons, each as magnitude, phase and time lag (-phase / w) over a band:

* **controller**: the discrete G_FF(e^{jw dt}) against the continuous controller it
  approximates (``DiscreteFeedforward.target_freqresp``, the inverse D/N or its variant);
* **loop**: G_FF(e^{jw dt}) x G_sampled(e^{jw dt}) against the ideal 1, where G_sampled is the
  plant seen through the hold model of :mod:`ffgen.analysis.plant_sampling` (``"zoh"``: the
  exact ZOH equivalent, with its half-sample delay; ``"none"``: Tustin, G at the warped
  frequency).
  The plant may differ from the design's model (mismatch).

Figures of merit over the band (``figures_of_merit``): the largest magnitude error (relative,
|H/H_ref| - 1, and in dB), the largest phase error (deg) and the largest time-lag error (ms).
The band starts above 0 Hz, where the time lag is defined (default: band / 500).

The band stops below Nyquist: a band above it draws a :class:`~ffgen.errors.FFGenWarning`
and the figures stop just below Nyquist (:func:`error_band`), since a discrete response is
periodic in frequency and errors beyond Nyquist mean nothing.

Several designs at once (Fig. 6: one method at several sampling rates) go through
:func:`evaluate_designs`; :func:`plot_controllers` and :func:`plot_loops` write figures (PNG,
SVG or PDF, on the paper's linear axes or Bode-style: :class:`ffgen.plotting.
PlotOptions`) atomically, with matplotlib imported only there. Each design has its own line
style and marker; the reference (continuous target, ideal 1) is a wide pale line underneath.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ffgen.analysis.plant_sampling import sampled_freqresp
from ffgen.defaults import defaults
from ffgen.derive.plant import as_plant
from ffgen.errors import EvaluationError, FFGenWarning
from ffgen.plotting import (
    REFERENCE_STYLE,
    PlotOptions,
    frequency_axis,
    magnitude,
    new_figure,
    save_figure,
    trace_style,
)

__all__ = [
    "frequency_grid",
    "response_curves",
    "controller_response",
    "loop_response",
    "figures_of_merit",
    "evaluate_design",
    "evaluate_designs",
    "plot_controllers",
    "plot_loops",
    "agg_pyplot",
    "error_band",
]

#: The error figures stop at this fraction of Nyquist.
NYQUIST_MARGIN = 0.999


def frequency_grid(band_hz: float | None = None, points: int = 500, f_min: float | None = None):
    """Linear grid from ``f_min`` (default band/500) to ``band_hz``.

    Parameters
    ----------
    band_hz : float, optional
        Upper end of the grid in Hz (default ``defaults["evaluation.band_hz"]``, 50 Hz).
    points : int
        Number of points.
    f_min : float, optional
        Lower end in Hz (default ``band_hz / 500``).
    """
    band_hz = defaults["evaluation.band_hz"] if band_hz is None else band_hz
    if not (isinstance(band_hz, (int, float)) and math.isfinite(band_hz) and band_hz > 0):
        raise EvaluationError(f"band must be a positive frequency in Hz, got {band_hz!r}")
    if points < 2:
        raise EvaluationError("a frequency grid needs at least two points")
    lo = band_hz / 500.0 if f_min is None else float(f_min)
    if not (0 < lo < band_hz):
        raise EvaluationError(f"band start must be between 0 and {band_hz:g} Hz, got {lo!r}")
    return np.linspace(lo, band_hz, int(points))


def error_band(band_hz: float, fs: float) -> float:
    """Upper edge (Hz) of the error figures of a design at ``fs``: ``band_hz``, or just below
    Nyquist when it reaches that far -- with a warning when it passes Nyquist.

    Parameters
    ----------
    band_hz : float
        The band asked for, in Hz.
    fs : float
        Sampling rate in Hz.
    """
    top = NYQUIST_MARGIN * fs / 2
    if band_hz > fs / 2:
        warnings.warn(
            f"band {band_hz:g} Hz is above Nyquist ({fs / 2:g} Hz at fs = {fs:g} Hz); "
            f"the error figures stop at {top:.4g} Hz",
            FFGenWarning,
            stacklevel=2,
        )
    return min(band_hz, top)


def response_curves(f_hz, h) -> dict:
    """Magnitude, unwrapped phase (deg) and time lag -phase/w (ms) of a response.

    Parameters
    ----------
    f_hz : ndarray
        Frequencies in Hz.
    h : ndarray
        The complex response at ``f_hz``.
    """
    f = np.asarray(f_hz, dtype=float)
    h = np.asarray(h, dtype=complex)
    phase = np.unwrap(np.angle(h))
    return {
        "f_hz": f,
        "response": h,
        "magnitude": np.abs(h),
        "phase_deg": np.degrees(phase),
        "lag_ms": -1000.0 * phase / (2 * np.pi * f),
    }


def controller_response(ff, f_hz) -> dict:
    """The discrete controller and its continuous target at ``f_hz``.

    Parameters
    ----------
    ff : DiscreteFeedforward
        The controller (with its plant, for the continuous target).
    f_hz : ndarray
        Frequencies in Hz.
    """
    if ff.target_num is None:
        raise EvaluationError(f"design {ff.name} has no continuous target to compare with")
    return {
        "discrete": response_curves(f_hz, ff.freqresp(f_hz)),
        "target": response_curves(f_hz, ff.target_freqresp(f_hz)),
    }


def loop_response(ff, plant=None, f_hz=None, hold: str = "zoh") -> dict:
    """Controller x sampled plant at ``f_hz`` (ideal: 1). ``ff=None``: the plant alone.

    Parameters
    ----------
    ff : DiscreteFeedforward
        The controller; its fs samples the plant.
    plant : Plant-like, optional
        The plant (default: the controller's own).
    f_hz : ndarray
        Frequencies in Hz.
    hold : {"zoh", "none"}
        The hold model of the sampled plant (:func:`ffgen.analysis.sampled_freqresp`).
    """
    if plant is None:
        if ff is None or ff.plant is None:
            raise EvaluationError("a plant is needed for the loop response")
        plant = ff.plant
    fs = ff.fs if ff is not None else None
    if fs is None:
        raise EvaluationError("the loop response needs a controller (for its sampling rate)")
    g = sampled_freqresp(as_plant(plant), fs, f_hz, hold)
    h = ff.freqresp(f_hz) * g
    return response_curves(f_hz, np.asarray(h))


def figures_of_merit(f_hz, h, h_ref=1.0) -> dict:
    """Largest magnitude, phase and time-lag errors of ``h`` against ``h_ref`` in the band.

    Parameters
    ----------
    f_hz : ndarray
        Frequencies in Hz.
    h : ndarray
        The complex response judged.
    h_ref : complex or ndarray
        The reference response (1: ideal tracking).
    """
    f = np.asarray(f_hz, dtype=float)
    if np.any(f <= 0):
        raise EvaluationError("figures of merit need frequencies above 0 Hz (time lag)")
    ratio = np.asarray(h, dtype=complex) / np.asarray(h_ref, dtype=complex)
    phase = np.angle(ratio)  # wrapped to (-pi, pi]
    lag = -phase / (2 * np.pi * f)
    mag_db = 20 * np.log10(np.abs(ratio))
    i_mag = int(np.argmax(np.abs(np.abs(ratio) - 1)))
    i_ph = int(np.argmax(np.abs(phase)))
    i_lag = int(np.argmax(np.abs(lag)))
    return {
        "band_hz": [float(f[0]), float(f[-1])],
        "max_mag_error": float(np.abs(ratio[i_mag]) - 1),
        "at_hz_mag": float(f[i_mag]),
        "max_mag_error_db": float(mag_db[int(np.argmax(np.abs(mag_db)))]),
        "max_phase_error_deg": float(np.degrees(phase[i_ph])),
        "at_hz_phase": float(f[i_ph]),
        "max_lag_error_ms": float(1000 * lag[i_lag]),
        "at_hz_lag": float(f[i_lag]),
    }


def evaluate_design(
    ff, band_hz: float | None = None, plant=None, hold: str = "zoh", points: int = 500
) -> dict:
    """Figures of merit of one design: controller vs target and loop vs 1, from band/500 to
    ``band_hz`` (at most just below Nyquist, :func:`error_band`).

    Parameters
    ----------
    ff : DiscreteFeedforward
        The design.
    band_hz : float, optional
        Upper edge of the band in Hz (default ``defaults["evaluation.band_hz"]``).
    plant : Plant-like, optional
        The plant of the loop (default: the design's own).
    hold : {"zoh", "none"}
        The hold model of the sampled plant.
    points : int
        Number of grid points.
    """
    band_hz = defaults["evaluation.band_hz"] if band_hz is None else band_hz
    f = frequency_grid(error_band(band_hz, ff.fs), points)
    out = {"name": ff.name, "fs": ff.fs, "method": ff.method, "hold": hold}
    if ff.target_num is not None:
        out["controller"] = figures_of_merit(f, ff.freqresp(f), ff.target_freqresp(f))
    target_plant = plant if plant is not None else ff.plant
    if target_plant is not None:
        target_plant = as_plant(target_plant)
        loop = loop_response(ff, target_plant, f, hold)
        out["plant"] = target_plant.name
        out["loop"] = figures_of_merit(f, loop["response"], 1.0)
    return out


def evaluate_designs(
    designs, band_hz: float | None = None, plant=None, hold: str = "zoh", points: int = 500
) -> list:
    """:func:`evaluate_design` for several designs (e.g. one method at several fs, Fig. 6).

    Parameters
    ----------
    designs : sequence of DiscreteFeedforward
        The designs.
    band_hz, plant, hold, points
        As for :func:`evaluate_design`.
    """
    return [evaluate_design(d, band_hz, plant, hold, points) for d in designs]


# -- plots --------------------------------------------------------------------------------
def _label(ff) -> str:
    return f"{ff.name} ({ff.method}, {ff.fs:g} Hz)"


def _three_panels(title, options):
    fig, axes = new_figure(3, 8.0)
    frequency_axis(axes, options)
    axes[1].set_ylabel("phase (deg)")
    axes[2].set_ylabel("time lag (ms)")
    fig.suptitle(title)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig, axes


def _draw(axes, curves, label, style, options):
    (line,) = axes[0].plot(
        curves["f_hz"], magnitude(curves["response"], options), label=label, **style
    )
    style = {**style, "color": line.get_color()}  # the same colour in every panel
    axes[1].plot(curves["f_hz"], curves["phase_deg"], **style)
    axes[2].plot(curves["f_hz"], curves["lag_ms"], **style)


def _save(fig, axes, path, options):
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path, options, EvaluationError)


def plot_controllers(
    designs,
    path,
    band_hz: float | None = None,
    points: int = 500,
    title: str = "Feedforward controller vs continuous inverse",
    options: PlotOptions | None = None,
):
    """Figure: each discrete controller and its continuous target (Figs. 5 and 6).

    ``options`` sets format, dpi and axes style (default PNG, paper axes).

    Parameters
    ----------
    designs : sequence of DiscreteFeedforward
        The designs, each drawn against its continuous target.
    path : str or os.PathLike
        The figure file.
    band_hz : float
        Upper edge of the band in Hz.
    points : int
        Number of grid points.
    title : str
        The figure's title.
    options : PlotOptions, optional
        Format, dpi and axes style.
    """
    options = options or PlotOptions()
    designs = list(designs)
    band_hz = defaults["evaluation.band_hz"] if band_hz is None else band_hz
    f = frequency_grid(error_band(band_hz, min(d.fs for d in designs)), points)
    fig, axes = _three_panels(title, options)
    drawn = set()
    for i, ff in enumerate(designs):
        curves = controller_response(ff, f)
        key = (ff.target_num, ff.target_den)
        if key not in drawn:
            model = ff.plant.name if ff.plant else ""
            _draw(axes, curves["target"], f"continuous target ({model})", REFERENCE_STYLE, options)
            drawn.add(key)
        _draw(axes, curves["discrete"], _label(ff), trace_style(i), options)
    return _save(fig, axes, path, options)


def plot_loops(
    designs,
    path,
    plant=None,
    band_hz: float | None = None,
    hold: str = "zoh",
    points: int = 500,
    title: str | None = None,
    options: PlotOptions | None = None,
):
    """Figure: controller x sampled plant against the ideal 1 (Figs. 9 and 10, virtually).

    ``options`` sets format, dpi and axes style (default PNG, paper axes).

    Parameters
    ----------
    designs : sequence of DiscreteFeedforward
        The designs.
    path : str or os.PathLike
        The figure file.
    plant : Plant-like, optional
        The plant of the loops (default: each design's own).
    band_hz : float
        Upper edge of the band in Hz.
    hold : {"zoh", "none"}
        The hold model of the sampled plant.
    points : int
        Number of grid points.
    title : str, optional
        The figure's title.
    options : PlotOptions, optional
        Format, dpi and axes style.
    """
    options = options or PlotOptions()
    designs = list(designs)
    band_hz = defaults["evaluation.band_hz"] if band_hz is None else band_hz
    f = frequency_grid(error_band(band_hz, min(d.fs for d in designs)), points)
    name = getattr(plant, "name", None) or (designs[0].plant.name if designs[0].plant else "")
    fig, axes = _three_panels(
        title or f"Controller x plant {name} ({hold} hold) vs ideal 1", options
    )
    _draw(axes, response_curves(f, np.ones(len(f))), "ideal", REFERENCE_STYLE, options)
    for i, ff in enumerate(designs):
        _draw(axes, loop_response(ff, plant, f, hold), _label(ff), trace_style(i), options)
    return _save(fig, axes, path, options)


def agg_pyplot():
    """matplotlib.pyplot on the Agg backend, imported only when something is plotted.

    ffgen's own figures use :func:`ffgen.plotting.new_figure` (no pyplot state)."""
    # matplotlib.pyplot costs about 0.4 s to import and only plots need it
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
