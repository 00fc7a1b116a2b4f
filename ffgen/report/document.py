"""Evaluation report of a design: Markdown with frequency plots and a virtual Table 3.

``write_report(setup, out_dir)`` writes ``out_dir/report.md`` and the figures it links (PNG,
SVG or PDF, on the paper's linear axes or Bode-style: ``plots``, a
:class:`~ffgen.plotting.PlotOptions`):

* the design (plant, sampling, method) and its coefficient table (:mod:`ffgen.report.tables`);
* frequency plots (:mod:`ffgen.analysis.freqeval`): the discrete controllers against the
  continuous inverse, controller x sampled plant against the ideal 1 for every plant, and the
  tracking response with LQG feedback (:mod:`ffgen.report.figures`);
* a **virtual Table 3** (:mod:`ffgen.report.virtual_table3`): RMS tracking error (Eq. 41,
  percent) of virtual tracking tests for rows none / CDM / BDM / fitted / with LQG, columns
  0-5 Hz and 0-15 Hz band-limited white noise, for each plant and the current pulse;
* a time history during the pulse (Fig. 11, virtually).

A :class:`ReportSetup` says what to evaluate: the design, the model the table's controllers
are designed on, the conditions and the
:class:`~ffgen.report.virtual_table3.TableSettings`. ``write_report(None, out_dir)``
reproduces the paper's setting (:func:`paper_setup`, Section 5.2). A design file and its
``[report]`` table become a setup in :func:`ffgen.config.report_table.report_setup`.

The folder is written atomically (:mod:`ffgen.files.folder`): everything goes to a
temporary sibling folder that is renamed into place at the end; on any error nothing is left
behind.

Before anything is computed the work is estimated: a BLWN longer than
:data:`ffgen.analysis.signals.MAX_SAMPLES`, or more than :data:`MAX_REPORT_SAMPLES` simulated
samples over all the report's simulations, is refused with the largest ``seconds`` that fits.
The computation runs with one BLAS thread (threadpoolctl), so the figures do not depend on the
machine; ``progress=True`` shows a progress bar on stderr.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path

from threadpoolctl import threadpool_limits

from ffgen.analysis.freqeval import evaluate_design, plot_controllers, plot_loops
from ffgen.analysis.signals import check_length
from ffgen.defaults import defaults
from ffgen.derive.design import design
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.plant import Plant
from ffgen.errors import EvaluationError, FFGenError
from ffgen.files.folder import check_report_folder, staged_folder
from ffgen.plotting import PlotOptions
from ffgen.report.figures import plot_lqg_tracking, plot_pulse_history
from ffgen.report.tables import coefficient_table
from ffgen.report.virtual_table3 import (
    DesignCache,
    Table3,
    TableSettings,
    band_label,
    hold_delay_floor_percent,
    lqg_ratios,
    paper_conditions,
    simulations,
    table3_markdown,
    virtual_table3,
)

__all__ = ["ReportSetup", "paper_setup", "write_report", "MAX_REPORT_SAMPLES"]

#: Most samples simulated over all of a report's tracking simulations (about 40 of them):
#: 4e8, about 20 minutes of work at 2.5 us a sample (bench/bench_table3.py); the paper's
#: setting (30 s at 2 kHz) simulates 2.5e6.
MAX_REPORT_SAMPLES = 400_000_000


@dataclass(frozen=True)
class ReportSetup:
    """What a report evaluates.

    Attributes
    ----------
    design : DiscreteFeedforward
        The design the report is about (its coefficient table, the first controller plotted).
    model : Plant
        The model the table's controllers and the LQG are designed on.
    conditions : tuple of Condition
        Specimen conditions of the virtual Table 3 (:mod:`ffgen.report.virtual_table3`).
    settings : TableSettings
        Sampling rate, BLWN, LQG weights and stencil settings.
    title : str
        Heading of the report.
    paper : bool
        Print the paper's measured Table 3 beside the virtual one.
    """

    design: DiscreteFeedforward
    model: Plant
    conditions: tuple
    settings: TableSettings
    title: str
    paper: bool = False


def paper_setup() -> ReportSetup:
    """The paper's setting (Section 5.2): avgA BDM at 2000 Hz; the pulse, 0.0 A and 2.5 A."""
    settings = TableSettings()
    model = Plant.builtin("avgA")
    main = design(
        model,
        settings.fs,
        method="bdm",
        accuracy=settings.accuracy,
        discretization=settings.discretization,
    )
    return ReportSetup(
        main,
        model,
        tuple(paper_conditions()),
        settings,
        "the paper's setting (Section 5.2)",
        paper=True,
    )


def write_report(
    setup: ReportSetup | None,
    out_dir,
    *,
    force: bool = False,
    seconds: float | None = None,
    plots: PlotOptions | None = None,
    progress: bool = False,
) -> dict:
    """Write the report folder; returns {"report": path, "files": [...], "table": [...], ...}.

    Parameters
    ----------
    setup : ReportSetup or None
        What to evaluate; None reproduces the paper's setting (:func:`paper_setup`).
    out_dir : path
        Folder to create. An existing non-empty folder is refused unless ``force``.
    force : bool
        Replace an existing folder's content.
    seconds : float, optional
        Override the BLWN duration (e.g. for quick tests).
    plots : PlotOptions, optional
        Format, dpi and axes style of the figures (default PNG, 120 dpi, the paper's axes).
    progress : bool
        Show a progress bar on stderr (:func:`ffgen.progress.progress`).

    Raises
    ------
    EvaluationError
        Existing folder without ``force``, unwritable location, work beyond the limits
        (module docstring), or a failed evaluation.
    """
    start = time.perf_counter()
    out_dir = Path(out_dir)
    plots = plots or PlotOptions()
    check_report_folder(out_dir, force)
    if setup is None:
        setup = paper_setup()
    settings = setup.settings
    if seconds is not None:
        if not (math.isfinite(seconds) and seconds > 0):
            raise EvaluationError(f"seconds must be positive, got {seconds!r}")
        settings = dataclasses.replace(settings, seconds=float(seconds))
    _check_work(setup, settings)
    # small matrices throughout: one BLAS thread, the same report on every machine
    with threadpool_limits(limits=1, user_api="blas"), staged_folder(out_dir) as folder:
        table, files = _build(setup, settings, folder, plots, progress)
    return {
        "report": str(out_dir / "report.md"),
        "files": sorted(files),
        "seconds_wall": time.perf_counter() - start,
        "table": [
            {k: r[k] for k in ("condition", "row", "controller", "lqg", "paper_key", "rms")}
            for r in table.rows
        ],
        "lqg_ratios": [
            {"condition": c, "band": list(settings.bands[k]), "ratio": q}
            for c, k, q in lqg_ratios(table)
        ],
        "notes": table.notes,
    }


def _check_work(setup: ReportSetup, settings: TableSettings) -> None:
    """Refuse a report whose simulations cannot fit in memory or finish in reasonable time."""
    n = round(settings.seconds * settings.fs)
    remedy = "lower --seconds (or [report] seconds)"
    check_length(n, settings.fs, f"a report BLWN of {settings.seconds:g} s", remedy)
    runs = simulations(setup.conditions, setup.model, settings, extra=setup.design) + 2
    if runs * n > MAX_REPORT_SAMPLES:
        most = MAX_REPORT_SAMPLES / runs / settings.fs
        raise EvaluationError(
            f"the report runs {runs} simulations of {n:.3g} samples "
            f"({runs * n:.3g} in all), more than the {MAX_REPORT_SAMPLES:.3g} "
            f"ffgen simulates for one report; {remedy} to at most {most:.0f} s"
        )


def _build(
    setup: ReportSetup, settings: TableSettings, folder: Path, plots: PlotOptions, progress: bool
):
    """Compute everything and write report.md + figures into ``folder``."""
    main, model, conditions, paper = setup.design, setup.model, setup.conditions, setup.paper
    fs = settings.fs
    designs = DesignCache(settings)
    try:
        plain = designs.get(model, "bdm")
        plain = (plain.b, plain.a) == (main.b, main.a)
    except FFGenError:
        plain = False
    table = virtual_table3(
        conditions, model, settings, progress=progress, extra=None if plain else main
    )
    ext = plots.suffix
    files = []
    md = [
        f"# ffgen evaluation report: {setup.title}",
        "",
        "Generated by ffgen; virtual tests on the plant models, not measurements.",
        "",
    ]

    # -- the design
    md += [
        "## Design",
        "",
        f"- plant: `{model.describe()}` ({model.source})",
        f"- sampling: fs = {fs:g} Hz",
        f"- method: {main.method}" + (f", accuracy {main.accuracy}" if main.accuracy else ""),
        f"- design name: `{main.name}`",
        "",
        coefficient_table(main, fmt="markdown"),
        "",
    ]

    # -- frequency plots
    ffs = [main]
    for kind in ("bdm", "cdm", "fit"):
        if kind == "fit" and not settings.fit:
            continue
        try:
            ff = designs.get(model, kind)
        except FFGenError:
            continue
        if all(ff.b != other.b or ff.a != other.a for other in ffs):
            ffs.append(ff)
    band = min(defaults["evaluation.band_hz"], fs / 4)
    md += ["## Frequency domain", ""]
    with_target = [ff for ff in ffs if ff.target_num is not None]
    if with_target:
        plot_controllers(with_target, folder / f"controllers{ext}", band_hz=band, options=plots)
        files.append(f"controllers{ext}")
        md += [
            f"Discrete controllers against the continuous inverse of {model.name} (0-{band:g} Hz):",
            "",
            f"![controllers](controllers{ext})",
            "",
        ]
    rates = _rate_designs(model, fs, settings)
    if len(rates) > 1:
        plot_controllers(
            rates,
            folder / f"controllers_fs{ext}",
            band_hz=band,
            title="BDM controllers at several sampling rates (Fig. 6)",
            options=plots,
        )
        files.append(f"controllers_fs{ext}")
        md += [
            "The BDM design at several sampling rates approaches the continuous inverse as fs "
            "grows (Fig. 6):",
            "",
            f"![sampling rates](controllers_fs{ext})",
            "",
        ]
    md += [
        "| Controller | plant | max magnitude error (%) | max phase error (deg) | "
        "max time-lag error (ms) |",
        "|---|---|---|---|---|",
    ]
    plants = _unique([c.plant for c in conditions] + [c.pulse[0] for c in conditions if c.pulse])
    for plant in plants:
        name = f"loop_{_slug(plant.name)}{ext}"
        plot_loops(ffs, folder / name, plant=plant, band_hz=band, options=plots)
        files.append(name)
        for ff in ffs:
            m = evaluate_design(ff, band, plant)["loop"]
            md.append(
                f"| {ff.name} | {plant.name} | {100 * m['max_mag_error']:.2f} | "
                f"{m['max_phase_error_deg']:.2f} | {m['max_lag_error_ms']:.3f} |"
            )
    md += [
        "",
        "Controller x sampled plant (ZOH) against the ideal 1, 0-"
        f"{band:g} Hz: the hold adds half a sample of delay ({500 / fs:.3g} ms) that "
        "the stencil designs do not compensate.",
        "",
    ]
    md += [f"![loop {p.name}](loop_{_slug(p.name)}{ext})" for p in plants] + [""]
    if table.lqg is not None:
        name = f"lqg_tracking{ext}"
        plot_lqg_tracking(table.lqg, designs.get(model, "bdm"), plants, band, folder / name, plots)
        files.append(name)
        md += [
            "## LQG feedback",
            "",
            _lqg_text(table.lqg, plants),
            "",
            f"![LQG tracking response]({name})",
            "",
        ]

    # -- virtual Table 3
    s = settings
    md += [
        "## Virtual Table 3",
        "",
        f"RMS tracking error (Eq. 41, %) of virtual tests: BLWN references of "
        f"{1e3 * s.rms_m:g} mm RMS, {s.seconds:g} s, seed {s.seed}, tapered to start and end "
        f"at rest; plant driven through a zero-order hold at {s.fs:g} Hz; measured sample "
        "compared with the desired one at the same instant"
        + (
            f"; {1e6 * s.noise_std:g} µm RMS noise on the fed-back measurement"
            if s.noise_std
            else ""
        )
        + ".",
        "",
    ]
    md.append(table3_markdown(table, paper=paper))
    if paper:
        md += [
            "The 'paper' columns are the measured values of the paper's Table 3 (MR damper "
            "rig); the virtual figures come from the identified linear models only.",
            "",
        ]
    md += _explanations(table)
    if table.notes:
        md += ["Rows left out:", ""] + [f"- {n}" for n in table.notes] + [""]

    # -- time history during the pulse
    pulsed = [c for c in conditions if c.pulse]
    if pulsed and table.lqg is not None:
        name = f"pulse_time_history{ext}"
        plot_pulse_history(
            pulsed[0],
            designs.get(model, "bdm"),
            table.lqg,
            settings,
            folder / name,
            plots,
            progress,
        )
        files.append(name)
        md += [
            "## Tracking during the current pulse (Fig. 11, virtually)",
            "",
            f"![pulse]({name})",
            "",
        ]
    md += [f"Computed in {table.seconds_wall:.1f} s (tracking simulations).", ""]
    (folder / "report.md").write_text("\n".join(md), encoding="utf-8")
    files.append("report.md")
    return table, files


def _rate_designs(model, fs, settings):
    """BDM designs of ``model`` at fs/2, fs and 2 fs (those that can be built)."""
    out = []
    for rate in (fs / 2, fs, 2 * fs):
        try:
            out.append(
                design(
                    model,
                    rate,
                    method="bdm",
                    accuracy=settings.accuracy,
                    discretization=settings.discretization,
                    name=f"ff_bdm_{int(round(rate))}Hz",
                )
            )
        except FFGenError:
            continue
    return out


def _explanations(table: Table3) -> list:
    s = table.settings
    floors = ", ".join(
        f"{hold_delay_floor_percent(b, s.fs):.2f} % ({band_label(b)})" for b in s.bands
    )
    lines = [
        "How to read it:",
        "",
        f"- The zero-order hold delays the command by half a sample ({500 / s.fs:.3g} ms); "
        f"a pure delay of that size alone gives an RMS error of {floors}. The BDM/CDM "
        "designs invert the continuous model and leave this delay uncompensated; the "
        "ZOH-aware fit compensates it, hence its smaller errors on its own model.",
        "- Model mismatch: a controller on a plant other than its model (the average model "
        "on the 0.0 A or 2.5 A plant, and during the pulse) adds the gain and phase "
        "difference between the models; the LQG feedback removes most of it at low "
        "frequency (integral action) and less towards its crossover"
        + (
            f" ({table.lqg.margins()['crossover_hz']:.1f} Hz)."
            if table.lqg is not None and "crossover_hz" in table.lqg.margins()
            else "."
        ),
    ]
    ratios = lqg_ratios(table)
    if ratios:
        txt = ", ".join(f"{c} {band_label(s.bands[k])}: {q:.2f}" for c, k, q in ratios)
        lines.append(f"- RMS error with LQG / without (same average-model BDM feedforward): {txt}.")
    return lines + [""]


def _lqg_text(lqg, plants) -> str:
    radius = ", ".join(f"{p.name} {max(abs(lqg.closed_loop_poles(p))):.4f}" for p in plants)
    figures = []
    for p in plants:
        m = lqg.margins(p)
        if "crossover_hz" in m:
            figures.append(
                f"{p.name}: crossover {m['crossover_hz']:.1f} Hz, phase margin "
                f"{m['phase_margin_deg']:.0f} deg, peak sensitivity "
                f"{m['peak_sensitivity']:.2f}"
            )
    weights = ", ".join(f"{k} = {v:g}" for k, v in lqg.weights)
    return (
        f"LQG on the tracking error designed on {lqg.plant.name} ({lqg.n_states} states: "
        f"plant + input-disturbance random walk; {weights}). Closed-loop spectral radius "
        f"(< 1 = stable): {radius}. Loop: {'; '.join(figures) or 'no crossover'}. "
        "Tracking response y/r with the BDM feedforward, with and without the feedback:"
    )


def _unique(plants):
    out = []
    for p in plants:
        if all((p.num, p.den) != (q.num, q.den) for q in out):
            out.append(p)
    return out


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "p" if c == "." else "_" for c in name)
