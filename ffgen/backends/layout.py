"""Layout of generated text: lines within 100 columns, wrapped at spaces."""

from __future__ import annotations

import re

__all__ = ["COMMENT_WIDTH", "wrap", "rewrap_comments", "wrap_indented"]

COMMENT_WIDTH = 100
"""Generated lines stay within 100 columns (comments are wrapped)."""


def wrap(text: str, first: str, rest: str, width: int = COMMENT_WIDTH) -> list[str]:
    """``text`` wrapped at spaces into lines of at most ``width`` columns (when its words
    allow).

    Parameters
    ----------
    text : str
        The words.
    first, rest : str
        Prefix of the first line and of the continuation lines.
    width : int
        Column limit.

    Returns
    -------
    list of str
    """
    words, lines, line = str(text).split(), [], first
    for word in words:
        if line not in (first, rest) and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = rest
        line += ("" if line in (first, rest) else " ") + word
    lines.append(line)
    return lines


_COMMENT_LINE = re.compile(r"(\s*(?:\*|%|#)\s+)(.*)")


def rewrap_comments(text: str, width: int = COMMENT_WIDTH) -> str:
    """Comment lines (`` * ...``, ``% ...``, ``# ...``) longer than ``width`` broken at spaces,
    the continuation aligned with the text (long design names lengthen template lines).

    Parameters
    ----------
    text : str
        A rendered file.
    width : int
        Column limit.

    Returns
    -------
    str
    """
    out = []
    for line in text.split("\n"):
        m = _COMMENT_LINE.match(line)
        if len(line) <= width or not m or " " not in m.group(2):
            out.append(line)
            continue
        out += wrap(m.group(2), m.group(1), m.group(1), width)
    return "\n".join(out)


def wrap_indented(line: str, width: int) -> list[str]:
    """A line wrapped within ``width``, continuation lines indented two more spaces.

    Parameters
    ----------
    line : str
        One line; one that fits is kept as it is (a report aligns its columns).
    width : int
        Column limit.

    Returns
    -------
    list of str
    """
    if not line.strip():
        return [""]
    if len(line) <= width:
        return [line]
    indent = line[: len(line) - len(line.lstrip())]
    return wrap(line.strip(), indent, indent + "  ", width)
