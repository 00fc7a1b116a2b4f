"""The argument parsers of the commands, one module per command, built from light modules.

Each ``ffgen.cli.parsers.<command>`` has ``register(subparsers)``, which declares the command's
options and sets ``run`` to :func:`run_in` of its implementation ``ffgen.cli.<command>``.
Parsing (and ``ffgen COMMAND --help``) therefore imports neither that implementation nor the
libraries it needs (SymPy, SciPy, CasADi, Jinja2, Matplotlib); they load when the command
runs. ``ffgen --help`` and ``--version`` need only :data:`SUMMARIES`: they import no parser.
"""

from __future__ import annotations

import importlib

__all__ = ["SUMMARIES", "add_command", "run_in"]

SUMMARIES = {
    "stencil": "weights of a BDM (or CDM) derivative stencil",
    "table": "BDM derivation table (Table 1), its errata, or a design's coefficients",
    "design": "design the discrete feedforward controller of a model",
    "generate": "generate C, S-function, Python and MEX code of a design",
    "fit": "fit an FIR or IIR controller to the inverse in the frequency domain",
    "track": "virtual tracking test of a design against a plant model",
    "report": (
        "evaluation report: design, frequency plots, virtual Table 3 (none/CDM/BDM/fitted/LQG)"
    ),
    "identify": "identify a plant model from BLWN test records",
    "rths": "virtual RTHS benchmark (Silva et al. 2020): J1-J9 of a controller",
    "command": "feedforward command for a known trajectory (non-causal derivatives)",
}
"""Command -> its one-line summary in ``ffgen --help``, in the order listed there."""


def add_command(subparsers, command: str, **kwargs):
    """The parser of ``command``, with its summary from :data:`SUMMARIES`.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``add_subparsers`` returned for ``ffgen``.
    command : str
        The command's name, a key of :data:`SUMMARIES`.
    **kwargs
        Further keywords of ``add_parser`` (description, epilog).

    Returns
    -------
    argparse.ArgumentParser
        The command's parser, for its options.
    """
    return subparsers.add_parser(command, help=SUMMARIES[command], **kwargs)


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
