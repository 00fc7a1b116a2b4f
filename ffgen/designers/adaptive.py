"""Adaptive feedforward in derivative form: the inverse's coefficients updated online.

The controller (:class:`AdaptiveFeedforward`, built by :func:`design_adaptive`) commands

    u_i = clip( sum_k theta_k D^k x_i , +-u_max )                                   (1)

with D^k x the k-th derivative of the desired displacement: the value an input provides
(x, and x', x'' from the integrator, ``given``) or a backward difference (BDM, accuracy p) of
the highest derivative given. theta starts at the design's coefficients a_k / b_0 (the exact
inverse D(s)/b_0 of an all-pole plant) and is updated each sample from the measured
displacement x_m. If the plant were G = b_0'/D'(s), the command that produced x_m would be
u = sum_k theta*_k D^k x_m with theta*_k = a'_k/b'_0, whatever the delay of the hold (the
derivatives absorb an advance, as a Taylor series). A filter F (all-pole, Butterworth poles,
unit DC gain) applied to both sides keeps that identity and removes the sensor noise that the
differences would amplify:

    e_i = F(u)_{i-1} - sum_k theta_k phi_k,i ,   phi_k = D^k_BDM F(x_m)                (2)

(u_{i-1} is the newest command that x_m,i has seen: the ZOH holds it over [t_{i-1}, t_i)). The
inverse so identified lags by that pairing, so (1) advances x by ``lead`` samples (default 1)
with the Taylor shift D^k x(t + tau) = sum_l tau^l / l! D^(k+l) x(t), LEAD_TERMS terms.

Every regressor is scaled by the design's coefficient (phi~_k = s_k phi_k, theta~_k =
theta_k / s_k, s_k = a_k / b_0): theta~ starts at 1 and each term of (2) is in volts, so one
covariance scale serves every term. The laws update the adapted subset A of theta~:

* **RLS with forgetting** lambda in (0, 1], on the normalized pair (phi~, e) / |phi~| (the gain
  does not depend on the signal's size):
  K = P phi / (lambda + phi^T P phi),  theta~ += K e,  P = (P - K phi^T P) / lambda,
  then P <- D P D with D_jj = min(1, sqrt(p_0 / P_jj)): every variance stays <= p_0 (no
  covariance windup, and a direction the signal does not excite keeps no gain from the others).
* **Normalized gradient** with gain 0 < gamma < 2:  theta~ += gamma e phi / (eps + phi^T phi).

Both update only when the adaptation is not frozen, the command was not clipped by (1) (the
plant saw another command than the one in the regression), the histories are filled
(``warmup``) and |e| exceeds the dead zone; afterwards each theta~_k is projected onto its
bounds [lo_k, hi_k] (which contain 1: the design).

Stability (assumptions: the true plant is stable, (2) holds up to a disturbance d_i with
|d_i| <= dead zone, i.e. the noise and the part of the inverse that the terms cannot
represent are bounded): for the normalized gradient with 0 < gamma < 2 the distance
|theta~ - theta*|^2 does not increase at an update (the standard NLMS argument: the a-priori
error is the parameter error's projection plus d, and the dead zone leaves only updates where
the parameter error dominates); projection onto a box that contains theta* does not increase
it either. RLS minimizes the exponentially weighted squared error (2) with the prior P_0 at
theta~ = 1; the trace bound keeps P, hence the gain, bounded when the excitation stops. Whatever
the data, theta stays in its box and u in +-u_max, so the feedforward cannot destabilize a
stable plant (in RTHS, where the measured force closes a loop through the numerical
substructure, the loop's stability over the box remains to be checked for the test).

This module holds the design; the reference step is
:class:`ffgen.analysis.adaptive_step.AdaptiveRunner` (plain Python: the generated C, Python and
MATLAB code are tested against it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import sympy as sp

from ffgen.analysis.choices import LAWS
from ffgen.checks import integer_in, number_in, positive_number
from ffgen.controller import COMMAND_PORT, Port, derivative_port
from ffgen.defaults import defaults
from ffgen.derive.exact import ascending_rationals, to_float
from ffgen.derive.naming import check_name
from ffgen.derive.plant import Plant, as_plant
from ffgen.derive.stencils import bdm_stencil
from ffgen.errors import DesignError
from ffgen.lti import discrete_response, matched_butterworth

__all__ = [
    "AdaptiveFeedforward",
    "design_adaptive",
    "LAWS",
    "MAX_TERMS",
]

MAX_TERMS = 8
# derivatives 0..7 at most: beyond, BDM of x_m is noise whatever the filter
LEAD_TERMS = 2  # Taylor terms of the lead: (tau D)^3/6 is below 1e-8 at 15 Hz, 2 kHz


@dataclass(frozen=True)
class AdaptiveFeedforward:
    """An adaptive derivative-form feedforward: the design and its tuning (SI units).

    Attributes
    ----------
    name, fs, plant : str, float, Plant
    orders : tuple of int
        The derivatives k of the terms (0..m).
    theta0 : tuple of float
        Design coefficients a_k / b_0 (theta at start and after a reset).
    scale : tuple of float
        s_k: theta~_k = theta_k / s_k.
    adapt : tuple of int
        The derivatives whose coefficient adapts (the others stay at theta0).
    given : int
        Highest derivative of x the controller's inputs provide (0: x only).
    accuracy : int
        BDM accuracy of the derivatives beyond ``given`` and of the regressors.
    ff_direct : tuple of tuple
        For each term k: weights on the inputs x, x', ... x^(given) (the lead's Taylor shift).
    ff_weights : tuple of tuple
        For each term k: weights on x^(given)_i, x^(given)_{i-1}, ... (dt included), all of
        one length (zeros where a term needs no difference).
    lead : float
        Samples by which the feedforward advances x (the regression pairs F(u)_{i-1} with
        the regressors of sample i: x_m,i is the first sample that u_{i-1} reaches).
    reg_weights : tuple of tuple
        For each k >= 1: weights on F(x_m)_i, F(x_m)_{i-1}, ... (dt included).
    filter_a : tuple of float
        F = filter_a(1) / filter_a(z^-1) (ascending, a[0] = 1).
    law : {"rls", "gradient"}
    forgetting, gain, p0, dead_zone, u_max : float
        lambda, gamma, P_0 = p0 I (normalized units), the dead zone and the command bound (units
        of the command, V in the lab).
    lower, upper : tuple of float
        Bounds of theta~ (relative to the design), per term.
    warmup : int
        Samples before the first update (the filter's and the stencils' histories).
    """

    name: str
    fs: float
    plant: Plant
    orders: tuple
    theta0: tuple
    scale: tuple
    adapt: tuple
    given: int
    accuracy: int
    ff_direct: tuple
    ff_weights: tuple
    lead: float
    reg_weights: tuple
    filter_a: tuple
    law: str
    forgetting: float
    gain: float
    p0: float
    dead_zone: float
    u_max: float
    lower: tuple
    upper: tuple
    warmup: int
    filter_hz: float = 0.0
    method: str = "adaptive"

    kind = "adaptive"
    """Registry key of this controller kind (:class:`ffgen.controller.Controller`)."""

    @property
    def dt(self) -> float:
        return 1.0 / self.fs

    @property
    def input_ports(self) -> tuple:
        """x, x', ... up to ``given`` (from the integrator), then the measured x_m."""
        measured = Port("x_m", "m", "measured displacement")
        return tuple(derivative_port(k) for k in range(self.given + 1)) + (measured,)

    @property
    def output_ports(self) -> tuple:
        return (COMMAND_PORT,)

    @property
    def inputs(self) -> tuple:
        """The controller's inputs: x, x', ... up to ``given``, then the measured x_m."""
        return tuple("x" + "'" * k for k in range(self.given + 1)) + ("x_m",)

    @property
    def adapted(self) -> tuple:
        """Indices (into ``orders``) of the adapted terms."""
        return tuple(self.orders.index(k) for k in self.adapt)

    def with_name(self, name: str) -> AdaptiveFeedforward:
        return replace(self, name=check_name(name))

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "fs": self.fs,
            "method": self.method,
            "inputs": list(self.inputs),
            "orders": list(self.orders),
            "theta0": list(self.theta0),
            "adapt": list(self.adapt),
            "given": self.given,
            "accuracy": self.accuracy,
            "law": self.law,
            "forgetting": self.forgetting,
            "gain": self.gain,
            "p0": self.p0,
            "dead_zone": self.dead_zone,
            "u_max": self.u_max,
            "bounds": [[lo, hi] for lo, hi in zip(self.lower, self.upper)],
            "filter": {"order": len(self.filter_a) - 1, "cutoff_hz": self.filter_hz},
            "warmup": self.warmup,
            "plant": self.plant.to_dict(),
        }


def _number(value, what, low=None, high=None, low_open=True):
    """:func:`ffgen.checks.number_in` with the design's error, in (low, high] by default."""
    return number_in(value, what, DesignError, low, high, low_open=low_open)


def design_adaptive(
    plant,
    fs: float,
    *,
    accuracy: int = 2,
    given: int = 0,
    terms: int | None = None,
    adapt=None,
    law: str = "gradient",
    forgetting: float = 0.999,
    gain: float = 0.5,
    p0: float = 0.1,
    bounds=(0.2, 5.0),
    dead_zone: float | None = None,
    sensor_noise_rms: float = 0.0,
    filter_hz: float | None = None,
    filter_order: int = 4,
    u_max: float | None = None,
    lead: float = 1.0,
    name: str | None = None,
) -> AdaptiveFeedforward:
    """Design an adaptive feedforward for an all-pole plant (see the module docstring).

    Parameters
    ----------
    plant : Plant-like
        G(s) = b_0 / D(s); theta0_k = a_k / b_0.
    fs : float
        Sampling rate in Hz.
    accuracy : int
        BDM accuracy (1-6) of the derivatives beyond ``given`` and of the regressors.
    given : int
        Highest derivative of x the inputs provide (0, 1 or 2).
    terms : int, optional
        Derivatives 0..terms-1 in (1) (default: all, the plant's order + 1).
    adapt : iterable of int, optional
        Derivatives whose coefficient adapts (default: 0..min(3, terms-1)).
    law : {"rls", "gradient"}
    forgetting : float
        RLS forgetting factor in (0, 1].
    gain : float
        Normalized-gradient gain in (0, 2).
    p0 : float
        Initial covariance P_0 = p0 I of the normalized RLS, and the bound of each variance.
    bounds : (float, float) or sequence of pairs
        Bounds of theta_k relative to the design (theta_k / theta0_k), one pair or one per
        term; each must contain 1.
    dead_zone : float, optional
        |e| below which no update is made, V (default: 3 times the error the sensor noise
        causes through the regressors, :func:`regressor_noise`).
    sensor_noise_rms : float
        White noise on x_m, m (sizes the default dead zone).
    filter_hz : float, optional
        Cut-off of F (default 0.3 fs: enough without sensor noise; with noise, lower it to a
        few times the test's band).
    filter_order : int
        Order of F (1-8).
    u_max : float, optional
        Command bound in command units (the D/A range). Default: the D/A full scale of the
        precision report's converter in command units, ``defaults["converter.stroke_m"]``
        (0.1524: +-3.8 V at the paper's 0.1524/3.8 m/V); it was 10, 65 times that range.
    lead : float
        Samples of advance of the feedforward (0 to 4; default 1: the regression's pairing).
    name : str, optional
        A C identifier (default ``<plant>_adaptive``).
    """
    plant = as_plant(plant)
    fs = positive_number(fs, "fs", DesignError)
    if len(plant.num) != 1:
        raise DesignError(
            f"the adaptive feedforward is in derivative form: {plant.name} has "
            f"{len(plant.num) - 1} zero(s); give an all-pole model"
        )
    den = ascending_rationals(plant.den)
    n = len(den) - 1
    accuracy = integer_in(accuracy, "accuracy", 1, 6, DesignError)
    given = integer_in(given, "highest derivative given", 0, 2, DesignError)
    terms = integer_in(n + 1 if terms is None else terms, "terms", 1, MAX_TERMS, DesignError)
    if given >= terms:
        raise DesignError(f"given derivative {given} needs at least {given + 1} terms")
    orders = tuple(range(terms))
    adapt = tuple(range(min(4, terms))) if adapt is None else tuple(sorted(set(adapt)))
    if not adapt or any(k not in orders for k in adapt):
        raise DesignError(f"adapted derivatives must be among {list(orders)}, got {list(adapt)}")
    if law not in LAWS:
        raise DesignError(f"unknown adaptation law {law!r}; choose rls or gradient")
    forgetting = _number(forgetting, "forgetting factor", 0.0, 1.0)
    if isinstance(gain, bool) or not isinstance(gain, (int, float)) or not 0.0 < gain < 2.0:
        raise DesignError(
            f"gradient gain must be a number in (0, 2) (the normalized gradient), got {gain!r}"
        )
    gain = float(gain)
    u_max = defaults["converter.stroke_m"] if u_max is None else u_max
    u_max = _number(u_max, "command bound u_max", 0.0)
    lead = _number(lead, "lead (samples)", 0.0, 4.0, low_open=False)
    b0 = plant.num[0]
    theta0 = tuple(to_float(den[k] / b0) if k <= n else 0.0 for k in orders)
    if any(v == 0.0 for v in theta0):
        raise DesignError("a design coefficient is zero: the relative bounds need a_k != 0")
    scale = theta0  # signed: theta~ = theta / theta0 starts at 1 whatever the signs
    pairs = list(bounds) if bounds and isinstance(bounds[0], (list, tuple)) else [bounds] * terms
    if len(pairs) != terms:
        raise DesignError(f"bounds: one pair per term ({terms}), got {len(pairs)}")
    lower, upper = [], []
    for k, pair in zip(orders, pairs):
        try:
            lo, hi = pair
        except (TypeError, ValueError):
            raise DesignError(f"bounds of term {k} must be a pair (low, high)") from None
        lo = _number(lo, f"lower bound of term {k}", 0.0, low_open=False)
        hi = _number(hi, f"upper bound of term {k}", 0.0)
        if not lo <= 1.0 <= hi:
            raise DesignError(
                f"bounds [{lo:g}, {hi:g}] of term {k} exclude the design coefficient "
                "(relative value 1)"
            )
        lower.append(lo)
        upper.append(hi)
    filter_hz = 0.3 * fs if filter_hz is None else _number(filter_hz, "filter cut-off", 0.0)
    if filter_hz >= fs / 2:
        raise DesignError(f"filter cut-off {filter_hz:g} Hz is at or above Nyquist")
    filter_order = integer_in(filter_order, "filter order", 1, 8, DesignError)
    filter_a = matched_butterworth(filter_order, filter_hz, fs)
    ff_direct, ff_weights = _feedforward_operators(orders, given, accuracy, fs, lead)
    # exact weights / dt^k, rounded once (as every table of ffgen)
    rate = sp.Rational(fs)
    reg_weights = tuple(
        tuple(to_float(w * rate**k) for w in bdm_stencil(k, accuracy).weights) for k in orders if k
    )
    sensor = _number(sensor_noise_rms, "sensor noise RMS", 0.0, low_open=False)
    adf = AdaptiveFeedforward(
        name=check_name(name or f"{plant.name}_adaptive".replace(".", "p")),
        fs=fs,
        plant=plant,
        orders=orders,
        theta0=theta0,
        scale=scale,
        adapt=adapt,
        given=given,
        accuracy=accuracy,
        ff_direct=ff_direct,
        ff_weights=ff_weights,
        lead=lead,
        reg_weights=reg_weights,
        filter_a=filter_a,
        law=law,
        forgetting=forgetting,
        gain=gain,
        p0=_number(p0, "initial covariance p0", 0.0),
        dead_zone=0.0,
        u_max=u_max,
        lower=tuple(lower),
        upper=tuple(upper),
        warmup=max(len(w) for w in reg_weights + ff_weights + ((0.0,) * 2,)) + 4 * filter_order,
        filter_hz=filter_hz,
    )
    zone = 3.0 * regressor_noise(adf, sensor) if dead_zone is None else dead_zone
    return replace(adf, dead_zone=_number(zone, "dead zone", 0.0, low_open=False))


def _feedforward_operators(orders, given, accuracy, fs, lead):
    """Per term k the operator psi_k = sum_l tau^l / l! D^(k+l) x (tau = lead dt, LEAD_TERMS
    shifts), D^j x an input for j <= given, else BDM_(j-given) of x^(given) / dt^(j-given).

    Summed exactly (dt = 1/fs, lead and fs taken at their exact binary values) and rounded
    once to double per entry: a sum in double leaves 115999999.99999999 for 116000000."""
    rate = sp.Rational(fs)
    tau = sp.Rational(lead) / rate
    shifts = LEAD_TERMS if lead else 0
    top = orders[-1] + shifts - given
    length = max((len(bdm_stencil(j, accuracy).weights) for j in range(1, top + 1)), default=1)
    direct, weights = [], []
    for k in orders:
        d, w = [sp.Integer(0)] * (given + 1), [sp.Integer(0)] * length
        for shift in range(shifts + 1):
            c = tau**shift / math.factorial(shift)
            j = k + shift
            if j <= given:
                d[j] += c
            else:
                for i, v in enumerate(bdm_stencil(j - given, accuracy).weights):
                    w[i] += c * v * rate ** (j - given)
        direct.append(tuple(to_float(v) for v in d))
        weights.append(tuple(to_float(v) for v in w))
    return tuple(direct), tuple(weights)


def regressor_noise(adf: AdaptiveFeedforward, sensor_rms: float, points: int = 4096) -> float:
    """RMS of e in (2) caused by white noise of ``sensor_rms`` on x_m (theta at the design):
    the noise through F and sum_k theta_k D^k_BDM."""
    if sensor_rms == 0.0:
        return 0.0
    nu = [(j + 0.5) / (2 * points) for j in range(points)]  # cycles per sample, bin centres
    f = sum(adf.filter_a) * discrete_response((1.0,), adf.filter_a, nu, 1.0)
    d = adf.theta0[0] + sum(
        t * discrete_response(ws, (1.0,), nu, 1.0) for t, ws in zip(adf.theta0[1:], adf.reg_weights)
    )
    return sensor_rms * math.sqrt(float((abs(f * d) ** 2).mean()))
