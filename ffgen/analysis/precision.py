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

The noise model of the inputs (:meth:`PrecisionOptions.noise_model`, an
:class:`~ffgen.analysis.input_noise.NoiseModel`) says what reaches the command: the desired
displacement x through an A/D of ``input_bits`` over ``+-input_range_v`` volts at
``metres_per_volt`` (by default full scale is the paper's +-152.4 mm stroke, an assumption; one
step is 2 range / 2^bits), plus additive noise (``input_noise_rms_m``, ``input_psd``); each
derivative input of a multi-input controller (``converters``) its own converter or none; and
the D/A on the output, ``output_bits`` over ``+-output_range_v`` volts at ``command_per_volt``
units of the plant input per volt (default: ``metres_per_volt``, so the command range is the
same +-152.4 mm). :func:`~ffgen.analysis.input_noise.predict` turns it into the command noise,
its share of the D/A range, the in-band model error and the tracking error through the plant;
the report's ``command_noise_rms_m`` is the inputs' part of that command noise (without the
D/A's own step). Above ``noise_warn_fraction`` of the D/A half-range a warning is due; at
``SATURATION_SIGMAS`` (3) times the command noise RMS reaching the half-range the D/A
saturates (a Gaussian command noise alone clips more than 0.27 % of the samples) and code is
refused unless forced (:func:`check_noise`). Model regime: a displacement near
``input_magnitude_m`` varying slowly compared with fs (RTHS).

A :class:`~ffgen.derive.sources.SourcedFeedforward` is judged part by part (one filter per
input): the noise of each input goes through its own part, and the rounding figures are those
of the worst part (the largest error, cancellation ratio and noise gain; None when any part is
unbounded; float acceptable only if every part is), each relative to that part's own output.

Rules (``ffgen.backends.generate``): the realization is the direct form unless its predicted
error exceeds the bound of the precision (``double_bound``, ``float_bound``); code whose
predicted error still exceeds it is refused unless forced. Float is refused on the input
precision, never on the realization error (:mod:`ffgen.analysis.precision_rules`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ffgen.analysis.input_noise import predict
from ffgen.analysis.precision_options import (
    SATURATION_SIGMAS,
    PrecisionOptions,
    input_name,
    parse_converters,
)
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
from ffgen.lti import noise_gain

__all__ = [
    "PrecisionOptions",
    "PrecisionReport",
    "REALIZATIONS",
    "SATURATION_SIGMAS",
    "precision_report",
    "parse_converters",
    "rounding_error",
    "input_error",
    "impulse_response",
    "exact_taps",
    "difference_weights",
    "rounded_taps",
    "UNIT_ROUNDOFF",
]


@dataclass(frozen=True)
class PrecisionReport:
    """Figures of :func:`precision_report`; ``None`` stands for 'unbounded' (unstable A).

    ``rel_error_<p>`` / ``rel_error_bound_<p>`` are the expected / worst-case relative command
    errors of the direct form in precision p (realization and input precision together);
    ``<realization>_error_<p>`` the realization part alone and ``input_error_<p>`` the
    input-precision part, for either realization. ``noise`` is the
    :class:`~ffgen.analysis.input_noise.Prediction` of the noise model (None: unbounded),
    ``derivatives`` the inputs, ``parts`` the reports of the parts of a multi-input controller
    (whose worst figures are the ones above, see the module docstring).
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
    noise: object = None
    derivatives: tuple = (0,)
    parts: tuple = ()

    def to_dict(self) -> dict:
        skip = ("options", "noise", "parts")
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k not in skip}
        out["options"] = asdict(self.options)
        out["noise"] = None if self.noise is None else _finite_dict(self.noise.to_dict())
        if out["noise"] is not None and out["noise"]["in_band_max_error"] is None:
            out["noise"]["noise_tracking_rms"] = None  # no plant: nothing to pass through
        out["da_saturating"] = self.da_saturating
        out["parts"] = [{k: v for k, v in p.to_dict().items() if k not in skip} for p in self.parts]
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
        """True when input noise takes more than ``noise_warn_fraction`` of the D/A range."""
        return (
            self.noise_fraction is not None
            and self.noise_fraction > self.options.noise_warn_fraction
        )

    @property
    def da_saturating(self) -> bool:
        """True when ``SATURATION_SIGMAS`` times the predicted command noise RMS (inputs and
        the D/A's own step) reaches the D/A half-range: :func:`check_noise` refuses."""
        return self.noise is not None and SATURATION_SIGMAS * self.noise.da_share >= 1.0

    def warning_text(self, name: str) -> str | None:
        """The one-line warning about command noise, or None when there is nothing to say."""
        if not self.noise_warning:
            return None
        o = self.options
        extra = [f"{_g(o.input_noise_rms_m)} m RMS additive"] * bool(o.input_noise_rms_m)
        extra += ["a PSD"] * (o.input_psd is not None)
        extra += [input_name(k) for k in self.derivatives if k > 0]
        source = f"{o.input_bits}-bit input quantization"
        source = f"input noise ({source}, {', '.join(extra)})" if extra else source
        return (
            f"{name}: {source} gives {_g(self.command_noise_rms_m)} m RMS of command noise "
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
        """True when code in ``precision`` and ``realization`` goes against this report
        (its precision, or a command noise that saturates the D/A)."""
        value = self.checked_error(realization, precision)
        return (
            (precision == "float" and not self.float_ok)
            or value is None
            or value > self.options.bound(precision)
            or self.da_saturating
        )

    def lines(
        self, precision: str | None = None, realization: str | None = None, noise: bool = False
    ) -> list[str]:
        """Human-readable report (the C header and ``ffgen generate`` print it); with
        ``precision`` and ``realization`` it ends with the verdict on that code; ``noise``
        appends :meth:`noise_lines`."""
        o = self.options
        kind = "FIR" if self.is_fir else f"IIR, impulse response of {self.impulse_length} samples"
        if self.parts:
            kind = f"{kind}; worst of the parts on {', '.join(map(input_name, self.derivatives))}"
        out = [
            f"Precision report ({self.n_taps} numerator taps, {kind}; h = impulse response):",
            f"  DC gain sum(h) = {self.dc_gain:.10g} (exact); the rounded taps of the direct "
            f"form give {self.dc_gain_direct:.10g}",
        ]
        out += [
            f"  part on {input_name(p.derivatives[0])}: {p.n_taps} taps, cancellation ratio "
            f"{_g(p.cancellation_ratio)}, noise gain {_g(p.noise_gain)}"
            for p in self.parts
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
        # a judgement of float for this design, not of the code being written (double by default)
        verdict = (
            "acceptable" if self.float_ok else "too imprecise, not generated without --force-float"
        )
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
        return out + (self.noise_lines() if noise else [])

    def noise_lines(self) -> list[str]:
        """What the noise model predicts (:func:`~ffgen.analysis.input_noise.predict`), in
        the units of the command (those of the plant input; m at the default scaling)."""
        o, p = self.options, self.noise
        if p is None:
            return ["Input noise: unbounded (unstable denominator)"]
        model = o.noise_model(1.0, self.derivatives)
        out = ["Input noise model (white quantization unless a trajectory is given):"]
        for item, rms in zip(model.inputs, p.command_noise_per_input):
            adc = item.converter
            text = f"  {input_name(item.derivative)}: " + (
                "no converter"
                if adc is None
                else f"{adc.bits}-bit A/D over +-{adc.full_scale:.4g} (step {_g(adc.interval)})"
            )
            text += f", additive {_g(item.rms)} RMS" * (item.rms > 0) + ", a PSD" * bool(item.psd)
            out.append(f"{text} -> {_g(rms)} RMS in the command")
        verdict = "reaches it: SATURATES the D/A" if self.da_saturating else "stays below it"
        out += [
            f"  D/A: {o.output_bits}-bit over +-{o.output_range_v:g} V = "
            f"+-{model.output.full_scale:.4g} of the command",
            f"  command noise {_g(p.command_noise_rms)} RMS (inputs and D/A step), "
            f"{_share(p.da_share)} the D/A half-range; {SATURATION_SIGMAS:g} x RMS {verdict}",
        ]
        if not math.isfinite(p.in_band_max_error):
            return out + ["  in-band and tracking errors: no plant to judge against"]
        lo, hi = p.band_hz
        model_part = (
            "model error: no trajectory given"
            if p.model_error_rms is None
            else f"model error on the trajectory {_g(p.model_error_rms)} RMS, "
            f"in all {_g(p.tracking_error_rms)} RMS"
        )
        return out + [
            f"  in-band model error max |T - 1| over {lo:g}-{hi:g} Hz: "
            f"{_g(p.in_band_max_error)} (T = G e^(-j w dt/2) G_FF, the hold's half sample)",
            f"  tracking error through the plant: noise {_g(p.noise_tracking_rms)} RMS; "
            + model_part,
        ]


def _g(value) -> str:
    return "unbounded" if value is None else f"{value:.3g}"


def _share(fraction: float) -> str:
    """``2% of`` or ``1.2e+03 times``: a share of the command range."""
    return f"{100 * fraction:.2g}% of" if fraction < 1 else f"{fraction:.3g} times"


def _finite_dict(data: dict) -> dict:
    """JSON-ready: NaN and infinities (a figure that does not exist) become None."""

    def fix(v):
        return None if isinstance(v, float) and not math.isfinite(v) else v

    return {k: [fix(x) for x in v] if isinstance(v, list) else fix(v) for k, v in data.items()}


def _figures(ff, o: PrecisionOptions, step: float, command_rms: float | None) -> dict:
    """The rounding figures of one filter whose input has the converter step ``step`` (0: no
    converter) and gives ``command_rms`` of command noise (None: unbounded)."""
    exact = exact_taps(ff)
    h, stable = impulse_response(ff.b, ff.a)
    dc_exact = sum(exact[0]) / sum(exact[1])
    dc = float(dc_exact)
    abs_sum = float(np.sum(np.abs(h))) if stable else None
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

    input_float = finite(fig["input", "float"][0])
    return dict(
        n_taps=len(ff.b),
        is_fir=ff.is_fir,
        impulse_length=len(h),
        stable=stable,
        dc_gain=dc,
        dc_gain_direct=rounded_dc_gain(exact, "double", "direct"),
        cancellation_ratio=finite(ratio),
        noise_gain=noise_gain(h) if stable else None,
        lsb_m=step,
        command_noise_rms_m=command_rms,
        command_error_max_m=None if abs_sum is None else step / 2.0 * abs_sum,
        noise_fraction=None if command_rms is None else command_rms / o.command_range_m,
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
    )


_KINDS = ("rel_error", "rel_error_bound", "direct_error", "difference_error", "input_error")
_WORST = ("cancellation_ratio", "noise_gain", "n_taps", "impulse_length") + tuple(
    f"{kind}_{p}" for kind in _KINDS for p in ("float", "double")
)


def precision_report(
    ff, options: PrecisionOptions | None = None, *, trajectory=None, plant=None
) -> PrecisionReport:
    """The precision report of a controller.

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        One filter on x, or one per input (then judged by its worst part, module docstring).
    options : PrecisionOptions, optional
        Assumptions, bounds and the noise model.
    trajectory : array_like, optional
        A representative desired displacement at fs: places the quantization lines and gives
        the model-error part of the tracking error (:func:`~ffgen.analysis.input_noise.predict`).
    plant : Plant-like, optional
        The plant the command drives (default: the controller's own).
    """
    # figures beyond double (taps near 1e154 square to inf) are reported as inf and judged
    # by the refusals, not printed as NumPy overflow warnings
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return _precision_report(ff, options, trajectory=trajectory, plant=plant)


def _precision_report(ff, options, *, trajectory, plant) -> PrecisionReport:
    o = options or PrecisionOptions()
    single = ff.kind == "feedforward"  # one part: its own report, not a combination
    derivatives, parts = tuple(ff.derivatives), tuple(ff.parts)
    model = o.noise_model(ff.fs, derivatives)
    stable = all(p.a[1:] == () or np.max(np.abs(np.roots(p.a))) < 1.0 for p in parts)
    noise, per_input = None, (None,) * len(parts)
    if stable:
        hi = min(o.band_hz[1], ff.fs / 2)
        if o.band_hz[0] >= hi:
            raise PrecisionError(f"band_hz {o.band_hz} lies above the Nyquist frequency")
        noise = predict(ff, model, plant=plant, band=(o.band_hz[0], hi), trajectory=trajectory)
        per_input = noise.command_noise_per_input
    steps = [0.0 if i.converter is None else i.converter.interval for i in model.inputs]
    figs = [_figures(p, o, q, rms) for p, q, rms in zip(parts, steps, per_input)]
    if single:
        return PrecisionReport(**figs[0], options=o, noise=noise)
    combined = {k: None if None in (v := [f[k] for f in figs]) else max(v) for k in _WORST}
    on_x = figs[0] if derivatives[0] == 0 else dict(dc_gain=0.0, dc_gain_direct=0.0)
    rms = None if noise is None else math.sqrt(sum(v * v for v in per_input))
    worst = [f["command_error_max_m"] for f in figs]
    combined.update(
        is_fir=all(f["is_fir"] for f in figs),
        stable=all(f["stable"] for f in figs),
        dc_gain=on_x["dc_gain"],
        dc_gain_direct=on_x["dc_gain_direct"],
        lsb_m=o.lsb_m,
        command_noise_rms_m=rms,
        command_error_max_m=None if None in worst else sum(worst),
        noise_fraction=None if rms is None else rms / o.command_range_m,
        float_ok=all(f["float_ok"] for f in figs),
    )
    reports = tuple(
        PrecisionReport(**f, options=o, derivatives=(k,)) for k, f in zip(derivatives, figs)
    )
    return PrecisionReport(
        **combined, options=o, noise=noise, derivatives=derivatives, parts=reports
    )
