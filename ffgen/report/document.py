"""Evaluation report of a design: Markdown with frequency plots and a virtual Table 3.

``write_report(spec, out_dir)`` writes ``out_dir/report.md`` and the PNGs it links:

* the design (plant, sampling, method) and its coefficient table (:mod:`ffgen.report.tables`);
* frequency plots (:mod:`ffgen.analysis.freqeval`): the discrete controllers against the continuous
  inverse, controller x sampled plant against the ideal 1 for every plant, and the tracking
  response with LQG feedback;
* a **virtual Table 3**: RMS tracking error (Eq. 41, percent) of virtual tracking tests
  (:func:`ffgen.analysis.simulate.simulate_tracking`, ZOH) for rows none / CDM / BDM / fitted / with LQG,
  columns 0-5 Hz and 0-15 Hz band-limited white noise, for each plant and the current pulse;
* a time history during the pulse (Fig. 11, virtually).

``write_report(None, out_dir)`` reproduces the paper's setting (Section 5.2): the three
identified models (Eqs. 38-40) at 2000 Hz; the constant 0.0 A and 2.5 A conditions use
controllers designed on their own model, the pulse uses the average model, and every LQG row
uses the average model for both the feedforward and the feedback, as in the paper's Table 2.

With a design file, the controllers are designed on the file's plant and settings, and the
conditions come from its optional ``[report]`` table::

    [report]
    plants = ["0.0A", "2.5A"]   # plants to test on (default: the design's plant)
    pulse = true                # a pulse between the first two plants (default: true if 2+)
    pulse_hz = 0.5              # pulse frequency (Hz) and duty
    duty = 0.5
    rms_m = 0.254e-3            # BLWN RMS (m), duration (s), seed
    seconds = 30.0
    seed = 0
    noise_std = 0.0             # measurement noise on the LQG feedback (m)
    fit = true                  # add the fitted FIR row (ffgen.fit)
    lqg = {q = 100.0, r = 1.0, process_noise = 3e-3, measurement_noise = 1.0}

The folder is written atomically: everything goes to a temporary sibling folder that is
renamed into place at the end; on any error nothing is left behind.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from ffgen.errors import DesignFileError, EvaluationError, FFGenError
from ffgen.derive.plant import Plant, as_plant

__all__ = ["Condition", "TableSettings", "Table3", "paper_conditions", "virtual_table3",
           "table3_markdown", "write_report", "PAPER_TABLE3", "hold_delay_floor_percent"]

BANDS = ((0.0, 5.0), (0.0, 15.0))
# The paper gives no RMS for the tracking records; 0.254 mm is its identification RMS. In a
# linear noise-free simulation the RMS error in percent does not depend on the amplitude.
DEFAULT_RMS_M = 0.254e-3
DEFAULT_SECONDS = 30.0      # 15 periods of the 0.5 Hz pulse
DEFAULT_SEED = 0
DEFAULT_PULSE = (0.5, 0.5)  # Hz, duty (Table 3)
FIT_TAPS = 5

#: Table 3 of the paper (measured on the MR damper rig; RMS error %, 0-5 Hz, 0-15 Hz).
PAPER_TABLE3 = {
    ("pulse", "none"): (17.7, 48.6),
    ("pulse", "CDM"): (2.20, 7.53),
    ("pulse", "BDM"): (2.21, 7.37),
    ("pulse", "CDM + LQG"): (1.21, 5.44),
    ("pulse", "BDM + LQG"): (1.20, 5.37),
    ("0.0A", "CDM"): (0.96, 3.16),
    ("0.0A", "BDM"): (0.95, 3.14),
    ("0.0A", "CDM + LQG"): (1.15, 4.11),
    ("0.0A", "BDM + LQG"): (1.16, 4.12),
    ("2.5A", "CDM"): (2.51, 5.32),
    ("2.5A", "BDM"): (2.58, 5.29),
    ("2.5A", "CDM + LQG"): (1.37, 6.08),
    ("2.5A", "BDM + LQG"): (1.39, 6.05),
}


@dataclass(frozen=True)
class Condition:
    """One specimen condition of the table: a plant (maybe pulsed) and the model the
    condition's own controllers are designed on."""

    key: str                 # "pulse", "0.0A", ...
    label: str               # "0.0 A <-> 2.5 A pulse (0.5 Hz, 50 %)"
    plant: Plant
    model: Plant
    pulse: tuple | None = None   # (plant2, freq_hz, duty)


@dataclass(frozen=True)
class TableSettings:
    fs: float = 2000.0
    bands: tuple = BANDS
    rms_m: float = DEFAULT_RMS_M
    seconds: float = DEFAULT_SECONDS
    seed: int = DEFAULT_SEED
    noise_std: float = 0.0
    fit: bool = True
    lqg: dict = field(default_factory=dict)
    accuracy: int = 2
    discretization: str = "tustin"


@dataclass
class Table3:
    """Rows of the virtual Table 3: dicts with condition, row, controller, rms (one per band),
    metrics (one dict per band); ``notes`` explains skipped rows."""

    settings: TableSettings
    design_model: Plant
    rows: list
    notes: list
    lqg: object = None
    seconds_wall: float = 0.0


def paper_conditions() -> list:
    """Section 5.2: the 0.0 -> 2.5 A pulse (avgA controllers), constant 0.0 A and 2.5 A."""
    p0, p25, avg = (Plant.builtin(n) for n in ("0.0A", "2.5A", "avgA"))
    hz, duty = DEFAULT_PULSE
    return [Condition("pulse", f"0.0 A / 2.5 A pulse ({hz:g} Hz, {100 * duty:g} % duty)", p0, avg,
                      (p25, hz, duty)),
            Condition("0.0A", "constant 0.0 A", p0, p0),
            Condition("2.5A", "constant 2.5 A", p25, p25)]


# -- controllers ----------------------------------------------------------------------------
class _Designs:
    """Controllers designed once per (model, kind) and reused across conditions and bands."""

    def __init__(self, settings: TableSettings):
        self.settings = settings
        self.cache = {}

    def get(self, model: Plant, kind: str):
        key = (model.num, model.den, kind)
        if key not in self.cache:
            self.cache[key] = self._make(model, kind)
        return self.cache[key]

    def _make(self, model, kind):
        from ffgen.derive.design import design
        s = self.settings
        if kind in ("bdm", "cdm"):
            return design(model, s.fs, method=kind, accuracy=s.accuracy,
                          discretization=s.discretization)
        if kind == "fit":
            from ffgen.fit.fitting import fit
            # ZOH-aware FIR fit: it also compensates the hold's half-sample delay.
            return fit(model, s.fs, taps=FIT_TAPS, zoh=True)
        if kind == "lqg":
            from ffgen.analysis.lqg import design_lqg
            return design_lqg(model, s.fs, **s.lqg)
        raise ValueError(kind)


def _row_plan(condition: Condition, design_model: Plant, fit: bool, extra=None):
    """(row label, controller model, feedforward kind or None, with LQG) for one condition."""
    own, avg = condition.model.name, design_model.name
    plan = [("None", None, None, False),
            (f"G_FF,{own} CDM", condition.model, "cdm", False),
            (f"G_FF,{own} BDM", condition.model, "bdm", False)]
    if fit:
        plan.append((f"G_FF,{own} fitted FIR{FIT_TAPS}", condition.model, "fit", False))
    if (condition.model.num, condition.model.den) != (design_model.num, design_model.den):
        plan.append((f"G_FF,{avg} BDM (mismatched)", design_model, "bdm", False))
    if extra is not None:
        plan.append((f"G_FF,{avg} {extra.method} (design {extra.name})", design_model, "extra",
                     False))
    plan += [(f"G_FF,{avg} CDM + LQG", design_model, "cdm", True),
             (f"G_FF,{avg} BDM + LQG", design_model, "bdm", True)]
    return plan


def _paper_key(label: str) -> str:
    for tail in ("CDM + LQG", "BDM + LQG", "CDM", "BDM"):
        if label.endswith(tail):
            return tail
    return "none" if label == "None" else ""


def virtual_table3(conditions, design_model: Plant, settings: TableSettings | None = None,
                   progress=None, extra=None) -> Table3:
    """Run every row x band x condition; RMS error of Eq. 41 in percent.

    ``extra``: a further DiscreteFeedforward (the user's own design, e.g. a low-pass inverse)
    evaluated on every condition.

    Rows that cannot be built (a CDM for a model that is not three-pole, a fit that fails, an
    LQG the model does not allow) are left out with a note.
    """
    from ffgen.analysis.signals import blwn
    from ffgen.analysis.simulate import simulate_tracking

    settings = settings or TableSettings()
    start = time.perf_counter()
    designs = _Designs(settings)
    if extra is not None:
        designs.cache[(design_model.num, design_model.den, "extra")] = extra
    refs = [blwn(band, settings.rms_m, settings.seconds, settings.seed, settings.fs)
            for band in settings.bands]
    rows, notes, lqg = [], [], None
    for cond in conditions:
        for label, model, kind, with_lqg in _row_plan(cond, design_model, settings.fit, extra):
            try:
                ff = designs.get(model, kind) if kind else None
                feedback = designs.get(design_model, "lqg") if with_lqg else None
            except FFGenError as exc:
                note = f"row '{label}' left out: {exc}"
                if note not in notes:
                    notes.append(note)
                continue
            if feedback is not None:
                lqg = feedback
            metrics = []
            for ref in refs:
                run = simulate_tracking(ff, cond.plant, ref, settings.fs, pulse=cond.pulse,
                                        feedback=feedback,
                                        noise_std=settings.noise_std if feedback else 0.0,
                                        seed=settings.seed)
                metrics.append(run.metrics())
            rows.append({"condition": cond.key, "condition_label": cond.label, "row": label,
                         "controller": ff.name if ff is not None else "none",
                         "lqg": with_lqg, "paper_key": _paper_key(label),
                         "rms": [m["rms_error_percent"] for m in metrics], "metrics": metrics})
            if progress:
                progress(rows[-1])
    return Table3(settings, design_model, rows, notes, lqg, time.perf_counter() - start)


def hold_delay_floor_percent(band_hz, fs: float) -> float:
    """RMS error (%) a pure half-sample delay (the ZOH) alone causes on flat BLWN in the band:
    |1 - e^{-j w dt/2}| ~ w dt/2, averaged in power over the band."""
    lo, hi = band_hz
    tau = 0.5 / fs
    # mean of (2 pi f tau)^2 over [lo, hi]
    mean_sq = (2 * math.pi * tau) ** 2 * (hi ** 3 - lo ** 3) / (3 * (hi - lo))
    return 100.0 * math.sqrt(mean_sq)


def lqg_ratios(table: Table3) -> list:
    """(condition, band index, ratio) of 'avgA BDM + LQG' over 'avgA BDM' where the plant is
    not the design model (the pulse, and the mismatched constant conditions)."""
    out = []
    by = {(r["condition"], r["row"]): r for r in table.rows}
    avg = table.design_model.name
    for (cond, label), row in by.items():
        if label != f"G_FF,{avg} BDM + LQG":
            continue
        base = by.get((cond, f"G_FF,{avg} BDM (mismatched)")) or by.get((cond, f"G_FF,{avg} BDM"))
        if base is None:
            continue
        for k, (a, b) in enumerate(zip(base["rms"], row["rms"])):
            out.append((cond, k, b / a))
    return out


def _band_label(band) -> str:
    return f"{band[0]:g}-{band[1]:g} Hz BLWN"


def table3_markdown(table: Table3, paper: bool = False) -> str:
    """The table in Markdown; with ``paper=True`` the paper's measured values beside it."""
    bands = table.settings.bands
    header = ["Condition", "Controller"] + [f"RMS error (%) {_band_label(b)}" for b in bands]
    if paper:
        header += [f"paper {_band_label(b)}" for b in bands]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    last = None
    for row in table.rows:
        cond = row["condition_label"] if row["condition"] != last else ""
        last = row["condition"]
        cells = [cond, row["row"]] + [f"{v:.2f}" for v in row["rms"]]
        if paper:
            ref = PAPER_TABLE3.get((row["condition"], row["paper_key"]))
            cells += [f"{v:.2f}" for v in ref] if ref else ["-"] * len(bands)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# -- settings from a design file ------------------------------------------------------------
_REPORT_KEYS = {"plants", "pulse", "pulse_hz", "duty", "rms_m", "seconds", "seed", "noise_std",
                "fit", "lqg"}
_LQG_KEYS = {"q", "r", "process_noise", "measurement_noise"}


def _number(table, key, default, positive=True):
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or (value <= 0 if positive else value < 0):
        raise DesignFileError(f"[report] {key} must be a {'positive' if positive else 'non-negative'}"
                              f" number, got {value!r}")
    return float(value)


def settings_from_spec(spec):
    """(conditions, design model, TableSettings) of a DesignSpec and its ``[report]`` table."""
    from ffgen.analysis.simulate import check_pulse
    table = spec.sections.get("report", {}) if spec.sections else {}
    if not isinstance(table, dict):
        raise DesignFileError("[report] must be a table")
    unknown = set(table) - _REPORT_KEYS
    if unknown:
        raise DesignFileError(f"[report]: unknown keys {', '.join(sorted(unknown))} "
                              f"(known: {', '.join(sorted(_REPORT_KEYS))})")
    plants = table.get("plants")
    if plants is None:
        plants = [spec.plant]
    elif not isinstance(plants, list) or not plants:
        raise DesignFileError("[report] plants must be a non-empty list of models")
    try:
        plants = [p if isinstance(p, Plant) else as_plant(str(p)) for p in plants]
    except FFGenError as exc:
        raise DesignFileError(f"[report] plants: {exc}") from None
    # an expression has the generic name "plant": number them for the table
    plants = [p.with_name(f"plant{i + 1}") if p.name == "plant" else p
              for i, p in enumerate(plants)]
    lqg = table.get("lqg", {})
    if not isinstance(lqg, dict) or set(lqg) - _LQG_KEYS:
        raise DesignFileError(f"[report] lqg must be a table with keys among "
                              f"{', '.join(sorted(_LQG_KEYS))}")
    lqg = {k: _number(lqg, k, None) for k in lqg}
    fit_row = table.get("fit", True)
    if not isinstance(fit_row, bool):
        raise DesignFileError("[report] fit must be true or false")
    settings = TableSettings(fs=spec.fs, rms_m=_number(table, "rms_m", DEFAULT_RMS_M),
                             seconds=_number(table, "seconds", DEFAULT_SECONDS),
                             seed=int(_number(table, "seed", DEFAULT_SEED, positive=False)),
                             noise_std=_number(table, "noise_std", 0.0, positive=False),
                             fit=fit_row, lqg=lqg, accuracy=spec.accuracy,
                             discretization=spec.discretization)
    conditions = [Condition(p.name, f"plant {p.name}", p, spec.plant) for p in plants]
    pulse = table.get("pulse", len(plants) >= 2)
    if not isinstance(pulse, bool):
        raise DesignFileError("[report] pulse must be true or false")
    if pulse:
        if len(plants) < 2:
            raise DesignFileError("[report] pulse needs two plants in [report] plants")
        hz = _number(table, "pulse_hz", DEFAULT_PULSE[0])
        duty = _number(table, "duty", DEFAULT_PULSE[1])
        try:
            check_pulse((plants[1], hz, duty), spec.fs)
        except EvaluationError as exc:  # a setting of the file: say where it came from
            raise DesignFileError(f"[report] {exc}") from None
        conditions.insert(0, Condition("pulse", f"{plants[0].name} / {plants[1].name} pulse "
                                       f"({hz:g} Hz, {100 * duty:g} % duty)", plants[0],
                                       spec.plant, (plants[1], hz, duty)))
    return conditions, spec.plant, settings


# -- the report -----------------------------------------------------------------------------
def write_report(spec, out_dir, *, force: bool = False, seconds: float | None = None) -> dict:
    """Write the report folder; returns {"report": path, "files": [...], "table": [...], ...}.

    Parameters
    ----------
    spec : DesignSpec or None
        The design; None reproduces the paper's setting (avgA/0.0A/2.5A at 2000 Hz).
    out_dir : path
        Folder to create. An existing non-empty folder is refused unless ``force``.
    force : bool
        Replace an existing folder's content.
    seconds : float, optional
        Override the BLWN duration (e.g. for quick tests).

    Raises
    ------
    EvaluationError
        Existing folder without ``force``, unwritable location, or a failed evaluation.
    """
    from ffgen.config.designfile import DesignSpec

    start = time.perf_counter()
    out_dir = Path(out_dir)
    _check_out_dir(out_dir, force)
    if spec is None:
        spec = DesignSpec(plant=Plant.builtin("avgA"), fs=2000.0)
        conditions, model, settings = paper_conditions(), spec.plant, TableSettings()
        paper = True
    else:
        conditions, model, settings = settings_from_spec(spec)
        paper = False
    if seconds is not None:
        if not (math.isfinite(seconds) and seconds > 0):
            raise EvaluationError(f"seconds must be positive, got {seconds!r}")
        settings = TableSettings(**{**settings.__dict__, "seconds": float(seconds)})
    parent = out_dir.resolve().parent
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=parent))
    except OSError as exc:
        raise EvaluationError(f"cannot create report folder in {str(parent)!r}: "
                              f"{exc.strerror}") from None
    try:
        table, files = _build(spec, conditions, model, settings, paper, tmp)
        _install(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {"report": str(out_dir / "report.md"), "files": sorted(files),
            "seconds_wall": time.perf_counter() - start,
            "table": [{k: r[k] for k in ("condition", "row", "controller", "lqg", "paper_key",
                                         "rms")}
                      for r in table.rows],
            "lqg_ratios": [{"condition": c, "band": list(settings.bands[k]), "ratio": q}
                           for c, k, q in lqg_ratios(table)],
            "notes": table.notes}


def _check_out_dir(out_dir: Path, force: bool) -> None:
    if out_dir.exists():
        if not out_dir.is_dir():
            raise EvaluationError(f"{str(out_dir)!r} exists and is not a folder")
        if any(out_dir.iterdir()) and not force:
            raise EvaluationError(f"report folder {str(out_dir)!r} exists and is not empty; "
                                  "use --force to replace it")
    parent = out_dir.resolve().parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise EvaluationError(f"cannot write the report: {str(parent)!r} is not a writable folder")


def _install(tmp: Path, out_dir: Path) -> None:
    """Rename the finished temporary folder to out_dir (replacing an old one last)."""
    old = None
    if out_dir.exists():
        old = out_dir.with_name(f".{out_dir.name}.old-{os.getpid()}")
        os.rename(out_dir, old)
    try:
        os.rename(tmp, out_dir)
    except OSError as exc:
        if old is not None:
            os.rename(old, out_dir)
        raise EvaluationError(f"cannot write {str(out_dir)!r}: {exc.strerror}") from None
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _build(spec, conditions, model, settings, paper, folder: Path):
    """Compute everything and write report.md + PNGs into ``folder``."""
    from ffgen.analysis import freqeval

    main = spec.design()
    designs = _Designs(settings)
    try:
        plain = designs.get(model, "bdm")
        plain = (plain.b, plain.a) == (main.b, main.a)
    except FFGenError:
        plain = False
    table = virtual_table3(conditions, model, settings, extra=None if plain else main)
    files = []
    md = []
    title = "the paper's setting (Section 5.2)" if paper else (spec.name or model.name)
    md += [f"# ffgen evaluation report: {title}", "",
           "Generated by ffgen; virtual tests on the plant models, not measurements.", ""]

    # -- the design
    md += ["## Design", "", f"- plant: `{model.describe()}` ({model.source})",
           f"- sampling: fs = {spec.fs:g} Hz",
           f"- method: {main.method}" + (f", accuracy {main.accuracy}" if main.accuracy else ""),
           f"- design name: `{main.name}`", "", _coefficient_table(main), ""]

    # -- frequency plots
    ffs = [main]
    for kind in ("bdm", "cdm", "fit"):
        if kind == "fit" and not settings.fit:
            continue
        try:
            ff = designs.get(model, kind)
        except FFGenError:
            continue
        if all(ff.b != other.b or ff.a != other.a for other in ffs):
            ffs.append(ff)
    band = min(50.0, spec.fs / 4)
    md += ["## Frequency domain", ""]
    with_target = [ff for ff in ffs if ff.target_num is not None]
    if with_target:
        freqeval.plot_controllers(with_target, folder / "controllers.png", band_hz=band)
        files.append("controllers.png")
        md += [f"Discrete controllers against the continuous inverse of {model.name} "
               f"(0-{band:g} Hz):", "", "![controllers](controllers.png)", ""]
    rates = _rate_designs(model, spec.fs, settings)
    if len(rates) > 1:
        freqeval.plot_controllers(rates, folder / "controllers_fs.png", band_hz=band,
                                  title="BDM controllers at several sampling rates (Fig. 6)")
        files.append("controllers_fs.png")
        md += ["The BDM design at several sampling rates approaches the continuous inverse as fs "
               "grows (Fig. 6):", "", "![sampling rates](controllers_fs.png)", ""]
    md += ["| Controller | plant | max magnitude error (%) | max phase error (deg) | "
           "max time-lag error (ms) |", "|---|---|---|---|---|"]
    plants = _unique([c.plant for c in conditions] + [c.pulse[0] for c in conditions if c.pulse])
    for plant in plants:
        name = f"loop_{_slug(plant.name)}.png"
        freqeval.plot_loops(ffs, folder / name, plant=plant, band_hz=band)
        files.append(name)
        for ff in ffs:
            m = freqeval.evaluate_design(ff, band, plant)["loop"]
            md.append(f"| {ff.name} | {plant.name} | {100 * m['max_mag_error']:.2f} | "
                      f"{m['max_phase_error_deg']:.2f} | {m['max_lag_error_ms']:.3f} |")
    md += ["", "Controller x sampled plant (ZOH) against the ideal 1, 0-"
           f"{band:g} Hz: the hold adds half a sample of delay ({500 / spec.fs:.3g} ms) that "
           "the stencil designs do not compensate.", ""]
    md += [f"![loop {p.name}](loop_{_slug(p.name)}.png)" for p in plants] + [""]
    if table.lqg is not None:
        name = "lqg_tracking.png"
        _plot_lqg(table.lqg, designs.get(model, "bdm"), plants, band, folder / name)
        files.append(name)
        md += ["## LQG feedback", "", _lqg_text(table.lqg, plants), "",
               f"![LQG tracking response]({name})", ""]

    # -- virtual Table 3
    s = settings
    md += ["## Virtual Table 3", "",
           f"RMS tracking error (Eq. 41, %) of virtual tests: BLWN references of "
           f"{1e3 * s.rms_m:g} mm RMS, {s.seconds:g} s, seed {s.seed}, tapered to start and end "
           f"at rest; plant driven through a zero-order hold at {s.fs:g} Hz; measured sample "
           "compared with the desired one at the same instant"
           + (f"; {1e6 * s.noise_std:g} um RMS noise on the fed-back measurement" if s.noise_std
              else "") + ".", ""]
    md.append(table3_markdown(table, paper=paper))
    if paper:
        md += ["The 'paper' columns are the measured values of the paper's Table 3 (MR damper "
               "rig); the virtual figures come from the identified linear models only.", ""]
    md += _explanations(table)
    if table.notes:
        md += ["Rows left out:", ""] + [f"- {n}" for n in table.notes] + [""]

    # -- time history during the pulse
    pulsed = [c for c in conditions if c.pulse]
    if pulsed and table.lqg is not None:
        name = "pulse_time_history.png"
        _plot_pulse(pulsed[0], designs.get(model, "bdm"), table.lqg, settings, folder / name)
        files.append(name)
        md += ["## Tracking during the current pulse (Fig. 11, virtually)", "",
               f"![pulse]({name})", ""]
    md += [f"Computed in {table.seconds_wall:.1f} s (tracking simulations).", ""]
    (folder / "report.md").write_text("\n".join(md), encoding="utf-8")
    files.append("report.md")
    return table, files


def _rate_designs(model, fs, settings):
    """BDM designs of ``model`` at fs/2, fs and 2 fs (those that can be built)."""
    from ffgen.derive.design import design
    out = []
    for rate in (fs / 2, fs, 2 * fs):
        try:
            out.append(design(model, rate, method="bdm", accuracy=settings.accuracy,
                              discretization=settings.discretization,
                              name=f"ff_bdm_{int(round(rate))}Hz"))
        except FFGenError:
            continue
    return out


def _coefficient_table(ff) -> str:
    from ffgen.report.tables import coefficient_table
    return coefficient_table(ff, fmt="markdown")


def _explanations(table: Table3) -> list:
    s = table.settings
    floors = ", ".join(f"{hold_delay_floor_percent(b, s.fs):.2f} % ({_band_label(b)})"
                       for b in s.bands)
    lines = ["How to read it:", "",
             f"- The zero-order hold delays the command by half a sample ({500 / s.fs:.3g} ms); "
             f"a pure delay of that size alone gives an RMS error of {floors}. The BDM/CDM "
             "designs invert the continuous model and leave this delay uncompensated; the "
             "ZOH-aware fit compensates it, hence its smaller errors on its own model.",
             "- Model mismatch: a controller on a plant other than its model (the average model "
             "on the 0.0 A or 2.5 A plant, and during the pulse) adds the gain and phase "
             "difference between the models; the LQG feedback removes most of it at low "
             "frequency (integral action) and less towards its crossover"
             + (f" ({table.lqg.margins()['crossover_hz']:.1f} Hz)." if table.lqg is not None
                and "crossover_hz" in table.lqg.margins() else ".")]
    ratios = lqg_ratios(table)
    if ratios:
        txt = ", ".join(f"{c} {_band_label(s.bands[k])}: {q:.2f}" for c, k, q in ratios)
        lines.append(f"- RMS error with LQG / without (same average-model BDM feedforward): {txt}.")
    return lines + [""]


def _lqg_text(lqg, plants) -> str:
    radius = ", ".join(f"{p.name} {max(abs(lqg.closed_loop_poles(p))):.4f}" for p in plants)
    figures = []
    for p in plants:
        m = lqg.margins(p)
        if "crossover_hz" in m:
            figures.append(f"{p.name}: crossover {m['crossover_hz']:.1f} Hz, phase margin "
                           f"{m['phase_margin_deg']:.0f} deg, peak sensitivity "
                           f"{m['peak_sensitivity']:.2f}")
    weights = ", ".join(f"{k} = {v:g}" for k, v in lqg.weights)
    return (f"LQG on the tracking error designed on {lqg.plant.name} ({lqg.n_states} states: "
            f"plant + input-disturbance random walk; {weights}). Closed-loop spectral radius "
            f"(< 1 = stable): {radius}. Loop: {'; '.join(figures) or 'no crossover'}. "
            "Tracking response y/r with the BDM feedforward, with and without the feedback:")


def _plot_lqg(lqg, ff, plants, band, path):
    from ffgen.analysis.freqeval import agg_pyplot, frequency_grid, response_curves
    from ffgen.analysis.simulate import sampled_freqresp
    plt = agg_pyplot()
    f = frequency_grid(band, 400)
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True)
    for plant in plants:
        alone = response_curves(f, ff.freqresp(f) * sampled_freqresp(plant, ff.fs, f))
        both = response_curves(f, lqg.tracking_response(ff, plant, f))
        line, = axes[0].plot(f, alone["magnitude"], "--", label=f"{plant.name} FF only")
        axes[0].plot(f, both["magnitude"], color=line.get_color(), label=f"{plant.name} FF + LQG")
        axes[1].plot(f, alone["lag_ms"], "--", color=line.get_color())
        axes[1].plot(f, both["lag_ms"], color=line.get_color())
    axes[0].axhline(1.0, color="k", lw=0.8)
    axes[0].set_ylabel("magnitude y/r")
    axes[1].set_ylabel("time lag (ms)")
    axes[1].set_xlabel("frequency (Hz)")
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{ff.name} with and without LQG feedback")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_pulse(cond, ff, lqg, settings, path):
    from ffgen.analysis.freqeval import agg_pyplot
    from ffgen.analysis.signals import blwn
    from ffgen.analysis.simulate import simulate_tracking
    plt = agg_pyplot()
    ref = blwn(settings.bands[0], settings.rms_m, settings.seconds, settings.seed, settings.fs)
    alone = simulate_tracking(ff, cond.plant, ref, settings.fs, pulse=cond.pulse)
    both = simulate_tracking(ff, cond.plant, ref, settings.fs, pulse=cond.pulse, feedback=lqg,
                             noise_std=settings.noise_std, seed=settings.seed)
    window = (alone.t >= 4.0) & (alone.t < 8.0)
    t = alone.t[window]
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True)
    axes[0].plot(t, 1e3 * alone.desired[window], "k", label="desired")
    axes[0].plot(t, 1e3 * alone.measured[window], label="FF only")
    axes[0].plot(t, 1e3 * both.measured[window], label="FF + LQG")
    axes[0].set_ylabel("displacement (mm)")
    axes[1].plot(t, 1e6 * alone.error[window], label="FF only")
    axes[1].plot(t, 1e6 * both.error[window], label="FF + LQG")
    high = alone.plant_index[window] * 1.0
    ax2 = axes[1].twinx()
    ax2.fill_between(t, 0, high, color="0.85", step="post", lw=0, zorder=0)
    ax2.set_ylim(0.0, 1.0)
    ax2.set_yticks([])
    axes[1].set_zorder(ax2.get_zorder() + 1)
    axes[1].patch.set_visible(False)
    axes[1].set_ylabel("error (um); grey: pulse plant")
    axes[1].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{ff.name}, {cond.label}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _unique(plants):
    out = []
    for p in plants:
        if all((p.num, p.den) != (q.num, q.den) for q in out):
            out.append(p)
    return out


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "p" if c == "." else "_" for c in name)
