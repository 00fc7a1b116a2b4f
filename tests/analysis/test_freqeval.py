"""Frequency-domain evaluation: controller vs continuous inverse, loop vs 1, plots."""

import math
import struct
import subprocess
import sys
import warnings

import numpy as np
import pytest

from ffgen.analysis.freqeval import (
    controller_response,
    error_band,
    evaluate_design,
    evaluate_designs,
    figures_of_merit,
    frequency_grid,
    loop_response,
    plot_controllers,
    plot_loops,
    response_curves,
)
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.plant import Plant
from ffgen.errors import EvaluationError, FFGenWarning
from ffgen.plotting import REFERENCE_STYLE, PlotOptions, trace_style

AVG = Plant.builtin("avgA")


def bdm2(plant, fs):
    """Eq. 34 by hand (Table 1 second-order stencils)."""
    k = float(plant.num[0])
    a3, a2, a1, a0 = (float(c) / k for c in plant.den)
    dt = 1.0 / fs
    b = (
        a0 + 3 * a1 / (2 * dt) + 2 * a2 / dt**2 + 5 * a3 / (2 * dt**3),
        -2 * a1 / dt - 5 * a2 / dt**2 - 9 * a3 / dt**3,
        a1 / (2 * dt) + 4 * a2 / dt**2 + 12 * a3 / dt**3,
        -a2 / dt**2 - 7 * a3 / dt**3,
        3 * a3 / (2 * dt**3),
    )
    return DiscreteFeedforward(
        b=b,
        a=(1.0,),
        fs=fs,
        method="bdm",
        plant=plant,
        name=f"bdm2_{int(fs)}",
        target_num=plant.den,
        target_den=plant.num,
    )


def test_pure_delay_has_constant_time_lag():
    fs, k = 1000.0, 3
    delay = DiscreteFeedforward(
        b=(0.0,) * k + (1.0,),
        a=(1.0,),
        fs=fs,
        method="fit-fir",
        name="delay",
        target_num=(1,),
        target_den=(1,),
    )
    f = frequency_grid(100.0, 50)
    curves = controller_response(delay, f)
    assert np.allclose(curves["discrete"]["lag_ms"], 1000 * k / fs)
    assert np.allclose(curves["discrete"]["phase_deg"], -360 * f * k / fs)
    assert np.allclose(curves["discrete"]["magnitude"], 1.0)
    merit = figures_of_merit(f, delay.freqresp(f), delay.target_freqresp(f))
    assert merit["max_lag_error_ms"] == pytest.approx(3.0)
    assert merit["max_phase_error_deg"] == pytest.approx(-360 * 100 * k / fs)
    assert merit["max_mag_error"] == pytest.approx(0.0, abs=1e-12)


def test_figures_of_merit_of_a_synthetic_response():
    f = frequency_grid(20.0, 201)
    tau = 0.002
    h = 1.1 * np.exp(-2j * np.pi * f * tau)
    merit = figures_of_merit(f, h)
    assert merit["max_mag_error"] == pytest.approx(0.1)
    assert merit["max_mag_error_db"] == pytest.approx(20 * math.log10(1.1))
    assert merit["max_lag_error_ms"] == pytest.approx(2.0)
    assert merit["max_phase_error_deg"] == pytest.approx(-360 * 20 * tau)
    assert merit["at_hz_phase"] == pytest.approx(20.0)
    with pytest.raises(EvaluationError):
        figures_of_merit([0.0, 1.0], [1.0, 1.0])


def test_controller_against_hand_evaluated_response():
    ff = bdm2(AVG, 2000.0)
    f = np.array([1.0, 10.0, 50.0])
    curves = controller_response(ff, f)
    z = np.exp(-2j * np.pi * f / 2000.0)
    by_hand = sum(bk * z**k for k, bk in enumerate(ff.b))
    assert np.allclose(curves["discrete"]["response"], by_hand, rtol=1e-12)
    s = 2j * np.pi * f
    inverse = np.polyval(AVG.den_float, s) / AVG.num_float[0]
    assert np.allclose(curves["target"]["response"], inverse, rtol=1e-12)


def test_loop_lag_is_half_a_sample_with_zoh():
    ff = bdm2(AVG, 2000.0)
    f = np.array([0.5, 1.0, 2.0])
    zoh = loop_response(ff, AVG, f, "zoh")
    none = loop_response(ff, AVG, f, "none")
    assert np.allclose(zoh["lag_ms"], 0.25, atol=0.005)  # dt / 2 at 2 kHz
    assert np.all(np.abs(none["lag_ms"]) < 0.005)
    assert np.allclose(zoh["magnitude"], 1.0, atol=1e-3)


def test_several_sampling_rates_approach_the_continuous_inverse():
    designs = [bdm2(AVG, fs) for fs in (500.0, 1000.0, 2000.0, 4000.0)]
    results = evaluate_designs(designs, band_hz=50.0)
    errors = [abs(r["controller"]["max_mag_error"]) for r in results]
    phases = [abs(r["controller"]["max_phase_error_deg"]) for r in results]
    assert errors == sorted(errors, reverse=True) and phases == sorted(phases, reverse=True)
    # second order: halving dt cuts the error about four times
    assert 2.5 < errors[2] / errors[3] < 6
    assert {r["plant"] for r in results} == {"avgA"}


def test_response_curves_unwrap_phase():
    f = np.linspace(1, 400, 400)
    h = np.exp(-2j * np.pi * f * 0.004)  # wraps several times
    curves = response_curves(f, h)
    assert np.allclose(curves["lag_ms"], 4.0)


def test_plots_are_pngs(tmp_path):
    designs = [bdm2(AVG, fs) for fs in (1000.0, 2000.0)]
    a = plot_controllers(designs, tmp_path / "controllers.png", band_hz=50.0, points=100)
    b = plot_loops(designs, tmp_path / "loops.png", plant=Plant.builtin("2.5A"), points=100)
    for path in (a, b):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(EvaluationError, match="cannot write"):
        plot_loops(designs, tmp_path / "missing" / "x.png", points=10)


def test_matplotlib_is_imported_only_for_plots():
    code = (
        "import sys, ffgen.analysis.freqeval, ffgen.analysis.simulate, ffgen.analysis.metrics, "
        "ffgen.analysis.signals, ffgen.analysis.plant_sampling, ffgen.designers.lqg; "
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_bad_band():
    with pytest.raises(EvaluationError):
        frequency_grid(-1.0)
    with pytest.raises(EvaluationError):
        frequency_grid(10.0, f_min=20.0)


# -- band above Nyquist, figure formats and styles ---------------------------------------------
def test_band_above_nyquist_warns_and_stops_below_it():
    ff = bdm2(AVG, 2000.0)
    with pytest.warns(FFGenWarning, match="above Nyquist"):
        out = evaluate_design(ff, band_hz=5000.0)
    assert out["loop"]["band_hz"][1] == pytest.approx(999.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert error_band(50.0, 2000.0) == 50.0


def _png_size(data):
    return struct.unpack(">II", data[16:24])  # width, height in the IHDR chunk


@pytest.mark.parametrize("fmt, magic", [("png", b"\x89PNG"), ("svg", b"<?xml"), ("pdf", b"%PDF")])
def test_plot_formats_are_reproducible(tmp_path, fmt, magic):
    designs = [bdm2(AVG, fs) for fs in (1000.0, 2000.0)]
    first = plot_controllers(
        designs, tmp_path / f"a.{fmt}", points=60, options=PlotOptions(fmt, style="bode")
    )
    second = plot_loops(designs, tmp_path / f"b.{fmt}", points=60, options=PlotOptions(fmt))
    assert first.read_bytes()[: len(magic)] == magic
    assert second.read_bytes()[: len(magic)] == magic
    again = plot_controllers(
        designs, tmp_path / f"c.{fmt}", points=60, options=PlotOptions(fmt, style="bode")
    )
    assert again.read_bytes() == first.read_bytes()  # no timestamp in the file


def test_dpi_scales_the_png(tmp_path):
    designs = [bdm2(AVG, 2000.0)]
    small = plot_loops(designs, tmp_path / "s.png", points=20, options=PlotOptions(dpi=50))
    large = plot_loops(designs, tmp_path / "l.png", points=20, options=PlotOptions(dpi=100))
    (w1, h1), (w2, h2) = _png_size(small.read_bytes()), _png_size(large.read_bytes())
    assert (w2, h2) == (2 * w1, 2 * h1) == (700, 800)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(format="gif"), "format"),
        (dict(style="nyquist"), "style"),
        (dict(dpi=5), "dpi"),
        (dict(dpi=1e3), "dpi"),
    ],
)
def test_bad_plot_options(kwargs, match):
    with pytest.raises(EvaluationError, match=match):
        PlotOptions(**kwargs)


def test_plot_options_for_a_path():
    assert PlotOptions.for_path("fig.svg").format == "svg"
    assert PlotOptions.for_path("fig").format == "png"
    assert PlotOptions.for_path("fig.data", "pdf").format == "pdf"
    with pytest.raises(EvaluationError, match="names a .png file"):
        PlotOptions.for_path("fig.png", "svg")


def test_no_trace_hides_another():
    """Neighbouring traces differ in line style and marker, their markers are offset, and the
    reference lies underneath every trace."""
    styles = [trace_style(i) for i in range(6)]
    assert len({(s["linestyle"], s["marker"]) for s in styles}) == 6
    assert len({s["markevery"] for s in styles[:4]}) == 4
    assert all(REFERENCE_STYLE["zorder"] < s["zorder"] for s in styles)
    assert REFERENCE_STYLE["linewidth"] > max(s["linewidth"] for s in styles)
