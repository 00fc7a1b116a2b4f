"""Every table of a design file, declared once as a typed, frozen dataclass.

The annotations are the schema: :func:`ffgen.config.loader.load_table` reads a TOML table into
one of these classes, rejecting unknown keys (with the closest valid key suggested) and values of
the wrong type (no coercion: ``zpetc = "false"`` is a string, not a bool). ``None`` means "not
given", so command-line options and the defaults of the library can fill in. A field whose
metadata has ``path=True`` is a file name, resolved relative to the design file's folder.

Later tables ([noise], [bank], ...) are added here and to :class:`DesignTable`, nowhere else.
"""

from dataclasses import dataclass, field
from typing import Literal, Optional, Union

from ffgen.derive.design import DISCRETIZATIONS, METHODS

__all__ = ["DesignTable", "PlantTable", "PhysicalTable", "LowpassTable", "CodegenTable",
           "FitTable", "TrackTable", "BlwnTable", "PulseTable", "ReportTable", "LqgTable",
           "IdentificationTable", "FrameFile", "ControllerFile"]

Method = Literal[METHODS]
Discretization = Literal[DISCRETIZATIONS]


def path_field():
    """A file name, relative to the design file's folder."""
    return field(default=None, metadata={"path": True})


@dataclass(frozen=True)
class PhysicalTable:
    """Eq. 7's servo-valve, actuator and specimen parameters (SI units)."""

    K_p: float
    K_q: float
    K_c: float
    A: float
    V_t: float
    beta_e: float
    m: float
    c: float
    k: float


@dataclass(frozen=True)
class PlantTable:
    """``[plant]``: exactly one of model | num + den | zeros + poles + gain | physical | file."""

    name: Optional[str] = None
    source: Optional[str] = None        # written by ``ffgen identify``: where the model came from
    model: Optional[str] = None         # a built-in name or an expression in s
    num: Optional[list[float]] = None   # descending powers of s
    den: Optional[list[float]] = None
    zeros: Optional[list[float]] = None  # rad/s
    poles: Optional[list[float]] = None
    gain: Optional[float] = None
    physical: Optional[PhysicalTable] = None
    file: Optional[str] = path_field()  # another TOML file with a [plant] table


@dataclass(frozen=True)
class LowpassTable:
    """``[lowpass]``: the Butterworth filter of the low-pass inverse (Eq. 11)."""

    order: Optional[int] = None
    cutoff_hz: Optional[float] = None


@dataclass(frozen=True)
class CodegenTable:
    """``[codegen]``: what ``ffgen generate`` writes, and the precision report's inputs."""

    name: Optional[str] = None
    targets: Optional[Union[str, list[str]]] = None
    out: Optional[str] = path_field()
    precision: Optional[Literal["double", "float"]] = None
    force_float: Optional[bool] = None
    input_bits: Optional[int] = None
    input_range_v: Optional[float] = None
    metres_per_volt: Optional[float] = None
    input_magnitude_m: Optional[float] = None
    float_bound: Optional[float] = None
    double_bound: Optional[float] = None
    noise_warn_fraction: Optional[float] = None
    realization: Optional[Literal["direct", "difference"]] = None
    bank: Optional[list[str]] = None  # ["NAME=MODEL", ...]: one C unit switched by <name>_select


@dataclass(frozen=True)
class FitTable:
    """``[fit]``: a CasADi fit (Eqs. 36-37) instead of the stencil design."""

    taps: Optional[int] = None
    iir: Optional[list[int]] = None     # [nb, na]
    band: Optional[list[float]] = None  # [low, high] in Hz
    grid: Optional[int] = None
    objective: Optional[Literal["ls", "minimax"]] = None
    delay_s: Optional[float] = None
    zoh: Optional[bool] = None
    frf: Optional[str] = path_field()
    plants: Optional[list[str]] = None
    rho: Optional[float] = None
    noise_gain_max: Optional[float] = None
    dc: Optional[bool] = None
    name: Optional[str] = None


@dataclass(frozen=True)
class BlwnTable:
    """Band-limited white noise reference of ``[track]``."""

    band: Optional[Union[float, list[float]]] = None  # high, or [low, high] in Hz
    rms: Optional[float] = None
    seconds: Optional[float] = None
    seed: Optional[int] = None


@dataclass(frozen=True)
class PulseTable:
    """The current pulse of Table 3: switch to ``plant`` at ``hz`` with ``duty``."""

    plant: str
    hz: float = 0.5
    duty: float = 0.5


@dataclass(frozen=True)
class TrackTable:
    """``[track]``: the virtual tracking test."""

    plant: Optional[str] = None
    reference: Optional[str] = path_field()
    blwn: Optional[Union[str, BlwnTable]] = None
    hold: Optional[Literal["zoh", "none"]] = None
    pulse: Optional[PulseTable] = None
    noise: Optional[float] = None
    feedback: Optional[Literal["none", "lqg"]] = None
    initial: Optional[Literal["rest", "steady"]] = None
    taper: Optional[float] = None
    feedforward: Optional[bool] = None


@dataclass(frozen=True)
class LqgTable:
    """LQG weights and noise intensities (Section 3.2)."""

    q: Optional[float] = None
    r: Optional[float] = None
    process_noise: Optional[float] = None
    measurement_noise: Optional[float] = None


@dataclass(frozen=True)
class ReportTable:
    """``[report]``: the evaluation report and its virtual Table 3."""

    plants: Optional[list[str]] = None
    pulse: Optional[bool] = None
    pulse_hz: Optional[float] = None
    duty: Optional[float] = None
    rms_m: Optional[float] = None
    seconds: Optional[float] = None
    seed: Optional[int] = None
    noise_std: Optional[float] = None
    fit: Optional[bool] = None
    lqg: Optional[LqgTable] = None


@dataclass(frozen=True)
class IdentificationTable:
    """``[identification]``: how ``ffgen identify`` made the plant (a record; not read back)."""

    records: Optional[list[str]] = None
    fs: Optional[float] = None
    poles: Optional[int] = None
    zeros: Optional[int] = None
    band: Optional[list[float]] = None
    segment: Optional[int] = None
    window: Optional[str] = None
    weighting: Optional[str] = None
    dc_gain: Optional[float] = None
    fit_error_percent: Optional[float] = None
    max_error_percent: Optional[float] = None


@dataclass(frozen=True)
class FrameFile:
    """A frame file for ``ffgen rths --frame``: the full structure with the specimen's floor."""

    M: list[list[float]]  # kg
    K: list[list[float]]  # N/m
    C: list[list[float]]  # N s/m
    name: Optional[str] = None
    floor: Optional[int] = None


@dataclass(frozen=True)
class ControllerFile:
    """A controller made elsewhere: b, a in ascending powers of z^-1."""

    b: list[float]
    a: Optional[list[float]] = None
    fs: Optional[float] = None
    name: Optional[str] = None


@dataclass(frozen=True)
class DesignTable:
    """The top level of a design file."""

    plant: Union[str, PlantTable]
    name: Optional[str] = None
    fs: Optional[float] = None
    method: Optional[Method] = None
    accuracy: Optional[int] = None
    discretization: Optional[Discretization] = None
    prewarp_hz: Optional[float] = None
    zpetc: Optional[bool] = None
    lowpass: Optional[LowpassTable] = None
    codegen: Optional[CodegenTable] = None
    fit: Optional[FitTable] = None
    track: Optional[TrackTable] = None
    report: Optional[ReportTable] = None
    identification: Optional[IdentificationTable] = None
