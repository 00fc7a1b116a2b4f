"""ffgen table: Table 1 for any orders, --errata (the printed Table 1 checked), or the
coefficient table of a design (MODEL; with --given, one row group per input x, x', x'')."""

from ffgen.cli.common import (
    add_format_argument,
    add_source_arguments,
    emit,
    positive_float,
)
from ffgen.config.described import load_controller
from ffgen.errors import StencilError
from ffgen.report import tables


def register(sub):
    p = sub.add_parser(
        "table", help="BDM derivation table (Table 1), its errata, or a design's coefficients"
    )
    p.add_argument(
        "model",
        metavar="MODEL",
        nargs="?",
        help="a plant (built-in name, expression in s) or TOML design file: print the "
        "closed forms of its design instead of Table 1",
    )
    p.add_argument("--derivatives", default="1-4", help="derivative orders, e.g. 1-4 (default)")
    p.add_argument(
        "--accuracy",
        help="accuracy orders, e.g. 1-3 (default); with MODEL one order (default 2)",
    )
    p.add_argument("--fs", type=positive_float, help="with MODEL: sampling rate in Hz")
    p.add_argument("--name", help="with MODEL: design name (a C identifier)")
    add_source_arguments(p)
    p.add_argument(
        "--errata",
        action="store_true",
        help="list every cell of the paper's printed Table 1 that disagrees with the "
        "derivation, with the right entry",
    )
    add_format_argument(p, ("markdown", "latex", "json", "text"))
    p.set_defaults(run=run)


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
