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
:class:`~ffgen.report.document.ReportSetup`. Writing the report is the report layer's
(:func:`ffgen.report.document.write_report`; ``ffgen report``: :mod:`ffgen.cli.report`).
"""

from __future__ import annotations

import dataclasses

from ffgen.analysis.current_pulse import check_pulse
from ffgen.checks import number_in
from ffgen.config.described import load_controller
from ffgen.config.schema import LqgTable, ReportTable
from ffgen.derive.plant import as_plant
from ffgen.errors import DesignFileError, EvaluationError, FFGenError
from ffgen.report.document import ReportSetup
from ffgen.report.virtual_table3 import (
    DEFAULT_PULSE,
    DEFAULT_RMS_M,
    DEFAULT_SECONDS,
    DEFAULT_SEED,
    Condition,
    TableSettings,
)

__all__ = ["settings_from_spec", "report_setup"]


def _positive(value, key, default, positive=True) -> float:
    """A [report] number (or its default), checked positive (or non-negative)."""
    value = default if value is None else value
    return number_in(value, f"[report] {key}", DesignFileError, 0.0, low_open=positive)


def settings_from_spec(spec):
    """(conditions, design model, TableSettings) of a DesignSpec and its ``[report]`` table.

    The loader has checked keys and types (:class:`~ffgen.config.schema.ReportTable`); this
    checks ranges and what needs the plants.

    Parameters
    ----------
    spec : DesignSpec
        The design file's settings.

    Raises
    ------
    DesignFileError
        A value out of range, a plant that does not parse, a pulse without two plants or at or
        above Nyquist.
    """
    table = spec.report or ReportTable()
    if table.plants is None:
        plants = [spec.plant]
    elif not table.plants:
        raise DesignFileError("[report] plants must be a non-empty list of models")
    else:
        try:
            plants = [as_plant(p) for p in table.plants]
        except FFGenError as exc:
            raise DesignFileError(f"[report] plants: {exc}") from None
    # an expression has the generic name "plant": number them for the table
    plants = [
        p.with_name(f"plant{i + 1}") if p.name == "plant" else p for i, p in enumerate(plants)
    ]
    lqg = {
        f.name: _positive(getattr(table.lqg, f.name), f.name, None)
        for f in dataclasses.fields(LqgTable)
        if table.lqg is not None and getattr(table.lqg, f.name) is not None
    }
    seed = DEFAULT_SEED if table.seed is None else table.seed
    if seed < 0:
        raise DesignFileError(f"[report] seed must be a non-negative integer, got {seed}")
    settings = TableSettings(
        fs=spec.fs,
        rms_m=_positive(table.rms_m, "rms_m", DEFAULT_RMS_M),
        seconds=_positive(table.seconds, "seconds", DEFAULT_SECONDS),
        seed=seed,
        noise_std=_positive(table.noise_std, "noise_std", 0.0, False),
        fit=table.fit is not False,
        lqg=lqg,
        accuracy=spec.accuracy,
        discretization=spec.discretization,
    )
    conditions = [Condition(p.name, f"plant {p.name}", p, spec.plant) for p in plants]
    pulse = table.pulse if table.pulse is not None else len(plants) >= 2
    if pulse:
        if len(plants) < 2:
            raise DesignFileError("[report] pulse needs two plants in [report] plants")
        hz = _positive(table.pulse_hz, "pulse_hz", DEFAULT_PULSE[0])
        duty = _positive(table.duty, "duty", DEFAULT_PULSE[1])
        try:
            check_pulse((plants[1], hz, duty), spec.fs)
        except EvaluationError as exc:  # a setting of the file: say where it came from
            raise DesignFileError(f"[report] {exc}") from None
        conditions.insert(
            0,
            Condition(
                "pulse",
                f"{plants[0].name} / {plants[1].name} pulse ({hz:g} Hz, {100 * duty:g} % duty)",
                plants[0],
                spec.plant,
                (plants[1], hz, duty),
            ),
        )
    return conditions, spec.plant, settings


def report_setup(spec) -> ReportSetup:
    """The :class:`~ffgen.report.document.ReportSetup` of a DesignSpec: the controller the file
    describes (:func:`~ffgen.config.described.load_controller`), and the conditions and settings
    of its ``[report]`` table (:func:`settings_from_spec`).

    Parameters
    ----------
    spec : DesignSpec
        The design file's settings.
    """
    conditions, model, settings = settings_from_spec(spec)
    ctrl = load_controller(spec).controller  # the fit of a [fit] table, as generate emits
    return ReportSetup(ctrl, model, tuple(conditions), settings, spec.name or model.name)
