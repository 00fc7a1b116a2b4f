"""The options of ``ffgen fit``: an FIR or IIR fit to the inverse in the frequency domain."""

from __future__ import annotations

from ffgen.cli.arguments import (
    add_format_argument,
    add_noise_arguments,
    comma_pair,
    nonnegative_float,
    positive_float,
)
from ffgen.cli.parsers import add_command, run_in
from ffgen.defaults import defaults
from ffgen.derive.choices import MAX_GIVEN


def register(subparsers) -> None:
    parser = add_command(
        subparsers,
        "fit",
        description="Fit a discrete FIR (Eq. 36) or IIR (Eq. 37) feedforward controller to the "
        "continuous inverse D/N of a plant (optionally times e^(jw tau)), to the "
        "inverse of a measured plant FRF, or robustly to several plants.",
    )
    parser.add_argument(
        "model",
        metavar="MODEL",
        nargs="?",
        help="built-in name (0.0A, 2.5A, avgA, fig5), an expression in s, or a "
        "TOML design file with a [fit] table; optional with --plants/--frf",
    )
    parser.add_argument(
        "--fs",
        type=positive_float,
        help=f"sampling rate in Hz (default {defaults['ffgen.fs']:g})",
    )
    shape = parser.add_mutually_exclusive_group()
    shape.add_argument("--taps", type=int, metavar="N", help="FIR with N taps (Eq. 36)")
    shape.add_argument(
        "--iir",
        type=comma_pair(int, "two integers 'NB,NA'"),
        metavar="NB,NA",
        help="IIR with numerator order NB and denominator order NA (Eq. 37)",
    )
    parser.add_argument(
        "--band",
        type=comma_pair(float, "two numbers 'LO,HI'"),
        metavar="LO,HI",
        help="fit band in Hz (default 0,50 at 2 kHz, scaled with fs)",
    )
    parser.add_argument("--grid", type=int, metavar="N", help="grid points (default 200)")
    parser.add_argument(
        "--objective",
        choices=("ls", "minimax"),
        help="least squares or minimax of the relative error (default ls)",
    )
    parser.add_argument(
        "--delay",
        type=nonnegative_float,
        metavar="S",
        help="known delay in seconds to compensate (target e^(jw S) D/N)",
    )
    parser.add_argument(
        "--zoh",
        action="store_true",
        default=None,
        help="also compensate the half-sample delay of the DAC's zero-order hold",
    )
    parser.add_argument(
        "--frf",
        metavar="FILE.csv",
        help="measured PLANT frequency response (freq_hz,re,im or "
        "freq_hz,mag|mag_db,phase_deg); its inverse is fitted",
    )
    parser.add_argument(
        "--plants", metavar="A,B,..", help="further plants for a robust fit (with MODEL, if given)"
    )
    parser.add_argument(
        "--rho",
        type=positive_float,
        metavar="R",
        help="IIR pole radius bound, 0.001 <= R < 1 (default 0.99)",
    )
    parser.add_argument(
        "--noise-gain-max",
        type=positive_float,
        metavar="G",
        help="FIR noise-gain bound sqrt(sum(b^2)) <= G (input noise RMS to command noise RMS)",
    )
    parser.add_argument(
        "--no-dc", action="store_true", default=None, help="drop the exact DC-gain constraint"
    )
    parser.add_argument("--name", help="design name (a C identifier)")
    parser.add_argument(
        "--given",
        type=int,
        choices=range(MAX_GIVEN + 1),
        metavar="N",
        help="with --auto: the integrator provides x' .. x^(N) too (fits on x .. x^(N))",
    )
    add_noise_arguments(parser)
    add_format_argument(parser)
    parser.set_defaults(run=run_in("fit"))
