"""Command-line interface: ``ffgen <command> ...``.

Each command lives in ``ffgen/commands/<command>.py`` and exposes ``register(subparsers)``.
Command modules import heavy libraries only inside their ``run`` functions, so start-up stays
fast. Exit status: 0 on success, 2 on bad input (one line on stderr, never a traceback).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings

from ffgen.version import __version__
from ffgen.errors import FFGenError, FFGenWarning

COMMANDS = ("stencil", "table", "design", "generate", "fit", "track", "report", "identify")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, like every other bad input
        self.exit(2, f"ffgen: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ffgen", description="Feedforward actuator controllers for RTHS.")
    parser.add_argument("--version", action="version", version=f"ffgen {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"ffgen.cli.{name}").register(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, FFGenWarning):
        print(f"ffgen: warning: {message}", file=sys.stderr)
    else:
        _default_showwarning(message, category, filename, lineno, file, line)


_default_showwarning = warnings.showwarning


def main(argv=None) -> int:
    warnings.showwarning = _show_warning
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.run(args) or 0)
    except FFGenError as exc:
        print(f"ffgen: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ffgen: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug of ours: one line unless FFGEN_DEBUG asks for more
        if os.environ.get("FFGEN_DEBUG"):
            raise
        print(f"ffgen: internal error: {type(exc).__name__}: {exc} "
              "(set FFGEN_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
