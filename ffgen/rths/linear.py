"""The benchmark loop as one linear map, for stability and frequency-domain predictions.

Without quantization and noise the loop is linear: the 11 states of the numerical
substructure and the control plant (the exact RK4 step of :func:`ffgen.rths.model.loop_model`),
the force held for the next step, and the controller's filters. :func:`closed_loop_matrix`
writes the whole step as ``z_{k+1} = M z_k``; its spectral radius says whether the hybrid
loop (specimen force fed back one sample late into the substructure, the feedforward's
|G_FF G| at the frequencies where that loop has gain, the feedback) is stable, before any
run (:func:`loop_matrices` adds the ground motion's input). :func:`plant_response` is the
exact sampled response u -> x_e of the loop's plant (the RK4 step with the command held),
which the predictions use.

Examples
--------
>>> from ffgen.rths.frames import load_case
>>> from ffgen.rths.model import NOMINAL
>>> from ffgen.rths.controllers import sample
>>> radius = spectral_radius(sample(), load_case(1), NOMINAL)
>>> bool(radius < 1)
True
"""

from __future__ import annotations

import numpy as np

from ffgen.lti import state_space_response
from ffgen.rths.filters import LEAD, companion, companion_response, tustin_first_order
from ffgen.rths.model import FS, loop_model, plant_matrices, rk4_map

__all__ = [
    "loop_matrices",
    "closed_loop_matrix",
    "spectral_radius",
    "plant_response",
    "feedback_response",
    "lead_response",
]


def loop_matrices(ctrl, frame, params, fs: float = FS):
    """(M, E) with z_{k+1} = M z_k + E [ag_k, ag_k+1] for the loop with controller ``ctrl``
    (no noise, no quantization): z = [11 loop states, held force, filter states]. The
    ground acceleration reaches the controller too, through the floor acceleration x''.

    Parameters
    ----------
    ctrl : Controller
        A loop controller (:mod:`ffgen.rths.kinds`).
    frame : Frame
        The reference frame and the specimen floor.
    params : Parameters
        The control plant's parameters (Table 2).
    fs : float
        Sampling rate in Hz (the loop's 4096).
    """
    model = loop_model(frame, params, fs)
    fi = model.floor
    filters = ctrl.linear_parts()
    n = 12 + sum(f[1][0].shape[0] for f in filters)
    # each signal the controller reads, as a row on [z, ag_k]
    probe = {key: np.zeros(n + 1) for key in ("x", "v", "a", "xm")}
    probe["x"][fi] = 1.0
    probe["v"][3 + fi] = 1.0
    probe["a"][:6] = model.acc[:6]
    probe["a"][11] = model.acc[6]
    probe["a"][n] = model.acc[7]
    probe["xm"][9] = 1.0
    M = np.zeros((n, n + 1))
    u_row = np.zeros(n + 1)
    i = 12
    lead_out = None
    for kind, (A, B, C, D), src in filters:
        m = A.shape[0]
        if src == "lead-e":  # e = DA(lead(x)) - x_m
            w = lead_out - probe["xm"]
        elif src == "e":
            w = probe["x"] - probe["xm"]
        else:
            w = probe[src]
        out = np.zeros(n + 1)
        out[i : i + m] = C
        out += D * w
        M[i : i + m, i : i + m] = A
        M[i : i + m] += np.outer(B, w)
        if kind == "lead":
            lead_out = out
        else:
            u_row += out
        i += m
    M[:11, :11] = model.Ad
    M[:11] += np.outer(model.Bd[:, 0], u_row)
    M[:11, 11] += model.Bd[:, 1]
    M[11, 8] = 1.0  # the force, held for the next step
    E = np.zeros((n, 2))
    E[:, 0] = M[:, n]
    E[:11] += model.Bd[:, 2:4]
    return M[:, :n], E


def closed_loop_matrix(ctrl, frame, params, fs: float = FS):
    """M of :func:`loop_matrices`: the loop's free step.

    Parameters
    ----------
    ctrl : Controller
        A loop controller (:mod:`ffgen.rths.kinds`).
    frame : Frame
        The reference frame and the specimen floor.
    params : Parameters
        The control plant's parameters (Table 2).
    fs : float
        Sampling rate in Hz (the loop's 4096).
    """
    return loop_matrices(ctrl, frame, params, fs)[0]


def spectral_radius(ctrl, frame, params, fs: float = FS) -> float:
    """Largest |eigenvalue| of :func:`closed_loop_matrix` (< 1: the loop is stable).

    Parameters
    ----------
    ctrl : Controller
        A loop controller (:mod:`ffgen.rths.kinds`).
    frame : Frame
        The reference frame and the specimen floor.
    params : Parameters
        The control plant's parameters (Table 2).
    fs : float
        Sampling rate in Hz (the loop's 4096).
    """
    if ctrl.perfect:  # no controller: nothing of the loop is left to be unstable
        return 0.0
    return float(np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(ctrl, frame, params, fs)))))


def plant_response(params, f_hz, fs: float = FS):
    """The loop plant's sampled response x_e,k / u_k (RK4 step, command held) at f_hz.

    Parameters
    ----------
    params : Parameters
        The control plant's parameters (Table 2).
    f_hz : array_like
        Frequencies in Hz.
    fs : float
        Sampling rate in Hz (the loop's 4096).
    """
    A, B = plant_matrices(params)
    Ad, Bd = rk4_map(A, B[:, None], np.zeros(5), 1.0 / fs)
    return state_space_response(Ad, Bd[:, 0], np.eye(5)[3], 0.0, f_hz, fs)


def feedback_response(ctrl, f_hz, fs: float = FS):
    """C(e^{j w dt}) of the controller's feedback on e = x_d - x_m.

    0 without feedback; the sample controller's PI.

    Parameters
    ----------
    ctrl : Controller
        A loop controller.
    f_hz : array_like
        Frequencies in Hz.
    fs : float
        Sampling rate in Hz.
    """
    f = np.asarray(f_hz, float)
    role = ctrl.feedback_role
    fb = [flt for flt in ctrl.linear_parts() if flt[0] == role] if role else []
    if not fb:
        return np.zeros(f.shape, dtype=complex)
    return companion_response(fb[0][1], f, fs)


def lead_response(f_hz, fs: float = FS):
    """The sample controller's phase lead G_T(e^{j w dt}) (Tustin).

    Parameters
    ----------
    f_hz : array_like
        Frequencies in Hz.
    fs : float
        Sampling rate in Hz.
    """
    return companion_response(companion(*tustin_first_order(*LEAD)), np.asarray(f_hz, float), fs)
