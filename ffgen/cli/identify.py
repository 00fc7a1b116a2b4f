"""``ffgen identify``: test records -> H1 frequency response -> identified plant model.

Usage::

    ffgen identify RECORD [RECORD ...] --fs HZ --poles N [--zeros M] [--band 0,40]
        [--segment N] [--window hann] [--weighting coherence|none] [--dc-gain G]
        [--average] [--label LABEL ...] [--columns C,M] [--name NAME]
        [--plot FILE.png] [--plant-out FILE.toml] [--frf-out FILE.csv]
        [--format text|json]

One record gives one model; several give one model each, and ``--average`` adds the model of
their averaged frequency response (the paper's avgA, Eq. 40), which is then the primary
result (the one ``--plant-out`` and ``--frf-out`` write and the JSON's top level
describes). Everything is computed before anything is written; files are written atomically.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ffgen.cli.common import add_format_argument, emit, positive_float
from ffgen.config.plantfile import plant_toml
from ffgen.errors import IdentificationError
from ffgen.files.atomic import check_output, write_atomic
from ffgen.files.records import read_record
from ffgen.identify import identify, plot_identification
from ffgen.plotting import PLOT_FORMATS, PLOT_STYLES, PlotOptions
from ffgen.progress import show_progress

__all__ = ["register", "run"]


def _band(text: str):
    parts = text.split(",")
    try:
        lo, hi = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not LOW,HIGH in Hz (e.g. 0,40)") from None
    return lo, hi


def _columns(text: str):
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2 or not all(parts):
        raise argparse.ArgumentTypeError(f"{text!r} is not COMMAND,MEASURED (indices or names)")
    return tuple(int(p) if p.isdigit() else p for p in parts)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "identify",
        help="identify a plant model from BLWN test records",
        description="Estimate the displacement transfer function (H1, Welch) of test records "
        "and fit a stable rational model (Levy/SK start, CasADi refinement).",
    )
    p.add_argument(
        "records",
        metavar="RECORD",
        nargs="+",
        help="CSV (command, measured columns) or .npy (N x 2) test record",
    )
    p.add_argument("--fs", type=positive_float, required=True, help="sampling rate in Hz")
    p.add_argument("--poles", type=int, required=True, help="number of poles of the model")
    p.add_argument("--zeros", type=int, default=0, help="number of zeros (default 0)")
    p.add_argument(
        "--band",
        type=_band,
        default=(0.0, 40.0),
        metavar="LOW,HIGH",
        help="fitted band in Hz (default 0,40)",
    )
    p.add_argument(
        "--segment",
        type=int,
        help="Welch segment length in samples (default: power of two nearest 2 s)",
    )
    p.add_argument("--window", default="hann", help="Welch window (default hann)")
    p.add_argument(
        "--weighting",
        choices=("coherence", "none"),
        default="coherence",
        help="fit weights (default coherence)",
    )
    p.add_argument("--dc-gain", type=float, metavar="G", help="impose the DC gain G(0) = G")
    p.add_argument(
        "--average",
        action="store_true",
        help="also fit one model to the records' averaged frequency response",
    )
    p.add_argument(
        "--label",
        action="append",
        metavar="LABEL",
        help="specimen condition of each record, in order (default: file stems)",
    )
    p.add_argument(
        "--columns",
        type=_columns,
        metavar="C,M",
        help="command and measured columns (0-based indices or header names)",
    )
    p.add_argument("--name", help="model name (default: the label, or 'avg' with --average)")
    p.add_argument("--plot", metavar="FILE", help="write a Fig. 8 style plot (.png, .svg, .pdf)")
    p.add_argument(
        "--plot-format",
        choices=PLOT_FORMATS,
        help="format of --plot (default: from its suffix, else png)",
    )
    p.add_argument("--dpi", type=int, help="resolution of --plot (default 120)")
    p.add_argument(
        "--plot-style",
        choices=PLOT_STYLES,
        help="paper: linear axes as in the paper (default); bode: dB, log frequency",
    )
    p.add_argument(
        "--plant-out",
        metavar="FILE.toml",
        help="write the model as a plant TOML ([plant] num/den) for design files",
    )
    p.add_argument(
        "--frf-out",
        metavar="FILE.csv",
        help="write the measured (or averaged) frequency response as CSV "
        "(freq_hz,re,im,coherence; readable by ffgen fit --frf)",
    )
    p.add_argument("--force", action="store_true", help="replace output files that exist")
    add_format_argument(p)
    p.set_defaults(run=run)


def _check_outputs(args):
    outs = [Path(x) for x in (args.plot, args.plant_out, args.frf_out) if x]
    for path in outs:
        if not path.parent.is_dir():
            raise IdentificationError(f"output folder {str(path.parent)!r} does not exist")
        if path.is_dir():
            raise IdentificationError(f"output {str(path)!r} is a folder")
    if len({p.resolve() for p in outs}) < len(outs):
        raise IdentificationError("two outputs name the same file")
    inputs = {Path(r).resolve() for r in args.records}
    for path in outs:
        if path.resolve() in inputs:
            raise IdentificationError(f"output {str(path)!r} would overwrite a record")
    for path in outs:
        check_output(path, force=args.force, error=IdentificationError)
    if (args.plant_out or args.frf_out) and len(args.records) > 1 and not args.average:
        raise IdentificationError(
            "--plant-out/--frf-out write one model: give one record, "
            "or --average for the model of several"
        )


def run(args) -> int:

    _check_outputs(args)
    plot_options = (
        PlotOptions.for_path(args.plot, args.plot_format, args.dpi, args.plot_style)
        if args.plot
        else None
    )
    show = show_progress(args.format)
    if args.label is not None and len(args.label) != len(args.records):
        raise IdentificationError(
            f"{len(args.label)} --label value(s) for {len(args.records)} record(s)"
        )
    labels = args.label or [None] * len(args.records)
    records = [
        read_record(path, args.fs, label, args.columns, progress=show)
        for path, label in zip(args.records, labels)
    ]
    results = identify(
        records,
        args.poles,
        args.zeros,
        args.band,
        segment=args.segment,
        window=args.window,
        weighting=args.weighting,
        dc_gain=args.dc_gain,
        average=args.average,
        name=args.name,
        progress=show,
    )
    primary = results[-1] if (args.average or len(results) == 1) else None

    png = plot_identification(results, options=plot_options) if args.plot else None
    outputs = [
        (args.plot, png),
        (args.plant_out, plant_toml(primary) if args.plant_out else None),
        (args.frf_out, primary.frf.to_csv() if args.frf_out else None),
    ]
    for path, content in outputs:
        if path:
            write_atomic(path, content)

    dicts = [r.to_dict() for r in results]
    data = dict(dicts[-1]) if primary is not None else {}
    if len(results) > 1:
        data["models"] = dicts[:-1] if args.average else dicts
    data["written"] = [p for p, _ in outputs if p]
    text = "\n".join(r.summary() for r in results)
    if data["written"]:
        text += "\nwrote " + ", ".join(data["written"])
    emit(data, text, args.format)
    return 0
