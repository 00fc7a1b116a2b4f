"""The design-file schema and its strict loader (ffgen.config)."""

import dataclasses
import json
import subprocess
import sys

import pytest

from ffgen.config.designfile import MAX_DESIGN_FILE_BYTES, load_design_file
from ffgen.config.loader import load_table
from ffgen.config.schema import DesignTable, FitTable, PlantTable
from ffgen.errors import DesignFileError

PLANT = '[plant]\nmodel = "avgA"\n'


def write(tmp_path, text, name="d.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def refused(tmp_path, text, *needles):
    path = write(tmp_path, text)
    with pytest.raises(DesignFileError) as exc:
        load_design_file(path)
    message = str(exc.value)
    assert str(path) in message and "\n" not in message
    for needle in needles:
        assert needle in message
    return message


# -- the three bugs of the hand-written schemas --------------------------------------------
def test_string_false_is_not_a_bool(tmp_path):
    refused(tmp_path, 'zpetc = "false"\n' + PLANT, "zpetc", "true or false", "'false'")


@pytest.mark.parametrize(
    "text, key, suggestion",
    [
        ('methdo = "cdm"\n' + PLANT, "methdo", "method"),
        ('discretisation = "matched"\n' + PLANT, "discretisation", "discretization"),
        ('[plant]\nmodel = "avgA"\nmodle = "2.5A"\n', "modle", "model"),
        (PLANT + '[codegen]\ntargts = "c"\n', "targts", "targets"),
        (PLANT + '[track]\npulse = { plant = "0.0A", hzz = 1.0 }\n', "hzz", "hz"),
        (PLANT + "[report]\nlqg = { qq = 1.0 }\n", "qq", "q"),
    ],
)
def test_misspelt_keys_are_refused_with_a_suggestion(tmp_path, text, key, suggestion):
    message = refused(tmp_path, text, f"unknown key {key!r}", f"did you mean {suggestion!r}")
    assert "known keys:" in message


def test_name_must_be_a_string(tmp_path):
    refused(tmp_path, "name = 5\n" + PLANT, "name must be a string", "got 5")


# -- no coercion, named places -------------------------------------------------------------
@pytest.mark.parametrize(
    "text, needles",
    [
        ('fs = "2000"\n' + PLANT, ("fs must be a number",)),
        ("fs = true\n" + PLANT, ("fs must be a number",)),
        ("fs = nan\n" + PLANT, ("fs must be finite",)),
        ("accuracy = 2.0\n" + PLANT, ("accuracy must be an integer",)),
        ('method = "BDM"\n' + PLANT, ("method must be one of 'bdm', 'cdm', 'lowpass', 'proper'",)),
        ('[plant]\nnum = [1.6e7]\nden = [1, "402.1"]\n', ("[plant] den[1] must be a number",)),
        (PLANT + "[fit]\niir = [2, 2.5]\n", ("[fit] iir[1] must be an integer",)),
        (PLANT + "[codegen]\ntargets = 3\n", ("[codegen] targets must be a string or a list",)),
        (PLANT + '[track]\nblwn = { rms = "1mm" }\n', ("[track.blwn] rms must be a number",)),
        (PLANT + "[track]\npulse = { hz = 1.0 }\n", ("[track.pulse]: missing key 'plant'",)),
        ("codegen = 1\n" + PLANT, ("[codegen] must be a table",)),
        ("[plant]\nphysical = { K_p = 1.0 }\n", ("[plant.physical]: missing key 'K_q'",)),
    ],
)
def test_wrong_types_are_refused(tmp_path, text, needles):
    refused(tmp_path, text, *needles)


def test_an_int_is_a_float_but_nothing_else_is_coerced(tmp_path):
    spec = load_design_file(write(tmp_path, "fs = 1000\nprewarp_hz = 5\n" + PLANT))
    assert spec.fs == 1000.0 and isinstance(spec.fs, float) and spec.prewarp_hz == 5.0


def test_every_table_loads_typed(tmp_path):
    (tmp_path / "ref.npy").write_bytes(b"")
    spec = load_design_file(
        write(
            tmp_path,
            (
                'name = "lab"\nfs = 2000.0\nmethod = "bdm"\naccuracy = 3\n'
                + PLANT
                + '[codegen]\ntargets = ["c", "python"]\nout = "gen"\ninput_bits = 16\n'
                + '[fit]\ntaps = 5\nband = [0.0, 40.0]\nfrf = "m.csv"\n'
                + '[track]\nreference = "ref.npy"\nblwn = { band = 5.0, seed = 3 }\n'
                + 'pulse = { plant = "0.0A" }\n'
                + '[report]\nplants = ["2.5A", "0.0A"]\nlqg = { q = 2.0 }\n'
            ),
        )
    )
    assert (spec.name, spec.accuracy) == ("lab", 3)
    assert spec.codegen.targets == ["c", "python"] and spec.codegen.input_bits == 16
    # file names are relative to the design file's folder
    assert spec.codegen.out == str(tmp_path / "gen")
    assert spec.fit.frf == str(tmp_path / "m.csv") and spec.fit.band == [0.0, 40.0]
    assert spec.track.reference == str(tmp_path / "ref.npy")
    assert spec.track.blwn.band == 5.0 and spec.track.blwn.seed == 3
    assert (spec.track.pulse.plant, spec.track.pulse.hz, spec.track.pulse.duty) == (
        "0.0A",
        0.5,
        0.5,
    )
    assert spec.report.lqg.q == 2.0 and spec.report.lqg.r is None


def test_plant_forms(tmp_path):
    coeffs = load_design_file(write(tmp_path, "[plant]\nnum = [2]\nden = [1, 3]\n"))
    zpk = load_design_file(write(tmp_path, "[plant]\nzeros = []\npoles = [-3.0]\ngain = 2\n"))
    text = load_design_file(write(tmp_path, 'plant = "2/(s+3)"\n'))
    for spec in (coeffs, zpk, text):
        assert [float(c) for c in spec.plant.num] == [2.0]
        assert [float(c) for c in spec.plant.den] == [1.0, 3.0]
    refused(tmp_path, '[plant]\nmodel = "avgA"\nnum = [1]\n', "exactly one of")
    refused(tmp_path, "[plant]\n", "exactly one of", "found: none")


def test_plant_file_reference_is_checked_too(tmp_path):
    plant = write(tmp_path, "[plant]\nnum = [2]\ndenn = [1, 3]\n", "plant.toml")
    path = write(tmp_path, '[plant]\nfile = "plant.toml"\n')
    with pytest.raises(DesignFileError, match="unknown key 'denn'") as exc:
        load_design_file(path)
    assert str(exc.value).startswith(f"{plant}: [plant]")  # the file that is wrong


def test_unreadable_design_files(tmp_path):
    refused(tmp_path, "fs = [\n", "not valid TOML")
    binary = tmp_path / "b.toml"
    binary.write_bytes(b"\xff\xfe\x00fs = 1\n")
    with pytest.raises(DesignFileError, match="not UTF-8"):
        load_design_file(binary)
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (MAX_DESIGN_FILE_BYTES + 1))
    with pytest.raises(DesignFileError, match="MiB"):
        load_design_file(big)
    with pytest.raises(DesignFileError, match="is a folder"):
        load_design_file(tmp_path)


def test_device_files_are_refused_unread(tmp_path):
    with pytest.raises(DesignFileError, match="not a regular file"):
        load_design_file("/dev/zero")
    write(tmp_path, '[plant]\nfile = "/dev/zero"\n')
    with pytest.raises(DesignFileError, match="not a regular file"):
        load_design_file(tmp_path / "d.toml")


def test_schema_covers_every_field_it_loads():
    """Each table class loads from the dict of its own fields (no hidden key lists)."""
    sample = {
        "taps": 5,
        "iir": [2, 2],
        "band": [0.0, 1.0],
        "grid": 10,
        "objective": "ls",
        "delay_s": 0.0,
        "zoh": True,
        "frf": "x.csv",
        "plants": ["a"],
        "rho": 0.9,
        "noise_gain_max": 1.0,
        "dc": False,
        "name": "n",
    }
    assert set(sample) == {f.name for f in dataclasses.fields(FitTable)}
    table = load_table(FitTable, sample, "/d/x.toml", "fit")
    assert table.frf == "/d/x.csv" and table.zoh is True
    assert load_table(PlantTable, {"model": "avgA"}, "x.toml", "plant").model == "avgA"
    with pytest.raises(DesignFileError, match="missing key 'plant'"):
        load_table(DesignTable, {}, "x.toml")


def test_cli_reports_one_line_and_exit_2(tmp_path):
    path = write(tmp_path, 'zpetc = "false"\n' + PLANT)
    out = subprocess.run(
        [sys.executable, "-m", "ffgen", "design", str(path)], capture_output=True, text=True
    )
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and "zpetc" in out.stderr


def test_codegen_bank_table_generates_one_unit(tmp_path):
    path = write(
        tmp_path,
        "fs = 2000.0\n" + PLANT + '[codegen]\nname = "lab_bank"\n'
        'bank = ["slow=0.0A", "fast=2.5A"]\nrealization = "difference"\nout = "gen"\n',
    )
    spec = load_design_file(path)
    assert spec.codegen.bank == ["slow=0.0A", "fast=2.5A"]
    assert spec.codegen.realization == "difference"
    out = subprocess.run(
        [sys.executable, "-m", "ffgen", "generate", str(path), "--format", "json"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["designs"] == {"slow": "ff_0p0A_bdm2", "fast": "ff_2p5A_bdm2"}
    assert data["realization"] == "difference"
    header = (tmp_path / "gen" / "lab_bank.h").read_text()
    assert "lab_bank_select" in header
    refused(tmp_path, PLANT + '[codegen]\nrealization = "expanded"\n', "realization must be one of")
