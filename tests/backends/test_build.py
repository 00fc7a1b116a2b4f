"""The build files: ``<name>.mk`` compiles every C source of its unit (the feedforward with its
LQG feedback and the combined ``_ffl``, the adaptive core, a bank), its FP_FLAGS win over any
CFLAGS (``-ffp-contract=fast`` brings fused multiply-adds back otherwise), and a build with
``-ffast-math`` or ``-Ofast`` stops at the ``#error`` of every unit."""

import re
import subprocess
from pathlib import Path

import pytest

from ffgen.cli import main

GENERATED = Path(__file__).resolve().parents[2] / "generated"
FUSED = re.compile(r"\bfn?m(add|sub)s?\b")  # PowerPC fused multiply-add / -subtract


def run(cmd, ok=True, **kw):
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if ok:
        assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stdout}\n{res.stderr}"
    return res


def c_sources(folder: Path) -> list[str]:
    """The C units of a folder (without the MATLAB wrappers, which mex builds)."""
    return sorted(p.stem for p in folder.glob("*.c") if not p.name.endswith(("_mex.c", "_sfun.c")))


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    """``{name: folder}`` of units written by ``ffgen generate``: a feedforward with --lqg, the
    adaptive law, and the committed bank."""
    root = tmp_path_factory.mktemp("units")
    out = {}
    for name, args in (
        ("ff_avgA_bdm2", ["avgA", "--target", "c", "--lqg"]),
        ("ff_avgA_adaptive", ["avgA", "--adaptive", "--target", "c"]),
    ):
        folder = root / name
        assert main(["generate", *args, "--name", name, "--out", str(folder)]) == 0
        out[name] = folder
    out["ff_paper_bank"] = GENERATED / "ff_paper_bank"
    return out


def copy_of(folder: Path, tmp_path: Path) -> Path:
    for path in folder.iterdir():
        (tmp_path / path.name).write_text(path.read_text())
    return tmp_path


@pytest.mark.parametrize("name", ["ff_avgA_bdm2", "ff_avgA_adaptive", "ff_paper_bank"])
def test_the_build_file_builds_every_source_of_the_unit(tool, folders, name, tmp_path):
    make, _, _ = tool("make"), tool("gcc"), tool("powerpc-linux-gnu-gcc")
    folder = copy_of(folders[name], tmp_path)
    units = c_sources(folder)
    if name == "ff_avgA_bdm2":
        assert units == ["ff_avgA_bdm2", "ff_avgA_bdm2_ffl", "ff_avgA_bdm2_lqg"]
    flags = "CFLAGS=-O2 -Wall -Wextra -pedantic -Werror"
    run([make, "-f", f"{name}.mk", "all", "ppc", "CC=gcc", flags], cwd=folder)
    built = sorted(p.name for p in folder.glob("*.o"))
    assert built == sorted([f"{u}.o" for u in units] + [f"{u}_ppc.o" for u in units])


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_fp_flags_win_over_fp_contract_fast(tool, folders, compiler, tmp_path):
    """With CFLAGS=-ffp-contract=fast the PowerPC objects of the .mk have no fused operation,
    while the same flags without FP_FLAGS after them bring the fused operations back."""
    make, objdump = tool("make"), tool("powerpc-linux-gnu-objdump")
    ppc_cc = tool("powerpc-linux-gnu-gcc") if compiler == "gcc" else tool("clang")
    ppc = [ppc_cc] if compiler == "gcc" else [ppc_cc, "--target=powerpc-linux-gnu"]
    folder = copy_of(folders["ff_avgA_bdm2"], tmp_path)
    units = c_sources(folder)
    fast = "-O2 -ffp-contract=fast"
    run(
        [make, "-f", "ff_avgA_bdm2.mk", "ppc", f"PPC_CC={' '.join(map(str, ppc))}"]
        + [f"CFLAGS={fast}"],
        cwd=folder,
    )
    for unit in units:
        assert not FUSED.search(run([objdump, "-d", folder / f"{unit}_ppc.o"]).stdout), unit
    # the hazard the order of the flags guards against
    bare = folder / "bare.o"
    run([*ppc, "-mcpu=750", "-std=c99", *fast.split(), "-c", folder / "ff_avgA_bdm2.c", "-o", bare])
    assert FUSED.search(run([objdump, "-d", bare]).stdout)


@pytest.mark.parametrize("flag", ["-ffast-math", "-Ofast"])
@pytest.mark.parametrize("name", ["ff_avgA_bdm2", "ff_avgA_adaptive", "ff_paper_bank"])
def test_fast_math_stops_the_build_with_the_error(tool, folders, name, flag, tmp_path):
    """Every unit with arithmetic refuses -ffast-math, through make and through a bare compiler
    call; the message says what to drop."""
    make, gcc = tool("make"), tool("gcc")
    folder = copy_of(folders[name], tmp_path)
    res = run(
        [make, "-k", "-f", f"{name}.mk", "CC=gcc", f"CFLAGS=-O2 {flag}"], ok=False, cwd=folder
    )
    assert res.returncode != 0
    for unit in c_sources(folder):
        if unit.endswith("_ffl"):
            continue  # the sum of two commands: its parts carry the check
        res = run([gcc, flag, "-c", folder / f"{unit}.c", "-o", tmp_path / "x.o"], ok=False)
        assert res.returncode != 0, unit
        assert "#error" in res.stderr and "built with -ffast-math or -Ofast" in res.stderr
