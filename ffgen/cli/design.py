"""ffgen design MODEL|DESIGN.toml [options]: the discrete feedforward controller."""

from ffgen.analysis.precision import precision_report
from ffgen.cli.common import (
    auto_choice,
    auto_conflicts,
    controller_lines,
    described_from_args,
    emit,
    noise_settings,
    spec_from_args,
)
from ffgen.defaults import defaults
from ffgen.report.tables import coefficient_table, sources_table


def run(args) -> int:
    if args.auto:
        return run_auto(args, spec_from_args(args))
    auto_conflicts(args, auto=False, noise_needs_auto=False)
    # the controller generate writes: [fit], [codegen] name and options included
    described = described_from_args(args, codegen=noise_settings(args))
    ff = described.controller
    if ff.kind == "sourced":
        return _run_sources(args, ff, described)
    errors = ff.max_errors(args.band or defaults["evaluation.band_hz"])
    precision = precision_report(ff, described.options)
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
    # noise options given (here or in [codegen]): the report predicts the noise too
    lines += precision.lines(noise=args.noise or described.noise_given)
    emit(data, "\n".join(lines), args.format)
    return 0


def _run_sources(args, src, described) -> int:
    """A controller on x, x', ...: each input's taps and closed forms, and the precision and
    noise report of the whole controller (its converters on every input: --noise, --converter
    and the other noise options act here as for one input)."""
    errors = src.max_errors(args.band or defaults["evaluation.band_hz"])
    precision = precision_report(src, described.options)
    data = {}
    if args.format == "json":
        data = src.to_dict()
        data["errors"] = errors
        data["precision"] = precision.to_dict()
    info = src.info_dict()
    lines = [
        f"Design {src.name}: {src.plant.describe()}",
        f"fs = {src.fs:g} Hz, method {src.method}, inputs {', '.join(src.inputs)}, "
        f"lead {info['lead_samples']} samples; {info['note']}",
        "u = " + " + ".join(f"G_{k}(z) {name}" for k, name in zip(src.derivatives, src.inputs)),
    ]
    for name, part in zip(src.inputs, src.parts):
        lines.append(f"{name}: b = [" + ", ".join(repr(v) for v in part.b) + "]")
    if args.format == "text":
        lines += ["", sources_table(src, "markdown")]
    lines.append(
        f"Against the continuous inverse over 0-{errors['band_hz']:g} Hz (exact derivatives"
        + (
            f", the lead of {info['lead_samples']} samples included"
            if src.info_dict()["lead_samples"] != "0"
            else ""
        )
        + f"): largest complex error {100 * errors['max_rel_error']:.4g}%"
    )
    lines += [""] + precision.lines(noise=args.noise or described.noise_given)
    emit(data, "\n".join(lines), args.format)
    return 0


def run_auto(args, spec) -> int:
    """``--auto``: every candidate predicted under the noise model, the best one chosen."""
    choice, ctrl = auto_choice(args, spec)
    data = {"auto": choice.to_dict(), "controller": ctrl.to_dict()} if args.format == "json" else {}
    lines = [f"Design {ctrl.name}: {spec.plant.describe()}", choice.text(), ""]
    lines += controller_lines(ctrl)
    emit(data, "\n".join(lines), args.format)
    return 0
