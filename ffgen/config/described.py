"""The one controller a design file describes, for every command and for library users.

:func:`load_controller` reads a design file (or takes a model, or a loaded
:class:`~ffgen.config.designfile.DesignSpec`), applies the command line's overrides and decides:

* the controller: a fit (Eqs. 36-37) when the file has a ``[fit]`` table (or fit options are
  given), otherwise the stencil design, on derivative sources when ``given`` is set;
* its name, in decreasing priority: the ``name`` override (``--name``), ``[codegen] name``,
  ``[fit] name`` (for a fit), the top-level ``name``, the design's own default;
* its precision and noise options: the ``[codegen]`` table's, overridden by the command line.

``ffgen design``, ``generate``, ``table``, ``track``, ``report``, ``fit`` and ``rths`` all take
their controller from here, so for one file they all describe the same one::

    >>> from ffgen.config.described import load_controller
    >>> load_controller("avgA", design={"accuracy": 3}).controller.name
    'ff_avgA_bdm3'
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

from ffgen.analysis.precision import PrecisionOptions
from ffgen.config.designfile import DesignSpec, load_design_file
from ffgen.config.schema import CodegenTable, FitTable
from ffgen.derive.naming import check_name
from ffgen.derive.plant import as_plant
from ffgen.errors import DesignError, DesignFileError, EvaluationError, FitError

__all__ = [
    "DescribedController",
    "load_controller",
    "load_spec",
    "fit_arguments",
    "precision_options",
    "codegen_options",
    "NOISE_FIELDS",
]

_DESIGN_FIELDS = tuple(
    f.name for f in dataclasses.fields(DesignSpec) if f.name not in ("plant", "path")
)
_FIT_FIELDS = tuple(f.name for f in dataclasses.fields(FitTable))
_PRECISION_FIELDS = tuple(f.name for f in dataclasses.fields(PrecisionOptions))
_CODEGEN_FIELDS = ("name",) + _PRECISION_FIELDS + ("derivative_noise_rms",)

NOISE_FIELDS = (
    "input_bits",
    "input_range_v",
    "metres_per_volt",
    "input_noise_rms_m",
    "input_psd",
    "converters",
    "output_bits",
    "output_range_v",
    "command_per_volt",
    "band_hz",
    "derivative_noise_rms",
)
"""The options that describe the input-noise model (given: the reports predict the noise)."""


def _given(values: dict | None, known: tuple, what: str) -> dict:
    """The entries of ``values`` that are not None; TypeError for a key not in ``known``."""
    values = dict(values or {})
    unknown = [k for k in values if k not in known]
    if unknown:
        raise TypeError(f"unknown {what} option {unknown[0]!r} (known: {', '.join(known)})")
    return {k: v for k, v in values.items() if v is not None}


def load_spec(source) -> DesignSpec:
    """The settings of a design file, a model, or a DesignSpec (returned as it is).

    Parameters
    ----------
    source : str, os.PathLike or DesignSpec
        A TOML design file (a path object, or a name ending in ``.toml``), a built-in plant
        name or an expression in s (then the library's defaults), or loaded settings.
    """
    if isinstance(source, DesignSpec):
        return source
    if isinstance(source, Path) or str(source).endswith(".toml"):
        return load_design_file(source)
    return DesignSpec(plant=as_plant(source))


def fit_arguments(
    table: FitTable | None, overrides: dict | None = None, *, plant=None, path=None
) -> dict:
    """Keyword arguments of :func:`ffgen.fit.fit` from a ``[fit]`` table and overrides.

    Parameters
    ----------
    table : FitTable or None
        The design file's ``[fit]`` table (None: none).
    overrides : dict, optional
        :class:`~ffgen.config.schema.FitTable` fields given elsewhere (the command line); None
        values are not given. ``taps`` or ``iir`` replaces the table's shape (both keys).
    plant : Plant, optional
        The design's plant (None: the fit needs ``plants`` or ``frf``).
    path : str, optional
        The design file, named in messages.

    Returns
    -------
    dict
        ``taps`` or ``iir`` and the other options given, named as :func:`ffgen.fit.fit` names
        them (``delay_s`` becomes ``delay``, ``plants`` parsed); ``name`` left out.

    Raises
    ------
    DesignFileError
        ``iir`` or ``band`` without two entries.
    FitError
        No shape (taps or iir), or nothing to fit.
    """
    opts = {} if table is None else _given(dataclasses.asdict(table), _FIT_FIELDS, "[fit]")
    given = _given(overrides, _FIT_FIELDS, "fit")
    if "taps" in given or "iir" in given:
        opts.pop("taps", None)
        opts.pop("iir", None)
    opts.update(given)
    opts.pop("name", None)
    for key in ("iir", "band"):
        if key in opts and len(opts[key]) != 2:
            place = f"{path}: " if path else ""
            raise DesignFileError(f"{place}[fit] {key} must have two entries")
    if "taps" not in opts and "iir" not in opts:
        raise FitError("give --taps N (FIR) or --iir NB,NA (IIR), or taps/iir in [fit]")
    if plant is None and not opts.get("plants") and not opts.get("frf"):
        raise FitError("nothing to fit: give MODEL, --plants or --frf")
    if "iir" in opts:
        opts["iir"] = tuple(opts["iir"])
    if "delay_s" in opts:
        opts["delay"] = float(opts.pop("delay_s"))
    if "plants" in opts:
        opts["plants"] = [as_plant(p) for p in opts["plants"]]
    return opts


def precision_options(settings: dict) -> PrecisionOptions:
    """PrecisionOptions of the given fields; ``derivative_noise_rms`` (the additive noise of
    x', x'', ...) joins an A/D like x's unless ``converters`` names those inputs.

    Parameters
    ----------
    settings : dict
        :class:`~ffgen.analysis.precision.PrecisionOptions` fields, plus optionally
        ``derivative_noise_rms``: a tuple of RMS values of x', x'', ... in their own units.

    Raises
    ------
    EvaluationError
        The noise of one input given in both ``converters`` and ``derivative_noise_rms``.
    PrecisionError
        A field out of range.
    """
    settings = dict(settings)
    extra = settings.pop("derivative_noise_rms", ())
    options = PrecisionOptions(**settings)
    if not extra:
        return options
    named = {e[0] for e in options.converters}
    clash = [k for k in range(1, len(extra) + 1) if k in named]
    if clash:
        raise EvaluationError(
            f"the noise of input d{clash[0]} is given twice (--converter and "
            "--input-noise-rms): give it in one place"
        )
    x_range = options.input_range_v * options.metres_per_volt
    entries = tuple((k, options.input_bits, x_range, rms) for k, rms in enumerate(extra, 1))
    return replace(options, converters=options.converters + entries)


def _codegen_settings(table: CodegenTable | None, overrides: dict | None) -> dict:
    """The precision fields of ``[codegen]`` (lists as PrecisionOptions takes them) with the
    overrides on top."""
    settings = {}
    if table is not None:
        settings = {
            k: v
            for k, v in dataclasses.asdict(table).items()
            if k in _PRECISION_FIELDS and v is not None
        }
        if isinstance(settings.get("converters"), list):
            settings["converters"] = ",".join(settings["converters"])
    settings.update(_given(overrides, _CODEGEN_FIELDS, "codegen"))
    settings.pop("name", None)
    return settings


def codegen_options(table: CodegenTable | None, overrides: dict | None = None) -> PrecisionOptions:
    """The precision report's options of a ``[codegen]`` table and overrides.

    Parameters
    ----------
    table : CodegenTable or None
        The design file's ``[codegen]`` table (None: none).
    overrides : dict, optional
        PrecisionOptions fields (and ``derivative_noise_rms``) given elsewhere; None values
        are not given.
    """
    return precision_options(_codegen_settings(table, overrides))


@dataclass(frozen=True)
class DescribedController:
    """What a design file describes: its settings, how its controller is made, its options.

    ``spec`` holds the settings with the overrides applied and the name decided; ``fit`` the
    keyword arguments of :func:`ffgen.fit.fit` (None: the stencil design of ``spec``);
    ``options`` the precision report's options; ``noise_given`` whether any of them describes
    the noise model. The controller is made when :attr:`controller` is first read.
    """

    spec: DesignSpec
    fit: dict | None = None
    options: PrecisionOptions = field(default_factory=PrecisionOptions)
    noise_given: bool = False

    @property
    def kind(self) -> str:
        """``"fit"``, ``"sources"`` (on x, x', ...) or ``"design"`` (the stencil design)."""
        if self.fit is not None:
            return "fit"
        return "design" if self.spec.given is None else "sources"

    def build(self, progress: bool = False):
        """A new copy of the controller (the fit re-run).

        Parameters
        ----------
        progress : bool
            Show the fit's progress on stderr.
        """
        spec = self.spec
        if self.fit is None:
            return spec.design()
        from ffgen.fit import fit as fit_controller  # CasADi: only when a fit is made

        return fit_controller(spec.plant, spec.fs, name=spec.name, progress=progress, **self.fit)

    @cached_property
    def controller(self):
        """The controller: a DiscreteFeedforward or, with ``given``, a SourcedFeedforward."""
        return self.build()


def load_controller(
    source,
    *,
    design: dict | None = None,
    fit: dict | None = None,
    codegen: dict | None = None,
) -> DescribedController:
    """The one controller a design file (or model) describes, with the overrides given.

    Parameters
    ----------
    source : str, os.PathLike or DesignSpec
        A TOML design file, a built-in plant name or expression in s, or loaded settings
        (:func:`load_spec`; read as loaded from the file, so pass the loaded spec, not a
        :attr:`DescribedController.spec`, whose name is already decided).
    design : dict, optional
        Design settings (fields of :class:`~ffgen.config.designfile.DesignSpec`: ``fs``,
        ``method``, ``accuracy``, ``discretization``, ``prewarp_hz``, ``zpetc``,
        ``lowpass_order``, ``lowpass_cutoff_hz``, ``name``, ``given``, ``lead``) over the
        file's; None values are not given. ``name`` wins over every name of the file.
    fit : dict, optional
        Fit options (fields of :class:`~ffgen.config.schema.FitTable`, ``delay_s`` in
        seconds) over the file's ``[fit]`` table. Given (even empty), the controller is a fit.
    codegen : dict, optional
        Precision and noise options (fields of
        :class:`~ffgen.analysis.precision.PrecisionOptions`, ``derivative_noise_rms``,
        ``name``) over the file's ``[codegen]`` table.

    Returns
    -------
    DescribedController

    Raises
    ------
    TypeError
        An override that is not a setting of its kind.
    DesignError
        A fit asked for with derivative sources (``given`` or ``lead``).
    DesignFileError, FitError, PrecisionError, EvaluationError
        A file or option that does not check.
    """
    spec = load_spec(source)
    changes = _given(design, _DESIGN_FIELDS, "design")
    codegen_given = _given(codegen, _CODEGEN_FIELDS, "codegen")
    fitting = spec.fit is not None or fit is not None
    fit_name = spec.fit.name if spec.fit is not None else None
    fit_name = _given(fit, _FIT_FIELDS, "fit").get("name", fit_name)
    codegen_name = codegen_given.get("name", spec.codegen.name if spec.codegen else None)
    names = (changes.get("name"), codegen_name, fit_name if fitting else None, spec.name)
    name = next((n for n in names if n is not None), None)
    # the designs check their own names; a [codegen] name is checked here, as generate did
    changes["name"] = check_name(name) if name is codegen_name and name is not None else name
    spec = replace(spec, **changes)
    settings = _codegen_settings(spec.codegen, codegen_given)
    options = precision_options(settings)
    noise_given = any(k in settings for k in NOISE_FIELDS)
    if not fitting:
        return DescribedController(spec, None, options, noise_given)
    if spec.given is not None or spec.lead is not None:
        raise DesignError(
            "a [fit] controller reads x alone: given and lead are settings of derivative "
            "sources (drop them, or the [fit] table)"
        )
    return DescribedController(
        spec, fit_arguments(spec.fit, fit, plant=spec.plant, path=spec.path), options, noise_given
    )
