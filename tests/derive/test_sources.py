"""Derivative sources: exact weights per input, closed forms, the lead, the loop's inputs."""

from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

from ffgen import rths
from ffgen.derive.design import design
from ffgen.derive.plant import Plant
from ffgen.derive.sources import SourcedFeedforward, design_sources
from ffgen.errors import FFGenError
from ffgen.rths.controllers import build_code

FS = 4096.0
PLANT = rths.control_plant()


def _taylor_weights(k: int, points: int):
    """Backward-difference weights of the k-th derivative on x_i .. x_{i-points+1} (times
    dt^-k) from the Taylor (Vandermonde) system, solved in Fractions."""
    offsets = [-j for j in range(points)]
    rows = [[Fraction(o) ** p for o in offsets] for p in range(points)]
    rhs = [Fraction(0)] * points
    rhs[k] = Fraction(sp.factorial(k))
    m = sp.Matrix(rows)
    return [Fraction(str(v)) for v in m.LUsolve(sp.Matrix(rhs))]


def test_x_only_is_the_bdm_design():
    src = design_sources(PLANT, FS, given=0, accuracy=3)
    ref = design(PLANT, fs=FS, method="bdm", accuracy=3)
    assert src.derivatives == (0,) and src.parts[0].b == ref.b


def test_weights_from_the_acceleration_are_the_stencils():
    src = design_sources(PLANT, FS, given=2, accuracy=2)
    a = [Fraction(c) for c in reversed(PLANT.den)]  # a_0 .. a_5
    b0 = Fraction(PLANT.num[0])
    dt = 1 / Fraction(repr(FS))
    assert src.part(0).b_exact == (sp.Rational(a[0] / b0),)
    assert src.part(1).b_exact == (sp.Rational(a[1] / b0),)
    want = [Fraction(0)] * 5
    want[0] = a[2] / b0
    for j in (1, 2, 3):  # x''' .. x^(5) from x''
        for i, w in enumerate(_taylor_weights(j, j + 2)):
            want[i] += a[2 + j] / b0 * w / dt**j
    assert src.part(2).b_exact == tuple(sp.Rational(v) for v in want)
    assert src.part(2).b == tuple(float(v) for v in want)


def test_closed_forms_evaluate_to_the_exact_weights():
    src = design_sources(PLANT, FS, given=1, accuracy=2, lead="1/2")
    for part in src.parts:
        values = {
            sp.Symbol(k, positive=True) if k == "dt" else sp.Symbol(k): v for k, v in part.symbols
        }
        assert tuple(sp.nsimplify(c.subs(values)) for c in part.b_closed) == part.b_exact


def test_lead_compensates_the_hold():
    f = np.linspace(0.5, 16.0, 40)
    hold = np.exp(-1j * np.pi * f / FS)
    for lead, shift in ((0, 1.0), ("1/2", hold)):
        src = design_sources(PLANT, FS, given=2, accuracy=2, lead=lead)
        err = np.abs(src.freqresp(f) * PLANT.freqresp(f) * shift - 1)
        assert np.max(err) < 2e-4, lead
    unshifted = design_sources(PLANT, FS, given=2, accuracy=2)
    assert np.max(np.abs(unshifted.freqresp(f) * PLANT.freqresp(f) * hold - 1)) > 5e-3


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(given=4),
        dict(given=-1),
        dict(accuracy=0),
        dict(lead=-1),
        dict(lead="x"),
        dict(name="1bad"),
    ],
)
def test_bad_requests(kwargs):
    with pytest.raises(FFGenError):
        design_sources(PLANT, FS, **kwargs)


def test_plant_with_zeros_is_refused():
    with pytest.raises(FFGenError, match="all-pole"):
        design_sources(Plant.from_string("(s + 5)/(s^3 + 2*s^2 + 3*s + 1)"), 100.0)


def test_the_loop_runs_one_multi_input_controller():
    src = design_sources(PLANT, FS, given=2, accuracy=2, lead="1/2", name="src2")
    assert isinstance(src, SourcedFeedforward) and src.inputs == ("x", "x'", "x''")
    code = build_code(rths.feedforward(src, "pi"))
    assert code.structure == "src+pi" and code.inputs == (0, 1, 2)
    assert set(code.parts) == {"src", "fbpi"} and "rths_src.c" in code.c_files
    glue = code.c_files["rths_glue.c"]
    assert "rths_ad(cv, v)" in glue and "rths_ad(cv, a)" in glue
    assert "rths_src_step(&s->src, xd, vd, ad)" in glue
    lone = build_code(rths.feedforward(design_sources(PLANT, FS, given=1)))
    assert "rths_ad(cv, a)" not in lone.c_files["rths_glue.c"]  # x'' is not read


def test_reading_derivatives_beyond_the_integrator_is_refused():
    third = design_sources(PLANT, FS, given=3)
    with pytest.raises(FFGenError, match="x''"):
        rths.feedforward(third)


# -- design files and the command line ------------------------------------------------------


def _run(argv, capsys):
    from ffgen.cli import main

    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's refusal
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


CUBIC = "1/(s^3 + 2*s^2 + 3*s + 1)"


def test_cli_given_prints_each_input_and_json_has_the_parts(capsys):
    import json

    code, out, _ = _run(["design", CUBIC, "--fs", "100", "--given", "1", "--accuracy", "1"], capsys)
    assert code == 0
    assert "x: b = [1.0]" in out and "x': b = [10203.0, -20200.0, 10000.0]" in out
    code, out, _ = _run(
        ["design", CUBIC, "--fs", "100", "--given", "2", "--lead", "1/2", "--format", "json"],
        capsys,
    )
    data = json.loads(out)
    assert code == 0 and data["inputs"] == ["x", "x'", "x''"]
    assert [p["input"] for p in data["parts"]] == ["x", "x'", "x''"]
    # x' weight: a_1 + a_0 tau with tau = dt/2 (the Taylor shift), a_0 = 1, a_1 = 3
    assert data["parts"][1]["b"] == [3 + 0.5 / 100]
    assert data["parts"][0]["closed_forms"]["b"] == ["a_0/b_0"]


@pytest.mark.parametrize(
    "argv",
    [
        ["design", CUBIC, "--given", "4"],  # beyond what any integrator gives here
        ["design", "1/(s^2 + 2*s + 1)", "--given", "3"],  # beyond the plant's order
        ["design", "(s + 5)/(s^3 + 2*s^2 + 3*s + 1)", "--given", "1"],  # a zero
        ["design", CUBIC, "--given", "1", "--method", "cdm"],
        ["design", CUBIC, "--lead", "1/2"],  # a lead without derivative sources
        ["design", CUBIC, "--given", "1", "--lead", "-1"],
        ["design", CUBIC, "--given", "1", "--lead", "x"],
        ["table", "1/(s^2 + 2*s + 1)", "--given", "3"],
        ["table", "--given", "1"],  # no design to tabulate
    ],
)
def test_cli_refuses_unusable_sources(argv, capsys):
    code, out, err = _run(argv, capsys)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, err


def test_design_file_given_and_lead(tmp_path):
    from ffgen.config.designfile import load_design_file

    path = tmp_path / "d.toml"
    path.write_text(f'fs = 100.0\ngiven = 2\nlead = "1/2"\n[plant]\nmodel = "{CUBIC}"\n')
    src = load_design_file(path).design()
    ref = design_sources(Plant.from_string(CUBIC), 100.0, given=2, lead=Fraction(1, 2))
    assert isinstance(src, SourcedFeedforward) and src.parts[2].b == ref.parts[2].b
    path.write_text(f'given = "two"\n[plant]\nmodel = "{CUBIC}"\n')
    with pytest.raises(FFGenError, match="given"):
        load_design_file(path)


def test_cli_table_of_sources(capsys):
    import json

    code, out, _ = _run(
        ["table", CUBIC, "--fs", "100", "--given", "1", "--accuracy", "1", "--format", "json"],
        capsys,
    )
    rows = json.loads(out)["coefficients"]
    assert code == 0 and [r["input"] for r in rows] == ["x", "x'", "x'", "x'"]
    # x' taps by hand: a_1 + a_2/dt + a_3/dt^2, -a_2/dt - 2 a_3/dt^2, a_3/dt^2 (dt = 1/100)
    assert [r["value"] for r in rows[1:]] == [3 + 200 + 1e4, -200 - 2e4, 1e4]
    code, out, _ = _run(
        ["table", CUBIC, "--fs", "100", "--given", "2", "--format", "latex"], capsys
    )
    assert code == 0 and out.count(r"\midrule") == 3 and r"$\ddot{x}$" in out


def test_cli_design_with_sources_reports_the_noise_of_each_converter(capsys):
    """--converter and --noise act on a derivative-sourced design (they were ignored): the
    command noise of x' through its own 10-bit A/D over +-0.5 is the part's tap times the
    converter's white quantization, step / sqrt(12)."""
    import json
    import math

    from ffgen.cli import main

    args = ["design", "avgA", "--given", "2", "--converter", "x'=10:0.5", "--format", "json"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    tap = data["parts"][1]["b"][0]  # the one tap on x'
    step = 2 * 0.5 / 2**10
    per_input = data["precision"]["noise"]["command_noise_per_input"]
    assert math.isclose(per_input[1], abs(tap) * step / math.sqrt(12), rel_tol=1e-9)
    assert main(["design", "avgA", "--given", "2", "--noise"]) == 0
    assert "Input noise model" in capsys.readouterr().out
