"""Fast start: ``ffgen --help``, ``--version`` and any command's argument parsing load no heavy
library (the parsers are built from light modules; a command's implementation loads when it
runs). Checked on the import log of ``python -X importtime`` in a fresh interpreter."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from ffgen.cli import COMMANDS

ROOT = Path(__file__).resolve().parents[2]
HEAVY = {"sympy", "scipy", "casadi", "jinja2", "matplotlib"}


def _modules(args: list) -> set:
    """Modules in the ``-X importtime`` log of ``python -X importtime ARGS``."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run(
        [sys.executable, "-X", "importtime", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    lines = [line for line in out.stderr.splitlines() if line.startswith("import time:")]
    assert len(lines) > 20, "no import log: was -X importtime honoured?"
    # "import time: self | cumulative | <indent>module"; the header row names no module
    return {line.rsplit("|", 1)[1].strip() for line in lines[1:]}


def _imported(args: list) -> set:
    """Top-level packages in the ``-X importtime`` log of ``python -X importtime ARGS``."""
    return {name.split(".")[0] for name in _modules(args)}


@pytest.mark.parametrize(
    "argv",
    [["--version"], ["--help"], ["design", "--help"]],
    ids=["--version", "--help", "design --help"],
)
def test_start_loads_no_heavy_library(argv):
    imported = _imported(["-m", "ffgen", *argv])
    assert "ffgen" in imported  # the log is the one of ffgen's start
    assert not imported & HEAVY, f"ffgen {' '.join(argv)} imported {sorted(imported & HEAVY)}"


@pytest.mark.parametrize("argv", [["--version"], ["--help"]], ids=["--version", "--help"])
def test_version_and_help_import_no_parser_and_no_numpy(argv):
    modules = _modules(["-m", "ffgen", *argv])
    parsers = sorted(m for m in modules if m.startswith("ffgen.cli.parsers."))
    assert not parsers, f"ffgen {argv[0]} imported {parsers}"
    assert "numpy" not in {m.split(".")[0] for m in modules}


def test_help_lists_every_command():
    out = subprocess.run(
        [sys.executable, "-m", "ffgen", "--help"],
        capture_output=True,
        text=True,
        check=True,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
    )
    listed = [m[1] for m in re.finditer(r"^ {4}(\S+) ", out.stdout, re.MULTILINE)]
    assert listed == ["stencil", "table", "design", "generate", "fit", "track", "report"] + [
        "identify",
        "rths",
        "command",
    ]


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_help_loads_no_heavy_library(command):
    imported = _imported(["-m", "ffgen", command, "--help"])
    assert not imported & HEAVY, f"ffgen {command} --help imported {sorted(imported & HEAVY)}"


# full command lines, parsed but not run: every option type is converted on the way
PARSED = [
    ["design", "avgA", "--fs", "2000", "--given", "1", "--lead", "1/2", "--noise-band", "0,20"],
    ["fit", "avgA", "--iir", "2,2", "--band", "0,50", "--input-noise-rms", "1e-6,1e-5"],
    ["identify", "r.csv", "--fs", "1000", "--poles", "3", "--band", "0,40", "--columns", "0,1"],
    ["rths", "--compare", "sample,ideal", "--pi", "2,95", "--bounds", "0.2,5", "--adapt", "0,1"],
    ["track", "avgA", "--blwn", "0-5,0.000254,60,0", "--adaptive", "--law", "rls"],
    ["generate", "avgA", "--target", "c,python", "--output-bits", "16"],
    ["command", "x.csv", "--model", "avgA", "--fs", "2000", "--out", "u.csv"],
    ["table", "--derivatives", "1-4"],
    ["stencil", "-k", "2"],
    ["report", "--seconds", "5"],
]


@pytest.mark.parametrize("argv", PARSED, ids=[a[0] for a in PARSED])
def test_parsing_a_command_line_loads_no_heavy_library(argv):
    code = (
        "import sys; from ffgen.cli import build_parser; "
        f"args = build_parser({argv!r}).parse_args({argv!r}); "
        "assert callable(args.run), args"
    )
    imported = _imported(["-c", code])
    assert "ffgen" in imported
    assert not imported & HEAVY, f"parsing {argv[0]} imported {sorted(imported & HEAVY)}"


def test_running_a_command_loads_its_implementation(capsys):
    """The lazy ``run`` is the command's: ``stencil`` prints the BDM weights of x'' (p = 2),
    from the Taylor series by hand: (2 x_k - 5 x_{k-1} + 4 x_{k-2} - x_{k-3}) / dt^2."""
    from ffgen.cli import main

    assert main(["stencil", "-k", "2", "--format", "json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["offsets"] == [0, -1, -2, -3]
    assert result["weights"] == ["2", "-5", "4", "-1"]
