"""design(): plant model -> DiscreteFeedforward, with closed forms and exact values.

The pipeline runs once on symbols (a_k, b_k, dt and, for matched pole-zero, the roots) to get
the closed forms, then the exact model values are substituted into those very expressions:
the numeric taps *are* the closed forms evaluated, rounded once to double.

Examples
--------
>>> ff = design("avgA", fs=2000, method="bdm", accuracy=2)
>>> ff.n_taps, ff.is_fir
(5, True)
>>> ff.b_closed[4]
3*a_3/(2*b_0*dt**3)
"""

from __future__ import annotations

import math
from fractions import Fraction

import sympy as sp

from ffgen.checks import integer_in, positive_number
from ffgen.defaults import defaults
from ffgen.derive.choices import DISCRETIZATIONS, METHODS
from ffgen.derive.closedform import finish_expr, finish_ring
from ffgen.derive.discretize import discretize, tustin_constant
from ffgen.derive.exact import decimal_fraction, to_float, to_rational
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.inverse import ROOT_DIGITS, continuous_target, polynomial_roots
from ffgen.derive.naming import check_name, default_design_name
from ffgen.derive.plant import as_plant
from ffgen.errors import DesignError, FFGenError, FFGenWarning

__all__ = ["design", "METHODS", "DISCRETIZATIONS", "MAX_ACCURACY", "FFGenWarning"]

MAX_ACCURACY = 20
"""Highest BDM accuracy order a design accepts."""


def _root_values(asc, prefix):
    """Symbols and values (ROOT_DIGITS) for the nonzero roots of an ascending polynomial."""
    lead_zeros = next(i for i, c in enumerate(asc) if c != 0)
    roots = polynomial_roots(asc[lead_zeros:])
    syms = sp.symbols(f"{prefix}_1:{len(roots) + 1}") if roots else ()
    values = {
        s: sp.Float(r.real, ROOT_DIGITS) + sp.I * sp.Float(r.imag, ROOT_DIGITS)
        for s, r in zip(syms, roots)
    }
    return tuple(syms), values


def design(
    plant,
    fs=None,
    method: str = "bdm",
    accuracy: int = 2,
    discretization: str = "tustin",
    prewarp_hz: float = 0.0,
    zpetc: bool = False,
    lowpass_order: int | None = None,
    lowpass_cutoff_hz: float | None = None,
    name: str | None = None,
) -> DiscreteFeedforward:
    """Design the discrete feedforward controller for ``plant`` sampled at ``fs`` Hz.

    Parameters
    ----------
    plant : Plant, str, scipy/python-control system or (num, den)
        G(s); coefficient lists in descending powers of s (see
        :func:`ffgen.derive.plant.as_plant`).
    fs : float, optional
        Sampling rate in Hz (default ``defaults["ffgen.fs"]``, 2000).
    method : {"bdm", "cdm", "lowpass", "proper"}
        How the derivatives of the improper inverse are obtained: backward differences of
        order ``accuracy``; CDM with linear acceleration extrapolation (at most three
        derivatives); a Butterworth low-pass of ``lowpass_order`` at ``lowpass_cutoff_hz``
        (Eq. 11; any derivatives still left use BDM); or "proper" for an inverse that needs none.
    accuracy : int
        BDM accuracy order, 1..:data:`MAX_ACCURACY`: the stencils' error is O(dt^accuracy).
    discretization : {"tustin", "matched"}
        For the proper parts (the filters over N(s)); irrelevant when N is a constant.
    prewarp_hz : float
        Tustin prewarp frequency (0: none).
    zpetc : bool
        Apply ZPETC (Eqs. 16-20) to right-half-plane zeros instead of refusing them.
    lowpass_order : int, optional
        Order of the Butterworth low-pass (method "lowpass"; default: the plant's relative
        degree, which makes the inverse proper).
    lowpass_cutoff_hz : float, optional
        Cut-off of that low-pass in Hz (required with method "lowpass").
    name : str, optional
        Design name (a C identifier, :func:`ffgen.derive.naming.check_name`), by default like
        ``ff_avgA_bdm2``.

    Returns
    -------
    DiscreteFeedforward
        ``b``, ``a`` in ascending powers of z^-1 with closed forms and exact values.
    """
    plant = as_plant(plant)
    fs = defaults["ffgen.fs"] if fs is None else fs
    if name is not None:
        try:
            check_name(name)
        except FFGenError as exc:
            raise DesignError(str(exc)) from None
    fs_exact, prewarp, accuracy, lowpass_order = _check_options(
        plant, fs, method, discretization, accuracy, prewarp_hz, lowpass_order, lowpass_cutoff_hz
    )
    lowpass = method == "lowpass"
    target = continuous_target(
        plant,
        zpetc=zpetc,
        lowpass_order=lowpass_order if lowpass else None,
        lowpass_cutoff_hz=lowpass_cutoff_hz if lowpass else None,
    )
    n, m = len(target.num) - 1, len(target.den) - 1
    if n - m > 0 and method == "proper":
        raise DesignError(f"the inverse is improper by {n - m}; use method bdm, cdm or lowpass")
    if method == "cdm" and n - m > 3:
        raise DesignError(
            f"CDM provides derivatives up to the third, but the inverse needs {n - m}; use BDM"
        )
    derivative_method = "cdm" if method == "cdm" else "bdm"
    b_closed, a_closed, b_exact, a_exact, values, stencils = _derive(
        target, fs_exact, derivative_method, accuracy, discretization, prewarp
    )

    uses_accuracy = derivative_method == "bdm" and n > m
    info = [
        ("target", target.kind),
        ("inverse_relative_degree", n - m),
        ("stencils", [st.as_dict() for st in stencils]),
    ]
    if n <= m:
        info.append(("note", "the inverse is proper: no derivative terms"))
    info.extend(target.info)
    if zpetc and target.kind == "inverse":
        info.append(("zpetc_note", "no right-half-plane zeros: plain inverse"))
    tnum, tden = target.descending()
    for c in tnum + tden:  # the responses evaluate the target in double
        to_float(
            c,
            "a coefficient of the continuous target",
            "rescale the model (its gain or its time unit)"
            + (", or raise the low-pass cut-off" if lowpass else ""),
        )
    return DiscreteFeedforward(
        b=tuple(to_float(v, f"the discrete coefficient b[{k}]") for k, v in enumerate(b_exact)),
        a=tuple(to_float(v, f"the discrete coefficient a[{k}]") for k, v in enumerate(a_exact)),
        fs=float(fs_exact),
        method=method,
        plant=plant,
        name=name or default_design_name(plant.name, method, accuracy if uses_accuracy else None),
        accuracy=accuracy if uses_accuracy else None,
        discretization=discretization if m > 0 else None,
        target_num=tuple(decimal_fraction(c) for c in tnum),
        target_den=tuple(decimal_fraction(c) for c in tden),
        b_exact=b_exact,
        a_exact=a_exact,
        b_closed=b_closed,
        a_closed=a_closed,
        symbols=tuple((str(k), v) for k, v in values.items()),
        info=tuple(info),
    )


def _check_options(
    plant, fs, method, discretization, accuracy, prewarp_hz, lowpass_order, lowpass_cutoff_hz
):
    """Validate the design options: (exact fs, prewarp in Hz, accuracy, low-pass order)."""
    fs_exact = Fraction(repr(positive_number(fs, "fs", DesignError)))
    nyquist = float(fs_exact) / 2
    if method not in METHODS:
        raise DesignError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if discretization not in DISCRETIZATIONS:
        raise DesignError(f"unknown discretization {discretization!r}; choose tustin or matched")
    accuracy = integer_in(accuracy, "accuracy", 1, MAX_ACCURACY, DesignError)
    prewarp = float(prewarp_hz or 0.0)
    if prewarp and not (math.isfinite(prewarp) and 0 < prewarp < nyquist):
        raise DesignError("prewarp frequency must be between 0 and the Nyquist frequency")
    if prewarp and discretization != "tustin":
        raise DesignError("prewarping applies to Tustin only")
    if method == "lowpass":
        if lowpass_cutoff_hz is None:
            raise DesignError("method lowpass needs a cut-off frequency (--lowpass-cutoff)")
        if lowpass_order is None:  # just enough poles to make the inverse proper (Eq. 11)
            lowpass_order = max(plant.relative_degree, 1)
        if not positive_number(lowpass_cutoff_hz, "low-pass cut-off", DesignError) < nyquist:
            raise DesignError("low-pass cut-off must be below the Nyquist frequency")
    elif lowpass_order is not None or lowpass_cutoff_hz is not None:
        raise DesignError("low-pass filter options need method 'lowpass'")
    return fs_exact, prewarp, accuracy, lowpass_order


def _derive(target, fs_exact, derivative_method, accuracy, discretization, prewarp):
    """Closed forms (in a_k, b_k, dt), exact values, the symbol values and the stencils."""
    n, m = len(target.num) - 1, len(target.den) - 1
    a_syms = sp.symbols(f"a_0:{n + 1}")
    b_syms = sp.symbols(f"b_0:{m + 1}")
    dt = sp.Symbol("dt", positive=True)
    values = dict(zip(a_syms + b_syms, list(target.num) + list(target.den)))
    values[dt] = to_rational(1 / fs_exact)
    options = dict(
        derivative_method=derivative_method, accuracy=accuracy, discretization=discretization
    )
    rational = all(c.is_Rational for c in target.num + target.den)
    if rational and ((discretization == "tustin" and not prewarp) or m == 0):
        # fast path: a polynomial ring over QQ in the coefficients and 1/dt
        _, *gens = sp.ring([str(x) for x in a_syms + b_syms] + ["inv_dt"], sp.QQ)
        raw = discretize(
            gens[: n + 1], gens[n + 1 : -1], c=2 * gens[-1], inv_dt=gens[-1], **options
        )
        point = list(target.num) + list(target.den) + [1 / values[dt]]
        forms = finish_ring(raw, gens, a_syms + b_syms, dt, point, clear_power=m)
        return (*forms, values, raw.stencils)
    pole_syms, zero_syms = (), ()
    if discretization == "matched" and m > 0:
        pole_syms, pole_values = _root_values(target.den, "p")
        zero_syms, zero_values = _root_values(target.num[: m + 1] if n > m else target.num, "q")
        values.update(pole_values)
        values.update(zero_values)
    raw = discretize(
        a_syms,
        b_syms,
        c=tustin_constant(dt, prewarp or None),
        inv_dt=1 / dt,
        dt=dt,
        pole_syms=pole_syms,
        zero_syms=zero_syms,
        **options,
    )
    clear = dt**m if discretization == "tustin" and not prewarp else 1
    return (*finish_expr(raw, values, clear), values, raw.stencils)
