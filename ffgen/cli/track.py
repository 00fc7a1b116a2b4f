"""ffgen track MODEL|DESIGN.toml [design options] --plant PLANT [--reference FILE | --blwn ...]:
a virtual tracking test of the design against a plant, with RTHS metrics.

``--adaptive`` runs the adaptive feedforward of the same model instead
(:func:`ffgen.designers.adaptive.design_adaptive`, tuned by the options of
:mod:`ffgen.cli.adaptive_options`) and adds theta at the end, its updates and clipped samples
and a convergence time (:func:`ffgen.analysis.metrics.convergence_time`) to the report."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ffgen.analysis.current_pulse import check_pulse
from ffgen.analysis.freqeval import error_band, figures_of_merit, frequency_grid
from ffgen.analysis.metrics import (
    CONVERGENCE_MARGIN,
    CONVERGENCE_WINDOW_S,
    convergence_time,
    tracking_metrics,
)
from ffgen.analysis.plant_sampling import sampled_freqresp
from ffgen.analysis.signals import (
    blwn,
    read_reference,
    rest_problem,
    taper,
)
from ffgen.analysis.simulate import simulate_tracking, write_run
from ffgen.cli.adaptive_options import (
    adaptive_from_args,
    adaptive_kwargs,
)
from ffgen.cli.common import (
    described_from_args,
    emit,
)
from ffgen.config.schema import BlwnTable, TrackTable
from ffgen.defaults import defaults
from ffgen.derive.plant import as_plant
from ffgen.designers.lqg import design_lqg
from ffgen.errors import EvaluationError
from ffgen.files.atomic import check_output
from ffgen.plotting import PlotOptions, adaptive_figure, save_figure
from ffgen.progress import show_progress


def run(args) -> int:
    described = described_from_args(args)
    spec = described.spec
    if spec.given is not None:
        raise EvaluationError(
            "track simulates a controller on the desired displacement alone; a design on "
            "derivative sources (--given) runs in the RTHS loop: ffgen rths --controller"
        )
    track = spec.track or TrackTable()
    feedback_name = "lqg" if args.lqg else (args.feedback or track.feedback or "none")
    use_ff = not args.no_feedforward and track.feedforward is not False
    if args.adaptive:
        if feedback_name != "none":
            raise EvaluationError("--adaptive runs without feedback: drop --lqg/--feedback")
        if not use_ff:
            raise EvaluationError("--adaptive is a feedforward: drop --no-feedforward")
        ff = adaptive_from_args(args, spec)
    else:
        if adaptive_kwargs(args):
            raise EvaluationError("the adaptive tuning options need --adaptive")
        ff = described.controller  # the design, or the fit of a [fit] table
    fs = ff.fs
    plant = (
        as_plant(args.plant)
        if args.plant is not None
        else (as_plant(track.plant) if track.plant is not None else spec.plant)
    )
    hold = args.hold or track.hold or "zoh"
    initial = args.initial or track.initial or "rest"
    pulse = _pulse(args.pulse, track.pulse, fs)
    noise = args.noise if args.noise is not None else (track.noise or 0.0)
    if not (math.isfinite(noise) and noise >= 0):
        raise EvaluationError(f"--noise must be a finite number >= 0, got {noise!r}")
    reference, ref_info, band = _reference(args, track, fs, initial)
    feedback = design_lqg(ff.plant or spec.plant, fs) if feedback_name == "lqg" else None
    if args.save:
        save_path = _check_save(args.save)
        check_output(save_path, force=args.force, inputs=_inputs(args), error=EvaluationError)
    if args.plot:
        plot_options = PlotOptions.for_path(args.plot)
        if not Path(args.plot).parent.is_dir():
            raise EvaluationError(f"--plot: folder {str(Path(args.plot).parent)!r} does not exist")
        check_output(args.plot, force=args.force, inputs=_inputs(args), error=EvaluationError)
    if args.save and args.plot and Path(args.save).resolve() == Path(args.plot).resolve():
        raise EvaluationError("--save and --plot name the same file")

    run_ = simulate_tracking(
        ff if use_ff else None,
        plant,
        reference,
        fs,
        hold=hold,
        pulse=pulse,
        feedback=feedback,
        noise_std=noise,
        initial=initial,
        progress=show_progress(args.format),
    )
    metrics = tracking_metrics(run_.desired, run_.measured, fs, fei_exponent=args.fei_exponent)
    freq_band = args.band or band or defaults["evaluation.band_hz"]
    data = {
        "design": ff.name,
        "method": ff.method if use_ff else "none",
        "fs": fs,
        "plant": plant.name,
        "plant_model": plant.to_string(),
        "hold": hold,
        "pulse": run_.info.get("pulse"),
        "feedback": feedback_name,
        "noise_std": noise,
        "initial": initial,
        "reference": ref_info,
    }
    data.update(metrics)
    adaptive = run_.theta is not None
    # the adaptive controller has no fixed frequency response
    data["frequency"] = (
        None if adaptive else _frequency(ff if use_ff else None, plant, hold, freq_band)
    )
    if adaptive:
        data["adaptive"] = _adaptive_data(ff, run_, pulse)
    if args.save:
        write_run(save_path, run_)
    if args.plot:
        fig = adaptive_figure(
            run_.t, run_.error, run_.desired, run_.theta, ff.theta0 if adaptive else None
        )
        save_figure(fig, args.plot, plot_options)
    emit(data, _text(data), args.format)
    return 0


# -- the adaptive feedforward -----------------------------------------------------------------
def _adaptive_data(adf, run_, pulse) -> dict:
    # with a pulse, a window of two periods holds both plants and four switches
    window = max(2.0 / pulse[1], CONVERGENCE_WINDOW_S) if pulse else CONVERGENCE_WINDOW_S
    t_c, final = convergence_time(run_.error, run_.desired, run_.fs, window)
    end = [float(v) for v in run_.theta[-1]]
    return {
        "law": adf.law,
        "theta0": list(adf.theta0),
        "theta_end": end,
        "theta_ratio": [t / t0 for t, t0 in zip(end, adf.theta0)],
        "updates": run_.info["adaptive"]["updates"],
        "clipped": run_.info["adaptive"]["clipped"],
        "convergence_window_s": window,
        "convergence_s": t_c,
        "final_level_percent": final,
    }


# -- pieces -----------------------------------------------------------------------------------
def _float(value, what) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise EvaluationError(f"{what}: {value!r} is not a number") from None
    if not math.isfinite(out):
        raise EvaluationError(f"{what}: {value!r} is not finite")
    return out


def _pulse(text, table, fs):
    """(plant, Hz, duty) of --pulse PLANT2,HZ,DUTY or the [track] pulse table, checked."""
    if text is not None:
        parts = text.rsplit(",", 2)
        if len(parts) != 3:
            raise EvaluationError(f"--pulse {text!r}: expected PLANT2,HZ,DUTY (e.g. 2.5A,0.5,0.5)")
        model, hz, duty = parts
    elif table is not None:
        model, hz, duty = table.plant, table.hz, table.duty
    else:
        return None
    pulse = (as_plant(model.strip()), _float(hz, "pulse frequency"), _float(duty, "pulse duty"))
    return check_pulse(pulse, fs)


def _default_blwn():
    """(band, RMS, seconds, seed 0) of the default BLWN, from the defaults table."""
    band = tuple(defaults["reference.band_hz"])
    return band, defaults["reference.rms_m"], defaults["reference.seconds"], 0


def _parse_blwn(text):
    (lo, hi), rms, seconds, seed = _default_blwn()
    if text is None:
        return (lo, hi), rms, seconds, seed
    parts = [s.strip() for s in str(text).split(",")]
    if not 1 <= len(parts) <= 4 or not parts[0]:
        raise EvaluationError(
            f"--blwn {text!r}: expected BAND,RMS,SECONDS,SEED (e.g. 0-5,0.000254,60,0)"
        )
    band = parts[0].split("-")
    if len(band) == 1:
        lo, hi = 0.0, _float(band[0], "BLWN band")
    elif len(band) == 2:
        lo, hi = _float(band[0], "BLWN band"), _float(band[1], "BLWN band")
    else:
        raise EvaluationError(f"BLWN band {parts[0]!r}: expected HIGH or LOW-HIGH in Hz")
    if len(parts) > 1 and parts[1]:
        rms = _float(parts[1], "BLWN RMS")
    if len(parts) > 2 and parts[2]:
        seconds = _float(parts[2], "BLWN duration")
    if len(parts) > 3 and parts[3]:
        try:
            seed = int(parts[3])
        except ValueError:
            raise EvaluationError(f"BLWN seed {parts[3]!r} is not an integer") from None
    return (lo, hi), rms, seconds, seed


def _blwn_from_table(table: str | BlwnTable):
    if isinstance(table, str):
        return _parse_blwn(table)
    (lo, hi), rms, seconds, seed = _default_blwn()
    if table.band is not None:
        band = (0.0, table.band) if isinstance(table.band, float) else table.band
        if len(band) != 2:
            raise EvaluationError("[track] blwn band must be [low, high] in Hz")
        lo, hi = band
    return (
        (lo, hi),
        table.rms if table.rms is not None else rms,
        table.seconds if table.seconds is not None else seconds,
        table.seed if table.seed is not None else seed,
    )


def _reference(args, track, fs, initial):
    """(signal, description, band in Hz or None)."""
    path = args.reference
    if path is None and args.blwn is None:
        path = track.reference
    if path is not None:
        x = read_reference(path)
        info = {"file": str(path), "samples": int(x.size)}
        taper_s = args.taper if args.taper is not None else track.taper
        if taper_s is not None:
            taper_s = _float(taper_s, "taper")
            if taper_s < 0:
                raise EvaluationError("--taper must be >= 0 seconds")
            x = taper(x, fs, taper_s, ends="start")
            info["taper_s"] = taper_s
        problem = rest_problem(x, fs)
        if problem and initial != "steady":
            if not args.start_as_is:
                raise EvaluationError(
                    f"{path}: {problem}; use --taper SECONDS to ramp it in, "
                    "--init steady to start in equilibrium at its first value, "
                    "or --start-as-is to run it anyway"
                )
            print(
                f"ffgen: warning: {path}: {problem}; the derivative terms spike at t = 0",
                file=sys.stderr,
            )
        return x, info, None
    if args.taper is not None:
        raise EvaluationError("--taper applies to --reference files (BLWN is tapered already)")
    if args.blwn is not None:
        (lo, hi), rms, seconds, seed = _parse_blwn(args.blwn)
    elif track.blwn is not None:
        (lo, hi), rms, seconds, seed = _blwn_from_table(track.blwn)
    else:
        (lo, hi), rms, seconds, seed = _parse_blwn(None)
    x = blwn((lo, hi), rms, seconds, seed, fs)
    info = {
        "blwn": {"band_hz": [lo, hi], "rms_m": rms, "seconds": seconds, "seed": seed},
        "samples": int(x.size),
    }
    return x, info, hi


def _frequency(ff, plant, hold, band):
    """Loop figures of merit (controller x sampled plant vs 1) over 0-band Hz."""
    if not (math.isfinite(band) and band > 0):
        raise EvaluationError(f"--band must be a positive frequency, got {band!r}")
    fs = ff.fs if ff is not None else None
    if fs is None:
        return None
    f = frequency_grid(error_band(band, fs), 400)
    h = ff.freqresp(f) * sampled_freqresp(plant, fs, f, hold)
    return {"loop": figures_of_merit(f, np.asarray(h), 1.0)}


def _inputs(args) -> list:
    """The files this command reads (an output must not replace them); :func:`check_output`
    compares them with os.path.samefile, so a model expression that names no file is harmless."""
    return [p for p in (args.model, getattr(args, "reference", None)) if p]


def _check_save(path):
    path = Path(path)
    if path.suffix.lower() not in (".csv", ".npz"):
        raise EvaluationError(f"--save {str(path)!r}: use a .csv or .npz file name")
    if not path.parent.is_dir():
        raise EvaluationError(f"--save: folder {str(path.parent)!r} does not exist")
    return path


def _text(d) -> str:
    ref = d["reference"]
    source = (
        f"BLWN {ref['blwn']['band_hz'][0]:g}-{ref['blwn']['band_hz'][1]:g} Hz, "
        f"{1000 * ref['blwn']['rms_m']:g} mm RMS, {ref['blwn']['seconds']:g} s, "
        f"seed {ref['blwn']['seed']}"
        if "blwn" in ref
        else f"file {ref['file']}"
    )
    pulse = d["pulse"]
    specimen = d["plant"] + (
        f" / {pulse['plant']} pulse at {pulse['freq_hz']:g} Hz, {100 * pulse['duty']:g}% duty"
        if pulse
        else ""
    )
    lines = [
        f"Tracking {d['design'] if d['method'] != 'none' else 'without feedforward'} "
        f"on {specimen} ({d['hold']} hold, fs = {d['fs']:g} Hz"
        + (f", feedback {d['feedback']}" if d["feedback"] != "none" else "")
        + (f", noise {d['noise_std']:g} m" if d["noise_std"] else "")
        + ")",
        f"Reference: {source}",
        f"RMS error (Eq. 41)     {d['rms_error_percent']:10.4f} %",
        f"Peak error             {d['peak_error_percent']:10.4f} %",
        f"J1 delay               {d['J1_ms']:10.4f} ms (interpolated {d['J1_interp_ms']:.4f} ms)",
        f"J2 normalised RMS      {d['J2_percent']:10.4f} %",
        f"J3 normalised peak     {d['J3_percent']:10.4f} %",
        f"Tracking indicator TI  {d['TI_m2']:10.4g} m^2",
        f"FEI amplitude          {d['fei_amplitude']:10.6f}",
        f"FEI delay              {d['fei_delay_ms']:10.4f} ms (f_eq {d['fei_f_eq_hz']:.3g} Hz)",
    ]
    adapt = d.get("adaptive")
    if adapt:
        conv = adapt["convergence_s"]
        lines += [
            "Adaptive ("
            + adapt["law"]
            + "): theta/theta0 at the end ["
            + ", ".join(f"{r:.3f}" for r in adapt["theta_ratio"])
            + "]",
            f"Updates {adapt['updates']}, clipped samples {adapt['clipped']}",
            "Convergence            "
            + (f"{conv:10.2f} s" if conv is not None else "       n/a")
            + f" (windows of {adapt['convergence_window_s']:g} s within "
            f"{CONVERGENCE_MARGIN:g} x the final level {adapt['final_level_percent']:.4f} %)",
        ]
    freq = d.get("frequency")
    if freq:
        loop = freq["loop"]
        lines.append(
            f"Loop vs 1 over {loop['band_hz'][0]:.3g}-{loop['band_hz'][1]:.3g} Hz: "
            f"magnitude error {100 * loop['max_mag_error']:.3g}%, phase error "
            f"{loop['max_phase_error_deg']:.3g} deg, time-lag error "
            f"{loop['max_lag_error_ms']:.3g} ms"
        )
    return "\n".join(lines)
