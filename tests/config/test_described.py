"""The design file decides the controller (ffgen.config.described): for every combination of
tables, ``ffgen design`` and ``ffgen generate`` name and describe the same controller, and a
library user gets the same one from :func:`ffgen.config.described.load_controller`."""

import importlib.util
import json

import numpy as np
import pytest
from scipy.signal import lfilter

from ffgen.cli import main
from ffgen.config.described import fit_arguments, load_controller
from ffgen.config.designfile import load_design_file
from ffgen.config.report_table import report_setup
from ffgen.config.schema import FitTable
from ffgen.derive.plant import Plant
from ffgen.errors import DesignError, FitError
from ffgen.fit import fit

# file text -> the name the documented priority gives (--name, [codegen] name, [fit] name for
# a fit, top-level name, the design's default), written out by hand
CASES = {
    "plain": ('plant = "avgA"\n', "ff_avgA_bdm2"),
    "fit_fir": ('plant = "avgA"\n[fit]\ntaps = 5\n', "ff_avgA_fir5"),
    "fit_iir": ('plant = "avgA"\n[fit]\niir = [2, 1]\n', "ff_avgA_iir2x1"),
    "lowpass": (
        'plant = "avgA"\nmethod = "lowpass"\n[lowpass]\norder = 3\ncutoff_hz = 100.0\n',
        "ff_avgA_lowpass",
    ),
    "sources": ('plant = "avgA"\ngiven = 2\nlead = "1/2"\n', "ff_avgA_bdm2_src2"),
    "codegen": (
        'plant = "avgA"\nname = "top"\naccuracy = 3\n'
        '[codegen]\nname = "lab_ff"\ninput_bits = 16\nfloat_bound = 1e-3\n',
        "lab_ff",
    ),
    "fit_names": (
        'name = "top"\nfs = 4000.0\nplant = "avgA"\n[fit]\ntaps = 4\nname = "fitted"\n'
        "[codegen]\noutput_bits = 16\n",
        "fitted",
    ),
    "top_name_fit": ('name = "top"\nplant = "fig5"\n[fit]\ntaps = 4\nband = [0, 40]\n', "top"),
}


def cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


def load_module(path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def parts_of(data):
    """(b, a) per input of design's JSON: one pair on x, or one per input of sources."""
    if "parts" in data:
        return [(p["b"], p["a"]) for p in data["parts"]]
    return [(data["b"], data["a"])]


@pytest.mark.parametrize("case", sorted(CASES))
def test_design_and_generate_describe_the_same_controller(capsys, tmp_path, case):
    text, name = CASES[case]
    path = tmp_path / "d.toml"
    path.write_text(text)
    designed = cli(capsys, "design", str(path), "--format", "json")
    out = tmp_path / "out"
    generated = cli(
        capsys, "generate", str(path), "--target", "python", "--out", str(out), "--format", "json"
    )
    assert designed["name"] == generated["name"] == name
    module = load_module(out / f"{name}.py")
    parts = parts_of(designed)
    if len(parts) == 1:
        assert list(module.B) == parts[0][0] and list(module.A) == parts[0][1]
    else:
        assert [list(b) for b in module.B] == [b for b, _ in parts]
        assert [list(a) for a in module.A] == [a for _, a in parts]
    assert module.FS == designed["fs"]
    # the emitted filter is the described one: scipy's lfilter on the design's taps
    rng = np.random.default_rng(7)
    inputs = [rng.normal(size=300) * 1e-3 for _ in parts]
    want = sum(lfilter(b, a, x) for (b, a), x in zip(parts, inputs))
    got = module.Controller().filter(*[list(x) for x in inputs])
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12 * np.max(np.abs(want)))
    # a library user gets the same controller from the loader
    ctrl = load_controller(path).controller
    assert ctrl.name == name and [list(p.b) for p in ctrl.parts] == [b for b, _ in parts]
    # the precision report design prints assumes what generate's assumes
    if "precision" in designed:
        mine, theirs = designed["precision"], generated["precision_report"]
        assert mine.get("noise") == theirs.get("noise")


def test_the_codegen_noise_options_reach_design(capsys, tmp_path):
    path = tmp_path / "d.toml"
    path.write_text(CASES["codegen"][0])
    code = main(["design", str(path)])
    text = capsys.readouterr().out
    assert code == 0
    # [codegen] input_bits = 16 is a noise option: the report predicts the noise of 16 bits
    assert "16-bit" in text or "16 bit" in text
    assert load_controller(path).options.input_bits == 16


def test_the_command_line_name_wins(capsys, tmp_path):
    path = tmp_path / "d.toml"
    path.write_text(CASES["fit_names"][0])
    designed = cli(capsys, "design", str(path), "--name", "cli_name", "--format", "json")
    generated = cli(
        capsys, "generate", str(path), "--name", "cli_name", "--out", str(tmp_path / "o"),
        "--format", "json",
    )  # fmt: skip
    assert designed["name"] == generated["name"] == "cli_name"


def test_table_track_and_report_use_the_fit(capsys, tmp_path):
    path = tmp_path / "d.toml"
    path.write_text(CASES["fit_fir"][0])
    reference = load_controller(path).controller
    table = cli(capsys, "table", str(path), "--format", "json")
    assert table["name"] == "ff_avgA_fir5" and table["method"] == reference.method
    assert [
        row["value"] for row in table["coefficients"] if row["coefficient"].startswith("b")
    ] == list(reference.b)
    track = cli(capsys, "track", str(path), "--blwn", "0-5,0.000254,2,0", "--format", "json")
    assert track["design"] == "ff_avgA_fir5" and track["method"] == reference.method
    setup = report_setup(load_design_file(path))
    assert setup.design.name == "ff_avgA_fir5" and setup.design.b == reference.b


def test_fit_arguments_for_library_users(tmp_path):
    path = tmp_path / "d.toml"
    path.write_text('plant = "fig5"\n[fit]\ntaps = 5\ndelay_s = 0.001\nband = [0, 40]\n')
    described = load_controller(path)
    # delay_s of the file is fit()'s delay, in seconds
    assert described.fit == {"taps": 5, "delay": 0.001, "band": [0.0, 40.0]}
    ctrl = fit(Plant.builtin("fig5"), 2000.0, taps=5, delay=0.001, band=(0.0, 40.0))
    np.testing.assert_allclose(described.controller.b, ctrl.b, rtol=1e-12)
    # an override's shape replaces the file's; the other keys stay
    over = load_controller(path, fit={"iir": [2, 1]})
    assert over.fit == {"iir": (2, 1), "delay": 0.001, "band": [0.0, 40.0]}
    assert fit_arguments(FitTable(taps=3), {"plants": ["2.5A"]})["plants"][0].name == "2.5A"
    with pytest.raises(FitError, match="--taps"):
        fit_arguments(FitTable(band=[0.0, 40.0]))


def test_refusals():
    with pytest.raises(TypeError, match="unknown design option 'acuracy'"):
        load_controller("avgA", design={"acuracy": 3})
    with pytest.raises(TypeError, match="unknown fit option"):
        load_controller("avgA", fit={"tap": 3})
    with pytest.raises(DesignError, match="given and lead"):
        load_controller("avgA", design={"given": 1}, fit={"taps": 5})


def test_a_model_is_a_design_with_the_defaults():
    described = load_controller("avgA", design={"accuracy": 3, "fs": None})
    assert described.kind == "design" and described.fit is None
    assert described.controller.name == "ff_avgA_bdm3" and described.controller.fs == 2000.0
    assert load_controller("avgA", design={"given": 1}).kind == "sources"
