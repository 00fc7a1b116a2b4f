"""The options of ``ffgen command``: the feedforward command of a known trajectory."""

from __future__ import annotations

from ffgen.analysis.choices import OFFLINE_TOLERANCE as DEFAULT_TOLERANCE
from ffgen.cli.arguments import add_format_argument, positive_float
from ffgen.cli.parsers import add_command, run_in


def register(sub) -> None:
    p = add_command(
        sub,
        "command",
        description="Compute the command that makes the plant follow a reference known in "
        "advance: the inverse of the ZOH-sampled plant applied in the frequency "
        "domain to the band-limited reference (smooth, non-causal derivatives), "
        "with the error bound that band limit leaves.",
    )
    p.add_argument(
        "reference",
        metavar="REFERENCE",
        help="desired displacement (m) at fs: one column, CSV without header or .npy;"
        " at rest at both ends",
    )
    p.add_argument(
        "--model",
        required=True,
        help="the plant: a built-in name, an expression in s, or 'rths' (the RTHS "
        "benchmark's control plant)",
    )
    p.add_argument("--fs", type=positive_float, required=True, help="sampling rate in Hz")
    p.add_argument("--out", required=True, metavar="CMD.csv", help="the command file to write")
    p.add_argument("--force", action="store_true", help="replace --out if it exists")
    p.add_argument(
        "--cutoff",
        type=positive_float,
        metavar="HZ",
        help="start of the band limit's roll-off (ends at twice it; at most fs/4; "
        "default: the lowest whose residual RMS is --tolerance of the "
        "reference's)",
    )
    p.add_argument(
        "--tolerance",
        type=positive_float,
        default=DEFAULT_TOLERANCE,
        help=f"residual RMS / reference RMS for the default cut-off "
        f"(default {DEFAULT_TOLERANCE:g})",
    )
    p.add_argument(
        "--da-bits",
        type=int,
        metavar="N",
        help="D/A that plays the command: quantization interval 2^-N (1-32)",
    )
    p.add_argument(
        "--da-range",
        type=float,
        metavar="V",
        default=None,
        help="D/A full scale +-V (default 10 with --da-bits)",
    )
    add_format_argument(p)
    p.set_defaults(run=run_in("command"))
