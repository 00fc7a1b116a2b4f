"""The options of ``ffgen stencil``: weights of a BDM or CDM derivative stencil."""

from __future__ import annotations

from ffgen.cli.arguments import add_format_argument
from ffgen.cli.parsers import add_command, run_in


def register(sub):
    p = add_command(sub, "stencil")
    p.add_argument("--derivative", "-k", type=int, required=True, help="derivative order k")
    p.add_argument("--accuracy", "-p", type=int, default=2, help="BDM accuracy order (default 2)")
    p.add_argument("--method", choices=("bdm", "cdm"), default="bdm")
    add_format_argument(p)
    p.set_defaults(run=run_in("stencil"))
