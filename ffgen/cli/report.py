"""ffgen report [DESIGN.toml|MODEL] [--out DIR]: Markdown evaluation report with plots and a
virtual Table 3 (see ffgen.report and docs/lqg-report.md)."""

from ffgen.cli.common import (
    emit,
)
from ffgen.config.described import load_spec
from ffgen.config.report_table import report_setup
from ffgen.plotting import PlotOptions
from ffgen.progress import show_progress
from ffgen.report.document import write_report


def run(args) -> int:
    result = write_design_report(
        _spec(args.design),
        args.out,
        force=args.force,
        seconds=args.seconds,
        plots=PlotOptions(args.plot_format, args.dpi, args.plot_style),
        progress=show_progress(args.format),
    )
    ratios = ", ".join(
        f"{r['condition']} {r['band'][1]:g} Hz {r['ratio']:.2f}" for r in result["lqg_ratios"]
    )
    text = (
        f"report written to {result['report']} ({len(result['files'])} files, "
        f"{result['seconds_wall']:.1f} s)"
        + (f"\nRMS error with LQG / without: {ratios}" if ratios else "")
    )
    emit(result, text, args.format)
    return 0


def _spec(design):
    return None if design is None else load_spec(design)


def write_design_report(spec, out_dir, **options) -> dict:
    """:func:`ffgen.report.document.write_report` of a DesignSpec (None: the paper's setting).

    Parameters
    ----------
    spec : DesignSpec or None
        The design file's settings (its controller and ``[report]`` table), or None.
    out_dir : str or Path
        The report folder.
    **options
        ``force``, ``seconds``, ``plots``, ``progress`` of
        :func:`ffgen.report.document.write_report`.

    Raises
    ------
    DesignFileError
        A bad ``[report]`` table (nothing is written).
    EvaluationError
        See :func:`ffgen.report.document.write_report`.
    """
    setup = None if spec is None else report_setup(spec)
    return write_report(setup, out_dir, **options)
