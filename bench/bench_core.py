"""Core benchmarks: whole `ffgen design` commands (start-up included) and the stencils.

Run with ``python bench/bench_core.py [--runs 5] [--baseline DIR]``. For every design below it
prints the median CPU time (user + system of the child process) and wall time over the runs;
the machine may be shared, so CPU time is the figure to compare. With ``--baseline DIR`` (an
older copy of the package, e.g. ``git archive HEAD | tar -x -C /tmp/head``) every run of the
current tree alternates with a run of that copy (``PYTHONPATH=DIR``), and both are printed.

Designs (``--format json``, 2000 Hz) and targets (CPU, median):

* 10 poles, 2 zeros, BDM accuracy 6: <= 0.8 s;
* 40 poles, BDM accuracy 20: <= 1.5 s;
* 12 poles, 3 zeros, matched pole-zero: < 1 s;
* 12 poles, low-pass inverse of order 12: < 1 s;

and all stencils with k <= 10, p <= 10 in a fresh interpreter (< 0.5 s), excluding the SymPy
import.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time

MODEL_10 = (
    "1e20*(s+50)*(s+80)/((s+10)*(s+20)*(s+30)*(s+40)*(s+60)*(s+70)*(s+90)*(s+100)*(s+110)*(s+120))"
)
POLES_12 = "*".join(f"(s+{10 * k})" for k in range(1, 13))
DESIGNS = [
    ("10 poles, 2 zeros, accuracy 6", [MODEL_10, "--accuracy", "6"], 0.8),
    (
        "40 poles, accuracy 20",
        ["1e60/(" + "*".join(f"(s+{10 * k})" for k in range(1, 41)) + ")", "--accuracy", "20"],
        1.5,
    ),
    (
        "12 poles, 3 zeros, matched",
        [f"1e20*(s+15)*(s+25)*(s+35)/({POLES_12})", "--discretization", "matched"],
        1.0,
    ),
    (
        "12 poles, low-pass order 12",
        [
            f"1e20/({POLES_12})",
            "--method",
            "lowpass",
            "--lowpass-cutoff",
            "100",
            "--lowpass-order",
            "12",
        ],
        1.0,
    ),
]


def run(cmd, pythonpath=None):
    """(CPU seconds of the child, wall seconds)."""
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env, cwd="/")
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall


def median_pair(samples):
    return statistics.median(s[0] for s in samples), statistics.median(s[1] for s in samples)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="runs per design (median)")
    parser.add_argument("--baseline", metavar="DIR", help="older package tree to compare with")
    args = parser.parse_args(argv)
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for label, model_args, target in DESIGNS:
        cmd = [
            sys.executable,
            "-m",
            "ffgen",
            "design",
            *model_args,
            "--fs",
            "2000",
            "--format",
            "json",
        ]
        new, old = [], []
        for _ in range(args.runs):
            new.append(run(cmd, here))
            if args.baseline:
                old.append(run(cmd, args.baseline))
        cpu, wall = median_pair(new)
        line = (
            f"{label:<32} CPU {cpu:6.3f} s, wall {wall:6.3f} s (median of {args.runs}; "
            f"target <= {target:g} s CPU: {'met' if cpu <= target else 'MISSED'})"
        )
        if old:
            cpu_old, wall_old = median_pair(old)
            line += f"; baseline CPU {cpu_old:6.3f} s, wall {wall_old:6.3f} s"
        print(line, flush=True)
    base = [run([sys.executable, "-c", "import sympy, numpy"]) for _ in range(args.runs)]
    print(
        f"for scale: python -c 'import sympy, numpy': CPU {median_pair(base)[0]:.3f} s, "
        f"wall {median_pair(base)[1]:.3f} s"
    )
    probe = (
        "import time, sympy; from ffgen.derive.stencils import bdm_stencil; "
        "t = time.process_time(); "
        "[bdm_stencil(k, p) for k in range(1, 11) for p in range(1, 11)]; "
        "print(time.process_time() - t)"
    )
    env = dict(os.environ, PYTHONPATH=here)
    stencil_times = [
        float(
            subprocess.run(
                [sys.executable, "-c", probe], check=True, env=env, capture_output=True, text=True
            ).stdout
        )
        for _ in range(3)
    ]
    print(
        f"stencils k <= 10, p <= 10 (100 stencils, fresh process): median CPU "
        f"{statistics.median(stencil_times):.3f} s   (target < 0.5 s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
