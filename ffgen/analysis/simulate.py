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
(for example :class:`ffgen.designers.lqg.LQGController`); its return value is added to the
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

Speed and size: without feedback the command is known in advance, and each fixed-plant
segment is run in modal coordinates (one first-order complex recursion per pole, evaluated by a
vectorized scan); with feedback one lean Python loop in the same coordinates
(:func:`ffgen.analysis.plant_sampling.run_open` / ``run_closed``, block by block, so memory
beyond the run's arrays stays bounded). FIR controllers are applied with numpy's convolution,
so scipy.signal (about 1 s to import) is not loaded. A record longer than
:data:`ffgen.analysis.signals.MAX_SAMPLES` is refused before anything is allocated. BLAS
threads are pinned to one (threadpoolctl) while the loop runs: the matrices are small, and
the results must not depend on the machine's thread count.

Input checks: a reference beyond :data:`MAX_DISPLACEMENT_M` is refused (squares and the
controller's taps would overflow double precision) and one beyond :data:`PLAUSIBLE_M` draws a
:class:`~ffgen.errors.FFGenWarning` (ffgen works in metres); a sampling rate whose Nyquist
frequency lies below the plant's fastest pole draws a warning too. Overflow during the run is
an :class:`~ffgen.errors.EvaluationError` naming the cause, never a numpy RuntimeWarning.
"""

from __future__ import annotations

import io
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from ffgen.analysis.adaptive_step import AdaptiveRunner
from ffgen.analysis.current_pulse import check_pulse, pulse_schedule
from ffgen.analysis.metrics import tracking_metrics
from ffgen.analysis.plant_sampling import (
    HOLDS,
    common_state_space,
    discretize_plant,
    run_closed,
    run_open,
)
from ffgen.analysis.signals import check_length
from ffgen.derive.plant import as_plant
from ffgen.errors import EvaluationError, FFGenWarning
from ffgen.files.atomic import write_atomic
from ffgen.lti import lfilter

__all__ = ["simulate_tracking", "TrackingRun", "write_run", "MAX_DISPLACEMENT_M", "PLAUSIBLE_M"]

#: References beyond this (m) are refused: squared, or through the controller's taps (up to
#: 1e15 in sum), they would overflow double precision.
MAX_DISPLACEMENT_M = 1e100
#: References beyond this (m) draw a warning: ffgen works in metres, an actuator's stroke is
#: millimetres.
PLAUSIBLE_M = 10.0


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
    theta : numpy.ndarray or None
        For an adaptive controller, theta at every sample (n x terms, real units).
    """

    t: object
    desired: object
    command: object
    measured: object
    fs: float
    sensor: object = None
    plant_index: object = None
    info: dict = field(default_factory=dict)
    theta: object = None

    @property
    def error(self):
        """Tracking error, measured - desired (m)."""
        return self.measured - self.desired

    def metrics(self, **kwargs) -> dict:
        """All tracking metrics of :func:`ffgen.analysis.metrics.tracking_metrics`."""
        return tracking_metrics(self.desired, self.measured, self.fs, **kwargs)


# -- the simulation -------------------------------------------------------------------------
def simulate_tracking(
    controller,
    plant,
    reference,
    fs,
    *,
    hold: str = "zoh",
    pulse=None,
    feedback=None,
    noise_std: float = 0.0,
    seed: int = 0,
    initial: str = "rest",
    progress: bool = False,
) -> TrackingRun:
    """Run a virtual tracking test.

    Parameters
    ----------
    controller : DiscreteFeedforward, AdaptiveFeedforward or None
        The feedforward; None sends the desired displacement as the command. An
        :class:`~ffgen.designers.adaptive.AdaptiveFeedforward` adapts from the measurement (with
        its noise) every sample; it runs alone (no ``feedback``) and its theta is recorded.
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
    progress : bool
        Show a progress bar on stderr for a long run (:func:`ffgen.progress.progress`).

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
    desired = _check_reference(reference, fs)
    if hold not in HOLDS:
        raise EvaluationError(f"unknown hold {hold!r}; choose one of {', '.join(HOLDS)}")
    if initial not in ("rest", "steady"):
        raise EvaluationError(f"initial must be 'rest' or 'steady', got {initial!r}")
    if not (math.isfinite(noise_std) and 0 <= noise_std <= MAX_DISPLACEMENT_M):
        raise EvaluationError(
            f"noise standard deviation must be >= 0 m and at most "
            f"{MAX_DISPLACEMENT_M:g} m, got {noise_std!r}"
        )
    if controller is not None and abs(controller.fs - fs) > 1e-9 * fs:
        raise EvaluationError(
            f"controller {controller.name} is designed for {controller.fs:g} Hz, "
            f"the simulation runs at {fs:g} Hz"
        )
    n = len(desired)
    plants = [as_plant(plant)]
    schedule = np.zeros(n, np.int8)
    if pulse is not None:
        plant2, freq_hz, duty = check_pulse(pulse, fs)
        plants.append(plant2)
        schedule = pulse_schedule(n, fs, freq_hz, duty)
    _check_rate(fs, plants)
    sss, coords = common_state_space(plants)
    # the matrices are small: one BLAS thread, the same results on every machine
    with threadpool_limits(limits=1, user_api="blas"), np.errstate(all="ignore"):
        dplants = [discretize_plant(ss, fs, hold) for ss in sss]
        x0 = float(desired[0]) if initial == "steady" else 0.0
        runner = None
        if getattr(controller, "kind", None) == "adaptive":
            if feedback is not None:
                raise EvaluationError("an adaptive feedforward runs without feedback")
            runner = AdaptiveRunner(controller, record=True)
            feedback = _AdaptiveStep(runner)
            u_ff = np.zeros(len(desired))
            u0 = x0 * controller.theta0[0]
        elif controller is None:
            u_ff = desired.copy()
            u0 = x0
        else:
            b, a = np.asarray(controller.b, float), np.asarray(controller.a, float)
            u_ff = lfilter(b, a, desired, x0=x0)
            u0 = x0 * float(np.sum(b) / np.sum(a))
        state = (
            _equilibrium(sss[schedule[0]], u0) if initial == "steady" else np.zeros(len(sss[0][0]))
        )
        if feedback is None:
            command = u_ff
            measured = run_open(dplants, schedule, command, state, progress)
            sensor = measured
        else:
            feedback.reset(x0=x0)
            command, measured, sensor = run_closed(
                dplants, schedule, u_ff, desired, state, feedback, noise_std, seed, progress
            )
    _check_finite(command, measured, desired)
    info = {
        "hold": hold,
        "plant": plants[0].name,
        "coordinates": coords,
        "initial": initial,
        "noise_std": float(noise_std),
        "seed": int(seed),
        "controller": controller.name if controller is not None else "none",
        "feedback": type(feedback).__name__ if feedback is not None else "none",
    }
    if pulse is not None:
        info["pulse"] = {
            "plant": plants[1].name,
            "freq_hz": float(pulse[1]),
            "duty": float(pulse[2]),
        }
    t = np.arange(n, dtype=float)
    t /= fs
    if runner is not None:
        info["adaptive"] = {"updates": runner.updates, "clipped": runner.clipped}
    return TrackingRun(
        t,
        desired,
        np.asarray(command, float),
        np.asarray(measured, float),
        fs,
        sensor=np.asarray(sensor, float),
        plant_index=schedule,
        info=info,
        theta=None if runner is None else np.asarray(runner.history, float),
    )


class _AdaptiveStep:
    """An adaptive feedforward as the loop's feedback: its step makes the whole command."""

    def __init__(self, runner: AdaptiveRunner):
        self.runner = runner

    def reset(self, x0: float = 0.0) -> None:
        self.runner.reset(x0)

    def step(self, desired: float, measured: float) -> float:
        return self.runner.step((desired,), measured)


def _equilibrium(ss, u0):
    A, B, _, _ = ss
    if u0 == 0.0:
        return np.zeros(A.shape[0])
    try:
        return -np.linalg.solve(A, B[:, 0] * u0)
    except np.linalg.LinAlgError:
        raise EvaluationError(
            "the plant has a pole at s = 0; it has no equilibrium for initial='steady'"
        ) from None


def _check_fs(fs) -> float:
    try:
        fs = float(fs)
    except (TypeError, ValueError):
        raise EvaluationError(f"fs must be a number, got {fs!r}") from None
    if not (math.isfinite(fs) and fs > 0):
        raise EvaluationError(f"fs must be positive and finite, got {fs!r}")
    return fs


def _check_reference(reference, fs):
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
    check_length(x.size, fs, "the reference", "use a shorter record")
    if not np.all(np.isfinite(x)):
        raise EvaluationError("reference contains NaN or infinite values")
    peak = float(np.max(np.abs(x)))
    if peak > MAX_DISPLACEMENT_M:
        raise EvaluationError(
            f"reference peaks at {peak:.3g} m, beyond the "
            f"{MAX_DISPLACEMENT_M:g} m double precision can simulate; give "
            "the displacement in metres"
        )
    if peak > PLAUSIBLE_M:
        warnings.warn(
            f"reference peaks at {peak:.3g} m; ffgen works in metres (is it in mm?)",
            FFGenWarning,
            stacklevel=3,
        )
    return x.copy()


def _check_rate(fs, plants):
    """Warn when the Nyquist frequency lies below the fastest pole of a plant: the sampled
    loop cannot follow the dynamics it is meant to cancel."""
    fastest = max(
        (float(np.max(np.abs(p.poles()))) / (2 * math.pi) for p in plants if p.n_poles), default=0.0
    )
    if fastest > fs / 2:
        warnings.warn(
            f"fs = {fs:g} Hz: its Nyquist frequency {fs / 2:.3g} Hz is below the "
            f"plant's fastest pole ({fastest:.3g} Hz); is fs in Hz?",
            FFGenWarning,
            stacklevel=3,
        )


def _check_finite(command, measured, desired):
    for what, x in (("command", command), ("measured displacement", measured)):
        if not np.all(np.isfinite(x)):
            peak = float(np.max(np.abs(desired)))
            raise EvaluationError(
                f"the simulated {what} overflowed double precision (the "
                f"reference peaks at {peak:.3g} m); check the units of the "
                "reference and the plant's gain"
            )


def write_run(path, run: TrackingRun, error: type[Exception] = EvaluationError) -> None:
    """Write a run atomically (:func:`ffgen.files.atomic.write_atomic`): ``.npz`` (t, desired,
    command, measured, sensor, plant_index, and theta of an adaptive run) or ``.csv`` (t_s,
    desired_m, command_m, measured_m, and theta_0, theta_1, ...; 17 significant digits).

    The file's bytes are built in memory first (.npz: the arrays' size; .csv: about 95 bytes a
    sample), then renamed into place, so a failure leaves no partial file.

    Parameters
    ----------
    path : str or os.PathLike
        The file: ``.npz`` or ``.csv``.
    run : TrackingRun
        The run.
    error : type of Exception
        The exception raised when the file cannot be written.
    """
    path = Path(path)
    buffer = io.BytesIO()
    theta = () if run.theta is None else (run.theta,)
    if path.suffix.lower() == ".npz":
        arrays = dict(
            t=run.t,
            desired=run.desired,
            command=run.command,
            measured=run.measured,
            sensor=run.sensor,
            plant_index=run.plant_index,
        )
        np.savez(buffer, **arrays, **({"theta": run.theta} if theta else {}))
    elif path.suffix.lower() == ".csv":
        head = "t_s,desired_m,command_m,measured_m"
        if theta:
            head += "".join(f",theta_{j}" for j in range(run.theta.shape[1]))
        buffer.write(head.encode() + b"\n")
        step = 1 << 16
        columns = (run.t, run.desired, run.command, run.measured) + theta
        for a in range(0, len(run.t), step):  # a block at a time: no n x 4 copy
            block = np.column_stack([c[a : a + step] for c in columns])
            np.savetxt(buffer, block, delimiter=",", fmt="%.17g")
    else:
        raise error(f"cannot write {str(path)!r}: use a .csv or .npz file name")
    write_atomic(path, buffer.getbuffer(), error=error)
