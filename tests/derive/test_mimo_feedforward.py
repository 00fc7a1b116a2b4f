"""The discrete MIMO feedforward: taps by hand, responses against numpy's inverse of G(j w),
simulation against scipy's lfilter, the maRTHS coupling figures."""

import json
import math

import numpy as np
import pytest
from scipy import signal

from ffgen.controller import Controller
from ffgen.derive.mimo_feedforward import coupling_report, design_mimo
from ffgen.derive.mimo_plant import MimoPlant
from ffgen.errors import DesignError

from .test_mimo_plant import marths_response

TRIANGULAR = [
    ["1/(s+1)", "0"],
    ["1/(s+2)", "1/(s+3)"],
]  # G^-1 = [[s+1, 0], [-(s+1)(s+3)/(s+2), s+3]]


def test_polynomial_entries_have_the_backward_difference_taps():
    fs = 100.0
    ff = design_mimo(TRIANGULAR, fs=fs, accuracy=2)
    # s + 1 with s ~ (3 - 4 z^-1 + z^-2) / (2 dt) (second-order backward difference, by hand)
    np.testing.assert_allclose(ff.entry(0, 0).b, [1 + 1.5 * fs, -2 * fs, 0.5 * fs], rtol=1e-15)
    np.testing.assert_allclose(ff.entry(1, 1).b, [3 + 1.5 * fs, -2 * fs, 0.5 * fs], rtol=1e-15)
    assert ff.entry(0, 1).method == "zero" and ff.entry(0, 1).b == (0.0,)
    # the coupling entry -(s+1)(s+3)/(s+2) = -(s + 2) + 1/(s+2): its target is exactly that
    t = ff.entry(1, 0)
    np.testing.assert_allclose(
        t.target_freqresp([0.0, 3.0]),
        [-(1 * 3) / 2, -(1 + 6j * math.pi) * (3 + 6j * math.pi) / (2 + 6j * math.pi)],
        rtol=1e-14,
    )


def test_controller_protocol_and_serialisation():
    ff = design_mimo(TRIANGULAR, fs=200.0)
    assert isinstance(ff, Controller) and ff.kind == "mimo"
    assert [(p.name, p.unit) for p in ff.input_ports] == [("x1", "m"), ("x2", "m")]
    assert [(p.name, p.unit) for p in ff.output_ports] == [("u1", "command"), ("u2", "command")]
    renamed = ff.with_name("rig")
    assert renamed.name == "rig" and renamed.entry(1, 0).name == "rig_21"
    data = json.loads(json.dumps(ff.to_dict()))
    assert data["kind"] == "mimo" and data["structure"] == "full"
    assert data["inverse"]["row_relative_degrees"] == [1, 1]
    assert data["entries"][0][0]["b"] == list(ff.entry(0, 0).b)


def test_full_design_approaches_numpy_inverse_of_the_frequency_response():
    strings = [
        ["2/((s+1)*(s+3))", "0.5/((s+2)*(s+7))"],
        ["1.5/((s+4)*(s+8))", "(s+5)/((s+4)*(s+6))"],
    ]
    g = MimoPlant.from_strings(strings)
    f = np.array([0.0, 0.2, 1.0, 2.0])
    exact = np.linalg.inv(g.freqresp(f))
    errors = []
    for accuracy in (1, 2, 3):
        ff = design_mimo(g, fs=100.0, accuracy=accuracy)
        np.testing.assert_allclose(ff.target_freqresp(f), exact, rtol=1e-12)
        errors.append(np.max(np.abs(ff.freqresp(f) - exact) / np.abs(exact)))
    # BDM of order k: the error at 2 Hz (w dt = 0.126) falls with k, to below 2e-3 at k = 3
    assert errors[0] > errors[1] > errors[2] and errors[2] < 2e-3
    report = coupling_report(ff, f)
    identity = g.freqresp(f) @ ff.freqresp(f)
    expected = [np.linalg.norm(np.eye(2) - m, 2) for m in identity]
    np.testing.assert_allclose(report.sigma_max, expected, rtol=1e-12)
    assert report.summary()["max_sigma"] < 2e-3


def test_filter_is_the_sum_of_scipy_lfilter_per_entry():
    ff = design_mimo(MimoPlant.builtin("maRTHS"), fs=1024.0, accuracy=2)
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.normal(size=(300, 2)), axis=0) * 1e-3
    expected = np.zeros_like(x)
    for i in range(2):
        for j in range(2):
            e = ff.entry(i, j)
            expected[:, i] += signal.lfilter(e.b, e.a, x[:, j])
    np.testing.assert_allclose(
        ff.filter(x), expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max()
    )


def test_marths_coupling_full_against_decentralized():
    g = MimoPlant.builtin("maRTHS")
    f = np.linspace(0.0, 20.0, 201)
    full = design_mimo(g, fs=1024.0, accuracy=2)
    dec = design_mimo(g, fs=1024.0, accuracy=2, structure="decentralized")
    # decentralized, continuous: I - G diag(G)^-1 from the zpk data in floating point
    response = marths_response(f)
    diag_inverse = np.zeros_like(response)
    for k in range(2):
        diag_inverse[:, k, k] = 1 / response[:, k, k]
    expected = [np.linalg.norm(np.eye(2) - m, 2) for m in response @ diag_inverse]
    report = coupling_report(dec, f, continuous=True)
    np.testing.assert_allclose(report.sigma_max, expected, rtol=1e-10)
    # the figures: 0.16 at DC, 0.22 at 10 Hz, 0.23 at 20 Hz
    assert [round(v, 2) for v in report.sigma_max[[0, 100, 200]]] == [0.16, 0.22, 0.23]
    # discrete: the full design stays under the 2 % over 0-20 Hz, the diagonal does not
    assert coupling_report(full, f).summary()["max_sigma"] < 0.02
    assert coupling_report(dec, f).summary()["max_sigma"] > 0.16
    assert dec.entry(0, 1).method == "zero"
    assert full.entry(0, 0).accuracy == 2
    # each diagonal entry of the decentralized design is the SISO design of G_ii: x^(2), x^(3)
    assert dec.entry(0, 0).info_dict()["inverse_relative_degree"] == 2
    assert dec.entry(1, 1).info_dict()["inverse_relative_degree"] == 3


def test_bad_requests_are_refused():
    with pytest.raises(DesignError, match="structure"):
        design_mimo(TRIANGULAR, structure="diagonal")
    with pytest.raises(DesignError, match="method"):
        design_mimo(TRIANGULAR, method="lowpass")
    with pytest.raises(DesignError, match="zero"):
        design_mimo([["0", "1/(s+1)"], ["1/(s+2)", "0"]], structure="decentralized")
    with pytest.raises(DesignError, match="Nyquist"):
        coupling_report(design_mimo(TRIANGULAR, fs=100.0), [60.0])
    with pytest.raises(DesignError, match="improper"):
        design_mimo(TRIANGULAR, method="proper")


@pytest.mark.parametrize(
    "options", [dict(method="cdm"), dict(discretization="matched"), dict(accuracy=3)]
)
def test_marths_other_derivative_methods_and_discretizations(options):
    g = MimoPlant.builtin("maRTHS")
    ff = design_mimo(g, fs=1024.0, **options)
    entry = ff.entry(1, 0)
    assert entry.method == options.get("method", "bdm")
    assert entry.discretization == options.get("discretization", "tustin")
    # each entry's target is still the exact inverse: the continuous coupling error is rounding
    f = np.linspace(0.0, 20.0, 41)
    assert coupling_report(ff, f, continuous=True).summary()["max_sigma"] < 1e-12
    assert coupling_report(ff, f).summary()["max_sigma"] < 0.02


def test_coupling_entry_equals_an_independent_tustin_plus_backward_difference():
    # H_21 = -(s+1)(s+3)/(s+2): Eq. 12 with N = s + 2, P = -3 - 4 s and the derivative term
    # -s^1 s^1 / N; Tustin (scipy.signal.bilinear) for P/N and s/N, BDM of order 1 for s^1
    fs = 500.0
    ff = design_mimo(TRIANGULAR, fs=fs, accuracy=1)
    b_proper, a_proper = signal.bilinear([-4.0, -3.0], [1.0, 2.0], fs)
    b_term, a_term = signal.bilinear([-1.0, 0.0], [1.0, 2.0], fs)
    np.testing.assert_allclose(a_term, a_proper, rtol=1e-15)
    b = np.polyadd(np.append(b_proper, 0.0), np.convolve(b_term, [fs, -fs]))
    entry = ff.entry(1, 0)
    np.testing.assert_allclose(entry.a, a_proper, rtol=1e-14)
    np.testing.assert_allclose(entry.b, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())
