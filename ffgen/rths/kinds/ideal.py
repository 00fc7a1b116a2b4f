"""The ideal transfer system: no controller, x_e = y at every instant (the loop's floor of J2
and J4; see :mod:`ffgen.rths.loop`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ffgen.errors import RTHSError
from ffgen.rths.kinds.base import LoopController

__all__ = ["Ideal"]


@dataclass(frozen=True)
class Ideal(LoopController):
    """A perfect transfer system (x_e = y at every instant): the floor of J2 and J4.

    Attributes
    ----------
    label : str
        Default ``ideal``.
    """

    label: str = "ideal"

    kind: ClassVar[str] = "ideal"
    glue: ClassVar[str] = "ideal"
    perfect: ClassVar[bool] = True

    @classmethod
    def from_name(cls, name, options):
        """``ideal`` (no argument).

        Parameters
        ----------
        name : ffgen.rths.names.ControllerName
            The parsed name.
        options : ffgen.rths.names.NameOptions
            Unused.
        """
        if name.argument is not None:
            raise RTHSError(f"controller {name.text!r}: ideal takes no argument")
        return cls()

    @classmethod
    def python_step(cls, code, conv):
        """A step that commands nothing (the loop does not call it).

        Parameters
        ----------
        code : ControllerCode
            The controller's code.
        conv : ffgen.rths.loop.Converters
            The converters.
        """
        return lambda y, v, a, xm: 0.0

    def linear_parts(self) -> list:
        """None: no controller (the loop is x_e = y)."""
        return []
