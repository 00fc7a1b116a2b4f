"""The current pulse of a time-varying specimen: which plant is active at each sample.

A pulse ``(plant2, freq_hz, duty)`` switches the specimen between a base plant and
``plant2``: the pulse is high (plant2) during the first ``duty`` fraction of each period, as a
Simulink Pulse Generator with no phase delay. A switch takes effect at the first sample instant
at or after it: the plant active on [t_i, t_{i+1}) is the one at t_i.

Examples
--------
>>> pulse_schedule(8, fs=8.0, freq_hz=2.0, duty=0.5).tolist()
[1, 1, 0, 0, 1, 1, 0, 0]
"""

from __future__ import annotations

import math

import numpy as np

from ffgen.derive.plant import as_plant
from ffgen.errors import EvaluationError

__all__ = ["pulse_schedule", "check_pulse"]


def pulse_schedule(n: int, fs: float, freq_hz: float, duty: float):
    """0/1 per sample (int8): 1 (pulse plant) during the first ``duty`` of each period at t_i.

    Parameters
    ----------
    n : int
        Number of samples.
    fs : float
        Sampling rate in Hz.
    freq_hz : float
        Pulse frequency in Hz.
    duty : float
        Share of each period on the pulse plant, in (0, 1).
    """
    phase = np.mod(np.arange(n) * (freq_hz / fs), 1.0)
    return (phase < duty - 1e-12).astype(np.int8)


def check_pulse(pulse, fs):
    """(plant2, freq_hz, duty) checked: 0 < freq < Nyquist, 0 < duty < 1.

    Parameters
    ----------
    pulse : tuple
        ``(plant2, freq_hz, duty)``: the pulse plant (Plant-like), its frequency and duty.
    fs : float
        Sampling rate in Hz.

    Returns
    -------
    (Plant, float, float)

    Raises
    ------
    EvaluationError
        A malformed pulse, a frequency at or above Nyquist, a duty outside (0, 1).
    """
    try:
        plant2, freq_hz, duty = pulse
        freq_hz, duty = float(freq_hz), float(duty)
    except (TypeError, ValueError):
        raise EvaluationError("pulse must be (plant2, freq_hz, duty)") from None
    if not (math.isfinite(freq_hz) and freq_hz > 0):
        raise EvaluationError(f"pulse frequency must be positive, got {freq_hz!r} Hz")
    if freq_hz >= fs / 2:
        raise EvaluationError(
            f"pulse frequency {freq_hz:g} Hz is at or above Nyquist "
            f"({fs / 2:g} Hz at fs = {fs:g} Hz)"
        )
    if not (0 < duty < 1):
        raise EvaluationError(f"pulse duty must be between 0 and 1 (exclusive), got {duty!r}")
    return as_plant(plant2), freq_hz, duty
