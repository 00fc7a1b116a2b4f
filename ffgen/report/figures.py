"""Figures of the evaluation report that :mod:`ffgen.analysis.freqeval` does not draw: the
tracking response with LQG feedback and the time history during the current pulse.

matplotlib is loaded (Agg backend) only when a figure is drawn, through
:func:`ffgen.analysis.freqeval.agg_pyplot`.
"""

from __future__ import annotations

from ffgen.analysis.freqeval import agg_pyplot, frequency_grid, response_curves
from ffgen.analysis.plant_sampling import sampled_freqresp
from ffgen.analysis.signals import blwn
from ffgen.analysis.simulate import simulate_tracking

__all__ = ["plot_lqg_tracking", "plot_pulse_history"]


def plot_lqg_tracking(lqg, ff, plants, band_hz: float, path) -> None:
    """PNG: tracking response y/r (magnitude, time lag) of ``ff`` on each plant (ZOH), with
    and without the LQG feedback ``lqg``, from 0 to ``band_hz``."""
    plt = agg_pyplot()
    f = frequency_grid(band_hz, 400)
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True)
    for plant in plants:
        alone = response_curves(f, ff.freqresp(f) * sampled_freqresp(plant, ff.fs, f))
        both = response_curves(f, lqg.tracking_response(ff, plant, f))
        line, = axes[0].plot(f, alone["magnitude"], "--", label=f"{plant.name} FF only")
        axes[0].plot(f, both["magnitude"], color=line.get_color(), label=f"{plant.name} FF + LQG")
        axes[1].plot(f, alone["lag_ms"], "--", color=line.get_color())
        axes[1].plot(f, both["lag_ms"], color=line.get_color())
    axes[0].axhline(1.0, color="k", lw=0.8)
    axes[0].set_ylabel("magnitude y/r")
    axes[1].set_ylabel("time lag (ms)")
    axes[1].set_xlabel("frequency (Hz)")
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{ff.name} with and without LQG feedback")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_pulse_history(cond, ff, lqg, settings, path) -> None:
    """PNG: 4 s of tracking during the current pulse of ``cond`` (Fig. 11, virtually), with
    and without the LQG feedback: displacements, errors and the active plant."""
    plt = agg_pyplot()
    ref = blwn(settings.bands[0], settings.rms_m, settings.seconds, settings.seed, settings.fs)
    alone = simulate_tracking(ff, cond.plant, ref, settings.fs, pulse=cond.pulse)
    both = simulate_tracking(ff, cond.plant, ref, settings.fs, pulse=cond.pulse, feedback=lqg,
                             noise_std=settings.noise_std, seed=settings.seed)
    window = (alone.t >= 4.0) & (alone.t < 8.0)
    t = alone.t[window]
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True)
    axes[0].plot(t, 1e3 * alone.desired[window], "k", label="desired")
    axes[0].plot(t, 1e3 * alone.measured[window], label="FF only")
    axes[0].plot(t, 1e3 * both.measured[window], label="FF + LQG")
    axes[0].set_ylabel("displacement (mm)")
    axes[1].plot(t, 1e6 * alone.error[window], label="FF only")
    axes[1].plot(t, 1e6 * both.error[window], label="FF + LQG")
    high = alone.plant_index[window] * 1.0
    ax2 = axes[1].twinx()
    ax2.fill_between(t, 0, high, color="0.85", step="post", lw=0, zorder=0)
    ax2.set_ylim(0.0, 1.0)
    ax2.set_yticks([])
    axes[1].set_zorder(ax2.get_zorder() + 1)
    axes[1].patch.set_visible(False)
    axes[1].set_ylabel("error (um); grey: pulse plant")
    axes[1].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{ff.name}, {cond.label}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
