"""A Fig. 8 style figure of identified models: magnitude, phase, time lag and coherence.

Written as PNG, SVG or PDF, on the paper's linear axes or Bode-style (dB over log frequency)
(:class:`ffgen.plotting.PlotOptions`). matplotlib (Agg) is imported only when a
figure is drawn.
"""

from __future__ import annotations

import numpy as np

from ffgen.errors import IdentificationError
from ffgen.identify.frf import response_time_lag
from ffgen.identify.identification import IdentificationResult
from ffgen.plotting import (
    PlotOptions,
    figure_bytes,
    frequency_axis,
    magnitude,
    new_figure,
    save_figure,
    trace_style,
)

__all__ = ["plot_identification"]

# the identified model over each measured trace: thin, dark, dashed and on top
_MODEL_STYLE = {"color": "k", "linestyle": (0, (5, 2)), "linewidth": 1.0, "zorder": 20}


def plot_identification(
    results, path=None, f_max: float | None = None, options: PlotOptions | None = None
):
    """Fig. 8 style figure: magnitude, phase, time lag and coherence, measured (one line style
    and marker per record) and identified model (dashed black, drawn on top) for each result.

    Parameters
    ----------
    results : IdentificationResult or sequence of them
    path : str or Path, optional
        File to write (atomically); when None the encoded bytes are returned.
    f_max : float, optional
        Upper frequency of the plot (default 1.25 times the largest band edge, at most
        Nyquist).
    options : PlotOptions, optional
        Format, dpi and axes style (default: PNG at 120 dpi on the paper's linear axes).

    Returns
    -------
    bytes or None
    """
    options = options or PlotOptions()
    if isinstance(results, IdentificationResult):
        results = [results]
    results = list(results)
    if not results:
        raise IdentificationError("nothing to plot")
    if f_max is None:
        f_max = min(max(r.band[1] for r in results) * 1.25, min(r.frf.fs for r in results) / 2)
    fig, axes = new_figure(4, 8.5)
    for i, r in enumerate(results):
        sel = (r.frf.f > 0) & (r.frf.f <= f_max)
        f = r.frf.f[sel]
        Gm = r.plant.freqresp(f)
        H = r.frf.H[sel]
        style = trace_style(i)
        (line,) = axes[0].plot(f, magnitude(H, options), label=f"{r.frf.label} measured", **style)
        axes[0].plot(f, magnitude(Gm, options), **_MODEL_STYLE)
        style["color"] = line.get_color()
        axes[1].plot(f, np.degrees(np.unwrap(np.angle(H))), **style)
        axes[1].plot(f, np.degrees(np.unwrap(np.angle(Gm))), **_MODEL_STYLE)
        axes[2].plot(f, 1e3 * response_time_lag(f, H), **style)
        axes[2].plot(f, 1e3 * response_time_lag(f, Gm), **_MODEL_STYLE)
        axes[3].plot(f, r.frf.coherence[sel], **style)
    axes[0].plot([], [], label="identified models", **_MODEL_STYLE)
    frequency_axis(axes, options)
    axes[1].set_ylabel("phase (deg)")
    axes[2].set_ylabel("time lag (ms)")
    axes[3].set_ylabel("coherence")
    axes[3].set_ylim(0, 1.05)
    f_min = min(float(r.frf.f[1]) for r in results) if options.style == "bode" else 0.0
    axes[3].set_xlim(f_min, f_max)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        for r in results[:1]:
            ax.axvspan(max(r.band[0], f_min), r.band[1], color="0.93", zorder=0)
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle("Measured displacement transfer functions and identified models")
    fig.tight_layout()
    if path is None:
        return figure_bytes(fig, options)
    save_figure(fig, path, options, IdentificationError)
    return None
