"""The inputs of a controller on x and its derivatives (a SourcedFeedforward), for every
backend: their argument names in the generated code (``x``, ``x_d1``, ``x_d2``), the prefix of
each input's filter, the precision report of each part and the design's provenance lines."""

from __future__ import annotations

from dataclasses import dataclass

from ffgen.analysis.precision import precision_report
from ffgen.derive.feedforward import _jsonable

__all__ = ["SourceInput", "source_inputs", "part_reports", "provenance_lines"]


@dataclass(frozen=True)
class SourceInput:
    """One input of a controller on x and its derivatives (a SourcedFeedforward).

    Attributes
    ----------
    derivative : int
        0 for x, 1 for x', 2 for x''.
    arg : str
        The argument's name in the generated code: ``x``, ``x_d1``, ``x_d2``.
    label : str
        The input as mathematics: ``x``, ``x'``, ``x''``.
    tag : str
        Prefix of its filter's state and coefficient names: ``d0_``, ``d1_``.
    part : DiscreteFeedforward
        The filter G_k on this input.
    """

    derivative: int
    arg: str
    label: str
    tag: str
    part: object

    @property
    def text(self) -> str:
        """``x`` or ``x_d1 = x'``: the argument and what it carries."""
        return self.arg if self.arg == self.label else f"{self.arg} = {self.label}"

    @property
    def what(self) -> str:
        """Its samples in words."""
        words = {0: "desired displacements", 1: "velocities", 2: "accelerations", 3: "jerks"}
        return words.get(self.derivative, f"samples of {self.label}")


def source_inputs(ff) -> list[SourceInput]:
    """The inputs of a feedforward in its order (increasing derivative), from the uniform
    view ``derivatives`` / ``parts`` / ``input_ports``: a single design has the one input x.

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
    """
    return [
        SourceInput(k, "x" if k == 0 else f"x_d{k}", port.name, f"d{k}_", part)
        for k, port, part in zip(ff.derivatives, ff.input_ports, ff.parts)
    ]


def part_reports(ff, options=None) -> list:
    """The precision report of each input's part of a feedforward.

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
    options : PrecisionOptions, optional
    """
    return [precision_report(p, options) for p in ff.parts]


def provenance_lines(ff) -> list[str]:
    """``key: value`` lines of a design's ``info`` (its provenance), values as JSON text.

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
    """
    out = []
    for key, value in ff.info:
        value = _jsonable(value)
        if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            out.append(f"{key}:")
            out += ["  " + ", ".join(f"{k} {_text(v)}" for k, v in item.items()) for item in value]
        else:
            out.append(f"{key}: {_text(value)}")
    return out


def _text(value) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
