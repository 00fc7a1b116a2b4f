"""Reference displacement histories for virtual tracking tests.

* :func:`blwn` — band-limited white noise (band, RMS, duration, seed, fs) that starts and ends
  at rest: the noise is shaped in the frequency domain (flat amplitude spectrum in the band,
  random Gaussian coefficients), then both ends are tapered with a quintic "smootherstep"
  ramp, so displacement, velocity and acceleration are zero at the first and last sample.
  A BDM/CDM controller differentiates the reference up to three times; a reference that
  starts moving makes those derivative terms spike at t = 0 and dominate any RMS figure.
* :func:`read_reference` — a user file: one column of desired displacement in metres at fs,
  a CSV without header or a ``.npy`` array, a regular file of at most
  :data:`MAX_REFERENCE_BYTES`, read in blocks into a preallocated array. Bad content raises
  :class:`DataFileError`.
* :func:`check_length` — the one limit on the length of a simulated record,
  :data:`MAX_SAMPLES` (and the memory it needs, :data:`BYTES_PER_SAMPLE` each), checked
  before anything of that length is allocated.
* :func:`rest_problem` / :func:`taper` — detect a reference that does not start near rest,
  and the remedy (a start taper); the other remedy, initialising the controller and plant
  at the first value, is ``simulate_tracking(..., initial="steady")``.

Units: metres and seconds; fs in Hz.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ffgen.defaults import defaults
from ffgen.errors import DataFileError, EvaluationError
from ffgen.files.columns import count_text_lines, npy_header, read_npy_columns, text_blocks
from ffgen.files.limits import MiB, check_regular_file

__all__ = [
    "blwn",
    "read_reference",
    "rest_problem",
    "taper",
    "smootherstep",
    "check_length",
    "DEFAULT_BLWN",
    "MIN_SAMPLES",
    "MAX_SAMPLES",
    "BYTES_PER_SAMPLE",
    "MAX_REFERENCE_BYTES",
]

#: Default BLWN of ``ffgen track``: 0-5 Hz, 0.254 mm RMS (the paper's identification RMS),
#: 60 s, seed 0 (the ``reference.*`` entries of :data:`ffgen.defaults.defaults` at import).
DEFAULT_BLWN = (
    defaults["reference.band_hz"],
    defaults["reference.rms_m"],
    defaults["reference.seconds"],
    0,
)
#: Shortest reference accepted (the metrics need a few cycles of data).
MIN_SAMPLES = 16
#: Longest record ffgen simulates: 5e7 samples (almost 7 hours at 2 kHz). A track of that
#: length needs about MAX_SAMPLES * BYTES_PER_SAMPLE bytes and minutes of work.
MAX_SAMPLES = 50_000_000
#: Peak memory of ``ffgen track`` per sample (run arrays, metrics, controller output; measured
#: by bench/bench_track.py), used to refuse a record that cannot fit in memory.
BYTES_PER_SAMPLE = 100
#: Largest reference file ffgen reads: 1 GiB (a CSV of about 40 million numbers).
MAX_REFERENCE_BYTES = 1024 * MiB
#: A reference "starts near rest" when its first value and first steps are within this
#: fraction of its peak value / largest step.
REST_TOLERANCE = 0.01


def smootherstep(s):
    """Quintic ramp 6 s^5 - 15 s^4 + 10 s^3 on [0, 1]: value, slope and curvature are 0 at
    s = 0 and match 1 at s = 1.

    Parameters
    ----------
    s : float or ndarray
        Position on the ramp (clipped to [0, 1]).
    """
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return s * s * s * (s * (6.0 * s - 15.0) + 10.0)


def taper(x, fs: float, seconds: float, ends: str = "both"):
    """Multiply the start (and end) of ``x`` by a smootherstep ramp ``seconds`` long.

    ``ends`` is "start", "end" or "both". Returns a new array.

    Parameters
    ----------
    x : ndarray
        The signal.
    fs : float
        Sampling rate in Hz.
    seconds : float
        Length of each ramp.
    ends : {"start", "end", "both"}
        Which ends are ramped.
    """
    x = np.array(x, dtype=float)
    _taper_in_place(x, fs, seconds, ends)
    return x


def _taper_in_place(x, fs, seconds, ends):
    if not (seconds >= 0 and math.isfinite(seconds)):
        raise EvaluationError(f"taper length {seconds!r} s must be a finite number >= 0")
    n = min(int(round(seconds * fs)), len(x) // 2)
    if n < 2:
        return
    ramp = smootherstep(np.arange(n) / (n - 1))
    if ends in ("start", "both"):
        x[:n] *= ramp
    if ends in ("end", "both"):
        x[len(x) - n :] *= ramp[::-1]


def blwn(
    band_hz=None,
    rms: float | None = None,
    duration_s: float | None = None,
    seed: int = 0,
    fs: float | None = None,
    taper_s: float | None = None,
):
    """Band-limited white noise that starts and ends at rest.

    Parameters
    ----------
    band_hz : (float, float) or float, optional
        Pass band in Hz (a single number means 0..band; default
        ``defaults["reference.band_hz"]``, 0-5 Hz). The DC bin is never included.
    rms : float, optional
        RMS of the returned signal in metres (after tapering; exact; default
        ``defaults["reference.rms_m"]``, 0.254 mm).
    duration_s : float, optional
        Length in seconds; ``round(duration_s * fs)`` samples at ``t = i / fs`` (default
        ``defaults["reference.seconds"]``, 60 s).
    seed : int
        Seed of :func:`numpy.random.default_rng` (the signal is reproducible).
    fs : float, optional
        Sampling rate in Hz (default ``defaults["ffgen.fs"]``, 2000).
    taper_s : float, optional
        Ramp length at each end; default ``min(1 s, duration / 10)``.

    Returns
    -------
    numpy.ndarray
        The signal; ``x[0] == x[-1] == 0``.

    Examples
    --------
    >>> x = blwn((0, 5), 1e-3, 10.0, seed=1, fs=1000.0)
    >>> len(x), abs(float(x[0])), round(float((x**2).mean() ** 0.5), 12)
    (10000, 0.0, 0.001)
    """
    fs = defaults["ffgen.fs"] if fs is None else fs
    band_hz = defaults["reference.band_hz"] if band_hz is None else band_hz
    rms = defaults["reference.rms_m"] if rms is None else rms
    duration_s = defaults["reference.seconds"] if duration_s is None else duration_s
    lo, hi = _band(band_hz)
    for name, value in (("rms", rms), ("duration", duration_s), ("fs", fs)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise EvaluationError(f"BLWN {name} must be a positive number, got {value!r}")
    if hi > fs / 2:
        raise EvaluationError(f"BLWN band {lo:g}-{hi:g} Hz reaches above Nyquist ({fs / 2:g} Hz)")
    n = round(duration_s * fs)
    check_length(n, fs, f"a BLWN of {duration_s:g} s", "use a shorter duration or a lower fs")
    if n < MIN_SAMPLES:
        raise EvaluationError(
            f"BLWN of {duration_s:g} s at {fs:g} Hz has fewer than {MIN_SAMPLES} samples"
        )
    # the bins of numpy.fft.rfftfreq(n, 1 / fs) in the band, without the array of them
    step = 1.0 / (n * (1.0 / fs))
    first = max(1, math.ceil(lo / step) - 1)
    while first * step < lo:
        first += 1
    last = min(n // 2, math.floor(hi / step) + 1)
    while last * step > hi:
        last -= 1
    if last < first:
        raise EvaluationError(
            f"BLWN band {lo:g}-{hi:g} Hz holds no frequency bin of a "
            f"{duration_s:g} s record (resolution {fs / n:g} Hz)"
        )
    rng = np.random.default_rng(int(seed))
    spectrum = np.zeros(n // 2 + 1, complex)
    k = last - first + 1
    spectrum[first : last + 1] = rng.standard_normal(k) + 1j * rng.standard_normal(k)
    x = np.fft.irfft(spectrum, n)
    del spectrum
    if taper_s is None:
        taper_s = min(1.0, duration_s / 10.0)
    _taper_in_place(x, fs, taper_s, "both")
    x *= rms / np.sqrt(np.mean(x * x))
    return x


def check_length(n_samples: int, fs: float, what: str, remedy: str) -> None:
    """Refuse a record of ``n_samples`` that ffgen cannot simulate: more than
    :data:`MAX_SAMPLES`, or more memory (``BYTES_PER_SAMPLE`` each) than the machine has free.

    Parameters
    ----------
    n_samples : int
    fs : float
        Sampling rate in Hz (for the message).
    what : str
        The record, e.g. "a BLWN of 1e+09 s" (the message adds "at <fs> Hz is <n> samples").
    remedy : str
        What to change, e.g. "use a shorter duration or a lower fs".

    Raises
    ------
    EvaluationError
        One sentence with the limit and the remedy.
    """
    need = n_samples * BYTES_PER_SAMPLE
    head = f"{what} at {fs:g} Hz is {n_samples:.3g} samples"
    if n_samples > MAX_SAMPLES:
        raise EvaluationError(
            f"{head}, more than the {MAX_SAMPLES:.3g} samples ffgen simulates "
            f"(about {MAX_SAMPLES * BYTES_PER_SAMPLE / 2**30:.1f} GiB of "
            f"memory); {remedy}"
        )
    free = _available_memory()
    if free is not None and need > free:
        raise EvaluationError(
            f"{head} needs about {need / 2**30:.1f} GiB of memory "
            f"({BYTES_PER_SAMPLE} bytes a sample), more than the "
            f"{free / 2**30:.1f} GiB available; {remedy}"
        )


def _available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux MemAvailable), or None."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _band(band_hz):
    if isinstance(band_hz, (int, float)):
        lo, hi = 0.0, float(band_hz)
    else:
        try:
            lo, hi = (float(v) for v in band_hz)
        except (TypeError, ValueError):
            raise EvaluationError(f"BLWN band must be (low, high) in Hz, got {band_hz!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
        raise EvaluationError(f"BLWN band must satisfy 0 <= low < high, got {lo:g}-{hi:g} Hz")
    return lo, hi


def read_reference(path):
    """Read a reference displacement history (metres): one column, CSV without header or .npy.

    The file must be a regular file of at most :data:`MAX_REFERENCE_BYTES` holding at most
    :data:`MAX_SAMPLES` samples; it is read in blocks (memory: the result, 8 bytes a sample).

    Parameters
    ----------
    path : str or os.PathLike
        The CSV or .npy file.

    Raises
    ------
    DataFileError
        Missing, unreadable, not a regular file or too large; empty; a non-numeric entry
        (with its line), NaN or infinite values, more than one column, or fewer than
        :data:`MIN_SAMPLES` samples.
    """
    path = Path(path)
    check_regular_file(path, MAX_REFERENCE_BYTES, "reference file", DataFileError)
    if path.suffix.lower() == ".npy":
        x = _read_npy(path)
    else:
        x = _read_csv(path)
    if x.size == 0:
        raise DataFileError(f"{path}: reference is empty")
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise DataFileError(
            f"{path}: sample {bad[0] + 1} is {float(x[bad[0]])}; the reference "
            "must be finite numbers"
        )
    if x.size < MIN_SAMPLES:
        raise DataFileError(
            f"{path}: reference has {x.size} samples; at least {MIN_SAMPLES} are needed"
        )
    return x


def _too_long(path, n):
    return DataFileError(
        f"{path}: reference has {n:.3g} samples, more than the {MAX_SAMPLES:.3g} ffgen simulates"
    )


def _read_npy(path: Path):
    shape, dtype = npy_header(path)
    if dtype.kind not in "iuf":
        raise DataFileError(f"{path}: array of {dtype} values; real numbers expected")
    if len(shape) != 1 and not (len(shape) == 2 and shape[1] == 1):
        raise DataFileError(f"{path}: array of shape {shape}; one column expected")
    if shape[0] > MAX_SAMPLES:
        raise _too_long(path, shape[0])
    return read_npy_columns(path, [0])[0]


def _read_csv(path: Path):
    size = min(count_text_lines(path, "reference (one column of numbers)"), MAX_SAMPLES + 1)
    values = np.empty(size)
    done = 0
    try:
        with open(path, encoding="utf-8-sig") as fh:
            for number, block in text_blocks(fh):
                lines = [line for line in block if line.strip()]
                if not lines:
                    continue
                part = _parse_lines(lines)
                if part is None:
                    part = _parse_slowly(path, number, block)
                if done + part.size > MAX_SAMPLES:
                    raise _too_long(path, done + part.size)
                values[done : done + part.size] = part
                done += part.size
    except UnicodeDecodeError:
        raise DataFileError(
            f"{path}: not a text file (CSV without header or .npy expected)"
        ) from None
    except OSError as exc:
        raise DataFileError(f"cannot read {str(path)!r}: {exc.strerror}") from None
    values.resize(done, refcheck=False)  # in place: the array owns its memory
    return values


def _parse_lines(lines):
    """The numbers of lines holding one number each (numpy's parser), or None otherwise."""
    try:
        part = np.loadtxt(lines, delimiter=",", comments=None, dtype=float, ndmin=1)
    except ValueError:
        return None
    return part if part.ndim == 1 else None


def _parse_slowly(path, number, block):
    """The numbers of a block line by line (a trailing comma or ';' allowed), or the error
    naming the first bad line."""
    values = []
    for offset, line in enumerate(block):
        line = line.strip()
        if not line:
            continue
        fields = [f.strip() for f in line.replace(";", ",").split(",")]
        if len(fields) == 2 and fields[1] == "":
            fields = fields[:1]  # tolerate a trailing comma
        if len(fields) != 1 or len(line.split()) != 1:
            raise DataFileError(
                f"{path}: line {number + offset} has "
                f"{max(len(fields), len(line.split()))} columns; one column of "
                "displacement (m) expected"
            )
        try:
            values.append(float(fields[0]))
        except ValueError:
            raise DataFileError(
                f"{path}: line {number + offset}: {fields[0][:40]!r} is not a "
                "number (CSV without header expected)"
            ) from None
    return np.array(values, dtype=float)


def rest_problem(x, fs: float, tolerance: float = REST_TOLERANCE) -> str | None:
    """Why ``x`` does not start near rest, or None when it does.

    Near rest means: the first value is within ``tolerance`` of the peak value, and the first
    two steps are within ``tolerance`` of the largest step (no initial velocity).

    Parameters
    ----------
    x : ndarray
        The reference.
    fs : float
        Sampling rate in Hz.
    tolerance : float
        Share of the peak value (and of the largest step) counted as rest.
    """
    x = np.asarray(x, dtype=float)
    peak = float(np.max(np.abs(x)))
    if peak == 0:
        return None
    if abs(x[0]) > tolerance * peak:
        return (
            f"reference starts at {x[0]:.4g} m ({100 * abs(x[0]) / peak:.1f}% of its peak), "
            "not at rest"
        )
    steps = np.abs(np.diff(x))
    biggest = float(steps.max())
    first = float(steps[:2].max())
    if first > tolerance * biggest:
        return (
            f"reference starts moving at {first * fs:.4g} m/s "
            f"({100 * first / biggest:.1f}% of its largest step), not at rest"
        )
    return None
