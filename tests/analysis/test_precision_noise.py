"""The noise model in the precision report: predictions against closed forms and Monte-Carlo
runs with numpy, the D/A saturation refusal of ``ffgen generate``, bad noise values."""

import json
import math

import numpy as np
import pytest

import ffgen
from ffgen.analysis.precision import PrecisionOptions, parse_converters, precision_report
from ffgen.analysis.precision_rules import check_noise
from ffgen.backends.generate import checked_report
from ffgen.cli import main
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.sources import design_sources
from ffgen.errors import PrecisionError
from ffgen.rths.model import control_plant

FS = 2000.0


def _fir(b, fs=FS, plant=None):
    return DiscreteFeedforward(b=tuple(b), a=(1.0,), fs=fs, method="fit-fir", plant=plant)


def test_white_fir_closed_form():
    """White rounding of step q through a FIR: q/sqrt(12) sqrt(sum b^2); the D/A adds its
    own q_DA/sqrt(12); the share is over the D/A half-range."""
    b = np.random.default_rng(3).normal(size=12)
    o = PrecisionOptions(input_bits=14, input_range_v=2.0, metres_per_volt=0.05, output_bits=12)
    r = precision_report(_fir(b), o)
    q = 2 * 2.0 / 2**14 * 0.05
    expected = q / math.sqrt(12) * math.sqrt(np.sum(b * b))
    assert r.command_noise_rms_m == pytest.approx(expected, rel=1e-12)
    q_da = 2 * 3.8 * 0.05 / 2**12
    total = math.hypot(expected, q_da / math.sqrt(12))
    assert r.noise.command_noise_rms == pytest.approx(total, rel=1e-12)
    assert r.noise.da_share == pytest.approx(total / (3.8 * 0.05), rel=1e-12)
    assert math.isnan(r.noise.in_band_max_error)  # no plant: nothing to judge against
    data = r.to_dict()
    assert data["noise"]["in_band_max_error"] is None and data["da_saturating"] is False
    json.dumps(data, allow_nan=False)


def test_avga_monte_carlo_with_additive_noise():
    """avgA BDM2 on a quantized random walk plus white noise, filtered with numpy."""
    ff = ffgen.design("avgA", fs=FS, method="bdm", accuracy=2)
    sigma = 2e-6
    o = PrecisionOptions(input_noise_rms_m=sigma)
    r = precision_report(ff, o)
    rng = np.random.default_rng(11)
    x = np.cumsum(rng.normal(scale=3e-5, size=200_000))
    noisy = x + rng.normal(scale=sigma, size=x.size)
    q = o.lsb_m
    xq = np.round(noisy / q) * q
    err = np.convolve(xq - x, ff.b)[len(ff.b) : x.size]
    assert np.std(err) == pytest.approx(r.command_noise_rms_m, rel=0.02)
    gain = math.sqrt(sum(v * v for v in ff.b))
    assert r.command_noise_rms_m == pytest.approx(math.hypot(q / math.sqrt(12), sigma) * gain)
    assert "input noise (18-bit input quantization, 2e-06 m RMS additive)" in r.warning_text("a")


def test_in_band_error_and_tracking_through_the_plant():
    """|T - 1| with T = G(jw) e^{-jw dt/2} H(e^{jw dt}), evaluated here with numpy."""
    ff = ffgen.design("avgA", fs=FS, method="bdm", accuracy=2)
    r = precision_report(ff, PrecisionOptions(band_hz=(0.0, 30.0)))
    plant = ff.plant
    num = np.array([float(v) for v in plant.num])
    den = np.array([float(v) for v in plant.den])
    f = np.linspace(0.0, 30.0, 400)
    s = 2j * np.pi * f
    zinv = np.exp(-s / FS)
    h = sum(bk * zinv**k for k, bk in enumerate(ff.b))
    t = np.polyval(num, s) / np.polyval(den, s) * np.exp(-s / (2 * FS)) * h
    assert r.noise.in_band_max_error == pytest.approx(np.max(np.abs(t - 1)), rel=1e-9)
    assert r.noise.band_hz == (0.0, 30.0)
    assert 0 < r.noise.noise_tracking_rms < r.noise.command_noise_rms
    text = "\n".join(r.lines("double", "direct", noise=True))
    assert "in-band model error max |T - 1| over 0-30 Hz" in text
    assert "model error: no trajectory given" in text


def test_sourced_controller_noise_per_input_and_worst_part():
    """x, x', x'' each through its own part: sum of q_k^2/12 sum b_k^2; rounding figures of
    the worst part."""
    src = design_sources(control_plant(), 4096.0, given=2, accuracy=2)
    o = PrecisionOptions(metres_per_volt=1.0, converters="x'=16:0.5,d2=12:10:1e-3")
    r = precision_report(src, o)
    steps = {0: 2 * 3.8 / 2**18, 1: 2 * 0.5 / 2**16, 2: 2 * 10.0 / 2**12}
    var = 0.0
    for k, part in zip(src.derivatives, src.parts):
        b2 = sum(v * v for v in part.b)
        var += (steps[k] ** 2 / 12 + (1e-3) ** 2 * (k == 2)) * b2
    assert r.command_noise_rms_m == pytest.approx(math.sqrt(var), rel=1e-10)
    ratios = [sum(abs(v) for v in p.b) / abs(sum(p.b)) for p in src.parts]
    assert r.cancellation_ratio == pytest.approx(max(ratios), rel=1e-9)
    assert r.derivatives == (0, 1, 2) and len(r.parts) == 3
    assert r.direct_error_double == max(p.direct_error_double for p in r.parts)
    assert r.float_ok == all(p.float_ok for p in r.parts)
    json.dumps(r.to_dict(), allow_nan=False)


def test_paper_designs_are_not_refused():
    for plant in ("0.0A", "2.5A", "avgA"):
        for method, kw in (("cdm", {}), ("bdm", {"accuracy": 2})):
            report, _ = checked_report(ffgen.design(plant, fs=FS, method=method, **kw))
            assert not report.da_saturating


def test_benchmark_bdm3_refused_with_the_benchmark_converters():
    """The benchmark's 18-bit A/D steps 2^-18 V (1 V = 1 m): input range 0.5 V gives that
    step; white quantization through BDM3's noise gain is q/sqrt(12) * 5.3e8 = 585 V RMS."""
    ff = ffgen.design(control_plant(), fs=4096.0, method="bdm", accuracy=3)
    o = PrecisionOptions(input_range_v=0.5, metres_per_volt=1.0, output_range_v=3.8)
    r = precision_report(ff, o)
    gain = math.sqrt(sum(v * v for v in ff.b))
    assert r.command_noise_rms_m == pytest.approx(2.0**-18 / math.sqrt(12) * gain, rel=1e-9)
    assert r.da_saturating and r.command_noise_rms_m > 500
    with pytest.raises(PrecisionError, match=r"saturates the D/A.*or --force$"):
        check_noise(r, ff.name)
    check_noise(r, ff.name, force=True)


def _bench_toml(tmp_path):
    p = control_plant()
    text = "\n".join(
        [
            "fs = 4096.0",
            'method = "bdm"',
            "accuracy = 3",
            "[plant]",
            f"num = {[float(v) for v in p.num]}",
            f"den = {[float(v) for v in p.den]}",
            "[codegen]",
            "metres_per_volt = 1.0",
        ]
    )
    path = tmp_path / "bench.toml"
    path.write_text(text + "\n")
    return path


def test_cli_refuses_benchmark_bdm3_and_force_writes(tmp_path, capsys):
    path = _bench_toml(tmp_path)
    out = tmp_path / "out"
    assert main(["generate", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "saturates the D/A" in err and "--force" in err
    assert not out.exists()
    assert main(["generate", str(path), "--out", str(out), "--force", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["precision_report"]["da_saturating"] is True
    assert sorted(p.name for p in out.iterdir()) == [
        "ff_plant_bdm3.c",
        "ff_plant_bdm3.h",
        "ff_plant_bdm3.mk",
    ]


def test_cli_noise_options_and_codegen_table(tmp_path, capsys):
    """The options reach the report; the same keys in [codegen] of a design file."""
    args = ["generate", "avgA", "--out", str(tmp_path / "a"), "--format", "json"]
    args += ["--input-noise-rms", "1e-6", "--output-range", "5", "--noise-band", "0,10"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)["precision_report"]
    assert data["options"]["input_noise_rms_m"] == 1e-6
    assert data["options"]["output_range_v"] == 5.0
    assert data["noise"]["band_hz"] == [0.0, 10.0]
    design = tmp_path / "d.toml"
    design.write_text(
        'plant = "avgA"\n[codegen]\ninput_bits = 20\nconverters = ["x\'=16:0.5"]\n'
        "band_hz = [0.0, 15.0]\n"
    )
    assert main(["generate", str(design), "--out", str(tmp_path / "b"), "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)["precision_report"]
    assert data["options"]["input_bits"] == 20 and data["options"]["converters"] == [
        [1, 16, 0.5, 0.0]
    ]


@pytest.mark.parametrize(
    "extra",
    [
        ["--input-noise-rms", "-1e-6"],
        ["--input-noise-rms", "nan"],
        ["--input-bits", "0"],
        ["--input-bits", "33"],
        ["--output-bits", "33"],
        ["--output-range", "-3"],
        ["--converter", "x'=0:1"],
        ["--converter", "x'=18:-1"],
        ["--converter", "y=18:1"],
        ["--noise-band", "20,10"],
    ],
)
def test_cli_bad_noise_values(tmp_path, capsys, extra):
    out = tmp_path / "o"
    try:
        code = main(["generate", "avgA", "--out", str(out), *extra])
    except SystemExit as exc:  # argparse's own checks exit from the parser
        code = exc.code
    assert code == 2
    assert len(capsys.readouterr().err.splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"input_noise_rms_m": -1.0},
        {"input_noise_rms_m": math.inf},
        {"output_bits": 0},
        {"input_bits": 33},
        {"converters": ((1, 33, 1.0, 0.0),)},
        {"converters": "x'=18:1,d1=16:1"},
        {"input_psd": ([0.0, 1.0], [1.0, -1.0])},
        {"band_hz": (5.0, 1.0)},
    ],
)
def test_bad_noise_options_refused(kwargs):
    with pytest.raises(PrecisionError):
        PrecisionOptions(**kwargs)


def test_parse_converters():
    assert parse_converters("x'=18:0.5, x''=16:10:1e-4,d3=1e-3") == (
        (1, 18, 0.5, 0.0),
        (2, 16, 10.0, 1e-4),
        (3, None, None, 1e-3),
    )
