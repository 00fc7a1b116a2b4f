"""Choosing a feedforward from predictions: ``ffgen design --auto`` and ``ffgen fit --auto``.

Given the plant, fs and the noise on the controller's inputs (a
:class:`~ffgen.analysis.input_noise.NoiseModel`), :func:`choose_design` designs every candidate,
predicts its command noise and tracking error with :func:`ffgen.analysis.input_noise.predict`
and keeps the one of least predicted tracking error, with the table of all of them (the why).

Candidates (:func:`candidates`)
-------------------------------
* BDM of accuracy 1-4 and CDM of accuracy 2 on x (:func:`ffgen.derive.design.design`), and for
  an all-pole plant BDM 1-4 with a lead of half a sample (the zero-order hold the prediction
  includes; :func:`ffgen.derive.sources.design_sources` with ``given=0``);
* derivative sources: for every ``g`` from 1 up to the highest derivative available (inputs
  x .. x^(g) present in the noise model, ``g`` at most the plant's order), BDM accuracy 1-3
  beyond x^(g) with the half-sample lead (all-pole plants), and one noise-aware fit on
  x .. x^(g) (any plant);
* noise-aware FIR fits on x (:func:`ffgen.fit.regularized.fit_regularized`, hold compensated):
  the settings of the benchmark loop's choice generalized, the band a multiple of the plant's
  bandwidth (:func:`bandwidth`, the -3 dB frequency) and the command-noise bound a fraction of
  the D/A range, fitted against the noise spectrum the model predicts on the trajectory.

Score and checks
----------------
The score is the predicted tracking error RMS (model error on the trajectory plus input and
D/A noise through the plant). A candidate is dropped when three standard deviations of its
command noise reach the D/A range: it would clip on noise alone.

The default trajectory is a band-limited white noise (:func:`ffgen.analysis.signals.blwn`)
over the band (default 0 Hz to the plant's bandwidth) of 0.254 mm RMS, 30 s, seed 0: the
paper's tracking test signal, scaled to the plant. White in the band, it weighs the model error
at every frequency a test uses alike, and its slopes are spread like a test record's, which
places the quantization lines of :mod:`~ffgen.analysis.input_noise` realistically; a sine sweep
would weigh each frequency by its sweep rate and has few distinct slopes. The balance between
model error (proportional to the trajectory's RMS) and noise (independent of it) shifts with
the RMS: give ``rms`` or ``trajectory`` for the tests you run.

Examples
--------
>>> from ffgen.analysis.input_noise import Converter, InputNoise, NoiseModel
>>> from ffgen.derive.plant import Plant
>>> adc = Converter(18, 0.1524, 2 * 0.1524 / 2**18)
>>> choice = choose_design(Plant.builtin("avgA"), 2000.0, NoiseModel((InputNoise(0, adc),),
...                        adc, 2000.0), seconds=4.0)
>>> sum(r["verdict"] == "chosen" for r in choice.rows)
1
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass

import numpy as np

from ffgen.analysis.input_noise import NoiseModel, predict
from ffgen.analysis.signals import DEFAULT_BLWN, blwn
from ffgen.derive.design import design
from ffgen.derive.plant import as_plant
from ffgen.derive.sources import MAX_GIVEN, design_sources
from ffgen.errors import EvaluationError, FFGenError
from ffgen.fit.regularized import fit_regularized

__all__ = [
    "Choice",
    "choose_design",
    "candidates",
    "bandwidth",
    "bdm_candidates",
    "source_candidates",
    "fit_candidate",
    "available_given",
    "BDM_ACCURACIES",
    "CDM_ACCURACIES",
    "SOURCE_ACCURACIES",
    "FIT_SETTINGS",
    "SATURATION_SIGMAS",
    "DEFAULT_RMS",
    "DEFAULT_SECONDS",
]

BDM_ACCURACIES = (1, 2, 3, 4)
CDM_ACCURACIES = (2,)
SOURCE_ACCURACIES = (1, 2, 3)
LEAD = "1/2"  # the zero-order hold's half sample, which predict() puts into the loop
# (taps, band / plant bandwidth, command-noise bound / D/A range): the benchmark loop's fits
# (6-20 Hz, 0.3 and 1 V of +-3.8 V, for a plant of 8 Hz bandwidth) in relative terms
FIT_SETTINGS = (
    (4, 0.75, 0.08),
    (6, 1.0, 0.08),
    (6, 1.0, 0.25),
    (8, 1.25, 0.08),
    (12, 1.9, 0.08),
    (16, 2.5, 0.08),
)
SOURCE_FIT = (6, 1.25, 0.08)  # taps on the highest input (1 on the others), band, bound
SATURATION_SIGMAS = 3.0
DEFAULT_RMS = DEFAULT_BLWN[1]  # 0.254 mm, the paper's BLWN
DEFAULT_SECONDS = 30.0
MAX_BAND_FRACTION = 0.4  # of fs: the band and every fit band stay below 0.4 fs / 2.5


def bandwidth(plant, fs: float) -> float:
    """The plant's -3 dB frequency in Hz (first drop below |G(0)|/sqrt 2), at most fs/2.

    Parameters
    ----------
    plant : Plant-like
        The plant.
    fs : float
        Sampling rate in Hz (the result is at most fs/2).
    """
    plant = as_plant(plant)
    f = np.geomspace(1e-3, fs / 2, 4000)
    g = np.abs(plant.freqresp(f))
    below = np.nonzero(g < g[0] / math.sqrt(2.0))[0]
    return float(f[below[0]]) if below.size else fs / 2


def _name(label: str) -> str:
    """A C identifier from a candidate label (fir6_b8_n0.3 -> fir6_b8_n0p3)."""
    return re.sub(r"\W", "_", label.replace(".", "p"))


def bdm_candidates(plant, fs: float, accuracies=BDM_ACCURACIES, method: str = "bdm") -> list:
    """(label, recipe, factory) of the stencil designs on x: ``bdm<p>`` / ``cdm<p>``.

    Parameters
    ----------
    plant : Plant-like
        The plant.
    fs : float
        Sampling rate in Hz.
    accuracies : sequence of int
        Accuracy orders of the candidates.
    method : {"bdm", "cdm"}
        The stencils.
    """
    return [
        (
            f"{method}{p}",
            f"design(method='{method}', accuracy={p})",
            lambda p=p: design(plant, fs=fs, method=method, accuracy=p, name=f"{method}{p}"),
        )
        for p in accuracies
    ]


def source_candidates(plant, fs: float, pairs, lead: str = LEAD) -> list:
    """(label, recipe, factory) of derivative-source designs ``src<given>_a<accuracy>``.

    Parameters
    ----------
    plant : Plant-like
        The plant (all-pole).
    fs : float
        Sampling rate in Hz.
    pairs : iterable of (int, int)
        ``(given, accuracy)`` of each candidate.
    lead : str
        Samples of delay to compensate, exact ("1/2").
    """
    return [
        (
            f"src{g}_a{a}",
            f"design_sources(given={g}, accuracy={a}, lead={lead})",
            lambda g=g, a=a: design_sources(
                plant, fs, given=g, accuracy=a, lead=lead, name=f"src{g}_a{a}"
            ),
        )
        for g, a in pairs
    ]


def fit_candidate(plant, fs: float, label: str, recipe: str, **options) -> tuple:
    """(label, recipe, factory) of a :func:`fit_regularized` (hold compensated) fit.

    Parameters
    ----------
    plant : Plant-like
        The plant.
    fs : float
        Sampling rate in Hz.
    label : str
        The candidate's label (and its design's name).
    recipe : str
        How the candidate is made, for the table.
    **options
        Keywords of :func:`~ffgen.fit.regularized.fit_regularized` (an unknown one is a
        TypeError when the factory runs).
    """
    return (
        label,
        recipe,
        lambda: fit_regularized(plant, fs, zoh=True, name=_name(label), **options),
    )


def available_given(plant, noise: NoiseModel, given=None) -> int:
    """The highest derivative a source design may read: ``given`` ("max": every input of the
    noise model from x up), at most the plant's order and :data:`MAX_GIVEN`; 0 for None.

    Parameters
    ----------
    plant : Plant-like
        The plant (its order bounds the result).
    noise : NoiseModel
        The noise model (its inputs bound "max").
    given : int or "max", optional
        The derivatives asked for; None: 0.
    """
    if given is None:
        return 0
    have = {item.derivative for item in noise.inputs}
    if given == "max":
        top = 0
        while top + 1 in have and top + 1 <= MAX_GIVEN:
            top += 1
    else:
        if isinstance(given, bool) or not isinstance(given, int) or not 0 <= given <= MAX_GIVEN:
            raise EvaluationError(f"given must be None, 'max' or 0..{MAX_GIVEN}, got {given!r}")
        for k in range(given + 1):
            noise.for_derivative(k)  # refuses a derivative the model has no noise for
        top = given
    return min(top, len(as_plant(plant).den) - 1)


def candidates(
    plant, fs: float, noise: NoiseModel, *, band, trajectory, given=None, fits_only=False
) -> list:
    """Every candidate of :func:`choose_design`: (label, recipe, factory), see the module;
    ``fits_only``: the fits alone.

    Parameters
    ----------
    plant : Plant-like
        The plant.
    fs : float
        Sampling rate in Hz.
    noise : NoiseModel
        The input noise the candidates are judged under.
    band : (float, float)
        The in-band error's band in Hz, as :func:`choose_design` takes it.
    trajectory : ndarray
        A representative desired signal; its spectrum weights the fits' noise.
    given : int or "max", optional
        Derivatives the integrator provides (see :func:`available_given`).
    fits_only : bool
        Only the fits.
    """
    plant = as_plant(plant)
    f_bw = min(bandwidth(plant, fs), MAX_BAND_FRACTION * fs / 2.5)
    all_pole = len(plant.num) == 1 and not fits_only
    out = []
    if not fits_only:
        out += bdm_candidates(plant, fs) + bdm_candidates(plant, fs, CDM_ACCURACIES, "cdm")
    if all_pole:
        out += [
            (
                f"bdm{p}_lead",
                f"design_sources(given=0, accuracy={p}, lead={LEAD})",
                lambda p=p: design_sources(
                    plant, fs, given=0, accuracy=p, lead=LEAD, name=f"bdm{p}_lead"
                ),
            )
            for p in BDM_ACCURACIES
        ]
    top = available_given(plant, noise, given)
    density = {
        k: noise.for_derivative(k).spectrum(fs, _derivative(trajectory, k, fs)).density
        for k in range(top + 1)
    }
    scale = noise.output.full_scale if noise.output is not None else None

    def bound(fraction):
        return None if scale is None else fraction * scale

    seen = set()
    for taps, factor, fraction in FIT_SETTINGS:
        hi, nmax = factor * f_bw, bound(fraction)
        if (taps, factor, nmax) in seen:  # without a D/A the bounds coincide
            continue
        seen.add((taps, factor, nmax))
        label = f"fir{taps}_b{hi:.3g}" + (f"_n{nmax:.2g}" if nmax is not None else "")
        recipe = (
            f"fit_regularized(taps={taps}, band=(0, {hi:.4g}), zoh=True, "
            f"noise_density=S_x, noise_max={'None' if nmax is None else f'{nmax:.3g}'})"
        )
        out.append(
            fit_candidate(
                plant,
                fs,
                label,
                recipe,
                taps=taps,
                band=(0.0, hi),
                noise_density=density[0],
                noise_max=nmax,
            )
        )
    for g in range(1, top + 1):
        if all_pole:
            out += source_candidates(plant, fs, [(g, a) for a in SOURCE_ACCURACIES])
        taps_top, factor, fraction = SOURCE_FIT
        taps = (1,) * g + (taps_top,)
        hi, nmax = factor * f_bw, bound(fraction)
        label = f"srcfit{g}_t{taps_top}"
        recipe = (
            f"fit_regularized(derivatives={tuple(range(g + 1))}, taps={taps}, "
            f"band=(0, {hi:.4g}), zoh=True, noise_density=S_i, noise_max="
            f"{'None' if nmax is None else f'{nmax:.3g}'})"
        )
        out.append(
            fit_candidate(
                plant,
                fs,
                label,
                recipe,
                taps=taps,
                derivatives=tuple(range(g + 1)),
                band=(0.0, hi),
                noise_density=[density[k] for k in range(g + 1)],
                noise_max=nmax,
            )
        )
    return out


def _derivative(x, k: int, fs: float):
    for _ in range(k):  # central differences, as predict() takes them
        x = np.gradient(x, 1.0 / fs)
    return x


@dataclass(frozen=True)
class Choice:
    """The chosen controller and one row per candidate (dicts, JSON-ready).

    Row keys: label, recipe, command_noise_rms, da_share, in_band_max_error, model_error_rms,
    noise_tracking_rms, tracking_error_rms (units of x and of the command), verdict
    ("chosen", "ok", "dropped: ...", "not designed: ..."), warnings.
    """

    controller: object
    label: str
    rows: tuple
    band: tuple
    trajectory: str

    def row(self, label: str) -> dict:
        for r in self.rows:
            if r["label"] == label:
                return r
        raise KeyError(label)

    def to_dict(self) -> dict:
        return {
            "chosen": self.label,
            "band_hz": list(self.band),
            "trajectory": self.trajectory,
            "score": "tracking_error_rms",
            "candidates": [dict(r) for r in self.rows],
        }

    def text(self) -> str:
        cols = [
            "candidate",
            "cmd noise RMS",
            "D/A share",
            "max err in band",
            "model err RMS",
            "noise err RMS",
            "tracking RMS",
            "verdict",
        ]
        keys = [
            "command_noise_rms",
            "da_share",
            "in_band_max_error",
            "model_error_rms",
            "noise_tracking_rms",
            "tracking_error_rms",
        ]
        table = [[r["label"]] + [_g(r.get(k)) for k in keys] + [r["verdict"]] for r in self.rows]
        widths = [max(len(row[i]) for row in table + [cols]) for i in range(len(cols))]

        def line(row):
            return "  ".join(v.ljust(w) for v, w in zip(row, widths)).rstrip()

        chosen = self.row(self.label)
        ranked = sorted(
            (r for r in self.rows if r["verdict"] in ("ok", "chosen")),
            key=lambda r: r["tracking_error_rms"],
        )
        runner = (
            f"; next best {ranked[1]['label']} {_g(ranked[1]['tracking_error_rms'])}"
            if len(ranked) > 1
            else ""
        )
        return "\n".join(
            [
                f"auto: predicted tracking error RMS on {self.trajectory}; in-band error over "
                f"{self.band[0]:g}-{self.band[1]:.3g} Hz; dropped when {SATURATION_SIGMAS:g} "
                "sigma of command noise reach the D/A range",
                line(cols),
            ]
            + [line(row) for row in table]
            + [
                f"chosen: {self.label} ({chosen['recipe']}), predicted tracking error "
                f"{_g(chosen['tracking_error_rms'])} RMS{runner}"
            ]
        )


def _g(v) -> str:
    return "-" if v is None else f"{v:.3g}"


def choose_design(
    plant,
    fs: float,
    noise: NoiseModel,
    band=None,
    given=None,
    trajectory=None,
    *,
    rms: float = DEFAULT_RMS,
    seconds: float = DEFAULT_SECONDS,
    fits_only: bool = False,
) -> Choice:
    """Design the candidates, predict each and choose the least predicted tracking error.

    Parameters
    ----------
    plant : Plant-like
        The plant (descending powers of s); every candidate inverts it.
    fs : float
        Sampling rate in Hz (the noise model's).
    noise : NoiseModel
        Noise on each input the controllers may read (by derivative) and the D/A.
    band : (float, float), optional
        In-band error band and the default trajectory's band in Hz (default 0 to the plant's
        bandwidth, at most 0.16 fs).
    given : None, int or "max"
        Highest derivative the integrator provides: derivative sources up to it (None: the
        controllers read x only; "max": every input of ``noise``).
    trajectory : array_like, optional
        A representative desired x (samples at fs); default: a BLWN over ``band`` of ``rms``
        RMS, ``seconds`` long (see the module docstring).
    rms, seconds : float
        The default trajectory's RMS (units of x) and length.
    fits_only : bool
        Judge the noise-aware fits alone (``ffgen fit --auto``).

    Returns
    -------
    Choice
        The chosen controller and every candidate's figures and verdict.

    Raises
    ------
    EvaluationError
        No candidate passes (every one's command noise saturates the D/A), a noise model at
        another fs, or a ``given`` the noise model has no input for.
    """
    plant = as_plant(plant)
    if not isinstance(noise, NoiseModel):
        raise EvaluationError("choose_design needs a NoiseModel")
    if noise.fs != float(fs):
        raise EvaluationError(f"the noise model is at {noise.fs:g} Hz, the design at {fs:g} Hz")
    if band is None:
        band = (0.0, min(bandwidth(plant, fs), MAX_BAND_FRACTION * fs / 2.5))
    band = (float(band[0]), float(band[1]))
    if trajectory is None:
        trajectory = blwn(band, rms, seconds, 0, fs)
        described = f"a BLWN {band[0]:g}-{band[1]:.3g} Hz of {rms:.3g} RMS ({seconds:g} s)"
    else:
        trajectory = np.asarray(trajectory, dtype=float).ravel()
        described = f"the given trajectory ({trajectory.size} samples)"
    rows, best = [], None
    for label, recipe, make in candidates(
        plant, fs, noise, band=band, trajectory=trajectory, given=given, fits_only=fits_only
    ):
        row = {"label": label, "recipe": recipe}
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                ctrl = make()
            except FFGenError as exc:
                row["verdict"] = f"not designed: {exc}"
                rows.append(row)
                continue
        row["warnings"] = [str(w.message) for w in caught]
        p = predict(ctrl, noise, plant=plant, band=band, trajectory=trajectory)
        row.update(
            command_noise_rms=p.command_noise_rms,
            da_share=p.da_share if noise.output is not None else None,
            in_band_max_error=p.in_band_max_error,
            model_error_rms=p.model_error_rms,
            noise_tracking_rms=p.noise_tracking_rms,
            tracking_error_rms=p.tracking_error_rms,
        )
        if noise.output is not None and SATURATION_SIGMAS * p.da_share >= 1.0:
            row["verdict"] = (
                f"dropped: {SATURATION_SIGMAS:g} sigma of command noise "
                f"({SATURATION_SIGMAS * p.command_noise_rms:.3g}) reach the D/A range "
                f"(+-{noise.output.full_scale:.3g})"
            )
        else:
            row["verdict"] = "ok"
            if best is None or p.tracking_error_rms < best[0]:
                best = (p.tracking_error_rms, ctrl, row)
        rows.append(row)
    if best is None:
        raise EvaluationError(
            "auto: every candidate's command noise saturates the D/A (fewer derivatives from "
            "samples: a lower fs, derivatives from the integrator or a quieter input)"
        )
    best[2]["verdict"] = "chosen"
    return Choice(best[1], best[2]["label"], tuple(rows), band, described)
