"""The C printer: literals, block comments, Doxygen, the files' head comment.

Every C the targets emit (the core, the S-function and MEX gateways, the FMI wrapper, the
adaptive and LQG units) prints its numbers and comments here: :class:`CPrinter`.
"""

from __future__ import annotations

from ffgen.backends.layout import COMMENT_WIDTH, wrap, wrap_indented
from ffgen.backends.printer import Printer

__all__ = ["CPrinter", "c_double", "c_float", "comment_safe"]


def c_double(value) -> str:
    """A double literal that round-trips exactly (17 significant digits).

    Parameters
    ----------
    value : float-like
    """
    text = repr(float(value))
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text


def c_float(value) -> str:
    """A float literal (9 significant digits, 'f' suffix).

    Parameters
    ----------
    value : float-like
    """
    text = f"{float(value):.9g}"
    if "e" not in text and "." not in text:
        text += ".0"
    return text + "f"


def comment_safe(text) -> str:
    """Text that cannot end or nest a C comment.

    Parameters
    ----------
    text : str
    """
    return str(text).replace("*/", "* /").replace("/*", "/ *")


class CPrinter(Printer):
    """C89/C99: ``double`` literals that round-trip, ``float`` ones with an ``f``."""

    language = "c"

    def literal(self, value) -> str:
        return c_double(value) if self.precision == "double" else c_float(value)

    def double(self, value) -> str:
        """A double literal whatever the precision (rates, sample times, bounds).

        Parameters
        ----------
        value : float-like
        """
        return c_double(value)

    def comment_safe(self, text) -> str:
        return comment_safe(text)

    def header(self, lines) -> list[str]:
        """Lines of a file's head comment: comment-safe, wrapped within 97 columns.

        Parameters
        ----------
        lines : iterable of str
        """
        return [w for line in lines for w in wrap_indented(comment_safe(line), 97)]

    def block(self, text: str) -> list[str]:
        """``/* text */`` on one line when it fits, else wrapped with `` */`` on its own line.

        Parameters
        ----------
        text : str
        """
        if len(text) + 6 <= COMMENT_WIDTH:
            return [f"/* {text} */"]
        return wrap(text, "/* ", " * ") + [" */"]

    def member(self, decl: str, doc: str, indent: str = "    ") -> list[str]:
        """A struct member with its Doxygen ``/**< doc */``, wrapped within 100 columns.

        Parameters
        ----------
        decl : str
            The declaration without ``;`` (``double x[2]``).
        doc : str
            What the member holds.
        indent : str
            Prefix of the member's line.
        """
        head = f"{indent}{decl}; /**< "
        return wrap(f"{comment_safe(doc)} */", head, " " * (len(head) - 4) + "    ")

    def doxygen(self, brief: str, params=(), returns: str | None = None, indent: str = "") -> str:
        """A Doxygen block ``/** @brief ... @param[dir] ... @return ... */`` within 100 columns.

        Parameters
        ----------
        brief : str
            One sentence (wrapped).
        params : iterable of tuple
            ``(name, text)`` or ``(name, text, direction)`` with direction ``"in"``,
            ``"out"`` or ``"in,out"`` (default ``"in"``).
        returns : str, optional
            What the function returns.
        indent : str
            Prefix of every line.
        """
        lines = [indent + "/**"]
        lines += wrap(brief, indent + " * @brief ", indent + " *        ")
        for param in params:
            pname, text = param[0], param[1]
            direction = param[2] if len(param) > 2 else "in"
            lines += wrap(text, f"{indent} * @param[{direction}] {pname} ", indent + " *        ")
        if returns:
            lines += wrap(returns, indent + " * @return ", indent + " *        ")
        return "\n".join(lines + [indent + " */"])
