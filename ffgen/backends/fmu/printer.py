"""The FMU XML printer (``modelDescription.xml``): attributes, comments, real literals."""

from __future__ import annotations

from xml.sax.saxutils import escape, quoteattr

from ffgen.backends.c.printer import c_double
from ffgen.backends.printer import Printer

__all__ = ["XmlPrinter"]


class XmlPrinter(Printer):
    """XML 1.0: xs:double literals that round-trip, comments without ``--``."""

    language = "fmu"

    def literal(self, value) -> str:
        return c_double(value)

    def comment_safe(self, text) -> str:
        text = escape(str(text))
        while "--" in text:
            text = text.replace("--", "- -")
        return text

    def attribute(self, text: str) -> str:
        """A quoted, escaped attribute value.

        Parameters
        ----------
        text : str
        """
        return quoteattr(text)
