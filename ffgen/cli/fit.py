"""``ffgen fit``: FIR/IIR feedforward controllers fitted in the frequency domain (Eqs. 36-37).

Options come from the command line or from the ``[fit]`` table of a TOML design file (the
command line wins). See docs/fit.md.
"""

from __future__ import annotations

import numpy as np

from ffgen.analysis.precision import precision_report
from ffgen.cli.common import (
    auto_conflicts,
    controller_lines,
    emit,
    noise_model_from_args,
    noise_settings,
    precision_options,
)
from ffgen.config.described import fit_arguments, load_controller, load_spec
from ffgen.defaults import defaults
from ffgen.designers.selection import choose_design
from ffgen.errors import FitError
from ffgen.fit import fit
from ffgen.progress import show_progress


def fit_from_spec(spec):
    """The fitted controller of a design file's ``[fit]`` table (kept for library users:
    :func:`ffgen.config.described.load_controller` decides it for every command).

    Parameters
    ----------
    spec : DesignSpec
        Loaded settings with a ``[fit]`` table.
    """
    return load_controller(spec, fit={}).controller


def _cli_fit(args) -> dict:
    """The fit options given on the command line, as [fit] table fields (None: not given)."""
    return {
        "taps": args.taps,
        "iir": args.iir,
        "band": args.band,
        "grid": args.grid,
        "objective": args.objective,
        "delay_s": args.delay,
        "zoh": args.zoh,
        "frf": args.frf,
        "rho": args.rho,
        "noise_gain_max": args.noise_gain_max,
        "dc": False if args.no_dc else None,
        "plants": [p.strip() for p in args.plants.split(",") if p.strip()] if args.plants else None,
    }


def fit_options(args) -> dict:
    """Keyword arguments of :func:`ffgen.fit.fit` from MODEL/TOML and the command line.

    Parameters
    ----------
    args : argparse.Namespace
        The options of ``ffgen fit``.
    """
    if not args.model:  # --plants or --frf alone
        opts = fit_arguments(None, _cli_fit(args))
        fs = args.fs if args.fs is not None else defaults["ffgen.fs"]
        return {**opts, "plant": None, "fs": float(fs), "name": args.name}
    described = load_controller(
        args.model, design={"fs": args.fs, "name": args.name}, fit=_cli_fit(args)
    )
    spec = described.spec
    return {**described.fit, "plant": spec.plant, "fs": float(spec.fs), "name": spec.name}


def result_dict(ff) -> dict:
    """JSON result: the design plus the fit record's headline figures at the top level."""
    info = ff.info_dict()
    out = ff.to_dict(closed_forms=False)
    out.update(
        max_rel_error=info["max_rel_error"],
        rms_rel_error=info["rms_rel_error"],
        band=info["band_hz"],
        objective=info["objective"],
        solver_status=info["solver_status"],
        runs=info.get("runs", []),
    )
    if not ff.is_fir:
        out["poles"] = [[float(p.real), float(p.imag)] for p in np.roots(ff.a)]
    return out


def result_text(ff) -> str:
    info = ff.info_dict()
    lines = [
        f"{ff.name}: {ff.method} fit of the {info['target']}",
        f"  fs {ff.fs:g} Hz, band {info['band_hz'][0]:g}..{info['band_hz'][1]:g} Hz, "
        f"{info['grid_points']} points, objective {info['objective']}",
        f"  max |Gd/Gt - 1| = {info['max_rel_error']:.4g}, "
        f"rms = {info['rms_rel_error']:.4g}"
        + (
            f", per plant {', '.join(f'{v:.4g}' for v in info['max_rel_error_per_plant'])}"
            if len(info["plants"]) > 1
            else ""
        ),
        f"  DC gain {'unconstrained' if info['dc_gain'] is None else repr(info['dc_gain'])}"
        + (
            f", noise gain sqrt(sum b^2) = {info['noise_gain']:.6g}"
            if info["noise_gain"] is not None
            else ""
        )
        + (
            f", pole radius {info['pole_radius']:.6g} < rho {info['rho']:g}"
            if "rho" in info
            else ""
        ),
        f"  {info['solver']}: {info['solver_status']}, {info['iterations']} iterations, "
        f"{info['solve_time_s']:.3f} s",
    ]
    lines += [
        f"    run {r['stage']} from {r['start']}: {r['status']}, {r['iterations']} "
        f"iterations, {r['time_s']:.3f} s"
        for r in info.get("runs", ())
    ]
    lines += [f"  b[{i}] = {v!r}" for i, v in enumerate(ff.b)]
    lines += [f"  a[{i}] = {v!r}" for i, v in enumerate(ff.a)]
    return "\n".join(lines)


def run(args) -> int:
    if args.auto:
        return run_auto(args)
    auto_conflicts(args, auto=False, noise_needs_auto=False)
    if args.given is not None:
        raise FitError("--given is a setting of --auto here: add --auto")
    given = noise_settings(args)
    options = precision_options(given) if given else None  # checked before the fit runs
    opts = fit_options(args)
    ff = fit(opts.pop("plant"), opts.pop("fs"), progress=show_progress(args.format), **opts)
    data, text = result_dict(ff), result_text(ff)
    if options is not None:  # the fitted controller under the noise model given
        report = precision_report(ff, options)
        data["noise"] = report.to_dict()["noise"]
        text += "\n" + "\n".join(report.noise_lines())
    emit(data, text, args.format)
    return 0


_AUTO_CHOSEN = ("taps", "iir", "band", "grid", "objective", "delay", "zoh", "frf", "plants", "rho")


def run_auto(args) -> int:
    """``--auto``: the noise-aware fits (taps, band, noise bound; on x .. x^(N) with
    --given N) predicted under the noise model, the best one chosen."""
    auto_conflicts(args, auto=True, chosen=_AUTO_CHOSEN + ("noise_gain_max", "no_dc"))
    if not args.model:
        raise FitError("--auto needs MODEL (a plant or a design file)")
    spec = load_spec(args.model)
    fs = float(args.fs if args.fs is not None else spec.fs)
    noise = noise_model_from_args(args, fs, args.given)
    choice = choose_design(
        spec.plant,
        fs,
        noise,
        given=args.given,
        fits_only=True,
        **({"rms": args.trajectory_rms} if args.trajectory_rms else {}),
    )
    name = args.name or spec.name
    ctrl = choice.controller.with_name(name) if name else choice.controller
    data = {"auto": choice.to_dict(), "controller": ctrl.to_dict()} if args.format == "json" else {}
    lines = [f"Fit {ctrl.name}: {spec.plant.describe()}", choice.text(), ""]
    lines += controller_lines(ctrl)
    emit(data, "\n".join(lines), args.format)
    return 0
