"""Derivative sources: a feedforward on x and the derivatives the integrator provides.

In RTHS the numerical integration computes the desired displacement x together with its
velocity x' and acceleration x'' (Section 3.1.1 of the paper: the derivatives "calculated at
each time step using information from the numerical integration"). A controller that reads
them needs backward differences only for the derivatives beyond the highest one given, and
takes those from that one:

    u = sum_{j <= g} (a_j / b_0) x^(j)
        + sum_{j > g} (a_j / b_0) BDM_{j-g}(x^(g)) / dt^(j-g)        (all-pole plant, N = b_0)

with g the highest derivative given and BDM_k the backward-difference stencil of derivative k
(accuracy p). Each input gets one FIR (:class:`~ffgen.derive.feedforward.DiscreteFeedforward`),
the controller is their sum (:class:`SourcedFeedforward`); every code generator emits it as one
controller with one argument per input. The weights are exact (SymPy Rationals)
with closed forms in the model coefficients a_k, b_0 and dt.

Examples
--------
>>> from ffgen.derive.plant import Plant
>>> src = design_sources(Plant.from_string("1/(s^3 + 2*s^2 + 3*s + 1)"), 100.0, given=1,
...                      accuracy=1)
>>> src.derivatives, src.parts[0].b_closed
((0, 1), (a_0/b_0,))
>>> src.parts[1].b_closed[2]
a_3/(b_0*dt**2)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from fractions import Fraction

import sympy as sp

from ffgen.checks import integer_in, positive_number
from ffgen.controller import COMMAND_PORT, derivative_port
from ffgen.defaults import defaults
from ffgen.derive.choices import MAX_GIVEN
from ffgen.derive.exact import ascending_rationals, to_float, to_rational
from ffgen.derive.feedforward import DiscreteFeedforward, _jsonable
from ffgen.derive.naming import check_name, default_design_name
from ffgen.derive.plant import Plant, as_plant
from ffgen.derive.stencils import bdm_stencil
from ffgen.errors import DesignError

__all__ = ["SourcedFeedforward", "design_sources", "INPUT_NAMES", "MAX_GIVEN"]

INPUT_NAMES = ("x", "x'", "x''", "x'''")
SHIFT_TERMS = 3  # derivatives beyond the plant order that the Taylor shift of a lead keeps


def input_name(k: int) -> str:
    """x, x', x'', ... for derivative k."""
    return "x" + "'" * k


@dataclass(frozen=True)
class SourcedFeedforward:
    """A feedforward u = sum_i G_i(z) x^(d_i) on x and some of its derivatives.

    Attributes
    ----------
    derivatives : tuple of int
        The input of each part: 0 for x, 1 for x', 2 for x'', increasing.
    parts : tuple of DiscreteFeedforward
        G_i, one per input, all at ``fs`` (ascending powers of z^-1); named ``<name>_d<k>``.
    fs : float
        Sampling rate in Hz.
    method : str
        "sources-bdm" (designed) or "sources-fit" (fitted).
    plant : Plant or None
        The plant the controller inverts.
    name : str
        Design name (a C identifier).
    accuracy : int or None
        BDM accuracy of the derivatives beyond the highest given.
    info : tuple of (str, object)
        Provenance.
    """

    derivatives: tuple
    parts: tuple
    fs: float
    method: str
    plant: Plant | None = None
    name: str = "ffgen_sources"
    accuracy: int | None = None
    info: tuple = ()

    def __post_init__(self):
        if not self.parts or len(self.parts) != len(self.derivatives):
            raise DesignError("a sourced feedforward needs one part per input")
        if list(self.derivatives) != sorted(set(self.derivatives)) or self.derivatives[0] < 0:
            raise DesignError(
                f"inputs must be distinct increasing derivatives, got {self.derivatives}"
            )
        if any(p.fs != self.fs for p in self.parts):
            raise DesignError("every part of a sourced feedforward runs at the same fs")

    kind = "sourced"
    """Registry key of this controller kind (:class:`ffgen.controller.Controller`)."""

    @property
    def dt(self) -> float:
        return 1.0 / self.fs

    @property
    def input_ports(self) -> tuple:
        return tuple(derivative_port(k) for k in self.derivatives)

    @property
    def output_ports(self) -> tuple:
        return (COMMAND_PORT,)

    @property
    def inputs(self) -> tuple:
        """The inputs' names: x, x', x'', ..."""
        return tuple(input_name(k) for k in self.derivatives)

    @property
    def highest(self) -> int:
        return self.derivatives[-1]

    def info_dict(self) -> dict:
        return dict(self.info)

    def part(self, k: int) -> DiscreteFeedforward:
        """The filter on derivative ``k``."""
        return self.parts[self.derivatives.index(k)]

    def noise_gains(self) -> tuple:
        """sqrt(sum h^2) of each input's part, in the order of :attr:`inputs`."""
        return tuple(p.noise_gains()[0] for p in self.parts)

    def with_name(self, name: str) -> SourcedFeedforward:
        check_name(name)
        return replace(
            self,
            name=name,
            parts=tuple(p.with_name(f"{name}_d{k}") for k, p in zip(self.derivatives, self.parts)),
        )

    def freqresp(self, f_hz):
        """The response seen from x when the derivatives are exact: sum_i G_i (j w)^d_i."""
        import numpy as np  # lazy, as DiscreteFeedforward: import ffgen stays free of NumPy

        f = np.asarray(f_hz, dtype=float)
        return sum(
            p.freqresp(f) * (2j * np.pi * f) ** k for k, p in zip(self.derivatives, self.parts)
        )

    def max_errors(self, band_hz: float | None = None, points: int = 501) -> dict:
        """Largest relative error of :meth:`freqresp` against the plant's inverse over
        0..``band_hz`` Hz (None: ``defaults["evaluation.band_hz"]``, 50 Hz)."""
        import numpy as np  # lazy, see freqresp

        if self.plant is None:
            raise DesignError("this controller has no plant to compare with")
        band_hz = defaults["evaluation.band_hz"] if band_hz is None else band_hz
        f = np.linspace(0.0, band_hz, points)
        ratio = self.freqresp(f) * self.plant.freqresp(f)
        return {"band_hz": band_hz, "max_rel_error": float(np.max(np.abs(ratio - 1)))}

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "fs": self.fs,
            "method": self.method,
            "accuracy": self.accuracy,
            "inputs": list(self.inputs),
            "parts": [
                dict(p.to_dict(), input=input_name(k)) for k, p in zip(self.derivatives, self.parts)
            ],
            "plant": self.plant.to_dict() if self.plant is not None else None,
            "info": {k: _jsonable(v) for k, v in self.info},
        }


def design_sources(
    plant, fs: float, given: int = 2, accuracy: int = 2, lead=0, name: str | None = None
) -> SourcedFeedforward:
    """The inverse of an all-pole plant on x, x', ..., x^(given) (BDM beyond).

    With a ``lead`` of L samples the controller inverts e^{-s L dt} G(s) (it compensates a
    known delay of L dt, e.g. L = 1/2 for the zero-order hold): the advance is the Taylor
    shift x(t + L dt) = sum_l (L dt)^l / l! x^(l)(t), kept to derivative n + 3 (n the plant's
    order), so the weights stay exact: c'_k = sum_j c_j (L dt)^(k-j) / (k-j)!.

    Parameters
    ----------
    plant : Plant-like
        G(s) = b_0 / D(s), no zeros (descending powers of s).
    fs : float
        Sampling rate in Hz.
    given : int
        Highest derivative the integrator provides (0: x only, 1: x and x', 2: also x'').
    accuracy : int
        BDM accuracy order of the derivatives beyond ``given`` (stencils of x^(given)).
    lead : int or Fraction or str
        Delay to compensate, in samples (exact: "1/2" is half a sample), >= 0.
    name : str, optional
        Design name; parts are ``<name>_d<k>``.

    Returns
    -------
    SourcedFeedforward
        Parts for the inputs 0..min(given, n) (n = plant order), each an FIR with exact and
        closed-form taps.
    """
    plant = as_plant(plant)
    fs = positive_number(fs, "fs", DesignError)
    given = integer_in(given, "highest derivative given", 0, MAX_GIVEN, DesignError)
    accuracy = integer_in(accuracy, "accuracy", 1, 20, DesignError)
    if len(plant.num) != 1:
        raise DesignError(
            f"derivative sources are derived for all-pole plants; {plant.name} "
            f"has {len(plant.num) - 1} zero(s): fit the sources instead"
        )
    try:
        lead = Fraction(lead)
    except (TypeError, ValueError):
        raise DesignError(f"lead must be a number of samples, got {lead!r}") from None
    if lead < 0 or lead > 8:
        raise DesignError(f"lead must be between 0 and 8 samples, got {lead}")
    n = len(plant.den) - 1
    top = min(given, n)
    dt_value = to_rational(Fraction(1) / Fraction(repr(fs)))
    a_syms = sp.symbols(f"a_0:{n + 1}")
    b0, dt = sp.Symbol("b_0"), sp.Symbol("dt", positive=True)
    values = dict(zip(a_syms, ascending_rationals(plant.den)))
    values[b0] = to_rational(plant.num[0])
    values[dt] = dt_value
    name = name or default_design_name(plant.name, "bdm", accuracy) + f"_src{top}"
    check_name(name)
    tau = to_rational(lead) * dt
    # the Taylor-shifted inverse, SHIFT_TERMS orders beyond n: a_n tau s^(n+1) is what the
    # shift adds first, and at tens of Hz it is not small against D(s) itself
    n_eff = n + (SHIFT_TERMS if lead else 0)
    coeff = [
        sum(
            a_syms[j] * tau ** (k - j) / sp.factorial(k - j)
            for j in range(max(0, k - n_eff), min(k, n) + 1)
        )
        / b0
        for k in range(n_eff + 1)
    ]
    parts, stencils = [], []
    for k in range(top + 1):
        closed = [coeff[k]]
        if k == top:
            for j in range(1, n_eff - top + 1):
                st = bdm_stencil(j, accuracy)
                stencils.append(st.as_dict())
                weights = st.padded(j + accuracy)
                closed += [sp.Integer(0)] * (len(weights) - len(closed))
                for i, w in enumerate(weights):
                    closed[i] += coeff[top + j] * w / dt**j
        closed = tuple(sp.expand(c) for c in closed)
        exact = tuple(sp.Rational(c.subs(values)) for c in closed)
        taps = tuple(to_float(v) for v in exact)
        if not all(math.isfinite(v) for v in taps):
            raise DesignError("a derivative-source tap is not finite in double")
        used = sorted({str(s) for c in closed for s in c.free_symbols})
        parts.append(
            DiscreteFeedforward(
                b=taps,
                a=(1.0,),
                fs=float(fs),
                method="sources-bdm",
                plant=plant,
                name=f"{name}_d{k}",
                accuracy=accuracy if k == top and n_eff > top else None,
                b_exact=exact,
                a_exact=(sp.Integer(1),),
                b_closed=closed,
                a_closed=(sp.Integer(1),),
                symbols=tuple(
                    (s, values[sp.Symbol(s, positive=True) if s == "dt" else sp.Symbol(s)])
                    for s in used
                ),
                info=(("input", input_name(k)),),
            )
        )
    info = (
        ("given", top),
        ("lead_samples", str(lead)),
        ("stencils", stencils),
        (
            "note",
            f"BDM of accuracy {accuracy} supplies derivatives {top + 1}..{n_eff} "
            f"from {input_name(top)}"
            if n_eff > top
            else "no derivative from differences",
        ),
    )
    return SourcedFeedforward(
        tuple(range(top + 1)),
        tuple(parts),
        float(fs),
        "sources-bdm",
        plant,
        name,
        accuracy if n_eff > top else None,
        info,
    )
