"""Sampling a continuous plant at fs: the state spaces a discrete loop runs and the frequency
response a discrete controller sees.

Hold models
-----------
``hold="zoh"`` (default, a real DAC)
    The command is held constant over each sample and the continuous plant is integrated
    exactly (:func:`zoh`, the matrix exponential of the plant augmented with the held input).
    The output sampled at t_i cannot depend on the command sent at t_i, and the hold adds about
    half a sample of delay (at low frequency the sampled response is G(jw) e^{-jw dt/2}).
``hold="none"`` (an ideal "no hold" plant)
    The plant is discretized by Tustin's rule (the trapezoidal rule in state space) at fs.
    Its sampled response is G at the *warped* frequency, exactly:
    ``G_d(e^{j 2 pi f dt}) = G(j 2 pi f_c)``, ``f_c = (fs / pi) tan(pi f / fs)``
    (f_c = 50.10 Hz for f = 50 Hz at 2 kHz). There is no hold delay: the output responds to
    the command at the same instant.

One state space for several plants
----------------------------------
:func:`common_state_space` writes plants of the same order in ONE state coordinate system,
so that a state can carry across a switch from one plant to another unchanged:

* all-pole models (no zeros; the paper's actuators): *physical* coordinates
  x = [y, y', ..., y^(n-1)] (displacement, velocity, acceleration, ...), scaled by powers of
  a fixed frequency for conditioning. A change of damper current changes the dynamics, not
  the actuator's position or velocity, so the output and its first n-1 derivatives are
  continuous at a switch;
* models with zeros: the observable canonical form (y = x_1 for every model), so the
  output is continuous at a switch (its derivatives may jump, since the state then mixes
  input and output derivatives).

Running a sampled plant
-----------------------
:func:`run_open` (a known command sequence) and :func:`run_closed` (a feedback controller in
the loop) run one or more sampled plants over a 0/1 schedule of which is active, block by block
of :data:`CHUNK_SAMPLES` samples, so their memory beyond the output arrays does not grow with
the record. Without feedback each pole is a first-order complex recursion evaluated by a
vectorized scan; with feedback one lean Python loop in the same modal coordinates.

Examples
--------
>>> from ffgen.derive.plant import Plant
>>> g = sampled_freqresp(Plant.builtin("avgA"), 2000.0, [1.0])
>>> bool(abs(abs(g[0]) / abs(Plant.builtin("avgA").freqresp(1.0)) - 1) < 1e-4)
True
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ffgen.derive.plant import as_plant
from ffgen.errors import EvaluationError
from ffgen.lti import state_space_response, tf2ss, zoh  # zoh: re-exported, as before
from ffgen.progress import progress

__all__ = [
    "HOLDS",
    "common_state_space",
    "zoh",
    "DiscretePlant",
    "discretize_plant",
    "sampled_freqresp",
    "run_open",
    "run_closed",
    "CHUNK_SAMPLES",
]

HOLDS = ("zoh", "none")
#: The runners work on blocks of this many samples: their temporaries are O(block), not O(n).
CHUNK_SAMPLES = 1 << 16
# Modal coordinates are used when the eigenvector matrix is this well conditioned.
_MAX_MODAL_COND = 1e8


def common_state_space(plants):
    """Continuous (A, B, C, D) of each plant in one shared state coordinate system.

    All-pole plants: x_k = y^(k-1) / w^(k-1) (scaled physical coordinates, w fixed from the
    first plant); otherwise the observable canonical form (y = x_1). See the module doc.

    Parameters
    ----------
    plants : sequence of Plant (or anything :func:`ffgen.derive.plant.as_plant` takes)
        Proper models of one order.

    Returns
    -------
    list of (A, B, C, D) numpy arrays, and the coordinate name ("physical" or "observable").

    Raises
    ------
    EvaluationError
        Plants of different orders, an improper plant or a static gain.
    """
    plants = [as_plant(p) for p in plants]
    n = plants[0].n_poles
    for p in plants:
        if p.n_poles != n:
            raise EvaluationError(
                f"plants {plants[0].name} and {p.name} have different orders "
                f"({n} and {p.n_poles}); a switching specimen needs one state "
                "space"
            )
        if p.n_zeros > p.n_poles:
            raise EvaluationError(f"plant {p.name} is improper; it cannot be simulated")
    if n == 0:
        raise EvaluationError("a static gain is not a plant model to simulate")
    physical = all(p.n_zeros == 0 for p in plants)
    den0 = plants[0].den_float / plants[0].den_float[0]
    w = abs(den0[-1]) ** (1.0 / n) if den0[-1] != 0 else 1.0
    out = []
    for p in plants:
        den = p.den_float / p.den_float[0]
        num = p.num_float / p.den_float[0]
        a = den[1:]
        if physical:
            # y^(n) = -sum a_k y^(n-k) + b0 u, in x_k = y^(k-1) / w^(k-1)
            A = np.diag(np.full(n - 1, w), 1)
            A[-1, :] = -a[::-1] / w ** (n - 1 - np.arange(n))
            B = np.zeros((n, 1))
            B[-1, 0] = num[0] / w ** (n - 1)
            C = np.zeros((1, n))
            C[0, 0] = 1.0
            D = np.zeros((1, 1))
        else:
            A, B, C, D = tf2ss(p.num_float, p.den_float, form="observable")
        out.append((A, B, C, D))
    return out, "physical" if physical else "observable"


@dataclass
class DiscretePlant:
    """One plant sampled at fs: ``xi_{i+1} = Ad xi_i + Bd u_i``, ``y_i = Cd xi_i + Dd u_i``.

    The physical (common) state is ``x_i = xi_i + E u_i`` (E = 0 for the ZOH; for Tustin the
    explicit state xi is shifted by the trapezoidal rule's input term). ``lam``, ``V``,
    ``Vinv`` are the eigenvalues and eigenvectors of Ad when V is well conditioned (modal
    coordinates), else None.
    """

    Ad: object
    Bd: object
    Cd: object
    Dd: float
    E: object
    hold: str
    A: object = None
    lam: object = None
    V: object = None
    Vinv: object = None

    @property
    def feedthrough(self) -> bool:
        return self.Dd != 0.0

    @property
    def modal(self) -> bool:
        return self.lam is not None

    @cached_property
    def powers(self):
        """``lam ** (1..CHUNK_SAMPLES)`` per pole (modal plants): the free response of a block."""
        return self.lam[:, None] ** np.arange(1, CHUNK_SAMPLES + 1)

    def freqresp(self, f_hz, fs: float):
        """Exact frequency response of the sampled plant at frequencies in Hz."""
        return state_space_response(self.Ad, self.Bd, self.Cd, self.Dd, f_hz, fs)


def discretize_plant(ss, fs: float, hold: str = "zoh") -> DiscretePlant:
    """Sample one continuous (A, B, C, D) at fs with a zero-order hold or Tustin's rule.

    Parameters
    ----------
    ss : tuple
        The continuous state space (A, B, C, D) of one plant.
    fs : float
        Sampling rate in Hz.
    hold : {"zoh", "none"}
        Zero-order hold, or Tustin's rule (no hold delay).

    Raises
    ------
    EvaluationError
        Unknown hold, or an unstable plant.
    """
    A, B, C, D = ss
    n = A.shape[0]
    dt = 1.0 / fs
    if hold == "zoh":
        Ad, Bd = zoh(A, B, fs)
        Cd, Dd = C, D
        E = np.zeros((n, 1))
    elif hold == "none":
        # trapezoidal rule x_{i+1} = Phi x_i + Gam (u_i + u_{i+1}); explicit state xi = x - Gam u
        h = dt / 2.0
        P = np.linalg.inv(np.eye(n) - h * A)
        Phi = P @ (np.eye(n) + h * A)
        Gam = P @ (h * B)
        Ad, Bd, Cd, Dd, E = Phi, (Phi + np.eye(n)) @ Gam, C, C @ Gam + D, Gam
    else:
        raise EvaluationError(f"unknown hold {hold!r}; choose one of {', '.join(HOLDS)}")
    plant = DiscretePlant(
        np.asarray(Ad), np.asarray(Bd), np.asarray(Cd), float(Dd[0, 0]), np.asarray(E), hold, A=A
    )
    lam, V = np.linalg.eig(plant.Ad)
    if np.linalg.cond(V) < _MAX_MODAL_COND:
        plant.lam, plant.V, plant.Vinv = lam, V, np.linalg.inv(V)
    if np.max(np.abs(lam)) >= 1.0:
        raise EvaluationError(
            "the plant model is unstable (a pole in the right half plane or "
            "on the imaginary axis); a tracking simulation needs a stable plant"
        )
    return plant


def sampled_freqresp(plant, fs: float, f_hz, hold: str = "zoh"):
    """Frequency response of the plant as the controller sees it: sampled with the hold model.

    ``hold="zoh"``: the exact ZOH equivalent; ``hold="none"``: Tustin, i.e. G(j 2 pi f_c)
    with ``f_c = (fs / pi) tan(pi f / fs)``.

    Parameters
    ----------
    plant : Plant-like
        The continuous plant.
    fs : float
        Sampling rate in Hz.
    f_hz : ndarray
        Frequencies in Hz.
    hold : {"zoh", "none"}
        The hold model.
    """
    (ss,), _ = common_state_space([plant])
    return discretize_plant(ss, fs, hold).freqresp(f_hz, fs)


# -- running sampled plants -----------------------------------------------------------------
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


def _blocks(schedule):
    """(start, stop, plant index, first of its segment, last of its segment) of the blocks
    of at most CHUNK_SAMPLES samples into which the fixed-plant segments are cut."""
    edges = np.flatnonzero(np.diff(schedule)) + 1
    starts = np.concatenate([[0], edges]).tolist()
    stops = np.concatenate([edges, [len(schedule)]]).tolist()
    out = []
    for a, b in zip(starts, stops):
        for c0 in range(a, b, CHUNK_SAMPLES):
            c1 = min(c0 + CHUNK_SAMPLES, b)
            out.append((c0, c1, int(schedule[a]), c0 == a, c1 == b))
    return out


def run_open(dplants, schedule, u, x_phys, show: bool = False):
    """Output of the plants ``dplants[schedule[i]]`` for a known command ``u``, from the
    physical state ``x_phys``; the state is carried across a switch in physical coordinates.

    ``show`` draws a progress bar (:func:`ffgen.progress.progress`).

    Parameters
    ----------
    dplants : sequence of DiscretePlant
        The sampled plants.
    schedule : ndarray of int
        Index into ``dplants`` per sample.
    u : ndarray
        The command.
    x_phys : ndarray
        The initial physical state.
    show : bool
        Draw a progress bar.
    """
    n = len(u)
    y = np.empty(n)
    x_phys = np.asarray(x_phys, float)
    blocks = _blocks(schedule)
    for c0, c1, k, first, last in progress(blocks, len(blocks), "tracking", show, "block"):
        p = dplants[k]
        if first:
            xi = x_phys - p.E[:, 0] * u[c0]
            if p.modal:
                z = np.asarray(p.Vinv @ xi, complex)
                g = p.Vinv @ p.Bd[:, 0]
                c = p.Cd[0] @ p.V
        seg = u[c0:c1]
        if p.modal:
            acc = np.zeros(c1 - c0)
            for m, lam in enumerate(p.lam):
                # z_{i+1} = lam z_i + g u_i from z_c0: the states c0+1..c1
                zs = _first_order(lam, g[m] * seg)
                zs += z[m] * p.powers[m, : c1 - c0]
                acc += (c[m] * np.concatenate([[z[m]], zs[:-1]])).real
                z[m] = zs[-1]
            y[c0:c1] = acc + p.Dd * seg
        else:
            Ad, Bd, Cd = p.Ad, p.Bd[:, 0], p.Cd[0]
            for i in range(c0, c1):
                y[i] = Cd @ xi + p.Dd * u[i]
                xi = Ad @ xi + Bd * u[i]
        if last and c1 < n:
            xi_end = (p.V @ z).real if p.modal else xi
            x_phys = xi_end + p.E[:, 0] * u[c1]
    return y


def run_closed(
    dplants,
    schedule,
    u_ff,
    desired,
    x_phys,
    feedback,
    noise_std: float = 0.0,
    seed: int = 0,
    show: bool = False,
):
    """Sample-by-sample loop with feedback (lean Python on per-pole complex states).

    Returns (command, measured, sensor). ``feedback.step(desired_i, sensor_i)`` is added to
    the feedforward ``u_ff``; the sensor is the measurement available at sample i plus
    Gaussian noise of ``noise_std`` (``numpy.random.default_rng(seed)``, drawn block by block:
    the same sequence as one draw of n). Across a switch at sample b the physical state
    x_b = xi_b + E_p u_b needs the command u_b, which the feedback computes at b; the
    conversion is therefore made after that step.

    Parameters
    ----------
    dplants : sequence of DiscretePlant
        The sampled plants.
    schedule : ndarray of int
        Index into ``dplants`` per sample.
    u_ff : ndarray
        The feedforward command.
    desired : ndarray
        The desired displacement, handed to the feedback.
    x_phys : ndarray
        The initial physical state.
    feedback : object
        Has ``step(desired_i, sensor_i)`` -> the feedback command of sample i.
    noise_std : float
        Standard deviation of the Gaussian sensor noise.
    seed : int
        Seed of that noise.
    show : bool
        Draw a progress bar.
    """
    n = len(u_ff)
    command, measured, sensor = np.empty(n), np.empty(n), np.empty(n)
    rng = np.random.default_rng(seed)
    step = feedback.step
    x_phys = np.asarray(x_phys, float)
    y_prev = float(dplants[schedule[0]].Cd[0] @ x_phys)  # output at rest before the record
    carry_xi, carry_E = x_phys, np.zeros_like(x_phys)  # x_a = carry_xi + carry_E u_a
    blocks = _blocks(schedule)
    for c0, c1, k, first, last in progress(blocks, len(blocks), "tracking", show, "block"):
        p = dplants[k]
        if first:
            delayed = p.feedthrough or bool(np.any(p.E))
            Dd = p.Dd
            shift = carry_E - p.E[:, 0]  # xi_a = carry_xi + shift u_a
            if p.modal:
                # w_m = c_m z_m, so that y = Re(sum w) (modes with c_m = 0 keep c_m = 1 and
                # are left out of the sum through `seen`)
                c = p.Cd[0] @ p.V
                scale = np.where(c != 0, c, 1.0)
                seen = bool(np.all(c != 0))
                weight = np.where(c != 0, 1.0, 0.0).tolist()
                gw = (scale * (p.Vinv @ p.Bd[:, 0])).tolist()
                lam = p.lam.tolist()
                w = (scale * (p.Vinv @ carry_xi)).tolist()
                dw = (scale * (p.Vinv @ shift)).tolist()
            else:
                xi = carry_xi.copy()
        m = c1 - c0
        uff, des = u_ff[c0:c1].tolist(), desired[c0:c1].tolist()
        noise = (rng.normal(0.0, noise_std, m) if noise_std > 0 else np.zeros(m)).tolist()
        if p.modal:
            out_u, out_y, out_s = [], [], []
            for j in range(m):
                if delayed:
                    y_avail = y_prev
                elif seen:
                    y_avail = sum(w).real
                else:
                    y_avail = sum(q * wm for q, wm in zip(weight, w)).real
                sv = y_avail + noise[j]
                u = uff[j] + step(des[j], sv)
                if first and j == 0:
                    w = [wm + dm * u for wm, dm in zip(w, dw)]
                    y = (
                        sum(q * wm for q, wm in zip(weight, w)).real if not seen else sum(w).real
                    ) + Dd * u
                elif delayed or not seen:
                    y = (
                        sum(q * wm for q, wm in zip(weight, w)).real if not seen else sum(w).real
                    ) + Dd * u
                else:
                    y = y_avail
                out_u.append(u)
                out_y.append(y)
                out_s.append(sv)
                y_prev = y
                w = [lm * wm + gm * u for lm, wm, gm in zip(lam, w, gw)]
            command[c0:c1], measured[c0:c1], sensor[c0:c1] = out_u, out_y, out_s
        else:
            Ad, Bd, Cd = p.Ad, p.Bd[:, 0], p.Cd[0]
            for j in range(m):
                y_avail = y_prev if delayed else float(Cd @ xi)
                sv = y_avail + noise[j]
                u = uff[j] + step(des[j], sv)
                if first and j == 0:
                    xi = xi + shift * u
                y = float(Cd @ xi) + Dd * u
                command[c0 + j], measured[c0 + j], sensor[c0 + j] = u, y, sv
                y_prev = y
                xi = Ad @ xi + Bd * u
        if last:
            xi_end = (p.V @ (np.array(w) / scale)).real if p.modal else xi
            carry_xi, carry_E = xi_end, p.E[:, 0]
    return command, measured, sensor
