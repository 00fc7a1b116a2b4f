"""The assumptions of the precision report: bounds, converters and the noise model.

:class:`PrecisionOptions` holds what :func:`ffgen.analysis.precision.precision_report` assumes
about the controller's surroundings (see that module's docstring): the A/D of the desired
displacement and its scaling, additive noise on it, the converters of derivative inputs, the D/A
on the command, the error bounds of double and float code and the band of the in-band model
error; :meth:`PrecisionOptions.noise_model` turns them into the
:class:`~ffgen.analysis.input_noise.NoiseModel` that
:func:`~ffgen.analysis.input_noise.predict` takes. Bad values raise
:class:`~ffgen.errors.PrecisionError`.

Examples
--------
>>> o = PrecisionOptions(converters="x'=16:0.5")
>>> o.converters, round(o.command_range_m, 4)
(((1, 16, 0.5, 0.0),), 0.1524)
>>> [i.converter.bits if i.converter else None for i in o.noise_model(2000.0, (0, 1, 2)).inputs]
[18, 16, 18]
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ffgen.analysis.input_noise import MAX_BITS, Converter, InputNoise, NoiseModel
from ffgen.checks import number_in
from ffgen.defaults import default_field, defaults
from ffgen.errors import EvaluationError, PrecisionError

__all__ = ["PrecisionOptions", "parse_converters", "SATURATION_SIGMAS", "STROKE_M", "input_name"]

STROKE_M = defaults["converter.stroke_m"]
"""Half-stroke of the paper's actuator (+-152.4 mm, +-6 in), used for the default scaling."""

SATURATION_SIGMAS = 3.0
"""The D/A saturates when this many command-noise RMS reach its half-range (Gaussian noise
alone then clips more than 0.27 % of the samples): :func:`check_noise` refuses such code."""

_POSITIVE = ("input_range_v", "metres_per_volt", "input_magnitude_m", "float_bound")
_POSITIVE += ("double_bound", "noise_warn_fraction", "output_range_v")


def _bits(value, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_BITS:
        raise PrecisionError(f"{key} must be an integer in 1..{MAX_BITS}, not {value!r}")
    return value


MAX_LEVEL = 1e100
"""Largest level, range or bound the noise model takes: its squares (variances) stay finite in
double (1e308 as an RMS overflowed to an internal error)."""


def _number(value, key: str, strict: bool = True) -> float:
    """A finite number > 0 (``strict``) or >= 0, at most :data:`MAX_LEVEL`, else
    PrecisionError."""
    return number_in(value, key, PrecisionError, 0.0, MAX_LEVEL, low_open=strict)


def input_name(k: int) -> str:
    """x, x', x'', ... for derivative k.

    Parameters
    ----------
    k : int
        The derivative order (0: x).
    """
    return "x" + "'" * k


def parse_converters(text: str) -> tuple:
    """``"x'=18:0.5,d2=16:10:1e-4,d3=1e-3"`` -> ``((1, 18, 0.5, 0.0), (2, 16, 10.0, 1e-4),
    (3, None, None, 1e-3))``: the noise of the derivative inputs.

    An entry is ``NAME=BITS:RANGE[:RMS]`` (an A/D of BITS over +-RANGE in the input's own
    units, m/s, m/s^2, ..., plus additive white noise of RMS per sample) or ``NAME=RMS`` (no
    converter, additive noise only; 0: exact). NAME is x', x'', ... or d1, d2, ...

    Parameters
    ----------
    text : str
        The comma-separated entries.
    """
    out = []
    for item in (s.strip() for s in str(text).split(",")):
        name, _, spec = (s.strip() for s in item.partition("="))
        k = len(name) - 1 if name[:1] == "x" and set(name[1:]) == {"'"} else None
        if name[:1] == "d" and name[1:].isdigit():
            k = int(name[1:])
        try:
            values = [float(v) for v in spec.split(":")]
        except ValueError:
            values = []
        if not k or not 1 <= len(values) <= 3:
            raise PrecisionError(
                f"converter entry {item!r}: want NAME=BITS:RANGE[:RMS] or NAME=RMS, "
                "NAME one of x', x'', ... (or d1, d2, ...)"
            )
        if len(values) == 1:
            out.append((k, None, None, values[0]))
        else:
            bits = int(values[0]) if values[0].is_integer() else values[0]
            out.append((k, bits, values[1], values[2] if len(values) == 3 else 0.0))
    return tuple(out)


@dataclass(frozen=True)
class PrecisionOptions:
    """Assumptions and bounds of the precision report (all SI; see the module docstring).

    ``double_bound`` (default 1e-6: a fraction of one step of an 18-bit converter, 3.8e-6 of
    its range) and ``float_bound`` (1e-4) bound the expected relative command error of double
    and float code; ``noise_warn_fraction`` (1 %) is the share of the D/A half-range that
    input noise may take before ``ffgen generate`` warns. The noise model: the A/D of x
    (``input_bits``, ``input_range_v``, ``metres_per_volt``), additive noise on x
    (``input_noise_rms_m``; ``input_psd``: frequencies in Hz and one-sided PSD in m^2/Hz),
    the derivative inputs (``converters``: entries ``(derivative, bits or None, range or
    None, rms)`` or their text, :func:`parse_converters`; an input not listed reads through an
    A/D like x's: the same bits and range in its own units), the
    D/A (``output_bits``, ``output_range_v``, ``command_per_volt``; None: ``metres_per_volt``)
    and the band of the in-band model error (``band_hz``, default 0-20 Hz).
    """

    input_bits: int = default_field("converter.bits")
    input_range_v: float = default_field("converter.range_v")
    metres_per_volt: float = field(
        default_factory=lambda: defaults["converter.stroke_m"] / defaults["converter.range_v"]
    )
    input_magnitude_m: float = default_field("precision.input_magnitude_m")
    float_bound: float = default_field("precision.float_bound")
    double_bound: float = default_field("precision.double_bound")
    noise_warn_fraction: float = default_field("precision.noise_warn_fraction")
    input_noise_rms_m: float = 0.0
    input_psd: tuple | None = None
    converters: tuple | str = ()
    output_bits: int = default_field("converter.bits")
    output_range_v: float = default_field("converter.range_v")
    command_per_volt: float | None = None
    band_hz: tuple = default_field("noise.band_hz")

    def __post_init__(self):
        _bits(self.input_bits, "input_bits")
        _bits(self.output_bits, "output_bits")
        for key in _POSITIVE:
            _number(getattr(self, key), key)
        if self.command_per_volt is not None:
            _number(self.command_per_volt, "command_per_volt")
        _number(self.input_noise_rms_m, "input_noise_rms_m", strict=False)
        band = tuple(self.band_hz) if isinstance(self.band_hz, (list, tuple)) else ()
        if len(band) != 2:
            raise PrecisionError(f"band_hz must be [low, high] in Hz, not {self.band_hz!r}")
        lo = _number(band[0], "band_hz low", strict=False)
        hi = _number(band[1], "band_hz high")
        if lo >= hi:
            raise PrecisionError(f"band_hz must have low < high, not {self.band_hz!r}")
        object.__setattr__(self, "band_hz", (lo, hi))
        given = self.converters
        entries = parse_converters(given) if isinstance(given, str) else tuple(given)
        checked = []
        for entry in entries:
            k, bits, scale, rms = tuple(entry) if len(entry) == 4 else (None,) * 4
            if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= 20:
                raise PrecisionError(f"converter entry {entry!r}: derivative must be 1..20")
            if bits is not None:
                bits = _bits(bits, f"bits of {input_name(k)}")
                scale = _number(scale, f"range of {input_name(k)}")
            rms = _number(rms, f"noise RMS of {input_name(k)}", strict=False)
            checked.append((k, bits, None if bits is None else scale, rms))
        if len({e[0] for e in checked}) != len(checked):
            raise PrecisionError("converters: one entry per derivative input")
        object.__setattr__(self, "converters", tuple(sorted(checked, key=lambda e: e[0])))
        if self.input_psd is not None:
            try:
                psd = InputNoise(0, None, 0.0, tuple(self.input_psd)).psd
            except (EvaluationError, TypeError, ValueError) as exc:
                raise PrecisionError(f"input_psd: {exc}") from None
            object.__setattr__(self, "input_psd", psd)

    @property
    def lsb_m(self) -> float:
        """One A/D step in metres: 2 * range / 2^bits * scaling."""
        return 2.0 * self.input_range_v / 2.0**self.input_bits * self.metres_per_volt

    @property
    def command_range_m(self) -> float:
        """Half-range of the D/A in units of the command (m at the default scaling)."""
        return self.output_range_v * (self.command_per_volt or self.metres_per_volt)

    def bound(self, precision: str) -> float:
        """The bound on the expected relative command error of ``precision`` code."""
        return self.double_bound if precision == "double" else self.float_bound

    def noise_model(self, fs: float, derivatives=(0,)) -> NoiseModel:
        """The :class:`~ffgen.analysis.input_noise.NoiseModel` of these options for a
        controller at ``fs`` on the inputs ``derivatives`` (0: x, 1: x', ...)."""
        given = {e[0]: e[1:] for e in self.converters}
        inputs = []
        for k in derivatives:
            if k == 0:
                x_range = self.input_range_v * self.metres_per_volt
                adc = Converter(self.input_bits, x_range, self.lsb_m)
                inputs.append(InputNoise(0, adc, self.input_noise_rms_m, self.input_psd))
                continue
            # an input not listed reads through an A/D like x's, in its own units
            x_range = self.input_range_v * self.metres_per_volt
            bits, scale, rms = given.get(k, (self.input_bits, x_range, 0.0))
            adc = None if bits is None else Converter(bits, scale, 2.0 * scale / 2.0**bits)
            inputs.append(InputNoise(k, adc, rms))
        half = self.command_range_m
        dac = Converter(self.output_bits, half, 2.0 * half / 2.0**self.output_bits)
        return NoiseModel(tuple(inputs), dac, float(fs))
