"""Virtual tracking test: a discrete controller driving a continuous plant model.

``simulate_tracking(controller, plant, reference, fs)`` runs the loop of Fig. 3 of the paper
sample by sample and returns a :class:`TrackingRun` (desired, command, measured, metrics).

Timing (sample i at t_i = i / fs)
---------------------------------
The controller computes command u_i from the desired x_i (and, with feedback, from the
measurement available at sample i); the measured sample y_i is compared with x_i at the
same instant.

Hold models (:mod:`ffgen.analysis.plant_sampling`)
---------------------------------------------------
``hold="zoh"`` (default, a real DAC)
    u_i is held constant on [t_i, t_{i+1}) and the continuous plant is integrated exactly.
    The measured sample y_i = C x(t_i) is the exact continuous output at t_i; it cannot depend
    on u_i, and the hold adds about half a sample of delay. Its frequency response is
    :func:`ffgen.analysis.plant_sampling.sampled_freqresp` (exact).
``hold="none"`` (an ideal "no hold" plant)
    The plant is discretized by Tustin's rule at fs; y_i responds to u_i at the same instant,
    so a controller equal to 1/G (at the warped frequency) tracks perfectly.

Time-varying specimen (``pulse=(plant2, freq_hz, duty)``)
-------------------------------------------------------------
A current pulse (:mod:`ffgen.analysis.current_pulse`) switches the plant between ``plant``
(base) and ``plant2``. Both plants must have the same order, and both are written in ONE
state coordinate system (:func:`ffgen.analysis.plant_sampling.common_state_space`: physical
coordinates for all-pole models, else the observable canonical form), so the state carries
across a switch unchanged.

Feedback and measurement noise
------------------------------
``feedback`` is any object with ``reset(x0=0.0)`` and ``step(desired_i, measured_i) -> float``
(for example :class:`ffgen.analysis.lqg.LQGController`); its return value is added to the
feedforward command u_i. ``measured_i`` is the measurement available when u_i is computed:
y_i for a plant without direct feedthrough (ZOH of a strictly proper model), otherwise (no
hold, or a proper model) the previous sample y_{i-1}, since y_i itself depends on u_i.
``noise_std`` adds Gaussian noise (metres, ``numpy.random.default_rng(seed)``) to the
measurement fed back only; the metrics compare the *true* plant output with the desired one.

Initial conditions
------------------
``initial="rest"`` (default): controller history, plant state and feedback at zero — the
reference should start at rest (see :func:`ffgen.analysis.signals.rest_problem`).
``initial="steady"``: everything initialized as if the reference had stayed at its first
value forever (controller history = x_0, plant in equilibrium for the resulting command),
the remedy for a record that does not start at zero.

Speed: without feedback the command is known in advance, and each fixed-plant segment is
run in modal coordinates (one first-order complex recursion per pole, evaluated by a
vectorized scan); with feedback one lean Python loop in the same coordinates. FIR
controllers are applied with numpy's convolution, so scipy.signal (about 1 s to import) is
not loaded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ffgen.analysis.current_pulse import check_pulse, pulse_schedule
from ffgen.analysis.metrics import tracking_metrics
from ffgen.analysis.plant_sampling import HOLDS, common_state_space, discretize_plant
from ffgen.derive.plant import as_plant
from ffgen.errors import EvaluationError

__all__ = ["simulate_tracking", "TrackingRun"]


@dataclass
class TrackingRun:
    """Result of :func:`simulate_tracking`.

    Attributes
    ----------
    t, desired, command, measured : numpy.ndarray
        Time (s), desired displacement, command sent to the plant, true plant output (m).
    fs : float
        Sampling rate in Hz.
    sensor : numpy.ndarray
        The measurement fed back (measured + noise); equal to ``measured`` without noise.
    plant_index : numpy.ndarray
        0 where the base plant is active, 1 where the pulse plant is.
    info : dict
        Settings of the run (hold, plants, pulse, noise, initial).
    """

    t: object
    desired: object
    command: object
    measured: object
    fs: float
    sensor: object = None
    plant_index: object = None
    info: dict = field(default_factory=dict)

    @property
    def error(self):
        """Tracking error, measured - desired (m)."""
        return self.measured - self.desired

    def metrics(self, **kwargs) -> dict:
        """All tracking metrics of :func:`ffgen.analysis.metrics.tracking_metrics`."""
        return tracking_metrics(self.desired, self.measured, self.fs, **kwargs)


# -- the simulation -------------------------------------------------------------------------
def simulate_tracking(controller, plant, reference, fs, *, hold: str = "zoh", pulse=None,
                      feedback=None, noise_std: float = 0.0, seed: int = 0,
                      initial: str = "rest") -> TrackingRun:
    """Run a virtual tracking test.

    Parameters
    ----------
    controller : DiscreteFeedforward or None
        The feedforward; None sends the desired displacement as the command.
    plant : Plant (or anything :func:`ffgen.derive.plant.as_plant` takes)
        The "true" plant (the specimen condition during the test).
    reference : array_like
        Desired displacement at fs (m).
    fs : float
        Sampling rate in Hz; must equal ``controller.fs``.
    hold : {"zoh", "none"}
        Hold model (module docstring).
    pulse : (Plant, float, float), optional
        (plant2, freq_hz, duty): a current pulse switching between ``plant`` and plant2.
    feedback : object, optional
        ``reset(x0)`` / ``step(desired_i, measured_i) -> correction``.
    noise_std : float
        Standard deviation (m) of Gaussian noise on the measurement fed back.
    seed : int
        Seed of the noise.
    initial : {"rest", "steady"}
        Start from rest, or in equilibrium at the first reference value.

    Returns
    -------
    TrackingRun

    Examples
    --------
    >>> import numpy as np
    >>> from ffgen.derive.plant import Plant
    >>> from ffgen.analysis.signals import blwn
    >>> x = blwn((0, 5), 1e-3, 5.0, seed=0, fs=2000.0)
    >>> run = simulate_tracking(None, Plant.builtin("avgA"), x, 2000.0)
    >>> round(run.metrics()["rms_error_percent"], 1) > 1
    True
    """
    fs = _check_fs(fs)
    desired = _check_reference(reference)
    if hold not in HOLDS:
        raise EvaluationError(f"unknown hold {hold!r}; choose one of {', '.join(HOLDS)}")
    if initial not in ("rest", "steady"):
        raise EvaluationError(f"initial must be 'rest' or 'steady', got {initial!r}")
    if not (math.isfinite(noise_std) and noise_std >= 0):
        raise EvaluationError(f"noise standard deviation must be >= 0, got {noise_std!r}")
    if controller is not None and abs(controller.fs - fs) > 1e-9 * fs:
        raise EvaluationError(f"controller {controller.name} is designed for {controller.fs:g} Hz, "
                              f"the simulation runs at {fs:g} Hz")
    n = len(desired)
    plants = [as_plant(plant)]
    schedule = np.zeros(n, np.int8)
    if pulse is not None:
        plant2, freq_hz, duty = check_pulse(pulse, fs)
        plants.append(plant2)
        schedule = pulse_schedule(n, fs, freq_hz, duty)
    sss, coords = common_state_space(plants)
    dplants = [discretize_plant(ss, fs, hold) for ss in sss]

    x0 = float(desired[0]) if initial == "steady" else 0.0
    if controller is None:
        u_ff = desired.copy()
        u0 = x0
    else:
        b, a = np.asarray(controller.b, float), np.asarray(controller.a, float)
        u_ff = _controller_output(b, a, desired, x0)
        u0 = x0 * float(np.sum(b) / np.sum(a))
    state = _equilibrium(sss[schedule[0]], u0) if initial == "steady" else np.zeros(len(sss[0][0]))

    if feedback is None:
        command = u_ff
        measured = _run_open(dplants, schedule, command, state)
        sensor = measured
    else:
        noise = (np.random.default_rng(seed).normal(0.0, noise_std, n) if noise_std > 0
                 else np.zeros(n))
        feedback.reset(x0=x0)
        command, measured, sensor = _run_closed(dplants, schedule, u_ff, desired, state,
                                                feedback, noise)
    info = {"hold": hold, "plant": plants[0].name, "coordinates": coords, "initial": initial,
            "noise_std": float(noise_std), "seed": int(seed),
            "controller": controller.name if controller is not None else "none",
            "feedback": type(feedback).__name__ if feedback is not None else "none"}
    if pulse is not None:
        info["pulse"] = {"plant": plants[1].name, "freq_hz": float(pulse[1]),
                         "duty": float(pulse[2])}
    t = np.arange(n) / fs
    return TrackingRun(t, desired, np.asarray(command, float), np.asarray(measured, float), fs,
                       sensor=np.asarray(sensor, float), plant_index=schedule, info=info)


def _controller_output(b, a, x, x0):
    """Controller run over x, its history at x0 (0: from rest).

    FIR designs (BDM, CDM, fits) use numpy's convolution; only IIR designs need
    scipy.signal.lfilter, whose import alone costs about a second.
    """
    if len(a) == 1:
        padded = np.concatenate([np.full(len(b) - 1, x0), x])
        return np.convolve(padded, b / a[0], mode="valid")
    # scipy.signal costs about 1 s to import: only IIR controllers need it
    from scipy.signal import lfilter, lfilter_zi
    if x0 == 0.0:
        return lfilter(b, a, x)
    m = max(len(b), len(a))
    bb = np.concatenate([b, np.zeros(m - len(b))])
    aa = np.concatenate([a, np.zeros(m - len(a))])
    return lfilter(b, a, x, zi=lfilter_zi(bb, aa) * x0)[0]


def _first_order(lam: complex, x):
    """y_i = lam y_{i-1} + x_i from y_{-1} = 0, for |lam| < 1, without a Python loop.

    A Hillis-Steele scan: after the pass with shift s every y_i holds the 2s most recent
    terms; it stops when the terms left out are below double precision.
    """
    y = np.array(x, dtype=complex)
    s, power = 1, complex(lam)
    tail = 1.0 / max(1.0 - abs(lam), 1e-300)
    while s < len(y) and abs(power) * tail > 1e-18:
        y[s:] = y[s:] + power * y[:-s]
        s *= 2
        power = power * power
    return y


def _equilibrium(ss, u0):
    A, B, _, _ = ss
    if u0 == 0.0:
        return np.zeros(A.shape[0])
    try:
        return -np.linalg.solve(A, B[:, 0] * u0)
    except np.linalg.LinAlgError:
        raise EvaluationError("the plant has a pole at s = 0; it has no equilibrium for "
                              "initial='steady'") from None


def _check_fs(fs) -> float:
    try:
        fs = float(fs)
    except (TypeError, ValueError):
        raise EvaluationError(f"fs must be a number, got {fs!r}") from None
    if not (math.isfinite(fs) and fs > 0):
        raise EvaluationError(f"fs must be positive and finite, got {fs!r}")
    return fs


def _check_reference(reference):
    try:
        x = np.asarray(reference, dtype=float)
    except (TypeError, ValueError):
        raise EvaluationError("reference must be a sequence of numbers") from None
    if x.ndim == 2 and 1 in x.shape:
        x = x.ravel()
    if x.ndim != 1:
        raise EvaluationError(f"reference must be one column, got shape {x.shape}")
    if x.size < 2:
        raise EvaluationError("reference needs at least two samples")
    if not np.all(np.isfinite(x)):
        raise EvaluationError("reference contains NaN or infinite values")
    return x.copy()


def _segments(schedule):
    edges = np.flatnonzero(np.diff(schedule)) + 1
    starts = np.concatenate([[0], edges])
    stops = np.concatenate([edges, [len(schedule)]])
    return [(int(a), int(b), int(schedule[a])) for a, b in zip(starts, stops)]


def _run_open(dplants, schedule, u, x_phys):
    """Output for a known command sequence; state carried in physical coordinates."""
    n = len(u)
    y = np.empty(n)
    x_phys = np.asarray(x_phys, float)
    for a, b, k in _segments(schedule):
        p = dplants[k]
        xi = x_phys - p.E[:, 0] * u[a]
        seg = u[a:b]
        if p.modal:
            z0 = p.Vinv @ xi
            g = p.Vinv @ p.Bd[:, 0]
            c = p.Cd[0] @ p.V
            acc = np.zeros(b - a)
            z_end = np.empty(len(z0), complex)
            steps = np.arange(1, b - a + 1)
            for m, lam in enumerate(p.lam):
                # z_{i+1} = lam z_i + g u_i from z_a = z0: the states a+1..b
                zs = _first_order(lam, g[m] * seg) + z0[m] * lam ** steps
                acc += (c[m] * np.concatenate([[z0[m]], zs[:-1]])).real
                z_end[m] = zs[-1]
            y[a:b] = acc + p.Dd * seg
            xi_end = (p.V @ z_end).real
        else:
            xi_end = xi.copy()
            Ad, Bd, Cd = p.Ad, p.Bd[:, 0], p.Cd[0]
            for i in range(a, b):
                y[i] = Cd @ xi_end + p.Dd * u[i]
                xi_end = Ad @ xi_end + Bd * u[i]
        if b < n:
            x_phys = xi_end + p.E[:, 0] * u[b]
    return y


def _run_closed(dplants, schedule, u_ff, desired, x_phys, feedback, noise):
    """Sample-by-sample loop with feedback (lean Python on per-pole complex states).

    Across a switch at sample b the physical state x_b = xi_b + E_p u_b needs the command
    u_b, which the feedback computes at b; the conversion is therefore made after that step.
    """
    n = len(u_ff)
    command = np.empty(n)
    measured = np.empty(n)
    sensor = np.empty(n)
    u_ff_l = u_ff.tolist()
    desired_l = desired.tolist()
    noise_l = noise.tolist()
    step = feedback.step
    x_phys = np.asarray(x_phys, float)
    y_prev = float(dplants[schedule[0]].Cd[0] @ x_phys)  # output at rest before the record
    carry_xi, carry_E = x_phys, np.zeros_like(x_phys)   # x_a = carry_xi + carry_E u_a
    for a, b, k in _segments(schedule):
        p = dplants[k]
        delayed = p.feedthrough or bool(np.any(p.E))
        Dd = p.Dd
        shift = carry_E - p.E[:, 0]                        # xi_a = carry_xi + shift u_a
        if p.modal:
            # w_m = c_m z_m, so that y = Re(sum w) (modes with c_m = 0 keep c_m = 1 and are
            # left out of the sum through `seen`)
            c = p.Cd[0] @ p.V
            scale = np.where(c != 0, c, 1.0)
            seen = bool(np.all(c != 0))
            weight = np.where(c != 0, 1.0, 0.0).tolist()
            gw = (scale * (p.Vinv @ p.Bd[:, 0])).tolist()
            lam = p.lam.tolist()
            w = (scale * (p.Vinv @ carry_xi)).tolist()
            dw = (scale * (p.Vinv @ shift)).tolist()
            out_u, out_y, out_s = [], [], []
            for i in range(a, b):
                if delayed:
                    y_avail = y_prev
                elif seen:
                    y_avail = sum(w).real
                else:
                    y_avail = sum(q * wm for q, wm in zip(weight, w)).real
                sv = y_avail + noise_l[i]
                u = u_ff_l[i] + step(desired_l[i], sv)
                if i == a:
                    w = [wm + dm * u for wm, dm in zip(w, dw)]
                    y = (sum(q * wm for q, wm in zip(weight, w)).real if not seen
                         else sum(w).real) + Dd * u
                elif delayed or not seen:
                    y = (sum(q * wm for q, wm in zip(weight, w)).real if not seen
                         else sum(w).real) + Dd * u
                else:
                    y = y_avail
                out_u.append(u)
                out_y.append(y)
                out_s.append(sv)
                y_prev = y
                w = [lm * wm + gm * u for lm, wm, gm in zip(lam, w, gw)]
            command[a:b], measured[a:b], sensor[a:b] = out_u, out_y, out_s
            xi_end = (p.V @ (np.array(w) / scale)).real
        else:
            Ad, Bd, Cd = p.Ad, p.Bd[:, 0], p.Cd[0]
            xi = carry_xi.copy()
            for i in range(a, b):
                y_avail = y_prev if delayed else float(Cd @ xi)
                s = y_avail + noise_l[i]
                u = u_ff_l[i] + step(desired_l[i], s)
                if i == a:
                    xi = xi + shift * u
                y = float(Cd @ xi) + Dd * u
                command[i], measured[i], sensor[i] = u, y, s
                y_prev = y
                xi = Ad @ xi + Bd * u
            xi_end = xi
        carry_xi, carry_E = xi_end, p.E[:, 0]
    return command, measured, sensor
