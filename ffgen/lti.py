"""Linear time-invariant numerics: the one home of every LTI primitive ffgen uses.

Conventions
-----------
Frequencies are in **Hz** everywhere (``f_hz``), sampling rates in Hz (``fs``). This is the
convention of the whole project (design files, reports, the CLI); scipy.signal and
python-control take angular frequencies instead: ``scipy.signal.freqs(num, den, worN=w)`` with
``w = 2 pi f_hz`` rad/s and ``scipy.signal.freqz(b, a, worN=w)`` with ``w = 2 pi f_hz / fs``
rad/sample give the same values as :func:`continuous_response` and :func:`discrete_response`.
A frequency normalised to the sampling rate (cycles per sample, 0..1/2) is ``f_hz`` with
``fs=1.0``.

Coefficient order is said in every signature, as scipy.signal does it:

* continuous transfer functions ``num``, ``den``: **descending** powers of s (numpy.polyval);
* discrete transfer functions ``b``, ``a``: **ascending** powers of z^-1, as
  ``scipy.signal.lfilter(b, a, x)`` takes them;
* state spaces ``(A, B, C, D)``: ``x' = A x + B u`` or ``x_{i+1} = A x_i + B u_i``,
  ``y = C x + D u``.

Primitives
----------
==============================  ============================================================
:func:`continuous_response`     N(j 2 pi f) / D(j 2 pi f)
:func:`discrete_response`       B(z^-1) / A(z^-1) at z = e^{j 2 pi f / fs}
:func:`state_space_response`    C (zI - A)^-1 B + D at z = e^{j 2 pi f / fs}
:func:`tf2ss`                   controllable (scipy.signal.tf2ss) or observable canonical form
:func:`discrete_tf2ss`          the same for b, a in ascending powers of z^-1
:func:`zoh`                     exact zero-order-hold sampling (matrix exponential)
:func:`lfilter`                 a filter run over a sequence, from rest or a constant history
:func:`impulse_response`        h of B/A, long enough for its energy to double precision
:func:`noise_gain`              sqrt(sum h^2): white input noise RMS to output noise RMS
:func:`butterworth_poles`       the analog Butterworth low-pass poles
:func:`matched_butterworth`     A(z^-1) with those poles matched, z = e^{p / fs}
==============================  ============================================================

NumPy and SciPy load inside the functions, so importing this module stays free of them
(``import ffgen`` costs no NumPy); only :func:`zoh` and :func:`lfilter` of an IIR filter need
SciPy (scipy.signal costs about a second to import).

Examples
--------
>>> continuous_response([1.0], [1.0, 1.0], [0.0, 1 / (2 * 3.141592653589793)]).round(6)
array([1. +0.j , 0.5-0.5j])
>>> abs(discrete_response([0.5, 0.5], [1.0], [0.0, 500.0], fs=1000.0)).round(12)
array([1., 0.])
>>> state_space_response([[0.5]], [[1.0]], [[1.0]], 0.0, [0.0], fs=1000.0)
array([2.+0.j])
>>> noise_gain([3.0, 4.0])
5.0
"""

from __future__ import annotations

import math

from ffgen.checks import integer_in, positive_number
from ffgen.errors import LTIError

__all__ = [
    "continuous_response",
    "discrete_response",
    "state_space_response",
    "tf2ss",
    "discrete_tf2ss",
    "zoh",
    "lfilter",
    "impulse_response",
    "noise_gain",
    "butterworth_poles",
    "matched_butterworth",
]

#: The impulse response of a stable IIR filter stops where its tail is below this, relative.
IMPULSE_TAIL = 1e-17


# -- frequency responses ---------------------------------------------------------------------


def continuous_response(num, den, f_hz):
    """Frequency response of a continuous transfer function, N(j 2 pi f) / D(j 2 pi f).

    Parameters
    ----------
    num, den : array_like of float
        Numerator and denominator polynomial coefficients in descending powers of s
        (``numpy.polyval`` order).
    f_hz : array_like
        Frequencies in Hz.

    Returns
    -------
    numpy.ndarray of complex
        The response, of the shape of ``f_hz``.

    Notes
    -----
    ``scipy.signal.freqs(num, den, worN=2 * pi * f_hz)`` gives the same values (rad/s).
    A pole at a requested frequency gives an infinite or NaN value, as the division does.

    Examples
    --------
    An integrator 1/s has magnitude 1 at 1/(2 pi) Hz and phase -90 degrees:

    >>> continuous_response([1.0], [1.0, 0.0], [1 / (2 * 3.141592653589793)]).round(12)
    array([0.-1.j])
    """
    import numpy as np

    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    return np.polyval(np.asarray(num, dtype=float), s) / np.polyval(np.asarray(den, dtype=float), s)


def discrete_response(b, a, f_hz, fs: float):
    """Frequency response of a discrete transfer function, B(e^{-j w dt}) / A(e^{-j w dt}).

    Parameters
    ----------
    b, a : array_like of float
        Numerator and denominator in ascending powers of z^-1 (``b[k]`` multiplies z^-k), as
        ``scipy.signal.lfilter`` takes them.
    f_hz : array_like
        Frequencies in Hz (cycles per sample when ``fs`` is 1).
    fs : float
        Sampling rate in Hz.

    Returns
    -------
    numpy.ndarray of complex
        The response, of the shape of ``f_hz``.

    Notes
    -----
    ``scipy.signal.freqz(b, a, worN=2 * pi * f_hz / fs)`` gives the same values (rad/sample).

    Examples
    --------
    The two-tap average has gain 1 at DC and 0 at the Nyquist frequency:

    >>> abs(discrete_response([0.5, 0.5], [1.0], [0.0, 1000.0], fs=2000.0)).round(12)
    array([1., 0.])
    """
    import numpy as np

    zinv = np.exp(-2j * np.pi * np.asarray(f_hz, dtype=float) / fs)
    return np.polyval(np.asarray(b, dtype=float)[::-1], zinv) / np.polyval(
        np.asarray(a, dtype=float)[::-1], zinv
    )


def state_space_response(A, B, C, D, f_hz, fs: float):
    """Frequency response C (zI - A)^-1 B + D of a single-input single-output discrete system.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix of ``x_{i+1} = A x_i + B u_i``, ``y_i = C x_i + D u_i`` (n may be 0).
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
    numpy.ndarray of complex, shape (number of frequencies,)

    Notes
    -----
    One batched linear solve ``(zI - A) X = B`` for all frequencies; no inverse is formed.
    ``scipy.signal.dfreqresp`` of the same system gives the same values (rad/sample).

    Examples
    --------
    >>> state_space_response([[0.5]], [[1.0]], [[1.0]], 0.0, [0.0], fs=1000.0)
    array([2.+0.j])
    >>> state_space_response([], [], [], 3.0, [0.0, 10.0], fs=1000.0)  # no state: a gain
    array([3.+0.j, 3.+0.j])
    """
    import numpy as np

    A = np.asarray(A, dtype=float).reshape(np.shape(A) if np.size(A) else (0, 0))
    n = A.shape[0]
    z = np.exp(2j * np.pi * np.atleast_1d(np.asarray(f_hz, dtype=float)) / fs)
    d = np.asarray(D, dtype=float).item()
    if n == 0:
        return np.full(z.shape, d, dtype=complex)
    A = np.atleast_2d(A)
    B = np.asarray(B, dtype=float).reshape(n, 1)
    C = np.asarray(C, dtype=float).reshape(1, n)
    # one batched solve (zI - A) X = B for all frequencies
    x = np.linalg.solve(z[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (len(z), n, 1)))
    return (C @ x)[:, 0, 0] + d


# -- state space -----------------------------------------------------------------------------


def tf2ss(num, den, form: str = "controllable"):
    """State-space realisation of a proper transfer function N/D.

    Parameters
    ----------
    num, den : array_like of float
        Numerator and denominator in descending powers of the variable (s, or z for a discrete
        system). Leading zeros of ``num`` are allowed; ``den[0]`` must not be 0.
    form : {"controllable", "observable"}
        ``"controllable"``: the controller canonical form of ``scipy.signal.tf2ss``
        (``A[0, :] = -den[1:] / den[0]``, ``B = e_1``). ``"observable"``: its transpose
        (``A[:, 0] = -den[1:] / den[0]``, ``C = e_1``, so ``y = x_1``).

    Returns
    -------
    A, B, C, D : numpy.ndarray
        Shapes (n, n), (n, 1), (1, n), (1, 1) with n = ``len(den) - 1``.

    Raises
    ------
    LTIError
        An improper N/D (degree of N above that of D), ``den[0] == 0``, non-finite
        coefficients or an unknown form.

    Notes
    -----
    The arithmetic is that of ``scipy.signal.tf2ss`` (``num`` and ``den`` divided by
    ``den[0]``, then ``C = num[1:] - num[0] den[1:]``, ``D = num[0]``), so the controllable
    form equals scipy's bit for bit, without scipy.signal's second of import.

    Examples
    --------
    >>> A, B, C, D = tf2ss([1.0, 3.0], [1.0, 3.0, 2.0])
    >>> A.tolist(), B.ravel().tolist(), C.ravel().tolist(), D.item()
    ([[-3.0, -2.0], [1.0, 0.0]], [1.0, 0.0], [1.0, 3.0], 0.0)
    >>> tf2ss([1.0, 0.0, 0.0], [1.0, 1.0])
    Traceback (most recent call last):
    ...
    ffgen.errors.LTIError: improper transfer function: numerator degree 2 > denominator degree 1
    """
    import numpy as np

    if form not in ("controllable", "observable"):
        raise LTIError(f"unknown state-space form {form!r}; choose controllable or observable")
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise LTIError("transfer-function coefficients must be finite")
    if den.size == 0 or den[0] == 0:
        raise LTIError("the denominator's leading coefficient must not be 0")
    nz = np.flatnonzero(num)
    num = num[nz[0] :] if nz.size else np.zeros(1)
    if num.size > den.size:
        raise LTIError(
            "improper transfer function: numerator degree "
            f"{num.size - 1} > denominator degree {den.size - 1}"
        )
    n = den.size - 1
    # divide, then pad (as scipy does): the padding stays +0.0 whatever the sign of den[0]
    num = np.concatenate([np.zeros(den.size - num.size), num / den[0]])
    den = den / den[0]
    A = np.zeros((n, n))
    if n:
        A[0, :] = -den[1:]
        A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    if n:
        B[0, 0] = 1.0
    C = (num[1:] - num[0] * den[1:]).reshape(1, n)
    D = np.array([[num[0]]])
    if form == "observable":
        return np.ascontiguousarray(A.T), np.ascontiguousarray(C.T), np.ascontiguousarray(B.T), D
    return A, B, C, D


def discrete_tf2ss(b, a, form: str = "controllable"):
    """State-space realisation of B(z^-1)/A(z^-1) given in ascending powers of z^-1.

    Parameters
    ----------
    b, a : array_like of float
        Numerator and denominator in ascending powers of z^-1, as ``scipy.signal.lfilter``
        takes them; ``a[0]`` must not be 0.
    form : {"controllable", "observable"}
        As in :func:`tf2ss`.

    Returns
    -------
    A, B, C, D : numpy.ndarray
        ``x_{i+1} = A x_i + B u_i``, ``y_i = C x_i + D u_i``; n = ``max(len(b), len(a)) - 1``
        states (a FIR filter is a delay line).

    Raises
    ------
    LTIError
        ``a[0] == 0`` or non-finite coefficients.

    Notes
    -----
    Padding b and a with zeros to one length turns powers of z^-1 into descending powers of z,
    which :func:`tf2ss` realises (a causal B/A is always proper in z).

    Examples
    --------
    (1 + 2 z^-1) / (1 - 0.5 z^-1) = 1 + 2.5 z^-1 / (1 - 0.5 z^-1):

    >>> A, B, C, D = discrete_tf2ss([1.0, 2.0], [1.0, -0.5])
    >>> A.tolist(), B.tolist(), C.tolist(), D.item()
    ([[0.5]], [[1.0]], [[2.5]], 1.0)
    """
    import numpy as np

    b = np.atleast_1d(np.asarray(b, dtype=float))
    a = np.atleast_1d(np.asarray(a, dtype=float))
    m = max(b.size, a.size)
    pad = lambda c: np.concatenate([c, np.zeros(m - c.size)])  # noqa: E731 - z^-1 -> z powers
    return tf2ss(pad(b), pad(a), form)


def zoh(A, B, fs: float):
    """Exact zero-order-hold sampling of ``x' = A x + B u`` at fs.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Continuous state matrix.
    B : array_like, shape (n, m)
        Continuous input matrix.
    fs : float
        Sampling rate in Hz.

    Returns
    -------
    Ad, Bd : numpy.ndarray
        ``x_{i+1} = Ad x_i + Bd u_i`` when u is held constant over each sample.

    Notes
    -----
    ``expm([[A, B], [0, 0]] / fs) = [[Ad, Bd], [0, I]]`` (Van Loan); the same as
    ``scipy.signal.cont2discrete((A, B, C, D), 1 / fs, method="zoh")``. C and D do not change.

    Examples
    --------
    An integrator sampled at 10 Hz adds dt times the held input:

    >>> Ad, Bd = zoh([[0.0]], [[1.0]], 10.0)
    >>> Ad.item(), round(Bd.item(), 15)
    (1.0, 0.1)
    """
    import numpy as np
    from scipy.linalg import expm

    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A / fs, B / fs
    Phi = expm(M)
    return Phi[:n, :n], Phi[:n, n:]


# -- filtering and noise gain ----------------------------------------------------------------


def lfilter(b, a, x, x0: float = 0.0):
    """Run B(z^-1)/A(z^-1) over the sequence x, from rest or from a constant history x0.

    Parameters
    ----------
    b, a : array_like of float
        Numerator and denominator in ascending powers of z^-1; ``a[0]`` must not be 0.
    x : array_like of float, 1-D
        The input sequence.
    x0 : float
        The input before the sequence, held since forever (the filter in its steady state for
        it); 0 means from rest.

    Returns
    -------
    numpy.ndarray of float, of the length of x

    Notes
    -----
    From rest this is ``scipy.signal.lfilter(b, a, x)``; a FIR filter (``len(a) == 1``) is
    the same ``numpy.convolve`` scipy runs for it, so the values are identical and no scipy is
    imported. With ``x0`` a FIR filter sees x0 in its taps before x starts; an IIR filter
    starts from ``scipy.signal.lfilter_zi(b, a) * x0``, the state of that steady state.

    Examples
    --------
    >>> lfilter([0.5, 0.5], [1.0], [2.0, 2.0, 4.0]).tolist()
    [1.0, 2.0, 3.0]
    >>> lfilter([0.5, 0.5], [1.0], [2.0, 4.0], x0=2.0).tolist()
    [2.0, 3.0]
    >>> lfilter([1.0], [1.0, -0.5], [1.0, 0.0, 0.0]).tolist()
    [1.0, 0.5, 0.25]
    """
    import numpy as np

    b = np.atleast_1d(np.asarray(b, dtype=float))
    a = np.atleast_1d(np.asarray(a, dtype=float))
    x = np.asarray(x, dtype=float)
    if a[0] == 0:
        raise LTIError("the denominator's leading coefficient a[0] must not be 0")
    if a.size == 1:
        if x0 == 0.0:
            return np.convolve(x, b / a[0])[: x.size]
        padded = np.concatenate([np.full(b.size - 1, float(x0)), x])
        return np.convolve(padded, b / a[0], mode="valid")
    # scipy.signal costs about 1 s to import: only IIR filters need it
    from scipy.signal import lfilter as scipy_lfilter
    from scipy.signal import lfilter_zi

    if x0 == 0.0:
        return scipy_lfilter(b, a, x)
    m = max(b.size, a.size)
    bb = np.concatenate([b, np.zeros(m - b.size)])
    aa = np.concatenate([a, np.zeros(m - a.size)])
    return scipy_lfilter(b, a, x, zi=lfilter_zi(bb, aa) * x0)[0]


def impulse_response(b, a, max_length: int = 200_000):
    """Impulse response of B(z^-1)/A(z^-1), long enough that its neglected tail is negligible.

    Parameters
    ----------
    b, a : array_like of float
        Numerator and denominator in ascending powers of z^-1; ``a[0]`` must not be 0.
    max_length : int
        Most samples returned for a stable IIR filter whose poles lie close to the unit circle.

    Returns
    -------
    h : numpy.ndarray of float
        ``b / a[0]`` for a FIR filter; for a stable IIR filter as many samples as it takes for
        the slowest pole to decay by :data:`IMPULSE_TAIL`; for an unstable one its first
        ``len(b) + len(a)`` samples.
    stable : bool
        All roots of A inside the unit circle (always True for a FIR filter).

    Notes
    -----
    The plain recursion ``h_n = (b_n - sum_k a_k h_{n-k}) / a_0`` (as ``scipy.signal.lfilter``
    of a unit impulse, which would cost scipy.signal's import).

    Examples
    --------
    >>> h, stable = impulse_response([1.0], [1.0, -0.5])
    >>> h[:4].tolist(), stable, len(h) > 50
    ([1.0, 0.5, 0.25, 0.125], True, True)
    """
    import numpy as np

    a = [float(v) for v in np.atleast_1d(a)]
    if a[0] == 0:
        raise LTIError("the denominator's leading coefficient a[0] must not be 0")
    if len(a) == 1:
        return np.atleast_1d(np.asarray(b, dtype=float)) / a[0], True
    b = [float(v) for v in np.atleast_1d(b)]
    radius = float(np.max(np.abs(np.roots(a))))
    stable = radius < 1.0
    if stable:
        tail = int(math.ceil(math.log(IMPULSE_TAIL) / math.log(max(radius, 1e-3))))
        length = min(max(len(b) + len(a) + tail, 16), max_length)
    else:
        length = len(b) + len(a)
    h = [0.0] * length
    for n in range(length):
        acc = b[n] if n < len(b) else 0.0
        for k in range(1, min(len(a), n + 1)):
            acc -= a[k] * h[n - k]
        h[n] = acc / a[0]
    return np.asarray(h), stable


def noise_gain(b, a=(1.0,)) -> float:
    """Noise gain sqrt(sum h^2) of B(z^-1)/A(z^-1): white input noise RMS to output noise RMS.

    Parameters
    ----------
    b : array_like of float
        Numerator in ascending powers of z^-1 (the taps of a FIR filter).
    a : array_like of float
        Denominator in ascending powers of z^-1; ``(1.0,)`` for a FIR filter.

    Returns
    -------
    float
        The H2 norm of the filter (per sample); ``math.inf`` when A is unstable.

    Notes
    -----
    The sum of squares over :func:`impulse_response` is taken with ``math.fsum`` (correctly
    rounded). By Parseval it equals ``sqrt(2 int_0^{1/2} |H(e^{j 2 pi nu})|^2 d nu)``, and for
    an IIR filter the solution of the discrete Lyapunov equation of its state space.

    Examples
    --------
    >>> noise_gain([3.0, 4.0])
    5.0
    >>> round(noise_gain([1.0], [1.0, -0.5]) ** 2, 12)  # 1 / (1 - 0.25)
    1.333333333333
    """
    import numpy as np  # lazy: import ffgen.lti stays free of NumPy

    h, stable = impulse_response(b, a)
    if not stable:
        return math.inf
    with np.errstate(over="ignore"):  # taps near 1e154 and beyond: an infinite gain
        squares = (h * h).tolist()
    return math.sqrt(math.fsum(squares))


# -- Butterworth -----------------------------------------------------------------------------


def butterworth_poles(order: int, cutoff_hz: float):
    """Poles of the analog Butterworth low-pass of the given order and cut-off.

    Parameters
    ----------
    order : int
        Filter order, >= 1.
    cutoff_hz : float
        The -3 dB frequency in Hz, > 0.

    Returns
    -------
    numpy.ndarray of complex, shape (order,)
        ``wc exp(j pi (2k + order + 1) / (2 order))``, k = 0..order-1, wc = 2 pi cutoff_hz:
        equally spaced on the left half of the circle of radius wc.

    Raises
    ------
    LTIError
        An order below 1 or a cut-off that is not a positive finite number.

    Notes
    -----
    The poles of ``scipy.signal.butter(order, 2 pi cutoff_hz, analog=True, output="zpk")``.

    Examples
    --------
    >>> p = butterworth_poles(2, 1 / (2 * 3.141592653589793))
    >>> p.round(12).tolist()
    [(-0.707106781187+0.707106781187j), (-0.707106781187-0.707106781187j)]
    """
    import numpy as np

    order = integer_in(order, "Butterworth order", 1, None, LTIError)
    wc = 2 * math.pi * positive_number(cutoff_hz, "Butterworth cut-off", LTIError)
    k = np.arange(order)
    return wc * np.exp(1j * math.pi * (2 * k + order + 1) / (2 * order))


def matched_butterworth(order: int, cutoff_hz: float, fs: float) -> tuple:
    """Denominator A(z^-1) with the Butterworth low-pass poles matched, z = e^{p / fs}.

    Parameters
    ----------
    order : int
        Filter order, >= 1.
    cutoff_hz : float
        The analog cut-off in Hz, below the Nyquist frequency fs / 2.
    fs : float
        Sampling rate in Hz.

    Returns
    -------
    tuple of float
        A(z^-1) in ascending powers of z^-1, ``a[0] = 1``, ``order + 1`` entries.

    Raises
    ------
    LTIError
        A bad order or cut-off, or a cut-off at or above the Nyquist frequency.

    Notes
    -----
    The matched-pole mapping keeps the analog poles' damping; it is not the bilinear
    ``scipy.signal.butter(order, cutoff_hz, fs=fs)``, whose poles are warped. Used as the fixed
    denominator of IIR fits and as the regressor filter F = A(1)/A(z^-1) of the adaptive
    feedforward.

    Examples
    --------
    >>> a = matched_butterworth(1, 100.0, 2000.0)
    >>> a[0], round(a[1], 12)  # -exp(-2 pi 100 / 2000)
    (1.0, -0.730402691049)
    """
    import numpy as np

    fs = positive_number(fs, "sampling rate", LTIError)
    poles = butterworth_poles(order, cutoff_hz)
    cutoff_hz = positive_number(cutoff_hz, "Butterworth cut-off", LTIError)
    if cutoff_hz >= fs / 2:
        raise LTIError(
            f"the Butterworth cut-off {cutoff_hz:g} Hz must be below the Nyquist frequency "
            f"{fs / 2:g} Hz"
        )
    return tuple(float(v) for v in np.real(np.poly(np.exp(poles / fs))))
