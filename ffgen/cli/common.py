"""Options and output shared by the CLI commands."""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace

from ffgen.config.designfile import DesignSpec, load_design_file
from ffgen.derive.design import DISCRETIZATIONS, METHODS
from ffgen.derive.plant import as_plant

__all__ = [
    "add_design_arguments",
    "spec_from_args",
    "add_format_argument",
    "emit",
    "positive_float",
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
