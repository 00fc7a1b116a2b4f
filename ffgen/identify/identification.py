"""System identification: test records -> H1 frequency response -> rational continuous Plant.

The lab pipeline of Section 5 of the paper. :func:`identify` runs it on one or more records:

1. the H1 estimate with Welch averaging and coherence (:mod:`ffgen.identify.frf`);
2. optionally the complex mean of the records' responses, for one general model (the avgA
   model of Eq. 40 from the 0.0 A and 2.5 A tests);
3. a rational model with stable poles fitted to each response (:mod:`ffgen.identify.rational`).

It returns :class:`IdentificationResult` objects whose ``plant`` is an ordinary
:class:`ffgen.derive.plant.Plant` (``ffgen.design`` and the other commands take it).
:func:`ffgen.identify.plot.plot_identification` draws a Fig. 8 style figure.

Warnings (:class:`~ffgen.errors.FFGenWarning`): coherence below ``LOW_COHERENCE`` inside
the band, a refinement that stopped without converging, an imposed DC gain that contradicts
the measured low-frequency response, and a fit error above ``POOR_FIT_PERCENT`` (a model that
does not describe the measurement).

The fit runs with one BLAS thread (threadpoolctl): its least-squares problems are small, and
the identified coefficients must not depend on the machine's thread count.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from ffgen.checks import frequency_band
from ffgen.derive.plant import Plant
from ffgen.errors import FFGenWarning, IdentificationError
from ffgen.files.records import Record
from ffgen.fit.solver import succeeded
from ffgen.identify.frf import FRFEstimate, average_frfs, default_segment, estimate_frf
from ffgen.identify.rational import RationalFit, fit_rational

__all__ = ["IdentificationResult", "identify", "identify_frf", "LOW_COHERENCE", "POOR_FIT_PERCENT"]

LOW_COHERENCE = 0.5  # coherence below this inside the band draws a warning
POOR_FIT_PERCENT = 20.0  # a weighted RMS fit error above this draws a warning


@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """An identified model with the measurement it was fitted to.

    Attributes
    ----------
    plant : Plant
        The identified model (name, source "identified from ...").
    frf : FRFEstimate
        The measured (or averaged) frequency response.
    fit : RationalFit
        Fit details (band, errors, solver status).
    n_poles, n_zeros : int
    dc_gain : float or None
        The imposed DC gain, if any.
    weighting : str
    """

    plant: Plant
    frf: FRFEstimate
    fit: RationalFit
    n_poles: int
    n_zeros: int
    dc_gain: float | None = None
    weighting: str = "coherence"

    @property
    def band(self):
        return self.fit.band

    @property
    def fit_error_percent(self) -> float:
        return self.fit.error_percent

    @property
    def coherence(self):
        return self.frf.coherence

    def model_response(self, f_hz=None):
        """The identified model's response at ``f_hz`` (default: the measurement's grid)."""
        return self.plant.freqresp(self.frf.f if f_hz is None else f_hz)

    def to_dict(self) -> dict:
        """JSON-ready summary (coefficients in descending powers of s)."""
        band_mask = (self.frf.f >= self.band[0]) & (self.frf.f <= self.band[1])
        poles = self.plant.poles()
        return {
            "name": self.plant.name,
            "source": self.plant.source,
            "label": self.frf.label,
            "records": list(self.frf.sources),
            "num": [float(c) for c in self.plant.num],
            "den": [float(c) for c in self.plant.den],
            "n_poles": self.n_poles,
            "n_zeros": self.n_zeros,
            "poles": [[float(p.real), float(p.imag)] for p in poles],
            "zeros": [[float(z.real), float(z.imag)] for z in self.plant.zeros()],
            "dc_gain": self.plant.dc_gain(),
            "dc_gain_fixed": self.dc_gain,
            "fit_error_percent": self.fit.error_percent,
            "max_error_percent": self.fit.max_error_percent,
            "start_error_percent": self.fit.start_error_percent,
            "band": [self.band[0], self.band[1]],
            "n_points": self.fit.n_points,
            "weighting": self.weighting,
            "sk_iterations": self.fit.sk_iterations,
            "solver_status": self.fit.solver_status,
            "reflected_poles": self.fit.reflected_poles,
            "fs": self.frf.fs,
            "segment": self.frf.nperseg,
            "overlap": self.frf.noverlap,
            "window": self.frf.window,
            "n_segments": self.frf.n_segments,
            "min_coherence_in_band": float(
                np.min(self.frf.coherence[band_mask & (self.frf.f > 0)])
            ),
            "response": self.response_table(),
        }

    def response_table(self, f_hz=None) -> list:
        """Magnitude, phase (deg), time lag (ms) and coherence, measured and model, at grid
        frequencies nearest ``f_hz`` (default 1, 5, 10, 20, 30, 40 Hz scaled to the band)."""
        lo, hi = self.band
        if f_hz is None:
            f_hz = [x * hi / 40.0 for x in (1, 5, 10, 20, 30, 40)]
        f = self.frf.f
        rows, seen = [], set()
        # unwrap over the whole grid from the lowest frequency, then pick the band's points
        positive = np.flatnonzero(f > 0)
        H_phase = np.degrees(np.unwrap(np.angle(self.frf.H[positive])))
        G_pos = self.plant.freqresp(f[positive])
        G_phase = np.degrees(np.unwrap(np.angle(G_pos)))
        in_band = np.flatnonzero((f[positive] >= lo) & (f[positive] <= hi))
        valid = positive[in_band]
        H_phase, G_all, G_phase = H_phase[in_band], G_pos[in_band], G_phase[in_band]
        for target in f_hz:
            j = int(np.argmin(np.abs(f[valid] - target)))
            if j in seen:
                continue
            seen.add(j)
            k = valid[j]
            rows.append(
                {
                    "f_hz": float(f[k]),
                    "magnitude": float(abs(self.frf.H[k])),
                    "phase_deg": float(H_phase[j]),
                    "time_lag_ms": float(-H_phase[j] / 360.0 / f[k] * 1e3),
                    "coherence": float(self.frf.coherence[k]),
                    "model_magnitude": float(abs(G_all[j])),
                    "model_phase_deg": float(G_phase[j]),
                    "model_time_lag_ms": float(-G_phase[j] / 360.0 / f[k] * 1e3),
                }
            )
        return rows

    def summary(self) -> str:
        """A few lines for the terminal, with a short magnitude/phase/time-lag table."""
        d = self.to_dict()
        poles = ", ".join(_complex_str(complex(*p)) for p in d["poles"])
        lines = [
            f"{self.plant.name}: G(s) = {_poly_text(d['num'])} / ({_poly_text(d['den'])})",
            f"  from {', '.join(d['records'])}",
            f"  poles (rad/s): {poles}",
            f"  DC gain {d['dc_gain']:.6g}{' (fixed)' if self.dc_gain is not None else ''}",
            f"  fit error {d['fit_error_percent']:.3f} % RMS, {d['max_error_percent']:.3f} % "
            f"max over {d['band'][0]:g}-{d['band'][1]:g} Hz ({d['n_points']} points; "
            f"start {d['start_error_percent']:.3f} %; {d['solver_status']})",
            f"  H1 estimate: fs {d['fs']:g} Hz, {d['window']} window, segment "
            f"{d['segment']}, {d['n_segments']} segments, min coherence in band "
            f"{d['min_coherence_in_band']:.4f}",
            "      f Hz   |H|  phase deg  lag ms  coher | model |G|  phase deg  lag ms",
        ]
        for r in d["response"]:
            lines.append(
                f"  {r['f_hz']:8.3f} {r['magnitude']:6.3f} {r['phase_deg']:9.2f} "
                f"{r['time_lag_ms']:7.3f} {r['coherence']:6.4f} | "
                f"{r['model_magnitude']:9.3f} {r['model_phase_deg']:10.2f} "
                f"{r['model_time_lag_ms']:7.3f}"
            )
        return "\n".join(lines)


def _complex_str(p: complex) -> str:
    if abs(p.imag) <= 1e-12 * max(1.0, abs(p)):
        return f"{p.real:.6g}"
    return f"{p.real:.6g}{'+' if p.imag >= 0 else '-'}{abs(p.imag):.6g}j"


def _poly_text(coeffs) -> str:
    n = len(coeffs) - 1
    terms = []
    for i, c in enumerate(coeffs):
        p = n - i
        terms.append(f"{c:.10g}" + ("" if p == 0 else " s" if p == 1 else f" s^{p}"))
    return " + ".join(terms).replace("+ -", "- ")


def identify_frf(
    frf: FRFEstimate,
    n_poles: int,
    n_zeros: int = 0,
    band=(0.0, 40.0),
    weighting: str = "coherence",
    dc_gain: float | None = None,
    name: str | None = None,
    refine: bool = True,
) -> IdentificationResult:
    """Fit a model to a measured frequency response; see :func:`fit_rational`.

    Parameters
    ----------
    frf : FRFEstimate
        The measured frequency response (with its coherence).
    n_poles, n_zeros, band, weighting, dc_gain, refine
        See :func:`~ffgen.identify.rational.fit_rational`.
    name : str, optional
        Name of the model (default: the estimate's label).
    """
    band = frequency_band(band, frf.fs / 2, IdentificationError)
    # small least-squares problems: one BLAS thread, the same model on every machine
    with threadpool_limits(limits=1, user_api="blas"):
        fit = fit_rational(
            frf.f, frf.H, n_poles, n_zeros, band, frf.coherence, weighting, dc_gain, refine
        )
    what = (
        ", ".join(frf.sources)
        if len(frf.sources) == 1
        else "the average of " + ", ".join(frf.sources)
    )
    source = (
        f"identified from {what} ({n_poles} poles, {n_zeros} zeros, "
        f"{fit.band[0]:g}-{fit.band[1]:g} Hz, fit error {fit.error_percent:.3g} %)"
    )
    plant = Plant.from_coeffs(fit.num, fit.den, name=name or frf.label, source=source)
    _warn_about(frf, fit, dc_gain)
    return IdentificationResult(plant, frf, fit, int(n_poles), int(n_zeros), dc_gain, weighting)


def _warn_about(frf: FRFEstimate, fit: RationalFit, dc_gain) -> None:
    """Warn (FFGenWarning; the CLI prints one line) about a fit worth a second look."""
    lo, hi = fit.band
    sel = np.flatnonzero((frf.f > 0) & (frf.f >= lo) & (frf.f <= hi))
    worst = sel[np.argmin(frf.coherence[sel])]
    if frf.coherence[worst] < LOW_COHERENCE:
        warnings.warn(
            f"{frf.label}: coherence falls to {frf.coherence[worst]:.2f} at "
            f"{frf.f[worst]:g} Hz inside the band {lo:g}-{hi:g} Hz; is the record "
            "excited there?",
            FFGenWarning,
            stacklevel=3,
        )
    status = fit.solver_status.split(";")[0]
    if status != "not refined" and not succeeded(status):
        warnings.warn(
            f"{frf.label}: the nonlinear refinement ended with {fit.solver_status}",
            FFGenWarning,
            stacklevel=3,
        )
    low = complex(frf.H[sel[0]])
    if dc_gain is not None and not 0.5 <= dc_gain / low.real <= 2.0:
        warnings.warn(
            f"{frf.label}: the imposed DC gain {dc_gain:g} contradicts the measured "
            f"response at {frf.f[sel[0]]:g} Hz ({low.real:.3g}{low.imag:+.3g}j); fit "
            f"error {fit.error_percent:.3g} %",
            FFGenWarning,
            stacklevel=3,
        )
    elif fit.error_percent > POOR_FIT_PERCENT:
        warnings.warn(
            f"{frf.label}: fit error {fit.error_percent:.3g} % RMS over "
            f"{lo:g}-{hi:g} Hz; the model does not describe the measurement (try "
            "other orders or another band)",
            FFGenWarning,
            stacklevel=3,
        )


def identify(
    records,
    n_poles: int,
    n_zeros: int = 0,
    band=(0.0, 40.0),
    segment: int | None = None,
    window: str = "hann",
    overlap: float = 0.5,
    weighting: str = "coherence",
    dc_gain: float | None = None,
    average: bool = False,
    name: str | None = None,
    refine: bool = True,
    progress: bool = False,
):
    """Identify models from one or more records.

    Parameters
    ----------
    records : Record or sequence of Record
    n_poles, n_zeros, band, weighting, dc_gain, refine
        See :func:`fit_rational`.
    segment, window, overlap
        See :func:`estimate_frf`; all records use the same settings. With several records
        and no explicit segment, the default of the shortest record is used.
    average : bool
        Also average the records' frequency responses (complex mean) and fit one general
        model to it (the avgA of the paper, Eq. 40).
    name : str, optional
        Name of the averaged model (default "avg"), or of the model of a single record
        (default its label).
    progress : bool
        Progress bars on stderr for the H1 estimates (:func:`ffgen.progress.progress`).

    Returns
    -------
    list of IdentificationResult
        One per record, in order, followed by the averaged model when ``average`` is set.
    """
    if isinstance(records, Record):
        records = [records]
    records = list(records)
    if not records:
        raise IdentificationError("no records given")
    if any(not isinstance(r, Record) for r in records):
        raise IdentificationError("identify needs Record objects (see ffgen.files.records)")
    if average and len(records) < 2:
        raise IdentificationError("averaging needs at least two records")
    if len({r.fs for r in records}) > 1:
        raise IdentificationError("records have different sampling rates")
    if segment is None:
        segment = default_segment(records[0].fs, min(r.n_samples for r in records))
    frfs = [estimate_frf(r, segment, window, overlap, progress=progress) for r in records]
    single_name = name if (name and len(records) == 1) else None
    results = [
        identify_frf(frf, n_poles, n_zeros, band, weighting, dc_gain, single_name, refine)
        for frf in frfs
    ]
    if average:
        avg = average_frfs(frfs, label=name or "avg")
        results.append(
            identify_frf(avg, n_poles, n_zeros, band, weighting, dc_gain, name or "avg", refine)
        )
    return results
