"""The virtual Table 3: RMS tracking errors of virtual tests, row x band x condition.

Rows none / CDM / BDM / fitted FIR / mismatched / with LQG; columns the RMS tracking error
(Eq. 41, percent) for 0-5 Hz and 0-15 Hz band-limited white noise; conditions a plant each
(constant current) and the current pulse. Every entry is a tracking simulation
(:func:`ffgen.analysis.simulate.simulate_tracking`, ZOH) of a design on a plant.

:func:`paper_conditions` is the paper's setting (Section 5.2): the three identified models
(Eqs. 38-40) at 2000 Hz; the constant 0.0 A and 2.5 A conditions use controllers designed on
their own model, the pulse uses the average model, and every LQG row uses the average model
for both the feedforward and the feedback, as in the paper's Table 2. :data:`PAPER_TABLE3`
holds the paper's measured values to print beside the virtual ones.

Examples
--------
>>> round(hold_delay_floor_percent((0.0, 5.0), 2000.0), 2)
0.45
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from ffgen.analysis.signals import blwn
from ffgen.analysis.simulate import simulate_tracking
from ffgen.defaults import default_field, defaults
from ffgen.derive.design import design
from ffgen.derive.plant import Plant
from ffgen.designers.lqg import design_lqg
from ffgen.errors import FFGenError
from ffgen.fit.fitting import fit
from ffgen.progress import progress as progress_bar

__all__ = [
    "BANDS",
    "DEFAULT_RMS_M",
    "DEFAULT_SECONDS",
    "DEFAULT_SEED",
    "DEFAULT_PULSE",
    "FIT_TAPS",
    "PAPER_TABLE3",
    "Condition",
    "TableSettings",
    "Table3",
    "DesignCache",
    "paper_conditions",
    "virtual_table3",
    "simulations",
    "hold_delay_floor_percent",
    "lqg_ratios",
    "band_label",
    "table3_markdown",
]

BANDS = ((0.0, 5.0), (0.0, 15.0))
# The paper gives no RMS for the tracking records; 0.254 mm is its identification RMS. In a
# linear noise-free simulation the RMS error in percent does not depend on the amplitude.
DEFAULT_RMS_M = defaults["reference.rms_m"]
DEFAULT_SECONDS = 30.0  # 15 periods of the 0.5 Hz pulse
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

    key: str  # "pulse", "0.0A", ...
    label: str  # "0.0 A <-> 2.5 A pulse (0.5 Hz, 50 %)"
    plant: Plant
    model: Plant
    pulse: tuple | None = None  # (plant2, freq_hz, duty)


@dataclass(frozen=True)
class TableSettings:
    """How the virtual Table 3 is computed.

    Attributes
    ----------
    fs : float
        Sampling rate (Hz) of the designs and the simulations.
    bands : tuple of (float, float)
        BLWN bands in Hz, one column each.
    rms_m, seconds, seed : float, float, int
        RMS (m), duration (s) and seed of the BLWN references.
    noise_std : float
        Noise (m RMS) on the measurement fed back to the LQG.
    fit : bool
        Add the fitted FIR row.
    lqg : dict
        Keyword arguments of :func:`ffgen.designers.lqg.design_lqg` (weights).
    accuracy : int
        Accuracy order of the stencil designs.
    discretization : str
        Discretization of the stencil designs.
    """

    fs: float = default_field("ffgen.fs")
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
    return [
        Condition(
            "pulse",
            f"0.0 A / 2.5 A pulse ({hz:g} Hz, {100 * duty:g} % duty)",
            p0,
            avg,
            (p25, hz, duty),
        ),
        Condition("0.0A", "constant 0.0 A", p0, p0),
        Condition("2.5A", "constant 2.5 A", p25, p25),
    ]


# -- controllers ----------------------------------------------------------------------------
class DesignCache:
    """Controllers designed once per (model, kind) and reused across conditions and bands.

    ``kind`` is "bdm" or "cdm" (stencil designs with the settings' accuracy and
    discretization), "fit" (a ZOH-aware FIR fit) or "lqg" (the LQG feedback); a design that
    cannot be built raises its FFGenError.
    """

    def __init__(self, settings: TableSettings):
        self.settings = settings
        self.cache = {}

    def get(self, model: Plant, kind: str):
        key = (model.num, model.den, kind)
        if key not in self.cache:
            self.cache[key] = self._make(model, kind)
        return self.cache[key]

    def _make(self, model, kind):
        s = self.settings
        if kind in ("bdm", "cdm"):
            return design(
                model, s.fs, method=kind, accuracy=s.accuracy, discretization=s.discretization
            )
        if kind == "fit":
            # ZOH-aware FIR fit: it also compensates the hold's half-sample delay.
            return fit(model, s.fs, taps=FIT_TAPS, zoh=True)
        if kind == "lqg":
            return design_lqg(model, s.fs, **s.lqg)
        raise ValueError(kind)


def _row_plan(condition: Condition, design_model: Plant, fit: bool, extra=None):
    """(row label, controller model, feedforward kind or None, with LQG) for one condition."""
    own, avg = condition.model.name, design_model.name
    plan = [
        ("None", None, None, False),
        (f"G_FF,{own} CDM", condition.model, "cdm", False),
        (f"G_FF,{own} BDM", condition.model, "bdm", False),
    ]
    if fit:
        plan.append((f"G_FF,{own} fitted FIR{FIT_TAPS}", condition.model, "fit", False))
    if (condition.model.num, condition.model.den) != (design_model.num, design_model.den):
        plan.append((f"G_FF,{avg} BDM (mismatched)", design_model, "bdm", False))
    if extra is not None:
        plan.append(
            (f"G_FF,{avg} {extra.method} (design {extra.name})", design_model, "extra", False)
        )
    plan += [
        (f"G_FF,{avg} CDM + LQG", design_model, "cdm", True),
        (f"G_FF,{avg} BDM + LQG", design_model, "bdm", True),
    ]
    return plan


def _paper_key(label: str) -> str:
    for tail in ("CDM + LQG", "BDM + LQG", "CDM", "BDM"):
        if label.endswith(tail):
            return tail
    return "none" if label == "None" else ""


def simulations(
    conditions, design_model: Plant, settings: TableSettings | None = None, extra=None
) -> int:
    """Number of tracking simulations :func:`virtual_table3` runs at most (rows that cannot
    be built are left out, so it may run fewer).

    Parameters
    ----------
    conditions : sequence of Condition
        The specimen conditions.
    design_model : Plant
        The model the common controllers are designed on.
    settings : TableSettings, optional
        How the table is computed.
    extra : DiscreteFeedforward, optional
        A further design.
    """
    settings = settings or TableSettings()
    return len(settings.bands) * sum(
        len(_row_plan(c, design_model, settings.fit, extra)) for c in conditions
    )


def virtual_table3(
    conditions,
    design_model: Plant,
    settings: TableSettings | None = None,
    progress=None,
    extra=None,
) -> Table3:
    """Run every row x band x condition; RMS error of Eq. 41 in percent.

    ``extra``: a further DiscreteFeedforward (the user's own design, e.g. a low-pass inverse)
    evaluated on every condition. ``progress``: True draws a progress bar on stderr
    (:func:`ffgen.progress.progress`); a callable is called with each finished row.

    Rows that cannot be built (a CDM for a model that is not three-pole, a fit that fails, an
    LQG the model does not allow) are left out with a note.

    Parameters
    ----------
    conditions : sequence of Condition
        The specimen conditions (columns of the table).
    design_model : Plant
        The model the common controllers are designed on.
    settings : TableSettings, optional
        How the table is computed (default: the paper's).
    progress : bool or callable, optional
        True: a progress bar on stderr; a callable: called with each finished row.
    extra : DiscreteFeedforward, optional
        A further design evaluated on every condition.
    """
    settings = settings or TableSettings()
    start = time.perf_counter()
    designs = DesignCache(settings)
    if extra is not None:
        designs.cache[(design_model.num, design_model.den, "extra")] = extra
    refs = [
        blwn(band, settings.rms_m, settings.seconds, settings.seed, settings.fs)
        for band in settings.bands
    ]
    plan = [
        (cond, row)
        for cond in conditions
        for row in _row_plan(cond, design_model, settings.fit, extra)
    ]
    rows, notes, lqg = [], [], None
    for cond, (label, model, kind, with_lqg) in progress_bar(
        plan, len(plan), "virtual Table 3", progress is True, "row"
    ):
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
            run = simulate_tracking(
                ff,
                cond.plant,
                ref,
                settings.fs,
                pulse=cond.pulse,
                feedback=feedback,
                noise_std=settings.noise_std if feedback else 0.0,
                seed=settings.seed,
            )
            metrics.append(run.metrics())
        rows.append(
            {
                "condition": cond.key,
                "condition_label": cond.label,
                "row": label,
                "controller": ff.name if ff is not None else "none",
                "lqg": with_lqg,
                "paper_key": _paper_key(label),
                "rms": [m["rms_error_percent"] for m in metrics],
                "metrics": metrics,
            }
        )
        if callable(progress):
            progress(rows[-1])
    return Table3(settings, design_model, rows, notes, lqg, time.perf_counter() - start)


def hold_delay_floor_percent(band_hz, fs: float) -> float:
    """RMS error (%) a pure half-sample delay (the ZOH) alone causes on flat BLWN in the band:
    |1 - e^{-j w dt/2}| ~ w dt/2, averaged in power over the band.

    Parameters
    ----------
    band_hz : (float, float)
        The BLWN band in Hz.
    fs : float
        Sampling rate in Hz.
    """
    lo, hi = band_hz
    tau = 0.5 / fs
    # mean of (2 pi f tau)^2 over [lo, hi]
    mean_sq = (2 * math.pi * tau) ** 2 * (hi**3 - lo**3) / (3 * (hi - lo))
    return 100.0 * math.sqrt(mean_sq)


def lqg_ratios(table: Table3) -> list:
    """(condition, band index, ratio) of 'avgA BDM + LQG' over 'avgA BDM' where the plant is
    not the design model (the pulse, and the mismatched constant conditions).

    Parameters
    ----------
    table : Table3
        The computed table.
    """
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


def band_label(band) -> str:
    """'0-5 Hz BLWN' for the band (0, 5).

    Parameters
    ----------
    band : (float, float)
        The band in Hz.
    """
    return f"{band[0]:g}-{band[1]:g} Hz BLWN"


def table3_markdown(table: Table3, paper: bool = False) -> str:
    """The table in Markdown; with ``paper=True`` the paper's measured values beside it.

    Parameters
    ----------
    table : Table3
        The computed table.
    paper : bool
        Put the paper's measured values beside it.
    """
    bands = table.settings.bands
    header = ["Condition", "Controller"] + [f"RMS error (%) {band_label(b)}" for b in bands]
    if paper:
        header += [f"paper {band_label(b)}" for b in bands]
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
