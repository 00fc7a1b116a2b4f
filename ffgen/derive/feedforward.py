"""DiscreteFeedforward: the one hand-off type between design and everything downstream.

A design (``ffgen.design``) or a fit (``ffgen.fit``) produces it; code generators, tables,
evaluation and the CLI consume it and never re-derive the mathematics.

Conventions
-----------
* ``b`` and ``a`` are in **ascending powers of z^-1**, as ``scipy.signal.lfilter(b, a, x)``
  takes them, with ``a[0] == 1``. The controller is ``u_i = sum_k b_k x_{i-k} - sum_{k>=1}
  a_k u_{i-k}``.
* ``b_exact``/``a_exact`` are the exact values (SymPy numbers) the floats were rounded from
  once; ``b_closed``/``a_closed`` are the closed forms (SymPy expressions in the model
  coefficients and ``dt``); ``symbols`` maps each symbol name to its exact value. Fitted designs
  have no exact or closed forms (``None``).
* ``target_num``/``target_den`` (descending powers of s, exact) is the continuous controller
  the design approximates: D/N, or its ZPETC or low-pass variant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from ffgen.controller import COMMAND_PORT, derivative_port
from ffgen.defaults import defaults
from ffgen.derive.plant import Plant
from ffgen.errors import DesignError
from ffgen.lti import continuous_response, discrete_response, lfilter

__all__ = ["DiscreteFeedforward"]


@dataclass(frozen=True)
class DiscreteFeedforward:
    """A causal discrete feedforward controller G_FF(z) = B(z^-1)/A(z^-1).

    Attributes
    ----------
    b, a : tuple of float
        Numerator and denominator, ascending powers of z^-1, ``a[0] == 1``.
    fs : float
        Sampling rate in Hz (``dt = 1/fs``).
    method : str
        "bdm", "cdm", "lowpass", "proper" (proper inverse), "fit-fir" or "fit-iir".
    plant : Plant or None
        The plant model the controller inverts (the first plant for a robust fit).
    name : str
        Design name (a C identifier; used for generated symbols and files).
    accuracy : int or None
        BDM accuracy order (None for the other methods).
    discretization : str or None
        "tustin" or "matched" for the proper parts, None when there are none.
    target_num, target_den : tuple of Fraction
        The continuous controller approximated, descending powers of s.
    b_exact, a_exact : tuple of sympy.Expr or None
        Exact values of b and a.
    b_closed, a_closed : tuple of sympy.Expr or None
        Closed forms in the model coefficients and dt.
    symbols : tuple of (str, sympy.Expr)
        Exact value of every symbol the closed forms use.
    info : tuple of (str, object)
        Provenance: ZPETC factors, low-pass filter, fit record (objective, band, error,
        solver status), ... Read it with :meth:`info_dict`.
    """

    b: tuple
    a: tuple
    fs: float
    method: str
    plant: Plant | None = None
    name: str = "ffgen_controller"
    accuracy: int | None = None
    discretization: str | None = None
    target_num: tuple | None = None
    target_den: tuple | None = None
    b_exact: tuple | None = field(default=None, compare=False)
    a_exact: tuple | None = field(default=None, compare=False)
    b_closed: tuple | None = field(default=None, compare=False)
    a_closed: tuple | None = field(default=None, compare=False)
    symbols: tuple = field(default=(), compare=False)
    info: tuple = field(default=(), compare=False)

    def __post_init__(self):
        if not self.b or not self.a or self.a[0] != 1.0:
            raise ValueError("DiscreteFeedforward needs nonempty b and a with a[0] == 1")
        if not (self.fs > 0 and math.isfinite(self.fs)):
            raise ValueError("fs must be positive and finite")

    kind = "feedforward"
    """Registry key of this controller kind (:class:`ffgen.controller.Controller`)."""

    # -- basic facts -----------------------------------------------------------------------
    @property
    def derivatives(self) -> tuple:
        """The uniform view of a feedforward: one part, on x."""
        return (0,)

    @property
    def parts(self) -> tuple:
        """The uniform view of a feedforward: the design itself is its one part."""
        return (self,)

    @property
    def input_ports(self) -> tuple:
        return (derivative_port(0),)

    @property
    def output_ports(self) -> tuple:
        return (COMMAND_PORT,)

    @property
    def dt(self) -> float:
        return 1.0 / self.fs

    @property
    def is_fir(self) -> bool:
        return len(self.a) == 1

    @property
    def n_taps(self) -> int:
        return len(self.b)

    def info_dict(self) -> dict:
        return dict(self.info)

    def noise_gains(self) -> tuple:
        """``(sqrt(sum h^2),)``: white input noise RMS to command noise RMS
        (:func:`ffgen.lti.noise_gain`; inf for an unstable controller)."""
        from ffgen.lti import noise_gain

        return (noise_gain(self.b, self.a),)

    def with_name(self, name: str) -> DiscreteFeedforward:
        return replace(self, name=name)

    # -- responses ---------------------------------------------------------------------------
    def freqresp(self, f_hz):
        """G_FF(e^{j w dt}) at frequencies in Hz (numpy array)."""
        return discrete_response(self.b, self.a, f_hz, self.fs)

    def target_freqresp(self, f_hz):
        """The continuous controller this design approximates, at frequencies in Hz."""
        if self.target_num is None:
            raise ValueError("this design has no continuous target")
        return continuous_response(
            [float(c) for c in self.target_num], [float(c) for c in self.target_den], f_hz
        )

    def max_errors(self, band_hz: float | None = None, points: int = 501) -> dict:
        """Largest errors against the target over 0..``band_hz`` Hz (``points`` frequencies;
        None: ``defaults["evaluation.band_hz"]``, 50 Hz).

        Keys: ``max_rel_error``, the complex relative error max |H/H_t - 1| (magnitude and
        phase together); ``max_mag_error``, the magnitude error max ||H/H_t| - 1|, and the
        same in dB, ``max_mag_error_db``; ``max_phase_error_deg``. Frequencies where the
        target is zero (the inverse of a plant pole on the imaginary axis, e.g. an integrator
        at 0 Hz) have no relative error and are left out. A band beyond the Nyquist frequency
        is a :class:`~ffgen.errors.DesignError`.
        """
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        band_hz = defaults["evaluation.band_hz"] if band_hz is None else band_hz
        nyquist = self.fs / 2
        if not (isinstance(band_hz, (int, float)) and 0 < band_hz <= nyquist):
            raise DesignError(
                f"the error band 0..{band_hz} Hz must end above 0 and at most at "
                f"the Nyquist frequency {nyquist:g} Hz (fs = {self.fs:g} Hz)"
            )
        f = np.linspace(0.0, band_hz, points)
        target = self.target_freqresp(f)
        defined = target != 0
        ratio = self.freqresp(f[defined]) / target[defined]
        with np.errstate(divide="ignore"):  # a zero of the controller: an infinite dB error
            mag_db = np.abs(20 * np.log10(np.abs(ratio)))
        return {
            "band_hz": band_hz,
            "max_rel_error": float(np.max(np.abs(ratio - 1))),
            "max_mag_error": float(np.max(np.abs(np.abs(ratio) - 1))),
            "max_mag_error_db": float(np.max(mag_db)),
            "max_phase_error_deg": float(np.max(np.abs(np.degrees(np.angle(ratio))))),
        }

    def to_scipy(self):
        """scipy.signal.TransferFunction in z (b, a padded to one length), dt = 1/fs."""
        from scipy import signal  # lazy: scipy.signal costs about 1 s to import

        n = max(len(self.b), len(self.a))
        pad = lambda c: list(c) + [0.0] * (n - len(c))  # noqa: E731 - z^-1 -> z powers
        return signal.TransferFunction(pad(self.b), pad(self.a), dt=self.dt)

    def filter(self, x):
        """Run the controller over a sequence from rest (as scipy.signal.lfilter)."""
        return lfilter(self.b, self.a, x)

    # -- serialization -------------------------------------------------------------------------
    def to_dict(self, closed_forms: bool = True) -> dict:
        """JSON-ready summary: floats at full double precision (repr round-trips)."""
        out = {
            "name": self.name,
            "fs": self.fs,
            "dt": self.dt,
            "method": self.method,
            "accuracy": self.accuracy,
            "discretization": self.discretization,
            "b": [float(v) for v in self.b],
            "a": [float(v) for v in self.a],
            "plant": self.plant.to_dict() if self.plant is not None else None,
        }
        if self.target_num is not None:
            out["target"] = {
                "num": [str(c) for c in self.target_num],
                "den": [str(c) for c in self.target_den],
            }
        if closed_forms and self.b_closed is not None:
            # lazy: printing needs SymPy, and import ffgen stays free of it (0.35 s)
            from ffgen.derive.printing import expr_str

            out["closed_forms"] = {
                "b": [expr_str(e) for e in self.b_closed],
                "a": [expr_str(e) for e in self.a_closed],
                "symbols": {k: expr_str(v) for k, v in self.symbols},
            }
            out["exact"] = {
                "b": [expr_str(e) for e in self.b_exact],
                "a": [expr_str(e) for e in self.a_exact],
            }
        info = self.info_dict()
        if info:
            out["info"] = {k: _jsonable(v) for k, v in info.items()}
        return out


def _jsonable(v):
    if isinstance(v, (str, int, float, bool)) or v is None:
        return v
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    try:
        return float(v)
    except (TypeError, ValueError):
        return str(v)
