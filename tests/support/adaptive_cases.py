"""The closed loop and the reference runs the adaptive code-generation tests compare with
(tests/backends/test_adaptive.py, tests/backends/test_adaptive_matlab.py)."""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np

from ffgen.analysis.adaptive_step import AdaptiveRunner
from ffgen.analysis.simulate import simulate_tracking
from ffgen.derive.plant import Plant
from ffgen.designers.adaptive import design_adaptive

FS = 2000.0
N = 6000
STRICT = ["-pedantic", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off"]
SUPPORT = Path(__file__).parent

CASES = {
    "grad": {"law": "gradient"},
    "rls": {"law": "rls"},
    "rls_given2": {"law": "rls", "given": 2},
    "clip": {"law": "rls", "u_max": 0.009},
}


def run(cmd, **kw):
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stdout}\n{res.stderr}"
    return res.stdout


def adf_of(case):
    return design_adaptive("avgA", FS, name=f"ad_{case}", **CASES[case])


def loop_signals():
    """x (with x', x'' analytic) and x_m from a closed loop: the avgA design adapting on the
    2.5A plant (ZOH), with sensor noise, so every law has something to learn."""
    t = np.arange(N) / FS
    w = 2 * math.pi * 3.0
    taper = np.minimum(t / 0.5, 1.0)
    x = 0.01 * np.sin(w * t) * taper
    run_ = simulate_tracking(
        design_adaptive("avgA", FS), Plant.builtin("2.5A"), x, FS, noise_std=1e-6, seed=1
    )
    # derivatives of the product with the ramp (the ramp's kink only changes x')
    xd1 = 0.01 * (w * np.cos(w * t) * taper + np.sin(w * t) * (t < 0.5) / 0.5)
    xd2 = 0.01 * (-(w**2) * np.sin(w * t) * taper + 2 * w * np.cos(w * t) * (t < 0.5) / 0.5)
    return np.vstack([x, xd1, xd2]), np.asarray(run_.sensor)


def reference(adf, xs, xm, x0=0.0, actions=()):
    """u and theta of AdaptiveRunner; ``actions`` maps a sample to "freeze"/"thaw"/"reset"."""
    r = AdaptiveRunner(adf)
    r.reset(x0)
    at = dict(actions)
    u, th = [], []
    for i in range(len(xm)):
        act(r, at.get(i), x0)
        u.append(r.step(list(xs[: adf.given + 1, i]), float(xm[i])))
        th.append(r.theta)
    return np.array(u), np.array(th), r


def act(obj, what, x0):
    """Freeze, thaw or reset a controller (the reference or a generated one)."""
    if what == "freeze":
        obj.freeze(True)
    elif what == "thaw":
        obj.freeze(False)
    elif what == "reset":
        obj.reset(x0)


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))
