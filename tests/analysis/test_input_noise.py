"""The input-noise model: converters, the quantization spectrum, predictions, bad input."""

import math

import numpy as np
import pytest

from ffgen.analysis.input_noise import (
    Converter,
    InputNoise,
    NoiseModel,
    predict,
    quantization_spectrum,
    white_rms,
)
from ffgen.cli import main
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.plant import Plant
from ffgen.errors import FFGenError

FS = 4096.0
Q = 2.0**-18


def _fir(b):
    return DiscreteFeedforward(b=tuple(b), a=(1.0,), fs=FS, method="fit-fir")


def _rounded(x, q):
    return np.copysign(np.floor(np.abs(x) / q + 0.5) * q, x)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(bits=0),
        dict(bits=33),
        dict(bits=2.5),
        dict(bits=True),
        dict(full_scale=-1.0),
        dict(full_scale=math.nan),
        dict(interval=0.0),
        dict(interval=math.inf),
    ],
)
def test_converter_refuses_bad_values(kwargs):
    with pytest.raises(FFGenError):
        Converter(**kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(rms=-1e-3),
        dict(rms=math.nan),
        dict(derivative=-1),
        dict(psd=([0.0, 1.0], [1.0, -1.0])),
        dict(psd=([1.0, 0.5], [1.0, 1.0])),
    ],
)
def test_input_noise_refuses_bad_values(kwargs):
    with pytest.raises(FFGenError):
        InputNoise(**kwargs)


def test_converter_rounds_halves_away_and_clips():
    adc = Converter(bits=2, full_scale=1.0)  # interval 1/4
    out = adc.convert([0.125, -0.125, 0.3, 5.0, -5.0])
    assert out.tolist() == [0.25, -0.25, 0.25, 1.0, -1.0]


def test_white_model_matches_a_dithered_simulation():
    """A signal with noise well above the interval: the rounding error is white, q^2/12."""
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.standard_normal(400_000)) * 1e-3 + 4 * Q * rng.standard_normal(400_000)
    b = np.array([3.0, -5.0, 2.5, -0.5])
    measured = np.std(np.convolve(_rounded(x, Q) - x, b, mode="valid"))
    model = NoiseModel((InputNoise(0, Converter(interval=Q), rms=4 * Q),), output=None, fs=FS)
    p = predict(_fir(b), model)
    # the additive noise passes too: predicted = sqrt(quantization + additive) through b
    quant = math.sqrt(p.command_noise_rms**2 - (4 * Q) ** 2 * float(b @ b))
    assert quant == pytest.approx(measured, rel=0.02)
    assert quant == pytest.approx(white_rms(Q) * math.sqrt(float(b @ b)), rel=1e-6)


def test_slope_model_matches_a_slow_sine():
    """A slow, noise-free signal (under one interval per sample): the sawtooth lines."""
    t = np.arange(200_000) / FS
    x = 3e-4 * np.sin(2 * np.pi * 0.37 * t) * np.sin(2 * np.pi * 0.05 * t)
    b = np.array([1.0e4, -2.6e4, 2.3e4, -0.7e4])
    measured = np.std(np.convolve(_rounded(x, Q) - x, b, mode="valid"))
    spec = quantization_spectrum(Q, x)
    zinv = np.exp(-2j * np.pi * spec.nu)
    predicted = math.sqrt(spec.through(np.polyval(b[::-1], zinv)))
    assert predicted == pytest.approx(measured, rel=0.05)
    white = white_rms(Q) * math.sqrt(float(b @ b))
    assert abs(white / measured - 1) > 0.1  # where the white model is wrong
    assert spec.variance == pytest.approx(Q * Q / 12, rel=1e-9)


def test_in_band_error_and_tracking_through_a_plant():
    plant = Plant.from_string("1/(s/100 + 1)")
    b = np.array([1 + FS / 100, -FS / 100])  # 1 + s/100 by a backward difference
    model = NoiseModel((InputNoise(0, Converter(interval=Q)),), output=Converter(), fs=FS)
    p = predict(_fir(b), model, plant=plant, band=(0.0, 10.0))
    f = np.linspace(0.0, 10.0, 400)
    w = 2j * np.pi * f
    t = (b[0] + b[1] * np.exp(-w / FS)) / (1 + w / 100) * np.exp(-w / (2 * FS))
    assert p.in_band_max_error == pytest.approx(np.max(np.abs(t - 1)), rel=1e-9)
    assert p.da_share == pytest.approx(p.command_noise_rms / 3.8)
    assert 0 < p.noise_tracking_rms < p.command_noise_rms


def test_prediction_within_ten_percent_of_the_loop(rths_fir_run):
    """The slope model on the reference response predicts the loop's command noise."""
    ff, trace, predicted = rths_fir_run
    measured = np.std(trace["u"] - np.convolve(trace["y"][:, 0], ff.b)[: trace["u"].size])
    assert predicted == pytest.approx(measured, rel=0.10)


@pytest.fixture(scope="module")
def rths_fir_run():
    from ffgen import rths
    from ffgen.rths.auto import loop_noise_model
    from ffgen.rths.frames import load_case, load_motion
    from ffgen.rths.model import reference_response

    b = (
        13048.573390922555,
        -24357.492158439876,
        1044.3356881553354,
        14760.44881038682,
        -359.90346168193975,
        -4134.969727760376,
    )
    ff = DiscreteFeedforward(b=b, a=(1.0,), fs=FS, method="fit-fir", name="fir6")
    result = rths.evaluate([ff], case=1)
    frame = load_case(1)
    y_ref = reference_response(frame, load_motion("elcentro").sampled(FS, 0.4)[:-1])[:, 0]
    model = loop_noise_model(frame)
    predicted = predict(ff, model, trajectory=y_ref).command_noise_rms
    return ff, result.traces["fir6"], predicted


def test_cli_bad_converter_exits_2(tmp_path, capsys):
    ref = tmp_path / "ref.csv"
    ref.write_text("\n".join("0" for _ in range(64)) + "\n")
    out = tmp_path / "cmd.csv"
    code = main(
        [
            "command",
            str(ref),
            "--model",
            "1/(s+1)",
            "--fs",
            "100",
            "--out",
            str(out),
            "--da-bits",
            "0",
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "bits" in err
    assert not out.exists()


def test_loop_response_of_a_plant_with_an_integrator_is_finite_at_dc():
    """G has a pole at s = 0 (infinite at 0 Hz); T = G G_FF has a finite limit there, which
    the report evaluates instead of printing NumPy's divide-by-zero warnings and a NaN."""
    import warnings

    import ffgen
    from ffgen.analysis.input_noise import loop_response

    plant = "1/(s*(s+10)*(s+20))"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ffgen.errors.FFGenWarning)  # the unstable-pole note
        ff = ffgen.design(plant, fs=2000)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        t = loop_response(ff, plant, np.array([0.0, 1.0]), 2000.0)
    assert np.all(np.isfinite(t))
    near = loop_response(ff, plant, np.array([1e-4]), 2000.0)  # the limit, from nearby
    assert abs(t[0] - near[0]) < 1e-3
