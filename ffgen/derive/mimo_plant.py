"""Continuous p x p plant matrices G(s) of coupled actuators, with exact entries.

A :class:`MimoPlant` holds one :class:`~ffgen.derive.plant.Plant` per entry: ``G[i][j]`` maps
the command of actuator ``j + 1`` to the displacement of actuator ``i + 1``. Every entry keeps
exact :class:`fractions.Fraction` coefficients in descending powers of s, in lowest terms with
a monic denominator (the canonical form of :func:`ffgen.derive.parser.parse_model`); a zero
entry (no coupling) is the plant ``0/1``. Floats are taken at their shortest decimal repr, as
everywhere in ffgen.

Constructors: :meth:`MimoPlant.from_strings` (a matrix of model strings in the grammar of
:mod:`ffgen.derive.parser`, never evaluated; a zero entry is written ``"0"``),
:meth:`MimoPlant.from_coeffs`, :meth:`MimoPlant.from_zpk` (exact expansion of the factors),
:meth:`MimoPlant.from_state_space` (exact, entry by entry through
:func:`ffgen.derive.plant.state_space_polynomials`), :meth:`MimoPlant.builtin` (the maRTHS
plant) and :func:`as_mimo_plant`, which also takes python-control ``TransferFunction`` and
``StateSpace`` and scipy.signal ``StateSpace`` objects.

Only square plants are accepted: a p x q plant (p != q) has no inverse, and the left and right
inverses are not implemented, so it is a :class:`~ffgen.errors.ModelError`.

Examples
--------
>>> g = MimoPlant.from_strings([["1/(s+1)", "0.5/(s+2)"], ["0", "2/(s+3)"]])
>>> g.size
2
>>> g.entry(0, 1).num, g.entry(0, 1).den
((Fraction(1, 2),), (Fraction(1, 1), Fraction(2, 1)))
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from fractions import Fraction

from ffgen.derive.parser import parse_model
from ffgen.derive.plant import Plant, _exact, state_space_polynomials
from ffgen.derive.polynomials import is_zero, pdiv_exact, pgcd, pmul, ptrim
from ffgen.errors import ModelError, UnknownModelError

__all__ = ["MimoPlant", "as_mimo_plant", "MAX_SIZE", "MARTHS_SOURCE", "mimo_builtin_names"]

MAX_SIZE = 6
"""Largest p of a p x p plant (exact adjugates grow quickly with p)."""

_ZERO_ENTRY = re.compile(r"\s*[+-]?(0+\.?0*|\.0+)([eE][+-]?\d+)?\s*")

MARTHS_SOURCE = (
    "maRTHS benchmark (Condori Uribe et al. 2023, Front. Built Environ. 9:1270996), nominal "
    "control plant of Support_files/Add_Code_Data/fcn_build_uncert_plant.m, lines 9-23 "
    "(package FermandoisLab/maRTHS-bmk-RoDeAC eb0f21b, MIT licence)"
)
"""Where the built-in maRTHS plant comes from."""


def _marths_zpk():
    """The nominal maRTHS plant as MATLAB builds it: zpk(z, p, k) per entry, rad/s.

    fcn_build_uncert_plant.m, lines 9-23: the frame poles (-50 -+ 63j) 2 pi (lines 9-10);
    column 1 (H11, H21) zeros -120 2 pi, -90 2 pi and poles -2.65 2 pi, -40 2 pi (lines 13-14),
    gains 2165.2 and 349.95 (lines 15-16); column 2 zeros -3 2 pi (H12) and -5 2 pi (H22),
    poles -3.5 2 pi, -18.5 2 pi (lines 19-21), gains 4.5394e6 and 1.9238e7 (lines 22-23). Each
    entry's poles are its column's two poles and the frame pair (lines 27 and 46). The roots
    are the doubles MATLAB computes (left to right, as written), which the exact expansion
    then takes at their shortest repr.
    """
    two_pi = 2 * math.pi
    frame = [complex(-50 * two_pi, -63 * two_pi), complex(-50 * two_pi, 63 * two_pi)]
    col1_zeros = [-120 * two_pi, -90 * two_pi]
    col1_poles = [-2.65 * two_pi, -40 * two_pi] + frame
    col2_poles = [-3.5 * two_pi, -18.5 * two_pi] + frame
    return [
        [(col1_zeros, col1_poles, "2165.2"), ([-3 * two_pi], col2_poles, "4.5394e6")],
        [(col1_zeros, col1_poles, "349.95"), ([-5 * two_pi], col2_poles, "1.9238e7")],
    ]


_BUILTINS = {"marths": ("maRTHS", _marths_zpk, MARTHS_SOURCE)}


def mimo_builtin_names() -> list[str]:
    """Names accepted by :meth:`MimoPlant.builtin`."""
    return [known for known, _, _ in _BUILTINS.values()]


def _lowest_terms(num, den, name: str, source: str) -> Plant:
    """An exact entry (descending Fractions) in lowest terms with a monic denominator."""
    num_asc, den_asc = ptrim(list(num)[::-1]), ptrim(list(den)[::-1])
    if is_zero(den_asc):
        raise ModelError(f"{name}: the denominator is zero")
    if is_zero(num_asc):
        return Plant((Fraction(0),), (Fraction(1),), name, source)
    g = pgcd(num_asc, den_asc)
    if len(g) > 1:
        num_asc, den_asc = pdiv_exact(num_asc, g), pdiv_exact(den_asc, g)
    lead = den_asc[-1]
    return Plant(
        tuple(c / lead for c in reversed(num_asc)),
        tuple(c / lead for c in reversed(den_asc)),
        name,
        source,
    )


def _exact_poly_from_roots(roots, what: str) -> list:
    """Ascending exact coefficients of prod (s - r): real roots at their shortest repr, and a
    complex pair a -+ b j as s^2 - 2 a s + a^2 + b^2, exactly (no floating-point expansion)."""
    import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

    try:
        r = [complex(x) for x in np.atleast_1d(np.asarray(roots, dtype=complex)).ravel()]
    except (TypeError, ValueError):
        raise ModelError(f"{what} must be numbers") from None
    if not all(math.isfinite(x.real) and math.isfinite(x.imag) for x in r):
        raise ModelError(f"{what} must be finite")
    poly = [Fraction(1)]
    upper = sorted((x for x in r if x.imag > 0), key=lambda x: (x.real, x.imag))
    lower = sorted((x.conjugate() for x in r if x.imag < 0), key=lambda x: (x.real, x.imag))
    if upper != lower:
        raise ModelError(f"complex {what} must come in exact conjugate pairs")
    for x in r:
        if x.imag == 0:
            poly = pmul(poly, [-_exact(x.real, what), Fraction(1)])
    for x in upper:
        a, b = _exact(x.real, what), _exact(x.imag, what)
        poly = pmul(poly, [a * a + b * b, -2 * a, Fraction(1)])
    return poly


def _coefficient_list(coeffs) -> list:
    """A coefficient sequence as a list; a single number (or numeric string) as one term."""
    if isinstance(coeffs, (str, bytes)) or not hasattr(coeffs, "__iter__"):
        return [coeffs]
    return list(coeffs)


def _rows(matrix, what: str) -> list:
    """The matrix as a list of rows, square, 1 <= p <= MAX_SIZE (ModelError otherwise)."""
    if isinstance(matrix, (str, bytes)) or not hasattr(matrix, "__iter__"):
        raise ModelError(f"the {what} must be a matrix (a list of rows)")
    raw = list(matrix)
    if not raw or any(isinstance(row, (str, bytes)) or not hasattr(row, "__iter__") for row in raw):
        raise ModelError(f"the {what} must be a nonempty list of rows")
    rows = [list(row) for row in raw]
    if not rows:
        raise ModelError(f"the {what} must be a nonempty list of rows")
    widths = {len(row) for row in rows}
    if len(widths) != 1:
        raise ModelError(f"the rows of the {what} have different lengths {sorted(widths)}")
    p, q = len(rows), widths.pop()
    _check_square(p, q)
    return rows


def _check_square(p: int, q: int) -> None:
    if p != q:
        raise ModelError(
            f"the plant is {p} x {q}: only square p x p plants have an inverse "
            "(left and right inverses of non-square plants are not implemented)"
        )
    if not 1 <= p <= MAX_SIZE:
        raise ModelError(f"the plant is {p} x {p}; the size must be 1 to {MAX_SIZE}")


@dataclass(frozen=True)
class MimoPlant:
    """Continuous p x p transfer matrix G(s), exact entries.

    Parameters
    ----------
    entries : tuple of tuple of Plant
        ``entries[i][j]`` is G_ij (input j + 1 to output i + 1), lowest terms, monic
        denominator; a zero entry is ``Plant((0,), (1,))``.
    name : str
        Short name used in banners and design names.
    source : str
        Where the plant comes from.
    """

    entries: tuple
    name: str = "mimo"
    source: str = ""

    # -- constructors -------------------------------------------------------------------
    @classmethod
    def _build(cls, rows, make_entry, name: str, source: str) -> MimoPlant:
        """Apply ``make_entry(item, label)`` -> (num, den) descending to every entry."""
        rows = _rows(rows, "plant matrix")
        entries = []
        for i, row in enumerate(rows):
            out = []
            for j, item in enumerate(row):
                label = f"entry ({i + 1},{j + 1})"
                try:
                    num, den = make_entry(item, label)
                except ModelError as exc:  # the same error type, naming the entry
                    raise type(exc)(f"{label}: {exc}") from None
                out.append(_lowest_terms(num, den, f"{name}_{i + 1}{j + 1}", source))
            entries.append(tuple(out))
        return cls(tuple(entries), name, source)

    @classmethod
    def from_strings(cls, matrix, name: str = "mimo") -> MimoPlant:
        """From a matrix of model strings (:func:`ffgen.derive.parser.parse_model`).

        Parameters
        ----------
        matrix : list of list of str
            ``matrix[i][j]`` is G_ij as an expression in s; ``"0"`` for no coupling.
        name : str
            Plant name.
        """

        def entry(text, label):
            if not isinstance(text, str):
                raise ModelError(f"{text!r} is not a model string")
            if _ZERO_ENTRY.fullmatch(text):
                return (Fraction(0),), (Fraction(1),)
            return parse_model(text)

        return cls._build(matrix, entry, name, "model strings")

    @classmethod
    def from_coeffs(cls, matrix, name: str = "mimo", *, order: str = "descending") -> MimoPlant:
        """From a matrix of ``(num, den)`` coefficient pairs.

        Parameters
        ----------
        matrix : list of list of (array_like, array_like)
            ``matrix[i][j] = (num, den)`` of G_ij; a numerator ``[0]`` for no coupling.
        name : str
            Plant name.
        order : {"descending", "ascending"}
            Power order of the coefficient lists (descending: scipy.signal's).
        """

        def entry(pair, label):
            if not (isinstance(pair, (tuple, list)) and len(pair) == 2):
                raise ModelError("expected a (num, den) pair")
            num, den = pair
            num, den = _coefficient_list(num), _coefficient_list(den)
            if order == "ascending":
                num, den = num[::-1], den[::-1]
            elif order != "descending":
                raise ModelError(f"order must be 'descending' or 'ascending', got {order!r}")
            nums = [_exact(c, f"num[{k}]") for k, c in enumerate(num)] or [Fraction(0)]
            dens = [_exact(c, f"den[{k}]") for k, c in enumerate(den)]
            if not dens:
                raise ModelError("the denominator is empty")
            return nums, dens

        return cls._build(matrix, entry, name, "coefficients")

    @classmethod
    def from_zpk(cls, matrix, name: str = "mimo", source: str = "zpk") -> MimoPlant:
        """From a matrix of ``(zeros, poles, gain)``, k prod(s - z) / prod(s - p), rad/s.

        Parameters
        ----------
        matrix : list of list of (array_like, array_like, float)
            ``matrix[i][j]`` for G_ij; a gain 0 for no coupling. Complex roots come in
            conjugate pairs; the factors are expanded exactly.
        name : str
            Plant name.
        source : str
            Where the plant comes from.
        """

        def entry(triple, label):
            if not (isinstance(triple, (tuple, list)) and len(triple) == 3):
                raise ModelError("expected a (zeros, poles, gain) triple")
            zeros, poles, gain = triple
            k = _exact(gain, "gain")
            num = [k * c for c in _exact_poly_from_roots(zeros, "zeros")]
            return num[::-1], _exact_poly_from_roots(poles, "poles")[::-1]

        return cls._build(matrix, entry, name, source)

    @classmethod
    def from_state_space(cls, a, b, c, d, name: str = "mimo", source: str = "state space"):
        """From ``x' = A x + B u``, ``y = C x + D u`` with p inputs and p outputs, exactly.

        Parameters
        ----------
        a, b, c, d : array_like
            n x n, n x p, p x n and p x p (float entries at their shortest repr).
        name : str
            Plant name.
        source : str
            Where the model comes from.
        """
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        try:
            B, C = np.atleast_2d(np.asarray(b, float)), np.atleast_2d(np.asarray(c, float))
            D = np.atleast_2d(np.asarray(d, float))
        except (TypeError, ValueError):
            raise ModelError("state-space matrices are not numeric") from None
        p, q = C.shape[0], B.shape[1]
        _check_square(p, q)
        if D.shape != (p, q):
            D = np.zeros((p, q)) if D.size == 1 and D.flat[0] == 0 else D
        if D.shape != (p, q):
            raise ModelError(f"state-space D is {D.shape}, expected {(p, q)}")
        # entry by entry, the SISO exact conversion (one implementation of it)
        cells = [[(B[:, [j]], C[[i], :], D[[i], [j]]) for j in range(q)] for i in range(p)]
        return cls._build(
            cells,
            lambda cell, _: state_space_polynomials(a, cell[0], cell[1], cell[2]),
            name,
            source,
        )

    @classmethod
    def builtin(cls, name: str) -> MimoPlant:
        """A built-in MIMO plant: ``"maRTHS"`` (case-insensitive), see :data:`MARTHS_SOURCE`.

        Parameters
        ----------
        name : str
            One of :func:`mimo_builtin_names`.
        """
        key = name.strip().lower() if isinstance(name, str) else None
        if key not in _BUILTINS:
            raise UnknownModelError(
                f"unknown MIMO model {name!r}; built in: {', '.join(mimo_builtin_names())}"
            )
        known, make, source = _BUILTINS[key]
        return cls.from_zpk(make(), known, source)

    # -- facts --------------------------------------------------------------------------
    @property
    def size(self) -> int:
        """p of the p x p plant."""
        return len(self.entries)

    def entry(self, i: int, j: int) -> Plant:
        """G_ij (0-based), input ``j + 1`` to output ``i + 1``.

        Parameters
        ----------
        i, j : int
            Row (output) and column (input), from 0.
        """
        return self.entries[i][j]

    def is_zero(self, i: int, j: int) -> bool:
        """True when G_ij is zero (no coupling from input j + 1 to output i + 1).

        Parameters
        ----------
        i, j : int
            Row and column, from 0.
        """
        return is_zero(self.entries[i][j].num)

    def freqresp(self, f_hz):
        """G(j 2 pi f) at frequencies in Hz: array of shape ``(len(f_hz), p, p)``.

        Parameters
        ----------
        f_hz : array_like
            Frequencies in Hz.
        """
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        out = np.empty((len(f), self.size, self.size), dtype=complex)
        for i, row in enumerate(self.entries):
            for j, g in enumerate(row):
                out[:, i, j] = g.freqresp(f)
        return out

    def dc_gain(self):
        """G(0) as a p x p numpy array (inf where an entry has a pole at 0)."""
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        return np.array([[g.dc_gain() for g in row] for row in self.entries])

    def describe(self) -> str:
        """One line per entry: ``G11(s) = ...``."""
        lines = [f"{self.name}: {self.size} x {self.size} plant ({self.source})"]
        for i, row in enumerate(self.entries):
            for j, g in enumerate(row):
                text = "0" if self.is_zero(i, j) else g.to_string()
                lines.append(f"  G{i + 1}{j + 1}(s) = {text}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-ready description: each entry's exact and float coefficients."""
        return {
            "name": self.name,
            "source": self.source,
            "size": self.size,
            "entries": [[g.to_dict() for g in row] for row in self.entries],
        }

    def with_name(self, name: str) -> MimoPlant:
        """The same plant under another name.

        Parameters
        ----------
        name : str
            The new name.
        """
        return MimoPlant(self.entries, name, self.source)


def as_mimo_plant(obj, name: str | None = None) -> MimoPlant:
    """Coerce a :class:`MimoPlant`, a built-in name, a matrix of model strings or of
    ``(num, den)`` pairs, a python-control ``TransferFunction``/``StateSpace`` or a scipy.signal
    ``StateSpace`` into a :class:`MimoPlant`.

    Parameters
    ----------
    obj : object
        The model. python-control is recognised by duck typing (never imported here).
    name : str, optional
        Plant name (default: the object's own, or ``"mimo"``).
    """
    if isinstance(obj, MimoPlant):
        return obj if name is None else obj.with_name(name)
    if isinstance(obj, str):
        plant = MimoPlant.builtin(obj)
        return plant if name is None else plant.with_name(name)
    module = type(obj).__module__ or ""
    if module.startswith(("control", "scipy.signal")):
        if getattr(obj, "dt", None) not in (0, None):
            raise ModelError("the system is discrete; a continuous model is needed")
        source = "python-control" if module.startswith("control") else "scipy.signal"
        if all(hasattr(obj, m) for m in ("A", "B", "C", "D")):
            return MimoPlant.from_state_space(obj.A, obj.B, obj.C, obj.D, name or "mimo", source)
        num, den = getattr(obj, "num", None), getattr(obj, "den", None)
        if module.startswith("control") and num is not None and den is not None:
            try:
                pairs = [[(n, d) for n, d in zip(nr, dr)] for nr, dr in zip(num, den)]
            except TypeError:
                raise ModelError("python-control object is not a transfer function") from None
            plant = MimoPlant.from_coeffs(pairs, name or "mimo")
            return MimoPlant(plant.entries, plant.name, source)
        raise ModelError(f"cannot make a MIMO plant from {type(obj).__name__}")
    if isinstance(obj, (list, tuple)) and obj and isinstance(obj[0], (list, tuple)):
        first = obj[0][0] if obj[0] else None
        if isinstance(first, str):
            return MimoPlant.from_strings(obj, name or "mimo")
        return MimoPlant.from_coeffs(obj, name or "mimo")
    raise ModelError(f"cannot make a MIMO plant from {type(obj).__name__}")
