"""The options of ``ffgen generate``: code of a design, a bank, its LQG or adaptive form."""

from __future__ import annotations

from ffgen.cli.arguments import (
    add_adaptive_arguments,
    add_design_arguments,
    add_format_argument,
    add_noise_arguments,
    positive_float,
)
from ffgen.cli.parsers import add_command, run_in
from ffgen.defaults import defaults


def register(sub):
    p = add_command(
        sub,
        "generate",
        description="Generate code for a design. Settings may also come from "
        "the [codegen] table of a TOML design file.",
    )
    add_design_arguments(p)
    p.add_argument(
        "--target",
        metavar="LIST",
        help="comma-separated targets (default c): the registry's, listed by an unknown "
        "name's refusal and in docs/codegen.md; a target brings the ones it includes "
        "(the S-function and MEX bring the C core)",
    )
    p.add_argument("--out", metavar="DIR", help="output folder (created if missing)")
    p.add_argument(
        "--precision", choices=("double", "float"), help="arithmetic of the C code (default double)"
    )
    p.add_argument(
        "--report",
        "-v",
        action="store_true",
        help="print the files written and the precision and noise report (success prints "
        "one line; --format json always has the report)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="overwrite existing files that differ, and generate even when the "
        "predicted error exceeds the bound or the command noise saturates the D/A "
        "(float: see --force-float)",
    )
    p.add_argument(
        "--lqg",
        action="store_true",
        help="also emit the LQG feedback (Section 3.2) of the plant as <name>_lqg "
        "(C and Python) and, with the c target, <name>_ffl.h/.c: "
        "feedforward + LQG in one call",
    )
    p.add_argument(
        "--force-float",
        action="store_true",
        default=None,
        help="generate float code even when the precision report refuses it",
    )
    p.add_argument(
        "--realization",
        choices=("direct", "difference"),
        help="how the step is evaluated: expanded taps (direct) or backward "
        "differences (difference; exact DC gain, no cancellation); default: "
        "direct unless its predicted error exceeds the bound",
    )
    p.add_argument(
        "--bank",
        metavar="NAME=MODEL,...",
        help="one C unit for several designs, switched with <name>_select: each "
        "MODEL designed with the same options, its index macro <NAME>; MODEL "
        "(the positional) is then 'bank' or a design file for the settings",
    )
    p.add_argument(
        "--double-bound",
        type=positive_float,
        metavar="REL",
        help="largest expected relative command error accepted in double "
        f"(default {defaults['precision.double_bound']:g})",
    )
    p.add_argument(
        "--input-magnitude",
        type=positive_float,
        metavar="M",
        dest="input_magnitude_m",
        help="precision report: displacement magnitude in m "
        f"(default {defaults['precision.input_magnitude_m']:g})",
    )
    p.add_argument(
        "--float-bound",
        type=positive_float,
        metavar="REL",
        help="largest expected relative command error accepted in float "
        f"(default {defaults['precision.float_bound']:g})",
    )
    add_noise_arguments(p)  # with --auto: generate the candidate ffgen design --auto chooses
    add_adaptive_arguments(p)
    add_format_argument(p)
    p.set_defaults(run=run_in("generate"))
