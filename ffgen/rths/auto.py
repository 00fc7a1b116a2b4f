"""Choosing a controller for the benchmark loop from predictions: ``--controller auto``.

Every candidate (BDM designs of the inverse, derivative sources, noise-aware fits, each
without feedback and with a PI or LQG on the tracking error) is designed on the **nominal**
control plant and judged before any run, from

* the loop's input-noise model (:func:`loop_noise_model`): the 18-bit A/D on x (rounding
  error placed by the slopes of the reference response, :mod:`ffgen.analysis.input_noise`),
  on x' (the same), on x'' (plus the force sensor's noise, which reaches the floor
  acceleration through the unit-delayed force: |acc_f| sqrt(1.16e-3 fs) = 2.2e-3 m/s^2 per
  sample), the displacement sensor's noise, and the 18-bit D/A;
* the predicted J2 of a run (:func:`predict`): x_m - y = S (T - 1) y + S n_x + the input
  noise through the plant, with T = G sum_i G_i (j w)^i (the loop plant's exact sampled
  response G), S = 1/(1 + G C) the feedback's sensitivity (1 without), y the reference
  response of the frame, n_x the sensor noise;
* the checks: the command noise (RMS and peak with the signal's command) must leave the
  +-3.8 V D/A headroom, and the whole linear loop (substructure, held force, plant,
  controller) must be stable (:func:`ffgen.rths.linear.spectral_radius` below 1) on the
  nominal plant and on plants drawn from the benchmark's uncertainty (Table 2).

The choice minimizes the predicted J2 and J4 ratios (to the ideal transfer system's) on the
nominal plant plus their worst over the drawn plants (seeded apart from the evaluation's
plants); the report lists every candidate with its figures and why it was kept or dropped.
The predictions follow the loop closely: on cases 1 and 3 the J2 and J4 ratios of feedforward,
feedforward + PI and + LQG runs fall within 2.2 % and 5.5 % of the measured ones, nominal and
perturbed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ffgen.analysis.input_noise import (
    Converter,
    InputNoise,
    NoiseModel,
    signal_spectrum,
)
from ffgen.defaults import defaults
from ffgen.designers.lqg import design_lqg
from ffgen.designers.selection import bdm_candidates, fit_candidate, source_candidates
from ffgen.errors import FFGenError, RTHSError
from ffgen.lti import discrete_response
from ffgen.rths import controllers as ctl
from ffgen.rths.filters import companion_response
from ffgen.rths.linear import feedback_response, plant_response, spectral_radius
from ffgen.rths.loop import FULL_SCALE, STEPS_PER_UNIT
from ffgen.rths.model import (
    DISPLACEMENT_NOISE_POWER,
    FORCE_NOISE_POWER,
    FS,
    NOMINAL,
    control_plant,
    draw_parameters,
    loop_model,
    partition,
    reference_response,
)

__all__ = [
    "loop_noise_model",
    "Context",
    "context",
    "predict",
    "responses",
    "candidates",
    "table2_plants",
    "choose",
    "Choice",
    "CHECK_PLANTS",
    "HEADROOM",
]

CHECK_PLANTS = 8  # plants drawn from Table 2 to judge robustness (not the runs' plants)
HEADROOM = 0.8  # the command's peak (signal + 5 sigma of noise) within 80 % of 3.8 V
BINS = 8192


def loop_noise_model(frame, noise: bool = True, quantization: bool = True) -> NoiseModel:
    """The benchmark loop's converters and noises on x, x', x'' and the D/A.

    Parameters
    ----------
    frame : Frame
        The reference frame and the specimen floor.
    noise : bool
        The sensors' noise (the force sensor's reaches x'').
    quantization : bool
        18-bit rounding of the converters.
    """
    adc = (
        Converter(defaults["converter.bits"], FULL_SCALE, 1.0 / STEPS_PER_UNIT)
        if quantization
        else None
    )
    acc_f = abs(float(loop_model(frame, NOMINAL).acc[6]))
    force_rms = math.sqrt(FORCE_NOISE_POWER * FS) if noise else 0.0
    return NoiseModel(
        (InputNoise(0, adc), InputNoise(1, adc), InputNoise(2, adc, rms=acc_f * force_rms)),
        output=adc,
        fs=FS,
    )


@dataclass(frozen=True, eq=False)
class Context:
    """What predictions share: the reference response, spectra and sampled plants."""

    nu: np.ndarray
    sy: np.ndarray  # density of the reference response y (per unit nu)
    std_y: float
    peak_u_scale: float
    noise_spectra: dict  # derivative -> density of that input's noise
    da_var: float
    sensor_var: float
    plants: tuple  # Parameters: nominal first
    responses: tuple  # sampled plant response per plant on nu * FS
    force_var: float  # force sensor noise variance per sample (N^2)
    compliance: tuple  # per plant: h, the substructure's y per N at the floor
    hybrid: tuple  # per plant: h Z_e (Z_e: the specimen's N per m)
    frame: object
    trajectory: np.ndarray


def context(setup, check_plants: int = CHECK_PLANTS, seed: int = 0) -> Context:
    """The shared inputs of the predictions for a :class:`~ffgen.rths.runs.Setup`.

    Parameters
    ----------
    setup : Setup
        The run: frame, motion, intensity, noise and quantization.
    check_plants : int
        Plants drawn from Table 2 to judge robustness on.
    seed : int
        Seeds those plants (apart from the evaluation's).
    """
    ag = setup.motion.sampled(FS, setup.intensity)
    y = reference_response(setup.frame, ag[:-1])[:, setup.frame.floor - 1]
    model = loop_noise_model(setup.frame, setup.noise, setup.quantization)
    nu = (np.arange(BINS) + 0.5) / (2 * BINS)
    spectra = {}
    for item in model.inputs:
        sig = y
        for _ in range(item.derivative):
            sig = np.gradient(sig, 1.0 / FS)
        spectra[item.derivative] = item.spectrum(FS, sig, BINS).density
    rng = np.random.default_rng([seed, 7])  # apart from the evaluation's streams
    plants = (NOMINAL,) + tuple(
        p
        for p in (draw_parameters(rng) for _ in range(check_plants))
        if _partitions(setup.frame, p)
    )
    da = model.output.interval**2 / 12.0 if model.output is not None else 0.0
    h = tuple(_compliance(setup.frame, p, nu * FS) for p in plants)
    w = 2 * np.pi * nu * FS
    hz = tuple(c * (p.k_e + 1j * w * p.c_e - w**2 * p.m_e) for c, p in zip(h, plants))
    return Context(
        nu,
        signal_spectrum(y, BINS).density,
        float(np.std(y, ddof=1)),
        float(np.max(np.abs(y))),
        spectra,
        da,
        DISPLACEMENT_NOISE_POWER * FS if setup.noise else 0.0,
        plants,
        tuple(plant_response(p, nu * FS) for p in plants),
        FORCE_NOISE_POWER * FS if setup.noise else 0.0,
        h,
        hz,
        setup.frame,
        y,
    )


def _partitions(frame, params) -> bool:
    """Whether the frame minus this specimen is a valid substructure (a draw may not be)."""
    try:
        partition(frame, params)
    except RTHSError:
        return False
    return True


def _compliance(frame, params, f_hz):
    mn, kn, cn = partition(frame, params)
    i = frame.floor - 1
    w = 2 * np.pi * np.asarray(f_hz, float)
    dyn = kn[None] - (w**2)[:, None, None] * mn[None] + 1j * w[:, None, None] * cn[None]
    return np.linalg.inv(dyn)[:, i, i]


def _var(density, response=1.0) -> float:
    """Variance of a noise of one-sided ``density`` on [0, 1/2] through ``response``."""
    return 0.5 * float(np.mean(np.abs(response) ** 2 * density))


def _white(variance, response) -> float:
    return variance * float(np.mean(np.abs(response) ** 2))


def responses(ctrl, ctx: Context) -> tuple:
    """The controller's own responses on the context's grid (the same for every plant):
    ((derivative, G_i), ...), the feedback C on e = x_d - x_m and, for the sample
    controller, its lead.

    Parameters
    ----------
    ctrl : Controller
        A loop controller (:mod:`ffgen.rths.kinds`).
    ctx : Context
        The predictions' grid and shared inputs (:func:`context`).
    """
    nu = ctx.nu
    parts = ctrl.feedforward_parts()
    gi = tuple((k, discrete_response(b, a, nu, 1.0)) for k, b, a in parts)
    pre = ctrl.prefilter()
    lead = companion_response(pre, nu * FS) if pre is not None else None
    return gi, feedback_response(ctrl, nu * FS), lead


def predict(ctrl, ctx: Context, index: int = 0, own=None) -> dict:
    """Predicted figures of one run of ``ctrl`` on plant ``ctx.plants[index]``.

    With T_cl = x_e / y the closed transfer system (T = G sum_i G_i (j w)^i the feedforward's,
    C the feedback, T_cl = (T + G C) / (1 + G C)) and the specimen force fed back 1.5 samples
    late (held one sample, then over the next step), the substructure moves
    y = x_r (1 + h Z_e) / (1 + h Z_e T_cl e^{-1.5 j w dt}); the errors are
    x_m - y = (T_cl - 1) y + S n_x + noise and x_m - x_r = T_cl y - x_r + S n_x + noise.

    Parameters
    ----------
    ctrl : Controller
        A loop controller (:mod:`ffgen.rths.kinds`).
    ctx : Context
        The predictions' shared inputs (:func:`context`).
    index : int
        The plant ``ctx.plants[index]`` (0: nominal).
    own : tuple, optional
        The controller's :func:`responses`, when already computed.
    """
    nu, f = ctx.nu, ctx.nu * FS
    params = ctx.plants[index]
    g = ctx.responses[index]
    gi, fb, lead = own if own is not None else responses(ctrl, ctx)
    t = g * sum((r * (2j * np.pi * f) ** k for k, r in gi), np.zeros(nu.shape, complex))
    gc = g * fb
    s = 1.0 / (1.0 + gc)
    if lead is not None:  # u = C (lead y - x_m): the lead is the reference
        t = gc * (lead - 1.0)
    t_cl = (t + gc) * s
    hz = ctx.hybrid[index]
    delay = np.exp(-1.5j * np.pi * 2 * nu)  # the force: held one sample, then over the step
    y_of_r = (1 + hz) / (1 + hz * t_cl * delay)
    force = -ctx.compliance[index] * delay  # force sensor noise -> y, before the loop closes
    y_of_f = force / (1 + hz * t_cl * delay)
    noise2 = (
        sum(_var(ctx.noise_spectra[k], s * g * r) for k, r in gi)
        + _white(ctx.sensor_var, s)
        + _white(ctx.da_var, s * g)
    )
    e2 = _var(ctx.sy, (t_cl - 1) * y_of_r) + _white(ctx.force_var, (t_cl - 1) * y_of_f) + noise2
    e4 = _var(ctx.sy, t_cl * y_of_r - 1) + _white(ctx.force_var, t_cl * y_of_f) + noise2
    ideal_delay = (1 + hz) / (1 + hz * delay)
    i2 = ctx.sensor_var
    i4 = (
        _var(ctx.sy, ideal_delay - 1)
        + _white(ctx.force_var, force / (1 + hz * delay))
        + ctx.sensor_var
    )
    cmd_var = sum(_var(ctx.noise_spectra[k], r) for k, r in gi)
    band = f <= 20.0
    scale = 100.0 / ctx.std_y  # J4: relative to the reference
    scale2 = 100.0 / math.sqrt(_var(ctx.sy, y_of_r))  # J2: relative to y itself
    ideal2 = 100.0 / math.sqrt(_var(ctx.sy, ideal_delay))
    return {
        "J2": math.sqrt(e2) * scale2,
        "J4": math.sqrt(e4) * scale,
        "J2_ideal": math.sqrt(i2) * ideal2,
        "J4_ideal": math.sqrt(i4) * scale,
        "J2_ratio": math.sqrt(e2 / i2) * scale2 / ideal2 if i2 else None,
        "J4_ratio": math.sqrt(e4 / i4),
        "command_noise_rms": math.sqrt(cmd_var + ctx.da_var),
        "in_band_error": float(np.max(np.abs(t[band] - 1))) if gi else None,
        "radius": spectral_radius(ctrl, ctx.frame, params),
    }


@dataclass(frozen=True)
class Candidate:
    """A controller to judge: its label, how it was made, and the controller."""

    label: str
    recipe: str
    controller: object


def _fits(plant):
    q = 1.0 / STEPS_PER_UNIT / math.sqrt(12.0)
    out = []
    for taps, band, noise in (
        (4, 6.0, 0.3),
        (6, 8.0, 0.3),
        (6, 8.0, 1.0),
        (8, 10.0, 0.3),
        (12, 15.0, 0.3),
        (16, 20.0, 0.3),
    ):
        label = f"fir{taps}_b{band:g}_n{noise:g}"
        recipe = (
            f"fit_regularized(taps={taps}, band=(0, {band:g}), zoh=True, "
            f"noise_rms=q/sqrt(12), noise_max={noise:g})"
        )
        out.append(
            fit_candidate(
                plant, FS, label, recipe, taps=taps, band=(0.0, band), noise_rms=q, noise_max=noise
            )
        )
    return out


def table2_plants(n: int, seed: int = 0) -> list:
    """``n`` control plants drawn from the benchmark's uncertainty (Table 2), for a robust fit
    (``fit_regularized(..., plants=table2_plants(8))``); seeded apart from the runs' plants.

    Parameters
    ----------
    n : int
        Number of plants.
    seed : int
        Seeds the draws (apart from the runs' plants).
    """
    rng = np.random.default_rng([seed, 8])
    return [control_plant(draw_parameters(rng), name=f"table2_{i}") for i in range(n)]


def candidates(plant=None) -> list:
    """The feedforward candidates: (label, recipe, factory) designed on ``plant``.

    Parameters
    ----------
    plant : Plant, optional
        The design model (default: the nominal control plant).
    """
    plant = plant if plant is not None else control_plant()
    out = bdm_candidates(plant, FS, (1, 2, 3))
    out += source_candidates(plant, FS, ((1, 2), (2, 1), (2, 2), (2, 3)), lead="1/2")
    out += _fits(plant)
    return out


@dataclass
class Choice:
    """The chosen controller and the table of every candidate."""

    controller: object
    rows: list
    check_plants: int = CHECK_PLANTS

    def text(self) -> str:
        cols = [
            "candidate",
            "J2/J2i",
            "J4/J4i",
            "worst J2/J2i",
            "worst J4/J4i",
            "score",
            "cmd noise V",
            "err 0-20 Hz",
            "radius",
            "verdict",
        ]
        table = [
            [
                r["label"],
                _f(r.get("J2_ratio")),
                _f(r.get("J4_ratio")),
                _f(r.get("worst_J2_ratio")),
                _f(r.get("worst_J4_ratio")),
                _f(r.get("score")),
                _f(r.get("command_noise_rms"), 4),
                _e(r.get("in_band_error")),
                _f(r.get("worst_radius"), 6),
                r["verdict"],
            ]
            for r in self.rows
        ]
        widths = [max(len(str(x[i])) for x in table + [cols]) for i in range(len(cols))]
        line = lambda r: "  ".join(str(v).ljust(w) for v, w in zip(r, widths)).rstrip()  # noqa
        head = (
            "auto: candidates designed on the nominal plant; J2 and J4 predicted with the "
            f"loop's noise model on it and on {self.check_plants} plants drawn from Table 2"
        )
        return "\n".join([head, line(cols)] + [line(r) for r in table])

    def to_dict(self) -> dict:
        return {"chosen": self.controller.label, "candidates": self.rows}


def _f(v, d=2):
    return "-" if v is None else f"{v:.{d}f}"


def _e(v):
    return "-" if v is None else f"{v:.1e}"


def choose(
    setup, *, check_plants: int = CHECK_PLANTS, feedbacks=(None, "pi", "lqg"), seed: int = 0
) -> Choice:
    """Design the candidates on the nominal plant, predict, check and pick the best.

    The score is the sum of the predicted J2 and J4 ratios (to the ideal transfer system's)
    on the nominal plant plus the worst of that sum over ``check_plants`` plants drawn from
    Table 2; a candidate is dropped when the loop is unstable on any of them or when its
    command (signal peak + 5 sigma of noise) leaves no D/A headroom.

    Parameters
    ----------
    setup : Setup
        The run the candidates are judged for.
    check_plants : int
        Plants drawn from Table 2 to judge robustness on.
    feedbacks : sequence of {None, "pi", "lqg"}
        The feedbacks each candidate is tried with.
    seed : int
        Seeds the check plants.
    """
    ctx = context(setup, check_plants, seed)
    plant = control_plant()
    lqg = design_lqg(plant, FS, name="rths_lqg") if "lqg" in feedbacks else None
    rows, best, fb_cache = [], None, {}
    for label, recipe, make in candidates(plant):
        try:
            ff = make()
        except FFGenError as exc:
            rows.append({"label": label, "recipe": recipe, "verdict": f"not designed: {exc}"})
            continue
        for fb in feedbacks:
            name = label + (f"+{fb}" if fb else "")
            ctrl = ctl.feedforward(ff, fb, label=name, lqg=lqg if fb == "lqg" else None)
            row = _judge(ctrl, ctx, name, recipe, fb_cache)
            rows.append(row)
            if row["verdict"] == "ok" and (best is None or row["score"] < best[0]):
                best = (row["score"], ctrl, row)
    if best is None:
        raise RTHSError("auto: no candidate passed the checks (see the candidates)")
    best[2]["verdict"] = "chosen"
    return Choice(replace(best[1], label=f"auto:{best[1].label}"), rows, check_plants)


def _judge(ctrl, ctx, name, recipe, fb_cache) -> dict:
    key = (ctrl.feedback, ctrl.pi_gains)
    if key not in fb_cache:
        fb_cache[key] = feedback_response(ctrl, ctx.nu * FS)
    gi = responses(replace(ctrl, feedback=None), ctx)[0]
    own = (gi, fb_cache[key], None)
    preds = [predict(ctrl, ctx, i, own) for i in range(len(ctx.plants))]
    nom, rest = preds[0], preds[1:] or preds[:1]
    radius = max(p["radius"] for p in preds)
    peak = ctx.peak_u_scale * 1.1 + 5 * nom["command_noise_rms"]
    row = {
        "label": name,
        "recipe": recipe,
        "J2": nom["J2"],
        "J4": nom["J4"],
        "J2_ratio": nom["J2_ratio"],
        "J4_ratio": nom["J4_ratio"],
        "worst_J2_ratio": max(p["J2_ratio"] for p in rest),
        "worst_J4_ratio": max(p["J4_ratio"] for p in rest),
        "command_noise_rms": nom["command_noise_rms"],
        "in_band_error": nom["in_band_error"],
        "worst_radius": radius,
        "score": nom["J2_ratio"]
        + nom["J4_ratio"]
        + max(p["J2_ratio"] + p["J4_ratio"] for p in rest),
    }
    if radius >= 1.0:
        row["verdict"] = f"dropped: loop unstable (spectral radius {radius:.6f})"
    elif peak > HEADROOM * FULL_SCALE:
        row["verdict"] = (
            f"dropped: command noise {nom['command_noise_rms']:.3g} V RMS leaves "
            f"no D/A headroom (+-{FULL_SCALE:g} V)"
        )
    else:
        row["verdict"] = "ok"
    return row
