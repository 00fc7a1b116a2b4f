"""The H1 frequency response of a test record, with Welch averaging, and averages of them.

:func:`estimate_frf` computes ``H(f) = P_uy(f) / P_uu(f)``, the displacement transfer function
from command ``u`` to measured displacement ``y``, with Welch averaging
(as ``scipy.signal.csd``/``welch``: chosen window, segment length, 50 % overlap, segment
means removed) and the coherence ``|P_uy|^2 / (P_uu P_yy)``, batch by batch of segments (memory
beyond the record: one batch; time linear in its length). H1 assumes the noise is on the
measurement only, which holds for a digitally generated command.

:func:`average_frfs` is the complex mean of several records' responses (same fs and segment):
how the paper made its avgA model (Eq. 40) from the 0.0 A and 2.5 A tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ffgen.checks import integer_in
from ffgen.errors import IdentificationError
from ffgen.files.records import Record, check_segment
from ffgen.progress import progress

__all__ = [
    "FRFEstimate",
    "estimate_frf",
    "default_segment",
    "average_frfs",
    "response_time_lag",
    "BATCH_SAMPLES",
]

#: Welch segments are transformed this many samples at a time (memory for a batch: about
#: 50 bytes per sample).
BATCH_SAMPLES = 1 << 18


@dataclass(frozen=True, eq=False)
class FRFEstimate:
    """A measured (or averaged) frequency response with its coherence.

    Attributes
    ----------
    f : numpy.ndarray
        Frequencies in Hz, 0 .. fs/2 (the Welch grid, spacing fs/nperseg).
    H : numpy.ndarray
        Complex response from command to measured displacement.
    coherence : numpy.ndarray
        Magnitude-squared coherence in [0, 1] (for an average: the smallest of its members).
    fs : float
        Sampling rate of the records (Hz).
    nperseg, noverlap : int
        Welch segment length and overlap (samples).
    window : str
        Window name (any ``scipy.signal.get_window`` name).
    n_segments : int
        Welch segments averaged (for an average: the smallest of its members).
    label : str
        Specimen condition or "avg".
    sources : tuple of str
        Records it came from.
    """

    f: object
    H: object
    coherence: object
    fs: float
    nperseg: int
    noverlap: int
    window: str
    n_segments: int
    label: str = "record"
    sources: tuple = ()

    @property
    def magnitude(self):
        """|H| (dimensionless displacement ratio)."""
        return np.abs(self.H)

    @property
    def phase_deg(self):
        """Phase in degrees, unwrapped from low to high frequency."""
        return np.degrees(np.unwrap(np.angle(self.H)))

    @property
    def time_lag(self):
        """Time lag in seconds, ``-phase / (2 pi f)`` (NaN at f = 0)."""
        return response_time_lag(self.f, self.H)

    def to_csv(self) -> str:
        """CSV text ``freq_hz,re,im,coherence`` (``repr`` numbers; f = 0 left out), a layout
        that :func:`ffgen.files.frf.read_frf_csv` reads (``ffgen fit --frf``)."""
        rows = ["freq_hz,re,im,coherence"]
        for fk, hk, ck in zip(self.f, self.H, self.coherence):
            if fk > 0:
                rows.append(f"{float(fk)!r},{float(hk.real)!r},{float(hk.imag)!r},{float(ck)!r}")
        return "\n".join(rows) + "\n"


def response_time_lag(f, H):
    """``-phase / (2 pi f)`` in seconds of a response H at f (phase unwrapped; NaN at f = 0).

    Parameters
    ----------
    f : ndarray
        Frequencies in Hz.
    H : ndarray
        The complex response at ``f``.
    """
    f = np.asarray(f, dtype=float)
    phase = np.unwrap(np.angle(H))
    with np.errstate(divide="ignore", invalid="ignore"):
        lag = -phase / (2 * np.pi * f)
    return np.where(f > 0, lag, np.nan)


def default_segment(fs: float, n_samples: int) -> int:
    """Default Welch segment: the power of two nearest 2 s of data, halved (down to 64)
    until the record holds at least 8 half-overlapping segments.

    Parameters
    ----------
    fs : float
        Sampling rate in Hz.
    n_samples : int
        Length of the record.
    """
    nperseg = 2 ** max(6, round(math.log2(2.0 * fs)))
    while nperseg > 64 and 1 + (n_samples - nperseg) // (nperseg // 2) < 8:
        nperseg //= 2
    return nperseg


def _check_window(window: str, nperseg: int):
    from scipy import signal  # scipy.signal costs about 1 s to import: only an estimate needs it

    try:
        return signal.get_window(window, nperseg)
    except (ValueError, TypeError) as exc:
        raise IdentificationError(f"unknown window {window!r} ({exc})") from None


def estimate_frf(
    record: Record,
    segment: int | None = None,
    window: str = "hann",
    overlap: float = 0.5,
    *,
    progress: bool = False,
) -> FRFEstimate:
    """H1 frequency response estimate of ``record`` with Welch averaging and its coherence.

    The segments are processed in batches of about :data:`BATCH_SAMPLES` samples, so the
    estimate needs memory for one batch beyond the record, and time linear in its length.
    The result equals ``scipy.signal.csd(u, y) / scipy.signal.welch(u)`` (same window,
    segments, overlap and segment means removed) to rounding.

    Parameters
    ----------
    record : Record
    segment : int, optional
        Welch segment length in samples (default :func:`default_segment`); the record must
        hold at least :data:`ffgen.files.records.MIN_SEGMENTS` segments.
    window : str
        Window name for ``scipy.signal.get_window`` ("hann", "hamming", "boxcar", ...).
    overlap : float
        Segment overlap as a fraction in [0, 1).
    progress : bool
        Show a progress bar on stderr (:func:`ffgen.progress.progress`).

    Returns
    -------
    FRFEstimate
    """
    if not isinstance(record, Record):
        raise IdentificationError("estimate_frf needs a Record (see ffgen.files.records)")
    if not (isinstance(overlap, (int, float)) and 0 <= overlap < 1):
        raise IdentificationError(f"overlap must be a fraction in [0, 1), got {overlap!r}")
    if segment is None:
        segment = default_segment(record.fs, record.n_samples)
    nperseg = integer_in(segment, "segment length", 8, None, IdentificationError)
    noverlap = int(round(overlap * nperseg))
    if noverlap >= nperseg:
        noverlap = nperseg - 1
    n_seg = check_segment(record, nperseg, noverlap)
    win = _check_window(window, nperseg)
    p_uu, p_yy, p_uy = _welch_sums(
        record.command, record.measured, win, nperseg, nperseg - noverlap, n_seg, progress
    )
    f = np.fft.rfftfreq(nperseg, 1.0 / record.fs)
    tiny = np.finfo(float).tiny
    H = p_uy / np.maximum(p_uu, tiny)
    coherence = np.clip(np.abs(p_uy) ** 2 / np.maximum(p_uu * p_yy, tiny), 0.0, 1.0)
    source = record.source if record.source != "arrays" else f"arrays ({record.label})"
    return FRFEstimate(
        f, H, coherence, record.fs, nperseg, noverlap, str(window), n_seg, record.label, (source,)
    )


def _welch_sums(u, y, win, nperseg, step, n_seg, show):
    """Mean over the Welch segments of |U|^2, |Y|^2 and conj(U) Y (segment means removed,
    windowed), batch by batch.

    scipy's density scaling and one-sided doubling are left out: they are the same factors
    in all three and cancel in H1 and the coherence.
    """
    segments_u = np.lib.stride_tricks.sliding_window_view(u, nperseg)[::step]
    segments_y = np.lib.stride_tricks.sliding_window_view(y, nperseg)[::step]
    batch = max(1, BATCH_SAMPLES // nperseg)
    bins = nperseg // 2 + 1
    s_uu, s_yy, s_uy = np.zeros(bins), np.zeros(bins), np.zeros(bins, complex)
    starts = range(0, n_seg, batch)
    for first in progress(starts, len(starts), "H1 estimate", show, "batch"):
        spectra = []
        for segments in (segments_u, segments_y):
            seg = segments[first : first + batch] - segments[first : first + batch].mean(
                axis=1, keepdims=True
            )
            seg *= win
            spectra.append(np.fft.rfft(seg, axis=1))
        U, Y = spectra
        s_uu += np.sum(U.real**2 + U.imag**2, axis=0)
        s_yy += np.sum(Y.real**2 + Y.imag**2, axis=0)
        s_uy += np.sum(np.conj(U) * Y, axis=0)
    return s_uu / n_seg, s_yy / n_seg, s_uy / n_seg


def average_frfs(frfs, label: str = "avg") -> FRFEstimate:
    """Complex mean of several frequency responses on the same grid (same fs and segment).

    The coherence of the average is the smallest coherence of its members at each
    frequency: the average is only as trustworthy as its least certain member.

    Parameters
    ----------
    frfs : sequence of FRFEstimate
        Estimates on the same grid (same fs and segment).
    label : str
        Label of the average.
    """
    frfs = list(frfs)
    if not frfs:
        raise IdentificationError("nothing to average")
    first = frfs[0]
    for other in frfs[1:]:
        if (
            other.fs != first.fs
            or other.f.shape != first.f.shape
            or not np.allclose(other.f, first.f)
        ):
            raise IdentificationError(
                f"cannot average frequency responses on different grids ({other.label}: fs "
                f"{other.fs:g} Hz, segment {other.nperseg}; {first.label}: fs {first.fs:g} Hz, "
                f"segment {first.nperseg})"
            )
    H = np.mean([r.H for r in frfs], axis=0)
    coherence = np.min([r.coherence for r in frfs], axis=0)
    sources = tuple(s for r in frfs for s in r.sources)
    return FRFEstimate(
        first.f,
        H,
        coherence,
        first.fs,
        first.nperseg,
        first.noverlap,
        first.window,
        min(r.n_segments for r in frfs),
        label,
        sources,
    )
