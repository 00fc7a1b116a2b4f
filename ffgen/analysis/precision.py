"""Precision report of a discrete feedforward controller: how much its taps amplify noise and
rounding, and whether single precision (float) is good enough.

BDM/CDM taps grow like dt^-k and alternate in sign, so the command is a small difference of
large products. The report gives, for a design G_FF(z) = B/A with impulse response h
(h = b for a FIR design):

* cancellation ratio ``sum|h| / |sum h|``: how much larger the partial products are than the
  command at rest (``sum h`` is the DC gain);
* noise gain ``sqrt(sum h^2)``: the factor from white input noise (RMS) to command noise (RMS);
* the command error caused by quantising the desired displacement: an A/D of ``input_bits``
  bits over ``+-input_range_v`` volts, scaled by ``metres_per_volt`` (default: full scale
  ``+-3.8 V`` spans the ``+-152.4 mm`` stroke of the paper's actuator, i.e. 0.0401 m/V — an
  assumption; give your lab's scaling). Quantisation error is modelled as white, uniform on
  +-LSB/2: command noise RMS = LSB/sqrt(12) * noise gain; its worst case is LSB/2 * sum|h|;
* the expected relative error of the command from rounding in float and double arithmetic, for
  a desired displacement near ``input_magnitude_m`` that varies slowly compared with fs (the
  RTHS case: 2 kHz sampling of motion below 50 Hz), so every history value is close to X and
  the command close to DC gain * X. See :func:`rounding_error` for the model.

Float is refused (:class:`~ffgen.errors.PrecisionError` from :func:`check_float`) when the
expected relative error in float exceeds ``float_bound`` (default 1e-4), unless forced.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ffgen.errors import PrecisionError

__all__ = ["PrecisionOptions", "PrecisionReport", "precision_report", "rounding_error",
           "impulse_response", "check_float", "UNIT_ROUNDOFF"]

UNIT_ROUNDOFF = {"float": 2.0 ** -24, "double": 2.0 ** -53}
"""Unit roundoff u of IEEE binary32 and binary64 (round to nearest): |fl(v) - v| <= u |v|."""

STROKE_M = 0.1524
"""Half-stroke of the paper's actuator (+-152.4 mm, +-6 in), used for the default scaling."""


@dataclass(frozen=True)
class PrecisionOptions:
    """Assumptions of the precision report (all SI; see the module docstring)."""

    input_bits: int = 18
    input_range_v: float = 3.8
    metres_per_volt: float = STROKE_M / 3.8
    input_magnitude_m: float = 0.01
    float_bound: float = 1e-4

    def __post_init__(self):
        if isinstance(self.input_bits, bool) or not isinstance(self.input_bits, int) \
                or not 1 <= self.input_bits <= 64:
            raise PrecisionError(f"input_bits must be an integer in 1..64, not {self.input_bits!r}")
        for key in ("input_range_v", "metres_per_volt", "input_magnitude_m", "float_bound"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not (math.isfinite(value) and value > 0):
                raise PrecisionError(f"{key} must be a positive finite number, not {value!r}")

    @property
    def lsb_m(self) -> float:
        """One A/D step in metres: 2 * range / 2^bits * scaling."""
        return 2.0 * self.input_range_v / 2.0 ** self.input_bits * self.metres_per_volt


@dataclass(frozen=True)
class PrecisionReport:
    """Figures of :func:`precision_report`; ``None`` stands for 'unbounded' (unstable A)."""

    n_taps: int
    is_fir: bool
    impulse_length: int
    stable: bool
    dc_gain: float
    cancellation_ratio: float | None
    noise_gain: float | None
    lsb_m: float
    command_noise_rms_m: float | None
    command_error_max_m: float | None
    rel_error_float: float | None
    rel_error_double: float | None
    rel_error_bound_float: float | None
    rel_error_bound_double: float | None
    float_ok: bool
    options: PrecisionOptions

    def to_dict(self) -> dict:
        out = asdict(self)
        out["options"] = asdict(self.options)
        return out

    def lines(self, precision: str | None = None) -> list[str]:
        """Human-readable report (used in the C header and by ``ffgen generate``)."""
        o = self.options
        kind = "FIR" if self.is_fir else f"IIR, impulse response of {self.impulse_length} samples"
        out = [f"Precision report ({self.n_taps} numerator taps, {kind}; h = impulse response):",
               f"  DC gain sum(h) = {self.dc_gain:.10g}"]
        if not self.stable:
            out.append("  UNSTABLE denominator: noise and rounding errors grow without bound")
        out += [
            f"  cancellation ratio sum|h|/|sum h| = {_g(self.cancellation_ratio)}",
            f"  noise gain sqrt(sum h^2) = {_g(self.noise_gain)} "
            "(input noise RMS -> command noise RMS)",
            f"  input quantisation: {o.input_bits}-bit A/D over +-{o.input_range_v:g} V at "
            f"{o.metres_per_volt:.4g} m/V (assumed scaling), LSB {_g(o.lsb_m)} m",
            f"    -> command noise {_g(self.command_noise_rms_m)} m RMS, "
            f"at most {_g(self.command_error_max_m)} m",
            f"  rounding, desired displacement near {o.input_magnitude_m:g} m, slowly varying:",
            f"    expected relative command error: float {_g(self.rel_error_float)}, "
            f"double {_g(self.rel_error_double)}",
            f"    worst case (first order):        float {_g(self.rel_error_bound_float)}, "
            f"double {_g(self.rel_error_bound_double)}",
        ]
        verdict = "acceptable" if self.float_ok else "REFUSED unless forced"
        out.append(f"  float: {verdict} (bound {o.float_bound:g} on the expected relative error)")
        if precision is not None:
            forced = precision == "float" and not self.float_ok
            out.append(f"  this code: {precision}" + (", FORCED against this report" if forced
                                                      else ""))
        return out


def _g(value) -> str:
    return "unbounded" if value is None else f"{value:.3g}"


def impulse_response(b, a, max_length: int = 200_000):
    """Impulse response of B/A, long enough that the neglected tail is below 1e-17 relative.

    Returns ``(h, stable)``; an unstable A gives a short response and ``stable=False``.
    (A plain recursion: scipy.signal would cost a second of start-up in the CLI.)
    """
    b = [float(v) for v in b]
    a = [float(v) for v in a]
    if len(a) == 1:
        return np.asarray(b) / a[0], True
    radius = float(np.max(np.abs(np.roots(a))))
    stable = radius < 1.0
    if stable:
        tail = int(math.ceil(math.log(1e-17) / math.log(max(radius, 1e-3))))
        length = min(max(len(b) + len(a) + tail, 16), max_length)
    else:
        length = len(b) + len(a)
    h = [0.0] * length
    for n in range(length):
        acc = b[n] if n < len(b) else 0.0
        for k in range(1, min(len(a), n + 1)):
            acc -= a[k] * h[n - k]
        h[n] = acc / a[0]
    return np.asarray(h), stable


def rounding_error(b, a, precision: str, magnitude: float = 1.0) -> tuple[float, float]:
    """Expected and worst-case relative error of the command from rounding.

    Model (first order in the unit roundoff u, each rounding an independent relative error
    uniform on [-u, u], so of standard deviation sigma = u/sqrt(3)). The generated step
    evaluates, left to right, ``u = b0*x0 + ... + b_{nb-1}*x_{nb-1} - a1*u1 - ... - a_na*u_na``
    with every x near X and every u near Y = DC gain * X. The error sources are

    1. rounding the input to the working precision: each x carries sigma*|X| of white error,
       which reaches the command through B/A: RMS sigma*|X|*sqrt(sum h^2);
    2. rounding the coefficients (fixed, so it shifts the DC gain by
       (sum db_k X - Y sum da_k)/A(1)): RMS sigma*sqrt(sum (b_k X)^2 + sum (a_k Y)^2)/|A(1)|;
    3. rounding every product |c_j v_j| and every partial sum |S_j| (j >= 1) in the step:
       white error of RMS sigma*sqrt(sum of squares) per step, fed back through 1/A
       (impulse response g): times sqrt(sum g^2).

    The expected relative error is the RMS of the sum over |Y|; the worst case replaces the
    root-sum-square by sums of magnitudes (sum|h|, sum|g|). For a FIR design the dominant terms
    are u * sqrt(sum b^2) and, worst case, u * sum|b| / |sum b|: the cancellation ratio.

    Returns
    -------
    expected, bound : float
        Relative to |Y|; ``(inf, inf)`` when A is unstable, relative to |X| when Y = 0.
    """
    u = UNIT_ROUNDOFF[precision]
    sigma = u / math.sqrt(3.0)
    b = np.asarray(b, float)
    a = np.asarray(a, float)
    h, stable = impulse_response(b, a)
    if not stable:
        return math.inf, math.inf
    g = impulse_response([1.0], a)[0]
    x = float(magnitude)
    dc = float(np.sum(b) / np.sum(a))
    y = dc * x
    coeffs = np.r_[b, -a[1:]]
    values = np.r_[np.full(len(b), x), np.full(len(a) - 1, y)]
    terms = coeffs * values
    partial = np.cumsum(terms)[1:]
    step = np.r_[np.abs(terms), np.abs(partial)]
    coef = np.r_[np.abs(b * x), np.abs(a[1:] * y)] / abs(float(np.sum(a)))
    rms = sigma * math.sqrt((x * x) * float(np.sum(h * h)) + float(np.sum(coef ** 2))
                            + float(np.sum(step ** 2)) * float(np.sum(g * g)))
    worst = u * (abs(x) * float(np.sum(np.abs(h))) + float(np.sum(coef))
                 + float(np.sum(step)) * float(np.sum(np.abs(g))))
    scale = abs(y) if abs(y) > 1e-300 else abs(x)
    return rms / scale, worst / scale


def precision_report(ff, options: PrecisionOptions | None = None) -> PrecisionReport:
    """The precision report of a :class:`~ffgen.derive.feedforward.DiscreteFeedforward`."""
    o = options or PrecisionOptions()
    h, stable = impulse_response(ff.b, ff.a)
    dc = float(math.fsum(ff.b) / math.fsum(ff.a))
    abs_sum = float(np.sum(np.abs(h))) if stable else None
    noise = float(math.sqrt(np.sum(h * h))) if stable else None
    ratio = None
    if stable:
        ratio = abs_sum / abs(dc) if dc != 0 else math.inf
    figures = {p: rounding_error(ff.b, ff.a, p, o.input_magnitude_m) for p in ("float", "double")}

    def finite(v):
        return None if v is None or not math.isfinite(v) else v

    rel_float = finite(figures["float"][0])
    return PrecisionReport(
        n_taps=len(ff.b), is_fir=len(ff.a) == 1, impulse_length=len(h), stable=stable,
        dc_gain=dc, cancellation_ratio=finite(ratio), noise_gain=noise, lsb_m=o.lsb_m,
        command_noise_rms_m=None if noise is None else o.lsb_m / math.sqrt(12.0) * noise,
        command_error_max_m=None if abs_sum is None else o.lsb_m / 2.0 * abs_sum,
        rel_error_float=rel_float, rel_error_double=finite(figures["double"][0]),
        rel_error_bound_float=finite(figures["float"][1]),
        rel_error_bound_double=finite(figures["double"][1]),
        float_ok=rel_float is not None and rel_float <= o.float_bound,
        options=o)


def check_float(report: PrecisionReport, name: str, force_float: bool = False) -> None:
    """Raise :class:`~ffgen.errors.PrecisionError` when float code is requested for a design
    that needs double."""
    if report.float_ok or force_float:
        return
    raise PrecisionError(
        f"float refused for {name}: expected relative command error in float "
        f"{_g(report.rel_error_float)} exceeds the bound {report.options.float_bound:g} "
        f"(cancellation ratio {_g(report.cancellation_ratio)}); use double, or --force-float")
