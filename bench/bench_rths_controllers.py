"""Controllers for the noisy, quantized RTHS benchmark loop: targets and predictions.

For each ground motion (El Centro, Kobe, Morgan Hill, x 0.4) and case 1-4: the benchmark's
sample controller, the ideal transfer system and ``auto`` (ffgen.rths.auto: candidates
designed on the nominal plant, chosen from predicted J2 and J4), on the nominal plant plus
20 perturbed plants of Table 2, noise and 18-bit quantization on.

Targets (El Centro, every case): nominal J2 <= 1.2 x J2_ideal, J4 <= 1.3 x J4_ideal,
J1 <= 0.5 ms; over the 20 perturbed plants worst J2 <= 1.5 x J2_ideal and no failed run.
Kobe and Morgan Hill are reported the same way.

Then, on case 1, what the input-noise model predicts against what the loop measures: the
command noise of feedforward-only controllers (slope model on the reference response) and the
J2/J4 ratios the chooser predicts.

Usage: python bench/bench_rths_controllers.py [--jobs 2] [--perturbed 20]
       [--motions elcentro,kobe,morgan] [--cases 1,2,3,4]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from ffgen import rths
from ffgen.analysis.input_noise import controller_parts, predict
from ffgen.derive.sources import design_sources
from ffgen.fit.regularized import fit_regularized
from ffgen.rths import auto
from ffgen.rths.benchmark import make_setup

FS = 4096.0
TARGETS = {"J2": 1.2, "J4": 1.3, "J1": 0.5, "worst_J2": 1.5}


def _row(label, entry, perturbed):
    nom, summ = entry["nominal"], entry["summary"]
    j = nom["J"] or [math.nan] * 9
    worst2 = summ["J2_ratio"]["worst"] if perturbed and summ["J2_ratio"] else math.nan
    worst4 = summ["J4_ratio"]["worst"] if perturbed and summ["J4_ratio"] else math.nan
    peak = summ["peak_force_N"]["worst"] if summ["peak_force_N"] else math.nan
    return (
        f"{label:<22} {j[0]:5.1f} {j[1]:7.2f} {j[3]:7.2f} {nom['J2_ratio'] or math.nan:7.2f}"
        f" {nom['J4_ratio'] or math.nan:7.2f} {worst2:8.2f} {worst4:8.2f}"
        f" {summ['failed']:>3}/{summ['runs']:<3} {peak:8.0f}"
    )


def _check(entry, perturbed):
    nom, summ = entry["nominal"], entry["summary"]
    ok = (
        nom["J"] is not None
        and nom["J2_ratio"] <= TARGETS["J2"]
        and nom["J4_ratio"] <= TARGETS["J4"]
        and nom["J"][0] <= TARGETS["J1"]
        and summ["failed"] == 0
    )
    if perturbed:
        ok = ok and summ["J2_ratio"]["worst"] <= TARGETS["worst_J2"]
    return ok


def targets(motions, cases, perturbed, jobs):
    print(
        "controller              J1 ms    J2 %    J4 %  J2/J2i  J4/J4i  worst J2r worst J4r"
        "  failed  peak F N   (nominal; worst over nominal + perturbed)"
    )
    verdicts = {}
    for motion in motions:
        for case in cases:
            started = time.perf_counter()
            choice = auto.choose(make_setup(case=case, motion=motion))
            chose = time.perf_counter() - started
            chosen = next(r for r in choice.rows if r["verdict"] == "chosen")
            result = rths.evaluate(
                ["sample", "ideal", choice.controller],
                case=case,
                motion=motion,
                perturbed=perturbed,
                jobs=jobs,
            )
            print(
                f"-- {motion}, case {case} (chooser {chose:.1f} s, predicted J2/J2i "
                f"{chosen['J2_ratio']:.2f}, J4/J4i {chosen['J4_ratio']:.2f}, worst J2/J2i "
                f"{chosen['worst_J2_ratio']:.2f})"
            )
            for entry in result.controllers:
                print(_row(entry["controller"], entry, perturbed))
            ideal_failed = result.controllers[1]["summary"]["failed"]
            verdicts[(motion, case)] = (_check(result.controllers[2], perturbed), ideal_failed)
    return verdicts


def predictions():
    """Predicted against measured: command noise (feedforward only) and J2/J4 ratios."""
    plant = rths.control_plant()
    q = 2.0**-18 / math.sqrt(12.0)
    ffs = [
        fit_regularized(
            plant,
            FS,
            taps=6,
            band=(0.0, 8.0),
            noise_rms=q,
            noise_max=m,
            name=f"fir6_n{str(m).replace('.', 'p')}",
        )
        for m in (0.05, 0.3)
    ]
    ffs.append(
        fit_regularized(
            plant, FS, taps=16, band=(0.0, 20.0), noise_rms=q, noise_max=0.3, name="fir16"
        )
    )
    ffs.append(design_sources(plant, FS, given=2, accuracy=2, lead="1/2", name="src2"))
    ctrls = [rths.feedforward(ff, fb) for ff in ffs for fb in (None, "pi")]
    setup = make_setup(case=1)
    ctx = auto.context(setup, check_plants=0)
    model = auto.loop_noise_model(setup.frame, noise=False)  # rounding only: measurable
    result = rths.evaluate(["ideal"] + ctrls, case=1)
    print("\ncase 1, El Centro: predicted (p) against measured (m)")
    print("controller      cmd noise V p    m         J2/J2i p   m     J4/J4i p   m")
    for ctrl in ctrls:
        entry = next(c for c in result.controllers if c["controller"] == ctrl.label)
        got = auto.predict(ctrl, ctx)
        noise_p = noise_m = math.nan
        if ctrl.feedback is None:
            tr = result.traces[ctrl.label]
            sig = {0: tr["y"][:, 0], 1: tr["va"][:, 0], 2: tr["va"][:, 1]}
            ideal = sum(
                np.convolve(sig[k], b)[: tr["u"].size]
                for k, b, _ in controller_parts(ctrl.feedforward)
            )
            noise_m = float(np.std(tr["u"] - ideal))
            noise_p = predict(ctrl.feedforward, model, trajectory=ctx.trajectory).command_noise_rms
        nom = entry["nominal"]
        print(
            f"{ctrl.label:<14} {noise_p:10.3g} {noise_m:10.3g}   {got['J2_ratio']:7.3f} "
            f"{nom['J2_ratio']:6.3f}   {got['J4_ratio']:7.3f} {nom['J4_ratio']:6.3f}"
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--perturbed", type=int, default=20)
    parser.add_argument("--motions", default="elcentro,kobe,morgan")
    parser.add_argument("--cases", default="1,2,3,4")
    args = parser.parse_args()
    started = time.perf_counter()
    verdicts = targets(
        args.motions.split(","), [int(c) for c in args.cases.split(",")], args.perturbed, args.jobs
    )
    predictions()
    print(f"\ntotal {time.perf_counter() - started:.1f} s")
    for (motion, case), (ok, ideal_failed) in verdicts.items():
        if motion == "elcentro" or not ok:
            why = (
                f" (the ideal transfer system fails {ideal_failed} of the same runs: the "
                "specimen force the motion needs exceeds the actuator's 8900 N)"
                if ideal_failed
                else ""
            )
            print(f"targets {motion} case {case}: {'met' if ok else 'MISSED'}{why}")


if __name__ == "__main__":
    main()
