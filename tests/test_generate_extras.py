"""`ffgen generate` of a fitted design ([fit] table) and with --lqg."""

import importlib.util
import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.signal import lfilter

from ffgen.fit.fitting import fit
from ffgen.analysis.lqg import design_lqg
from ffgen.derive.plant import Plant


def run_cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "ffgen", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


def load(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_fit_table_generates_the_fitted_controller(tmp_path):
    (tmp_path / "f.toml").write_text('name = "fitted5"\nfs = 2000\n[plant]\nmodel = "fig5"\n'
                                     '[fit]\ntaps = 5\nobjective = "minimax"\n')
    out = run_cli("generate", "f.toml", "--target", "python", "--out", "o", "--format", "json",
                  cwd=tmp_path)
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
