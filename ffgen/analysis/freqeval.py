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

Several designs at once (Fig. 6: one method at several sampling rates) go through
:func:`evaluate_designs`; :func:`plot_controllers` and :func:`plot_loops` write PNGs with
matplotlib's Agg backend, imported only there.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ffgen.analysis.plant_sampling import sampled_freqresp
from ffgen.derive.plant import as_plant
from ffgen.errors import EvaluationError

__all__ = ["frequency_grid", "response_curves", "controller_response", "loop_response",
           "figures_of_merit", "evaluate_design", "evaluate_designs", "plot_controllers",
           "plot_loops", "agg_pyplot"]


def frequency_grid(band_hz: float = 50.0, points: int = 500, f_min: float | None = None):
    """Linear grid from ``f_min`` (default band/500) to ``band_hz``."""
    if not (isinstance(band_hz, (int, float)) and math.isfinite(band_hz) and band_hz > 0):
        raise EvaluationError(f"band must be a positive frequency in Hz, got {band_hz!r}")
    if points < 2:
        raise EvaluationError("a frequency grid needs at least two points")
    lo = band_hz / 500.0 if f_min is None else float(f_min)
    if not (0 < lo < band_hz):
        raise EvaluationError(f"band start must be between 0 and {band_hz:g} Hz, got {lo!r}")
    return np.linspace(lo, band_hz, int(points))


def response_curves(f_hz, h) -> dict:
    """Magnitude, unwrapped phase (deg) and time lag -phase/w (ms) of a response."""
    f = np.asarray(f_hz, dtype=float)
    h = np.asarray(h, dtype=complex)
    phase = np.unwrap(np.angle(h))
    return {"f_hz": f, "response": h, "magnitude": np.abs(h), "phase_deg": np.degrees(phase),
            "lag_ms": -1000.0 * phase / (2 * np.pi * f)}


def controller_response(ff, f_hz) -> dict:
    """The discrete controller and its continuous target at ``f_hz``."""
    if ff.target_num is None:
        raise EvaluationError(f"design {ff.name} has no continuous target to compare with")
    return {"discrete": response_curves(f_hz, ff.freqresp(f_hz)),
            "target": response_curves(f_hz, ff.target_freqresp(f_hz))}


def loop_response(ff, plant=None, f_hz=None, hold: str = "zoh") -> dict:
    """Controller x sampled plant at ``f_hz`` (ideal: 1). ``ff=None``: the plant alone."""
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
    """Largest magnitude, phase and time-lag errors of ``h`` against ``h_ref`` in the band."""
    f = np.asarray(f_hz, dtype=float)
    if np.any(f <= 0):
        raise EvaluationError("figures of merit need frequencies above 0 Hz (time lag)")
    ratio = np.asarray(h, dtype=complex) / np.asarray(h_ref, dtype=complex)
    phase = np.angle(ratio)                      # wrapped to (-pi, pi]
    lag = -phase / (2 * np.pi * f)
    mag_db = 20 * np.log10(np.abs(ratio))
    i_mag = int(np.argmax(np.abs(np.abs(ratio) - 1)))
    i_ph = int(np.argmax(np.abs(phase)))
    i_lag = int(np.argmax(np.abs(lag)))
    return {"band_hz": [float(f[0]), float(f[-1])],
            "max_mag_error": float(np.abs(ratio[i_mag]) - 1), "at_hz_mag": float(f[i_mag]),
            "max_mag_error_db": float(mag_db[int(np.argmax(np.abs(mag_db)))]),
            "max_phase_error_deg": float(np.degrees(phase[i_ph])), "at_hz_phase": float(f[i_ph]),
            "max_lag_error_ms": float(1000 * lag[i_lag]), "at_hz_lag": float(f[i_lag])}


def evaluate_design(ff, band_hz: float = 50.0, plant=None, hold: str = "zoh",
                    points: int = 500) -> dict:
    """Figures of merit of one design: controller vs target and loop vs 1."""
    f = frequency_grid(band_hz, points)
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


def evaluate_designs(designs, band_hz: float = 50.0, plant=None, hold: str = "zoh",
                     points: int = 500) -> list:
    """:func:`evaluate_design` for several designs (e.g. one method at several fs, Fig. 6)."""
    return [evaluate_design(d, band_hz, plant, hold, points) for d in designs]


# -- plots --------------------------------------------------------------------------------
def agg_pyplot():
    """matplotlib.pyplot on the Agg backend, imported only when something is plotted."""
    # matplotlib.pyplot costs about 0.4 s to import and only plots need it
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _label(ff) -> str:
    return f"{ff.name} ({ff.method}, {ff.fs:g} Hz)"


def _three_panels(title):
    plt = agg_pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 8.0), sharex=True)
    axes[0].set_ylabel("magnitude")
    axes[1].set_ylabel("phase (deg)")
    axes[2].set_ylabel("time lag (ms)")
    axes[2].set_xlabel("frequency (Hz)")
    fig.suptitle(title)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return plt, fig, axes


def _draw(axes, curves, label, style="-"):
    axes[0].plot(curves["f_hz"], curves["magnitude"], style, label=label)
    axes[1].plot(curves["f_hz"], curves["phase_deg"], style, label=label)
    axes[2].plot(curves["f_hz"], curves["lag_ms"], style, label=label)


def _save(plt, fig, axes, path):
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    path = Path(path)
    try:
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise EvaluationError(f"cannot write plot {str(path)!r}: {exc.strerror}") from None
    finally:
        plt.close(fig)
    return path


def plot_controllers(designs, path, band_hz: float = 50.0, points: int = 500,
                     title: str = "Feedforward controller vs continuous inverse"):
    """PNG: each discrete controller and its continuous target (Figs. 5 and 6)."""
    designs = list(designs)
    f = frequency_grid(band_hz, points)
    plt, fig, axes = _three_panels(title)
    drawn = set()
    for ff in designs:
        curves = controller_response(ff, f)
        key = (ff.target_num, ff.target_den)
        if key not in drawn:
            model = ff.plant.name if ff.plant else ""
            _draw(axes, curves["target"], f"continuous target ({model})", "k--")
            drawn.add(key)
        _draw(axes, curves["discrete"], _label(ff))
    return _save(plt, fig, axes, path)


def plot_loops(designs, path, plant=None, band_hz: float = 50.0, hold: str = "zoh",
               points: int = 500, title: str | None = None):
    """PNG: controller x sampled plant against the ideal 1 (Figs. 9 and 10, virtually)."""
    designs = list(designs)
    f = frequency_grid(band_hz, points)
    name = getattr(plant, "name", None) or (designs[0].plant.name if designs[0].plant else "")
    plt, fig, axes = _three_panels(title or f"Controller x plant {name} ({hold} hold) vs ideal 1")
    _draw(axes, response_curves(f, np.ones(len(f))), "ideal", "k--")
    for ff in designs:
        _draw(axes, loop_response(ff, plant, f, hold), _label(ff))
    return _save(plt, fig, axes, path)
