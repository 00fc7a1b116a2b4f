"""Benchmark of the frequency-domain fits against the BDM/CDM stencil designs.

For the Fig. 5 inverse coefficients (plant ``Plant.builtin("fig5")``) at 2000 Hz it prints
max |Gd/Gc - 1| over 0-50 Hz (evaluated here on 2001 points, independently of the fit's own
grid) for BDM second order (5 taps) and CDM (4 taps) as ``ffgen.design`` computes them, the
fitted 5-tap FIR (least squares and minimax), and every IIR with at most 5 coefficients
(nb + 1 + na <= 5), plus the median solver time of each fit over a few runs.

Targets: fitted 5-tap FIR <= 0.5 % and at least 10 x better than BDM; solver
time per fit < 2 s.

Then, for the avgA inverse, the IIR minimax fits (3,3) and (4,4) with every Ipopt run of the
fit record (stage, start, status, iterations, wall time) and their CPU time, and the time it
takes to refuse the runaway request (16,16) minimax on 20000 points.

Run: ``python bench/bench_fit.py [--runs 3] [--rho 0.99]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import ffgen
from ffgen.derive.plant import Plant
from ffgen.errors import FitError
from ffgen.fit import fit

FS = 2000.0
BAND = 50.0


def max_rel_error(ff, plant, points: int = 2001) -> float:
    f = np.linspace(0.0, BAND, points)
    zinv = np.exp(-2j * np.pi * f / ff.fs)
    gd = np.polyval(np.asarray(ff.b)[::-1], zinv) / np.polyval(np.asarray(ff.a)[::-1], zinv)
    return float(np.max(np.abs(gd * plant.freqresp(f) - 1.0)))


def hand_taps(plant):
    """Eq. 34 (BDM, second order) and Eq. 31 (CDM) taps, written out from the paper."""
    dt = 1.0 / FS
    a3, a2, a1, a0 = (float(c / plant.num[-1]) for c in plant.den)  # D/N = a3 s^3 + ... + a0
    bdm = [
        a0 + 3 * a1 / (2 * dt) + 2 * a2 / dt**2 + 5 * a3 / (2 * dt**3),
        -2 * a1 / dt - 5 * a2 / dt**2 - 9 * a3 / dt**3,
        a1 / (2 * dt) + 4 * a2 / dt**2 + 12 * a3 / dt**3,
        -a2 / dt**2 - 7 * a3 / dt**3,
        3 * a3 / (2 * dt**3),
    ]
    cdm = [
        a0 + 2 * a1 / dt + 2 * a2 / dt**2 + a3 / dt**3,
        -7 * a1 / (2 * dt) - 5 * a2 / dt**2 - 3 * a3 / dt**3,
        2 * a1 / dt + 4 * a2 / dt**2 + 3 * a3 / dt**3,
        -a1 / (2 * dt) - a2 / dt**2 - a3 / dt**3,
    ]
    return bdm, cdm


def baselines(plant):
    """BDM2 and CDM designs from ffgen.design, cross-checked against Eqs. 34 and 31."""
    bdm_hand, cdm_hand = hand_taps(plant)
    bdm = ffgen.design(plant, FS, method="bdm", accuracy=2)
    cdm = ffgen.design(plant, FS, method="cdm")
    for ff, hand in ((bdm, bdm_hand), (cdm, cdm_hand)):
        if not np.allclose(ff.b, hand, rtol=1e-12, atol=0):
            print(f"warning: ffgen.design {ff.method} taps differ from the paper's formula")
    return bdm, cdm, "ffgen.design"


def timed_fit(runs: int, **kwargs):
    times, ff = [], None
    for _ in range(runs):
        start = time.perf_counter()
        ff = fit(**kwargs)
        times.append(time.perf_counter() - start)
    return ff, statistics.median(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="timed runs per fit (median)")
    parser.add_argument("--rho", type=float, default=0.99, help="IIR pole radius bound")
    args = parser.parse_args(argv)

    plant = Plant.builtin("fig5")
    import casadi  # noqa: F401  -- import once, outside the timings

    rows = []
    bdm, cdm, source = baselines(plant)
    e_bdm = max_rel_error(bdm, plant)
    rows.append((f"BDM 2nd order ({source})", len(bdm.b), 0, e_bdm, None, "-", "-"))
    rows.append((f"CDM ({source})", len(cdm.b), 0, max_rel_error(cdm, plant), None, "-", "-"))
    fir = {}
    for objective in ("ls", "minimax"):
        ff, t = timed_fit(args.runs, plant=plant, fs=FS, taps=5, objective=objective)
        fir[objective] = max_rel_error(ff, plant)
        info = ff.info_dict()
        rows.append(
            (
                f"fit FIR 5 taps, {objective}",
                5,
                0,
                fir[objective],
                t,
                info["solver_status"],
                info["iterations"],
            )
        )
    best_iir = None
    for nb in range(0, 4):
        for na in range(1, 5 - nb):
            for objective in ("ls", "minimax"):
                ff, t = timed_fit(
                    args.runs, plant=plant, fs=FS, iir=(nb, na), objective=objective, rho=args.rho
                )
                err = max_rel_error(ff, plant)
                info = ff.info_dict()
                label = f"fit IIR ({nb},{na}), {objective}, |p| {info['pole_radius']:.4f}"
                rows.append((label, nb + 1, na, err, t, info["solver_status"], info["iterations"]))
                if best_iir is None or err < best_iir[1]:
                    best_iir = (label, err)

    print(
        f"Fig. 5 inverse (a0 = 1, a1 = 8.950e-3, a2 = 2.497e-5, a3 = 6.210e-8) at "
        f"{FS:g} Hz; max |Gd/Gc - 1| over 0-{BAND:g} Hz on 2001 points; IIR rho = {args.rho}"
    )
    print(
        f"{'controller':<44} {'nb+1':>4} {'na':>3} {'max rel err':>12} {'vs BDM':>8} "
        f"{'time s':>7} {'iters':>6}  status"
    )
    for label, nbt, na, err, t, status, iters in rows:
        ratio = e_bdm / err if err > 0 else float("inf")
        print(
            f"{label:<44} {nbt:>4} {na:>3} {err:>12.4e} {ratio:>7.1f}x "
            f"{'-' if t is None else f'{t:.3f}':>7} {iters!s:>6}  {status}"
        )
    worst_time = max(r[4] for r in rows if r[4] is not None)
    best_fir = min(fir.values())
    print()
    print(
        f"fitted 5-tap FIR (minimax): {fir['minimax']:.4%} (target <= 0.5 %: "
        f"{'met' if fir['minimax'] <= 0.005 else 'MISSED'}), {e_bdm / best_fir:.1f} x better "
        f"than BDM (target >= 10 x: {'met' if e_bdm / best_fir >= 10 else 'MISSED'})"
    )
    print(f"best IIR with <= 5 coefficients: {best_iir[0]}: {best_iir[1]:.4%}")
    print(
        f"slowest fit: {worst_time:.3f} s (target < 2 s: {'met' if worst_time < 2 else 'MISSED'})"
    )
    print()
    for nb, na in ((3, 3), (4, 4)):
        start = time.process_time()
        ff = fit(Plant.builtin("avgA"), FS, iir=(nb, na), objective="minimax")
        info = ff.info_dict()
        print(
            f"avgA IIR ({nb},{na}) minimax: max rel err {info['max_rel_error']:.4e}, "
            f"{info['iterations']} iterations in {len(info['runs'])} runs, CPU "
            f"{time.process_time() - start:.2f} s, best start {info['start']}"
        )
        for run in info["runs"]:
            print(
                f"    {run['stage']} from {run['start']}: {run['status']}, "
                f"{run['iterations']} iterations, {run['time_s']:.3f} s"
            )
    start = time.process_time()
    try:
        fit(Plant.builtin("avgA"), FS, iir=(16, 16), grid=20000, objective="minimax")
    except FitError as exc:
        print(
            f"avgA IIR (16,16) minimax on 20000 points refused after "
            f"{time.process_time() - start:.3f} s CPU: {exc}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
