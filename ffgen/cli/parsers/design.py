"""The options of ``ffgen design MODEL|DESIGN.toml``."""

from __future__ import annotations

from ffgen.cli.arguments import (
    add_design_arguments,
    add_format_argument,
    add_noise_arguments,
    positive_float,
)
from ffgen.cli.parsers import add_command, run_in
from ffgen.defaults import defaults


def register(sub):
    p = add_command(sub, "design")
    add_design_arguments(p)
    p.add_argument(
        "--band",
        type=positive_float,
        metavar="HZ",
        help="band for the error against the continuous inverse (default "
        f"{defaults['evaluation.band_hz']:g} Hz; with "
        "--auto: the in-band error and the trajectory's band, default the plant's bandwidth)",
    )
    add_noise_arguments(p)
    p.add_argument(
        "--noise",
        action="store_true",
        help="end the precision report with the input-noise predictions (command noise, "
        "its share of the D/A range, in-band and tracking error; see ffgen generate)",
    )
    add_format_argument(p)
    p.set_defaults(run=run_in("design"))
