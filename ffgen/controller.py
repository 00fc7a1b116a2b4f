"""The Controller protocol: what every controller kind says about itself.

Every controller ffgen makes (the SISO feedforward, the derivative-sourced multi-input form,
fits, banks, adaptive, LQG, FF+LQG and the MIMO matrix) is one immutable object that
implements :class:`Controller`. Downstream code (code generation, analysis, the RTHS loop,
reports, the CLI) asks the object, never ``isinstance`` on a concrete class outside that
class's own module: a new kind is one new class plus its registry entries.

Conventions
-----------
* ``kind`` is the registry key of the controller's class (``"feedforward"``, ``"sourced"``,
  ...): code generators are looked up by ``(kind, language)``.
* ``input_ports`` / ``output_ports`` name every signal in the order the emitted ``step``
  function takes or returns them, with SI units (``"m"``, ``"m/s"``, ...; ``"command"`` for the
  actuator command, whose unit the lab's D/A decides).
* ``derivatives`` and ``parts`` give the uniform linear view of a feedforward: the controller
  is ``u = sum_i parts[i](z) x^(derivatives[i])``; a single-input design is ``derivatives ==
  (0,)`` and ``parts == (self,)``.

This module imports nothing heavy: ``import ffgen`` stays cheap.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

__all__ = ["Port", "Controller", "LinearController", "COMMAND_PORT", "derivative_port"]


@dataclass(frozen=True)
class Port:
    """One input or output signal of a controller.

    Attributes
    ----------
    name : str
        The signal's name as printed (``x``, ``x'``, ``x_m``, ``u``).
    unit : str
        SI unit (``m``, ``m/s``, ``m/s^2``) or ``command``.
    description : str
        One line for documentation and generated comments.
    """

    name: str
    unit: str
    description: str = ""


_DERIVATIVE_UNITS = ("m", "m/s", "m/s^2", "m/s^3", "m/s^4")
_DERIVATIVE_WORDS = ("desired displacement", "its velocity", "its acceleration", "its jerk")


def derivative_port(k: int) -> Port:
    """The port of derivative ``k`` of the desired displacement: x, x', x'', ...

    Parameters
    ----------
    k : int
        The derivative (0 for x itself).
    """
    unit = _DERIVATIVE_UNITS[k] if k < len(_DERIVATIVE_UNITS) else f"m/s^{k}"
    word = _DERIVATIVE_WORDS[k] if k < len(_DERIVATIVE_WORDS) else f"its derivative {k}"
    return Port("x" + "'" * k, unit, word)


COMMAND_PORT = Port("u", "command", "actuator command")


@runtime_checkable
class Controller(Protocol):
    """What every controller kind provides.

    Attributes
    ----------
    kind : str
        Registry key of the kind (code generators are registered per kind and language).
    name : str
        Design name, a C identifier (generated symbols and files).
    fs : float
        Sampling rate in Hz.
    """

    kind: str
    name: str
    fs: float

    @property
    def dt(self) -> float:
        """Sampling period 1/fs in seconds."""

    @property
    def input_ports(self) -> tuple:
        """The inputs, as :class:`Port`, in the order ``step`` takes them."""

    @property
    def output_ports(self) -> tuple:
        """The outputs, as :class:`Port`."""

    def with_name(self, name: str):
        """The same controller under another name."""

    def to_dict(self) -> dict:
        """JSON-ready description (floats at full double precision)."""


@runtime_checkable
class LinearController(Controller, Protocol):
    """A linear time-invariant controller kind (the feedforward, the derivative-sourced form,
    fits, the MIMO matrix): it also has a frequency response and noise gains, and
    :func:`ffgen.analysis.precision.precision_report` judges its arithmetic and chooses its
    realization (direct or difference form) for the code generators. The adaptive and LQG
    kinds are not of this sort: their code carries its own checks.
    """

    def freqresp(self, f_hz):
        """The response at frequencies in Hz (a numpy array; a matrix per frequency for MIMO).

        Parameters
        ----------
        f_hz : array_like
            Frequencies in Hz.
        """

    def noise_gains(self) -> tuple:
        """sqrt(sum h^2) of each part (input to output noise RMS), in the order of the parts."""
