"""Benchmark of the generated C and of ``ffgen generate``; prints the figures.

    python bench/bench_codegen.py [--steps N] [--opt -O2]

1. Instructions per step (valgrind --tool=callgrind, repeatable) of the generated
   ``<name>_step`` for FIR lengths 4..12 and an IIR design (the paper's avgA with a third-order
   100 Hz low-pass, 4 + 3 taps), against a plain direct-form filter written here (shift
   register + multiply-accumulate loop, coefficients in a const array) with the same taps.
   Target: generated within 1.5x of the plain filter.
2. Wall time of ``ffgen generate avgA --target <all available>`` including interpreter
   start-up (best and median of 5). Target: under 1.5 s.
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import ffgen
from ffgen import DiscreteFeedforward
from ffgen.backends import TARGETS
from ffgen.backends import c as cgen

PLAIN = r"""
#include "{name}.h"
#include <stdio.h>

#define N_B {nb}
#define N_A {na}
static const double plain_b[N_B] = {{ {b} }};
static const double plain_a[N_A + 1] = {{ {a} }};
typedef struct {{ double x[N_B]; double u[N_A + 1]; }} plain_state;

/* Textbook direct form I: shift the histories, then multiply-accumulate. */
__attribute__((noinline)) double plain_step(plain_state *s, double x)
{{
    int k;
    double y = 0.0;
    for (k = N_B - 1; k > 0; --k) s->x[k] = s->x[k - 1];
    s->x[0] = x;
    for (k = 0; k < N_B; ++k) y += plain_b[k] * s->x[k];
    for (k = 1; k <= N_A; ++k) y -= plain_a[k] * s->u[k - 1];
    for (k = N_A; k > 0; --k) s->u[k] = s->u[k - 1];
    s->u[0] = y;
    return y;
}}

int main(int argc, char **argv)
{{
    long i, steps = {steps};
    double acc = 0.0, x = 0.001 * (double)argc;
    plain_state p = {{ {{0}}, {{0}} }};
    {name}_state g;
    (void)argv;
    {name}_init(&g);
    for (i = 0; i < steps; ++i) {{
        x = x * 0.999 + 1e-6;
        acc += plain_step(&p, x);
        acc += {name}_step(&g, x);
    }}
    printf("%g\n", acc);
    return 0;
}}
"""


def fir(n: int) -> DiscreteFeedforward:
    taps = tuple(float(v) for v in np.random.default_rng(n).normal(size=n))
    return DiscreteFeedforward(b=taps, a=(1.0,), fs=2000.0, method="fit-fir", name=f"fir{n}")


def iir() -> DiscreteFeedforward:
    return ffgen.design("avgA", fs=2000, method="lowpass", lowpass_order=3,
                        lowpass_cutoff_hz=100.0, name="iir_lp3")


def instructions_per_step(ff, steps: int, opt: str, work: Path) -> tuple[float, float]:
    """(generated, plain) instructions per call of the step, from callgrind."""
    for name, text in cgen.render(ff).items():
        (work / name).write_text(text)
    main = work / f"bench_{ff.name}.c"
    main.write_text(PLAIN.format(name=ff.name, nb=len(ff.b), na=len(ff.a) - 1, steps=steps,
                                 b=", ".join(repr(v) for v in ff.b),
                                 a=", ".join(repr(v) for v in ff.a)))
    exe = work / f"bench_{ff.name}"
    subprocess.run(["gcc", "-std=c99", opt, "-ffp-contract=off", "-fno-inline", f"-I{work}",
                    str(main), str(work / f"{ff.name}.c"), "-o", str(exe)], check=True)
    out = work / f"callgrind.{ff.name}"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe)],
                   check=True, capture_output=True)
    report = subprocess.run(["callgrind_annotate", "--inclusive=yes", str(out)], check=True,
                            capture_output=True, text=True).stdout
    counts = {}
    for line in report.splitlines():
        m = re.match(r"\s*([\d,]+)\s+\([^)]*\)\s+\S*:(\w+)", line) or \
            re.match(r"\s*([\d,]+)\s+\S*:(\w+)", line)
        if m:
            counts.setdefault(m.group(2), int(m.group(1).replace(",", "")))
    return counts[f"{ff.name}_step"] / steps, counts["plain_step"] / steps


def generate_wall_time(runs: int = 5) -> tuple[float, float, str]:
    targets = ",".join(TARGETS)
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "ffgen", "generate", "avgA", "--target",
                            targets, "--out", f"{tmp}/{i}"], check=True, capture_output=True)
            times.append(time.perf_counter() - start)
    return min(times), statistics.median(times), targets


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--opt", default="-O2")
    args = parser.parse_args(argv)
    for exe in ("gcc", "valgrind", "callgrind_annotate"):
        if shutil.which(exe) is None:
            print(f"{exe} not installed; skipping the instruction counts")
            break
    else:
        print(f"Instructions per step (callgrind, gcc {args.opt}, {args.steps} steps)")
        print(f"{'design':>10} {'taps':>6} {'generated':>10} {'plain':>8} {'ratio':>6}")
        worst = 0.0
        with tempfile.TemporaryDirectory() as tmp:
            for ff in [fir(n) for n in range(4, 13)] + [iir()]:
                gen, plain = instructions_per_step(ff, args.steps, args.opt, Path(tmp))
                taps = f"{len(ff.b)}+{len(ff.a) - 1}"
                worst = max(worst, gen / plain)
                print(f"{ff.name:>10} {taps:>6} {gen:10.1f} {plain:8.1f} {gen / plain:6.2f}")
        print(f"worst ratio generated/plain: {worst:.2f} (target <= 1.5)")
    best, median, targets = generate_wall_time()
    print(f"ffgen generate avgA --target {targets}: best {best:.3f} s, "
          f"median {median:.3f} s wall, including start-up (target < 1.5 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
