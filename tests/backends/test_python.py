"""Generated Python module: standard library only, equals scipy.signal.lfilter, and (same
evaluation order) the compiled C core bit for bit."""

import importlib.util
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.signal import lfilter

import ffgen
from ffgen import DiscreteFeedforward
from ffgen.analysis.precision import exact_taps
from ffgen.backends import c as cgen
from ffgen.backends import python as pygen
from ffgen.errors import CodegenError

DESIGNS = {
    "bdm": lambda: ffgen.design("avgA", fs=2000, method="bdm", accuracy=2),
    "cdm": lambda: ffgen.design("0.0A", fs=2000, method="cdm"),
    "iir": lambda: ffgen.design(
        "avgA",
        fs=2000,
        method="lowpass",
        lowpass_order=3,
        lowpass_cutoff_hz=100.0,
        name="ff_avgA_lp3",
    ),
    "gain": lambda: DiscreteFeedforward(
        b=(2.5,), a=(1.0,), fs=1000.0, method="fit-fir", name="gain_only"
    ),
    "pole": lambda: DiscreteFeedforward(
        b=(0.1,), a=(1.0, -0.9), fs=1000.0, method="fit-iir", name="one_pole"
    ),
}


def load(ff, folder):
    path = folder / f"{ff.name}.py"
    path.write_text(pygen.render(ff)[path.name])
    spec = importlib.util.spec_from_file_location(f"gen_{ff.name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def signal(n=20000, seed=1):
    rng = np.random.default_rng(seed)
    w = np.fft.rfft(rng.standard_normal(n))
    w[np.fft.rfftfreq(n, 1 / 2000) > 15] = 0
    x = np.fft.irfft(w, n)
    return 0.01 * x / np.std(x) * np.minimum(np.arange(n) / 2000, 1)


@pytest.mark.parametrize("key", list(DESIGNS))
def test_filter_equals_lfilter(key, tmp_path):
    ff = DESIGNS[key]()
    mod = load(ff, tmp_path)
    x = signal()
    got = mod.Controller().filter(x)
    assert isinstance(got, np.ndarray)
    ref = lfilter(ff.b, ff.a, x)
    assert np.max(np.abs(got - ref)) <= 1e-12 * np.max(np.abs(ref))
    assert mod.B == tuple(ff.b) and mod.A == tuple(ff.a) and mod.FS == ff.fs


def test_step_reset_and_block_continuation(tmp_path):
    ff = DESIGNS["iir"]()
    mod = load(ff, tmp_path)
    x = list(signal(4000))
    whole = mod.Controller().filter(x)
    assert isinstance(whole, list)
    ctrl = mod.Controller()
    parts = ctrl.filter(x[:1000]) + [ctrl.step(v) for v in x[1000:2500]] + ctrl.filter(x[2500:])
    assert parts == whole
    ctrl.init()
    assert ctrl.filter(x) == whole
    ctrl.reset(0.02)  # at rest at 0.02: the DC command at once
    dc = sum(ff.b) / sum(ff.a)
    assert ctrl.filter([0.02] * 20) == pytest.approx([dc * 0.02] * 20, rel=1e-9)


def test_standard_library_only(tmp_path):
    """Runs under `python -S` (no site-packages, hence no numpy); imports nothing but sys."""
    ff = DESIGNS["bdm"]()
    mod = load(ff, tmp_path)
    code = (
        f"import {ff.name} as m, sys\n"
        "assert 'numpy' not in sys.modules\n"
        "c = m.Controller(); c.reset(0.01)\n"
        "print(repr(c.filter([0.01, 0.0101, 0.0102])[-1]))\n"
    )
    out = subprocess.run(
        [sys.executable, "-S", "-c", code], cwd=tmp_path, capture_output=True, text=True, env={}
    )
    assert out.returncode == 0, out.stderr
    c = mod.Controller()
    c.reset(0.01)
    assert float(out.stdout) == c.filter([0.01, 0.0101, 0.0102])[-1]
    source = (tmp_path / f"{ff.name}.py").read_text()
    imports = [line for line in source.splitlines() if line.startswith(("import ", "from "))]
    assert imports == ["import sys"]


def test_doctest_in_module_runs(tmp_path):
    import doctest

    mod = load(DESIGNS["cdm"](), tmp_path)
    result = doctest.testmod(mod)
    assert result.attempted >= 3 and result.failed == 0


def test_same_bits_as_compiled_c(tool, tmp_path):
    """Same evaluation order in double: the Python module and the C core agree exactly."""
    gcc = tool("gcc")
    from pathlib import Path

    driver = Path(__file__).parents[1] / "drivers" / "driver.c"
    x = signal(20000, seed=5)
    inp = tmp_path / "x.txt"
    inp.write_text("".join(f"{float(v)!r}\n" for v in x))
    for key in ("bdm", "iir"):
        ff = DESIGNS[key]()
        for name, text in cgen.render(ff).items():
            (tmp_path / name).write_text(text)
        exe = tmp_path / f"drv_{key}"
        subprocess.run(
            [
                gcc,
                "-std=c99",
                "-O2",
                "-ffp-contract=off",
                f"-DCTRL={ff.name}",
                f'-DCTRL_HEADER="{ff.name}.h"',
                f"-I{tmp_path}",
                str(driver),
                str(tmp_path / f"{ff.name}.c"),
                "-o",
                str(exe),
            ],
            check=True,
        )
        out = subprocess.run(
            [str(exe), str(inp), "a"], capture_output=True, text=True, check=True
        ).stdout
        c_values = [float.fromhex(v) for v in out.split()]
        assert c_values == load(ff, tmp_path).Controller().filter(list(x))


@pytest.mark.parametrize("name", ["lambda x", "lambda", "None", "yield", "double"])
def test_bad_name_refused(name):
    """Not a C identifier, a C keyword, or a Python keyword (the module could not be imported)."""
    with pytest.raises(CodegenError):
        pygen.render(DESIGNS["bdm"]().with_name(name))


def exact_filter(b, a, x, digits=40):
    """Direct recursion at 40 digits (mpmath): the reference the doubles are compared with."""
    import mpmath

    with mpmath.workdps(digits):
        bm, am = [mpmath.mpf(v) for v in b], [mpmath.mpf(v) for v in a]
        xs, us = [mpmath.mpf(float(v)) for v in x], []
        for i in range(len(xs)):
            acc = sum(bm[k] * xs[i - k] for k in range(len(bm)) if i - k >= 0)
            acc -= sum(am[k] * us[i - k] for k in range(1, len(am)) if i - k >= 0)
            us.append(acc)
        return np.array([float(u) for u in us])


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    nb=st.integers(1, 12),
    poles=st.lists(st.floats(-0.95, 0.95), max_size=4),
    seed=st.integers(0, 2**16),
)
def test_random_designs_equal_lfilter(tmp_path, nb, poles, seed):
    """Any taps and any stable real-pole denominator: the generated module equals the exact
    filter within the rounding bound of a direct-form recursion: each step's rounding error
    (at most gamma_n times the sum of |terms| of that step) is fed through 1/A, so the bound is
    sum|h_(1/A)| * gamma_n * max sum|terms|, plus the rounding of the reference to double
    (repeated poles near 1 make that bound, and lfilter's own error, far larger than 1e-12);
    where the problem is well conditioned that is lfilter to 1e-12."""
    rng = np.random.default_rng(seed)
    b = tuple(float(v) for v in rng.normal(size=nb))
    a = tuple(float(v) for v in np.poly(poles)) if poles else (1.0,)
    ff = DiscreteFeedforward(b=b, a=a, fs=1000.0, method="fit-iir", name=f"rand_{seed}")
    mod = load(ff, tmp_path)
    x = rng.normal(size=500)
    exact = exact_filter(b, a, x)
    got = np.asarray(mod.Controller().filter(x))
    n = len(b) + len(a) - 1
    gamma = n * 2.0**-53 / (1 - n * 2.0**-53)
    delta = np.zeros(4000)
    delta[0] = 1.0
    h_sum = np.sum(np.abs(lfilter([1.0], a, delta)))  # local errors pass through 1/A
    terms = max(
        sum(abs(b[k] * x[i - k]) for k in range(len(b)) if i - k >= 0)
        + sum(abs(a[k] * exact[i - k]) for k in range(1, len(a)) if i - k >= 0)
        for i in range(len(x))
    )
    bound = 2 * gamma * h_sum * terms + 2.0**-53 * np.max(np.abs(exact))
    assert np.max(np.abs(got - exact)) <= bound
    if h_sum * terms <= 1e3 * max(1.0, np.max(np.abs(exact))):  # well conditioned
        ref = lfilter(b, a, x)
        assert np.max(np.abs(got - ref)) <= 1e-12 * max(1.0, np.max(np.abs(ref)))


# -- the difference realization -------------------------------------------------------------------
def load_as(ff, folder, realization):
    path = folder / f"{ff.name}.py"
    path.write_text(pygen.render(ff, realization=realization)[path.name])
    spec = importlib.util.spec_from_file_location(f"gen_{ff.name}_{realization}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("key", ["bdm", "cdm", "iir", "gain", "pole"])
def test_difference_form_equals_lfilter_and_the_c_core(tool, key, tmp_path):
    """The difference-form module: within 1e-13 of the exact filter (exact taps, exact
    arithmetic on the same doubles), W the binomial transform of B (computed here from the
    exact taps), and the C difference core bit for bit."""
    from fractions import Fraction
    from math import comb
    from pathlib import Path

    gcc = tool("gcc")
    ff = DESIGNS[key]()
    mod = load_as(ff, tmp_path, "difference")
    assert mod.REALIZATION == "difference" and mod.B == tuple(ff.b)
    exact = (
        [Fraction(v) for v in ff.b]
        if ff.b_exact is None
        else [Fraction(str(value)) for value in map(_decimal, ff.b_exact)]
    )
    weights = [
        (-1) ** k * sum(comb(j, k) * exact[j] for j in range(k, len(exact)))
        for k in range(len(exact))
    ]
    assert mod.W == pytest.approx([float(w) for w in weights], rel=1e-15, abs=1e-300)
    x = signal(4000, seed=6)
    got = mod.Controller().filter(x)
    exact_b, exact_a = exact_taps(ff)
    ref = REFERENCE.exact_filter(exact_b, exact_a, x)
    assert REFERENCE.relative_error(got, ref) <= 1e-13
    for name, text in cgen.render(ff, realization="difference").items():
        (tmp_path / name).write_text(text)
    inp = tmp_path / "x.txt"
    inp.write_text("".join(f"{float(v)!r}\n" for v in x))
    driver = Path(__file__).parents[1] / "drivers" / "driver.c"
    exe = tmp_path / "drv"
    subprocess.run(
        [
            gcc,
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            f"-DCTRL={ff.name}",
            f'-DCTRL_HEADER="{ff.name}.h"',
            f"-I{tmp_path}",
            str(driver),
            str(tmp_path / f"{ff.name}.c"),
            "-o",
            str(exe),
        ],
        check=True,
    )
    out = subprocess.run(
        [str(exe), str(inp), "a"], capture_output=True, text=True, check=True
    ).stdout
    assert [float.fromhex(v) for v in out.split()] == list(got)


def _decimal(value):
    import sympy as sp

    return sp.N(value, 40) if not value.is_Rational else value


def _support(module):
    """A module of tests/support (the tests run with --import-mode=importlib)."""
    from pathlib import Path

    path = Path(__file__).parents[1] / "support" / f"{module}.py"
    spec = importlib.util.spec_from_file_location(f"ffgen_tests_{module}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


REFERENCE = _support("reference")
