"""The printer protocol: how one language prints what a controller's code is made of.

As SymForce's ``codegen_config.py`` gives each backend a config with its printer, each
language here has one :class:`Printer` subclass in its package (C: ``ffgen.backends.c.printer``,
Python: ``ffgen.backends.python.printer``, MATLAB C: ``ffgen.backends.matlab``, FMU XML:
``ffgen.backends.fmu.printer``), and every target names its language's printer in the
registry (:mod:`ffgen.backends.registry`). A printer prints

* **literals** (:meth:`Printer.literal`): numbers that round-trip (double) or are rounded once
  (float), in the language's syntax;
* **comments** (:meth:`Printer.comment_safe`, :meth:`Printer.comment`): text that cannot end
  the language's comment;
* **closed forms as mathematics** (:meth:`Printer.math`, :meth:`Printer.exact`), from the
  one expression printer :func:`ffgen.backends.mathtext.math_text`;
* the **banner** (:meth:`Printer.banner`), and for the C family **Doxygen** blocks.
"""

from __future__ import annotations

from ffgen.backends.mathtext import exact_text, math_text

__all__ = ["Printer"]


class Printer:
    """Base of the language printers.

    Attributes
    ----------
    language : str
        The language's name (``"c"``, ``"python"``, ``"matlab"``, ``"fmu"``).
    precision : str
        Arithmetic of the emitted numbers, ``"double"`` or ``"float"``.
    """

    language = ""

    def __init__(self, precision: str = "double"):
        self.precision = precision

    def literal(self, value) -> str:
        """A number in the emitted arithmetic.

        Parameters
        ----------
        value : float-like
        """
        raise NotImplementedError

    def comment_safe(self, text) -> str:
        """Text that cannot end or nest a comment of the language.

        Parameters
        ----------
        text : str
        """
        return str(text)

    def comment(self, lines) -> list[str]:
        """Lines made comment-safe.

        Parameters
        ----------
        lines : iterable of str
        """
        return [self.comment_safe(line) for line in lines]

    def math(self, expr) -> str:
        """A closed form as mathematics, comment-safe.

        Parameters
        ----------
        expr : sympy.Expr
        """
        return self.comment_safe(math_text(expr))

    def exact(self, value) -> str:
        """An exact value (``p/q = digits``), comment-safe.

        Parameters
        ----------
        value : sympy number or expression
        """
        return self.comment_safe(exact_text(value))

    def banner(self, lines) -> list[str]:
        """The 'generated, do not edit' banner lines as the language's comment holds them.

        Parameters
        ----------
        lines : iterable of str
            From :func:`ffgen.backends.banner.banner_lines` or a kind's own banner.
        """
        return self.comment(lines)
