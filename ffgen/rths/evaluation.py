"""The benchmark's evaluation criteria J1-J9 (the ordering of its F4_evaluation.m).

With x_m the measured specimen displacement, y^(j) the numerical substructure's floor
displacements (y^(f) the desired one, f the specimen floor) and x_r^(j) the reference frame's,
all sampled at 4096 Hz and ``std`` with ddof = 1:

* J1: delay in ms, the lag k = 0..49 of the largest corr(x_m[k:], y^(f)[:N-k]), times dt,
  rounded to 0.1 ms;
* J2 = 100 std(x_m - y^(f)) / std(y^(f)), J3 = 100 max|x_m - y^(f)| / max|y^(f)|;
* J4 = 100 std(x_m - x_r^(f)) / std(x_r^(f)), J5 the same with max|.|;
* J6, J7 = 100 std(y^(j) - x_r^(j)) / std(x_r^(j)) for the other two floors (2 and 3 when
  the specimen is at floor 1), J8, J9 the same with max|.|.

J2-J9 are percentages at full precision (the benchmark's script rounds them to 0.01).

Examples
--------
>>> import numpy as np
>>> t = np.arange(4096) / 4096
>>> y = np.sin(2 * np.pi * 2 * t)
>>> J = criteria(y, np.column_stack([y, y, y]), np.column_stack([y, y, y]), floor=0)
>>> J[:3]
[0.0, 0.0, 0.0]
"""

from __future__ import annotations

import math

import numpy as np

from ffgen.rths.model import FS

__all__ = ["criteria", "J_NAMES", "MAX_LAG", "summarize"]

J_NAMES = ("J1", "J2", "J3", "J4", "J5", "J6", "J7", "J8", "J9")
MAX_LAG = 50


def _delay_ms(xm, y, fs: float) -> float:
    """J1 from the Pearson correlation at each lag, with running sums for the windows' means
    and variances (einsum for the cross terms: BLAS dot is slow on long vectors when the
    machine is busy)."""
    n = xm.size
    a, b = xm - xm.mean(), y - y.mean()  # centred once: no cancellation in the sums
    ca = np.concatenate([[0.0], np.cumsum(a)])
    cb = np.concatenate([[0.0], np.cumsum(b)])
    caa = np.concatenate([[0.0], np.cumsum(a * a)])
    cbb = np.concatenate([[0.0], np.cumsum(b * b)])
    best, lag = -math.inf, 0
    for k in range(min(MAX_LAG, n - 2)):
        m = n - k
        sa, sb = ca[n] - ca[k], cb[m]
        saa, sbb = caa[n] - caa[k], cbb[m]
        sab = float(np.einsum("i,i->", a[k:], b[:m]))
        var = (saa - sa * sa / m) * (sbb - sb * sb / m)
        r = (sab - sa * sb / m) / math.sqrt(var) if var > 0 else -math.inf
        if r > best:
            best, lag = r, k
    return math.floor(lag / fs * 1e4 + 0.5) / 10.0


def _ratio(num: float, den: float) -> float:
    return 100.0 * num / den if den > 0 else math.inf


def criteria(xm, y, xr, floor: int = 0, fs: float = FS) -> list:
    """[J1, ..., J9] of one run.

    Parameters
    ----------
    xm : array (N,)
        Measured specimen displacement.
    y, xr : arrays (N, 3)
        Floor displacements of the numerical substructure and of the reference frame.
    floor : int
        Index 0..2 of the specimen floor.
    fs : float
        Sampling rate in Hz (J1 is a time in ms).
    """
    xm = np.asarray(xm, float)
    y, xr = np.asarray(y, float), np.asarray(xr, float)
    desired, ref = y[:, floor], xr[:, floor]
    std = lambda v: float(np.std(v, ddof=1))  # noqa: E731
    peak = lambda v: float(np.max(np.abs(v)))  # noqa: E731
    out = [
        _delay_ms(xm, desired, fs),
        _ratio(std(xm - desired), std(desired)),
        _ratio(peak(xm - desired), peak(desired)),
        _ratio(std(xm - ref), std(ref)),
        _ratio(peak(xm - ref), peak(ref)),
    ]
    others = [j for j in range(3) if j != floor]
    out += [_ratio(std(y[:, j] - xr[:, j]), std(xr[:, j])) for j in others]
    out += [_ratio(peak(y[:, j] - xr[:, j]), peak(xr[:, j])) for j in others]
    return out


def _stats(rows):
    """mean, std (ddof 1; 0 for one run) and worst (largest) of each column."""
    arr = np.array(rows, dtype=float)
    if arr.size == 0:
        return None
    std = np.std(arr, axis=0, ddof=1) if arr.shape[0] > 1 else np.zeros(arr.shape[1:])
    return {
        "mean": np.mean(arr, axis=0).tolist(),
        "std": std.tolist(),
        "worst": np.max(arr, axis=0).tolist(),
    }


def summarize(runs: list) -> dict:
    """Statistics over the runs (nominal and perturbed) that have J values.

    Parameters
    ----------
    runs : list of dict
        The run records (nominal first), as :func:`ffgen.rths.runs.run_task` gives them.
    """
    done = [r for r in runs if r["J"] is not None]
    out = {
        "runs": len(runs),
        "failed": sum(1 for r in runs if r["failed"]),
        "evaluated": len(done),
        "J": _stats([r["J"] for r in done]),
    }
    for key in ("J2_ratio", "J4_ratio", "peak_force_N"):
        values = [[r[key]] for r in done if r.get(key) is not None and math.isfinite(r[key])]
        stats = _stats(values)
        out[key] = {k: v[0] for k, v in stats.items()} if stats else None
    return out
