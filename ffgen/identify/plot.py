"""A Fig. 8 style figure of identified models: magnitude, phase, time lag and coherence.

matplotlib (Agg) is imported only when a figure is drawn.
"""

from __future__ import annotations

import io

import numpy as np

from ffgen.errors import IdentificationError
from ffgen.files.atomic import write_atomic
from ffgen.identify.frf import response_time_lag
from ffgen.identify.identification import IdentificationResult

__all__ = ["plot_identification"]


def plot_identification(results, path=None, f_max: float | None = None):
    """Fig. 8 style figure: magnitude, phase, time lag and coherence, measured (solid) and
    identified model (dashed black) for each result.

    Parameters
    ----------
    results : IdentificationResult or sequence of them
    path : str or Path, optional
        PNG file to write (atomically); when None the PNG bytes are returned.
    f_max : float, optional
        Upper frequency of the plot (default 1.25 times the largest band edge, at most
        Nyquist).

    Returns
    -------
    bytes or None
    """
    # matplotlib costs about 0.3 s to import: only a figure needs it
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    if isinstance(results, IdentificationResult):
        results = [results]
    results = list(results)
    if not results:
        raise IdentificationError("nothing to plot")
    if f_max is None:
        f_max = min(max(r.band[1] for r in results) * 1.25, min(r.frf.fs for r in results) / 2)
    fig = Figure(figsize=(7.0, 8.5))
    axes = fig.subplots(4, 1, sharex=True)
    for r in results:
        sel = (r.frf.f > 0) & (r.frf.f <= f_max)
        f = r.frf.f[sel]
        Gm = r.plant.freqresp(f)
        H = r.frf.H[sel]
        line, = axes[0].plot(f, np.abs(H), lw=1.2, label=f"{r.frf.label} measured")
        axes[0].plot(f, np.abs(Gm), "k--", lw=1.0)
        axes[1].plot(f, np.degrees(np.unwrap(np.angle(H))), lw=1.2, color=line.get_color())
        axes[1].plot(f, np.degrees(np.unwrap(np.angle(Gm))), "k--", lw=1.0)
        axes[2].plot(f, 1e3 * response_time_lag(f, H), lw=1.2, color=line.get_color())
        axes[2].plot(f, 1e3 * response_time_lag(f, Gm), "k--", lw=1.0)
        axes[3].plot(f, r.frf.coherence[sel], lw=1.2, color=line.get_color())
    axes[0].plot([], [], "k--", lw=1.0, label="identified models")
    axes[0].set_ylabel("magnitude")
    axes[1].set_ylabel("phase (deg)")
    axes[2].set_ylabel("time lag (ms)")
    axes[3].set_ylabel("coherence")
    axes[3].set_ylim(0, 1.05)
    axes[3].set_xlabel("frequency (Hz)")
    axes[3].set_xlim(0, f_max)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        for r in results[:1]:
            ax.axvspan(r.band[0], r.band[1], color="0.9", zorder=0)
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle("Measured displacement transfer functions and identified models")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, metadata={"Software": None})
    data = buf.getvalue()
    if path is None:
        return data
    write_atomic(path, data, error=IdentificationError)
    return None
