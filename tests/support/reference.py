"""Reference filters for the code-generation tests, independent of the generated code.

``exact_filter`` runs ``u_i = sum_k b_k x_{i-k} - sum_{k>=1} a_k u_{i-k}`` over the same double
inputs the generated code sees, in exact rational arithmetic for a FIR and in mpmath at 50
digits for an IIR, optionally from rest at ``x0`` and with the coefficients switched during
the run (a bank): the mathematics the generated step approximates. ``benchmark_plant`` is
the control plant of the RTHS benchmark (shared/data/rths-benchmark/README.md), built here
from its parameters.
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath

from ffgen.derive.plant import Plant

__all__ = ["exact_filter", "relative_error", "benchmark_plant", "ten_pole_plant"]


def _number(value, iir: bool):
    value = Fraction(value) if not isinstance(value, Fraction) else value
    return mpmath.mpf(value.numerator) / value.denominator if iir else value


def exact_filter(b, a, x, *, x0=None, switches=None) -> list[float]:
    """The filter over the doubles ``x`` (rounded to double only at the end).

    Parameters
    ----------
    b, a : sequence of numbers (Fraction, int, float; a[0] == 1), ascending powers of z^-1,
        or, with ``switches``, a list of (b, a) pairs: the designs of a bank.
    x0 : float, optional
        Rest position before the start: x history x0, u history DC gain * x0 of the design in
        use at the start (else rest at 0).
    switches : dict of int to int, optional
        {sample index: design index}: from that sample on, the design's coefficients (the
        histories carry on).
    """
    bank = list(b) if switches is not None else [(b, a)]
    iir = any(len(pair[1]) > 1 for pair in bank)
    with mpmath.workdps(50):
        designs = [
            ([_number(v, iir) for v in bb], [_number(v, iir) for v in aa]) for bb, aa in bank
        ]
        current = switches.get(0, 0) if switches else 0
        nb = max(len(d[0]) for d in designs)
        na = max(len(d[1]) for d in designs) - 1
        rest = _number(x0 if x0 is not None else 0.0, iir)
        bb, aa = designs[current]
        dc = sum(bb) / sum(aa)
        xs = [rest] * (nb - 1)  # newest first
        us = [dc * rest] * na
        out = []
        for i, value in enumerate(x):
            if switches and i in switches:
                current = switches[i]
            bb, aa = designs[current]
            xi = _number(float(value), iir)
            hist = [xi] + xs
            u = sum(bb[k] * hist[k] for k in range(len(bb)))
            u -= sum(aa[k] * us[k - 1] for k in range(1, len(aa)))
            xs = hist[: nb - 1]
            us = ([u] + us)[:na]
            out.append(float(u))
        return out


def relative_error(got, ref) -> float:
    """max |got - ref| / max |ref|."""
    return max(abs(g - r) for g, r in zip(got, ref)) / max(abs(r) for r in ref)


def benchmark_plant() -> Plant:
    """The RTHS benchmark's control plant, command u (V) -> actuator displacement (m):

    G(s) = g a1b0 / [((m_e s^2 + c_e s + k_e)(s + a3) + a2 s)(s^2 + beta1 s + beta2) + a1b0],
    c_e = 2 zeta_e sqrt(k_e m_e); five poles, no zeros (nominal parameters)."""
    g, a1b0, a2, a3, beta1, beta2 = 1.0261, 2.1283e13, 4.2297e6, 3.3, 425.0, 9.9976e4
    m_e, k_e, zeta_e = 29.13, 1.19e6, 0.0097
    c_e = 2.0 * zeta_e * math.sqrt(k_e * m_e)
    f = [Fraction(repr(v)) for v in (g, a1b0, a2, a3, beta1, beta2, m_e, k_e, c_e)]
    g, a1b0, a2, a3, beta1, beta2, m_e, k_e, c_e = f

    def mul(p, q):
        out = [Fraction(0)] * (len(p) + len(q) - 1)
        for i, u in enumerate(p):
            for j, v in enumerate(q):
                out[i + j] += u * v
        return out

    actuator = mul([m_e, c_e, k_e], [Fraction(1), a3])  # descending powers of s
    actuator[2] += a2
    den = mul(actuator, [Fraction(1), beta1, beta2])
    den[-1] += a1b0
    return Plant.from_coeffs([g * a1b0], den, name="rths_benchmark")


def ten_pole_plant() -> Plant:
    """Ten real poles at -10, -20, ..., -100 rad/s, DC gain 1, no zeros."""
    poles = range(10, 101, 10)
    return Plant.from_zpk([], [-p for p in poles], math.prod(poles), name="ten_poles")
