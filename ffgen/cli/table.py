"""ffgen table: Table 1 for any orders, or --errata (the printed Table 1 checked)."""

from ffgen.cli.common import add_format_argument, emit
from ffgen.report import tables


def register(sub):
    p = sub.add_parser("table", help="BDM derivation table (Table 1) or its errata")
    p.add_argument("--derivatives", default="1-4", help="derivative orders, e.g. 1-4 (default)")
    p.add_argument("--accuracy", default="1-3", help="accuracy orders, e.g. 1-3 (default)")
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
    ks = tables.parse_range(args.derivatives, "--derivatives")
    ps = tables.parse_range(args.accuracy, "--accuracy")
    if args.format == "json":
        emit({"stencils": tables.stencil_table(ks, ps, "json")}, "", "json")
    else:
        emit(
            None,
            tables.stencil_table(ks, ps, "markdown" if args.format == "text" else args.format),
            "text",
        )
    return 0
