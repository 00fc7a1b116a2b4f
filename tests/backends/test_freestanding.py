"""Every emitted C unit needs no C library whatever the compiler makes of it: optimisers turn
runs of stores of one constant into memset calls (clang for PowerPC at -O1, gcc at -O3), so
the objects of every unit at -O1..-O3 must have no undefined symbol, and the PowerPC objects
must link with -nostdlib into a program that runs under qemu."""

import subprocess
from pathlib import Path

import pytest

import ffgen
from ffgen.backends import adaptive as adaptive_backend
from ffgen.backends import c as c_backend
from ffgen.backends.lqg import render as render_lqg
from ffgen.backends.lqg import render_ffl
from ffgen.backends.update_generated import expected_tree
from ffgen.designers.adaptive import design_adaptive
from ffgen.designers.lqg import design_lqg

FS = 2000.0
OPTIMISATIONS = ("-O1", "-O2", "-O3")
# (label, compiler, its flags): the DS1103's PowerPC 750 by clang and by gcc, and the host gcc
COMPILERS = [
    ("clang-ppc", "clang", ["--target=powerpc-linux-gnu", "-mcpu=750"]),
    ("gcc-ppc", "powerpc-linux-gnu-gcc", ["-mcpu=750"]),
    ("gcc", "gcc", []),
]
EXIT_CODE = 42  # what the -nostdlib program returns once every unit's init and reset ran


def run(cmd, **kw):
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stdout}\n{res.stderr}"
    return res


@pytest.fixture(scope="module")
def units(tmp_path_factory):
    """Every C unit ffgen emits in one folder: generated/ (the paper designs, the IIR and FIR
    examples, derivative sources, float, difference form, the bank, the adaptive law), the RLS
    adaptive law, an LQG compensator in double and float, and a feedforward + LQG unit.
    Returns the folder and the unit names (one ``<name>.c`` each)."""
    folder = tmp_path_factory.mktemp("units")
    files = {}
    for path, text in expected_tree().items():
        name = Path(path).name
        if name.endswith((".c", ".h")) and not name.endswith(("_mex.c", "_sfun.c")):
            files[name] = text
    rls = design_adaptive("avgA", FS, law="rls", name="free_avgA_rls")
    files.update(adaptive_backend.render(rls, ["c"]))
    files.update(render_lqg(design_lqg("avgA", FS), "free_lqg"))
    files.update(render_lqg(design_lqg("avgA", FS), "free_lqg_float", precision="float"))
    ff = ffgen.design("avgA", fs=FS, name="free_ff")
    feedback = design_lqg("avgA", FS, name="free_ff_lqg")
    files.update(c_backend.render(ff))
    files.update(render_lqg(feedback))
    files.update(render_ffl(ff, feedback))
    for name, text in files.items():
        (folder / name).write_text(text)
    names = sorted(Path(name).stem for name in files if name.endswith(".c"))
    assert {"ff_avgA_adaptive", "ff_paper_bank", "free_avgA_rls", "free_ff_ffl"} <= set(names)
    return folder, names


@pytest.mark.parametrize("opt", OPTIMISATIONS)
@pytest.mark.parametrize("label, compiler, flags", COMPILERS, ids=[c[0] for c in COMPILERS])
def test_objects_have_no_undefined_symbol(tool, units, label, compiler, flags, opt, tmp_path):
    """No memset, memcpy or anything else left to a library, at every optimisation level:
    every undefined symbol is defined by another unit."""
    cc, nm = tool(compiler), tool("nm")
    folder, names = units
    run([cc, *flags, opt, "-std=c99", "-c", *[folder / f"{n}.c" for n in names]], cwd=tmp_path)
    defined, undefined = set(), {}
    for name in names:
        obj = tmp_path / f"{name}.o"
        defined |= set(run([nm, "--defined-only", "-g", "-j", obj]).stdout.split())
        symbols = [s for s in run([nm, "-u", obj]).stdout.split() if s != "U"]
        if symbols:
            undefined[name] = symbols
    # the feedforward + LQG unit calls its two parts, defined by their own units
    undefined = {n: [s for s in u if s not in defined] for n, u in undefined.items()}
    undefined = {n: u for n, u in undefined.items() if u}
    assert undefined == {}, f"{label} {opt} leaves undefined symbols: {undefined}"


def _driver(names, folder) -> str:
    """A program with no C library: ``_start`` calls every unit's init and reset (the functions
    optimisers turn into memset calls), then exits through the Linux system call."""
    lines = [f'#include "{n}.h"' for n in names]
    lines += [
        "",
        "static void leave(int code)",
        "{",
        '    register int number __asm__("r0") = 1; /* exit */',
        '    register int status __asm__("r3") = code;',
        '    __asm__ volatile("sc" : : "r"(number), "r"(status));',
        "    for (;;) {",
        "    }",
        "}",
        "",
        "void _start(void)",
        "{",
    ]
    for n in names:
        lines.append(f"    {{ {n}_state s; {n}_init(&s); {n}_reset(&s, 0); }}")
    lines += [f"    leave({EXIT_CODE});", "}", ""]
    path = folder / "nolibc.c"
    path.write_text("\n".join(lines))
    return path


@pytest.mark.parametrize("opt", OPTIMISATIONS)
def test_powerpc_links_with_nostdlib_and_runs(tool, units, opt, tmp_path):
    """clang's PowerPC objects (where the memset calls came from) of every unit link with
    -nostdlib -static (no libc, no libgcc) and the program runs to its end under qemu-ppc."""
    clang, ppc_gcc, qemu = tool("clang"), tool("powerpc-linux-gnu-gcc"), tool("qemu-ppc")
    folder, names = units
    driver = _driver(names, tmp_path)
    run(
        [clang, "--target=powerpc-linux-gnu", "-mcpu=750", opt, "-std=c99", "-c"]
        + [folder / f"{n}.c" for n in names],
        cwd=tmp_path,
    )
    exe = tmp_path / "nolibc"
    run(
        [ppc_gcc, "-mcpu=750", "-O1", f"-I{folder}", "-nostdlib", "-static", "-c", driver]
        + ["-o", tmp_path / "nolibc.o"]
    )
    run(
        [ppc_gcc, "-nostdlib", "-static", "-o", exe, tmp_path / "nolibc.o"]
        + [tmp_path / f"{n}.o" for n in names]
    )
    res = subprocess.run([qemu, "-cpu", "750gx", str(exe)], capture_output=True, timeout=60)
    assert res.returncode == EXIT_CODE, res
