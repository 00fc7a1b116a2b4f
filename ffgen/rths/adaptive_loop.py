"""The adaptive feedforward in the benchmark loop: a tuned default and the code it runs as.

:func:`loop_adaptive` designs :func:`ffgen.designers.adaptive.design_adaptive` for the loop:
on the nominal control plant (or ``plant``), at 4096 Hz, reading x, x' and x'' of the
specimen floor from the integrator (``given=2``: differences of the 18-bit x would amplify
its rounding), with the D/A range as its command bound (3.8 V) and a tuning for the loop's
sensor noise and converters:

* regression filter F at 20 Hz, order 8: the sensor noise (1.6e-5 m per sample) reaches e of
  the regression through the 5th difference of F(x_m); F must fall faster than the difference
  rises (order > 5) or the noise above the cut-off dominates e (at 40 Hz with order 4 the
  dead zone it sizes is 8e-3 V, above the whole command). On the nominal plant J2 is
  2.571 % at 40 Hz and 2.532 % at 20 Hz (ideal 2.527 %);
* dead zone 3 x the e the sensor noise causes through F and the regressors (8.1e-6 V);
* normalized-gradient gain 0.1 (a fifth of the noise-free tracks' 0.5: each update follows
  one noisy sample).

The loop runs the code :mod:`ffgen.backends.adaptive` emits for it (C through cffi, or the
Python module), wired by the glue's ``adapt`` structure (:mod:`ffgen.rths.glue`):
``xd = AD(y); vd = AD(v); ad = AD(a); xq = AD(xm); u = DA(adapt(xd, vd, ad, xq))``;
:func:`adaptive_summary` is the line ``ffgen rths`` prints for it.
"""

from __future__ import annotations

import math

from ffgen.designers.adaptive import AdaptiveFeedforward, design_adaptive
from ffgen.errors import RTHSError
from ffgen.rths.loop import FULL_SCALE
from ffgen.rths.model import DISPLACEMENT_NOISE_POWER, FS, control_plant

__all__ = [
    "loop_adaptive",
    "adaptive_summary",
    "LOOP_TUNING",
    "SENSOR_NOISE_RMS",
    "U_MAX",
]

SENSOR_NOISE_RMS = math.sqrt(DISPLACEMENT_NOISE_POWER * FS)
"""RMS (m) of the displacement sensor's noise per sample."""
U_MAX = FULL_SCALE
"""The D/A range (V): the adaptive controller's own command bound."""
LOOP_TUNING = {
    "given": 2,
    "law": "gradient",
    "gain": 0.1,
    "filter_hz": 20.0,
    "filter_order": 8,
    "sensor_noise_rms": SENSOR_NOISE_RMS,
    "u_max": U_MAX,
}
"""The defaults of :func:`loop_adaptive` (see the module docstring)."""


def loop_adaptive(plant=None, **tuning) -> AdaptiveFeedforward:
    """The adaptive feedforward for the loop: ``design_adaptive(plant, 4096, **LOOP_TUNING)``
    with ``tuning`` overriding the defaults (any ``design_adaptive`` keyword).

    Parameters
    ----------
    plant : Plant-like, optional
        The design model (default: the nominal control plant).
    **tuning
        ``design_adaptive`` keywords (law, gain, forgetting, p0, bounds, dead_zone,
        sensor_noise_rms, filter_hz, filter_order, adapt, u_max, given, accuracy, name).

    Examples
    --------
    >>> adf = loop_adaptive()
    >>> adf.given, adf.u_max, adf.inputs
    (2, 3.8, ('x', "x'", "x''", 'x_m'))
    """
    options = {**LOOP_TUNING, "name": "rths_adapt", **tuning}
    if options["given"] > 2:
        raise RTHSError("the loop's integrator provides x, x' and x'' (given <= 2)")
    return design_adaptive(control_plant() if plant is None else plant, FS, **options)


def adaptive_summary(entry: dict) -> str:
    """One line per adaptive controller of a benchmark result (its nominal run): theta at the
    end relative to the design, the number of updates and of clipped samples.

    Parameters
    ----------
    entry : dict
        One controller's entry of :meth:`Benchmark.to_dict` (with ``adaptive``).
    """
    run = entry["nominal"].get("adaptive") or {}
    theta0 = entry["adaptive"]["theta0"]
    end = run.get("theta_end")
    rel = (
        "[" + ", ".join(f"{t / t0:.3f}" for t, t0 in zip(end, theta0)) + "]" if end else "(no run)"
    )
    return (
        f"{entry['controller']}: theta/theta0 at the end {rel}, {run.get('updates', 0)} "
        f"updates, {run.get('clipped', 0)} clipped samples (nominal plant)"
    )
