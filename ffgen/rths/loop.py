"""One run of the benchmark loop, in compiled C (:mod:`ffgen.rths.native`) or in Python.

Both paths compute the same steps in the same order (see ``kernel.c``): at sample k the
controller sees y^(floor)_k (with its velocity and acceleration, for controllers that read
them) and x_m,k = x_e,k + n_x,k; the command u_k and the force measured
one sample earlier, f_m,k-1 = F_{k-1} + n_f,k-1, are held over the step while the ground
acceleration goes linearly from ag_k to ag_k+1. The ideal transfer system has x_e = y at
every instant and the force that motion implies, F = m_e y'' + c_e y' + k_e y. An
adaptive controller's glue also records its theta and counts after every step (``trace``,
n x (terms + 2), None for other controllers).
"""

from __future__ import annotations

import math

import numpy as np

from ffgen.defaults import defaults
from ffgen.rths.glue import python_step
from ffgen.rths.native import load

__all__ = ["Converters", "run_python", "run_loop", "CODES"]

CODES = ("c", "python")
# the benchmark's converters as kernel.c is compiled with them (RTHS_FULL_SCALE,
# RTHS_STEPS_PER_UNIT); tests/test_defaults.py checks that the two agree
FULL_SCALE = defaults["converter.range_v"]
STEPS_PER_UNIT = 2.0 ** defaults["converter.bits"]  # 2^18


class Converters:
    """The 18-bit converters of the Python path, with the same arithmetic as ``kernel.c``.

    Parameters
    ----------
    quantize : bool
        18-bit quantization (without it the converters only clip).
    """

    def __init__(self, quantize: bool):
        self.quantize = bool(quantize)
        self.ad_clips = 0
        self.da_clips = 0

    @staticmethod
    def _quantize(v: float) -> float:
        if not math.isfinite(v):
            return v
        return math.copysign(math.floor(abs(v) * STEPS_PER_UNIT + 0.5) / STEPS_PER_UNIT, v)

    def ad(self, v: float) -> float:
        """Clip to +-3.8, then quantize.

        Parameters
        ----------
        v : float
            The analog value.
        """
        if v > FULL_SCALE or v < -FULL_SCALE:
            self.ad_clips += 1
            v = FULL_SCALE if v > 0.0 else -FULL_SCALE
        return self._quantize(v) if self.quantize else v

    def da(self, v: float) -> float:
        """Quantise, then clip to +-3.8 (a NaN passes).

        Parameters
        ----------
        v : float
            The command.
        """
        if self.quantize:
            v = self._quantize(v)
        if v > FULL_SCALE or v < -FULL_SCALE:
            self.da_clips += 1
            v = FULL_SCALE if v > 0.0 else -FULL_SCALE
        return v


def run_python(code, model, ag, nx, nf, *, ideal: bool, quantize: bool, capacity: float):
    """The loop in Python on the generated Python modules (the path without a C compiler).

    Parameters
    ----------
    code : ControllerCode
        The controller's sources.
    model : LoopModel
        The loop's one-step map for the run's frame and plant.
    ag : ndarray
        Ground acceleration at the samples (n + 1 values).
    nx, nf : ndarray
        Displacement (m) and force (N) sensor noise per sample (n values).
    ideal : bool
        The ideal transfer system (x_e = y; the controller is not called).
    quantize : bool
        18-bit quantization of the converters (their clipping stays).
    capacity : float
        The actuator's force capacity (N): a run reaching it is failed.
    """
    conv = Converters(quantize)
    step = python_step(code, conv)
    n = nx.size
    fi = model.floor
    nstates = 6 if ideal else 11
    Ad = model.Ad[:nstates, :nstates]
    Bd = model.Bd[:nstates]
    acc = [float(v) for v in model.acc]
    m_e, c_e, k_e = model.m_e, model.c_e, model.k_e
    y_out = np.zeros((n, 3))
    xm_out, f_out, u_out = np.zeros(n), np.zeros(n), np.zeros(n)
    va_out = np.zeros((n, 2))
    X = np.zeros(nstates)
    w = np.zeros(4)
    f_used, over, bad, k = 0.0, -1, -1, 0
    ag_list, nx_list, nf_list = ag.tolist(), nx.tolist(), nf.tolist()
    for k in range(n):
        state = X.tolist()
        y = state[fi]
        v = state[3 + fi]
        a = 0.0
        for j in range(6):
            a += acc[j] * state[j]
        a += acc[6] * f_used
        a += acc[7] * ag_list[k]
        if ideal:
            force = m_e * a + c_e * v + k_e * y
            xe = y
        else:
            force, xe = state[8], state[9]
        xm = xe + nx_list[k]
        u = 0.0 if ideal else step(y, v, a, xm)
        y_out[k] = state[:3]
        xm_out[k], f_out[k], u_out[k] = xm, force, u
        va_out[k, 0], va_out[k, 1] = v, a
        if not (
            math.isfinite(y) and math.isfinite(force) and math.isfinite(xm) and math.isfinite(u)
        ):
            bad = k
            break
        if over < 0 and abs(force) >= capacity:
            over = k
        w[0], w[1], w[2], w[3] = u, f_used, ag_list[k], ag_list[k + 1]
        X = Ad @ X + Bd @ w
        f_used = force + nf_list[k]
    recorded = k + 1 if bad >= 0 else n
    trace = getattr(step, "trace", None)  # an adaptive controller's theta and counts
    if trace is not None and not ideal:
        trace = np.frombuffer(trace, dtype=float).reshape(-1, step.width)[:recorded]
    else:
        trace = None
    return {
        "y": y_out[:recorded],
        "xm": xm_out[:recorded],
        "force": f_out[:recorded],
        "u": u_out[:recorded],
        "va": va_out[:recorded],
        "trace": trace,
        "ad_clips": conv.ad_clips,
        "da_clips": conv.da_clips,
        "over": over,
        "bad": bad,
    }


def run_loop(code, model, ag, nx, nf, *, kind: str, ideal: bool, quantize: bool, capacity: float):
    """One run on the path ``kind`` ("c" or "python").

    Parameters
    ----------
    code : ControllerCode
        The controller's sources.
    model : LoopModel
        The loop's one-step map for the run's frame and plant.
    ag : ndarray
        Ground acceleration at the samples (n + 1 values).
    nx, nf : ndarray
        Displacement (m) and force (N) sensor noise per sample (n values).
    kind : {"c", "python"}
        The compiled C (:mod:`ffgen.rths.native`) or the generated Python.
    ideal : bool
        The ideal transfer system (x_e = y; the controller is not called).
    quantize : bool
        18-bit quantization of the converters (their clipping stays).
    capacity : float
        The actuator's force capacity (N): a run reaching it is failed.
    """
    if kind == "c":
        return load(code).run(model, ag, nx, nf, ideal=ideal, quantize=quantize, capacity=capacity)
    return run_python(code, model, ag, nx, nf, ideal=ideal, quantize=quantize, capacity=capacity)
