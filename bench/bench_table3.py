"""Virtual Table 3 beside the paper's experimental Table 3, and the report wall time.

    python bench/bench_table3.py [--seconds 30] [--noise 1e-6]

Prints (one run):
* the default report's wall time (``ffgen report`` alone: paper setting, 30 s BLWN records);
* the virtual Table 3 (RMS error of Eq. 41, %) next to the measured values of the paper;
* the LQG ratio (avgA BDM + LQG over avgA BDM alone) on every mismatched condition, checked
  against the requirement (at least a 30 % cut for the 0-5 Hz BLWN);
* the same ratio with noise on the fed-back measurement;
* the figures that explain the table: the ZOH half-sample-delay floor, the static gain
  mismatch of the models, the LQG loop margins;
* the report's work: simulations, samples simulated, wall time per simulated sample, and the
  longest --seconds the work limit (ffgen.report.document.MAX_REPORT_SAMPLES) accepts.
"""

from __future__ import annotations

import argparse
import cmath
import math
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ffgen.derive.plant import Plant
from ffgen.designers.lqg import design_lqg
from ffgen.report import virtual_table3 as t3
from ffgen.report.document import MAX_REPORT_SAMPLES, paper_setup, write_report


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=t3.DEFAULT_SECONDS)
    parser.add_argument(
        "--noise",
        type=float,
        nargs="*",
        default=[1e-6, 5e-6],
        help="sensor noise levels (m RMS) for the LQG robustness lines",
    )
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        result = write_report(None, Path(tmp) / "report")
        wall = time.perf_counter() - t0
    print(
        f"default report (ffgen report --out DIR): {wall:.1f} s wall "
        f"(target < 30 s), {len(result['files'])} files"
    )
    setup = paper_setup()
    runs = t3.simulations(setup.conditions, setup.model, setup.settings) + 2
    samples = runs * round(setup.settings.seconds * setup.settings.fs)
    print(
        f"report work: {runs} simulations (at most), {samples:.3g} samples simulated, "
        f"{1e6 * wall / samples:.2f} us wall per sample; the limit "
        f"{MAX_REPORT_SAMPLES:.3g} samples allows --seconds up to "
        f"{MAX_REPORT_SAMPLES / runs / setup.settings.fs:.0f} (about "
        f"{wall * MAX_REPORT_SAMPLES / samples / 60:.0f} min at this speed)"
    )
    if args.seconds != t3.DEFAULT_SECONDS:
        settings = t3.TableSettings(seconds=args.seconds)
        table = t3.virtual_table3(t3.paper_conditions(), Plant.builtin("avgA"), settings)
        rows = table.rows
        ratios = t3.lqg_ratios(table)
    else:
        rows = result["table"]
        ratios = [
            (r["condition"], t3.BANDS.index(tuple(r["band"])), r["ratio"])
            for r in result["lqg_ratios"]
        ]

    print()
    print(
        "Virtual Table 3 (RMS error %, Eq. 41; ZOH at 2000 Hz, BLWN 0.254 mm RMS, "
        f"{args.seconds:g} s, seed 0) beside the paper's measured Table 3"
    )
    print(
        f"{'condition':10s} {'controller':30s} {'virt 0-5':>9s} {'paper':>6s} "
        f"{'virt 0-15':>10s} {'paper':>6s}"
    )
    last = None
    for r in rows:
        paper = t3.PAPER_TABLE3.get((r["condition"], r["paper_key"]))
        p5, p15 = (f"{paper[0]:.2f}", f"{paper[1]:.2f}") if paper else ("-", "-")
        cond = r["condition"] if r["condition"] != last else ""
        last = r["condition"]
        print(
            f"{cond:10s} {r['row']:30s} {r['rms'][0]:9.2f} {p5:>6s} {r['rms'][1]:10.2f} {p15:>6s}"
        )

    print()
    print(
        "LQG on mismatched plants: RMS(avgA BDM + LQG) / RMS(avgA BDM)  "
        "(paper, pulse: 1.20/2.21 = 0.54 and 5.37/7.37 = 0.73)"
    )
    ok = True
    for cond, k, q in ratios:
        band = t3.BANDS[k]
        need = k == 0
        verdict = ("PASS" if q <= 0.7 else "FAIL") if need else ""
        ok &= (q <= 0.7) or not need
        print(
            f"  {cond:6s} {band[0]:g}-{band[1]:g} Hz: ratio {q:.3f} (cut {100 * (1 - q):.0f} %)"
            f" {verdict}"
        )
    print(
        f"requirement (>= 30 % cut, 0-5 Hz, every mismatched condition): "
        f"{'met' if ok else 'NOT met'}"
    )

    print()
    print("LQG with noise on the fed-back measurement (pulse condition, 0-5 / 0-15 Hz):")
    for noise in args.noise:
        settings = t3.TableSettings(seconds=args.seconds, noise_std=noise, fit=False)
        table = t3.virtual_table3(t3.paper_conditions()[:1], Plant.builtin("avgA"), settings)
        qs = [q for c, k, q in t3.lqg_ratios(table)]
        print(f"  {1e6 * noise:g} µm RMS noise: ratios " + ", ".join(f"{q:.3f}" for q in qs))

    print()
    print("Explaining the figures:")
    for band in t3.BANDS:
        print(
            f"  ZOH half-sample delay (0.25 ms) alone, {band[0]:g}-{band[1]:g} Hz BLWN: "
            f"{t3.hold_delay_floor_percent(band, 2000.0):.2f} % RMS error"
        )
    avg = Plant.builtin("avgA")
    for name in ("0.0A", "2.5A"):
        p = Plant.builtin(name)
        g = p.freqresp([0.0, 5.0, 15.0]) / avg.freqresp([0.0, 5.0, 15.0])
        print(
            f"  {name} vs avgA model: |G/G_avg| - 1 = "
            + ", ".join(f"{100 * (abs(v) - 1):+.2f} % @ {f:g} Hz" for v, f in zip(g, (0, 5, 15)))
            + "; phase "
            + ", ".join(
                f"{math.degrees(cmath.phase(v)):+.2f} deg @ {f:g} Hz"
                for v, f in zip(g[1:], (5, 15))
            )
        )
    lqg = design_lqg(avg, 2000.0)
    for name in ("avgA", "0.0A", "2.5A"):
        m = lqg.margins(Plant.builtin(name))
        radius = max(abs(lqg.closed_loop_poles(Plant.builtin(name))))
        print(
            f"  LQG loop with {name}: crossover {m['crossover_hz']:.1f} Hz, phase margin "
            f"{m['phase_margin_deg']:.0f} deg, peak sensitivity {m['peak_sensitivity']:.2f}, "
            f"closed-loop spectral radius {radius:.4f}"
        )
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
