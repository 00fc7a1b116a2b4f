"""LQG feedback around the feedforward controller (Section 3.2 and Fig. 3 of the paper).

The feedforward ``G_FF`` makes the actuator follow the desired displacement when the model is
right; the LQG feedback corrects what is left when it is not (specimen changes, model error,
disturbances). Following Phillips and Spencer (2011), the feedback is model based: a discrete
state space of the plant model, a steady-state Kalman filter on the measured displacement and
an LQR on the tracking error. The command sent to the servo-controller is (Fig. 3)::

    u_i = G_FF(z) x_des_i + u_fb_i,     u_fb_i = LQG(x_meas_i - x_des_i)

What was chosen (the paper leaves it open)
------------------------------------------
* **Error coordinates.** The feedback sees only the tracking error ``m_i = x_meas_i - x_des_i``.
  With a good feedforward ``G_FF ~ 1/G``, the error is ``m = G u_fb + w``, where ``w`` is what
  the feedforward leaves (model mismatch, hold delay): the plant model driven by the correction
  plus a disturbance. The controller therefore needs neither the feedforward command nor the
  absolute position, and rest at any displacement is its zero state.
* **Disturbance model: a random walk at the plant input** ``d_{i+1} = d_i + n_i``. The Kalman
  filter estimates the plant state and ``d``; the control ``u_fb = -K x_hat - d_hat`` cancels the
  estimated disturbance, which gives integral action (zero steady-state error) without an
  uncontrollable integrator in the LQR.
* **LQR** on the output error: cost ``sum q (C x)^2 + r u^2`` (plus ``1e-9 q |C|^2 |x|^2`` so the
  Riccati equation is well posed for any model).
* **Current estimator.** ``m_i`` is measured before ``u_i`` is sent, so the filter uses it at
  once (``x_hat_{i|i}``): no extra sample of delay.

The result is a linear compensator ``s_{i+1} = Ac s_i + Bc m_i``, ``u_fb_i = Cc s_i + Dc m_i``
with ``n + 1`` states (n = plant order) that the code generators emit.

Examples
--------
>>> from ffgen.derive.plant import Plant
>>> lqg = design_lqg(Plant.builtin("avgA"), 2000.0)
>>> lqg.n_states
4
>>> bool(max(abs(lqg.closed_loop_poles())) < 1)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg import matrix_balance, solve_discrete_are

from ffgen.analysis.bad_data import BAD_COMMAND, BAD_INPUT, CLIPPED, input_limits, is_bad
from ffgen.analysis.plant_sampling import sampled_freqresp
from ffgen.controller import Port
from ffgen.derive.naming import check_name
from ffgen.derive.plant import as_plant
from ffgen.errors import EvaluationError
from ffgen.lti import state_space_response, tf2ss, zoh

__all__ = ["LQGController", "design_lqg", "DEFAULT_WEIGHTS"]

# Tuned on the paper's models at 2 kHz (bench/bench_table3.py): the avgA feedforward plus this
# LQG on the 0.0 A / 2.5 A plants cuts the RMS tracking error by well over 30 %, with the
# closed loop stable for all three identified models.
DEFAULT_WEIGHTS = {"q": 100.0, "r": 1.0, "process_noise": 3e-3, "measurement_noise": 1.0}

MAX_ORDER = 12
#: Sampling rate at which process_noise is defined (the paper's 2 kHz).
REFERENCE_FS = 2000.0


@dataclass(frozen=True)
class LQGController:
    """A discrete LQG feedback compensator on the tracking error.

    Attributes
    ----------
    fs : float
        Sampling rate in Hz.
    plant : Plant
        The continuous model the design used.
    A, B, C : tuple of tuple of float
        ZOH discretization of the plant (balanced coordinates), ``x_{i+1} = A x_i + B u_i``,
        ``y_i = C x_i``.
    K : tuple of float
        LQR gain on the plant state (``u = -K x - d``).
    L : tuple of float
        Kalman gain (current-estimator form) of the augmented state ``[x; d]``.
    Ac, Bc, Cc, Dc : tuple
        The compensator from ``m = measured - desired`` to the correction:
        ``s_{i+1} = Ac s_i + Bc m_i``, ``u_fb_i = Cc s_i + Dc m_i``.
    weights : tuple of (str, float)
        q, r, process_noise, measurement_noise.
    name : str
        C identifier used by the code generators.
    """

    fs: float
    plant: object
    A: tuple
    B: tuple
    C: tuple
    K: tuple
    L: tuple
    Ac: tuple
    Bc: tuple
    Cc: tuple
    Dc: float
    weights: tuple = ()
    name: str = "lqg"
    _state: list = field(default_factory=list, compare=False, repr=False)
    _guard: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self):
        self._guard["u_limit"] = math.inf
        self.reset()

    kind = "lqg"
    """Registry key of this controller kind (:class:`ffgen.controller.Controller`)."""

    @property
    def dt(self) -> float:
        return 1.0 / self.fs

    @property
    def input_ports(self) -> tuple:
        return (
            Port("x_desired", "m", "desired displacement"),
            Port("x_measured", "m", "measured displacement"),
        )

    @property
    def output_ports(self) -> tuple:
        return (Port("u_fb", "command", "correction added to the feedforward command"),)

    def with_name(self, name: str) -> LQGController:
        return replace(self, name=check_name(name), _state=[], _guard={})

    # -- protocol of ffgen.analysis.simulate (feedback=...) -------------------------------------
    @property
    def n_states(self) -> int:
        return len(self.Ac)

    def reset(self, x0: float = 0.0) -> None:
        """Back to rest. ``x0`` (the rest displacement) is accepted for the simulation
        protocol; the compensator acts on the error, so rest at any x0 is the zero state."""
        self._state[:] = [0.0] * len(self.Ac)
        limit = self._guard.get("u_limit", math.inf)
        self._guard.clear()
        self._guard.update(
            u_limit=limit,
            x_limit=tuple(input_limits([0, 0], self.fs)),
            x_good=[float(x0), float(x0)],
            u_held=0.0,
            bad_inputs=0,
            bad_commands=0,
            clips=0,
            status=0,
        )

    def set_u_limit(self, u_limit: float) -> None:
        """Clip the correction to ``±u_limit`` (kept by reset; default none).

        Parameters
        ----------
        u_limit : float
        """
        self._guard["u_limit"] = float(u_limit)

    @property
    def counts(self) -> dict:
        """The bad-data counts and the last step's status (docs/safety.md)."""
        g = self._guard
        return {k: g[k] for k in ("bad_inputs", "bad_commands", "clips", "status")}

    def applied(self, excess: float) -> None:
        """Anti-windup: the correction applied differed from the returned one by ``excess``
        (applied - returned; the command was clipped downstream): the estimator is driven by
        the applied one, ``s += Ba excess`` with ``Ba = [B; 0]``.

        Parameters
        ----------
        excess : float
        """
        s = self._state
        for i, b in enumerate((*self.B, 0.0)):
            s[i] = s[i] + b * excess

    def step(self, desired: float, measured: float) -> float:
        """Correction added to the feedforward command at this sample.

        The arithmetic order is that of the generated C code (same sums, left to right), and
        so is the bad-data policy (docs/safety.md): a bad sample replaced by the last good
        one with the held correction returned, a non-finite result discarding the step, the
        correction clipped to ``±u_limit`` with the estimator driven by the clipped one.
        """
        g = self._guard
        status = 0
        values = [float(desired), float(measured)]
        for k, v in enumerate(values):
            if is_bad(v, g["x_limit"][k]):
                values[k] = g["x_good"][k]
                status = BAD_INPUT
        desired, measured = values
        s = self._state
        m = measured - desired
        u = self.Dc * m
        for j in range(len(s)):
            u += self.Cc[j] * s[j]
        new = []
        for row, bc in zip(self.Ac, self.Bc):
            acc = bc * m
            for j in range(len(s)):
                acc += row[j] * s[j]
            new.append(acc)
        if not all(v - v == 0.0 for v in (u, *new)):  # inf - inf and NaN: NaN
            g["status"] = status | BAD_COMMAND
            g["bad_commands"] += 1
            g["bad_inputs"] += status & BAD_INPUT
            return g["u_held"]
        s[:] = new
        g["x_good"] = values
        computed = u
        u = min(max(u, -g["u_limit"]), g["u_limit"])
        if u != computed:
            status |= CLIPPED
            g["clips"] += 1
            self.applied(u - computed)
        if status & BAD_INPUT:  # the state as for the substituted input, the output held
            g["status"] = status
            g["bad_inputs"] += 1
            return g["u_held"]
        g["status"] = status
        g["u_held"] = u
        return u

    def run(self, desired, measured):
        """Corrections for whole sequences (a fresh state; open loop, for tests)."""
        self.reset()
        return [self.step(float(d), float(y)) for d, y in zip(desired, measured)]

    # -- analysis ------------------------------------------------------------------------------
    def closed_loop_poles(self, plant=None):
        """Poles (z-plane) of the loop of this compensator with ``plant`` (default: the
        design model) discretized by ZOH at fs. All inside the unit circle = stable."""
        A, B, C = _zoh(plant if plant is not None else self.plant, self.fs)[:3]
        Ac, Bc, Cc = np.array(self.Ac), np.array(self.Bc)[:, None], np.array(self.Cc)[None, :]
        Dc = self.Dc
        # u = Cc s + Dc C x ; x' = A x + B u ; s' = Ac s + Bc C x
        top = np.hstack([A + Dc * B @ C, B @ Cc])
        bottom = np.hstack([Bc @ C, Ac])
        return np.linalg.eigvals(np.vstack([top, bottom]))

    def freqresp(self, f_hz):
        """Compensator response C(e^{j w dt}) from m = measured - desired to the correction."""
        return state_space_response(self.Ac, self.Bc, self.Cc, self.Dc, f_hz, self.fs)

    def margins(self, plant=None, points: int = 4000) -> dict:
        """Loop figures with ``plant`` (default: the design model) through a ZOH: crossover
        frequency (Hz) and phase margin (deg) of the loop gain L = -C G, and the peak of the
        sensitivity |1/(1 + L)| (how much the feedback can amplify errors somewhere)."""
        A, B, C, _ = _zoh(plant if plant is not None else self.plant, self.fs)
        f = np.logspace(-2, np.log10(0.499 * self.fs), points)
        loop = -self.freqresp(f) * state_space_response(A, B, C, 0.0, f, self.fs)
        above = np.abs(loop) >= 1.0
        cross = np.flatnonzero(above[:-1] & ~above[1:])
        out = {"peak_sensitivity": float(np.max(np.abs(1.0 / (1.0 + loop))))}
        if cross.size:
            k = int(cross[0])
            out["crossover_hz"] = float(f[k])
            out["phase_margin_deg"] = float(180.0 + np.degrees(np.angle(loop[k])))
        return out

    def tracking_response(self, ff, plant, f_hz, hold: str = "zoh"):
        """Measured/desired with feedforward ``ff`` plus this feedback on ``plant`` (Fig. 3):
        ``y = G (G_FF r + C (d y - r))``, so ``y/r = G (G_FF - C) / (1 - G C d)``, where the
        measurement delay d is 1 with a ZOH (y_i is known before command i) and z^-1 without
        a hold (y_i already depends on command i, so the feedback sees y_{i-1}, as in
        :func:`ffgen.analysis.simulate.simulate_tracking`)."""
        g = sampled_freqresp(plant, self.fs, f_hz, hold)
        c = self.freqresp(f_hz)
        d = 1.0 if hold == "zoh" else np.exp(-2j * np.pi * np.asarray(f_hz, float) / self.fs)
        return g * (ff.freqresp(f_hz) - c) / (1 - g * c * d)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "fs": self.fs,
            "n_states": self.n_states,
            "plant": self.plant.to_dict() if hasattr(self.plant, "to_dict") else None,
            "weights": dict(self.weights),
            "input": "m = measured - desired (m)",
            "output": "correction added to u_FF",
            "A": [list(r) for r in self.A],
            "B": list(self.B),
            "C": list(self.C),
            "K": list(self.K),
            "L": list(self.L),
            "Ac": [list(r) for r in self.Ac],
            "Bc": list(self.Bc),
            "Cc": list(self.Cc),
            "Dc": self.Dc,
            "closed_loop_spectral_radius": float(max(abs(self.closed_loop_poles()))),
        }


def _zoh(plant, fs):
    """Balanced ZOH state space (A, B, C) of a strictly proper plant; EvaluationError else."""
    try:
        plant = as_plant(plant)
    except Exception as exc:  # noqa: BLE001 - any unusable plant is a user error here
        raise EvaluationError(f"LQG: unusable plant ({exc})") from None
    num, den = plant.num_float, plant.den_float
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise EvaluationError("LQG: plant coefficients are not finite")
    if plant.relative_degree < 1:
        raise EvaluationError(
            f"LQG: plant {plant.name!r} is not strictly proper (relative "
            f"degree {plant.relative_degree}); the LQG needs y_i before u_i"
        )
    if plant.n_poles > MAX_ORDER:
        raise EvaluationError(f"LQG: plant order {plant.n_poles} exceeds {MAX_ORDER}")
    if not (math.isfinite(fs) and fs > 0):
        raise EvaluationError(f"LQG: fs must be a positive finite number, got {fs!r}")
    # controllable canonical form (that of scipy.signal.tf2ss), sampled exactly with a ZOH
    a, b, c, _ = tf2ss(num, den)
    ad, bd, cd = _balance(*zoh(a, b, fs), c)
    if not (np.all(np.isfinite(ad)) and np.all(np.isfinite(bd)) and np.all(np.isfinite(cd))):
        raise EvaluationError("LQG: the discretized plant is not finite")
    return ad, bd, cd, plant


def _static_gain(plant) -> float:
    """|G(0)|, or the peak |G| on a log grid when G(0) is 0 or infinite (for normalizing)."""
    g0 = abs(plant.dc_gain()) if plant.den[-1] != 0 else math.inf
    if 0 < g0 < math.inf:
        return g0
    peak = float(np.max(np.abs(plant.freqresp(np.logspace(-3, 4, 400)))))
    return peak if 0 < peak < math.inf else 1.0


def _balance(a, b, c):
    """Diagonal similarity so A, B and C have comparable entries (generated code, float)."""
    n = a.shape[0]
    big = np.zeros((n + 1, n + 1))
    big[:n, :n], big[:n, n:], big[n:, :n] = a, b, c
    _, (scale, _) = matrix_balance(big, permute=False, separate=True)
    t = scale[:n] / scale[n]
    return a * (1 / t)[:, None] * t[None, :], b[:, :] / t[:, None], c * t[None, :]


def design_lqg(
    plant,
    fs: float,
    *,
    q: float = DEFAULT_WEIGHTS["q"],
    r: float = DEFAULT_WEIGHTS["r"],
    process_noise: float = DEFAULT_WEIGHTS["process_noise"],
    measurement_noise: float = DEFAULT_WEIGHTS["measurement_noise"],
    name: str = "lqg",
) -> LQGController:
    """Design the LQG feedback for ``plant`` at ``fs``.

    Parameters
    ----------
    plant : Plant or anything :func:`ffgen.derive.plant.as_plant` takes
        Strictly proper continuous model (descending powers of s).
    fs : float
        Sampling rate in Hz (ZOH discretization).
    q, r : float
        LQR weights on the squared tracking error and the squared correction (only q/r
        matters; larger q/r = stiffer feedback).
    process_noise : float
        Variance per sample of the input-disturbance random walk (only the ratio
        process_noise/measurement_noise matters; larger = faster disturbance estimate,
        higher loop bandwidth).
    measurement_noise : float
        Variance of the displacement measurement noise.

    Notes
    -----
    r and process_noise are given for a plant of unit static gain; they are rescaled by
    ``g0 = |G(0)|`` (``r g0^2``, ``process_noise / g0^2``), so the same weights give the same
    loop for a model in other units; process_noise is per sample at 2 kHz and is scaled by
    ``(2000 / fs)^2`` so the loop bandwidth stays about the same at other sampling rates. The
    defaults (q/r = 100, process/measurement = 3e-3) give a crossover near 12 Hz and about
    70 deg of phase margin on the paper's models.
    name : str
        C identifier for the generated code.

    Raises
    ------
    EvaluationError
        Improper/biproper or non-finite plant, bad weights, a model the Riccati equations
        cannot handle (not stabilizable / detectable).
    """
    for key, value in dict(
        q=q, r=r, process_noise=process_noise, measurement_noise=measurement_noise
    ).items():
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
            or value <= 0
        ):
            raise EvaluationError(f"LQG: {key} must be a positive finite number, got {value!r}")
    if not isinstance(name, str) or not name.isidentifier():
        raise EvaluationError(f"LQG: name {name!r} is not a C identifier")
    A, B, C, plant = _zoh(plant, fs)
    n = A.shape[0]
    # Weights are meant for a plant of unit static gain: rescale them by |G(0)| so the loop
    # does not depend on the units of the command.
    # The noise ratio is per sample at REFERENCE_FS; (REFERENCE_FS/fs)^2 keeps the estimator
    # bandwidth (~ sqrt(w/v) fs) the same at other sampling rates.
    g0 = _static_gain(plant)
    r_eff = r * g0**2
    w_eff = process_noise / g0**2 * (REFERENCE_FS / float(fs)) ** 2
    try:
        # LQR on the output error.
        Q = q * (C.T @ C) + 1e-9 * q * (C @ C.T).item() * np.eye(n)
        P = solve_discrete_are(A, B, Q, np.array([[r_eff]]))
        K = np.linalg.solve(r_eff + B.T @ P @ B, B.T @ P @ A)  # 1 x n
        # Kalman filter of [x; d] with d a random walk entering at the plant input.
        Aa = np.block([[A, B], [np.zeros((1, n)), np.ones((1, 1))]])
        Ca = np.hstack([C, np.zeros((1, 1))])
        W = np.zeros((n + 1, n + 1))
        W[n, n] = w_eff
        W[:n, :n] = 1e-9 * w_eff * np.eye(n)
        S = solve_discrete_are(Aa.T, Ca.T, W, np.array([[measurement_noise]]))
        L = S @ Ca.T / ((Ca @ S @ Ca.T).item() + measurement_noise)  # (n+1) x 1, current form
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise EvaluationError(
            f"LQG: Riccati equation has no stabilizing solution for plant {plant.name!r} ({exc})"
        ) from None
    # Compensator: s = predicted [x; d]; m_i measured; u = -[K 1] s_{i|i}.
    Ka = np.hstack([K, np.ones((1, 1))])
    I_LC = np.eye(n + 1) - L @ Ca
    Ba = np.vstack([B, np.zeros((1, 1))])
    Acl = Aa - Ba @ Ka
    Ac = Acl @ I_LC
    Bc = Acl @ L
    Cc = -Ka @ I_LC
    Dc = -(Ka @ L).item()
    mats = (A, B, C, K, L, Ac, Bc, Cc)
    if not all(np.all(np.isfinite(m)) for m in mats):
        raise EvaluationError("LQG: design produced non-finite gains")
    ctrl = LQGController(
        fs=float(fs),
        plant=plant,
        A=_t2(A),
        B=_t1(B),
        C=_t1(C),
        K=_t1(K),
        L=_t1(L),
        Ac=_t2(Ac),
        Bc=_t1(Bc),
        Cc=_t1(Cc),
        Dc=Dc,
        weights=(
            ("q", float(q)),
            ("r", float(r)),
            ("process_noise", float(process_noise)),
            ("measurement_noise", float(measurement_noise)),
        ),
        name=name,
    )
    if max(abs(ctrl.closed_loop_poles())) >= 1.0:
        raise EvaluationError(f"LQG: the nominal closed loop with {plant.name!r} is unstable")
    return ctrl


def _t1(m):
    return tuple(float(v) for v in m.ravel())


def _t2(m):
    return tuple(tuple(float(v) for v in row) for row in m)
