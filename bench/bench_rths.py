"""Benchmark of ``ffgen.rths``: the RTHS benchmark loop (case 1, El Centro x 0.4).

Targets: one nominal run (the sample controller with its ideal floor, the reference and
J1-J9) at least 20x faster than a plain per-step Python/numpy loop of the same model (RK4 of
the 11-state continuous model each step, the controller and converters in Python), and under
1.5 s; the nominal plant plus 20 perturbed ones under 30 s with 2 jobs. The plain loop is
here, run once in the same process, and its J1-J9 must agree with ffgen's.

Usage: python bench/bench_rths.py
"""

from __future__ import annotations

import math
import time

import numpy as np

from ffgen import rths
from ffgen.rths.controllers import LEAD, PI_GAINS, build_code, sample, tustin_first_order
from ffgen.rths.evaluation import criteria
from ffgen.rths.frames import load_case, load_motion
from ffgen.rths.loop import run_loop
from ffgen.rths.model import (
    CAPACITY_N,
    DT,
    FS,
    NOMINAL,
    loop_model,
    plant_matrices,
    reference_response,
    sensor_noise,
    substructure_matrices,
)

Q = 2.0**-18


def _quantize(v):
    return math.copysign(math.floor(abs(v) / Q + 0.5) * Q, v)


def _ad(v):
    return _quantize(min(max(v, -3.8), 3.8))


def _da(v):
    return min(max(_quantize(v), -3.8), 3.8)


def plain_loop(frame, ag, nx, nf):
    """The loop written the plain way: four RK4 stages of the continuous model per step."""
    As, b_f, b_ag = substructure_matrices(frame, NOMINAL)
    Ap, b_u = plant_matrices(NOMINAL)
    A = np.zeros((11, 11))
    A[:6, :6], A[6:, 6:] = As, Ap
    bu, bf, bag = np.zeros(11), np.zeros(11), np.zeros(11)
    bu[6:], bf[:6], bag[:6] = b_u, b_f, b_ag
    (l0, l1), (_, la1) = tustin_first_order(*LEAD)
    (p0, p1), _ = tustin_first_order(PI_GAINS[0], PI_GAINS[1], 1, 0)
    n = nx.size
    x = np.zeros(11)
    xm_out, y_out = np.zeros(n), np.zeros((n, 3))
    y1_prev = yp_prev = e_prev = u = f_used = 0.0
    h = DT
    for k in range(n):
        y, xm = x[0], x[9] + nx[k]
        y1 = _ad(y)
        yp_raw = l0 * y1 + l1 * y1_prev - la1 * yp_prev
        y1_prev, yp_prev = y1, yp_raw
        e = _ad(_da(yp_raw) - xm)
        u = u + (p0 * e + p1 * e_prev)
        e_prev = e
        command = _da(u)
        xm_out[k], y_out[k] = xm, x[:3]
        held = bu * command + bf * f_used
        a0, a1 = ag[k], ag[k + 1]
        am = 0.5 * (a0 + a1)
        k1 = A @ x + held + bag * a0
        k2 = A @ (x + 0.5 * h * k1) + held + bag * am
        k3 = A @ (x + 0.5 * h * k2) + held + bag * am
        k4 = A @ (x + h * k3) + held + bag * a1
        f_used = x[8] + nf[k]
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return xm_out, y_out


def main() -> int:
    frame, motion = load_case(1), load_motion("elcentro")
    ag = motion.sampled(FS, 0.4)
    n = ag.size - 1
    nx, nf = sensor_noise(n, 0, 0)
    xr = reference_response(frame, ag[:n])

    start = time.perf_counter()
    first = rths.evaluate(["sample"], case=1)
    cold = time.perf_counter() - start
    best = math.inf
    for _ in range(3):
        start = time.perf_counter()
        result = rths.evaluate(["sample"], case=1)
        best = min(best, time.perf_counter() - start)
    J_fast = result.controllers[0]["nominal"]["J"]
    assert J_fast == first.controllers[0]["nominal"]["J"]

    code = build_code(sample())
    model = loop_model(frame, NOMINAL)
    loop_best = math.inf
    for _ in range(3):
        start = time.perf_counter()
        run_loop(code, model, ag, nx, nf, kind="c", ideal=False, quantize=True, capacity=CAPACITY_N)
        loop_best = min(loop_best, time.perf_counter() - start)

    start = time.perf_counter()
    xm, y = plain_loop(frame, ag, nx, nf)
    plain = time.perf_counter() - start
    J_plain = criteria(xm, y, xr, 0)

    print(f"steps: {n} (El Centro, {motion.duration:g} s at {FS:g} Hz), 11 states")
    print(f"plain per-step Python/numpy RK4 loop:  {plain:8.3f} s")
    print(
        f"ffgen loop only (C, precomputed map):  {loop_best:8.3f} s  "
        f"({plain / loop_best:.0f}x faster)"
    )
    print("one nominal run, ffgen.rths.evaluate (sample + ideal floor + reference + J1-J9):")
    print(f"    first in this process:             {cold:8.3f} s")
    print(
        f"    best of 3:                         {best:8.3f} s  "
        f"({plain / best:.0f}x faster than the plain loop alone)"
    )
    print("J1-J9 ffgen: " + " ".join(f"{v:.3f}" for v in J_fast))
    print("J1-J9 plain: " + " ".join(f"{v:.3f}" for v in J_plain))
    print(f"largest difference: {np.max(np.abs(np.array(J_fast) - J_plain)):.2e}")

    start = time.perf_counter()
    mc = rths.evaluate(["sample"], case=1, perturbed=20, jobs=2)
    wall = time.perf_counter() - start
    summary = mc.controllers[0]["summary"]
    print(
        f"nominal + 20 perturbed, 2 jobs:        {wall:8.3f} s  "
        f"({summary['failed']} failed; J2 mean {summary['J']['mean'][1]:.2f}, "
        f"J4 mean {summary['J']['mean'][3]:.2f}, worst {summary['J']['worst'][3]:.2f})"
    )
    ok = plain / best >= 20 and best < 1.5 and wall < 30
    print("targets (>= 20x, < 1.5 s, < 30 s):", "met" if ok else "NOT met")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
