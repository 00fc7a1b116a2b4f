"""ffgen design MODEL|DESIGN.toml [options]: the discrete feedforward controller."""

from ffgen.analysis.precision import precision_report
from ffgen.cli.common import (
    add_design_arguments,
    add_format_argument,
    emit,
    positive_float,
    spec_from_args,
)
from ffgen.report.tables import coefficient_table


def register(sub):
    p = sub.add_parser("design", help="design the discrete feedforward controller of a model")
    add_design_arguments(p)
    p.add_argument(
        "--band",
        type=positive_float,
        default=50.0,
        metavar="HZ",
        help="band for the error against the continuous inverse (default 50 Hz)",
    )
    add_format_argument(p)
    p.set_defaults(run=run)


def run(args) -> int:
    ff = spec_from_args(args).design()
    errors = ff.max_errors(args.band)
    precision = precision_report(ff)
    data = {}
    if args.format == "json":  # the closed forms are printed for the format that shows them
        data = ff.to_dict()
        data["errors"] = errors
        data["precision"] = precision.to_dict()
    lines = [
        f"Design {ff.name}: {ff.plant.describe()}",
        f"fs = {ff.fs:g} Hz, method {ff.method}"
        + (f", accuracy {ff.accuracy}" if ff.accuracy else "")
        + (f", proper parts by {ff.discretization}" if ff.discretization else ""),
        "b (ascending powers of z^-1) = [" + ", ".join(repr(v) for v in ff.b) + "]",
        "a = [" + ", ".join(repr(v) for v in ff.a) + "]",
        "",
        coefficient_table(ff, "markdown") if args.format == "text" else "",
        f"Against the continuous inverse over 0-{errors['band_hz']:g} Hz: largest complex "
        f"error |H/Hd - 1| {100 * errors['max_rel_error']:.4g}%, largest magnitude error "
        f"{100 * errors['max_mag_error']:.4g}% ({errors['max_mag_error_db']:.4g} dB), "
        f"largest phase error {errors['max_phase_error_deg']:.4g} deg",
        "",
    ]
    lines += precision.lines()
    emit(data, "\n".join(lines), args.format)
    return 0
