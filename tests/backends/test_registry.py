"""The registry of code generation: every controller kind implements the protocol, every
generator's templates exist and every template belongs to a generator, the printers print
what their languages read back exactly, and no backend asks a controller's class."""

import ast
import re
from pathlib import Path

import numpy as np
import pytest

import ffgen
from ffgen.backends import render_files, resolve_targets
from ffgen.backends.bank import make_bank
from ffgen.backends.c.printer import CPrinter
from ffgen.backends.fmu.printer import XmlPrinter
from ffgen.backends.lqg import FeedforwardLQG
from ffgen.backends.python.printer import PythonPrinter
from ffgen.backends.registry import REGISTRY
from ffgen.backends.templating import template_root
from ffgen.controller import Controller, Port
from ffgen.derive.mimo_feedforward import design_mimo
from ffgen.derive.plant import Plant
from ffgen.derive.sources import design_sources
from ffgen.designers.adaptive import design_adaptive
from ffgen.designers.lqg import design_lqg
from ffgen.errors import CodegenError

ROOT = Path(__file__).resolve().parents[2]
FF = ffgen.design("avgA", fs=2000.0, method="bdm", accuracy=2)
LQG = design_lqg("avgA", 2000.0, name="fb_avgA")


def controllers():
    """One controller of every registered kind."""
    return {
        "feedforward": FF,
        "sourced": design_sources(Plant.builtin("avgA"), 2000.0, given=2, name="ff_src"),
        "bank": make_bank("ff_bank", [FF, FF.with_name("ff_b")], ["one", "two"]),
        "adaptive": design_adaptive("avgA", 2000.0, name="ff_adapt"),
        "lqg": LQG,
        "feedforward_lqg": FeedforwardLQG(FF, LQG),
        "mimo": design_mimo([["1/(s+1)", "0"], ["1/(s+2)", "1/(s+3)"]], 2000.0, name="ff_mimo"),
    }


def test_every_kind_has_a_controller_here():
    assert set(controllers()) == set(REGISTRY.kinds)


@pytest.mark.parametrize("kind", sorted(controllers()))
def test_every_kind_implements_the_protocol(kind):
    controller = controllers()[kind]
    assert isinstance(controller, Controller)
    assert controller.kind == kind
    assert controller.dt == pytest.approx(1.0 / controller.fs, rel=1e-15)
    ports = controller.input_ports + controller.output_ports
    assert ports and all(isinstance(p, Port) and p.name and p.unit for p in ports)
    assert controller.to_dict()["name"] == controller.name
    renamed = controller.with_name("renamed")
    assert renamed.kind == kind and renamed.name.startswith("renamed")


@pytest.mark.parametrize("kind", sorted(controllers()))
def test_every_kind_renders_every_target_it_registers(kind):
    controller = controllers()[kind]
    targets = [t for t in REGISTRY.targets_of(kind) if not REGISTRY.targets[t].binary]
    files, _ = render_files(controller, targets)
    assert files and all(isinstance(text, str) and "do not edit" in text for text in files.values())


def test_a_target_without_a_generator_of_the_kind_is_refused():
    with pytest.raises(CodegenError, match="no bank code for target 'python'"):
        resolve_targets("python", "bank")
    with pytest.raises(CodegenError, match="no lqg code for target 'mex'"):
        render_files(LQG, ["mex"])


def test_templates_of_the_generators_are_the_template_folder():
    """Generator.templates is the list of what is rendered: nothing missing, nothing extra
    (macros are imported, the RTHS glue has its own owner)."""
    root = template_root()
    on_disk = {
        str(p.relative_to(root))
        for p in root.rglob("*.j2")
        if p.name != "macros.j2" and p.relative_to(root).parts[0] != "rths"
    }
    assert REGISTRY.templates() == on_disk


def test_templates_are_per_language():
    folders = {p.name for p in template_root().iterdir() if p.is_dir()} - {"rths"}
    assert folders == {"c", "python", "matlab", "fmu"}


def test_fp_contract_block_is_written_once():
    root = template_root()
    texts = [p.read_text() for p in root.rglob("*.j2") if p.relative_to(root).parts[0] != "rths"]
    assert sum("#pragma STDC FP_CONTRACT OFF" in t for t in texts) == 1
    assert sum('extern "C" {' in t for t in texts) == 1


@pytest.mark.parametrize("value", [0.1, 1 / 3, -2.5e-300, 1e22, 16095370.0, 5e-324, 2.0**-64])
def test_double_literals_read_back_exactly(value):
    """C and XML literals as C's strtod reads them (Python's float parser is correctly
    rounded, as strtod), Python's by the interpreter."""
    c_text = CPrinter("double").literal(value)
    assert float(c_text) == value and ("." in c_text or "e" in c_text)
    assert float(XmlPrinter().literal(value)) == value
    assert eval(PythonPrinter().literal(value)) == value


@pytest.mark.parametrize("value", [0.1, 1 / 3, 3.4e38, 1.17549435e-38, 16095370.0])
def test_float_literals_round_to_the_nearest_float(value):
    text = CPrinter("float").literal(value)
    assert text.endswith("f")
    assert np.float32(float(text[:-1])) == np.float32(value)


def test_printers_make_comments_safe():
    assert "*/" not in CPrinter().comment_safe("a */ b /* c")
    assert "--" not in XmlPrinter().comment_safe("a -- b --- c")


def test_no_backend_asks_a_controller_class():
    """Backends dispatch on ``kind`` and the uniform parts view, never on a class."""
    classes = {"SourcedFeedforward", "DiscreteFeedforward", "AdaptiveFeedforward", "LQGController"}
    found = []
    for path in (ROOT / "ffgen" / "backends").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "isinstance":
                names = {n.id for n in ast.walk(node.args[1]) if isinstance(n, ast.Name)}
                if names & classes:
                    found.append(f"{path.name}:{node.lineno}")
    assert not found


def test_one_closed_form_printer():
    """The closed forms of the comments are the derive layer's expr_str (with ^ and the
    plant's symbols renamed), not a second printer."""
    text = (ROOT / "ffgen" / "backends" / "mathtext.py").read_text()
    assert "expr_str(" in text and not re.search(r"\bstr\(_renamed", text)


def test_linear_kinds_give_responses_and_noise_gains_of_the_one_lti_home():
    """The LinearController members: freqresp and noise_gains, the latter checked against an
    independent sum over scipy's impulse response of each part."""
    from scipy import signal

    from ffgen.controller import Controller, LinearController
    from ffgen.derive.mimo_feedforward import design_mimo
    from ffgen.derive.mimo_plant import MimoPlant
    from ffgen.derive.sources import design_sources

    ff = ffgen.design("avgA", fs=2000)
    src = design_sources("avgA", 2000.0, given=2)
    mimo = design_mimo(MimoPlant.builtin("maRTHS"), 1024.0)
    for ctrl in (ff, src, mimo):
        assert isinstance(ctrl, LinearController) and isinstance(ctrl, Controller)
        assert np.asarray(ctrl.freqresp([1.0, 10.0])).shape[0] == 2
    for ctrl, parts in ((ff, [ff]), (src, list(src.parts))):
        expected = []
        for p in parts:
            n = max(len(p.b), len(p.a))  # z^-1 taps padded: the same polynomials in z
            pad = lambda c: list(c) + [0.0] * (n - len(c))  # noqa: E731
            _, h = signal.dimpulse((pad(p.b), pad(p.a), 1.0), n=4000)
            expected.append(float(np.sqrt(np.sum(np.square(h[0])))))
        np.testing.assert_allclose(ctrl.noise_gains(), expected, rtol=1e-9)
    assert len(mimo.noise_gains()) == mimo.size**2
