"""The argument parsers of the commands, one module per command, built from light modules.

Each ``ffgen.cli.parsers.<command>`` has ``register(subparsers)``, which declares the command's
options and sets ``run`` to :func:`run_in` of its implementation ``ffgen.cli.<command>``.
Parsing (and ``--help``) therefore imports neither that implementation nor the libraries it
needs (SymPy, SciPy, CasADi, Jinja2, Matplotlib); they load when the command runs.
"""

from __future__ import annotations

import importlib

__all__ = ["run_in"]


def run_in(command: str):
    """The ``run`` of a parser: calls ``ffgen.cli.<command>.run(args)``, imported at the call.

    Parameters
    ----------
    command : str
        The command's module under :mod:`ffgen.cli` (``"design"`` for ``ffgen.cli.design``).

    Returns
    -------
    callable
        ``run(args) -> int``, the exit status of the command's own ``run``.
    """

    def run(args) -> int:
        return importlib.import_module(f"ffgen.cli.{command}").run(args)

    run.__qualname__ = f"run_in({command!r})"
    return run
