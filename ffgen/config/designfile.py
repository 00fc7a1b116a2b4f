"""Design settings (:class:`DesignSpec`) from a TOML design file or from CLI options.

The schema is :mod:`ffgen.config.schema` (one dataclass per table, see the README for an
example); :func:`load_design_file` reads the file with the strict loader of
:mod:`ffgen.config.loader`, resolves the ``[plant]`` table into a :class:`Plant` and keeps the
other tables, typed, for the commands that read them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from ffgen.config.loader import load_table
from ffgen.config.schema import (
    CodegenTable,
    DesignTable,
    FitTable,
    PlantTable,
    ReportTable,
    TrackTable,
)
from ffgen.defaults import default_field
from ffgen.derive.design import design
from ffgen.derive.plant import Plant, as_plant
from ffgen.derive.sources import design_sources
from ffgen.errors import DesignError, DesignFileError, FFGenError
from ffgen.files.limits import MiB
from ffgen.files.toml import read_toml

__all__ = ["DesignSpec", "load_design_file", "plant_from_table", "MAX_DESIGN_FILE_BYTES"]

MAX_DESIGN_FILE_BYTES = 1 * MiB
"""A design file (or a plant file it references) larger than 1 MiB is refused unread."""

_PLANT_FORMS = (("model",), ("num", "den"), ("zeros", "poles", "gain"), ("physical",), ("file",))


@dataclass(frozen=True)
class DesignSpec:
    """Everything :func:`ffgen.derive.design.design` needs, plus the other tables, typed.

    ``given`` (highest derivative the integrator provides, 0..3; None: the classic design on
    x alone) and ``lead`` (samples of delay to compensate, e.g. "1/2") select the
    derivative-source design of :func:`ffgen.derive.sources.design_sources`.
    """

    plant: Plant
    fs: float = default_field("ffgen.fs")
    method: str = "bdm"
    accuracy: int = 2
    discretization: str = "tustin"
    prewarp_hz: float = 0.0
    zpetc: bool = False
    lowpass_order: int | None = None
    lowpass_cutoff_hz: float | None = None
    name: str | None = None
    given: int | None = None
    lead: str | float | None = None
    codegen: CodegenTable | None = None
    fit: FitTable | None = None
    track: TrackTable | None = None
    report: ReportTable | None = None
    path: str | None = None

    def design_kwargs(self) -> dict:
        """The keyword arguments of :func:`ffgen.derive.design.design` these settings give."""
        return dict(
            fs=self.fs,
            method=self.method,
            accuracy=self.accuracy,
            discretization=self.discretization,
            prewarp_hz=self.prewarp_hz,
            zpetc=self.zpetc,
            lowpass_order=self.lowpass_order,
            lowpass_cutoff_hz=self.lowpass_cutoff_hz,
            name=self.name,
        )

    def design(self):
        """The stencil design these settings describe: a DiscreteFeedforward, or with
        ``given`` set a :class:`~ffgen.derive.sources.SourcedFeedforward`."""
        if self.given is None:
            if self.lead is not None:
                raise DesignError(
                    f"a lead of {self.lead} samples is a setting of derivative sources: "
                    "give the highest derivative given too (--given N)"
                )
            return design(self.plant, **self.design_kwargs())
        return self.design_sources()

    def design_sources(self):
        """The derivative-source design (``given`` set; BDM beyond the highest given)."""
        given = self.given
        if isinstance(given, bool) or not isinstance(given, int):
            raise DesignError(f"the highest derivative given must be an integer, got {given!r}")
        if self.method != "bdm":
            raise DesignError(
                f"derivative sources take the derivatives beyond the given ones from "
                f"backward differences: method must be bdm, not {self.method}"
            )
        if self.zpetc or self.lowpass_order is not None or self.lowpass_cutoff_hz is not None:
            raise DesignError("derivative sources have no ZPETC or low-pass variant")
        order = len(self.plant.den) - 1
        if given > order:
            raise DesignError(
                f"given = {given} offers x^({given}), but the inverse of {self.plant.name!r} "
                f"(order {order}) uses derivatives up to {order}: give at most {order}"
            )
        lead = self.lead if self.lead is not None else 0
        if isinstance(lead, float):  # 0.1 means 1/10, not its binary neighbour
            lead = repr(lead)
        return design_sources(
            self.plant, self.fs, given=given, accuracy=self.accuracy, lead=lead, name=self.name
        )


def _read_toml(path: Path) -> dict:
    return read_toml(path, "design file", DesignFileError, MAX_DESIGN_FILE_BYTES)


def plant_from_table(table: str | PlantTable, path, name: str = "plant", depth: int = 0) -> Plant:
    """The plant of a (loaded) ``[plant]`` table of the design file ``path``.

    Parameters
    ----------
    table : str or PlantTable
        A model string (built-in name or expression in s) or the loaded table.
    path : str or Path
        The design file (for messages; a ``file`` entry is already resolved against it).
    name : str
        The plant's name when the table gives none.
    depth : int
        How many ``file`` references led here (more than 4 are refused).

    Raises
    ------
    DesignFileError
        Not exactly one of the plant forms, or ``file`` references nested too deeply.
    """
    if isinstance(table, str):
        return as_plant(table)
    given = tuple(
        f.name
        for f in dataclasses.fields(table)
        if f.name not in ("name", "source") and getattr(table, f.name) is not None
    )
    name = table.name or name
    source = table.source or "design file"
    if given == ("model",):
        plant = as_plant(table.model)
        return plant.with_name(table.name) if table.name else plant
    if given == ("num", "den"):
        return Plant.from_coeffs(table.num, table.den, name, source)
    if given == ("zeros", "poles", "gain"):
        return Plant.from_zpk(table.zeros, table.poles, table.gain, name)
    if given == ("physical",):
        return Plant.from_physical(**dataclasses.asdict(table.physical), name=name)
    if given == ("file",):
        if depth > 4:
            raise DesignFileError("[plant] file references nest too deeply")
        inner_path = Path(table.file).resolve()
        data = _read_toml(inner_path)
        if "plant" not in data:
            raise DesignFileError(f"{inner_path}: no [plant] table")
        inner = data["plant"]
        if isinstance(inner, dict):
            inner = load_table(PlantTable, inner, inner_path, "plant")
        elif not isinstance(inner, str):
            raise DesignFileError(f"{inner_path}: [plant] must be a table or a model string")
        return plant_from_table(inner, inner_path, name, depth + 1)
    forms = ", ".join("+".join(f) for f in _PLANT_FORMS)
    raise DesignFileError(
        f"{path}: [plant] needs exactly one of: {forms} (found: {', '.join(given) or 'none'})"
    )


def load_design_file(path) -> DesignSpec:
    """Read and check a TOML design file (every table, strictly).

    The settings are the file's; which controller they describe (with ``[fit]``,
    ``[codegen]`` and the command line's overrides) is
    :func:`ffgen.config.described.load_controller`'s to decide.

    Parameters
    ----------
    path : str or Path
        The TOML design file (at most :data:`MAX_DESIGN_FILE_BYTES`).

    Raises
    ------
    DesignFileError
        A file that cannot be read, an unknown key, a value of the wrong type, no ``[plant]``.
    """
    path = Path(path)
    data = _read_toml(path)
    if "plant" not in data:
        raise DesignFileError(f"{path}: no [plant] table")
    top = load_table(DesignTable, data, path)
    try:
        plant = plant_from_table(top.plant, path)
    except DesignFileError:
        raise
    except FFGenError as exc:
        raise type(exc)(f"{path}: [plant]: {exc}") from None
    given = {
        k: getattr(top, k)
        for k in (
            "fs",
            "method",
            "accuracy",
            "discretization",
            "prewarp_hz",
            "zpetc",
            "name",
            "given",
            "lead",
        )
        if getattr(top, k) is not None
    }
    if top.lowpass is not None:
        given.update(lowpass_order=top.lowpass.order, lowpass_cutoff_hz=top.lowpass.cutoff_hz)
    return DesignSpec(
        plant=plant,
        codegen=top.codegen,
        fit=top.fit,
        track=top.track,
        report=top.report,
        path=str(path),
        **given,
    )
