"""How every ffgen figure is drawn and written: format, resolution, axes, line styles.

One implementation shared by the Fig. 8 style identification figure (:mod:`ffgen.identify.plot`),
the frequency plots (:mod:`ffgen.analysis.freqeval`) and the report's figures
(:mod:`ffgen.report`); a layer of its own beside :mod:`ffgen.derive`, above the files it writes.

* :class:`PlotOptions` -- file format (png, svg, pdf), resolution (dpi) and axes style:
  ``"paper"`` (linear magnitude over linear frequency, as the paper's figures) or ``"bode"``
  (magnitude in dB over logarithmic frequency).
* :func:`new_figure` -- a matplotlib Figure of stacked panels, without pyplot's global state.
* :func:`trace_style` / :data:`REFERENCE_STYLE` -- every trace has its own line style and
  marker, and a reference curve (target, ideal 1, model) is drawn wide and pale underneath, so
  no trace hides another even where they coincide.
* :func:`magnitude` / :func:`frequency_axis` -- magnitude values, labels and axis scale of the
  chosen style.
* :func:`adaptive_figure` -- a tracking error over time and, for an adaptive feedforward,
  theta_k / theta_k0 of every term beneath it.
* :func:`figure_bytes` / :func:`save_figure` -- the encoded figure without timestamps (the same
  bytes on every run), written atomically.

matplotlib (about 0.3 s to import) is loaded only when a figure is drawn.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffgen.errors import EvaluationError
from ffgen.files.atomic import write_atomic

__all__ = [
    "PlotOptions",
    "PLOT_FORMATS",
    "PLOT_STYLES",
    "DEFAULT_DPI",
    "MAX_DPI",
    "MIN_DPI",
    "REFERENCE_STYLE",
    "new_figure",
    "trace_style",
    "magnitude",
    "frequency_axis",
    "figure_bytes",
    "save_figure",
    "adaptive_figure",
]

PLOT_FORMATS = ("png", "svg", "pdf")
PLOT_STYLES = ("paper", "bode")
DEFAULT_DPI = 120
#: Resolution bounds: at 600 dpi a 7 x 8.5 in figure is 4200 x 5100 pixels (86 MB of RGBA).
MIN_DPI, MAX_DPI = 30, 600

_LINES = ("-", "--", "-.", ":")
_MARKERS = ("o", "s", "^", "D", "v", "P")
#: A reference curve: wide, pale and underneath the traces drawn over it.
REFERENCE_STYLE = {"color": "0.6", "linewidth": 3.2, "linestyle": "-", "zorder": 1}
# what each format would otherwise stamp with the date or the library version
_METADATA = {
    "png": {"Software": None},
    "svg": {"Date": None, "Creator": None},
    "pdf": {"CreationDate": None, "Creator": None, "Producer": None},
}


@dataclass(frozen=True)
class PlotOptions:
    """How figures are written.

    Attributes
    ----------
    format : {"png", "svg", "pdf"}
    dpi : int
        Resolution of raster output (and of raster parts of vector output),
        ``MIN_DPI..MAX_DPI``.
    style : {"paper", "bode"}
        "paper": linear magnitude over linear frequency; "bode": dB over log frequency.

    Raises
    ------
    EvaluationError
        An unknown format or style, or a dpi out of range.
    """

    format: str = "png"
    dpi: int = DEFAULT_DPI
    style: str = "paper"

    def __post_init__(self):
        if self.format not in PLOT_FORMATS:
            raise EvaluationError(
                f"plot format {self.format!r} is not one of {', '.join(PLOT_FORMATS)}"
            )
        if self.style not in PLOT_STYLES:
            raise EvaluationError(
                f"plot style {self.style!r} is not one of {', '.join(PLOT_STYLES)}"
            )
        if (
            isinstance(self.dpi, bool)
            or not isinstance(self.dpi, (int, np.integer))
            or not MIN_DPI <= self.dpi <= MAX_DPI
        ):
            raise EvaluationError(
                f"dpi must be an integer in {MIN_DPI}..{MAX_DPI}, got {self.dpi!r}"
            )

    @property
    def suffix(self) -> str:
        """File name suffix of the format, e.g. ".png"."""
        return "." + self.format

    @classmethod
    def for_path(
        cls, path, fmt: str | None = None, dpi: int | None = None, style: str | None = None
    ) -> PlotOptions:
        """Options for a file ``path``: the format is ``fmt`` or, without it, the path's
        suffix (png when it names none); a suffix naming another format is refused."""
        suffix = Path(path).suffix.lower().lstrip(".")
        if fmt is None:
            fmt = suffix if suffix in PLOT_FORMATS else "png"
        elif suffix in PLOT_FORMATS and suffix != fmt:
            raise EvaluationError(
                f"plot file {str(path)!r} names a .{suffix} file but the plot format is {fmt}"
            )
        return cls(fmt, DEFAULT_DPI if dpi is None else dpi, style or "paper")


def new_figure(rows: int, height: float, width: float = 7.0):
    """``(figure, axes)``: a matplotlib Figure with ``rows`` panels sharing the x axis.

    Parameters
    ----------
    rows : int
        Number of panels, one above the other.
    height, width : float
        Figure size in inches.
    """
    # matplotlib costs about 0.3 s to import: only a figure needs it
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def trace_style(index: int) -> dict:
    """Line style, marker and z-order of the ``index``-th trace: no two neighbours alike, and
    each trace's markers offset from the others' so they do not sit on top of each other.

    Parameters
    ----------
    index : int
        The trace's position among those drawn on the same axes.
    """
    return {
        "linestyle": _LINES[index % len(_LINES)],
        "marker": _MARKERS[index % len(_MARKERS)],
        "markersize": 4,
        "markevery": (0.03 * (index % 4), 0.12),
        "linewidth": 1.4,
        "zorder": 3 + index,
    }


def magnitude(values, options: PlotOptions):
    """``|values|`` for the paper style, ``20 log10 |values|`` (dB) for the Bode style.

    Parameters
    ----------
    values : array_like
        Complex responses.
    options : PlotOptions
        The figure options (their ``style``).
    """
    mag = np.abs(np.asarray(values))
    if options.style == "bode":
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(mag)
    return mag


def frequency_axis(axes, options: PlotOptions, what: str = "magnitude") -> None:
    """Label the magnitude panel ``axes[0]`` and the frequency axis of the last panel in the
    chosen style (logarithmic frequency for the Bode style).

    Parameters
    ----------
    axes : sequence of matplotlib Axes
        The panels, magnitude first.
    options : PlotOptions
        The figure options (their ``style``).
    what : str
        Label of the magnitude panel.
    """
    axes[0].set_ylabel(f"{what} (dB)" if options.style == "bode" else what)
    axes[-1].set_xlabel("frequency (Hz)")
    if options.style == "bode":
        for ax in axes:
            ax.set_xscale("log")


def figure_bytes(fig, options: PlotOptions) -> bytes:
    """The figure encoded in ``options.format`` at ``options.dpi``, without the timestamps and
    versions the formats would embed, so the same figure gives the same bytes.

    Parameters
    ----------
    fig : matplotlib Figure
        The figure.
    options : PlotOptions
        Format and dpi.
    """
    # matplotlib costs about 0.3 s to import: only a figure needs it
    import matplotlib

    buffer = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "ffgen"}):
        fig.savefig(
            buffer, format=options.format, dpi=options.dpi, metadata=_METADATA[options.format]
        )
    return buffer.getvalue()


def save_figure(fig, path, options: PlotOptions, error: type[Exception] = EvaluationError):
    """Write the figure to ``path`` atomically (:func:`ffgen.files.atomic.write_atomic`);
    returns the path.

    Parameters
    ----------
    fig : matplotlib Figure
        The figure.
    path : str or os.PathLike
        The file to write (its folder must exist).
    options : PlotOptions
        Format and dpi.
    error : exception type
        Raised with the reason when the folder is missing or the write fails.
    """
    path = Path(path)
    if not path.parent.is_dir():  # before drawing anything
        raise error(f"cannot write {str(path)!r}: folder {str(path.parent)!r} does not exist")
    write_atomic(path, figure_bytes(fig, options), error=error)
    return path


def adaptive_figure(t, error, desired, theta=None, theta0=None):
    """The tracking error (% of the desired signal's peak) over time; with ``theta`` (n x
    terms) and ``theta0`` a second panel of theta_k / theta_k0 beside it.

    Parameters
    ----------
    t : array_like
        Time in s.
    error : array_like
        Tracking error (desired - measured), in m.
    desired : array_like
        The desired displacement (its peak scales the error to %).
    theta, theta0 : array_like, optional
        The adapted coefficients over time (n x terms) and their design values.
    """
    t, error = np.asarray(t, float), np.asarray(error, float)
    peak = float(np.max(np.abs(desired))) or 1.0
    rows = 1 if theta is None else 2
    fig, axes = new_figure(rows, 2.6 * rows + 0.6)
    axes[0].plot(t, 100.0 * error / peak, linewidth=0.7)
    axes[0].set_ylabel("error (% of peak)")
    if theta is not None:
        theta = np.asarray(theta, float)
        for k in range(theta.shape[1]):
            style = {**trace_style(k), "marker": None}
            axes[1].plot(t, theta[:, k] / theta0[k], label=f"$\\theta_{k}$", **style)
        axes[1].set_ylabel(r"$\theta_k / \theta_{k,0}$")
        axes[1].legend(loc="upper right", fontsize=8, ncol=theta.shape[1])
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    return fig
