"""Figures of the evaluation report that :mod:`ffgen.analysis.freqeval` does not draw: the
tracking response with LQG feedback and the time history during the current pulse.

Format, dpi and axes style come from :class:`ffgen.plotting.PlotOptions`; every trace
has its own line style and marker and is drawn over the reference, so none hides another.
matplotlib is loaded only when a figure is drawn.
"""

from __future__ import annotations

import numpy as np

from ffgen.analysis.freqeval import frequency_grid, response_curves
from ffgen.analysis.plant_sampling import sampled_freqresp
from ffgen.analysis.signals import blwn
from ffgen.analysis.simulate import simulate_tracking
from ffgen.errors import EvaluationError
from ffgen.plotting import (
    REFERENCE_STYLE,
    PlotOptions,
    frequency_axis,
    magnitude,
    new_figure,
    save_figure,
    trace_style,
)

__all__ = ["plot_lqg_tracking", "plot_pulse_history", "PULSE_WINDOW_S"]

#: The stretch of the pulse time history shown (s).
PULSE_WINDOW_S = (4.0, 8.0)


def plot_lqg_tracking(
    lqg, ff, plants, band_hz: float, path, options: PlotOptions | None = None
) -> None:
    """Figure: tracking response y/r (magnitude, time lag) of ``ff`` on each plant (ZOH), with
    and without the LQG feedback ``lqg``, from 0 to ``band_hz``.

    Parameters
    ----------
    lqg : LQGController
        The LQG feedback.
    ff : DiscreteFeedforward
        The feedforward controller.
    plants : sequence of Plant
        The plants the loop is evaluated on.
    band_hz : float
        Upper edge of the frequency axis in Hz.
    path : str or os.PathLike
        The figure file.
    options : PlotOptions, optional
        Format, dpi and axes style.
    """
    options = options or PlotOptions()
    f = frequency_grid(band_hz, 400)
    fig, axes = new_figure(2, 6.0)
    axes[0].plot(f, magnitude(np.ones(len(f)), options), label="ideal", **REFERENCE_STYLE)
    for i, plant in enumerate(plants):
        alone = response_curves(f, ff.freqresp(f) * sampled_freqresp(plant, ff.fs, f))
        both = response_curves(f, lqg.tracking_response(ff, plant, f))
        plain, fed = trace_style(2 * i), trace_style(2 * i + 1)
        (line,) = axes[0].plot(
            f, magnitude(alone["response"], options), label=f"{plant.name} FF only", **plain
        )
        fed["color"] = plain["color"] = line.get_color()
        axes[0].plot(f, magnitude(both["response"], options), label=f"{plant.name} FF + LQG", **fed)
        axes[1].plot(f, alone["lag_ms"], **plain)
        axes[1].plot(f, both["lag_ms"], **fed)
    frequency_axis(axes, options, "magnitude y/r")
    axes[1].set_ylabel("time lag (ms)")
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{ff.name} with and without LQG feedback")
    fig.tight_layout()
    save_figure(fig, path, options, EvaluationError)


def plot_pulse_history(
    cond, ff, lqg, settings, path, options: PlotOptions | None = None, progress: bool = False
) -> None:
    """Figure: 4 s of tracking during the current pulse of ``cond`` (Fig. 11, virtually), with
    and without the LQG feedback: displacements, errors (µm) and the active plant.

    Only the first ``PULSE_WINDOW_S[1]`` seconds are simulated: the loop is causal, so the
    window is the same as in a run of the whole record.

    Parameters
    ----------
    cond : Condition
        The pulsed condition.
    ff : DiscreteFeedforward
        The feedforward controller.
    lqg : LQGController
        The LQG feedback.
    settings : TableSettings
        The reference signal's settings.
    path : str or os.PathLike
        The figure file.
    options : PlotOptions, optional
        Format, dpi and axes style.
    progress : bool
        Draw progress bars.
    """
    options = options or PlotOptions()
    ref = blwn(settings.bands[0], settings.rms_m, settings.seconds, settings.seed, settings.fs)
    ref = ref[: int(round(PULSE_WINDOW_S[1] * settings.fs))]
    alone = simulate_tracking(ff, cond.plant, ref, settings.fs, pulse=cond.pulse, progress=progress)
    both = simulate_tracking(
        ff,
        cond.plant,
        ref,
        settings.fs,
        pulse=cond.pulse,
        feedback=lqg,
        noise_std=settings.noise_std,
        seed=settings.seed,
        progress=progress,
    )
    window = (alone.t >= PULSE_WINDOW_S[0]) & (alone.t < PULSE_WINDOW_S[1])
    t = alone.t[window]
    fig, axes = new_figure(2, 6.0)
    axes[0].plot(t, 1e3 * alone.desired[window], label="desired", **REFERENCE_STYLE)
    for i, (run, label) in enumerate(((alone, "FF only"), (both, "FF + LQG"))):
        style = {**trace_style(i), "markevery": (0.02 * i, 0.1)}
        axes[0].plot(t, 1e3 * run.measured[window], label=label, **style)
        axes[1].plot(t, 1e6 * run.error[window], label=label, **style)
    axes[0].set_ylabel("displacement (mm)")
    high = alone.plant_index[window] * 1.0
    ax2 = axes[1].twinx()
    ax2.fill_between(t, 0, high, color="0.85", step="post", lw=0, zorder=0)
    ax2.set_ylim(0.0, 1.0)
    ax2.set_yticks([])
    axes[1].set_zorder(ax2.get_zorder() + 1)
    axes[1].patch.set_visible(False)
    axes[1].set_ylabel("error (µm); grey: pulse plant")
    axes[1].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{ff.name}, {cond.label}")
    fig.tight_layout()
    save_figure(fig, path, options, EvaluationError)
