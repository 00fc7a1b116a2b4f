"""Automatic choice of a feedforward (ffgen.designers.selection, ``--auto``): figures checked
against independent computations (white-noise gains, frequency responses by hand)."""

import json
import math

import numpy as np
import pytest

from ffgen.analysis.input_noise import Converter, InputNoise, NoiseModel, predict
from ffgen.analysis.signals import blwn
from ffgen.cli import main
from ffgen.derive.design import design
from ffgen.derive.plant import Plant
from ffgen.designers.selection import bandwidth, choose_design
from ffgen.errors import FFGenError
from ffgen.fit.regularized import fit_regularized
from ffgen.rths.model import control_plant

FS = 4096.0
PLANT = control_plant()
RMS = 0.254e-3


def _model(bits, inputs=1):
    adc = Converter(bits, 3.8)  # the benchmark's convention: 2^-bits per unit, +-3.8
    return NoiseModel(tuple(InputNoise(k, adc) for k in range(inputs)), adc, FS)


@pytest.fixture(scope="module")
def noisy():
    return choose_design(PLANT, FS, _model(18))


@pytest.fixture(scope="module")
def quiet():
    return choose_design(PLANT, FS, _model(32))


def _trajectory(choice):
    return blwn(choice.band, RMS, 30.0, 0, FS)


def _in_band_error(ctrl, band):
    """max |G(jw) e^{-jw dt/2} H(e^{jw dt}) - 1| over the band, H from the taps by hand."""
    f = np.linspace(band[0], band[1], 400)
    w = 2 * np.pi * f
    num = np.polyval(PLANT.num, 1j * w) / np.polyval(PLANT.den, 1j * w)
    h = sum(b * np.exp(-1j * w * k / FS) for k, b in enumerate(ctrl.b)) / sum(
        a * np.exp(-1j * w * k / FS) for k, a in enumerate(ctrl.a)
    )
    return float(np.max(np.abs(num * np.exp(-1j * w / (2 * FS)) * h - 1)))


def test_band_is_the_plants_bandwidth():
    # |G(j 2 pi f)| at the returned frequency is 1/sqrt(2) of the DC gain (to the grid)
    f = bandwidth(PLANT, FS)
    g = abs(np.polyval(PLANT.num, 2j * np.pi * f) / np.polyval(PLANT.den, 2j * np.pi * f))
    g0 = PLANT.num[-1] / PLANT.den[-1]
    assert abs(g / g0 - 1 / math.sqrt(2)) < 0.01


def test_18_bits_drops_bdm3_for_its_command_noise(noisy):
    assert noisy.label != "bdm3"
    # white rounding through the taps: sqrt(sum b^2 + 1) q / sqrt(12), the D/A's own added
    bdm3 = design(PLANT, fs=FS, method="bdm", accuracy=3)
    q = 2.0**-18
    white = math.sqrt(sum(b * b for b in bdm3.b) + 1) * q / math.sqrt(12)
    assert 3 * white > 3.8
    row = noisy.row("bdm3")
    assert row["verdict"].startswith("dropped")
    assert abs(row["command_noise_rms"] / white - 1) < 0.2


def test_chosen_has_the_least_predicted_tracking_error(noisy):
    ok = [r for r in noisy.rows if r["verdict"] in ("ok", "chosen")]
    assert sum(r["verdict"] == "chosen" for r in noisy.rows) == 1
    best = noisy.row(noisy.label)["tracking_error_rms"]
    assert all(best <= r["tracking_error_rms"] for r in ok)
    # recomputed here for the chosen controller and an independently designed candidate
    x = _trajectory(noisy)
    mine = predict(noisy.controller, _model(18), plant=PLANT, band=noisy.band, trajectory=x)
    assert math.isclose(mine.tracking_error_rms, best, rel_tol=1e-9)
    f_bw = bandwidth(PLANT, FS)
    density = InputNoise(0, Converter(18, 3.8)).spectrum(FS, x).density
    other = fit_regularized(
        PLANT, FS, taps=16, band=(0, 2.5 * f_bw), noise_density=density, noise_max=0.08 * 3.8
    )
    theirs = predict(other, _model(18), plant=PLANT, band=noisy.band, trajectory=x)
    row = next(r for r in noisy.rows if r["label"].startswith("fir16_"))
    assert row["verdict"] == "ok"
    assert math.isclose(theirs.tracking_error_rms, row["tracking_error_rms"], rel_tol=1e-9)
    assert mine.tracking_error_rms < theirs.tracking_error_rms


def test_without_noise_the_choice_moves_to_higher_accuracy(noisy, quiet):
    err_noisy = _in_band_error(noisy.controller, noisy.band)
    err_quiet = _in_band_error(quiet.controller, quiet.band)
    assert math.isclose(err_quiet, quiet.row(quiet.label)["in_band_max_error"], rel_tol=1e-3)
    assert err_quiet < err_noisy / 10
    # the BDM designs are no longer dropped, and more accuracy (with the lead) tracks better
    assert quiet.row("bdm3_lead")["verdict"] == "ok"
    lead = [quiet.row(f"bdm{p}_lead")["tracking_error_rms"] for p in (1, 2, 3)]
    assert lead[0] > lead[1] > lead[2]


def test_derivative_sources_beat_x_alone_with_18_bits(noisy):
    choice = choose_design(PLANT, FS, _model(18, 3), given="max")
    assert choice.label.startswith("src")
    assert hasattr(choice.controller, "parts") and choice.controller.derivatives[0] == 0
    assert (
        choice.row(choice.label)["tracking_error_rms"]
        < noisy.row(noisy.label)["tracking_error_rms"] / 3
    )
    assert {r["label"] for r in choice.rows} >= {"src1_a1", "src2_a3", "srcfit2_t6"}


def test_bad_requests():
    with pytest.raises(FFGenError, match="no input for derivative 1"):
        choose_design(PLANT, FS, _model(18), given=1)
    with pytest.raises(FFGenError, match="noise model is at"):
        choose_design(PLANT, 2000.0, _model(18))
    adc = Converter(18, 3.8)
    loud = NoiseModel((InputNoise(0, adc, rms=100.0),), adc, FS)  # 3 sigma >> 3.8 for all
    with pytest.raises(FFGenError, match="saturates"):
        choose_design(Plant.builtin("avgA"), FS, loud, seconds=2.0)


def test_cli_auto_json(capsys):
    code = main(["design", "avgA", "--fs", "2000", "--auto", "--format", "json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    rows = data["auto"]["candidates"]
    chosen = [r for r in rows if r["verdict"] == "chosen"]
    assert len(chosen) == 1 and data["auto"]["chosen"] == chosen[0]["label"]
    assert {"bdm1", "bdm4", "cdm2", "fir6_b41.4_n0.012"} <= {r["label"] for r in rows}
    # the CLI's converter: 2 * 3.8 V / 2^18 at 0.1524/3.8 m/V, the D/A alike; white rounding
    # through BDM1's taps
    q = 2 * 0.1524 / 2**18
    bdm1 = design("avgA", fs=2000.0, method="bdm", accuracy=1)
    white = math.sqrt(sum(b * b for b in bdm1.b) + 1) * q / math.sqrt(12)
    row = next(r for r in rows if r["label"] == "bdm1")
    assert abs(row["command_noise_rms"] / white - 1) < 0.25
    assert data["controller"]["name"] == data["auto"]["chosen"].replace(".", "p")


def test_cli_auto_text_and_fit(capsys):
    assert main(["fit", "avgA", "--auto", "--given", "1"]) == 0
    out = capsys.readouterr().out
    assert "chosen: " in out and "srcfit1_t6" in out and "bdm2" not in out


@pytest.mark.parametrize(
    "extra",
    [
        ["--input-bits", "0"],
        ["--input-bits", "33"],
        ["--input-range", "-1"],
        ["--metres-per-volt", "nan"],
        ["--input-noise-rms", "-1e-6"],
        ["--output-range", "inf"],
        ["--method", "cdm"],
        ["--input-noise-rms", "1e-6,1e-6"],  # two values for one input
    ],
)
def test_cli_auto_bad_options(extra, capsys):
    try:
        code = main(["design", "avgA", "--auto", *extra])
    except SystemExit as exc:  # argparse's refusal
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, err


def test_fit_noise_options_predict_the_fitted_controller(capsys):
    """Without --auto, the noise model judges the fit: its command noise is the input's
    quantization through the taps, q / sqrt(12) sqrt(sum b^2), plus the D/A's own step."""
    import json

    args = ["fit", "avgA", "--taps", "6", "--input-bits", "12", "--format", "json"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    b = np.array(data["b"])
    step = 2 * 3.8 / 2**12 * (0.1524 / 3.8)
    d_a = 2 * 0.1524 / 2**18  # the D/A keeps its default 18 bits
    want = math.sqrt((step**2 * np.sum(b**2) + d_a**2) / 12)
    assert abs(data["noise"]["command_noise_rms"] / want - 1) < 1e-9


def test_design_noise_options_reach_the_report(capsys):
    """Without --auto the noise options are the precision report's assumptions."""
    import json

    assert main(["design", "avgA", "--input-bits", "12", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)["precision"]
    assert data["options"]["input_bits"] == 12
    # 12 bits: the LSB is 2^6 times the 18-bit one, so is the command noise of the input
    assert main(["design", "avgA", "--format", "json"]) == 0
    base = json.loads(capsys.readouterr().out)["precision"]
    assert abs(data["command_noise_rms_m"] / base["command_noise_rms_m"] - 64.0) < 1e-9


def test_generate_noise_list_joins_the_derivative_inputs(tmp_path, capsys):
    """--input-noise-rms M,M1: M on x, M1 on x' through an A/D like x's; the same input
    named in --converter too is refused before anything is written."""
    import json

    out = tmp_path / "g"
    args = ["generate", "avgA", "--given", "1", "--out", str(out), "--format", "json"]
    assert main(args + ["--input-noise-rms", "1e-6,1e-3"]) == 0
    options = json.loads(capsys.readouterr().out)["precision_report"]["options"]
    x_range = 3.8 * 0.1524 / 3.8
    assert options["input_noise_rms_m"] == 1e-6
    assert options["converters"] == [[1, 18, x_range, 1e-3]]
    clash = ["--input-noise-rms", "0,1e-3", "--converter", "x'=16:0.5", "--force"]
    out2 = tmp_path / "h"
    assert main(["generate", "avgA", "--given", "1", "--out", str(out2), *clash]) == 2
    err = capsys.readouterr().err
    assert "given twice" in err and len(err.strip().splitlines()) == 1
    assert not out2.exists()


def test_generate_auto_writes_the_controller_design_auto_chooses(tmp_path, capsys):
    """--auto was a dead end (the winner could not become code): generate --auto writes the
    same controller, name and taps, that design --auto prints."""
    import importlib.util

    from ffgen.cli import main

    assert main(["design", "avgA", "--auto", "--format", "json"]) == 0
    chosen = json.loads(capsys.readouterr().out)["controller"]
    out = tmp_path / "auto"
    assert main(["generate", "avgA", "--auto", "--target", "python", "--out", str(out)]) == 0
    capsys.readouterr()
    path = out / f"{chosen['name']}.py"
    spec = importlib.util.spec_from_file_location("auto_ff", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert list(module.B) == chosen["b"] and list(module.A) == chosen["a"]
