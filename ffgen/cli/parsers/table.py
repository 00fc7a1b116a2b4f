"""The options of ``ffgen table``: Table 1, its errata, or a design's closed forms."""

from __future__ import annotations

from ffgen.cli.arguments import add_format_argument, add_source_arguments, positive_float
from ffgen.cli.parsers import add_command, run_in


def register(sub):
    p = add_command(sub, "table")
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
    p.set_defaults(run=run_in("table"))
