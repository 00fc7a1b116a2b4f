"""Frequency-domain FIR/IIR fits (Eqs. 36-37): targets, objectives, constraints, CLI.

Expected values come from independent computations: the paper's Eq. 34 taps worked out by
hand, numpy's equality-constrained least squares (KKT system), exact Fractions for DC gains,
numpy.roots for pole radii, and error evaluations written here from the definitions.
"""

import json
import math
from fractions import Fraction

import numpy as np
import pytest

from ffgen.cli import main
from ffgen.derive.plant import Plant
from ffgen.errors import DataFileError, FitError
from ffgen.files.frf import FrequencyResponse, write_frf_csv
from ffgen.fit import fit

FS = 2000.0
DT = 1.0 / FS


def eq34_taps(a0, a1, a2, a3, dt=DT):
    """Second-order BDM taps of Eq. 34, written out from the paper by hand."""
    return np.array(
        [
            a0 + 3 * a1 / (2 * dt) + 2 * a2 / dt**2 + 5 * a3 / (2 * dt**3),
            -2 * a1 / dt - 5 * a2 / dt**2 - 9 * a3 / dt**3,
            a1 / (2 * dt) + 4 * a2 / dt**2 + 12 * a3 / dt**3,
            -a2 / dt**2 - 7 * a3 / dt**3,
            3 * a3 / (2 * dt**3),
        ]
    )


FIG5_TAPS = eq34_taps(1.0, 8.950e-3, 2.497e-5, 6.210e-8)


def zinv(f):
    return np.exp(-2j * np.pi * np.asarray(f) / FS)


def fir_response(b, f):
    return np.polyval(np.asarray(b)[::-1], zinv(f))


def rel_error(b, a, f, plant_response):
    """|B/A * H - 1| from the definition."""
    gd = np.polyval(np.asarray(b)[::-1], zinv(f)) / np.polyval(np.asarray(a)[::-1], zinv(f))
    return np.abs(gd * plant_response - 1)


def frf_of_fir(b, f, advance=0.0):
    """A 'measured' plant response whose inverse is exactly the FIR b times e^{-jw advance}."""
    h = np.exp(2j * np.pi * f * advance) / fir_response(b, f)
    return FrequencyResponse(tuple(f), tuple(h), "fir_plant")


@pytest.fixture(scope="module")
def fig5():
    return Plant.builtin("fig5")


# -- recovery and independent solutions ------------------------------------------------------
@pytest.mark.parametrize("objective", ["ls", "minimax"])
def test_fir_target_is_recovered(objective):
    f = np.linspace(0.0, 50.0, 120)
    ff = fit(None, FS, taps=5, frf=frf_of_fir(FIG5_TAPS, f), objective=objective)
    assert np.max(np.abs(np.array(ff.b) - FIG5_TAPS) / np.abs(FIG5_TAPS)) < 1e-8
    assert ff.info_dict()["max_rel_error"] < 1e-9


@pytest.mark.parametrize(
    "advance, options",
    [
        (2 * DT, {"delay": 2 * DT}),
        (DT / 2, {"zoh": True}),
        (DT / 2 + 0.001, {"zoh": True, "delay": 0.001}),
    ],
)
def test_delay_and_zoh_are_compensated(advance, options):
    # The inverse of this response is the FIR times e^{+jw advance}: only a fit that
    # compensates exactly that delay can recover the FIR.
    f = np.linspace(0.0, 50.0, 120)
    frf = frf_of_fir(FIG5_TAPS, f, advance)
    ff = fit(None, FS, taps=5, frf=frf, **options)
    assert np.allclose(ff.b, FIG5_TAPS, rtol=1e-7, atol=0)
    plain = fit(None, FS, taps=5, frf=frf)
    assert plain.info_dict()["max_rel_error"] > 1e-3


def test_ls_matches_numpy_constrained_least_squares(fig5):
    ff = fit(fig5, FS, taps=5, objective="ls", grid=150)
    f = np.linspace(0.0, 50.0, 150)
    v = fig5.freqresp(f)[:, None] * zinv(f)[:, None] ** np.arange(5)[None, :]
    m = np.vstack([v.real, v.imag])
    r = np.concatenate([np.ones(150), np.zeros(150)])
    dc = float(Fraction(fig5.den[-1]) / fig5.num[-1])
    # sum(b) = dc: b = dc/5 + Z y with Z an SVD null-space basis (the normal equations
    # would square a condition number of about 1e6), y from lstsq (SVD as well).
    from scipy.linalg import null_space

    z = null_space(np.ones((1, 5)))
    b0 = np.full(5, dc / 5)
    y = np.linalg.lstsq(m @ z, r - m @ b0, rcond=None)[0]
    expected = b0 + z @ y
    assert np.allclose(ff.b, expected, rtol=1e-8, atol=0)


def test_minimax_meets_the_target_and_equalizes(fig5):
    ff = fit(fig5, FS, taps=5, objective="minimax")
    f = np.linspace(0.0, 50.0, 2001)
    err = rel_error(ff.b, [1.0], f, fig5.freqresp(f))
    bdm = rel_error(FIG5_TAPS, [1.0], f, fig5.freqresp(f))
    assert np.max(err) <= 0.005
    assert np.max(err) * 10 <= np.max(bdm)
    info = ff.info_dict()
    assert info["max_rel_error"] == pytest.approx(np.max(err), rel=1e-3)
    # a minimax solution touches its maximum at several frequencies (equiripple)
    grid = np.linspace(0.0, 50.0, 200)
    e_grid = rel_error(ff.b, [1.0], grid, fig5.freqresp(grid))
    assert np.sum(e_grid > 0.999 * e_grid.max()) >= 3


@pytest.mark.parametrize("shape", [{"taps": 5}, {"taps": 4}])
def test_minimax_not_worse_than_ls_in_max_norm(fig5, shape):
    grid = np.linspace(0.0, 50.0, 200)
    h = fig5.freqresp(grid)
    ls = fit(fig5, FS, objective="ls", **shape)
    mm = fit(fig5, FS, objective="minimax", **shape)
    e_ls = np.max(rel_error(ls.b, ls.a, grid, h))
    e_mm = np.max(rel_error(mm.b, mm.a, grid, h))
    assert e_mm <= e_ls * (1 + 1e-9)
    assert e_mm < 0.9 * e_ls


# -- constraints -----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["fig5", "avgA", "2.5A"])
def test_fir_dc_gain_exact(name):
    plant = Plant.builtin(name)
    dc = float(Fraction(plant.den[-1]) / Fraction(plant.num[-1]))  # D(0)/N(0)
    ff = fit(plant, FS, taps=5, objective="minimax")
    ulp = math.ulp(max(abs(v) for v in ff.b))
    assert abs(math.fsum(ff.b) - dc) <= ulp
    assert ff.info_dict()["dc_gain"] == dc


def test_iir_dc_gain_exact(fig5):
    ff = fit(fig5, FS, iir=(3, 1), objective="ls")
    dc = float(Fraction(fig5.den[-1]) / Fraction(fig5.num[-1]))
    ratio = math.fsum(ff.b) / math.fsum(ff.a)
    assert abs(ratio - dc) <= 8 * math.ulp(max(abs(v) for v in ff.b)) / math.fsum(ff.a)


def test_dc_can_be_dropped_or_set(fig5):
    free = fit(fig5, FS, taps=5, dc=False)
    assert free.info_dict()["dc_gain"] is None
    assert abs(math.fsum(free.b) - 1.0) > 1e-9  # the unconstrained optimum differs
    set_ = fit(fig5, FS, taps=5, dc=0.5)
    assert abs(math.fsum(set_.b) - 0.5) <= math.ulp(max(abs(v) for v in set_.b))


@pytest.mark.parametrize("shape", [(3, 1), (2, 2)])
def test_iir_poles_inside_requested_radius(fig5, shape):
    loose = fit(fig5, FS, iir=shape, rho=0.99)
    tight = fit(fig5, FS, iir=shape, rho=0.8)
    r_loose = np.max(np.abs(np.roots(loose.a)))
    r_tight = np.max(np.abs(np.roots(tight.a)))
    assert r_loose > 0.8  # so the radius bound is really active at rho = 0.8
    assert r_tight < 0.8
    assert tight.info_dict()["pole_radius"] == pytest.approx(r_tight, rel=1e-9)
    assert tight.method == "fit-iir" and tight.a[0] == 1.0


def test_iir_beats_fir_of_its_numerator(fig5):
    # (3, 1) has the FIR (4 taps) as the special case a1 = 0, so it can only be better.
    fir4 = fit(fig5, FS, taps=4, objective="minimax")
    iir = fit(fig5, FS, iir=(3, 1), objective="minimax")
    assert iir.info_dict()["max_rel_error_grid"] <= fir4.info_dict()["max_rel_error_grid"]


def test_noise_gain_bound(fig5):
    free = fit(fig5, FS, taps=5, objective="minimax")
    bound = 0.5 * math.fsum(v * v for v in free.b)
    # noise_gain_max bounds the noise gain sqrt(sum b^2): the square root of this bound
    ff = fit(fig5, FS, taps=5, objective="minimax", noise_gain_max=math.sqrt(bound))
    assert math.fsum(v * v for v in ff.b) <= bound
    assert math.fsum(v * v for v in ff.b) > 0.999 * bound  # the bound is active
    assert abs(math.fsum(ff.b) - 1.0) <= math.ulp(max(abs(v) for v in ff.b))
    assert ff.info_dict()["max_rel_error"] > free.info_dict()["max_rel_error"]


def test_noise_gain_infeasible(fig5):
    # sum(b) = 1 with 5 taps needs sum(b^2) >= 1/5 (Cauchy-Schwarz); the bound is on the
    # noise gain sqrt(sum b^2)
    with pytest.raises(FitError, match="infeasible"):
        fit(fig5, FS, taps=5, noise_gain_max=math.sqrt(0.19))


# -- robust and measured targets --------------------------------------------------------------
def test_robust_fit_worst_plant_no_worse_than_single_plant_fit():
    plants = [Plant.builtin("0.0A"), Plant.builtin("2.5A")]
    grid = np.linspace(0.0, 50.0, 200)

    def worst(ff):
        return max(np.max(rel_error(ff.b, ff.a, grid, p.freqresp(grid))) for p in plants)

    # Without the DC constraint the single-plant fit is feasible for the robust problem, so
    # the robust minimax optimum can only be better.
    single = fit("avgA", FS, taps=5, objective="minimax", dc=False)
    robust = fit(None, FS, taps=5, objective="minimax", dc=False, plants=plants)
    assert worst(robust) <= worst(single) * (1 + 1e-9)
    # With the (balanced) DC constraint as the CLI uses it by default:
    single_dc = fit("avgA", FS, taps=5, objective="minimax")
    robust_dc = fit(None, FS, taps=5, objective="minimax", plants=plants)
    assert worst(robust_dc) <= worst(single_dc)
    info = robust_dc.info_dict()
    assert info["plants"] == ["0.0A", "2.5A"] and len(info["max_rel_error_per_plant"]) == 2
    g = [float(Fraction(p.den[-1]) / p.num[-1]) for p in plants]
    balanced = 2 / (1 / min(g) + 1 / max(g))  # equal relative DC error both ways
    assert math.fsum(robust_dc.b) == pytest.approx(balanced, rel=1e-14)
    assert robust_dc.plant.name == "0.0A"


def test_robust_stacked_ls_runs_and_lies_between():
    plants = [Plant.builtin("0.0A"), Plant.builtin("2.5A")]
    robust = fit(plants[0], FS, taps=5, plants=plants[1:], objective="ls")
    per = robust.info_dict()["max_rel_error_per_plant"]
    alone = [fit(p, FS, taps=5).info_dict()["max_rel_error"] for p in plants]
    assert all(r > a for r, a in zip(per, alone))  # a compromise costs each plant


@pytest.mark.parametrize("layout", ["reim", "dbphase"])
def test_measured_frf_fixture_from_model_plus_noise(tmp_path, layout):
    plant = Plant.builtin("avgA")
    rng = np.random.default_rng(20260101)
    f = np.arange(0.25, 60.0001, 0.25)
    noise = 1e-3
    h = plant.freqresp(f) * (1 + noise * (rng.normal(size=f.size) + 1j * rng.normal(size=f.size)))
    path = tmp_path / "measured.csv"
    write_frf_csv(path, f, h, layout=layout)
    measured = fit(plant, FS, taps=5, objective="minimax", frf=path)
    model = fit(plant, FS, taps=5, objective="minimax")
    info = measured.info_dict()
    assert info["grid"] == "measured frequencies" and info["grid_points"] == 200
    assert info["band_hz"] == [0.25, 50.0]
    # The fit to noisy data is close to the fit to the true model, judged on the true model.
    g = np.linspace(0.0, 50.0, 1001)
    e_true = np.max(rel_error(measured.b, [1.0], g, plant.freqresp(g)))
    assert e_true < model.info_dict()["max_rel_error"] + 4 * noise
    # DC: the FRF has no 0 Hz point, so the model's D(0)/N(0) is used
    assert abs(math.fsum(measured.b) - float(Fraction(plant.den[-1]) / plant.num[-1])) < 1e-9


def test_frf_without_model_or_dc_point(tmp_path):
    plant = Plant.builtin("avgA")
    f = np.linspace(1.0, 50.0, 50)
    path = tmp_path / "m.csv"
    write_frf_csv(path, f, plant.freqresp(f))
    ff = fit(None, FS, taps=5, frf=path)
    assert ff.plant is None and ff.target_num is None and ff.info_dict()["dc_gain"] is None
    with pytest.raises(FitError, match="DC gain"):
        fit(None, FS, taps=5, frf=path, dc=True)


# -- the hand-off type -----------------------------------------------------------------------
def test_result_is_a_discrete_feedforward(fig5):
    ff = fit(fig5, FS, taps=5, objective="minimax")
    assert ff.method == "fit-fir" and ff.name == "ff_fig5_fir5" and ff.a == (1.0,)
    assert ff.plant == fig5 and ff.target_num == fig5.den and ff.target_den == fig5.num
    # the core's own error evaluation agrees with the record
    assert ff.max_errors(50.0)["max_rel_error"] == pytest.approx(
        ff.info_dict()["max_rel_error"], rel=1e-3
    )
    info = ff.info_dict()
    for key in (
        "objective",
        "band_hz",
        "grid_points",
        "max_rel_error",
        "rms_rel_error",
        "solver",
        "solver_status",
        "iterations",
        "solve_time_s",
    ):
        assert key in info
    json.dumps(ff.to_dict())
    # the controller filters like its transfer function: DC step settles at the DC gain
    assert ff.filter(np.ones(10))[-1] == pytest.approx(1.0, abs=1e-9)
    assert fit("0.0A", FS, iir=(2, 1), name="my_ff").name == "my_ff"


def test_band_scales_with_fs(fig5):
    ff = fit(fig5, 4000.0, taps=5)
    assert ff.info_dict()["band_hz"] == [0.0, 100.0]


# -- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"taps": 5, "band": (0, 1200)}, "Nyquist"),
        ({"taps": 5, "band": (30, 10)}, "invalid"),
        ({"taps": 5, "grid": 3}, "fewer than"),
        ({"iir": (2, 2), "grid": 4}, "fewer than"),
        ({"taps": 0}, "taps"),
        ({"taps": 5.0}, "taps"),
        ({}, "exactly one"),
        ({"taps": 5, "iir": (1, 1)}, "exactly one"),
        ({"iir": (2,)}, "pair"),
        ({"iir": (2, 0)}, "denominator order"),
        ({"iir": (2, 1), "rho": 1.0}, "rho"),
        ({"iir": (2, 1), "noise_gain_max": 1e9}, "FIR fits only"),
        ({"taps": 5, "objective": "l1"}, "objective"),
        ({"taps": 5, "delay": -0.001}, "delay"),
        ({"taps": 5, "noise_gain_max": -1.0}, "noise_gain_max"),
        ({"taps": 5, "name": "double"}, "C keyword"),
        ({"taps": 5, "weights": np.ones(7)}, "weights"),
        ({"taps": 40}, "too many for the band"),
    ],
)
def test_bad_requests_raise_fit_error(fig5, kwargs, words):
    with pytest.raises(FitError, match=words):
        fit(fig5, FS, **kwargs)


def test_solver_that_does_not_converge_is_an_error(fig5):
    with pytest.raises(FitError, match="did not converge"):
        fit(fig5, FS, taps=5, objective="minimax", max_iter=2)


def test_bad_targets():
    with pytest.raises(FitError, match="nothing to fit"):
        fit(None, FS, taps=5)
    integrator = Plant.from_string("100/(s*(s+10))")
    with pytest.raises(FitError, match="not finite"):
        fit(integrator, FS, taps=5)
    assert fit(integrator, FS, taps=5, band=(1, 50)).info_dict()["dc_gain"] == 0.0
    with pytest.raises(FitError, match="zero at s = 0"):
        fit(Plant.from_string("s/(s+10)"), FS, taps=3, band=(1, 50))


def test_bad_frf_inputs(tmp_path, fig5):
    f = np.linspace(0.0, 30.0, 40)
    path = tmp_path / "short.csv"
    write_frf_csv(path, f, fig5.freqresp(f))
    with pytest.raises(FitError, match="reaches only 30"):
        fit(fig5, FS, taps=5, frf=path)
    assert fit(fig5, FS, taps=5, frf=path, band=(0, 30)).info_dict()["band_hz"] == [0.0, 30.0]
    with pytest.raises(FitError, match="several plants"):
        fit(fig5, FS, taps=5, frf=path, band=(0, 30), plants=["avgA"])
    bad = tmp_path / "bad.csv"
    bad.write_text("freq_hz,re,im\n0,1,0\n10,nan,0\n")
    with pytest.raises(DataFileError, match="NaN"):
        fit(fig5, FS, taps=5, frf=bad)


# -- CLI -------------------------------------------------------------------------------------
def run_cli(capsys, *argv):
    code = main(["fit", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json(capsys):
    code, out, err = run_cli(
        capsys, "fig5", "--fs", "2000", "--taps", "5", "--objective", "minimax", "--format", "json"
    )
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["fs"] == 2000.0 and len(data["b"]) == 5 and data["a"] == [1.0]
    assert data["band"] == [0.0, 50.0] and data["max_rel_error"] < 0.005
    assert data["method"] == "fit-fir" and data["info"]["solver_status"] == "Solve_Succeeded"


def test_cli_iir_text_and_robust(capsys):
    code, out, _ = run_cli(
        capsys, "--plants", "0.0A,2.5A", "--iir", "3,1", "--rho", "0.9", "--band", "0,40"
    )
    assert code == 0
    assert "fit-iir" in out and "per plant" in out and "b[3] =" in out and "a[1] =" in out
    code, out, _ = run_cli(capsys, "fig5", "--iir", "2,1", "--format", "json")
    data = json.loads(out)
    assert len(data["poles"]) == 1 and math.hypot(*data["poles"][0]) < 0.99


def test_cli_frf_delay_zoh(capsys, tmp_path):
    f = np.linspace(0.0, 50.0, 120)
    frf = frf_of_fir(FIG5_TAPS, f, advance=0.001 + DT / 2)
    path = tmp_path / "m.csv"
    write_frf_csv(path, f, frf.response)
    code, out, _ = run_cli(
        capsys, "--frf", str(path), "--taps", "5", "--delay", "0.001", "--zoh", "--format", "json"
    )
    assert code == 0
    assert np.allclose(json.loads(out)["b"], FIG5_TAPS, rtol=1e-7)


def test_cli_toml_fit_table(capsys, tmp_path):
    design = tmp_path / "design.toml"
    design.write_text(
        'name = "lab_fit"\nfs = 4000.0\n[plant]\nmodel = "fig5"\n'
        '[fit]\ntaps = 5\nobjective = "minimax"\nband = [0, 80]\n'
        "noise_gain_max = 1e6\n"
    )
    code, out, _ = run_cli(capsys, str(design), "--format", "json")
    assert code == 0
    data = json.loads(out)
    assert data["name"] == "lab_fit" and data["fs"] == 4000.0 and data["band"] == [0.0, 80.0]
    assert data["objective"] == "minimax"
    # the command line wins over the file
    code, out, _ = run_cli(
        capsys, str(design), "--taps", "4", "--objective", "ls", "--fs", "2000", "--format", "json"
    )
    data = json.loads(out)
    assert code == 0 and data["objective"] == "ls" and len(data["b"]) == 4
    assert data["fs"] == 2000.0 and data["band"] == [0.0, 80.0]
    # the file's FIR-only noise bound does not silently vanish for an IIR
    code, out, err = run_cli(capsys, str(design), "--iir", "2,1")
    assert code == 2 and "FIR fits only" in err


@pytest.mark.parametrize(
    "argv, words",
    [
        (["fig5", "--taps", "5", "--band", "0,1500"], "Nyquist"),
        (["fig5"], "--taps"),
        (["--taps", "5"], "nothing to fit"),
        (["fig5", "--taps", "5", "--grid", "3"], "fewer than"),
        (["fig5", "--taps", "5", "--frf", "absent.csv"], "cannot read"),
        (["nosuch", "--taps", "5"], "unknown model"),
    ],
)
def test_cli_bad_input_exit_2(capsys, argv, words):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and words in err


def test_cli_argparse_errors_exit_2(capsys):
    for argv in (["fig5", "--taps", "5", "--iir", "2,2"], ["fig5", "--iir", "2"]):
        with pytest.raises(SystemExit) as exc:
            main(["fit", *argv])
        assert exc.value.code == 2
        assert capsys.readouterr().err.count("\n") == 1


def test_cli_bad_toml_key(capsys, tmp_path):
    design = tmp_path / "d.toml"
    design.write_text('[plant]\nmodel = "fig5"\n[fit]\ntaps = 5\ncolour = "red"\n')
    code, out, err = run_cli(capsys, str(design))
    assert code == 2 and out == "" and "unknown key 'colour'" in err
    design.write_text('[plant]\nmodel = "fig5"\n[fit]\ntaps = "five"\n')
    code, out, err = run_cli(capsys, str(design))
    assert code == 2 and "taps must be an integer" in err


def test_fit_from_spec_and_codegen(tmp_path):
    from ffgen.backends import c, python
    from ffgen.cli.fit import fit_from_spec
    from ffgen.config.designfile import load_design_file

    design = tmp_path / "d.toml"
    design.write_text(
        'fs = 2000.0\n[plant]\nmodel = "avgA"\n'
        '[fit]\niir = [3, 1]\nobjective = "minimax"\nrho = 0.95\nname = "ff_lab"\n'
    )
    ff = fit_from_spec(load_design_file(design))
    assert ff.name == "ff_lab" and ff.method == "fit-iir"
    assert np.max(np.abs(np.roots(ff.a))) < 0.95
    # the code generators take a fitted design unchanged
    assert set(c.render(ff)) == {"ff_lab.h", "ff_lab.c", "ff_lab.mk"}
    assert "ff_lab.py" in python.render(ff)


def test_solver_prints_nothing(capfd, fig5):
    fit(fig5, FS, iir=(2, 1), objective="minimax")
    with pytest.raises(FitError):
        fit(fig5, FS, taps=5, objective="minimax", max_iter=2)
    out, err = capfd.readouterr()  # file-descriptor level: catches Ipopt's C output too
    assert out == "" and err == ""


# -- the work a fit may need, its runs, its record ---------------------------------------------
def test_runaway_fit_is_refused_before_any_solve(monkeypatch):
    """IIR (16,16) minimax on 20000 points: hours and 3 GB (dense K x K fill); refused at once,
    saying the limit and a grid that fits."""
    from ffgen.fit import solver

    monkeypatch.setattr(solver, "run_ipopt", lambda *a: pytest.fail("a solve was started"))
    with pytest.raises(
        FitError,
        match=r"could take up to .* h .*limit 10 min.* GB.*coarser grid "
        r"\(at most about \d+ points\)",
    ):
        fit("avgA", FS, iir=(16, 16), grid=20000, objective="minimax")


def test_runaway_fit_cli_exit_2(capsys):
    code, out, err = run_cli(
        capsys, "avgA", "--iir", "16,16", "--grid", "20000", "--objective", "minimax"
    )
    assert code == 2 and out == "" and err.count("\n") == 1 and "coarser grid" in err


def test_work_estimate_leaves_ordinary_fits_alone():
    from ffgen.fit.budget import MAX_WORST_CASE_S, check_work

    for rows, nb, na, objective in [
        (200, 16, 16, "minimax"),
        (20000, 4, 0, "minimax"),
        (2000, 63, 0, "minimax"),
        (200, 3, 3, "minimax"),
    ]:
        assert check_work(rows, nb, na, objective, True, 1000) <= MAX_WORST_CASE_S


def test_every_run_is_recorded(fig5):
    """Minimax IIR: two least-squares starts, then three minimax starts, each recorded with
    status, iterations and time; the iterations of the record are theirs all."""
    ff = fit(fig5, FS, iir=(2, 1), objective="minimax")
    info = ff.info_dict()
    runs = info["runs"]
    assert [(r["stage"], r["start"]) for r in runs] == [
        ("least squares", "steiglitz-mcbride"),
        ("least squares", "zero poles"),
        ("minimax", "steiglitz-mcbride"),
        ("minimax", "zero poles"),
        ("minimax", "least-squares optimum"),
    ]
    assert all(
        isinstance(r["status"], str) and r["iterations"] > 0 and r["time_s"] > 0 for r in runs
    )
    assert info["iterations"] == sum(r["iterations"] for r in runs)
    fir = fit(fig5, FS, taps=5, objective="minimax").info_dict()
    assert [(r["stage"], r["start"]) for r in fir["runs"]] == [("minimax", "least-squares taps")]
    json.dumps(ff.to_dict())


def test_cli_lists_every_run(capsys):
    code, out, _ = run_cli(capsys, "fig5", "--iir", "2,1", "--objective", "minimax")
    assert code == 0
    assert out.count("    run ") == 5 and "run minimax from least-squares optimum: " in out
    code, out, _ = run_cli(capsys, "fig5", "--iir", "2,1", "--format", "json")
    assert [r["stage"] for r in json.loads(out)["runs"]] == ["least squares"] * 2


def test_failure_names_the_stages_and_starts(fig5):
    """A minimax fit where no start converges names every run, minimax ones included (before:
    the message of its least-squares stage, 'IIR fit (2,1, ls)')."""
    with pytest.raises(FitError) as caught:
        fit(fig5, FS, iir=(2, 1), objective="minimax", max_iter=2)
    message = str(caught.value)
    assert message.startswith("IIR fit (2,1, minimax): no start converged")
    for run in (
        "least squares from steiglitz-mcbride",
        "least squares from zero poles",
        "minimax from steiglitz-mcbride",
        "minimax from zero poles",
    ):
        assert f"{run}: Maximum_Iterations_Exceeded, 2 iterations" in message
    with pytest.raises(
        FitError,
        match=r"FIR fit \(5 taps, minimax\) \(minimax from "
        r"least-squares taps\): the solver did not converge",
    ):
        fit(fig5, FS, taps=5, objective="minimax", max_iter=2)


def test_solves_run_single_threaded(fig5, monkeypatch):
    """Every BLAS pool (NumPy's and CasADi's own OpenBLAS) has one thread during the solves."""
    from threadpoolctl import threadpool_info

    from ffgen.fit import solver

    real, seen = solver.run_ipopt, []

    def spy(opti, options):
        seen.append(
            {(d["internal_api"], d["filepath"]): d["num_threads"] for d in threadpool_info()}
        )
        return real(opti, options)

    monkeypatch.setattr(solver, "run_ipopt", spy)
    fit(fig5, FS, iir=(2, 1))
    assert seen and all(n == 1 for pools in seen for n in pools.values())
    assert any("casadi" in path for pools in seen for _, path in pools)


def test_delay_of_many_periods_is_refused(fig5, capsys):
    with pytest.raises(FitError, match=r"5e\+07 periods of the band's top frequency 50 Hz"):
        fit(fig5, FS, taps=5, delay=1e6)
    code, out, err = run_cli(capsys, "fig5", "--taps", "5", "--delay", "1e6")
    assert code == 2 and out == "" and err.count("\n") == 1


def test_useless_fit_is_a_warning(fig5):
    """A 20 ms delay at 50 Hz (one period) is beyond 5 taps: 171 % error, and a warning."""
    from ffgen.errors import FFGenWarning

    with pytest.warns(FFGenWarning, match=r"misses its target by up to 1\d\d(\.\d+)?% .*delay"):
        ff = fit("avgA", FS, taps=5, delay=0.02)
    assert ff.info_dict()["max_rel_error"] > 1


def test_noise_gain_is_sqrt_sum_b2_as_in_the_precision_report(fig5):
    """One definition: the fit record, the bound and the precision report all use
    sqrt(sum b^2), the RMS of the command for white input noise of RMS 1."""
    from ffgen.analysis.precision import precision_report

    ff = fit(fig5, FS, taps=5, objective="minimax")
    expected = float(np.sqrt(np.sum(np.square(ff.b))))
    assert ff.info_dict()["noise_gain"] == pytest.approx(expected, rel=1e-12)
    assert precision_report(ff).noise_gain == pytest.approx(expected, rel=1e-12)
    bounded = fit(fig5, FS, taps=5, objective="minimax", noise_gain_max=0.5 * expected)
    assert float(np.sqrt(np.sum(np.square(bounded.b)))) <= 0.5 * expected


def test_progress_bar_on_a_terminal(fig5, monkeypatch):
    """fit(progress=True) draws a bar over the runs (the command asks for one on a terminal,
    not for JSON); none by default."""
    import io
    import sys

    from ffgen import progress as progress_module
    from ffgen.progress import show_progress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    monkeypatch.setattr(progress_module, "DELAY_S", 0.0)
    fit(fig5, FS, iir=(2, 1), objective="minimax")
    assert terminal.getvalue() == ""
    fit(fig5, FS, iir=(2, 1), objective="minimax", progress=show_progress("text"))
    shown = terminal.getvalue()
    assert "fit iir2x1:" in shown and "/5 [" in shown and "run/s" in shown
    assert shown.rstrip(" ").endswith("\r")  # cleared when the fit is done
    assert show_progress("json") is False


def test_tiny_pole_radius_is_refused(fig5):
    """rho = 1e-300 divided by rho^k (before: NaN and an internal error)."""
    with pytest.raises(FitError, match=r"rho must be in \[0.001, 1\)"):
        fit(fig5, FS, iir=(2, 2), rho=1e-300)
    assert fit(fig5, FS, iir=(2, 1), rho=0.001).info_dict()["pole_radius"] < 0.001


def test_response_beyond_double_range_is_one_error_line(capsys, tmp_path):
    """Coefficients of 1e308 overflow the response: FitError and no NumPy warning."""
    import warnings

    plant = Plant.from_coeffs([1.0], [1e308, 1e308, 1e308])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(FitError, match="not finite on the band.*range of a double"):
            fit(plant, FS, taps=5)
    code, out, err = run_cli(capsys, "fig5", "--taps", "5", "--fs", "1e300")
    assert code == 2 and out == "" and err.count("\n") == 1
