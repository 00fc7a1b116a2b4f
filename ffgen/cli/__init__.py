"""Command-line interface: ``ffgen <command> ...``.

Each command has two modules: its parser, ``ffgen/cli/parsers/<command>.py`` with
``register(subparsers)``, built from light modules only (:mod:`ffgen.cli.arguments`, the
choices of :mod:`ffgen.derive.choices` and :mod:`ffgen.analysis.choices`); and its
implementation, ``ffgen/cli/<command>.py`` with ``run(args)``, imported only when the command
runs. So ``ffgen --help``, ``ffgen --version`` and the parsing of any command load no SymPy,
SciPy, CasADi, Jinja2 or Matplotlib (``tests/cli/test_startup.py`` checks it); ``--help`` and
``--version`` import no parser at all (the command list is :data:`~ffgen.cli.parsers.SUMMARIES`).
Exit status: 0 on success, 2 on bad input (one line on stderr, never a traceback).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings

from ffgen.cli.parsers import SUMMARIES
from ffgen.errors import FFGenError, FFGenWarning
from ffgen.version import __version__

COMMANDS = tuple(SUMMARIES)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, like every other bad input
        self.exit(2, f"ffgen: error: {message}\n")


def build_parser(argv=None) -> argparse.ArgumentParser:
    """The parser of ``ffgen``; with ``argv`` naming a command, only that command's."""
    parser = _Parser(prog="ffgen", description="Feedforward actuator controllers for RTHS.")
    parser.add_argument("--version", action="version", version=f"ffgen {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    first = next((a for a in argv or () if not a.startswith("-")), None)
    if first in COMMANDS:  # only the parser of the command named
        importlib.import_module(f"ffgen.cli.parsers.{first}").register(sub)
        return parser
    for name in COMMANDS:  # --help, --version or a bad command: the list is all it needs
        sub.add_parser(name, help=SUMMARIES[name])
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, FFGenWarning):
        print(f"ffgen: warning: {message}", file=sys.stderr)
    else:
        _default_showwarning(message, category, filename, lineno, file, line)


_default_showwarning = warnings.showwarning


def main(argv=None) -> int:
    warnings.showwarning = _show_warning
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.run(args) or 0)
    except FFGenError as exc:
        print(f"ffgen: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `ffgen ... | head`: the reader has what it wanted
        _silence_stdout()
        return 0
    except OSError as exc:  # the user's environment: a full disk, a read-only folder, ...
        where = f" {exc.filename!r}" if exc.filename else " (standard output)"
        print(f"ffgen: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        _silence_stdout()
        return 2
    except KeyboardInterrupt:
        print("ffgen: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug of ours: one line unless FFGEN_DEBUG asks for more
        if os.environ.get("FFGEN_DEBUG"):
            raise
        print(
            f"ffgen: internal error: {type(exc).__name__}: {exc} "
            "(set FFGEN_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return 1


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    raise SystemExit(main())
