"""Options and output shared by the CLI commands."""

from __future__ import annotations

import argparse
import json
import math
import sys
from fractions import Fraction

from ffgen.analysis.input_noise import MAX_BITS, NoiseModel
from ffgen.config.described import (
    DescribedController,
    load_controller,
    load_spec,
    precision_options,
)
from ffgen.defaults import defaults
from ffgen.derive.design import DISCRETIZATIONS, METHODS
from ffgen.derive.sources import MAX_GIVEN
from ffgen.errors import EvaluationError

__all__ = [
    "add_design_arguments",
    "add_source_arguments",
    "add_noise_arguments",
    "noise_model_from_args",
    "spec_from_args",
    "design_overrides",
    "described_from_args",
    "precision_options",
    "add_format_argument",
    "emit",
    "positive_float",
    "nonnegative_float",
]


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0 (fs, frequencies)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive finite number")
    return value


def nonnegative_float(text: str) -> float:
    """argparse type: a finite number >= 0 (noise levels)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number >= 0")
    return value


def _integer_in(low: int, high: int):
    """argparse type: an integer in low..high."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text!r} must be an integer in {low}..{high}")
        return value

    return parse


_given = _integer_in(0, MAX_GIVEN)
_bits = _integer_in(1, MAX_BITS)


def _lead(text: str) -> str:
    """argparse type: samples of delay, exact ("1/2", "0.25", "1"), kept as text."""
    try:
        value = Fraction(text.strip())
    except (ValueError, ZeroDivisionError):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of samples like 1/2") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0 samples")
    return text.strip()


def _noise_list(text: str) -> tuple:
    """argparse type: one RMS (for x) or one per input, comma separated."""
    return tuple(nonnegative_float(part.strip()) for part in text.split(","))


def add_source_arguments(parser) -> None:
    """``--given N`` and ``--lead SAMPLES``: the derivative-source design."""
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


def band_pair(text: str) -> tuple:
    """argparse type: ``LOW,HIGH`` or ``HIGH`` in Hz (the options check the values)."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (1, 2):
        raise argparse.ArgumentTypeError(f"{text!r}: want LOW,HIGH or HIGH in Hz")
    return (0.0, values[0]) if len(values) == 1 else tuple(values)


def add_noise_arguments(parser, auto: bool = True) -> None:
    """The input-noise model (converters, additive noise, D/A; SI units): the precision
    report's assumptions in ``generate`` and ``design``, the model ``--auto`` designs for."""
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
        type=band_pair,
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


NOISE_KEYS = (
    "input_bits",
    "input_range_v",
    "metres_per_volt",
    "converters",
    "output_bits",
    "output_range_v",
    "command_per_volt",
    "band_hz",
)
"""The PrecisionOptions fields that :func:`add_noise_arguments` sets by name."""


def noise_settings(args) -> dict:
    """The PrecisionOptions fields given on the command line; ``--input-noise-rms`` as
    ``input_noise_rms_m`` (its first value, on x) and ``derivative_noise_rms`` (the others)."""
    given = {k: getattr(args, k) for k in NOISE_KEYS if getattr(args, k, None) is not None}
    listed = getattr(args, "input_noise_rms", None)
    if listed:
        given["input_noise_rms_m"] = listed[0]
        if len(listed) > 1:
            given["derivative_noise_rms"] = tuple(listed[1:])
    return given


def noise_model_from_args(args, fs: float, given: int | None = None) -> NoiseModel:
    """The NoiseModel of the options: one input per derivative 0..given (x alone for None),
    built by the precision report's own :meth:`PrecisionOptions.noise_model` (the same
    converters, additive noise and D/A as the report assumes)."""
    top = 0 if given is None else given
    listed = getattr(args, "input_noise_rms", None) or ()
    if len(listed) > top + 1:
        raise EvaluationError(
            f"--input-noise-rms: one value, or one per input x..x^({top}) ({top + 1}), "
            f"got {len(listed)}"
        )
    return precision_options(noise_settings(args)).noise_model(fs, tuple(range(top + 1)))


NOISE_OPTIONS = {
    "input_bits": "--input-bits",
    "input_range_v": "--input-range",
    "metres_per_volt": "--metres-per-volt",
    "input_noise_rms": "--input-noise-rms",
    "converters": "--converter",
    "output_range_v": "--output-range",
    "output_bits": "--output-bits",
    "command_per_volt": "--command-per-volt",
    "band_hz": "--noise-band",
    "trajectory_rms": "--trajectory-rms",
}


def auto_conflicts(
    args, auto: bool, chosen=("method", "accuracy", "lead"), noise_needs_auto: bool = True
) -> None:
    """Refuse options that ``--auto`` chooses itself, and (``noise_needs_auto``) noise options
    without ``--auto``."""
    if auto:
        given = ["--" + k.replace("_", "-") for k in chosen if getattr(args, k, None) is not None]
        if given:
            which = "it" if len(given) == 1 else "them"
            raise EvaluationError(f"--auto chooses {', '.join(given)} itself: drop {which}")
        return
    if not noise_needs_auto:
        return
    given = [flag for key, flag in NOISE_OPTIONS.items() if getattr(args, key, None) is not None]
    if given:
        raise EvaluationError(f"{', '.join(given)} describe the noise for --auto: add --auto")


def controller_lines(ctrl) -> list:
    """A controller's taps, one line per input (x, x', ...), for the text output."""
    parts = ctrl.parts
    if len(parts) == 1 and parts[0] is ctrl:  # one filter on x: it is its own one part
        return [
            f"{ctrl.name}: method {ctrl.method}, fs = {ctrl.fs:g} Hz",
            "b (ascending powers of z^-1) = [" + ", ".join(repr(v) for v in ctrl.b) + "]",
            "a = [" + ", ".join(repr(v) for v in ctrl.a) + "]",
        ]
    lines = [f"{ctrl.name}: method {ctrl.method}, fs = {ctrl.fs:g} Hz, u = sum_i G_i(z) x^(i)"]
    for name, part in zip(ctrl.inputs, parts):
        lines.append(f"{name}: b = [" + ", ".join(repr(v) for v in part.b) + "]")
        if len(part.a) > 1:
            lines.append(f"{name}: a = [" + ", ".join(repr(v) for v in part.a) + "]")
    return lines


def add_design_arguments(parser, model_required: bool = True) -> None:
    """MODEL plus the design options of ``ffgen design`` (overriding a TOML file's values)."""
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


load_model_or_file = load_spec  # the settings of MODEL (a design file, or a plant)


def design_overrides(args) -> dict:
    """The design options given on the command line, as DesignSpec fields (None: not given).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options of :func:`add_design_arguments` (missing ones count as not given).
    """
    keys = dict(
        fs="fs",
        method="method",
        accuracy="accuracy",
        discretization="discretization",
        prewarp_hz="prewarp",
        zpetc="zpetc",
        lowpass_order="lowpass_order",
        lowpass_cutoff_hz="lowpass_cutoff",
        name="name",
        given="given",
        lead="lead",
    )
    return {field: getattr(args, option, None) for field, option in keys.items()}


def described_from_args(args, **options) -> DescribedController:
    """The controller MODEL (name, expression or TOML file) describes, with the options given.

    Parameters
    ----------
    args : argparse.Namespace
        ``args.model`` and the options of :func:`add_design_arguments`.
    **options
        ``fit`` and ``codegen`` overrides of :func:`ffgen.config.described.load_controller`.
    """
    return load_controller(args.model, design=design_overrides(args), **options)


def spec_from_args(args):
    """A DesignSpec from MODEL (name, expression or TOML file) and the options given.

    Parameters
    ----------
    args : argparse.Namespace
        ``args.model`` and the options of :func:`add_design_arguments`.
    """
    return described_from_args(args).spec


def add_format_argument(parser, choices=("text", "json")) -> None:
    parser.add_argument(
        "--format",
        choices=choices,
        default=choices[0],
        help=f"output format (default {choices[0]})",
    )


def finite_json(data) -> str:
    """``data`` as JSON text, built whole before anything is printed.

    JSON has no NaN or infinity: such a value is written as null and its place listed, with
    the value, under the top-level key ``"not_finite"`` (e.g. the DC gain of an integrator).
    """
    places = {}

    def clean(value, place):
        if isinstance(value, float) and not math.isfinite(value):
            places[place or "$"] = repr(value)
            return None
        if isinstance(value, dict):
            return {k: clean(v, f"{place}.{k}" if place else str(k)) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(v, f"{place}[{i}]") for i, v in enumerate(value)]
        return value

    cleaned = clean(data, "")
    if places and isinstance(cleaned, dict):
        cleaned["not_finite"] = places
    return json.dumps(cleaned, indent=2, allow_nan=False) + "\n"


def emit(data, text: str, fmt: str) -> None:
    """Print the result: JSON (full double precision) or the text form, in one write."""
    out = finite_json(data) if fmt == "json" else (text if text.endswith("\n") else text + "\n")
    sys.stdout.write(out)
    sys.stdout.flush()
