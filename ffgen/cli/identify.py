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

from pathlib import Path

from ffgen.cli.common import emit
from ffgen.config.plantfile import plant_toml
from ffgen.errors import IdentificationError
from ffgen.files.atomic import check_output, write_atomic
from ffgen.files.records import read_record
from ffgen.identify import identify, plot_identification
from ffgen.plotting import PlotOptions
from ffgen.progress import show_progress

__all__ = ["run"]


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
    """Run ``ffgen identify``; returns the exit status.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (ffgen.cli.parsers.identify).
    """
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
