"""The adaptive feedforward against the fixed design and the matched/ideal floors.

Table 3 setting (ZOH, fs 2000 Hz, 30 s BLWN 0.254 mm RMS seed 0, 0-5 and 0-15 Hz, the current
pulse 2.5A at 0.5 Hz, 50 % duty on the 0.0A model, controllers designed on avgA): RMS error of
Eq. 41 after 4 s, without the 0.2 s after each switch, per plant segment and in total, for
the fixed avgA BDM2 design, the matched BDM2 design of each plant on that plant alone, and
the adaptive feedforward with the normalized gradient and with RLS; plus the convergence time
of :func:`ffgen.analysis.metrics.convergence_time` (the definition ``ffgen track --adaptive``
prints).
Targets: adaptive at or below the matched error of each plant (within 10 %), and at least
30 % below the fixed avgA design.

Benchmark loop (case 1, El Centro x 0.4, noise and 18-bit converters): plants mismatched
beyond the benchmark's spread (k_e x 0.5, k_e x 1.5, a3 x 3, each alone) and the nominal
one, controllers designed on the nominal plant: the ideal transfer system, the fixed
controller ``--controller auto`` chooses, and ``adaptive`` (ffgen.rths.adaptive_loop).
Targets: adaptive J2 <= 1.3 x J2_ideal on each mismatched plant; on the nominal plant the
adaptive J2 and J4 within 5 % of the fixed controller's (or below).

Usage: python bench/bench_adaptive.py [--jobs 2] [--skip-rths] [--skip-table3]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from ffgen import rths
from ffgen.analysis.metrics import convergence_time
from ffgen.analysis.signals import blwn
from ffgen.analysis.simulate import simulate_tracking
from ffgen.derive.design import design
from ffgen.derive.plant import Plant
from ffgen.designers.adaptive import design_adaptive
from ffgen.rths import auto
from ffgen.rths.benchmark import make_setup
from ffgen.rths.model import NOMINAL

FS = 2000.0
PULSE = (0.5, 0.5)  # Hz, duty
SETTLE_S, SWITCH_S = 4.0, 0.2
GRADIENT = {"law": "gradient", "gain": 0.5, "filter_hz": 600.0}
RLS = {"law": "rls", "forgetting": 0.9999, "p0": 0.1, "filter_hz": 600.0}
# lambda = 0.999 forgets in 0.5 s, a period of the pulse: theta drifts to its bounds
RLS_FAST = {**RLS, "forgetting": 0.999}
MISMATCHED = {"k_e x 0.5": {"k_e": 0.5}, "k_e x 1.5": {"k_e": 1.5}, "a3 x 3": {"a3": 3.0}}


def _eq41(e, x, mask) -> float:
    return 100.0 * math.sqrt(np.sum(e[mask] ** 2) / np.sum(x[mask] ** 2))


def _mask(run):
    """After SETTLE_S, without the SWITCH_S after each switch of the pulse."""
    n = run.t.size
    keep = run.t >= SETTLE_S
    switches = np.nonzero(np.diff(run.plant_index.astype(int)))[0] + 1
    for i in switches:
        keep[i : min(n, i + int(SWITCH_S * FS))] = False
    return keep


def _reconvergence(run, x, matched_runs, window_s: float = 0.1):
    """Per segment of the pulse (from a switch to the next): the time after its switch at
    which the error of Eq. 41 over 0.1 s windows stays within 1.1 x that of the matched
    design of the active plant, run alone on it over the same windows; 0 when no window
    fails. Returns (first segment's, median and largest over the segments after SETTLE_S);
    the segment's length when it never settles."""
    n, w = run.t.size, int(window_s * FS)
    edges = [0, *(np.nonzero(np.diff(run.plant_index.astype(int)))[0] + 1), n]
    times = []
    for a, b in zip(edges[:-1], edges[1:]):
        plant, last = int(run.plant_index[a]), 0.0
        for c in range(a, b - w + 1, w):
            m = np.zeros(n, bool)
            m[c : c + w] = True
            if _eq41(run.error, x, m) > 1.1 * _eq41(matched_runs[plant].error, x, m):
                last = (c + w - a) / FS
        times.append((a / FS, last))
    later = [t for start, t in times if start >= SETTLE_S]
    return times[0][1], float(np.median(later)), max(later)


def table3(band):
    x = blwn(band, 0.000254, 30.0, 0, FS)
    base, other = Plant.builtin("0.0A"), Plant.builtin("2.5A")
    pulse = (other, *PULSE)
    rows = {}
    fixed = simulate_tracking(
        design("avgA", fs=FS, method="bdm", accuracy=2), base, x, FS, pulse=pulse
    )
    m = _mask(fixed)
    segments = [m & (fixed.plant_index == k) for k in (0, 1)]
    rows["fixed avgA"] = [_eq41(fixed.error, x, s) for s in segments] + [_eq41(fixed.error, x, m)]
    matched, matched_runs = [], []
    for plant in (base, other):
        run = simulate_tracking(design(plant, fs=FS, method="bdm", accuracy=2), plant, x, FS)
        matched.append(_eq41(run.error, x, run.t >= SETTLE_S))
        matched_runs.append(run)
    rows["matched BDM2 (alone)"] = matched + [math.nan]
    conv, reach = {}, {}
    laws = (
        ("adaptive gradient", GRADIENT),
        ("adaptive RLS l=0.9999", RLS),
        ("adaptive RLS l=0.999", RLS_FAST),
    )
    for name, tuning in laws:
        adf = design_adaptive("avgA", FS, **tuning)
        run = simulate_tracking(adf, base, x, FS, pulse=pulse)
        rows[name] = [_eq41(run.error, x, s) for s in segments] + [_eq41(run.error, x, m)]
        conv[name] = convergence_time(run.error, x, FS, 2.0 / PULSE[0])[0]
        reach[name] = _reconvergence(run, x, matched_runs)
    print(
        f"\nTable 3 setting, BLWN {band[0]}-{band[1]} Hz: RMS error (Eq. 41, %) after "
        f"{SETTLE_S:g} s without {SWITCH_S:g} s after each switch"
    )
    print(
        f"{'controller':<22} {'0.0A seg':>9} {'2.5A seg':>9} {'total':>8}  "
        "convergence  after a switch: first, median, max"
    )
    for name, (a, b, tot) in rows.items():
        c = f"{conv[name]:9.2f} s" if conv.get(name) is not None else ""
        r = "  {:.2f} s, {:.2f} s, {:.2f} s".format(*reach[name]) if name in reach else ""
        print(f"{name:<22} {a:9.3f} {b:9.3f} {tot:8.3f}  {c:>11}{r}".rstrip())
    print(
        "  convergence: ffgen track's definition (analysis.metrics.convergence_time); after a\n"
        "  switch: until the error over 0.1 s windows stays within 1.1 x the matched design's\n"
        f"  over the same windows (the first segment, then the segments after {SETTLE_S:g} s;"
        f" {1 / PULSE[0] * PULSE[1]:g} s: never)"
    )
    g = rows["adaptive gradient"]
    ok_matched = g[0] <= 1.1 * matched[0] and g[1] <= 1.1 * matched[1]
    ok_fixed = g[2] <= 0.7 * rows["fixed avgA"][2]
    print(
        f"targets (gradient): segments <= 1.1 x matched: {'met' if ok_matched else 'MISSED'};"
        f" total <= 0.7 x fixed avgA ({0.7 * rows['fixed avgA'][2]:.3f} %): "
        f"{'met' if ok_fixed else 'MISSED'}"
    )


def benchmark(jobs):
    started = time.perf_counter()
    choice = auto.choose(make_setup(case=1))
    fixed = choice.controller
    plants = [NOMINAL.scaled(**f) for f in MISMATCHED.values()]
    result = rths.evaluate(["ideal", fixed, "adaptive"], case=1, plants=plants, jobs=jobs)
    print(
        f"\nBenchmark loop, case 1, El Centro x 0.4 (fixed = auto's choice {fixed.label}; "
        f"{time.perf_counter() - started:.0f} s)"
    )
    print(
        f"{'plant':<11} {'J2 ideal':>8} {'J2 fixed':>8} {'ratio':>6} {'J2 adapt':>8} "
        f"{'ratio':>6}  {'J4 ideal':>8} {'J4 fixed':>8} {'J4 adapt':>8}  target"
    )
    by = {c["controller"]: c for c in result.controllers}
    for i, name in enumerate(["nominal", *MISMATCHED]):
        rec = {k: (v["nominal"] if i == 0 else v["perturbed"][i - 1]) for k, v in by.items()}
        f, a = rec[fixed.label], rec["adaptive"]
        j2i, j4i = a["J2_ideal"], a["J4_ideal"]
        if i == 0:
            ok = a["J"][1] <= 1.05 * f["J"][1] and a["J"][3] <= 1.05 * f["J"][3]
            target = "J2, J4 <= 1.05 x fixed"
        else:
            ok = a["J"][1] <= 1.3 * j2i
            target = "J2 <= 1.3 x J2 ideal"
        print(
            f"{name:<11} {j2i:8.3f} {f['J'][1]:8.3f} {f['J2_ratio']:6.2f} {a['J'][1]:8.3f} "
            f"{a['J2_ratio']:6.2f}  {j4i:8.3f} {f['J'][3]:8.3f} {a['J'][3]:8.3f}  "
            f"{target}: {'met' if ok else 'MISSED'}"
        )
    print(rths.adaptive_summary(by["adaptive"]))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--skip-rths", action="store_true")
    parser.add_argument("--skip-table3", action="store_true")
    args = parser.parse_args()
    started = time.perf_counter()
    if not args.skip_table3:
        for band in ((0.0, 5.0), (0.0, 15.0)):
            table3(band)
    if not args.skip_rths:
        benchmark(args.jobs)
    print(f"\ntotal {time.perf_counter() - started:.1f} s")


if __name__ == "__main__":
    main()
