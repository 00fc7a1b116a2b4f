"""Benchmark of the generated C and of ``ffgen generate``; prints the figures.

    python bench/bench_codegen.py [--steps N] [--opt -O2]

1. Instructions per step (valgrind --tool=callgrind, repeatable) of the generated
   ``<name>_step`` (direct form) for FIR lengths 4..12 and an IIR design (the paper's avgA with
   a third-order 100 Hz low-pass, 4 + 3 taps), against a plain direct-form filter written here
   (shift register + multiply-accumulate loop, coefficients in a const array) with the same
   taps. Target: generated within 1.5x of the plain filter.
2. The difference form's instructions per step against the direct form's, for the same
   designs, the golden designs of ``generated/`` and ten poles at accuracy 6 at 4096 Hz.
   Target: at most 1.5x.
3. ``<name>_process`` against a caller's loop of ``<name>_step`` (another translation unit, as
   in an application), instructions per sample. Target: process at most the loop's.
4. Accuracy on the same double inputs (2 Hz + 7 Hz around 10 mm, faded in from rest) against
   the exact filter of the exact taps (rational arithmetic for FIR, mpmath at 50 digits for
   IIR), max |error| / max |command|, direct and difference form side by side, for every
   golden design, the RTHS benchmark plant at BDM3 and ten poles at accuracy 6 at 4096 Hz;
   and a constant input from rest: the difference form gives exactly fl(DC gain) * x.
   Target: difference form within 1e-13, the constant exactly.
5. Wall time of ``ffgen generate avgA --target <all available>`` including interpreter
   start-up (best and median of 5). Target: under 1.5 s.
"""

from __future__ import annotations

import argparse
import importlib.util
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
from ffgen.analysis.precision import exact_taps
from ffgen.backends import TARGETS
from ffgen.backends import c as cgen
from ffgen.backends.update_generated import BANK, designs, extras

ROOT = Path(__file__).resolve().parents[1]


def _reference():
    """tests/support/reference.py: the exact filter and the benchmark plants."""
    path = ROOT / "tests" / "support" / "reference.py"
    spec = importlib.util.spec_from_file_location("ffgen_bench_reference", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


REFERENCE = _reference()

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

/* An application's loop over the step (another translation unit than the step). */
__attribute__((noinline)) void loop_steps({name}_state *s, const {name}_real *x,
                                          {name}_real *u, long n)
{{
    long i;
    for (i = 0; i < n; ++i) u[i] = {name}_step(s, x[i]);
}}

static {name}_real xs[{steps}], us[{steps}];

int main(int argc, char **argv)
{{
    long i, steps = {steps};
    double acc = 0.0, x = 0.001 * (double)argc;
    plain_state p = {{ {{0}}, {{0}} }};
    {name}_state g, h, k;
    (void)argv;
    {name}_init(&g);
    {name}_init(&h);
    {name}_init(&k);
    for (i = 0; i < steps; ++i) {{
        x = x * 0.999 + 1e-6;
        xs[i] = x;
        acc += plain_step(&p, x);
        acc += {name}_step(&g, x);
    }}
    loop_steps(&h, xs, us, steps);
    acc += us[steps - 1];
    {name}_process(&k, xs, us, (size_t)steps);
    acc += us[steps - 1];
    printf("%g\n", acc);
    return 0;
}}
"""

DRIVER = r"""
#include <stdio.h>
#include "{name}.h"
int main(int argc, char **argv)
{{
    {name}_state s;
    double v;
    FILE *in = fopen(argv[1], "r");
    int first = 1;
    (void)argc;
    {name}_init(&s);
    while (fscanf(in, "%lf", &v) == 1) {{
        if (first) {{
            {name}_reset(&s, ({name}_real)v);
            first = 0;
        }}
        printf("%a\n", (double){name}_step(&s, ({name}_real)v));
    }}
    fclose(in);
    return 0;
}}
"""


def fir(n: int) -> DiscreteFeedforward:
    taps = tuple(float(v) for v in np.random.default_rng(n).normal(size=n))
    return DiscreteFeedforward(b=taps, a=(1.0,), fs=2000.0, method="fit-fir", name=f"fir{n}")


def iir() -> DiscreteFeedforward:
    return ffgen.design(
        "avgA", fs=2000, method="lowpass", lowpass_order=3, lowpass_cutoff_hz=100.0, name="iir_lp3"
    )


def ten_poles() -> DiscreteFeedforward:
    return ffgen.design(REFERENCE.ten_pole_plant(), fs=4096, accuracy=6, name="poles10_bdm6")


def benchmark_bdm3() -> DiscreteFeedforward:
    return ffgen.design(REFERENCE.benchmark_plant(), fs=4096, accuracy=3, name="rths_bdm3")


def iir_on_the_bound() -> DiscreteFeedforward:
    """The IIR fit with the default pole-radius bound 0.99, which its double pole reaches."""
    from ffgen.fit import fit

    return fit(
        ffgen.Plant.builtin("avgA"), 2000.0, iir=(3, 2), objective="ls", name="iir3x2_rho099"
    )


def goldens() -> list:
    """The designs of generated/ (the bank's members are the paper's BDM2 designs)."""
    return designs() + [ff for ff, _ in extras()]


def _write(ff, work: Path, realization: str) -> Path:
    folder = work / f"{ff.name}_{realization}"
    folder.mkdir(exist_ok=True)
    for name, text in cgen.render(ff, realization=realization).items():
        (folder / name).write_text(text)
    return folder


def instructions(ff, steps: int, opt: str, work: Path, realization: str) -> dict:
    """Inclusive callgrind instructions per call of the step, the plain filter, the caller's
    loop of steps and process (per sample)."""
    folder = _write(ff, work, realization)
    main = folder / "bench.c"
    main.write_text(
        PLAIN.format(
            name=ff.name,
            nb=len(ff.b),
            na=len(ff.a) - 1,
            steps=steps,
            b=", ".join(repr(v) for v in ff.b),
            a=", ".join(repr(v) for v in ff.a),
        )
    )
    exe = folder / "bench"
    subprocess.run(
        [
            "gcc",
            "-std=c99",
            opt,
            "-ffp-contract=off",
            "-fno-inline",
            f"-I{folder}",
            str(main),
            str(folder / f"{ff.name}.c"),
            "-o",
            str(exe),
        ],
        check=True,
    )
    out = folder / "callgrind.out"
    subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe)],
        check=True,
        capture_output=True,
    )
    report = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", str(out)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    counts = {}
    for line in report.splitlines():
        m = re.match(r"\s*([\d,]+)\s+\([^)]*\)\s+\S*:(\w+)", line) or re.match(
            r"\s*([\d,]+)\s+\S*:(\w+)", line
        )
        if m:
            counts.setdefault(m.group(2), int(m.group(1).replace(",", "")))
    step = counts[f"{ff.name}_step"]
    return {
        "step": step / (3 * steps),
        "plain": counts["plain_step"] / steps,
        "loop": counts["loop_steps"] / steps,
        "process": counts[f"{ff.name}_process"] / steps,
    }


def slow_signal(n, fs, magnitude=0.01, taper_s=0.5):
    t = np.arange(n) / fs
    ramp = np.where(t < taper_s, 0.5 * (1 - np.cos(np.pi * t / taper_s)), 1.0)
    ramp = ramp * ramp * (3 - 2 * ramp)
    return magnitude * (
        1 + ramp * (0.5 * np.sin(2 * np.pi * 2 * t) + 0.25 * np.sin(2 * np.pi * 7 * t))
    )


def c_outputs(ff, work: Path, realization: str, x) -> np.ndarray:
    """The generated C (gcc -std=c99 -O2 -ffp-contract=off) over x, from rest at x[0]."""
    folder = _write(ff, work, realization)
    (folder / "drv.c").write_text(DRIVER.format(name=ff.name))
    (folder / "x.txt").write_text("".join(f"{float(v)!r}\n" for v in x))
    exe = folder / "drv"
    subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            f"-I{folder}",
            str(folder / "drv.c"),
            str(folder / f"{ff.name}.c"),
            "-o",
            str(exe),
        ],
        check=True,
    )
    out = subprocess.run(
        [str(exe), str(folder / "x.txt")], check=True, capture_output=True, text=True
    ).stdout
    return np.array([float.fromhex(v) for v in out.split()])


def accuracy(ff, work: Path) -> dict:
    """Relative errors against the exact filter, and the constant-input check."""
    x = slow_signal(int(2 * ff.fs), ff.fs)
    b, a = exact_taps(ff)
    exact = REFERENCE.exact_filter(b, a, x, x0=x[0])
    out = {
        r: REFERENCE.relative_error(c_outputs(ff, work, r, x), exact)
        for r in ("direct", "difference")
    }
    x0 = 0.0123
    dc = float(sum(b) / sum(a))
    held = {r: c_outputs(ff, work, r, [x0] * 64) for r in ("direct", "difference")}
    out["dc_direct"] = float(np.max(np.abs(held["direct"] / (dc * x0) - 1)))
    out["dc_exact"] = bool(np.all(held["difference"] == dc * x0)) if ff.is_fir else None
    out["dc_difference"] = float(np.max(np.abs(held["difference"] / (dc * x0) - 1)))
    return out


def generate_wall_time(runs: int = 5) -> tuple[float, float, str]:
    targets = ",".join(TARGETS)
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs):
            start = time.perf_counter()
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "ffgen",
                    "generate",
                    "avgA",
                    "--target",
                    targets,
                    "--out",
                    f"{tmp}/{i}",
                ],
                check=True,
                capture_output=True,
            )
            times.append(time.perf_counter() - start)
    return min(times), statistics.median(times), targets


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--opt", default="-O2")
    args = parser.parse_args(argv)
    missing = [
        exe for exe in ("gcc", "valgrind", "callgrind_annotate") if shutil.which(exe) is None
    ]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        if missing:
            print(f"{missing[0]} not installed; skipping the instruction counts")
        else:
            _print_instructions(args, work)
        if shutil.which("gcc"):
            _print_accuracy(work)
    best, median, targets = generate_wall_time()
    print(
        f"ffgen generate avgA --target {targets}: best {best:.3f} s, "
        f"median {median:.3f} s wall, including start-up (target < 1.5 s)"
    )
    return 0


def _print_instructions(args, work: Path) -> None:
    print(f"Instructions per step (callgrind, gcc {args.opt} -fno-inline, {args.steps} steps)")
    print(
        f"{'design':>18} {'taps':>6} {'direct':>8} {'plain':>8} {'ratio':>6} "
        f"{'difference':>10} {'diff/dir':>8} {'loop':>7} {'process':>7}"
    )
    worst_plain = worst_diff = worst_process = 0.0
    seen = set()
    for ff in (
        [fir(n) for n in range(4, 13)] + [iir()] + goldens() + [benchmark_bdm3(), ten_poles()]
    ):
        if ff.name in seen:
            continue
        seen.add(ff.name)
        direct = instructions(ff, args.steps, args.opt, work, "direct")
        diff = instructions(ff, args.steps, args.opt, work, "difference")
        taps = f"{len(ff.b)}+{len(ff.a) - 1}"
        ratio = direct["step"] / direct["plain"]
        worst_plain = max(worst_plain, ratio) if ff.name.startswith(("fir", "iir")) else worst_plain
        worst_diff = max(worst_diff, diff["step"] / direct["step"])
        worst_process = max(
            worst_process, direct["process"] / direct["loop"], diff["process"] / diff["loop"]
        )
        print(
            f"{ff.name:>18} {taps:>6} {direct['step']:8.1f} {direct['plain']:8.1f} "
            f"{ratio:6.2f} {diff['step']:10.1f} {diff['step'] / direct['step']:8.2f} "
            f"{direct['loop']:7.1f} {direct['process']:7.1f}"
        )
    print(f"worst ratio generated/plain (fir, iir): {worst_plain:.2f} (target <= 1.5)")
    print(f"worst ratio difference/direct: {worst_diff:.2f} (target <= 1.5)")
    print(f"worst ratio process/loop of steps: {worst_process:.2f} (target <= 1.0)")


def _print_accuracy(work: Path) -> None:
    print(
        "Accuracy against the exact filter, same double inputs (max|error| / max|command|); "
        "constant input from rest"
    )
    print(
        f"{'design':>18} {'direct':>10} {'difference':>10} {'DC direct':>10} "
        f"{'DC diff':>10} {'DC exact':>8}"
    )
    worst = 0.0
    for ff in goldens() + [benchmark_bdm3(), ten_poles(), iir_on_the_bound()]:
        fig = accuracy(ff, work)
        if ff.name != "iir3x2_rho099":  # shown beside: a limit of the recursion over A
            worst = max(worst, fig["difference"])
        exact = "-" if fig["dc_exact"] is None else ("yes" if fig["dc_exact"] else "NO")
        print(
            f"{ff.name:>18} {fig['direct']:10.2e} {fig['difference']:10.2e} "
            f"{fig['dc_direct']:10.2e} {fig['dc_difference']:10.2e} {exact:>8}"
        )
    print(
        f"worst difference-form error: {worst:.2e} (target <= 1e-13) over the goldens, the "
        f"benchmark plant and ten poles; the bank {BANK[0]} shares its members' kernels (its "
        "designs are the paper's BDM2 rows). iir3x2_rho099: poles on the 0.99 bound; both "
        "realizations share the recursion over A, which limits it"
    )


if __name__ == "__main__":
    sys.exit(main())
