"""The committed generated/ folder, the ``generate`` API and the ``ffgen generate`` command:
golden bytes, atomic all-or-nothing writes, and one-line exit-2 refusals of bad input."""

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import ffgen
from ffgen.backends import TARGETS, generate, resolve_targets
from ffgen.backends.update_generated import BANK, EXTRAS, differences, expected_tree, update
from ffgen.cli import main
from ffgen.derive.naming import check_name
from ffgen.errors import CodegenError
from ffgen.files.atomic import write_files

GENERATED = Path(__file__).resolve().parents[2] / "generated"

OPTIMISER_OUTPUT = {"ff_avgA_iir3x2"}
"""Folders whose numbers an iterative solver (CasADi + Ipopt) found: their last digits depend
on the library versions (2e-10 apart between two fresh installs), so their numbers are
compared within :data:`OPTIMISER_RTOL`; every closed-form golden stays byte-exact."""
OPTIMISER_RTOL = 1e-6
NUMBER = re.compile(rb"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def same_within(fresh: bytes, committed: bytes, rtol: float) -> bool:
    """The same text with every number within ``rtol`` (relative, or absolute near 0)."""
    if NUMBER.split(fresh) != NUMBER.split(committed):
        return False
    pairs = zip(NUMBER.findall(fresh), NUMBER.findall(committed))
    return all(math.isclose(float(a), float(b), rel_tol=rtol, abs_tol=rtol) for a, b in pairs)


def test_same_within_tells_close_numbers_from_changed_text():
    text = b"b[0] = 1537.6881635037928; /* 3 taps */"
    assert same_within(text, b"b[0] = 1537.6881635041; /* 3 taps */", 1e-6)
    assert not same_within(text, b"b[0] = 1537.70; /* 3 taps */", 1e-6)
    assert not same_within(text, b"b[0] = 1537.6881635037928; /* 4 taps */", 1e-6)
    assert not same_within(text, b"b[1] = 1537.6881635037928; /* 3 taps */", 1e-6)


# -- generated/ ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tree():
    return expected_tree()


def test_generated_folder_is_up_to_date(tree, tmp_path):
    """Regenerate into a temporary folder and compare bytes with the committed generated/.
    Update with: python -m ffgen.backends.update_generated"""
    update(tmp_path, tree)
    fresh = {
        str(p.relative_to(tmp_path)): p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()
    }
    committed = {
        str(p.relative_to(GENERATED)): p.read_bytes() for p in GENERATED.rglob("*") if p.is_file()
    }
    assert sorted(fresh) == sorted(committed)
    for rel in fresh:
        if rel.split("/")[0] in OPTIMISER_OUTPUT:
            assert same_within(fresh[rel], committed[rel], OPTIMISER_RTOL), (
                f"generated/{rel} is out of date"
            )
        else:
            assert fresh[rel] == committed[rel], f"generated/{rel} is out of date"
    stale = [
        rel for rel in differences(GENERATED, tree) if rel.split("/")[0] not in OPTIMISER_OUTPUT
    ]
    assert stale == []


def test_generated_covers_paper_designs_and_every_available_target(tree):
    folders = {rel.split("/")[0] for rel in tree if "/" in rel}
    paper = {f"ff_{p}_{m}" for p in ("0p0A", "2p5A", "avgA") for m in ("cdm", "bdm2")}
    assert folders == paper | set(EXTRAS) | {BANK[0]}
    targets = list(TARGETS)
    assert "c" in targets and "python" in targets
    for folder in folders - {BANK[0]}:
        names = {rel.split("/")[1] for rel in tree if rel.startswith(folder + "/")}
        assert {f"{folder}.h", f"{folder}.c", f"{folder}.py"} <= names
    print("targets in generated/:", ", ".join(targets))


def test_update_check_reports_stale_file(tree, tmp_path):
    update(tmp_path, tree)
    stale = tmp_path / "ff_avgA_bdm2" / "ff_avgA_bdm2.c"
    stale.write_text(stale.read_text() + "/* edited */\n")
    (tmp_path / "ff_avgA_cdm" / "old_file.c").write_text("x")
    assert differences(tmp_path, tree) == ["ff_avgA_bdm2/ff_avgA_bdm2.c", "ff_avgA_cdm/old_file.c"]
    update(tmp_path, tree)
    assert differences(tmp_path, tree) == []


# -- names and targets -------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["ff_avgA_bdm2", "x", "A1_b2"])
def test_good_names(name):
    assert check_name(name) == name


@pytest.mark.parametrize(
    "name",
    [
        "",
        "1abc",
        "a b",
        "a-b",
        "é",
        "for",
        "volatile",
        "inline",
        "_Complex",
        "_x",
        "class",
        "x" * 49,
        None,
    ],
)
def test_bad_names(name):
    with pytest.raises(CodegenError):
        check_name(name)


def test_targets_resolved_in_order_with_c_implied():
    assert resolve_targets("python") == ["python"]
    assert resolve_targets("mex,python") == ["c", "python", "mex"]
    assert resolve_targets(["sfunction"]) == ["c", "sfunction"]
    assert list(TARGETS) == ["c", "sfunction", "python", "mex", "fmu"]
    for bad in ("", "c,", "java", ["c", "rust"]):
        with pytest.raises(CodegenError):
            resolve_targets(bad)


# -- the writer ----------------------------------------------------------------------------------


def test_writer_refuses_differing_file_and_writes_nothing(tmp_path):
    (tmp_path / "b.txt").write_text("old")
    with pytest.raises(CodegenError, match="differs"):
        write_files(tmp_path, {"a.txt": "new a", "b.txt": "new b"})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.txt"]
    assert (tmp_path / "b.txt").read_text() == "old"
    result = write_files(tmp_path, {"a.txt": "new a", "b.txt": "new b"}, force=True)
    assert [p.name for p in result.written] == ["a.txt", "b.txt"]
    again = write_files(tmp_path, {"a.txt": "new a", "b.txt": "new b"})
    assert again.written == () and len(again.unchanged) == 2
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_writer_creates_folder_and_rejects_paths(tmp_path):
    write_files(tmp_path / "a" / "b", {"x.c": "int x;\n"})
    assert (tmp_path / "a" / "b" / "x.c").read_text() == "int x;\n"
    with pytest.raises(CodegenError):
        write_files(tmp_path, {"../escape.c": "x"})
    (tmp_path / "file").write_text("")
    with pytest.raises(CodegenError, match="not a folder"):
        write_files(tmp_path / "file", {"x.c": "x"})


def test_writer_unwritable_folder(tmp_path, monkeypatch):
    """Permission bits do not stop root (CI), so the access check is simulated."""
    folder = tmp_path / "ro"
    folder.mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if Path(p) == folder else real(p, mode))
    with pytest.raises(CodegenError, match="not writable"):
        write_files(folder, {"x.c": "x"})
    with pytest.raises(CodegenError, match="cannot be created"):
        write_files(folder / "sub", {"x.c": "x"})
    assert list(folder.iterdir()) == []


def test_writer_rolls_back_on_os_error(tmp_path, monkeypatch):
    (tmp_path / "a.txt").write_text("old a")
    real = os.replace
    calls = []

    def failing(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", failing)
    with pytest.raises(CodegenError, match="No space left"):
        write_files(tmp_path, {"a.txt": "new a", "b.txt": "new b"}, force=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]
    assert (tmp_path / "a.txt").read_text() == "old a"


# -- generate() -----------------------------------------------------------------------------------


def test_generate_api(tmp_path):
    ff = ffgen.design("avgA", fs=2000)
    paths = generate(ff, ["python"], tmp_path)
    assert [p.name for p in paths] == ["ff_avgA_bdm2.py"]
    with pytest.raises(CodegenError, match="float refused"):
        generate(ff, ["c"], tmp_path / "f", precision="float")
    assert not (tmp_path / "f").exists()
    paths = generate(ff, ["c"], tmp_path / "f", precision="float", force_float=True)
    assert "typedef float" in (tmp_path / "f" / "ff_avgA_bdm2.h").read_text()
    with pytest.raises(CodegenError):
        generate(ff.with_name("static"), ["c"], tmp_path / "g")
    with pytest.raises(CodegenError):
        generate(ff, ["c"], tmp_path / "g", precision="half")
    assert not (tmp_path / "g").exists()


# -- ffgen generate ---------------------------------------------------------------------------------


def cli(args, capsys):
    status = main(args)
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_generates_all_available_targets(tmp_path, capsys):
    targets = ",".join(TARGETS)
    status, out, err = cli(
        ["generate", "avgA", "--target", targets, "--out", str(tmp_path)], capsys
    )
    assert status == 0, err
    assert (tmp_path / "ff_avgA_bdm2.c").is_file() and (tmp_path / "ff_avgA_bdm2.py").is_file()
    # success is quiet: one line; the report with --report
    assert out.count("\n") == 1 and out.startswith("ff_avgA_bdm2: wrote ")
    status, out, err = cli(
        ["generate", "avgA", "--target", targets, "--out", str(tmp_path), "--report"], capsys
    )
    assert status == 0, err
    assert "Precision report" in out and "cancellation ratio" in out
    status, out, err = cli(
        [
            "generate",
            "avgA",
            "--method",
            "cdm",
            "--target",
            "c",
            "--name",
            "my_ff",
            "--out",
            str(tmp_path),
            "--format",
            "json",
        ],
        capsys,
    )
    data = json.loads(out)
    assert status == 0 and data["name"] == "my_ff" and data["targets"] == ["c"]
    assert data["precision_report"]["cancellation_ratio"] > 1e3
    assert sorted(Path(p).name for p in data["written"]) == ["my_ff.c", "my_ff.h", "my_ff.mk"]


@pytest.mark.parametrize(
    "extra,message",
    [
        (["--name", "2bad"], "not a C identifier"),
        (["--name", "while"], "C keyword"),
        (["--target", "c,fortran"], "unknown target"),
        (["--precision", "float"], "float refused"),
    ],
)
def test_cli_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, extra, message):
    out_dir = tmp_path / "out"
    status, out, err = cli(["generate", "avgA", "--out", str(out_dir), *extra], capsys)
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not out_dir.exists()


def test_cli_refuses_differing_file_without_force(tmp_path, capsys):
    assert cli(["generate", "avgA", "--out", str(tmp_path)], capsys)[0] == 0
    header = tmp_path / "ff_avgA_bdm2.h"
    header.write_text("/* hand edit */\n")
    status, _, err = cli(
        ["generate", "avgA", "--target", "c,python", "--out", str(tmp_path)], capsys
    )
    assert status == 2 and "differs" in err and len(err.strip().splitlines()) == 1
    assert header.read_text() == "/* hand edit */\n" and not (tmp_path / "ff_avgA_bdm2.py").exists()
    assert (
        cli(
            ["generate", "avgA", "--target", "c,python", "--out", str(tmp_path), "--force"], capsys
        )[0]
        == 0
    )
    assert "do not edit" in header.read_text()


def test_cli_unwritable_folder(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    status, _, err = cli(["generate", "avgA", "--out", str(tmp_path / "file" / "sub")], capsys)
    assert status == 2 and len(err.strip().splitlines()) == 1


def test_cli_force_float_and_precision_options(tmp_path, capsys):
    status, out, err = cli(
        [
            "generate",
            "avgA",
            "--out",
            str(tmp_path),
            "--precision",
            "float",
            "--force-float",
            "--input-bits",
            "16",
            "--metres-per-volt",
            "0.01",
            "--format",
            "json",
        ],
        capsys,
    )
    assert status == 0, err
    report = json.loads(out)["precision_report"]
    assert report["options"]["input_bits"] == 16
    assert report["lsb_m"] == pytest.approx(7.6 / 2**16 * 0.01, rel=1e-15)
    assert "typedef float" in (tmp_path / "ff_avgA_bdm2.h").read_text()


def test_cli_codegen_table_in_design_file(tmp_path, capsys):
    toml = tmp_path / "lab.toml"
    toml.write_text(
        'fs = 2000.0\nmethod = "cdm"\n[plant]\nmodel = "2.5A"\n'
        '[codegen]\nname = "lab_ff"\ntargets = ["c", "python"]\n'
        f'out = "{tmp_path / "gen"}"\nfloat_bound = 0.01\nprecision = "float"\n'
    )
    status, out, err = cli(["generate", str(toml)], capsys)
    assert status == 0, err
    assert sorted(p.name for p in (tmp_path / "gen").iterdir()) == [
        "lab_ff.c",
        "lab_ff.h",
        "lab_ff.mk",
        "lab_ff.py",
    ]
    assert "typedef float lab_ff_real;" in (tmp_path / "gen" / "lab_ff.h").read_text()
    status, _, err = cli(
        [
            "generate",
            str(toml),
            "--name",
            "cli_name",
            "--precision",
            "double",
            "--target",
            "python",
        ],
        capsys,
    )
    assert status == 0 and (tmp_path / "gen" / "cli_name.py").is_file()
    toml.write_text(toml.read_text() + "colour = 'red'\n")
    status, _, err = cli(["generate", str(toml)], capsys)
    assert status == 2 and "unknown key 'colour'" in err


def test_cli_subprocess_has_no_traceback(tmp_path):
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "ffgen",
            "generate",
            "avgA",
            "--name",
            "int",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr


def test_generated_c_compiles_clean_and_fits_100_columns(tool, tmp_path):
    """Every core of generated/ (difference form, bank and float included) compiles without a
    warning as C89 and C99 with gcc and clang, passes cppcheck, and no generated text line is
    longer than 100 columns."""
    cores = sorted(p for p in GENERATED.glob("*/*.c") if p.stem == p.parent.name)
    assert len(cores) == len({p.parent for p in GENERATED.glob("*/*.c")})
    for compiler in ("gcc", "clang"):
        cc = tool(compiler)
        for std in ("c89", "c99"):
            done = subprocess.run(
                [
                    cc,
                    f"-std={std}",
                    "-Wall",
                    "-Wextra",
                    "-Wpedantic",
                    "-Werror",
                    "-O2",
                    "-c",
                    *map(str, cores),
                ],
                cwd=tmp_path,
                capture_output=True,
                text=True,
            )
            assert done.returncode == 0, done.stderr
    done = subprocess.run(
        [
            tool("cppcheck"),
            "--error-exitcode=1",
            "--quiet",
            "--std=c89",
            "--enable=warning,style,performance,portability",
            *map(str, cores),
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    for path in GENERATED.rglob("*"):
        if path.suffix in (".c", ".h", ".py", ".m", ".mk"):
            longest = max(map(len, path.read_text().splitlines()))
            assert longest <= 100, f"{path.relative_to(GENERATED)}: {longest} columns"
