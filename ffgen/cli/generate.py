"""ffgen generate MODEL|DESIGN.toml --target c,sfunction,python,mex --out DIR: code generation.

Settings come from, in increasing priority: defaults, the ``[codegen]`` table of a TOML design
file, and the command line. Everything is checked (name, targets, precision, folder, existing
files, the noise model) before anything is written; on bad input one line on stderr, exit 2,
no file written. The printed report ends with the noise model's predictions; a design whose
command noise would saturate the D/A is refused unless ``--force``.
"""

from __future__ import annotations

import argparse
import dataclasses

from ffgen.backends import adaptive as adaptive_codegen
from ffgen.backends import lqg as lqg_codegen
from ffgen.backends.generate import (
    bank_realization,
    render_bank_files,
    render_files,
    resolve_targets,
    warn_noise,
)
from ffgen.cli.adaptive_options import adaptive_from_args
from ffgen.cli.common import (
    auto_choice,
    described_from_args,
    emit,
    noise_settings,
    spec_from_args,
)
from ffgen.config.described import codegen_options
from ffgen.config.schema import CodegenTable
from ffgen.derive.naming import check_name
from ffgen.derive.plant import as_plant
from ffgen.designers.lqg import design_lqg
from ffgen.errors import CodegenError
from ffgen.files.atomic import write_files

# the precision report's bounds set on the command line (the noise options: noise_settings)
_PRECISION_KEYS = ("double_bound", "float_bound", "input_magnitude_m")


def codegen_settings(args, spec) -> dict:
    """What generate writes: [codegen] table of the design file, overridden by the command
    line (name, targets, out, precision, force_float, realization; the precision report's
    options are :func:`precision_overrides`, merged by the config layer)."""
    table = spec.codegen or CodegenTable()
    settings = {
        k: v
        for k, v in dataclasses.asdict(table).items()
        if v is not None and k in ("name", "targets", "out", "precision", "realization")
    }
    targets = settings.get("targets", "c")
    if isinstance(targets, list):
        targets = ",".join(targets)
    settings["targets"] = args.target if args.target is not None else targets
    for key in ("out", "precision"):
        value = getattr(args, key, None)
        if value is not None:
            settings[key] = value
    if args.name is not None:
        settings["name"] = args.name
    settings.setdefault("precision", "double")
    settings["force_float"] = (
        bool(args.force_float) if args.force_float is not None else bool(table.force_float or False)
    )
    if getattr(args, "realization", None) is not None:
        settings["realization"] = args.realization
    return settings


def precision_overrides(args) -> dict:
    """The precision report's options given on the command line (bounds and noise model)."""
    given = {k: getattr(args, k, None) for k in _PRECISION_KEYS}
    given.update(noise_settings(args))
    return given


def run(args) -> int:
    if args.bank is None and args.model.endswith(".toml"):
        table = spec_from_args(args).codegen
        if table is not None and table.bank is not None:
            args = argparse.Namespace(**{**vars(args), "bank": ",".join(table.bank)})
    if args.bank is not None:
        return _run_bank(args)
    described = described_from_args(args, codegen=precision_overrides(args))
    spec = described.spec
    settings = codegen_settings(args, spec)
    if not settings.get("out"):
        raise CodegenError("no output folder: give --out DIR (or out in [codegen])")
    if getattr(args, "adaptive", False):
        return _run_adaptive(args, spec, settings)
    targets = resolve_targets(settings["targets"])  # fail fast, before the design
    # --auto: the same choice ffgen design --auto prints, so its winner becomes code
    ff = auto_choice(args, spec)[1] if args.auto else described.controller
    files, report = render_files(
        ff,
        targets,
        precision=settings["precision"],
        force_float=settings["force_float"],
        options=described.options,
        realization=settings.get("realization"),
        force_precision=args.force,
    )
    realization = settings.get("realization") or report.default_realization(settings["precision"])
    if args.lqg:
        files.update(_lqg_files(spec, ff, settings["precision"], with_ffl="c" in targets))
    result = write_files(settings["out"], files, force=args.force)
    data = {
        "name": ff.name,
        "targets": targets,
        "precision": settings["precision"],
        "realization": realization,
        "out": str(settings["out"]),
        "written": [str(p) for p in result.written],
        "unchanged": [str(p) for p in result.unchanged],
        "precision_report": report.to_dict(),
    }
    lines = [
        _summary(ff.name, targets, f"{settings['precision']}, {realization} form", settings, result)
    ]
    if args.report:  # success is quiet: the report on request (always in JSON)
        lines += [f"  wrote {p}" for p in result.written]
        lines += [f"  unchanged {p}" for p in result.unchanged]
        lines += [""] + report.lines(settings["precision"], realization, noise=True)
    emit(data, "\n".join(lines), args.format)
    warn_noise(report, ff.name)
    return 0


def _summary(name, targets, how, settings, result) -> str:
    """The one line a successful ``generate`` prints (the file list with ``--report``)."""
    unchanged = f", {len(result.unchanged)} unchanged" if result.unchanged else ""
    return (
        f"{name}: wrote {len(result.written)} files{unchanged} in {settings['out']} "
        f"({', '.join(targets)}; {how})"
    )


def _run_adaptive(args, spec, settings) -> int:
    """``--adaptive``: the adaptive feedforward of the design's plant, every file or none."""
    if args.lqg:
        raise CodegenError(
            "--lqg with --adaptive: the adaptive feedforward adapts from the measured "
            "displacement and has no LQG pairing; generate the LQG from the plant separately"
        )
    targets = [t.strip() for t in settings["targets"].split(",") if t.strip()]
    adf = adaptive_from_args(args, spec)
    files = adaptive_codegen.render(adf, targets, precision=settings["precision"])
    result = write_files(settings["out"], files, force=args.force)
    data = {
        "name": adf.name,
        "targets": targets,
        "precision": "double",
        "out": str(settings["out"]),
        "written": [str(p) for p in result.written],
        "unchanged": [str(p) for p in result.unchanged],
        "adaptive": adf.to_dict(),
    }
    lines = [_summary(adf.name, targets, f"adaptive, {adf.law}", settings, result)]
    if args.report:
        lines += [f"  wrote {p}" for p in result.written]
        lines += [f"  unchanged {p}" for p in result.unchanged]
    emit(data, "\n".join(lines), args.format)
    return 0


def parse_bank(text: str) -> list:
    """``NAME=MODEL,NAME=MODEL`` -> [(name, model)]; models may contain commas in
    parentheses, names are C identifiers."""
    items, depth, start = [], 0, 0
    for k, ch in enumerate(text + ","):
        depth += (ch == "(") - (ch == ")")
        if ch == "," and depth == 0:
            items.append(text[start:k].strip())
            start = k + 1
    pairs = []
    for item in items:
        label, sep, model = item.partition("=")
        if not sep or not label.strip() or not model.strip():
            raise CodegenError(f"--bank wants NAME=MODEL,NAME=MODEL,...; not {item!r}")
        pairs.append((check_name(label.strip()), model.strip()))
    return pairs


def _run_bank(args) -> int:
    """``--bank``: one C unit of several designs (target c only)."""
    if args.model != "bank" and not args.model.endswith(".toml"):
        raise CodegenError(
            f"with --bank, MODEL is 'bank' or a design file for the settings, not {args.model!r}"
        )
    pairs = parse_bank(args.bank)
    base = spec_from_args(args) if args.model.endswith(".toml") else None
    first = base or _bank_spec(args, pairs[0][1])
    settings = codegen_settings(args, first)
    if not settings.get("out"):
        raise CodegenError("no output folder: give --out DIR (or out in [codegen])")
    name = check_name(settings.get("name") or "ff_bank")
    options = codegen_options(first.codegen, precision_overrides(args))
    designs = [_bank_spec(args, model, base).design() for _, model in pairs]
    files, reports = render_bank_files(
        name,
        designs,
        [label for label, _ in pairs],
        settings["targets"],
        precision=settings["precision"],
        force_float=settings["force_float"],
        options=options,
        realization=settings.get("realization"),
        force_precision=args.force,
    )
    result = write_files(settings["out"], files, force=args.force)
    realization = settings.get("realization") or bank_realization(reports, settings["precision"])
    data = {
        "name": name,
        "targets": ["c"],
        "precision": settings["precision"],
        "realization": realization,
        "out": str(settings["out"]),
        "designs": {label: ff.name for (label, _), ff in zip(pairs, designs)},
        "written": [str(p) for p in result.written],
        "unchanged": [str(p) for p in result.unchanged],
        "precision_reports": {label: r.to_dict() for (label, _), r in zip(pairs, reports)},
    }
    labels = ", ".join(label for label, _ in pairs)
    how = f"bank of {len(designs)}: {labels}; {settings['precision']}, {realization} form"
    lines = [_summary(name, ["c"], how, settings, result)]
    if args.report:
        lines += [f"  wrote {p}" for p in result.written]
        lines += [f"  unchanged {p}" for p in result.unchanged]
        for (label, _), ff, report in zip(pairs, designs, reports):
            lines += ["", f"{label} ({ff.name}):"]
            lines += report.lines(settings["precision"], realization, noise=True)
    emit(data, "\n".join(lines), args.format)
    for ff, report in zip(designs, reports):
        warn_noise(report, ff.name)
    return 0


def _bank_spec(args, model, base=None):
    """The DesignSpec of one design of a bank: ``model`` with the settings of ``base`` (a
    design file's) or of the command line."""
    if base is not None:
        return dataclasses.replace(base, plant=as_plant(model), name=None)
    member = argparse.Namespace(**{**vars(args), "model": model, "name": None})
    return spec_from_args(member)


def _lqg_files(spec, ff, precision, with_ffl=False) -> dict:
    """C and Python of the LQG feedback for the design's plant (same fs); with the C core,
    also the feedforward + LQG unit <name>_ffl.h/.c."""
    feedback = design_lqg(spec.plant, ff.fs, name=f"{ff.name}_lqg")
    files = lqg_codegen.render(feedback, precision=precision)
    if with_ffl:
        files.update(lqg_codegen.render_ffl(ff, feedback, precision=precision))
    return files
