"""What the commands share when they run: the design, noise model and output of the options.

The options themselves (argparse types and groups) are in :mod:`ffgen.cli.arguments`, which
loads nothing heavy; this module loads the design layers, so only a running command imports it.
"""

from __future__ import annotations

import json
import math
import sys

from ffgen.analysis.input_noise import NoiseModel
from ffgen.config.described import (
    DescribedController,
    load_controller,
    load_spec,
    precision_options,
)
from ffgen.errors import DesignError, EvaluationError

__all__ = [
    "noise_settings",
    "precision_options",
    "noise_model_from_args",
    "auto_conflicts",
    "auto_choice",
    "controller_lines",
    "load_model_or_file",
    "spec_from_args",
    "design_overrides",
    "described_from_args",
    "finite_json",
    "emit",
]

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
"""The PrecisionOptions fields that :func:`ffgen.cli.arguments.add_noise_arguments` sets."""


def noise_settings(args) -> dict:
    """The PrecisionOptions fields given on the command line; ``--input-noise-rms`` as
    ``input_noise_rms_m`` (its first value, on x) and ``derivative_noise_rms`` (the others).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (missing ones count as not given).
    """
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
    converters, additive noise and D/A as the report assumes).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed noise options.
    fs : float
        Sampling rate in Hz.
    given : int, optional
        Highest derivative read from the integrator (None: x alone).
    """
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
    without ``--auto``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    auto : bool
        Whether ``--auto`` was given.
    chosen : tuple of str
        The option names ``--auto`` chooses.
    noise_needs_auto : bool
        Whether the noise options mean anything without ``--auto``.
    """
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


def auto_choice(args, spec) -> tuple:
    """``(choice, controller)`` of ``--auto``: every candidate predicted under the noise model
    of the options, the best one named as the design asks (``design`` prints it, ``generate``
    writes it: the same controller).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (noise model, ``--band``, ``--trajectory-rms``).
    spec : DesignSpec
        The design settings (plant, fs, name, derivative sources).
    """
    from ffgen.designers.selection import choose_design  # lazy: only --auto needs it

    auto_conflicts(args, auto=True)
    if spec.method != "bdm" or spec.lead is not None:
        raise DesignError("--auto chooses the method and the lead: drop them from the design")
    noise = noise_model_from_args(args, spec.fs, spec.given)
    band = (0.0, args.band) if getattr(args, "band", None) else None
    rms = getattr(args, "trajectory_rms", None)
    choice = choose_design(
        spec.plant, spec.fs, noise, band=band, given=spec.given, **({"rms": rms} if rms else {})
    )
    ctrl = choice.controller.with_name(spec.name) if spec.name else choice.controller
    return choice, ctrl


def controller_lines(ctrl) -> list:
    """A controller's taps, one line per input (x, x', ...), for the text output.

    Parameters
    ----------
    ctrl : Controller
        A feedforward (one part) or a derivative-sourced controller.
    """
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


def finite_json(data) -> str:
    """``data`` as JSON text, built whole before anything is printed.

    JSON has no NaN or infinity: such a value is written as null and its place listed, with
    the value, under the top-level key ``"not_finite"`` (e.g. the DC gain of an integrator).

    Parameters
    ----------
    data : dict
        The result.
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
    """Print the result: JSON (full double precision) or the text form, in one write.

    Parameters
    ----------
    data : dict
        The result, for ``--format json``.
    text : str
        The text form.
    fmt : {"text", "json"}
        The output format.
    """
    out = finite_json(data) if fmt == "json" else (text if text.endswith("\n") else text + "\n")
    sys.stdout.write(out)
    sys.stdout.flush()
