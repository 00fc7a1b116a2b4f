"""Progress bars for long commands: tqdm on standard error, only where someone watches.

:func:`show_progress` decides whether a command draws bars: only when standard error is a
terminal and the output is not JSON (a script reading ``--format json`` gets nothing extra on
stderr). :func:`progress` wraps an iterable in a bar when asked to; the bar appears only once
the work has lasted :data:`DELAY_S` seconds, so quick runs stay silent even on a terminal, and
it is erased when the work ends.

Library functions that can run long take ``progress: bool = False`` and pass it here; the
commands pass ``show_progress(args.format)``.

Examples
--------
>>> sum(progress(range(4), total=4, desc="adding", enabled=False))
6
"""

from __future__ import annotations

import sys

__all__ = ["progress", "show_progress", "DELAY_S"]

#: Seconds of work before a bar is drawn.
DELAY_S = 2.0


def show_progress(fmt: str = "text", stream=None) -> bool:
    """True when progress bars should be drawn: ``stream`` (default ``sys.stderr``) is a
    terminal and the output format ``fmt`` is not "json".

    Parameters
    ----------
    fmt : str
        The command's output format; "json" never draws bars.
    stream : file-like, optional
        The stream the bars would go to (default ``sys.stderr``).
    """
    if fmt == "json":
        return False
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


def progress(
    iterable, total: int | None = None, desc: str = "", enabled: bool = False, unit: str = "it"
):
    """``iterable`` itself, or wrapped in a tqdm bar on ``sys.stderr`` when ``enabled``.

    Parameters
    ----------
    iterable : iterable
    total : int, optional
        Number of items (default ``len(iterable)`` when it has one).
    desc : str
        What the bar counts, e.g. "tracking" or "report".
    enabled : bool
        Draw the bar (see :func:`show_progress`); False returns ``iterable`` unchanged.
    unit : str
        Name of one item.
    """
    if not enabled:
        return iterable
    # tqdm costs about 0.1 s to import: only a bar on a terminal needs it
    from tqdm import tqdm

    return tqdm(
        iterable,
        total=total,
        desc=desc,
        unit=unit,
        file=sys.stderr,
        delay=DELAY_S,
        leave=False,
        dynamic_ncols=True,
    )
