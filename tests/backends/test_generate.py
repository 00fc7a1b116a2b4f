"""`ffgen generate` of a fitted design ([fit] table) and with --lqg."""

import importlib.util
import json
import re
import subprocess
import sys

import numpy as np
import pytest
from scipy.signal import lfilter

import ffgen
from ffgen.derive.plant import Plant
from ffgen.designers.lqg import design_lqg
from ffgen.fit.fitting import fit


def run_cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "ffgen", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


def load(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_fit_table_generates_the_fitted_controller(tmp_path):
    (tmp_path / "f.toml").write_text(
        'name = "fitted5"\nfs = 2000\n[plant]\nmodel = "fig5"\n'
        '[fit]\ntaps = 5\nobjective = "minimax"\n'
    )
    out = run_cli(
        "generate", "f.toml", "--target", "python", "--out", "o", "--format", "json", cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["name"] == "fitted5"
    ref = fit(Plant.builtin("fig5"), 2000.0, taps=5, objective="minimax")
    x = np.random.default_rng(3).normal(size=400) * 1e-3
    got = load(tmp_path / "o" / "fitted5.py", "fitted5").Controller().filter(list(x))
    np.testing.assert_allclose(got, lfilter(ref.b, ref.a, x), rtol=1e-6, atol=1e-9)


def test_lqg_flag_emits_the_feedback(tmp_path):
    out = run_cli("generate", "avgA", "--target", "python", "--lqg", "--out", "o", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    module = load(tmp_path / "o" / "ff_avgA_bdm2_lqg.py", "lqgmod")
    cls = next(v for k, v in vars(module).items() if isinstance(v, type) and k.endswith("Lqg"))
    generated, reference = cls(), design_lqg(Plant.builtin("avgA"), 2000.0)
    rng = np.random.default_rng(4)
    for r, y in rng.normal(size=(200, 2)) * 1e-3:
        assert generated.step(r, y) == pytest.approx(reference.step(r, y), rel=1e-12, abs=1e-18)


# -- precision refusals, realization, warnings, banks --------------------------------------------

TEN_POLES = (
    "36288000000000000/((s+10)*(s+20)*(s+30)*(s+40)*(s+50)*(s+60)*(s+70)*(s+80)*(s+90)*(s+100))"
)


@pytest.mark.parametrize(
    "args, why",
    [
        (["avgA", "--fs", "1e12"], "lower the accuracy or fs"),
        (["(s+1)^-20"], "lower the accuracy or fs"),
        ([TEN_POLES, "--fs", "4096", "--accuracy", "6"], "lower the accuracy or fs"),
        (
            [TEN_POLES, "--fs", "4096", "--accuracy", "6", "--realization", "direct"],
            "lower the accuracy or fs",
        ),
        (
            ["avgA", "--double-bound", "7e-13", "--realization", "direct"],
            "use --realization difference",
        ),
    ],
)
def test_refused_in_one_line_nothing_written(tmp_path, args, why):
    """Exit 2, one line on stderr that names the cause and the remedy, no folder."""
    out = run_cli("generate", *args, "--out", "o", cwd=tmp_path)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ffgen: error: double code refused for ")
    assert why in lines[0] and lines[0].endswith(", or --force")
    assert not (tmp_path / "o").exists()


def test_force_generates_against_the_report(tmp_path):
    out = run_cli("generate", "avgA", "--fs", "1e12", "--force", "--out", "o", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    header = (tmp_path / "o" / "ff_avgA_bdm2.h").read_text()
    assert "this code: double, FORCED against this report" in header
    assert '#define FF_AVGA_BDM2_REALIZATION "difference"' in header


def test_the_bound_picks_the_difference_form(tmp_path):
    """With a bound between its two predictions avgA BDM2 gets the difference form by
    default; --realization overrides; JSON says which."""
    out = run_cli(
        "generate",
        "avgA",
        "--double-bound",
        "7e-13",
        "--target",
        "c,python",
        "--out",
        "o",
        "--format",
        "json",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["realization"] == "difference"
    assert 'REALIZATION = "difference"' in (tmp_path / "o" / "ff_avgA_bdm2.py").read_text()
    out = run_cli(
        "generate",
        "avgA",
        "--realization",
        "difference",
        "--target",
        "c",
        "--out",
        "d",
        "--format",
        "json",
        cwd=tmp_path,
    )
    assert out.returncode == 0 and json.loads(out.stdout)["realization"] == "difference"
    out = run_cli("generate", "avgA", "--out", "p", "--format", "json", cwd=tmp_path)
    assert json.loads(out.stdout)["realization"] == "direct"


def test_quantization_noise_warning_on_stderr(tmp_path):
    out = run_cli("generate", "avgA", "--out", "o", cwd=tmp_path)
    assert out.returncode == 0
    assert out.stderr.splitlines() == [
        "ffgen: warning: ff_avgA_bdm2: 18-bit input quantization gives 0.00304 m RMS of "
        "command noise (2% of the +-0.1524 m command range, noise gain 9.07e+03); fewer "
        "derivatives from samples (lower accuracy or fs) or a fit with a noise bound reduce it"
    ]
    quiet = run_cli("generate", "avgA", "--input-bits", "24", "--out", "q", cwd=tmp_path)
    assert quiet.returncode == 0 and quiet.stderr == ""


def test_bank_from_the_command_line(tmp_path):
    out = run_cli(
        "generate",
        "bank",
        "--bank",
        "a0p0=0.0A,a2p5=2.5A,avg=avgA",
        "--name",
        "lab_bank",
        "--out",
        "o",
        "--format",
        "json",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["designs"] == {
        "a0p0": "ff_0p0A_bdm2",
        "a2p5": "ff_2p5A_bdm2",
        "avg": "ff_avgA_bdm2",
    }
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [
        "lab_bank.c",
        "lab_bank.h",
        "lab_bank.mk",
    ]
    header = (tmp_path / "o" / "lab_bank.h").read_text()
    assert "#define LAB_BANK_A2P5 1\n" in header and "#define LAB_BANK_N_DESIGNS 3\n" in header
    for bad, message in (
        (["bank", "--bank", "a=avgA", "--target", "python"], "--target c"),
        (["bank", "--bank", "a=avgA,b"], "NAME=MODEL"),
        (["avgA", "--bank", "a=avgA"], "'bank' or a design file"),
        (["bank", "--bank", "a=avgA,A=2.5A"], "must differ"),
    ):
        res = run_cli("generate", *bad, "--out", "x", cwd=tmp_path)
        assert res.returncode == 2 and message in res.stderr, res.stderr
        assert len(res.stderr.strip().splitlines()) == 1 and not (tmp_path / "x").exists()


@pytest.mark.parametrize("label", ["fs", "nb", "dt", "n_designs", "u_limit"])
def test_bank_labels_that_name_the_units_macros_are_refused(label):
    """A label fs made #define FFB_FS twice (the header compiled with warnings and select
    misbehaved): refused, nothing rendered."""
    from ffgen.backends import render_bank_files
    from ffgen.errors import CodegenError

    designs = [ffgen.design("avgA", fs=2000), ffgen.design("2.5A", fs=2000)]
    with pytest.raises(CodegenError, match=f"bank label '{label}' names a macro"):
        render_bank_files("ffb", designs, [label, "other"], force_precision=True)
    files = render_bank_files("ffb", designs, ["avg", "other"], force_precision=True)[0]
    defined = re.findall(r"^#define (\w+)", files["ffb.h"], flags=re.MULTILINE)
    assert len(defined) == len(set(defined))
