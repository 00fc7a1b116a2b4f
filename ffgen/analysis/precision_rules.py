"""The rules that refuse code against a precision report (:mod:`ffgen.analysis.precision`).

Each raises :class:`~ffgen.errors.PrecisionError` with one line that says the figures, why and
what to change; ``ffgen generate`` (:func:`ffgen.backends.generate.checked_report`) applies
them in this order, and ``--force`` / ``--force-float`` override:

* :func:`check_float`: float code whose input precision is not enough (any realization);
* :func:`check_error`: code whose predicted relative command error exceeds the bound;
* :func:`check_noise`: a command noise that saturates the D/A, ``SATURATION_SIGMAS`` (3)
  times its predicted RMS (the inputs' noise through the controller plus the D/A's own step)
  at or above the D/A half-range: a Gaussian noise alone then clips more than 0.27 % of the
  samples, and the loop sees a saturated actuator, not a controller.
"""

from __future__ import annotations

import math

from ffgen.analysis.precision import PrecisionReport, _g, _share
from ffgen.analysis.precision_options import SATURATION_SIGMAS
from ffgen.errors import PrecisionError

__all__ = ["check_float", "check_error", "check_noise"]


def check_float(report: PrecisionReport, name: str, force_float: bool = False) -> None:
    """Raise :class:`~ffgen.errors.PrecisionError` when float code is requested for a design
    whose input precision in float is not enough (the realization cannot fix that).

    Parameters
    ----------
    report : PrecisionReport
        The design's precision report.
    name : str
        The design's name, for the message.
    force_float : bool
        Generate float code anyway.
    """
    if report.float_ok or force_float:
        return
    raise PrecisionError(
        f"float refused for {name}: the input's own float rounding through the noise gain "
        f"{_g(report.noise_gain)} gives an expected relative command error of "
        f"{_g(report.input_error_float)}, above the bound {report.options.float_bound:g}, in any "
        "realization (lower accuracy or fs would reduce it); use double, or --force-float"
    )


def check_error(
    report: PrecisionReport, name: str, precision: str, realization: str, force: bool = False
) -> None:
    """Raise :class:`~ffgen.errors.PrecisionError` when the predicted error of the code
    exceeds the bound of ``precision``.

    Double: the chosen realization's error and the input precision together; the message
    names the cause and the remedy (the input precision: lower accuracy or fs, i.e. fewer
    derivatives from samples; the direct form's rounding: ``--realization difference``).
    Float: the realization's error only (the input precision is :func:`check_float`'s).
    ``force`` generates anyway.

    Parameters
    ----------
    report : PrecisionReport
        The design's precision report.
    name : str
        The design's name, for the message.
    precision : {"double", "float"}
        The arithmetic of the code.
    realization : {"direct", "difference"}
        How the step is evaluated.
    force : bool
        Generate anyway.
    """
    bound = report.options.bound(precision)
    inp = getattr(report, f"input_error_{precision}")
    predicted = report.checked_error(realization, precision)
    if force or (predicted is not None and predicted <= bound):
        return
    head = (
        f"{precision} code refused for {name}: predicted relative command error "
        f"{_g(predicted)} in the {realization} form exceeds the bound {bound:g}"
    )
    if not report.stable:
        why = "the denominator A is unstable, so errors grow without bound"
    elif precision == "double" and (inp is None or inp > bound):
        why = (
            f"the input's own {precision} rounding through the noise gain "
            f"{_g(report.noise_gain)} gives {_g(inp)} in any realization; lower the accuracy "
            "or fs (fewer derivatives from samples)"
        )
    elif realization == "direct":
        why = (
            f"the direct form's taps cancel {_g(report.cancellation_ratio)}-fold (their "
            f"rounded sum gives the DC gain {report.dc_gain_direct:.4g} instead of "
            f"{report.dc_gain:.4g}); use --realization difference"
        )
    else:
        why = "rounding in the recursion over A; lower fs or the filter order"
    raise PrecisionError(f"{head}: {why}, or --force")


def check_noise(report: PrecisionReport, name: str, force: bool = False) -> None:
    """Raise :class:`~ffgen.errors.PrecisionError` when the predicted command noise would
    saturate the D/A (:attr:`PrecisionReport.da_saturating`: ``SATURATION_SIGMAS`` times its
    RMS at or above the D/A half-range); ``force`` generates anyway.

    Parameters
    ----------
    report : PrecisionReport
        The design's precision report.
    name : str
        The design's name, for the message.
    force : bool
        Generate anyway.
    """
    if force or not report.da_saturating:
        return
    p, half = report.noise, report.options.command_range_m
    clipped = 100.0 * math.erfc(half / (p.command_noise_rms * math.sqrt(2.0)))
    raise PrecisionError(
        f"{name} refused: the predicted command noise {_g(p.command_noise_rms)} RMS is "
        f"{_share(p.da_share)} the D/A half-range {half:.4g}, and {SATURATION_SIGMAS:g} x RMS "
        f"at or above it saturates the D/A ({clipped:.3g}% of the samples clip for Gaussian "
        f"noise; noise gain {_g(report.noise_gain)}); take fewer derivatives from samples "
        "(lower accuracy or fs, derivatives from the integrator with --given, a noise-bounded "
        "fit with ffgen fit --noise-gain-max) or use more converter bits, or --force"
    )
