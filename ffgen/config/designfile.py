"""Design settings (:class:`DesignSpec`) from a TOML design file or from CLI options.

Schema (all keys optional except the plant; see the README)::

    name = "avgA_bdm2"          # design name, a C identifier
    fs = 2000.0                 # Hz
    method = "bdm"              # bdm | cdm | lowpass | proper
    accuracy = 2                # BDM accuracy order
    discretization = "tustin"   # tustin | matched, for the proper parts
    prewarp_hz = 0.0            # Tustin prewarp frequency (0: none)
    zpetc = false               # ZPETC (Eqs. 16-20) for right-half-plane zeros

    [plant]                     # exactly one of: model | num + den | zeros + poles + gain
    model = "avgA"              #   | physical | file
    # num = [1.6e7]; den = [1, 402.1, 144085.68, 16095370]   (descending powers of s)
    # zeros = []; poles = [-151.7, ...]; gain = 1.6e7
    # physical = {K_p = .., K_q = .., K_c = .., A = .., V_t = .., beta_e = .., m = .., c = .., k = ..}
    # file = "plant.toml"       # another TOML file with a [plant] table (relative to this file)

    [lowpass]                   # method = "lowpass" (Eq. 11)
    order = 3
    cutoff_hz = 100.0

Other tables (``[codegen]``, ``[fit]``, ``[track]``, ...) are passed through untouched in
``DesignSpec.sections`` for the commands that read them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from ffgen.errors import DesignFileError, FFGenError
from ffgen.derive.design import DISCRETIZATIONS, METHODS
from ffgen.derive.plant import Plant, as_plant

__all__ = ["DesignSpec", "load_design_file", "plant_from_table", "METHODS", "DISCRETIZATIONS"]

_TOP_KEYS = {"name", "fs", "method", "accuracy", "discretization", "prewarp_hz", "zpetc",
             "plant", "lowpass"}


@dataclass(frozen=True)
class DesignSpec:
    """Everything :func:`ffgen.derive.design.design` needs, plus pass-through tables."""

    plant: Plant
    fs: float = 2000.0
    method: str = "bdm"
    accuracy: int = 2
    discretization: str = "tustin"
    prewarp_hz: float = 0.0
    zpetc: bool = False
    lowpass_order: int | None = None
    lowpass_cutoff_hz: float | None = None
    name: str | None = None
    sections: dict = field(default_factory=dict, compare=False)
    path: str | None = None

    def design_kwargs(self) -> dict:
        return dict(fs=self.fs, method=self.method, accuracy=self.accuracy,
                    discretization=self.discretization, prewarp_hz=self.prewarp_hz,
                    zpetc=self.zpetc, lowpass_order=self.lowpass_order,
                    lowpass_cutoff_hz=self.lowpass_cutoff_hz, name=self.name)

    def design(self):
        from ffgen.derive.design import design
        return design(self.plant, **self.design_kwargs())


def _read_toml(path: Path) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except OSError as exc:
        raise DesignFileError(f"cannot read design file {str(path)!r}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise DesignFileError(f"{path}: not valid TOML ({exc})") from None


def plant_from_table(table, base: Path, name: str = "plant", depth: int = 0) -> Plant:
    """A plant from a ``[plant]`` table (see the module docstring)."""
    if isinstance(table, str):
        return as_plant(table)
    if not isinstance(table, dict):
        raise DesignFileError("[plant] must be a table or a model string")
    name = str(table.get("name", name))
    keys = {"model", "num", "den", "zeros", "poles", "gain", "physical", "file"} & table.keys()
    try:
        if keys == {"model"}:
            plant = as_plant(str(table["model"]))
            return plant.with_name(str(table["name"])) if "name" in table else plant
        if keys == {"num", "den"}:
            return Plant.from_coeffs(table["num"], table["den"], name, "design file")
        if keys == {"zeros", "poles", "gain"}:
            return Plant.from_zpk(table["zeros"], table["poles"], table["gain"], name)
        if keys == {"physical"}:
            return Plant.from_physical(**table["physical"], name=name)
        if keys == {"file"}:
            if depth > 4:
                raise DesignFileError("[plant] file references nest too deeply")
            path = (base / str(table["file"])).resolve()
            inner = _read_toml(path).get("plant")
            if inner is None:
                raise DesignFileError(f"{path}: no [plant] table")
            return plant_from_table(inner, path.parent, name, depth + 1)
    except TypeError as exc:
        raise DesignFileError(f"[plant]: {exc}") from None
    raise DesignFileError("[plant] needs exactly one of: model, num+den, zeros+poles+gain, "
                          f"physical, file (found: {', '.join(sorted(keys)) or 'none'})")


def load_design_file(path) -> DesignSpec:
    """Read and validate a TOML design file."""
    path = Path(path)
    data = _read_toml(path)
    if "plant" not in data:
        raise DesignFileError(f"{path}: no [plant] table")
    try:
        plant = plant_from_table(data["plant"], path.parent)
    except DesignFileError:
        raise
    except FFGenError as exc:
        raise type(exc)(f"{path}: [plant]: {exc}") from None
    lowpass = data.get("lowpass", {})
    if not isinstance(lowpass, dict):
        raise DesignFileError(f"{path}: [lowpass] must be a table")
    sections = {k: v for k, v in data.items() if k not in _TOP_KEYS}
    spec = DesignSpec(
        plant=plant,
        fs=_number(data, "fs", 2000.0, path),
        method=str(data.get("method", "bdm")),
        accuracy=_integer(data, "accuracy", 2, path),
        discretization=str(data.get("discretization", "tustin")),
        prewarp_hz=_number(data, "prewarp_hz", 0.0, path),
        zpetc=bool(data.get("zpetc", False)),
        lowpass_order=_integer(lowpass, "order", None, path),
        lowpass_cutoff_hz=_number(lowpass, "cutoff_hz", None, path),
        name=str(data["name"]) if "name" in data else None,
        sections=sections, path=str(path))
    return spec


def _number(table, key, default, path):
    value = table.get(key, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise DesignFileError(f"{path}: {key} must be a finite number")
    return float(value)


def _integer(table, key, default, path):
    value = table.get(key, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise DesignFileError(f"{path}: {key} must be an integer")
    return value
