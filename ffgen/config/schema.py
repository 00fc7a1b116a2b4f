"""Every table of a design file, declared once as a typed, frozen dataclass.

The annotations are the schema: :func:`ffgen.config.loader.load_table` reads a TOML table into
one of these classes, rejecting unknown keys (with the closest valid key suggested) and values of
the wrong type (no coercion: ``zpetc = "false"`` is a string, not a bool). ``None`` means "not
given", so command-line options and the defaults of the library can fill in. A field whose
metadata has ``path=True`` is a file name, resolved relative to the design file's folder.

Later tables ([noise], [bank], ...) are added here and to :class:`DesignTable`, nowhere else.
"""

from dataclasses import dataclass, field
from typing import Literal

from ffgen.derive.design import DISCRETIZATIONS, METHODS

__all__ = [
    "DesignTable",
    "PlantTable",
    "PhysicalTable",
    "LowpassTable",
    "CodegenTable",
    "FitTable",
    "TrackTable",
    "BlwnTable",
    "PulseTable",
    "ReportTable",
    "LqgTable",
    "IdentificationTable",
    "FrameFile",
    "ControllerFile",
]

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

    name: str | None = None
    source: str | None = None  # written by ``ffgen identify``: where the model came from
    model: str | None = None  # a built-in name or an expression in s
    num: list[float] | None = None  # descending powers of s
    den: list[float] | None = None
    zeros: list[float] | None = None  # rad/s
    poles: list[float] | None = None
    gain: float | None = None
    physical: PhysicalTable | None = None
    file: str | None = path_field()  # another TOML file with a [plant] table


@dataclass(frozen=True)
class LowpassTable:
    """``[lowpass]``: the Butterworth filter of the low-pass inverse (Eq. 11)."""

    order: int | None = None
    cutoff_hz: float | None = None


@dataclass(frozen=True)
class CodegenTable:
    """``[codegen]``: what ``ffgen generate`` writes, and the precision report's inputs."""

    name: str | None = None
    targets: str | list[str] | None = None
    out: str | None = path_field()
    precision: Literal["double", "float"] | None = None
    force_float: bool | None = None
    input_bits: int | None = None
    input_range_v: float | None = None
    metres_per_volt: float | None = None
    input_magnitude_m: float | None = None
    float_bound: float | None = None
    double_bound: float | None = None
    noise_warn_fraction: float | None = None
    # the noise model (ffgen.analysis.precision_options.PrecisionOptions)
    input_noise_rms_m: float | None = None
    input_psd: list[list[float]] | None = None  # [[f_hz, ...], [m^2/Hz, ...]]
    converters: str | list[str] | None = None  # ["x'=18:0.5", "x''=16:10:1e-4"]
    output_bits: int | None = None
    output_range_v: float | None = None
    command_per_volt: float | None = None
    band_hz: list[float] | None = None  # [low, high] of the in-band model error
    realization: Literal["direct", "difference"] | None = None
    bank: list[str] | None = None  # ["NAME=MODEL", ...]: one C unit switched by <name>_select


@dataclass(frozen=True)
class FitTable:
    """``[fit]``: a CasADi fit (Eqs. 36-37) instead of the stencil design."""

    taps: int | None = None
    iir: list[int] | None = None  # [nb, na]
    band: list[float] | None = None  # [low, high] in Hz
    grid: int | None = None
    objective: Literal["ls", "minimax"] | None = None
    delay_s: float | None = None
    zoh: bool | None = None
    frf: str | None = path_field()
    plants: list[str] | None = None
    rho: float | None = None
    noise_gain_max: float | None = None
    dc: bool | None = None
    name: str | None = None


@dataclass(frozen=True)
class BlwnTable:
    """Band-limited white noise reference of ``[track]``."""

    band: float | list[float] | None = None  # high, or [low, high] in Hz
    rms: float | None = None
    seconds: float | None = None
    seed: int | None = None


@dataclass(frozen=True)
class PulseTable:
    """The current pulse of Table 3: switch to ``plant`` at ``hz`` with ``duty``."""

    plant: str
    hz: float = 0.5
    duty: float = 0.5


@dataclass(frozen=True)
class TrackTable:
    """``[track]``: the virtual tracking test."""

    plant: str | None = None
    reference: str | None = path_field()
    blwn: str | BlwnTable | None = None
    hold: Literal["zoh", "none"] | None = None
    pulse: PulseTable | None = None
    noise: float | None = None
    feedback: Literal["none", "lqg"] | None = None
    initial: Literal["rest", "steady"] | None = None
    taper: float | None = None
    feedforward: bool | None = None


@dataclass(frozen=True)
class LqgTable:
    """LQG weights and noise intensities (Section 3.2)."""

    q: float | None = None
    r: float | None = None
    process_noise: float | None = None
    measurement_noise: float | None = None


@dataclass(frozen=True)
class ReportTable:
    """``[report]``: the evaluation report and its virtual Table 3."""

    plants: list[str] | None = None
    pulse: bool | None = None
    pulse_hz: float | None = None
    duty: float | None = None
    rms_m: float | None = None
    seconds: float | None = None
    seed: int | None = None
    noise_std: float | None = None
    fit: bool | None = None
    lqg: LqgTable | None = None


@dataclass(frozen=True)
class IdentificationTable:
    """``[identification]``: how ``ffgen identify`` made the plant (a record; not read back)."""

    records: list[str] | None = None
    fs: float | None = None
    poles: int | None = None
    zeros: int | None = None
    band: list[float] | None = None
    segment: int | None = None
    window: str | None = None
    weighting: str | None = None
    dc_gain: float | None = None
    fit_error_percent: float | None = None
    max_error_percent: float | None = None


@dataclass(frozen=True)
class FrameFile:
    """A frame file for ``ffgen rths --frame``: the full structure with the specimen's floor."""

    M: list[list[float]]  # kg
    K: list[list[float]]  # N/m
    C: list[list[float]]  # N s/m
    name: str | None = None
    floor: int | None = None


@dataclass(frozen=True)
class ControllerFile:
    """A controller made elsewhere: b, a in ascending powers of z^-1."""

    b: list[float]
    a: list[float] | None = None
    fs: float | None = None
    name: str | None = None


@dataclass(frozen=True)
class DesignTable:
    """The top level of a design file."""

    plant: str | PlantTable
    name: str | None = None
    fs: float | None = None
    method: Method | None = None
    accuracy: int | None = None
    discretization: Discretization | None = None
    prewarp_hz: float | None = None
    zpetc: bool | None = None
    given: int | None = None  # highest derivative the integrator provides (0..3)
    lead: str | float | None = None  # samples of delay to compensate: "1/2", 1, 0.25
    lowpass: LowpassTable | None = None
    codegen: CodegenTable | None = None
    fit: FitTable | None = None
    track: TrackTable | None = None
    report: ReportTable | None = None
    identification: IdentificationTable | None = None
