"""The benchmark's continuous models and their exact one-step maps at fs = 4096 Hz.

States of the loop (11): the numerical substructure ``[y1, y2, y3, y1', y2', y3']`` and the
control plant ``[q, q', F, x_e, x_e']``. Between two samples the command u and the measured
force f_m are held and the ground acceleration is linear, so the two parts do not interact
inside a step: they meet only through the sampled signals (the controller, and f_m one sample
late). One fixed-step RK4 step of a linear system is a matrix polynomial, so the step is the
exact linear map (:func:`rk4_map`)::

    X_{k+1} = Ad X_k + Bd [u_k, f_used_k, ag_k, ag_{k+1}]

which is what the benchmark's Simulink model (ode4 at dt = 1/4096 s) computes, without its
per-stage cost.

Control plant (u in V, x_e in m)::

    q''  = a1b0 (g u - x_e) - beta1 q' - beta2 q
    F'   = q - a2 x_e' - a3 F
    m_e x_e'' + c_e x_e' + k_e x_e = F

x_e/u = g a1b0 / (a1b0 + k_e a3 beta2) = 1.0075 m/V at DC for the nominal parameters: the
benchmark's displacement channels count 1 V as 1 m, so a feedforward designed on this plant
maps metres to volts with no further scaling.

Examples
--------
>>> plant = control_plant()
>>> plant.n_poles, plant.n_zeros, round(plant.dc_gain(), 4)
(5, 0, 1.0075)
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from fractions import Fraction

import numpy as np

from ffgen.derive.plant import Plant
from ffgen.errors import RTHSError
from ffgen.rths.frames import Frame, is_positive_definite

__all__ = [
    "FS",
    "DT",
    "Parameters",
    "NOMINAL",
    "PERTURBATION_STD",
    "draw_parameters",
    "control_plant",
    "LoopModel",
    "loop_model",
    "rk4_map",
    "reference_response",
    "linear_recursion",
    "CAPACITY_N",
    "DISPLACEMENT_NOISE_POWER",
    "FORCE_NOISE_POWER",
    "sensor_noise",
]

FS = 4096.0
DT = 1.0 / FS
CAPACITY_N = 8900.0
DISPLACEMENT_NOISE_POWER = 6.25e-14
FORCE_NOISE_POWER = 1.16e-3

# Fixed plant constants, as decimal strings so the Plant's coefficients are exact.
G = "1.0261"
A1B0 = "2.1283e13"
A2 = "4.2297e6"
M_E = "29.13"
ZETA_E = "0.0097"


@dataclass(frozen=True)
class Parameters:
    """The uncertain parameters of Table 2 (the rest are fixed); c_e follows k_e."""

    a3: float = 3.3
    beta1: float = 425.0
    beta2: float = 9.9976e4
    k_e: float = 1.19e6

    def __post_init__(self):
        for key, value in asdict(self).items():
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
            ):
                raise RTHSError(f"plant parameter {key} must be a finite number, got {value!r}")
        if self.k_e <= 0:
            raise RTHSError(f"plant parameter k_e must be positive, got {self.k_e!r}")

    @property
    def m_e(self) -> float:
        return float(M_E)

    @property
    def c_e(self) -> float:
        """c_e = 2 zeta_e sqrt(k_e m_e)."""
        return 2.0 * float(ZETA_E) * math.sqrt(self.k_e * float(M_E))

    def to_dict(self) -> dict:
        return {"a3": self.a3, "beta1": self.beta1, "beta2": self.beta2, "k_e": self.k_e}

    def scaled(self, **factors) -> Parameters:
        """These parameters with some multiplied by factors: ``NOMINAL.scaled(k_e=0.5)``.

        Parameters
        ----------
        **factors
            Parameter name (a3, beta1, beta2, k_e) -> factor.
        """
        unknown = sorted(set(factors) - set(self.to_dict()))
        if unknown:
            raise RTHSError(
                f"unknown plant parameter(s) {', '.join(unknown)}; "
                "choose among a3, beta1, beta2, k_e"
            )
        return replace(self, **{k: getattr(self, k) * v for k, v in factors.items()})


NOMINAL = Parameters()
PERTURBATION_STD = {"a3": 1.3, "beta1": 3.3, "beta2": 3.31e3, "k_e": 5e4}
"""Standard deviations of Table 2 (normal draws around the nominal values)."""


def draw_parameters(rng: np.random.Generator) -> Parameters:
    """One perturbed plant: a3, beta1, beta2, k_e drawn in that order from ``rng``.

    Parameters
    ----------
    rng : numpy.random.Generator
        The stream the draws come from.
    """
    values = {
        key: float(getattr(NOMINAL, key) + std * rng.standard_normal())
        for key, std in PERTURBATION_STD.items()
    }
    return Parameters(**values)


def _pmul(p, q):
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, x in enumerate(p):
        for j, y in enumerate(q):
            out[i + j] += x * y
    return out


def _exact(value) -> Fraction:
    """A decimal string exactly, a float at its shortest repr."""
    return Fraction(value) if isinstance(value, str) else Fraction(repr(float(value)))


def control_plant(params: Parameters = NOMINAL, name: str = "rths_plant") -> Plant:
    """The 5-pole transfer function u -> x_e of the control plant (descending powers of s).

    ``D(s) = ((m_e s^2 + c_e s + k_e)(s + a3) + a2 s)(s^2 + beta1 s + beta2) + a1b0``,
    ``N = g a1b0``; exact from the decimal parameters except c_e (a square root, taken at
    its double value).

    Parameters
    ----------
    params : Parameters
        The control plant's parameters (Table 2).
    name : str
        The Plant's name.
    """
    specimen = [_exact(M_E), _exact(params.c_e), _exact(params.k_e)]
    den = _pmul(specimen, [Fraction(1), _exact(params.a3)])
    den[-2] += _exact(A2)
    den = _pmul(den, [Fraction(1), _exact(params.beta1), _exact(params.beta2)])
    den[-1] += _exact(A1B0)
    return Plant.from_coeffs(
        [_exact(G) * _exact(A1B0)],
        den,
        name=name,
        source="RTHS benchmark control plant (Silva et al. 2020)",
    )


@dataclass(frozen=True, eq=False)
class LoopModel:
    """Everything the loop needs for one run, as plain arrays (picklable, C-ready).

    Attributes
    ----------
    Ad, Bd : numpy.ndarray
        The exact RK4 step, 11 x 11 and 11 x 4 (inputs u, f_used, ag_k, ag_{k+1}).
    acc : numpy.ndarray
        Coefficients of the specimen floor's acceleration at a sample on
        ``[states 0..5, f_used, ag]`` (the ideal transfer system's force needs it).
    floor : int
        Index 0..2 of the specimen floor.
    m_e, c_e, k_e : float
        The specimen.
    """

    Ad: np.ndarray
    Bd: np.ndarray
    acc: np.ndarray
    floor: int
    m_e: float
    c_e: float
    k_e: float


def partition(frame: Frame, params: Parameters):
    """M_N, K_N, C_N of the numerical substructure (the frame minus the specimen).

    Parameters
    ----------
    frame : Frame
        The reference frame and the specimen floor.
    params : Parameters
        The control plant's parameters (Table 2).
    """
    i = frame.floor - 1
    MN, KN, CN = frame.M.copy(), frame.K.copy(), frame.C.copy()
    MN[i, i] -= params.m_e
    KN[i, i] -= params.k_e
    CN[i, i] -= params.c_e
    for label, matrix, semi in (
        ("mass", MN, False),
        ("stiffness", KN, False),
        ("damping", CN, True),
    ):
        if not is_positive_definite(matrix, semi=semi):
            raise RTHSError(
                f"frame {frame.name!r}: the numerical substructure's {label} matrix "
                f"(frame minus specimen at floor {frame.floor}) is not positive "
                f"{'semi' if semi else ''}definite"
            )
    return MN, KN, CN


def plant_matrices(params: Parameters):
    """Continuous A (5 x 5), B (5,) of the control plant, states [q, q', F, x_e, x_e'].

    Parameters
    ----------
    params : Parameters
        The control plant's parameters (Table 2).
    """
    g, a1b0, a2, m_e = float(G), float(A1B0), float(A2), params.m_e
    A = np.zeros((5, 5))
    A[0, 1] = 1.0
    A[1] = [-params.beta2, -params.beta1, 0.0, -a1b0, 0.0]
    A[2] = [1.0, 0.0, -params.a3, 0.0, -a2]
    A[3, 4] = 1.0
    A[4] = [0.0, 0.0, 1.0 / m_e, -params.k_e / m_e, -params.c_e / m_e]
    B = np.zeros(5)
    B[1] = a1b0 * g
    return A, B


def substructure_matrices(frame: Frame, params: Parameters):
    """Continuous A (6 x 6), and the input columns for f (at the floor) and ag.

    Parameters
    ----------
    frame : Frame
        The reference frame and the specimen floor.
    params : Parameters
        The control plant's parameters (Table 2).
    """
    MN, KN, CN = partition(frame, params)
    inv = np.linalg.inv(MN)
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3:, :3] = -inv @ KN
    A[3:, 3:] = -inv @ CN
    b_f = np.zeros(6)
    b_f[3:] = -inv[:, frame.floor - 1]
    b_ag = np.zeros(6)
    b_ag[3:] = -inv @ frame.M @ np.ones(3)
    return A, b_f, b_ag


def rk4_map(A, B_held, b_linear, h: float):
    """One RK4 step of x' = A x + B_held w + b_linear a(t) over h, a linear in the step.

    Returns ``(Ad, Bd)`` with ``x(h) = Ad x + Bd [w..., a(0), a(h)]`` exactly as RK4 computes it
    (stages at 0, h/2, h/2, h; a(h/2) is the mean of the ends).

    Parameters
    ----------
    A : ndarray
        State matrix (n x n).
    B_held : ndarray
        Input columns of the inputs held over the step (n x m).
    b_linear : ndarray
        Input column of the input a(t) linear over the step (n,).
    h : float
        Step length in s.
    """
    n = A.shape[0]

    def step(x, b0, bm, b1):
        k1 = A @ x + b0
        k2 = A @ (x + 0.5 * h * k1) + bm
        k3 = A @ (x + 0.5 * h * k2) + bm
        k4 = A @ (x + h * k3) + b1
        return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    zero = np.zeros((n, 1))
    Ad = step(np.eye(n), 0.0, 0.0, 0.0)
    cols = [step(zero, b, b, b) for b in np.asarray(B_held, float).reshape(n, -1).T[:, :, None]]
    a = np.asarray(b_linear, float).reshape(n, 1)
    cols.append(step(zero, a, 0.5 * a, 0.0 * a))
    cols.append(step(zero, 0.0 * a, 0.5 * a, a))
    return Ad, np.hstack(cols)


def loop_model(frame: Frame, params: Parameters = NOMINAL, fs: float = FS) -> LoopModel:
    """The exact one-step map of the whole loop for ``frame`` and plant ``params``.

    Parameters
    ----------
    frame : Frame
        The reference frame and the specimen floor.
    params : Parameters
        The control plant's parameters (Table 2).
    fs : float
        Sampling rate in Hz (the loop's 4096).
    """
    As, b_f, b_ag = substructure_matrices(frame, params)
    Ap, bp = plant_matrices(params)
    A = np.zeros((11, 11))
    A[:6, :6], A[6:, 6:] = As, Ap
    held = np.zeros((11, 2))
    held[6:, 0] = bp
    held[:6, 1] = b_f
    linear = np.concatenate([b_ag, np.zeros(5)])
    Ad, Bd = rk4_map(A, held, linear, 1.0 / fs)
    i = frame.floor - 1
    acc = np.concatenate([As[3 + i], [b_f[3 + i], b_ag[3 + i]]])
    return LoopModel(
        np.ascontiguousarray(Ad),
        np.ascontiguousarray(Bd),
        acc,
        i,
        params.m_e,
        params.c_e,
        params.k_e,
    )


def reference_response(frame: Frame, ag, fs: float = FS) -> np.ndarray:
    """Floor displacements (N x 3) of the full frame from rest under the sampled ground
    acceleration ``ag`` (length N, linear between samples): the exact first-order-hold
    solution, as ``lsim`` computes it, in the frame's modal coordinates.

    Parameters
    ----------
    frame : Frame
        The reference frame and the specimen floor.
    ag : array_like
        Ground acceleration at the samples (m/s^2).
    fs : float
        Sampling rate in Hz (the loop's 4096).
    """
    ag = np.asarray(ag, dtype=float)
    h = 1.0 / fs
    inv = np.linalg.inv(frame.M)
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3:, :3] = -inv @ frame.K
    A[3:, 3:] = -inv @ frame.C
    mu, W = np.linalg.eig(A)
    if np.linalg.cond(W) > 1e10:
        raise RTHSError(
            f"frame {frame.name!r}: its modes are (nearly) defective; the reference "
            "response cannot be computed in modal coordinates"
        )
    # one mode of each conjugate pair (weight 2), real modes once
    keep = mu.imag >= 0
    mu, W_keep = mu[keep], W[:, keep]
    weight = np.where(mu.imag > 0, 2.0, 1.0)
    beta = (np.linalg.inv(W) @ np.concatenate([np.zeros(3), -np.ones(3)]))[keep]
    # z_{k+1} = e^{mu h} z_k + beta (g0 ag_k + g1 ag_{k+1}), the integrals of the linear input
    x = mu * h
    step = np.expm1(x)
    g1 = (step - x) / (mu * x)  # int_0^h e^{mu (h - t)} t / h dt
    g0 = step / mu - g1
    drive = np.zeros((ag.size, mu.size), dtype=complex)
    drive[1:] = beta * (np.outer(ag[:-1], g0) + np.outer(ag[1:], g1))
    z = linear_recursion(np.exp(x), drive)
    # einsum, not BLAS: a long matrix product is slow in BLAS on a busy machine
    return np.einsum("km,jm->kj", z, weight * W_keep[:3]).real


def linear_recursion(lam, drive, max_block: int = 2048):
    """z_k = lam z_{k-1} + drive_k (z_{-1} = 0) for each column, |lam| < 1, without a Python
    loop over k.

    Inside a block of B samples, ``z_i = lam^(i+1) cumsum(drive_j lam^-(j+1))``; B is chosen
    so that lam^-B stays below 1e8 (no growth that rounding could notice), and the blocks'
    end states are carried forward with one short loop over the blocks.

    Parameters
    ----------
    lam : array_like
        The poles, one per column (|lam| < 1).
    drive : ndarray
        The input, N x columns.
    max_block : int
        Largest block of samples summed at once.
    """
    lam = np.asarray(lam, dtype=complex)
    n, m = drive.shape
    decay = float(np.max(-np.log(np.maximum(np.abs(lam), 1e-300)), initial=0.0))
    block = (
        int(min(max_block, max(1, math.floor(math.log(1e8) / decay)))) if decay > 0 else max_block
    )
    blocks = -(-n // block)
    y = np.zeros((blocks * block, m), dtype=complex)
    y[:n] = drive
    y = y.reshape(blocks, block, m)
    up = lam[None, :] ** np.arange(1, block + 1)[:, None]  # lam^(i+1), i in a block
    y /= up
    np.cumsum(y, axis=1, out=y)
    y *= up
    carry = np.zeros((blocks, m), dtype=complex)  # state entering block b
    for b in range(1, blocks):
        carry[b] = y[b - 1, -1] + up[-1] * carry[b - 1]
    y += carry[:, None, :] * up[None, :, :]
    return y.reshape(blocks * block, m)[:n]


def sensor_noise(n: int, seed: int, run: int, fs: float = FS, enabled: bool = True):
    """Displacement (m) and force (N) sensor noise of run ``run``: band-limited white noise
    of the benchmark's powers, sqrt(power * fs) per sample, from two independent streams
    seeded by (seed, stream, run) so every controller sees the same noise.

    Parameters
    ----------
    n : int
        Samples.
    seed : int
        The evaluation's seed.
    run : int
        Index of the run (0: nominal).
    fs : float
        Sampling rate in Hz (the loop's 4096).
    enabled : bool
        False: zeros.
    """
    if not enabled:
        return np.zeros(n), np.zeros(n)
    nx = math.sqrt(DISPLACEMENT_NOISE_POWER * fs) * np.random.default_rng(
        [seed, 1, run]
    ).standard_normal(n)
    nf = math.sqrt(FORCE_NOISE_POWER * fs) * np.random.default_rng([seed, 2, run]).standard_normal(
        n
    )
    return nx, nf
