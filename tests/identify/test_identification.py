"""System identification: H1 estimate, coherence, rational fit, averaging, CLI.

Synthetic records follow Section 5 of the paper: a BLWN command (0-50 Hz, 0.254 mm RMS) through
the models of Eqs. 38-40, plus white measurement noise. Reference responses come from
scipy.signal.freqs / freqz on the coefficients (not from the code under test).

How the records are simulated matters (see docs/identify.md): a ZOH-discretized simulation is
the exact response to a staircase command and carries a half-sample delay (phase -w T/2,
6 % complex error at 40 Hz and 2 kHz) against G(jw); the tests that compare with G(jw) use the
first-order-hold discretization (linear interpolation between samples, what scipy.signal.lsim
does), which is delay-free and within 0.14 % of G(jw) in magnitude up to 40 Hz for this
band-limited command. The ZOH delay itself is checked by test_zoh_record_shows_half_sample_delay.
"""

import json
import math
import os
import subprocess
import sys
import tracemalloc
import warnings

import numpy as np
import pytest
from scipy import signal

import ffgen
from ffgen.cli import main
from ffgen.config.designfile import load_design_file
from ffgen.derive.plant import Plant
from ffgen.errors import FFGenError, FFGenWarning, IdentificationError
from ffgen.files.records import Record
from ffgen.identify import average_frfs, estimate_frf, fit_rational, identify, plot_identification
from ffgen.identify import frf as frf_module

FS = 2000.0
DURATION = 40.0
RMS = 0.254e-3
NOISE = 5e-6  # 5 um RMS white measurement noise (2 % of the command RMS)
BAND_HI = 40.0


def blwn(n, fs=FS, f_hi=50.0, rms=RMS, seed=0):
    """Band-limited white noise: Gaussian spectrum cut to (0, f_hi] in the FFT domain."""
    spectrum = np.fft.rfft(np.random.default_rng(seed).standard_normal(n))
    f = np.fft.rfftfreq(n, 1 / fs)
    spectrum[(f > f_hi) | (f == 0)] = 0
    u = np.fft.irfft(spectrum, n)
    return u * rms / np.std(u)


def simulate(plant, u, fs=FS, method="foh"):
    b, a, _ = signal.cont2discrete((plant.num_float, plant.den_float), 1 / fs, method=method)
    return signal.lfilter(np.ravel(b), a, u)


def synthetic_record(name, seed=0, noise=NOISE, duration=DURATION, method="foh"):
    plant = Plant.builtin(name)
    n = int(duration * FS)
    u = blwn(n, seed=seed)
    y = simulate(plant, u, method=method)
    y = y + noise * np.random.default_rng(100 + seed).standard_normal(n)
    return Record.from_arrays(u, y, FS, label=name)


def true_response(name, f):
    p = Plant.builtin(name)
    return signal.freqs(p.num_float, p.den_float, worN=2 * np.pi * np.asarray(f))[1]


def in_band(f):
    return (f > 0) & (f <= BAND_HI)


@pytest.fixture(scope="module")
def records():
    return {name: synthetic_record(name, seed=i) for i, name in enumerate(("0.0A", "2.5A", "avgA"))}


# -- H1 estimate and coherence ----------------------------------------------------------------
def test_h1_estimate_matches_model(records):
    frf = estimate_frf(records["0.0A"])
    assert frf.nperseg == 4096 and frf.window == "hann" and frf.f[1] == pytest.approx(FS / 4096)
    sel = in_band(frf.f)
    G = true_response("0.0A", frf.f[sel])
    assert np.max(np.abs(frf.H[sel] / G - 1)) < 0.01
    assert np.min(frf.coherence[sel]) > 0.99
    # the time lag is -phase/(2 pi f): about 8 ms for this model (Fig. 8); below 2 Hz the
    # division by f magnifies the phase scatter
    lag = -np.unwrap(np.angle(G)) / (2 * np.pi * frf.f[sel])
    above_2hz = frf.f[sel] >= 2
    assert np.max(np.abs(frf.time_lag[sel] - lag)[above_2hz]) < 2e-4
    assert 7e-3 < np.mean(lag) < 9e-3
    assert np.isnan(frf.time_lag[0])


def test_coherence_drops_where_noise_dominates(records):
    frf = estimate_frf(records["2.5A"])
    above = frf.f > 100  # no excitation there: only measurement noise
    assert np.median(frf.coherence[above]) < 0.1
    assert np.min(frf.coherence[in_band(frf.f)]) > 0.99


def test_coherence_agrees_with_signal_to_noise_theory():
    """With output noise n: coherence = S_signal / (S_signal + S_n). One-sided PSDs: command
    rms^2/50 per Hz over 0-50 Hz, noise sigma^2/(fs/2) per Hz."""
    n = int(DURATION * FS)
    u = blwn(n, seed=7)
    sigma = 1.2 * RMS  # heavy noise: coherence well below 1 in band
    y = simulate(Plant.builtin("avgA"), u) + sigma * np.random.default_rng(8).standard_normal(n)
    frf = estimate_frf(Record.from_arrays(u, y, FS), segment=2048)
    sel = (frf.f > 2) & (frf.f < 45)
    s_sig = np.abs(true_response("avgA", frf.f[sel])) ** 2 * RMS**2 / 50
    expected = s_sig / (s_sig + sigma**2 / (FS / 2))
    assert 0.4 < expected.min() and expected.max() < 0.95
    assert np.mean(np.abs(frf.coherence[sel] - expected)) < 0.03


def test_zoh_record_shows_half_sample_delay():
    """A ZOH simulation matches the discrete ZOH equivalent, which lags G(jw) by T/2."""
    rec = synthetic_record("0.0A", seed=4, method="zoh")
    frf = estimate_frf(rec)
    sel = (frf.f > 2) & (frf.f <= BAND_HI)
    plant = Plant.builtin("0.0A")
    b, a, _ = signal.cont2discrete((plant.num_float, plant.den_float), 1 / FS, method="zoh")
    Gz = signal.freqz(np.ravel(b), a, worN=frf.f[sel], fs=FS)[1]
    assert np.max(np.abs(frf.H[sel] / Gz - 1)) < 0.01
    G = true_response("0.0A", frf.f[sel])
    extra_phase = np.angle(frf.H[sel] / G)  # radians, ~ -w T / 2
    assert np.max(np.abs(extra_phase + np.pi * frf.f[sel] / FS)) < 0.005
    high = frf.f[sel] >= 10  # where the delay is well above the phase scatter
    extra_lag = -extra_phase[high] / (2 * np.pi * frf.f[sel][high])
    assert np.median(extra_lag) == pytest.approx(0.5 / FS, rel=0.05)
    assert np.max(np.abs(frf.H[sel] / G - 1)) > 0.05  # why the other tests use FOH


# -- the rational fit -------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["0.0A", "2.5A", "avgA"])
def test_identified_model_within_2_percent(records, name):
    result = identify(records[name], n_poles=3, band=(0, 40))[0]
    f = result.frf.f[in_band(result.frf.f)]
    G_true = true_response(name, f)
    G_fit = signal.freqs(result.plant.num_float, result.plant.den_float, worN=2 * np.pi * f)[1]
    assert np.max(np.abs(G_fit / G_true - 1)) < 0.02
    assert result.plant.n_poles == 3 and result.plant.n_zeros == 0
    assert np.all(result.plant.poles().real < 0)
    true_poles = np.sort_complex(Plant.builtin(name).poles())
    assert np.allclose(np.sort_complex(result.plant.poles()), true_poles, rtol=0.03)
    # the reported fit error is the coherence-weighted RMS relative error over the band
    H, c = result.frf.H[in_band(result.frf.f)], result.frf.coherence[in_band(result.frf.f)]
    rms = 100 * math.sqrt(np.sum(c * np.abs(G_fit / H - 1) ** 2) / np.sum(c))
    assert result.fit_error_percent == pytest.approx(rms, rel=1e-6)
    assert result.fit_error_percent < 1.0
    assert result.band == (0.0, 40.0)
    assert result.plant.source.startswith(f"identified from arrays ({name}) (3 poles, 0 zeros")


def test_exact_data_with_a_zero_recovered():
    """Noise-free data of a 1-zero/3-pole model: coefficients back to ~1e-7."""
    true = Plant.from_zpk([-400.0], [-150.0, -120 + 300j, -120 - 300j], 1.6e7 / 400)
    f = np.linspace(0.25, 60, 240)
    fit = fit_rational(f, true.freqresp(f), n_poles=3, n_zeros=1, band=(0, 60))
    np.testing.assert_allclose(fit.den, true.den_float, rtol=1e-7)
    np.testing.assert_allclose(fit.num, true.num_float, rtol=1e-7)
    assert fit.error_percent < 1e-5


def test_non_minimum_phase_zero_allowed():
    true = Plant.from_zpk([500.0], [-150.0, -120 + 300j, -120 - 300j], -1.6e7 / 500)
    f = np.linspace(0.25, 60, 240)
    fit = fit_rational(f, true.freqresp(f), n_poles=3, n_zeros=1, band=(0, 60))
    assert np.roots(fit.num)[0] == pytest.approx(500.0, rel=1e-6)


def test_poles_stay_stable_when_the_data_say_otherwise():
    """Data of an unstable pole: Levy/SK finds it, the fit reflects it and stays stable (and
    says honestly that a stable model cannot match such data)."""
    f = np.linspace(0.5, 40, 80)
    s = 2j * np.pi * f
    H = 200.0 * 9.5e4 / ((s - 200.0) * (s**2 + 225 * s + 9.5e4))
    fit = fit_rational(f, H, n_poles=3, band=(0, 40), weighting="none")
    assert fit.reflected_poles == 1
    assert np.all(np.roots(fit.den).real < 0)
    G = fit.freqresp(f)
    assert np.all(np.isfinite(G))
    reported = 100 * np.sqrt(np.mean(np.abs(G / H - 1) ** 2))
    assert fit.error_percent == pytest.approx(reported, rel=1e-6) and fit.error_percent > 10


def test_dc_gain_is_imposed(records):
    free = identify(records["avgA"], 3)[0]
    fixed = identify(records["avgA"], 3, dc_gain=1.0)[0]
    assert fixed.plant.dc_gain() == pytest.approx(1.0, rel=1e-9)
    assert abs(free.plant.dc_gain() - 1.0) > 1e-4  # so the constraint did something
    assert fixed.fit_error_percent < 1.0


def test_coherence_weighting_ignores_untrusted_points():
    """Corrupt 10 points and mark them with coherence 0.01: the weighted fit ignores them."""
    f = np.linspace(0.5, 40, 80)
    H = true_response("avgA", f)
    bad = slice(30, 40)
    H_bad = H.copy()
    H_bad[bad] *= 1.3 * np.exp(0.3j)
    coh = np.ones_like(f)
    coh[bad] = 1e-6
    weighted = fit_rational(f, H_bad, 3, band=(0, 40), coherence=coh)
    plain = fit_rational(f, H_bad, 3, band=(0, 40), coherence=coh, weighting="none")
    err_w = np.max(np.abs(weighted.freqresp(f) / H - 1))
    err_p = np.max(np.abs(plain.freqresp(f) / H - 1))
    assert err_w < 1e-3 < 0.02 < err_p


def test_over_parametrized_model_still_stable_and_accurate(records):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FFGenWarning)  # Ipopt may stop at its iteration limit
        result = identify(records["0.0A"], n_poles=5, n_zeros=1)[0]
    assert np.all(result.plant.poles().real < 0)
    f = result.frf.f[in_band(result.frf.f)]
    assert np.max(np.abs(result.plant.freqresp(f) / true_response("0.0A", f) - 1)) < 0.02


def test_fit_into_an_unexcited_band_warns(records):
    with warnings.catch_warnings():
        warnings.simplefilter("error", FFGenWarning)
        identify(records["0.0A"], 3, band=(0, 40))  # a good record: no warning
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FFGenWarning)
        identify(records["0.0A"], 3, band=(60, 100))
    messages = [str(w.message) for w in caught if w.category is FFGenWarning]
    assert any("coherence falls to 0.0" in m for m in messages)


# -- averaging (Eq. 40) ---------------------------------------------------------------------
def test_average_of_two_records_gives_model_of_averaged_response(records):
    results = identify([records["0.0A"], records["2.5A"]], 3, average=True)
    assert [r.plant.name for r in results] == ["0.0A", "2.5A", "avg"]
    avg = results[-1]
    f = avg.frf.f[in_band(avg.frf.f)]
    target = (true_response("0.0A", f) + true_response("2.5A", f)) / 2
    assert np.max(np.abs(avg.plant.freqresp(f) / target - 1)) < 0.02
    assert "average of" in avg.plant.source
    # and it is distinct from either member
    assert np.max(np.abs(avg.plant.freqresp(f) / true_response("0.0A", f) - 1)) > 0.05


def test_average_of_eqs_38_39_reproduces_eq_40():
    """Independent check against the paper: a 3-pole fit to the complex mean of the Eq. 38
    and Eq. 39 responses (0-40 Hz) is within 1.5 % of the published avgA model (Eq. 40)."""
    f = np.arange(1, 83) * FS / 4096  # the Welch grid of a 4096-sample segment, to 40.04 Hz
    H = (true_response("0.0A", f) + true_response("2.5A", f)) / 2
    fit = fit_rational(f, H, 3, band=(0, 40), weighting="none")
    assert np.max(np.abs(fit.freqresp(f) / true_response("avgA", f) - 1)) < 0.015


def test_average_frfs_needs_the_same_grid(records):
    a = estimate_frf(records["0.0A"], segment=4096)
    b = estimate_frf(records["2.5A"], segment=2048)
    with pytest.raises(IdentificationError, match="different grids"):
        average_frfs([a, b])
    avg = average_frfs([a, a])
    np.testing.assert_array_equal(avg.H, a.H)
    with pytest.raises(IdentificationError, match="at least two"):
        identify(records["0.0A"], 3, average=True)


# -- the identified plant is a plant like any other --------------------------------------------
def test_identified_plant_feeds_design(records):
    plant = identify(records["avgA"], 3)[0].plant
    assert isinstance(plant, Plant)
    ff = ffgen.design(plant, fs=2000)
    reference = ffgen.design("avgA", fs=2000)
    assert len(ff.b) == 5 and ff.a == (1.0,)
    # BDM taps of a model within 1 % of Eq. 40 are within a few percent of Eq. 34's
    assert np.allclose(ff.b, reference.b, rtol=0.05)


def test_plot_is_a_png_and_matplotlib_is_lazy(tmp_path, records):
    code = (
        "import sys, ffgen.identify.identification, ffgen.files.records, ffgen.cli.identify; "
        "print('matplotlib' in sys.modules, 'casadi' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
    result = identify(records["0.0A"], 3)[0]
    data = plot_identification(result)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    plot_identification([result], tmp_path / "fig.png")
    assert (tmp_path / "fig.png").read_bytes()[:4] == b"\x89PNG"
    assert [p.name for p in tmp_path.iterdir()] == ["fig.png"]  # no temporary left behind


# -- bad input --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(band=(0, 1500)), "beyond the Nyquist"),
        (dict(band=(30, 20)), "0 <= low < high"),
        (dict(band=(0, 1)), "parameters but only 2 frequency points"),
        (dict(n_poles=0), "number of poles"),
        (dict(n_zeros=4), "number of zeros"),
        (dict(n_poles=2.5), "must be an integer"),
        (dict(dc_gain=0.0), "DC gain"),
        (dict(dc_gain=float("nan")), "DC gain"),
        (dict(window="nonsense"), "unknown window"),
        (dict(segment=60000), "too few for segments"),
        (dict(segment=3), "segment length"),
        (dict(overlap=1.0), "overlap"),
        (dict(weighting="snr"), "weighting"),
    ],
)
def test_bad_requests(records, kwargs, match):
    args = dict(n_poles=3)
    args.update(kwargs)
    with pytest.raises(IdentificationError, match=match):
        identify(records["0.0A"], **args)


def test_more_parameters_than_points_counts_the_dc_constraint():
    f = np.array([1.0, 2.0, 3.0])
    H = true_response("avgA", f)
    with pytest.raises(IdentificationError, match="4 model parameters"):
        fit_rational(f, H, 3, band=(0, 2.5))
    fit = fit_rational(f, H, 2, band=(0, 3), dc_gain=1.0)  # 3 parameters, 3 points
    assert fit.n_points == 3


# -- CLI ----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def record_files(tmp_path_factory, records):
    folder = tmp_path_factory.mktemp("records")
    paths = {}
    for name, rec in records.items():
        paths[name] = folder / f"{name}.npy"
        np.save(paths[name], np.column_stack([rec.command, rec.measured]))
    # a CSV with header, shorter, for the CSV path
    rec = synthetic_record("0.0A", seed=9, duration=20.0)
    lines = ["command,measured"] + [
        f"{float(u)!r},{float(y)!r}" for u, y in zip(rec.command, rec.measured)
    ]
    paths["csv"] = folder / "bench_0.0A.csv"
    paths["csv"].write_text("\n".join(lines) + "\n")
    return paths


def run_cli(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse rejects an option value
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json_and_plant_toml(tmp_path, capsys, record_files):
    plant_out = tmp_path / "plant.toml"
    code, out, err = run_cli(
        capsys,
        "identify",
        record_files["avgA"],
        "--fs",
        2000,
        "--poles",
        3,
        "--band",
        "0,40",
        "--plant-out",
        plant_out,
        "--format",
        "json",
    )
    assert code == 0, err
    data = json.loads(out)
    assert {"num", "den", "fit_error_percent", "band"} <= data.keys()
    assert data["band"] == [0.0, 40.0] and data["den"][0] == 1.0 and len(data["den"]) == 4
    assert data["fit_error_percent"] < 1.0
    s = 2j * np.pi * np.linspace(0.5, 40, 50)
    G = np.polyval(data["num"], s) / np.polyval(data["den"], s)
    assert np.max(np.abs(G / true_response("avgA", s.imag / 2 / np.pi) - 1)) < 0.02
    # a design file refers to the plant TOML; the design command takes it
    design = tmp_path / "design.toml"
    design.write_text('name = "ff_identified"\nfs = 2000.0\n[plant]\nfile = "plant.toml"\n')
    spec = load_design_file(design)
    assert [float(c) for c in spec.plant.den] == data["den"]
    assert [float(c) for c in spec.plant.num] == data["num"]
    code, out, err = run_cli(capsys, "design", design, "--format", "json")
    assert code == 0, err
    assert len(json.loads(out)["b"]) == 5


def test_cli_csv_text_output_average_plot(tmp_path, capsys, record_files):
    plot = tmp_path / "fig8.png"
    frf_out = tmp_path / "avg.csv"
    code, out, err = run_cli(
        capsys,
        "identify",
        record_files["0.0A"],
        record_files["2.5A"],
        "--fs",
        2000,
        "--poles",
        3,
        "--average",
        "--plot",
        plot,
        "--frf-out",
        frf_out,
        "--label",
        "0.0A",
        "--label",
        "2.5A",
    )
    assert code == 0, err
    assert out.count("G(s) =") == 3 and "avg: G(s)" in out
    assert plot.read_bytes()[:4] == b"\x89PNG"
    from ffgen.files.frf import read_frf_csv

    frf = read_frf_csv(frf_out)
    assert frf.f[0] == pytest.approx(FS / 4096)
    code, out, err = run_cli(
        capsys,
        "identify",
        record_files["csv"],
        "--fs",
        2000,
        "--poles",
        3,
        "--segment",
        2048,
        "--window",
        "hamming",
        "--format",
        "json",
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["segment"] == 2048 and data["window"] == "hamming" and data["label"] == "bench_0.0A"
    f = np.linspace(0.5, 40, 50)
    s = 2j * np.pi * f
    G = np.polyval(data["num"], s) / np.polyval(data["den"], s)
    assert np.max(np.abs(G / true_response("0.0A", f) - 1)) < 0.02


def bad_record(tmp_path, kind):
    n = 20000
    u = blwn(n)
    y = simulate(Plant.builtin("avgA"), u)
    if kind == "nan":
        y[500] = np.nan
    elif kind == "zero":
        u[:] = 0.0
    elif kind == "short":
        u, y = u[:3000], y[:3000]
    path = tmp_path / f"{kind}.csv"
    lines = ["command,measured"] + [f"{float(a)!r},{float(b)!r}" for a, b in zip(u, y)]
    if kind == "ragged":
        lines[100] = lines[100].split(",")[0]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize(
    "kind, extra, match",
    [
        ("nan", [], "non-finite"),
        ("zero", [], "command is constant"),
        ("short", ["--segment", 4096], "too few"),
        ("ragged", [], "mismatched column lengths"),
        ("good", ["--band", "0,1500"], "Nyquist"),
        ("good", ["--band", "0,0.2"], "frequency points"),
        ("good", ["--band", "forty"], "LOW,HIGH"),
        ("good", ["--zeros", 5], "number of zeros"),
        ("good", ["--label", "a", "--label", "b"], "--label"),
    ],
)
def test_cli_bad_input_exit_2_nothing_written(tmp_path, capsys, kind, extra, match):
    record = bad_record(tmp_path, kind)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    code, out, err = run_cli(
        capsys,
        "identify",
        record,
        "--fs",
        2000,
        "--poles",
        3,
        "--plant-out",
        out_dir / "p.toml",
        "--plot",
        out_dir / "p.png",
        *extra,
    )
    assert code == 2
    assert match in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert out == ""
    assert list(out_dir.iterdir()) == []


def test_cli_refuses_ambiguous_or_impossible_outputs(tmp_path, capsys, record_files):
    code, _, err = run_cli(
        capsys,
        "identify",
        record_files["0.0A"],
        record_files["2.5A"],
        "--fs",
        2000,
        "--poles",
        3,
        "--plant-out",
        tmp_path / "p.toml",
    )
    assert code == 2 and "--average" in err
    code, _, err = run_cli(
        capsys,
        "identify",
        record_files["0.0A"],
        "--fs",
        2000,
        "--poles",
        3,
        "--plot",
        tmp_path / "missing" / "p.png",
    )
    assert code == 2 and "does not exist" in err
    code, _, err = run_cli(
        capsys,
        "identify",
        record_files["0.0A"],
        "--fs",
        2000,
        "--poles",
        3,
        "--plant-out",
        record_files["0.0A"],
    )
    assert code == 2 and "overwrite a record" in err
    assert list(tmp_path.iterdir()) == []


def test_cli_several_records_without_average_lists_models(capsys, record_files):
    code, out, err = run_cli(
        capsys,
        "identify",
        record_files["0.0A"],
        record_files["2.5A"],
        "--fs",
        2000,
        "--poles",
        3,
        "--format",
        "json",
    )
    assert code == 0, err
    data = json.loads(out)
    assert [m["name"] for m in data["models"]] == ["0.0A", "2.5A"]
    assert "num" not in data


def test_errors_are_typed():
    assert issubclass(IdentificationError, FFGenError)


# -- long records: batched Welch, warnings, bounded reading, figure options --------------------
def test_batched_h1_equals_scipy_welch_and_csd(monkeypatch, records):
    """The batch-by-batch estimate against scipy.signal.welch / csd on the whole record."""
    monkeypatch.setattr(frf_module, "BATCH_SAMPLES", 3 * 1024)  # a few segments a batch
    rec = records["2.5A"]
    frf = estimate_frf(rec, 1024, "hamming", overlap=0.5)
    opts = dict(fs=FS, window="hamming", nperseg=1024, noverlap=512)
    _, p_uu = signal.welch(rec.command, **opts)
    _, p_yy = signal.welch(rec.measured, **opts)
    f, p_uy = signal.csd(rec.command, rec.measured, **opts)
    assert np.array_equal(frf.f, f)
    np.testing.assert_allclose(frf.H, p_uy / p_uu, rtol=1e-10)  # sums in another order
    np.testing.assert_allclose(frf.coherence, np.abs(p_uy) ** 2 / (p_uu * p_yy), atol=1e-12)


def test_dc_gain_against_the_measurement_warns(records):
    with pytest.warns(FFGenWarning, match="imposed DC gain -1 contradicts"):
        result = identify(records["avgA"], 3, dc_gain=-1.0, refine=False)[0]
    assert result.fit_error_percent > 50


def test_a_fit_that_misses_the_measurement_warns(records):
    with pytest.warns(FFGenWarning, match="does not describe the measurement"):
        identify(records["avgA"], 1, band=(0, 40), refine=False)


@pytest.mark.parametrize("special", ["/dev/zero", "fifo"])
def test_cli_device_or_fifo_record_exits_2(tmp_path, special):
    path = "/dev/zero" if special == "/dev/zero" else tmp_path / "r.csv"
    if special == "fifo":
        os.mkfifo(path)
    out = subprocess.run(
        [sys.executable, "-m", "ffgen", "identify", str(path), "--fs", "2000", "--poles", "3"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and "not a regular file" in out.stderr


@pytest.mark.parametrize(
    "name, argv, magic",
    [
        ("fig.svg", [], b"<?xml"),
        ("fig.pdf", ["--plot-style", "bode"], b"%PDF"),
        ("fig", ["--plot-format", "svg", "--dpi", "80"], b"<?xml"),
        ("fig.png", ["--dpi", "60", "--plot-style", "bode"], b"\x89PNG"),
    ],
)
def test_cli_plot_formats(tmp_path, capsys, record_files, name, argv, magic):
    code, _, err = run_cli(
        capsys,
        "identify",
        record_files["0.0A"],
        "--fs",
        2000,
        "--poles",
        3,
        "--plot",
        tmp_path / name,
        *argv,
    )
    assert code == 0, err
    assert (tmp_path / name).read_bytes()[: len(magic)] == magic
    assert [p.name for p in tmp_path.iterdir()] == [name]


@pytest.mark.parametrize(
    "argv, match", [(["--plot-format", "svg"], "names a .png file"), (["--dpi", "5"], "dpi")]
)
def test_cli_bad_plot_options_write_nothing(tmp_path, capsys, record_files, argv, match):
    code, out, err = run_cli(
        capsys,
        "identify",
        record_files["0.0A"],
        "--fs",
        2000,
        "--poles",
        3,
        "--plot",
        tmp_path / "fig.png",
        *argv,
    )
    assert code == 2 and out == "" and match in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_identification_memory_is_about_the_record(monkeypatch):
    """Batched Welch: the H1 estimate of a long record needs little beyond the record; scipy's
    welch and csd held several copies of it."""
    monkeypatch.setattr(frf_module, "BATCH_SAMPLES", 1 << 15)
    n = 400_000
    rng = np.random.default_rng(4)
    u = rng.standard_normal(n)
    y = np.convolve(u, [0.5, 0.3, 0.2])[:n] + 0.01 * rng.standard_normal(n)
    rec = Record.from_arrays(u, y, FS)
    tracemalloc.start()
    try:
        estimate_frf(rec, 2048)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak <= 16 * n  # the record's own size
