"""Noise-aware least-squares fits (ffgen.fit.regularized)."""

import math

import numpy as np
import pytest

from ffgen.backends.c import render as render_c
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.plant import Plant
from ffgen.derive.sources import SourcedFeedforward
from ffgen.errors import FFGenError, FitError
from ffgen.fit.regularized import fit_regularized
from ffgen.lti import matched_butterworth
from ffgen.rths.model import NOMINAL, PERTURBATION_STD, Parameters, control_plant

FS = 4096.0
PLANT = control_plant()


def _response(b, a, f):
    zinv = np.exp(-2j * np.pi * f / FS)
    return np.polyval(np.asarray(b)[::-1], zinv) / np.polyval(np.asarray(a)[::-1], zinv)


def _rel_error(ff, plant, f, half_sample=True):
    h = plant.freqresp(f) * (np.exp(-1j * np.pi * f / FS) if half_sample else 1.0)
    return np.abs(_response(ff.b, ff.a, f) * h - 1)


def test_small_fit_is_the_constrained_least_squares_solution():
    """Against a direct solution of the KKT system of the same weighted problem."""
    plant = Plant.builtin("fig5")
    fs, n = 2000.0, 4
    ff = fit_regularized(plant, fs, taps=n, band=(0.0, 40.0), zoh=False, grid=200)
    f = np.linspace(0.0, 40.0, 200)
    h = plant.freqresp(f)
    m = h[:, None] * np.exp(-2j * np.pi * f / fs)[:, None] ** np.arange(n)
    a = np.vstack([m.real, m.imag])
    rhs = np.concatenate([np.ones(f.size), np.zeros(f.size)])
    dc = float(plant.den[-1] / plant.num[-1])
    kkt = np.block([[2 * a.T @ a, np.ones((n, 1))], [np.ones((1, n)), np.zeros((1, 1))]])
    sol = np.linalg.solve(kkt, np.concatenate([2 * a.T @ rhs, [dc]]))
    assert np.allclose(ff.b, sol[:n], rtol=1e-6, atol=0)
    assert math.fsum(ff.b) == pytest.approx(dc, rel=1e-15)


def test_half_sample_is_compensated():
    plain = fit_regularized(PLANT, FS, taps=6, band=(0.0, 8.0), zoh=False, noise_max=1e6)
    held = fit_regularized(PLANT, FS, taps=6, band=(0.0, 8.0), noise_max=1e6)
    f = np.linspace(0.5, 8.0, 50)
    assert np.max(_rel_error(held, PLANT, f)) < 1e-3
    assert np.max(_rel_error(plain, PLANT, f)) > 4e-3  # the half sample left: w dt / 2


def test_noise_bound_is_met_and_trades_accuracy():
    q = 2.0**-18 / math.sqrt(12.0)
    results = [
        fit_regularized(PLANT, FS, taps=8, band=(0.0, 10.0), noise_rms=q, noise_max=m)
        for m in (1.0, 0.3, 0.1)
    ]
    noise = [q * math.sqrt(sum(v * v for v in r.b)) for r in results]
    errors = [r.info_dict()["max_rel_error"] for r in results]
    for got, bound in zip(noise, (1.0, 0.3, 0.1)):
        assert got <= bound * (1 + 1e-9) and got > 0.95 * bound  # active: on the bound
    assert errors[0] < errors[1] < errors[2]


def test_infeasible_noise_bound():
    with pytest.raises(FitError, match="infeasible"):
        fit_regularized(PLANT, FS, taps=4, band=(0.0, 5.0), noise_max=0.1)  # DC alone: 0.5


def test_coloured_noise_penalty_equals_the_taps_quadratic_form():
    """A density that is twice as large above fs/4: the reported noise is b^T R b."""
    dens = np.where(np.arange(2048) < 1024, 2.0, 4.0) * 1e-12
    ff = fit_regularized(PLANT, FS, taps=6, band=(0.0, 8.0), noise_density=dens)
    b = np.array(ff.b)
    nu = (np.arange(4096) + 0.5) / 8192
    s = np.where(nu < 0.25, 2.0, 4.0) * 1e-12
    expected = math.sqrt(np.mean(np.abs(_response(b, [1.0], nu * FS)) ** 2 * s) / 2)
    assert ff.info_dict()["noise_rms"] == pytest.approx(expected, rel=1e-3)


def test_out_of_band_bound():
    ff = fit_regularized(PLANT, FS, taps=24, band=(0.0, 10.0), out_gain_max=40.0, noise_max=1e5)
    f = np.linspace(10.0, FS / 2, 4000)
    assert (
        np.max(np.abs(_response(ff.b, ff.a, f) * PLANT.freqresp(f) * np.exp(-1j * np.pi * f / FS)))
        <= 40.0 * 1.02
    )
    with pytest.raises(FitError, match="out-of-band bound"):
        fit_regularized(PLANT, FS, taps=3, band=(0.0, 10.0), out_gain_max=0.5)


def test_fixed_poles_are_the_matched_butterworth():
    a = matched_butterworth(2, 200.0, FS)
    wc = 2 * math.pi * 200.0
    poles = wc * np.exp(1j * np.array([3, 5]) * math.pi / 4)  # the analog pair
    assert np.allclose(sorted(np.roots(a), key=np.imag), sorted(np.exp(poles / FS), key=np.imag))
    ff = fit_regularized(PLANT, FS, taps=6, band=(0.0, 8.0), poles=(2, 200.0), noise_max=1e6)
    assert ff.method == "fit-iir" and tuple(ff.a) == a
    assert np.max(_rel_error(ff, PLANT, np.linspace(0, 8, 50))) < 1e-3


def test_robust_fits_lower_the_errors_over_the_plants():
    """Plants on one side of the nominal (a3 larger by 1 and 2 sigma): the robust fits move
    toward them. (The inverse is linear in a3, so plants placed symmetrically would leave the
    nominal fit already balanced.)"""
    plants = [
        control_plant(Parameters(a3=NOMINAL.a3 + s * PERTURBATION_STD["a3"])) for s in (1.0, 2.0)
    ]
    kw = dict(taps=8, band=(0.0, 10.0), noise_max=1e6)
    nominal = fit_regularized(PLANT, FS, **kw)
    mean = fit_regularized(PLANT, FS, plants=plants, **kw)
    minimax = fit_regularized(PLANT, FS, plants=plants, robust="minimax", **kw)
    f = np.linspace(0.0, 10.0, 200)
    every = [PLANT] + plants
    worst = lambda ff: max(np.max(_rel_error(ff, p, f)) for p in every)  # noqa: E731
    rms = lambda ff: math.sqrt(np.mean([_rel_error(ff, p, f) ** 2 for p in every]))  # noqa
    assert rms(mean) < 0.8 * rms(nominal)
    assert worst(minimax) < 0.8 * worst(nominal)
    assert len(minimax.info_dict()["max_rel_error_per_plant"]) == 3


def test_sources_fit_is_a_sourced_feedforward():
    q = 2.0**-18 / math.sqrt(12.0)
    src = fit_regularized(
        PLANT, FS, taps=(1, 1, 6), derivatives=(0, 1, 2), band=(0.0, 30.0), noise_rms=(q, q, 2.2e-3)
    )
    assert isinstance(src, SourcedFeedforward) and src.derivatives == (0, 1, 2)
    f = np.linspace(0.0, 30.0, 100)
    t = src.freqresp(f) * PLANT.freqresp(f) * np.exp(-1j * np.pi * f / FS)
    assert np.max(np.abs(t - 1)) < 1e-4
    assert src.parts[0].b[0] == pytest.approx(float(PLANT.den[-1] / PLANT.num[-1]), rel=1e-14)


def test_result_feeds_every_code_generator():
    ff = fit_regularized(PLANT, FS, taps=6, band=(0.0, 8.0), noise_max=1e6, name="ls6")
    assert isinstance(ff, DiscreteFeedforward)
    files = render_c(ff)
    assert "ls6.c" in files and "ls6_step" in files["ls6.h"]


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(taps=0),
        dict(taps=300),
        dict(derivatives=(1, 2)),
        dict(derivatives=(0, 0)),
        dict(robust="median"),
        dict(noise_rms=-1.0),
        dict(noise_max=0.0),
        dict(band=(5.0, 1.0)),
        dict(name="bad name"),
        dict(poles=(2, 3000.0)),
    ],
)
def test_bad_requests(kwargs):
    kwargs = {"taps": 6, "band": (0.0, 8.0), **kwargs}
    with pytest.raises(FFGenError):
        fit_regularized(PLANT, FS, **kwargs)
