"""Precision report of a discrete feedforward controller: how much its taps amplify noise and
rounding, which realization of the step keeps the arithmetic exact enough, and whether float
is good enough (docs/lab-code.md).

For G_FF(z) = B/A with impulse response h (h = b for a FIR design), judged against the
**exact** taps and the **exact** DC gain B(1)/A(1), never their rounded values, the report
separates two causes of error:

* **realization error**, the rounding inside the step. The direct form
  ``u = sum b_k x_{i-k} - sum a_k u_{i-k}`` loses about u times the cancellation ratio
  ``sum|b| / |sum b|``, and its rounded taps no longer sum to the DC gain. The difference form
  ``u = sum w_k nabla^k x_i - sum a_k u_{i-k}`` (``nabla x_i = x_i - x_{i-1}``; w: the taps of
  B in powers of ``nabla = 1 - z^-1``, :func:`difference_weights`) keeps every term well
  scaled: differences of nearby samples are exact, ``nabla^k`` of a constant is 0 and
  ``w_0 = B(1)``. Both are predicted (:func:`rounding_error`); the difference form fixes this.
* **input-precision error**, the input's own rounding in the working precision through the
  noise gain ``sqrt(sum h^2)`` (the one definition: white input noise RMS -> command noise
  RMS). No realization fixes it; only fewer derivatives from samples do (lower accuracy or fs).

The same noise gain turns the quantization of the desired displacement (an A/D of
``input_bits`` over ``+-input_range_v`` volts at ``metres_per_volt``; by default full scale is
the paper's +-152.4 mm stroke, an assumption) into command noise; above
``noise_warn_fraction`` of the command range (the same +-range) a warning is due. Model
regime: a displacement near ``input_magnitude_m`` varying slowly compared with fs (RTHS).

Rules (``ffgen.backends.generate``): the realization is the direct form unless its predicted
error exceeds the bound of the precision (``double_bound``, ``float_bound``); code whose
predicted error still exceeds it is refused unless forced (:func:`check_error`). Float is
refused on the input precision (:func:`check_float`), never on the realization error.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ffgen.analysis.rounding import (
    REALIZATIONS,
    UNIT_ROUNDOFF,
    difference_weights,
    exact_taps,
    impulse_response,
    input_error,
    realization_error,
    rounded_dc_gain,
    rounded_taps,
    rounding_error,
)
from ffgen.errors import PrecisionError

__all__ = [
    "PrecisionOptions",
    "PrecisionReport",
    "REALIZATIONS",
    "precision_report",
    "rounding_error",
    "input_error",
    "impulse_response",
    "exact_taps",
    "difference_weights",
    "rounded_taps",
    "check_float",
    "check_error",
    "UNIT_ROUNDOFF",
]

STROKE_M = 0.1524
"""Half-stroke of the paper's actuator (+-152.4 mm, +-6 in), used for the default scaling."""


@dataclass(frozen=True)
class PrecisionOptions:
    """Assumptions and bounds of the precision report (all SI; see the module docstring).

    ``double_bound`` (default 1e-6: a fraction of one step of an 18-bit converter, 3.8e-6 of
    its range) and ``float_bound`` (1e-4) bound the expected relative command error of double
    and float code; ``noise_warn_fraction`` (1 %) is the share of the command range that
    quantization noise may take before ``ffgen generate`` warns.
    """

    input_bits: int = 18
    input_range_v: float = 3.8
    metres_per_volt: float = STROKE_M / 3.8
    input_magnitude_m: float = 0.01
    float_bound: float = 1e-4
    double_bound: float = 1e-6
    noise_warn_fraction: float = 0.01

    def __post_init__(self):
        if (
            isinstance(self.input_bits, bool)
            or not isinstance(self.input_bits, int)
            or not 1 <= self.input_bits <= 64
        ):
            raise PrecisionError(f"input_bits must be an integer in 1..64, not {self.input_bits!r}")
        for key in (
            "input_range_v",
            "metres_per_volt",
            "input_magnitude_m",
            "float_bound",
            "double_bound",
            "noise_warn_fraction",
        ):
            value = getattr(self, key)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not (math.isfinite(value) and value > 0)
            ):
                raise PrecisionError(f"{key} must be a positive finite number, not {value!r}")

    @property
    def lsb_m(self) -> float:
        """One A/D step in metres: 2 * range / 2^bits * scaling."""
        return 2.0 * self.input_range_v / 2.0**self.input_bits * self.metres_per_volt

    @property
    def command_range_m(self) -> float:
        """Half-range of the command in metres (the converter's +-range at the same scaling)."""
        return self.input_range_v * self.metres_per_volt

    def bound(self, precision: str) -> float:
        """The bound on the expected relative command error of ``precision`` code."""
        return self.double_bound if precision == "double" else self.float_bound


@dataclass(frozen=True)
class PrecisionReport:
    """Figures of :func:`precision_report`; ``None`` stands for 'unbounded' (unstable A).

    ``rel_error_<p>`` / ``rel_error_bound_<p>`` are the expected / worst-case relative command
    errors of the direct form in precision p (realization and input precision together);
    ``<realization>_error_<p>`` the realization part alone and ``input_error_<p>`` the
    input-precision part, for either realization.
    """

    n_taps: int
    is_fir: bool
    impulse_length: int
    stable: bool
    dc_gain: float
    dc_gain_direct: float
    cancellation_ratio: float | None
    noise_gain: float | None
    lsb_m: float
    command_noise_rms_m: float | None
    command_error_max_m: float | None
    noise_fraction: float | None
    rel_error_float: float | None
    rel_error_double: float | None
    rel_error_bound_float: float | None
    rel_error_bound_double: float | None
    direct_error_float: float | None
    direct_error_double: float | None
    difference_error_float: float | None
    difference_error_double: float | None
    input_error_float: float | None
    input_error_double: float | None
    float_ok: bool
    options: PrecisionOptions

    def to_dict(self) -> dict:
        out = asdict(self)
        out["options"] = asdict(self.options)
        return out

    def realization_error(self, realization: str, precision: str) -> float | None:
        """Expected relative command error of the step's arithmetic alone."""
        return getattr(self, f"{realization}_error_{precision}")

    def predicted_error(self, realization: str, precision: str) -> float | None:
        """Expected relative command error of the code: realization and input precision
        (None: unbounded, an unstable A or coefficients beyond the range of ``precision``)."""
        parts = (
            self.realization_error(realization, precision),
            getattr(self, f"input_error_{precision}"),
        )
        return None if None in parts else math.hypot(*parts)

    def default_realization(self, precision: str) -> str:
        """ "direct", unless its predicted error exceeds the bound of ``precision``."""
        direct = self.predicted_error("direct", precision)
        if direct is None or direct > self.options.bound(precision):
            return "difference"
        return "direct"

    @property
    def noise_warning(self) -> bool:
        """True when quantization noise takes more than ``noise_warn_fraction`` of the range."""
        return (
            self.noise_fraction is not None
            and self.noise_fraction > self.options.noise_warn_fraction
        )

    def warning_text(self, name: str) -> str | None:
        """The one-line warning about command noise, or None when there is nothing to say."""
        if not self.noise_warning:
            return None
        o = self.options
        return (
            f"{name}: {o.input_bits}-bit input quantization gives "
            f"{_g(self.command_noise_rms_m)} m RMS of command noise "
            f"({_share(self.noise_fraction)} the +-{o.command_range_m:.4g} m command "
            f"range, noise gain {_g(self.noise_gain)}); fewer derivatives from samples "
            "(lower accuracy or fs) or a fit with a noise bound reduce it"
        )

    def checked_error(self, realization: str, precision: str) -> float | None:
        """What :func:`check_error` compares with the bound: in double the predicted error,
        in float the realization's alone (the input precision is :func:`check_float`'s)."""
        return (self.realization_error if precision == "float" else self.predicted_error)(
            realization, precision
        )

    def refused(self, precision: str, realization: str) -> bool:
        """True when code in ``precision`` and ``realization`` goes against this report."""
        value = self.checked_error(realization, precision)
        return (
            (precision == "float" and not self.float_ok)
            or value is None
            or value > self.options.bound(precision)
        )

    def lines(self, precision: str | None = None, realization: str | None = None) -> list[str]:
        """Human-readable report (the C header and ``ffgen generate`` print it); with
        ``precision`` and ``realization`` it ends with the verdict on that code."""
        o = self.options
        kind = "FIR" if self.is_fir else f"IIR, impulse response of {self.impulse_length} samples"
        out = [
            f"Precision report ({self.n_taps} numerator taps, {kind}; h = impulse response):",
            f"  DC gain sum(h) = {self.dc_gain:.10g} (exact); the rounded taps of the direct "
            f"form give {self.dc_gain_direct:.10g}",
        ]
        if not self.stable:
            out.append("  UNSTABLE denominator: noise and rounding errors grow without bound")
        out += [
            f"  cancellation ratio sum|h|/|sum h| = {_g(self.cancellation_ratio)}",
            f"  noise gain sqrt(sum h^2) = {_g(self.noise_gain)} "
            "(input noise RMS -> command noise RMS)",
            f"  input quantization: {o.input_bits}-bit A/D over +-{o.input_range_v:g} V at "
            f"{o.metres_per_volt:.4g} m/V (assumed scaling), LSB {_g(o.lsb_m)} m",
            f"    -> command noise {_g(self.command_noise_rms_m)} m RMS, "
            f"at most {_g(self.command_error_max_m)} m",
        ]
        if self.noise_warning:
            out.append(
                f"    WARNING: that is {_share(self.noise_fraction)} the "
                f"+-{o.command_range_m:.4g} m command range (warning above "
                f"{100 * o.noise_warn_fraction:g}%)"
            )
        out += [
            f"  expected relative command error, desired displacement near "
            f"{o.input_magnitude_m:g} m, slowly varying:",
            f"    direct form rounding:         float {_g(self.direct_error_float)}, "
            f"double {_g(self.direct_error_double)}",
            f"    difference form rounding:     float {_g(self.difference_error_float)}, "
            f"double {_g(self.difference_error_double)}",
            f"    input precision (any form):   float {_g(self.input_error_float)}, "
            f"double {_g(self.input_error_double)}",
            f"    direct form, all causes:      float {_g(self.rel_error_float)}, "
            f"double {_g(self.rel_error_double)}",
            f"    worst case (direct form):     float {_g(self.rel_error_bound_float)}, "
            f"double {_g(self.rel_error_bound_double)}",
        ]
        if realization is not None and precision is not None:
            out.append(
                f"  realization: {realization} form, predicted {precision} error "
                f"{_g(self.predicted_error(realization, precision))} (bound "
                f"{o.bound(precision):g})"
            )
        verdict = "acceptable" if self.float_ok else "REFUSED unless forced"
        out.append(f"  float: {verdict} (bound {o.float_bound:g} on the expected relative error)")
        if precision is not None:
            forced = (
                self.refused(precision, realization)
                if realization is not None
                else precision == "float" and not self.float_ok
            )
            out.append(
                f"  this code: {precision}" + (", FORCED against this report" if forced else "")
            )
        return out


def _g(value) -> str:
    return "unbounded" if value is None else f"{value:.3g}"


def _share(fraction: float) -> str:
    """``2% of`` or ``1.2e+03 times``: a share of the command range."""
    return f"{100 * fraction:.2g}% of" if fraction < 1 else f"{fraction:.3g} times"


def precision_report(ff, options: PrecisionOptions | None = None) -> PrecisionReport:
    """The precision report of a :class:`~ffgen.derive.feedforward.DiscreteFeedforward`."""
    o = options or PrecisionOptions()
    exact = exact_taps(ff)
    h, stable = impulse_response(ff.b, ff.a)
    dc_exact = sum(exact[0]) / sum(exact[1])
    dc = float(dc_exact)
    abs_sum = float(np.sum(np.abs(h))) if stable else None
    noise = float(math.sqrt(np.sum(h * h))) if stable else None
    ratio = None
    if stable:
        ratio = abs_sum / abs(dc) if dc != 0 else math.inf
        if ff.is_fir:  # exactly, from the exact taps
            ratio = float(sum(map(abs, exact[0])) / abs(dc_exact)) if dc else math.inf
    x = o.input_magnitude_m

    def finite(v):
        return None if v is None or not math.isfinite(v) else v

    fig = {}
    for p in ("float", "double"):
        for r in REALIZATIONS:
            fig[r, p] = (
                realization_error(ff.b, ff.a, p, x, r, exact, dc) if stable else (None, None)
            )
        fig["input", p] = input_error(h, p, x, dc) if stable else (None, None)

    def total(p, which):
        direct, inp = fig["direct", p][which], fig["input", p][which]
        if direct is None:
            return None
        return finite(math.hypot(direct, inp) if which == 0 else direct + inp)

    rms = None if noise is None else o.lsb_m / math.sqrt(12.0) * noise
    input_float = finite(fig["input", "float"][0])
    return PrecisionReport(
        n_taps=len(ff.b),
        is_fir=ff.is_fir,
        impulse_length=len(h),
        stable=stable,
        dc_gain=dc,
        dc_gain_direct=rounded_dc_gain(exact, "double", "direct"),
        cancellation_ratio=finite(ratio),
        noise_gain=noise,
        lsb_m=o.lsb_m,
        command_noise_rms_m=rms,
        command_error_max_m=None if abs_sum is None else o.lsb_m / 2.0 * abs_sum,
        noise_fraction=None if rms is None else rms / o.command_range_m,
        rel_error_float=total("float", 0),
        rel_error_double=total("double", 0),
        rel_error_bound_float=total("float", 1),
        rel_error_bound_double=total("double", 1),
        direct_error_float=finite(fig["direct", "float"][0]),
        direct_error_double=finite(fig["direct", "double"][0]),
        difference_error_float=finite(fig["difference", "float"][0]),
        difference_error_double=finite(fig["difference", "double"][0]),
        input_error_float=input_float,
        input_error_double=finite(fig["input", "double"][0]),
        float_ok=input_float is not None and input_float <= o.float_bound,
        options=o,
    )


# -- refusals --------------------------------------------------------------------------------------


def check_float(report: PrecisionReport, name: str, force_float: bool = False) -> None:
    """Raise :class:`~ffgen.errors.PrecisionError` when float code is requested for a design
    whose input precision in float is not enough (the realization cannot fix that)."""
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
