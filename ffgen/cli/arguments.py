"""The command line's options: argparse types and the option groups commands share.

Everything here is light (no SymPy, SciPy, CasADi, Jinja2 or Matplotlib): ``ffgen --help`` and
every command's argument parsing use only this module, :mod:`ffgen.cli.parsers` and the
choices of :mod:`ffgen.derive.choices` and :mod:`ffgen.analysis.choices`.
"""

from __future__ import annotations

import argparse
import math
from fractions import Fraction

from ffgen.analysis.choices import LAWS
from ffgen.analysis.input_noise import MAX_BITS
from ffgen.defaults import defaults
from ffgen.derive.choices import DISCRETIZATIONS, MAX_GIVEN, METHODS

__all__ = [
    "positive_float",
    "nonnegative_float",
    "integer_in",
    "comma_pair",
    "comma_list",
    "add_design_arguments",
    "add_source_arguments",
    "add_noise_arguments",
    "add_adaptive_arguments",
    "add_format_argument",
]


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0 (fs, frequencies).

    Parameters
    ----------
    text : str
        The option's text.
    """
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive finite number")
    return value


def nonnegative_float(text: str) -> float:
    """argparse type: a finite number >= 0 (noise levels).

    Parameters
    ----------
    text : str
        The option's text.
    """
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number >= 0")
    return value


def integer_in(low: int, high: int):
    """argparse type: an integer in low..high.

    Parameters
    ----------
    low, high : int
        The bounds, both included.
    """

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text!r} must be an integer in {low}..{high}")
        return value

    return parse


_given = integer_in(0, MAX_GIVEN)
_bits = integer_in(1, MAX_BITS)


def _lead(text: str) -> str:
    """argparse type: samples of delay, exact ("1/2", "0.25", "1"), kept as text."""
    try:
        value = Fraction(text.strip())
    except (ValueError, ZeroDivisionError):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of samples like 1/2") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0 samples")
    return text.strip()


def _comma_values(text: str, kind, what: str) -> tuple:
    """The comma-separated values of ``text`` converted by ``kind`` (a ValueError: not ``what``)."""
    try:
        return tuple(kind(part.strip()) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None


def comma_pair(kind=float, what: str = "two numbers 'A,B'", alone=None):
    """argparse type: ``A,B`` as the tuple ``(kind(A), kind(B))``.

    Parameters
    ----------
    kind : callable
        Converts one part (stripped of blanks); a ValueError marks it bad.
    what : str
        What the option wants, for the error message (``'x' is not <what>``).
    alone : callable, optional
        Accept one value ``V`` too, as the pair ``alone(kind(V))`` (e.g. ``HIGH`` for
        ``0,HIGH``); None: exactly two values.

    Returns
    -------
    callable
        The argparse type: text -> tuple of two values, or ArgumentTypeError.
    """

    def parse(text: str) -> tuple:
        values = _comma_values(text, kind, what)
        if len(values) == 1 and alone is not None:
            return tuple(alone(values[0]))
        if len(values) != 2:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}")
        return values

    return parse


def comma_list(kind=float, what: str = "comma-separated numbers"):
    """argparse type: ``A[,B,...]`` as a tuple of ``kind`` values.

    Parameters
    ----------
    kind : callable
        Converts one part (stripped of blanks); a ValueError marks it bad, an
        ArgumentTypeError passes through with its own message.
    what : str
        What the option wants, for the error message.

    Returns
    -------
    callable
        The argparse type: text -> tuple of values, or ArgumentTypeError.
    """

    def parse(text: str) -> tuple:
        return _comma_values(text, kind, what)

    return parse


def _low_high(text: str) -> tuple:
    """``LOW,HIGH`` in Hz, or ``HIGH`` alone for ``0,HIGH``."""
    return comma_pair(float, "LOW,HIGH or HIGH in Hz", alone=lambda high: (0.0, high))(text)


_noise_list = comma_list(nonnegative_float, "one RMS, or one per input, comma separated")


def add_source_arguments(parser) -> None:
    """``--given N`` and ``--lead SAMPLES``: the derivative-source design.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    parser.add_argument(
        "--given",
        type=_given,
        metavar="N",
        help=f"highest derivative the integrator provides (0..{MAX_GIVEN}): the controller "
        "reads x, x', ... x^(N) and takes only the derivatives beyond from backward "
        "differences (method bdm, all-pole plants)",
    )
    parser.add_argument(
        "--lead",
        type=_lead,
        metavar="SAMPLES",
        help="with --given: samples of delay to compensate, exact (1/2: the zero-order hold)",
    )


def add_noise_arguments(parser, auto: bool = True) -> None:
    """The input-noise model (converters, additive noise, D/A; SI units): the precision
    report's assumptions in ``generate`` and ``design``, the model ``--auto`` designs for.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    auto : bool
        Also ``--auto`` and ``--trajectory-rms``.
    """
    if auto:
        parser.add_argument(
            "--auto",
            action="store_true",
            help="choose method, accuracy, taps and derivative sources that minimize the "
            "predicted tracking error under the input-noise model; print every candidate",
        )
    parser.add_argument(
        "--input-bits",
        type=_bits,
        metavar="N",
        help=f"A/D bits of x, 1..{MAX_BITS} (default {defaults['converter.bits']})",
    )
    parser.add_argument(
        "--input-range",
        type=positive_float,
        metavar="V",
        dest="input_range_v",
        help=f"A/D range +-V volts (default {defaults['converter.range_v']:g})",
    )
    parser.add_argument(
        "--metres-per-volt",
        type=positive_float,
        metavar="M",
        help=f"converter scaling in m/V (default {defaults['converter.stroke_m']:g}/"
        f"{defaults['converter.range_v']:g}: full scale = the paper's "
        "+-152.4 mm stroke)",
    )
    parser.add_argument(
        "--input-noise-rms",
        type=_noise_list,
        metavar="M[,M1,M2]",
        help="additive white noise per sample before the A/D, in m (one value: on x; or "
        "one per input x, x', x'') (default 0)",
    )
    parser.add_argument(
        "--converter",
        metavar="LIST",
        dest="converters",
        help="converters of derivative inputs, e.g. \"x'=18:0.5,x''=16:10:1e-4,d3=0\": "
        "NAME=BITS:RANGE[:RMS] (an A/D over +-RANGE in the input's units, plus additive RMS) "
        "or NAME=RMS (no converter); NAME x', x'', ... or d1, d2, ...; an input not listed "
        "reads through an A/D like x's (same bits and range, in its own units)",
    )
    parser.add_argument(
        "--output-range",
        type=positive_float,
        metavar="V",
        dest="output_range_v",
        help=f"D/A range +-V volts (default {defaults['converter.range_v']:g})",
    )
    parser.add_argument(
        "--output-bits",
        type=_bits,
        metavar="N",
        help=f"D/A bits, 1..{MAX_BITS} (default {defaults['converter.bits']})",
    )
    parser.add_argument(
        "--command-per-volt",
        type=positive_float,
        metavar="U",
        help="command units (those of the plant input) per D/A volt (default: --metres-per-volt)",
    )
    parser.add_argument(
        "--noise-band",
        type=_low_high,
        metavar="LO,HI",
        dest="band_hz",
        help="band of the in-band model error in Hz (default "
        + ",".join(f"{f:g}" for f in defaults["noise.band_hz"])
        + ")",
    )
    if auto:
        parser.add_argument(
            "--trajectory-rms",
            type=positive_float,
            metavar="M",
            help="RMS of the band-limited white noise the tracking error is predicted on "
            "(default 0.254 mm, the paper's test signal)",
        )


def add_design_arguments(parser, model_required: bool = True) -> None:
    """MODEL plus the design options of ``ffgen design`` (overriding a TOML file's values).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    model_required : bool
        MODEL is required; False: optional, default avgA.
    """
    parser.add_argument(
        "model",
        metavar="MODEL",
        nargs=None if model_required else "?",
        default=None if model_required else "avgA",
        help="built-in name (0.0A, 2.5A, avgA, fig5), an expression in s such "
        "as '1.6e7/((s+151.7)*(s^2+250.4*s+1.061e5))', or a TOML design file",
    )
    parser.add_argument(
        "--fs",
        type=positive_float,
        help=f"sampling rate in Hz (default {defaults['ffgen.fs']:g})",
    )
    parser.add_argument(
        "--method", choices=METHODS, help="how the improper inverse is made causal (default bdm)"
    )
    parser.add_argument("--accuracy", type=int, help="BDM accuracy order (default 2)")
    parser.add_argument(
        "--discretization",
        choices=DISCRETIZATIONS,
        help="discretization of the proper parts (default tustin)",
    )
    parser.add_argument("--prewarp", type=float, metavar="HZ", help="Tustin prewarp frequency")
    parser.add_argument(
        "--zpetc",
        action="store_true",
        default=None,
        help="use ZPETC (Eqs. 16-20) for right-half-plane zeros of the plant",
    )
    parser.add_argument("--lowpass-order", type=int, help="low-pass filter order (Eq. 11)")
    parser.add_argument(
        "--lowpass-cutoff",
        type=positive_float,
        metavar="HZ",
        help="low-pass filter cut-off in Hz (Eq. 11)",
    )
    parser.add_argument("--name", help="design name (a C identifier)")
    add_source_arguments(parser)


def add_format_argument(parser, choices=("text", "json")) -> None:
    """``--format``: how the command prints its result (the first choice by default).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    choices : tuple of str
        The formats offered.
    """
    parser.add_argument(
        "--format",
        choices=choices,
        default=choices[0],
        help=f"output format (default {choices[0]})",
    )


def add_adaptive_arguments(parser) -> None:
    """``--adaptive`` and its tuning options.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    g = parser.add_argument_group("adaptive feedforward (--adaptive)")
    g.add_argument(
        "--adaptive",
        action="store_true",
        help="adapt the derivative-form inverse online from the measured displacement",
    )
    g.add_argument("--law", choices=LAWS, help="adaptation law (default gradient)")
    g.add_argument("--forgetting", type=float, metavar="L", help="RLS forgetting in (0, 1]")
    g.add_argument("--gain", type=float, metavar="G", help="normalized-gradient gain in (0, 2)")
    g.add_argument("--p0", type=float, metavar="P", help="RLS initial covariance (normalized)")
    g.add_argument(
        "--bounds",
        type=comma_pair(float, "LOW,HIGH (e.g. 0.2,5)"),
        metavar="LO,HI",
        help="bounds of theta / theta0 (default 0.2,5)",
    )
    g.add_argument("--dead-zone", type=float, metavar="E", help="no update below |e| = E")
    g.add_argument(
        "--sensor-noise", type=float, metavar="M", help="RMS noise on x_m (sizes the dead zone)"
    )
    g.add_argument("--filter-hz", type=float, metavar="HZ", help="regression filter cut-off")
    g.add_argument(
        "--adapt",
        type=comma_list(int, "derivative orders like 0,1,2"),
        metavar="K,K",
        help="derivatives adapted (0,1,2,3)",
    )
    g.add_argument(
        "--u-max",
        type=float,
        metavar="U",
        help="command bound in command units (default: the D/A full scale, "
        f"{defaults['converter.stroke_m']:g} at the default converter; in rths 3.8 V)",
    )
