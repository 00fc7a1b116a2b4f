"""The Python printer: float literals that round-trip, tuples within 100 columns."""

from __future__ import annotations

from ffgen.backends.layout import wrap
from ffgen.backends.printer import Printer

__all__ = ["PythonPrinter", "py_float"]


def py_float(value) -> str:
    """A Python float literal that round-trips exactly.

    Parameters
    ----------
    value : float-like
    """
    text = repr(float(value))
    return text if ("." in text or "e" in text or "n" in text) else text + ".0"


class PythonPrinter(Printer):
    """Python floats are IEEE double whatever the precision asked for the C."""

    language = "python"

    def literal(self, value) -> str:
        return py_float(value)

    def tuple(self, name: str, values) -> list[str]:
        """``NAME = (v0, v1, ...,)`` within 100 columns.

        Parameters
        ----------
        name : str
        values : iterable of float
        """
        text = ", ".join(py_float(v) for v in values) + ",)"
        return wrap(text, f"{name} = (", " " * (len(name) + 4))

    def nested(self, name: str, rows) -> list[str]:
        """``NAME = (`` one ``(v0, v1, ...,),`` per row ``)``, within 100 columns.

        Parameters
        ----------
        name : str
        rows : iterable of iterable of float
        """
        lines = [f"{name} = ("]
        for values in rows:
            lines += wrap(", ".join(py_float(v) for v in values) + ",),", "    (", "     ")
        return lines + [")"]
