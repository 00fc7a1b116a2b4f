"""The exact inverse of a p x p plant: G^-1 = adj(G) / det(G) over one common denominator.

With d(s) the least common multiple of the entries' denominators, G = M / d for a polynomial
matrix M, so G^-1 = d adj(M) / det(M). The greatest common divisor of det(M) and every entry of
d adj(M) is cancelled (exact polynomial arithmetic over Q, SymPy), which leaves

    G^-1 = P(s) / Q(s),   P a p x p polynomial matrix, Q monic,

the one common denominator. The transmission zeros are the zeros of det G = det(M) / d^p after
cancellation; an inverse whose denominator Q has a zero with Re >= 0 (a transmission zero in the
closed right half plane: right-half-plane or on the imaginary axis) is unstable and refused,
naming the zero. (No MIMO ZPETC is offered.)

Each entry P_ij / Q, put in lowest terms, is an ordinary SISO target
(:class:`ffgen.derive.inverse.Target`, ascending powers of s) and splits like Eqs. 12-13 through
:func:`ffgen.derive.inverse.split_improper`. Its relative degree deg P_ij - deg Q (how many
derivatives of the desired displacement it needs) does not depend on the cancellation; the
relative degree of a row is the largest of its entries'.

Examples
--------
>>> from ffgen.derive.mimo_plant import MimoPlant
>>> g = MimoPlant.from_strings([["1/(s+1)", "0"], ["0", "2/((s+2)*(s+3))"]])
>>> inv = mimo_inverse(g)
>>> inv.row_relative_degrees
(1, 2)
>>> inv.entry_target(1, 1).num
(3, 5/2, 1/2)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import reduce

import sympy as sp
from sympy.polys.matrices import DomainMatrix

from ffgen.derive.exact import to_rational
from ffgen.derive.inverse import Split, Target, _fmt_root, polynomial_roots, split_improper
from ffgen.derive.mimo_plant import MimoPlant, as_mimo_plant
from ffgen.errors import DesignError
from ffgen.lti import continuous_response

__all__ = ["MimoInverse", "mimo_inverse"]

_S = sp.Symbol("s")
_RING = sp.QQ[_S]


def _ring_poly(coeffs_desc):
    """Descending Fractions -> an element of Q[s]."""
    return _RING.from_sympy(sp.Poly([to_rational(c) for c in coeffs_desc], _S).as_expr())


def _ascending(elem) -> tuple:
    """An element of Q[s] -> ascending SymPy Rationals (the zero polynomial is (0,))."""
    if not elem:
        return (sp.Integer(0),)
    return tuple(reversed(sp.Poly(_RING.to_sympy(elem), _S).all_coeffs()))


def _degree(asc) -> int:
    return len(asc) - 1


@dataclass(frozen=True)
class MimoInverse:
    """G^-1 = P / Q of a p x p plant, exact.

    Parameters
    ----------
    plant : MimoPlant
        The plant inverted.
    numerators : tuple of tuple of tuple
        P_ij, ascending SymPy Rationals in s (``(0,)`` for a zero entry).
    denominator : tuple
        Q, ascending, monic: the one common denominator after cancellation.
    det_num, det_den : tuple
        det G in lowest terms, ascending.
    transmission_zeros : tuple of complex
        The zeros of det G (rad/s), from roots at 50 digits.
    """

    plant: MimoPlant
    numerators: tuple
    denominator: tuple
    det_num: tuple
    det_den: tuple
    transmission_zeros: tuple

    @property
    def size(self) -> int:
        """p of the p x p inverse."""
        return len(self.numerators)

    def is_zero(self, i: int, j: int) -> bool:
        """True when entry (i, j) of G^-1 is zero.

        Parameters
        ----------
        i, j : int
            Row (command u_{i+1}) and column (desired x_{j+1}), from 0.
        """
        return all(c == 0 for c in self.numerators[i][j])

    def entry_target(self, i: int, j: int) -> Target:
        """Entry (i, j) of G^-1 in lowest terms as a SISO target (ascending powers of s).

        Parameters
        ----------
        i, j : int
            Row (command u_{i+1}) and column (desired x_{j+1}), from 0.
        """
        if self.is_zero(i, j):
            raise DesignError(f"entry ({i + 1},{j + 1}) of the inverse is zero")
        num = _RING.from_sympy(sp.Poly(list(reversed(self.numerators[i][j])), _S).as_expr())
        den = _RING.from_sympy(sp.Poly(list(reversed(self.denominator)), _S).as_expr())
        g = _RING.gcd(num, den)
        num, den = _RING.quo(num, g), _RING.quo(den, g)
        lead = _ascending(den)[-1]
        return Target(
            tuple(c / lead for c in _ascending(num)),
            tuple(c / lead for c in _ascending(den)),
            "inverse",
            (("mimo_entry", (i + 1, j + 1)),),
        )

    @property
    def relative_degrees(self) -> tuple:
        """deg P_ij - deg Q per entry (None for a zero entry): the derivatives each needs."""
        q = _degree(self.denominator)
        return tuple(
            tuple(
                None if self.is_zero(i, j) else _degree(self.numerators[i][j]) - q
                for j in range(self.size)
            )
            for i in range(self.size)
        )

    @property
    def row_relative_degrees(self) -> tuple:
        """The largest relative degree in each row (command u_i)."""
        return tuple(max(d for d in row if d is not None) for row in self.relative_degrees)

    def split(self, i: int, j: int) -> Split | None:
        """Eqs. 12-13 for entry (i, j) in lowest terms; None when the entry is proper.

        Parameters
        ----------
        i, j : int
            Row and column, from 0.
        """
        target = self.entry_target(i, j)
        if target.relative_degree <= 0:
            return None
        return split_improper(target.num, target.den)

    def freqresp(self, f_hz):
        """G^-1(j 2 pi f) from P / Q: array of shape ``(len(f_hz), p, p)``.

        Parameters
        ----------
        f_hz : array_like
            Frequencies in Hz.
        """
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        den = [float(c) for c in reversed(self.denominator)]
        out = np.empty((len(f), self.size, self.size), dtype=complex)
        for i, row in enumerate(self.numerators):
            for j, num in enumerate(row):
                out[:, i, j] = continuous_response([float(c) for c in reversed(num)], den, f)
        return out

    def to_dict(self) -> dict:
        """JSON-ready summary: exact P, Q, det G, transmission zeros, relative degrees."""
        return {
            "plant": self.plant.name,
            "denominator": [str(c) for c in self.denominator],
            "numerators": [[[str(c) for c in e] for e in row] for row in self.numerators],
            "det_num": [str(c) for c in self.det_num],
            "det_den": [str(c) for c in self.det_den],
            "transmission_zeros": [[z.real, z.imag] for z in self.transmission_zeros],
            "relative_degrees": [list(r) for r in self.relative_degrees],
            "row_relative_degrees": list(self.row_relative_degrees),
        }


def mimo_inverse(plant) -> MimoInverse:
    """The exact inverse adj(G)/det(G) of a p x p plant, refusing unstable or singular ones.

    Parameters
    ----------
    plant : MimoPlant or anything :func:`ffgen.derive.mimo_plant.as_mimo_plant` takes
        G(s).

    Returns
    -------
    MimoInverse
        P / Q over one common denominator, the transmission zeros and the relative degrees.

    Raises
    ------
    DesignError
        det G = 0 (singular or rank-deficient plant); a transmission zero (a zero of Q) in
        the closed right half plane, named; a zero at s = 0 (the inverse integrates).
    """
    plant = as_mimo_plant(plant)
    p = plant.size
    nums = [[_ring_poly(g.num) for g in row] for row in plant.entries]
    dens = [[_ring_poly(g.den) for g in row] for row in plant.entries]
    lcm = reduce(_RING.lcm, [d for row in dens for d in row])
    m = [[_RING.quo(lcm, dens[i][j]) * nums[i][j] for j in range(p)] for i in range(p)]
    matrix = DomainMatrix(m, (p, p), _RING)
    det_m = matrix.det()
    if not det_m:
        raise DesignError(
            f"the plant {plant.name} is singular: det G(s) = 0 identically, so it has no inverse"
        )
    adj = matrix.adjugate().to_list() if p > 1 else [[_RING.one]]
    p_entries = [[lcm * adj[i][j] for j in range(p)] for i in range(p)]
    common = reduce(_RING.gcd, [e for row in p_entries for e in row if e], det_m)
    q = _RING.quo(det_m, common)
    lead = _ascending(q)[-1]
    numerators = tuple(
        tuple(tuple(c / lead for c in _ascending(_RING.quo(e, common))) for e in row)
        for row in p_entries
    )
    denominator = tuple(c / lead for c in _ascending(q))
    det_den_full = lcm**p
    g = _RING.gcd(det_m, det_den_full)
    det_num, det_den = _ascending(_RING.quo(det_m, g)), _ascending(_RING.quo(det_den_full, g))
    zeros = tuple(complex(z) for z in polynomial_roots(det_num))
    poles = [complex(z) for z in polynomial_roots(denominator)]
    # a zero of det G is a pole of G^-1; the check on Q's roots as well guards the cancellation
    bad = [z for z in zeros if z.real >= 0]
    bad += [z for z in poles if z.real >= 0 and all(abs(z - b) > 1e-9 * abs(z) for b in bad)]
    if bad:
        where = (
            "at s = 0 (the inverse would integrate)"
            if bad[0] == 0
            else ("in the right half plane or on the imaginary axis")
        )
        raise DesignError(
            f"the plant {plant.name} has transmission zeros {where} at s = "
            + ", ".join(_fmt_root(z) for z in bad)
            + " rad/s, so its inverse is unstable; no MIMO ZPETC is available"
        )
    return MimoInverse(plant, numerators, denominator, det_num, det_den, zeros)
