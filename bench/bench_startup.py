"""Start-up benchmark: the CPU time of ``ffgen --version`` against ``python -c "import ffgen"``.

Run with ``python bench/bench_startup.py [--runs 7]``. Every command below runs in a fresh
interpreter (``PYTHONPATH`` = this tree, working folder ``/``); the figure is the median CPU time
(user + system of the child) over the runs, which a shared machine disturbs less than wall
time. Target: ``ffgen --version`` (and ``--help``, and one command's ``--help``) within 0.3 s of
``import ffgen``: the parsers load no SymPy, SciPy, CasADi, Jinja2 or Matplotlib
(``tests/cli/test_startup.py`` checks that part exactly, with ``python -X importtime``).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET_S = 0.3
BASE = ("import ffgen", [sys.executable, "-c", "import ffgen"])
COMMANDS = [
    ("ffgen --version", [sys.executable, "-m", "ffgen", "--version"]),
    ("ffgen --help", [sys.executable, "-m", "ffgen", "--help"]),
    ("ffgen design --help", [sys.executable, "-m", "ffgen", "design", "--help"]),
]


def cpu_seconds(cmd) -> float:
    """CPU seconds (user + system) of ``cmd`` run to completion in a child process."""
    env = dict(os.environ, PYTHONPATH=HERE)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True, capture_output=True, env=env, cwd="/")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="runs per command (median)")
    args = parser.parse_args(argv)
    cpu_seconds(BASE[1])  # warm the file cache and the bytecode of both trees
    runs = {label: [] for label, _ in [BASE, *COMMANDS]}
    for _ in range(args.runs):  # interleaved, so a busy spell hits every command alike
        for label, cmd in [BASE, *COMMANDS]:
            runs[label].append(cpu_seconds(cmd))
    base = statistics.median(runs[BASE[0]])
    print(f"{'python -c ' + repr(BASE[0]):<28} CPU {base:6.3f} s (median of {args.runs})")
    for label, _ in COMMANDS:
        cpu = statistics.median(runs[label])
        verdict = "met" if cpu - base <= TARGET_S else "MISSED"
        print(
            f"{label:<28} CPU {cpu:6.3f} s, {cpu - base:+.3f} s against import ffgen "
            f"(target <= +{TARGET_S:g} s: {verdict})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
