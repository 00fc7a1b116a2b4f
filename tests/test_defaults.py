"""The defaults table (ffgen.defaults): documented keys, reset, and that the API reads it."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

import ffgen
from ffgen.analysis.freqeval import frequency_grid
from ffgen.analysis.input_noise import Converter
from ffgen.analysis.precision_options import PrecisionOptions
from ffgen.analysis.signals import blwn
from ffgen.cli import main
from ffgen.config.designfile import DesignSpec
from ffgen.defaults import (
    DOCUMENTATION,
    defaults,
    reset_defaults,
    set_defaults,
    use_defaults,
)
from ffgen.derive.design import design
from ffgen.derive.plant import Plant
from ffgen.derive.sources import design_sources
from ffgen.errors import EvaluationError
from ffgen.fit import fit
from ffgen.fit.target import default_band
from ffgen.report.virtual_table3 import TableSettings

SOURCE = Path(ffgen.__file__).parent


@pytest.fixture(autouse=True)
def fresh_defaults():
    reset_defaults()
    yield
    reset_defaults()


def test_the_documented_keys_are_the_keys():
    assert set(DOCUMENTATION) == set(defaults)
    assert all(isinstance(doc, str) and len(doc) > 20 for doc in DOCUMENTATION.values())
    # every key the package reads is in the table, and every entry is read somewhere
    used = set()
    for path in SOURCE.rglob("*.py"):
        text = path.read_text("utf-8")
        used |= set(re.findall(r"defaults\[\s*[\"']([\w.]+)[\"']\s*\]", text))
        used |= set(re.findall(r"default_field\(\s*[\"']([\w.]+)[\"']\s*\)", text))
    assert used == set(defaults)


def test_the_values_are_the_papers():
    # the paper's setting (Section 5): 2 kHz, 18-bit converters over +-3.8 V, +-152.4 mm
    assert defaults["ffgen.fs"] == 2000.0
    assert defaults["converter.bits"] == 18 and defaults["converter.range_v"] == 3.8
    assert defaults["converter.stroke_m"] == 0.1524


def test_set_reset_and_unknown_keys():
    set_defaults({"ffgen.fs": 4096.0}, converter__bits=16)
    assert defaults["ffgen.fs"] == 4096.0 and defaults["converter.bits"] == 16
    with pytest.raises(KeyError, match="unknown default 'ffgen.fss'"):
        set_defaults({"ffgen.fs": 1000.0, "ffgen.fss": 1.0})
    assert defaults["ffgen.fs"] == 4096.0  # nothing changed by the refused call
    reset_defaults()
    assert defaults["ffgen.fs"] == 2000.0 and defaults["converter.bits"] == 18
    with pytest.raises(ValueError), use_defaults({"ffgen.fs": 8.0}):
        raise ValueError("the block fails")
    assert defaults["ffgen.fs"] == 2000.0  # restored all the same


def test_the_sampling_rate_is_read_when_called():
    plant = Plant.builtin("avgA")
    with use_defaults({"ffgen.fs": 4000.0}):
        ff = design(plant)
        assert ff.fs == 4000.0 and ff.b == design(plant, fs=4000.0).b
        assert DesignSpec(plant=plant).fs == 4000.0
        assert TableSettings().fs == 4000.0
        assert len(blwn((0, 5), 1e-3, 2.0, seed=0)) == 8000
        assert fit(Plant.builtin("fig5"), taps=3).fs == 4000.0
        # the fit band is 50 Hz at the table's rate, scaled with fs
        assert default_band(4000.0) == (0.0, 50.0) and default_band(2000.0) == (0.0, 25.0)
    assert design(plant).fs == 2000.0 and default_band(2000.0) == (0.0, 50.0)


def test_the_reference_is_read_when_called():
    with use_defaults({"reference.seconds": 2.0, "reference.rms_m": 1e-3}):
        x = blwn(fs=1000.0)
    assert len(x) == 2000 and np.sqrt(np.mean(x**2)) == pytest.approx(1e-3, rel=1e-12)
    with (
        use_defaults({"reference.band_hz": (0.0, 400.0)}),
        pytest.raises(EvaluationError, match="Nyquist"),
    ):
        blwn(fs=500.0)  # a 400 Hz band is above Nyquist at 500 Hz: the table's band is used
    assert len(blwn(fs=100.0)) == 6000  # 60 s


def test_the_command_line_reads_the_table(capsys):
    with use_defaults({"ffgen.fs": 4000.0}):
        assert main(["design", "avgA", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["fs"] == 4000.0


def test_the_converter_and_tolerances_are_read_when_made():
    with use_defaults(
        {
            "converter.bits": 16,
            "converter.range_v": 10.0,
            "noise.band_hz": (0.0, 5.0),
            "precision.double_bound": 1e-9,
        }
    ):
        o = PrecisionOptions()
        assert (o.input_bits, o.output_bits) == (16, 16)
        assert (o.input_range_v, o.output_range_v) == (10.0, 10.0)
        assert o.metres_per_volt == 0.1524 / 10.0
        assert o.band_hz == (0.0, 5.0) and o.double_bound == 1e-9
        c = Converter()
        assert (c.bits, c.full_scale, c.interval) == (16, 10.0, 2.0**-16)
    assert PrecisionOptions().input_bits == 18 and Converter().interval == 2.0**-18


def test_the_evaluation_band_is_read_when_called():
    ff = design("avgA")
    with use_defaults({"evaluation.band_hz": 20.0}):
        assert ff.max_errors()["band_hz"] == 20.0
        assert frequency_grid()[-1] == 20.0
        sources = design_sources(Plant.builtin("avgA"), 2000.0, given=1)
        assert sources.max_errors() == sources.max_errors(20.0)
        assert sources.max_errors()["band_hz"] == 20.0
    assert ff.max_errors()["band_hz"] == 50.0
    np.testing.assert_array_equal(frequency_grid(), np.linspace(0.1, 50.0, 500))


def test_the_rths_kernel_is_compiled_with_the_tables_converter():
    # kernel.c keeps its own #defines (C); they must be the table's converter
    text = (SOURCE / "rths" / "kernel.c").read_text("utf-8")
    full = float(re.search(r"#define RTHS_FULL_SCALE ([\d.]+)", text).group(1))
    steps = float(re.search(r"#define RTHS_STEPS_PER_UNIT ([\d.]+)", text).group(1))
    assert full == defaults["converter.range_v"]
    assert steps == 2.0 ** defaults["converter.bits"]
    from ffgen.rths.loop import FULL_SCALE, STEPS_PER_UNIT

    assert (FULL_SCALE, STEPS_PER_UNIT) == (full, steps)
