"""Frequency responses of models at given frequencies: one evaluation for every model type.

* :func:`continuous_response`: N(s)/D(s) at s = j 2 pi f, coefficients in **descending**
  powers of s (a :class:`~ffgen.derive.plant.Plant`, a continuous target, an identified model);
* :func:`discrete_response`: B(z^-1)/A(z^-1) at z = e^{j 2 pi f / fs}, coefficients in
  **ascending** powers of z^-1 as ``scipy.signal.lfilter`` takes them (a
  :class:`~ffgen.derive.feedforward.DiscreteFeedforward`, a fitted filter);
* :func:`state_space_response`: C (zI - A)^-1 B + D at z = e^{j 2 pi f / fs} (a sampled plant,
  a feedback compensator).

Frequencies are in Hz; every function returns a complex numpy array of their shape.

Examples
--------
>>> continuous_response([1.0], [1.0, 1.0], [0.0, 1 / (2 * 3.141592653589793)]).round(6)
array([1. +0.j , 0.5-0.5j])
>>> abs(discrete_response([0.5, 0.5], [1.0], [0.0, 500.0], fs=1000.0)).round(12)
array([1., 0.])
>>> state_space_response([[0.5]], [[1.0]], [[1.0]], 0.0, [0.0], fs=1000.0)
array([2.+0.j])
"""

from __future__ import annotations

import numpy as np

__all__ = ["continuous_response", "discrete_response", "state_space_response"]


def continuous_response(num, den, f_hz):
    """N(j 2 pi f) / D(j 2 pi f); ``num``, ``den`` in descending powers of s.

    Parameters
    ----------
    num, den : sequence of float
        Polynomial coefficients, highest power first (as ``numpy.polyval``).
    f_hz : array_like
        Frequencies in Hz.

    Returns
    -------
    numpy.ndarray of complex
    """
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    return np.polyval(np.asarray(num, dtype=float), s) / np.polyval(np.asarray(den, dtype=float), s)


def discrete_response(b, a, f_hz, fs: float):
    """B(e^{-j w dt}) / A(e^{-j w dt}); ``b``, ``a`` in ascending powers of z^-1.

    Parameters
    ----------
    b, a : sequence of float
        Numerator and denominator, ``b[k]`` multiplying z^-k.
    f_hz : array_like
        Frequencies in Hz.
    fs : float
        Sampling rate in Hz.

    Returns
    -------
    numpy.ndarray of complex
    """
    zinv = np.exp(-2j * np.pi * np.asarray(f_hz, dtype=float) / fs)
    return np.polyval(np.asarray(b, dtype=float)[::-1], zinv) / np.polyval(
        np.asarray(a, dtype=float)[::-1], zinv
    )


def state_space_response(A, B, C, D, f_hz, fs: float):
    """C (zI - A)^-1 B + D of a single-input single-output discrete state space.

    Parameters
    ----------
    A : array_like, (n, n)
        State matrix of ``x_{i+1} = A x_i + B u_i``, ``y_i = C x_i + D u_i``.
    B, C : array_like
        Input and output vectors (any shape with n entries).
    D : float or array_like with one entry
        Direct feedthrough.
    f_hz : array_like
        Frequencies in Hz (a scalar gives one value).
    fs : float
        Sampling rate in Hz.

    Returns
    -------
    numpy.ndarray of complex, one value per frequency
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    B = np.asarray(B, dtype=float).reshape(n, 1)
    C = np.asarray(C, dtype=float).reshape(1, n)
    z = np.exp(2j * np.pi * np.atleast_1d(np.asarray(f_hz, dtype=float)) / fs)
    # one batched solve (zI - A) X = B for all frequencies
    x = np.linalg.solve(z[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (len(z), n, 1)))
    return (C @ x)[:, 0, 0] + np.asarray(D, dtype=float).item()
