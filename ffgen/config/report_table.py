"""The ``[report]`` table of a design file: what ``ffgen report`` evaluates.

::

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

:func:`settings_from_spec` turns a :class:`~ffgen.config.designfile.DesignSpec` and this table
into the plain arguments of the report (conditions, design model,
:class:`~ffgen.report.virtual_table3.TableSettings`); :func:`report_setup` adds the design into a
:class:`~ffgen.report.document.ReportSetup`, and :func:`write_design_report` writes the report
of a spec (None: the paper's setting).
"""

from __future__ import annotations

import math

from ffgen.analysis.current_pulse import check_pulse
from ffgen.derive.plant import Plant, as_plant
from ffgen.errors import DesignFileError, EvaluationError, FFGenError
from ffgen.report.document import ReportSetup, write_report
from ffgen.report.virtual_table3 import (
    DEFAULT_PULSE,
    DEFAULT_RMS_M,
    DEFAULT_SECONDS,
    DEFAULT_SEED,
    Condition,
    TableSettings,
)

__all__ = ["settings_from_spec", "report_setup", "write_design_report"]

_REPORT_KEYS = {"plants", "pulse", "pulse_hz", "duty", "rms_m", "seconds", "seed", "noise_std",
                "fit", "lqg"}
_LQG_KEYS = {"q", "r", "process_noise", "measurement_noise"}


def _number(table, key, default, positive=True):
    """``table[key]`` (or ``default``) as a float, checked positive (or non-negative)."""
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or (value <= 0 if positive else value < 0):
        sign = "positive" if positive else "non-negative"
        raise DesignFileError(f"[report] {key} must be a {sign} number, got {value!r}")
    return float(value)


def settings_from_spec(spec):
    """(conditions, design model, TableSettings) of a DesignSpec and its ``[report]`` table.

    Raises
    ------
    DesignFileError
        Unknown keys, a value of the wrong type or range, a pulse without two plants or at or
        above Nyquist.
    """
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


def report_setup(spec) -> ReportSetup:
    """The :class:`~ffgen.report.document.ReportSetup` of a DesignSpec: its design, and the
    conditions and settings of its ``[report]`` table (:func:`settings_from_spec`)."""
    conditions, model, settings = settings_from_spec(spec)
    return ReportSetup(spec.design(), model, tuple(conditions), settings,
                       spec.name or model.name)


def write_design_report(spec, out_dir, *, force: bool = False,
                        seconds: float | None = None) -> dict:
    """:func:`ffgen.report.document.write_report` of a DesignSpec (None: the paper's setting).

    Raises
    ------
    DesignFileError
        A bad ``[report]`` table (nothing is written).
    EvaluationError
        See :func:`ffgen.report.document.write_report`.
    """
    setup = None if spec is None else report_setup(spec)
    return write_report(setup, out_dir, force=force, seconds=seconds)
