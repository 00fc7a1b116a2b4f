"""Options and output shared by the CLI commands."""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from fractions import Fraction

from ffgen.analysis.input_noise import MAX_BITS, Converter, InputNoise, NoiseModel
from ffgen.analysis.precision import PrecisionOptions
from ffgen.config.designfile import DesignSpec, load_design_file
from ffgen.derive.design import DISCRETIZATIONS, METHODS
from ffgen.derive.plant import as_plant
from ffgen.derive.sources import MAX_GIVEN
from ffgen.errors import EvaluationError

__all__ = [
    "add_design_arguments",
    "add_source_arguments",
    "add_noise_arguments",
    "noise_model_from_args",
    "spec_from_args",
    "add_format_argument",
    "emit",
    "positive_float",
    "nonnegative_float",
]

DEFAULT_NOISE = PrecisionOptions()  # the precision report's converter: 18 bits, +-3.8 V, m/V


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


def _given(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 0 <= value <= MAX_GIVEN:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer in 0..{MAX_GIVEN}")
    return value


def _lead(text: str) -> str:
    """argparse type: samples of delay, exact ("1/2", "0.25", "1"), kept as text."""
    try:
        value = Fraction(text.strip())
    except (ValueError, ZeroDivisionError):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of samples like 1/2") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0 samples")
    return text.strip()


def _bits(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 1 <= value <= MAX_BITS:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer in 1..{MAX_BITS}")
    return value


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


def add_noise_arguments(parser, auto: bool = True) -> None:
    """The input-noise model of ``--auto`` (converters and additive noise, SI units)."""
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
        help=f"A/D (and D/A) bits, 1..{MAX_BITS} (default {DEFAULT_NOISE.input_bits})",
    )
    parser.add_argument(
        "--input-range",
        type=positive_float,
        metavar="V",
        dest="input_range_v",
        help=f"A/D range +-V volts (default {DEFAULT_NOISE.input_range_v:g})",
    )
    parser.add_argument(
        "--metres-per-volt",
        type=positive_float,
        metavar="M",
        help="converter scaling in m/V (default 0.1524/3.8: full scale = the paper's "
        "+-152.4 mm stroke); a derivative input's A/D reads 1 (m/s^k)/V per m/V",
    )
    parser.add_argument(
        "--input-noise-rms",
        type=_noise_list,
        metavar="M[,M1,M2]",
        help="additive white noise per sample before the A/D, in m (one value: on x; or "
        "one per input x, x', x'') (default 0)",
    )
    parser.add_argument(
        "--output-range",
        type=positive_float,
        metavar="V",
        dest="output_range_v",
        help="D/A range +-V volts (default: the A/D range)",
    )
    parser.add_argument(
        "--trajectory-rms",
        type=positive_float,
        metavar="M",
        help="RMS of the band-limited white noise the tracking error is predicted on "
        "(default 0.254 mm, the paper's test signal)",
    )


def noise_model_from_args(args, fs: float, given: int | None = None) -> NoiseModel:
    """The NoiseModel of the options: one input per derivative 0..given (x alone for None).

    Each converter quantizes to 2 range / 2^bits volts (the precision report's LSB) times
    ``metres_per_volt`` and clips at +-range; the D/A on the command has the same bits.
    """
    bits = getattr(args, "input_bits", None) or DEFAULT_NOISE.input_bits
    rng = getattr(args, "input_range_v", None) or DEFAULT_NOISE.input_range_v
    mpv = getattr(args, "metres_per_volt", None) or DEFAULT_NOISE.metres_per_volt
    out = getattr(args, "output_range_v", None) or rng
    top = 0 if given is None else given
    rms = getattr(args, "input_noise_rms", None) or (0.0,)
    if len(rms) == 1:
        rms = rms + (0.0,) * top
    if len(rms) != top + 1:
        raise EvaluationError(
            f"--input-noise-rms: one value, or one per input x..x^({top}) ({top + 1}), "
            f"got {len(rms)}"
        )
    adc = Converter(bits, rng * mpv, 2.0 * rng * mpv / 2.0**bits)
    dac = Converter(bits, out * mpv, 2.0 * out * mpv / 2.0**bits)
    return NoiseModel(tuple(InputNoise(k, adc, rms[k]) for k in range(top + 1)), dac, fs)


NOISE_OPTIONS = {
    "input_bits": "--input-bits",
    "input_range_v": "--input-range",
    "metres_per_volt": "--metres-per-volt",
    "input_noise_rms": "--input-noise-rms",
    "output_range_v": "--output-range",
    "trajectory_rms": "--trajectory-rms",
}


def auto_conflicts(args, auto: bool, chosen=("method", "accuracy", "lead")) -> None:
    """Refuse options that ``--auto`` chooses itself, and noise options without ``--auto``."""
    if auto:
        given = ["--" + k.replace("_", "-") for k in chosen if getattr(args, k, None) is not None]
        if given:
            which = "it" if len(given) == 1 else "them"
            raise EvaluationError(f"--auto chooses {', '.join(given)} itself: drop {which}")
        return
    given = [flag for key, flag in NOISE_OPTIONS.items() if getattr(args, key, None) is not None]
    if given:
        raise EvaluationError(f"{', '.join(given)} describe the noise for --auto: add --auto")


def controller_lines(ctrl) -> list:
    """A controller's taps, one line per input (x, x', ...), for the text output."""
    parts = getattr(ctrl, "parts", None)
    if parts is None:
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
    parser.add_argument("--fs", type=positive_float, help="sampling rate in Hz (default 2000)")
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


def load_model_or_file(model: str) -> DesignSpec:
    """The settings of MODEL: a TOML design file (``*.toml``), or a plant with the defaults."""
    if model.endswith(".toml"):
        return load_design_file(model)
    return DesignSpec(plant=as_plant(model))


def spec_from_args(args):
    """A DesignSpec from MODEL (name, expression or TOML file) and the options given."""
    spec = load_model_or_file(args.model)
    overrides = {
        k: v
        for k, v in dict(
            fs=args.fs,
            method=args.method,
            accuracy=args.accuracy,
            discretization=args.discretization,
            prewarp_hz=args.prewarp,
            zpetc=args.zpetc,
            lowpass_order=args.lowpass_order,
            lowpass_cutoff_hz=args.lowpass_cutoff,
            name=args.name,
            given=getattr(args, "given", None),
            lead=getattr(args, "lead", None),
        ).items()
        if v is not None
    }
    return replace(spec, **overrides)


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
