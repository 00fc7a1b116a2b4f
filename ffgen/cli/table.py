"""ffgen table: Table 1 for any orders, --errata (the printed Table 1 checked), or the
coefficient table of a design (MODEL; with --given, one row group per input x, x', x'')."""

from ffgen.cli.common import (
    emit,
)
from ffgen.config.described import load_controller
from ffgen.errors import StencilError
from ffgen.report import tables


def run(args) -> int:
    if args.errata:
        errata = tables.table1_errata()
        lines = [f"The printed Table 1 has {len(errata)} wrong cell(s):"]
        for e in errata:
            lines.append(
                f"- derivative {e['derivative']}, accuracy {e['accuracy']}: "
                f"{e['problem']}; correct: {e['correct']}"
            )
        emit({"errata": errata}, "\n".join(lines), "json" if args.format == "json" else "text")
        return 0
    if args.model is not None:
        return _run_design(args)
    if args.given is not None or args.lead is not None:
        raise StencilError("--given and --lead are settings of a design: give MODEL")
    ks = tables.parse_range(args.derivatives, "--derivatives")
    ps = tables.parse_range(args.accuracy or "1-3", "--accuracy")
    if args.format == "json":
        emit({"stencils": tables.stencil_table(ks, ps, "json")}, "", "json")
    else:
        emit(
            None,
            tables.stencil_table(ks, ps, "markdown" if args.format == "text" else args.format),
            "text",
        )
    return 0


def _run_design(args) -> int:
    """The coefficient table of MODEL's design (multi-input with --given)."""
    overrides = {k: getattr(args, k) for k in ("fs", "name", "given", "lead")}
    if args.accuracy is not None:
        orders = tables.parse_range(args.accuracy, "--accuracy")
        if len(orders) != 1:
            raise StencilError(f"with MODEL, --accuracy is one order, got {args.accuracy!r}")
        overrides["accuracy"] = orders[0]
    ff = load_controller(args.model, design=overrides).controller  # [fit] included
    multi = ff.kind == "sourced"
    fmt = "markdown" if args.format == "text" else args.format
    table = tables.sources_table(ff, fmt) if multi else tables.coefficient_table(ff, fmt)
    if args.format == "json":
        emit({"name": ff.name, "fs": ff.fs, "method": ff.method, "coefficients": table}, "", "json")
    else:
        emit(None, table, "text")
    return 0
