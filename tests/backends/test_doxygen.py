"""The generated C headers are Doxygen-complete (the CMSIS way): doxygen, run with
WARN_AS_ERROR over the headers of several controller kinds, warns about nothing, and its XML
documents every function of each header with its parameters and every member of the state.
"""

import re
import subprocess
import xml.etree.ElementTree as ET

import pytest

import ffgen
from ffgen.backends import render_files
from ffgen.backends.generate import render_bank_files
from ffgen.backends.lqg import FeedforwardLQG
from ffgen.derive.plant import Plant
from ffgen.derive.sources import design_sources
from ffgen.designers.adaptive import design_adaptive
from ffgen.designers.lqg import design_lqg

DOXYFILE = """\
PROJECT_NAME = ffgen_generated
INPUT = {src}
FILE_PATTERNS = *.h
OUTPUT_DIRECTORY = {out}
GENERATE_HTML = YES
HAVE_DOT = NO
GENERATE_LATEX = NO
GENERATE_XML = YES
EXTRACT_ALL = NO
WARN_IF_UNDOCUMENTED = YES
WARN_IF_DOC_ERROR = YES
WARN_NO_PARAMDOC = YES
WARN_AS_ERROR = YES
QUIET = YES
"""


def _headers():
    """``{file: text}`` of the headers of a feedforward, a derivative-sourced one, a bank,
    the adaptive feedforward, the LQG compensator and the FF+LQG unit."""
    ff = ffgen.design("avgA", fs=2000.0, method="bdm", accuracy=2)
    diff = ffgen.design("2.5A", fs=2000.0, method="cdm").with_name("ff_diff")
    sourced = design_sources(Plant.builtin("avgA"), 2000.0, given=2, name="ff_src")
    lqg = design_lqg("avgA", 2000.0, name="fb_avgA")
    files = {}
    files.update(render_files(ff, ["c"])[0])
    files.update(render_files(diff, ["c"], realization="difference")[0])
    files.update(render_files(sourced, ["c"])[0])
    files.update(render_bank_files("ff_bank", [ff, diff.with_name("ff_b2")], ["one", "two"])[0])
    files.update(render_files(design_adaptive("avgA", 2000.0, name="ff_adapt"), ["c"])[0])
    files.update(render_files(lqg, ["c"])[0])
    files.update(render_files(FeedforwardLQG(ff, lqg), ["c"])[0])
    return {k: v for k, v in files.items() if k.endswith(".h")}


HEADERS = _headers()


def _prototypes(text: str) -> dict:
    """``{function: [parameter names]}`` of the prototypes in a header."""
    out = {}
    for m in re.finditer(r"^[\w ]+?\b(\w+)\(([^;{]*?)\);", text, re.M | re.S):
        params = [p.strip() for p in m.group(2).split(",") if p.strip() != "void"]
        out[m.group(1)] = [re.sub(r"\[.*\]", "", p.split()[-1]).lstrip("*") for p in params]
    return out


def test_prototypes_are_found():
    """The independent reading of the headers finds the API (so the next test checks it)."""
    assert set(_prototypes(HEADERS["ff_avgA_bdm2.h"])) == {
        f"ff_avgA_bdm2_{f}" for f in ("init", "reset", "step", "process")
    }
    assert "ff_bank_select" in _prototypes(HEADERS["ff_bank.h"])
    assert _prototypes(HEADERS["ff_src.h"])["ff_src_step"] == ["state", "x", "x_d1", "x_d2"]


def test_doxygen_documents_every_header_without_a_warning(tool, tmp_path):
    doxygen = tool("doxygen")
    src, out = tmp_path / "src", tmp_path / "out"
    src.mkdir()
    for name, text in HEADERS.items():
        (src / name).write_text(text, encoding="utf-8")
    (tmp_path / "Doxyfile").write_text(DOXYFILE.format(src=src, out=out), encoding="utf-8")
    run = subprocess.run(
        [doxygen, "Doxyfile"], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0 and "warning" not in run.stderr.lower(), run.stderr
    index = ET.parse(out / "xml" / "index.xml").getroot()
    documented = {
        m.findtext("name")
        for c in index.iter("compound")
        if c.get("kind") == "file"
        for m in c.iter("member")
        if m.get("kind") == "function"
    }
    for name, text in HEADERS.items():
        functions = _prototypes(text)
        assert functions, name
        assert set(functions) <= documented, (name, set(functions) - documented)
    # each header is a documented file (its @file block): a page with its @brief
    files = {c.findtext("name"): c.get("refid") for c in index.iter("compound")}
    for name, text in HEADERS.items():
        page = ET.parse(out / "xml" / f"{files[name]}.xml").getroot().find("compounddef")
        brief = "".join(page.find("briefdescription").itertext()).strip()
        assert brief and brief in " ".join(text.split()), (name, brief)
    # every parameter has a @param with its direction, as doxygen read it
    for xml in (out / "xml").glob("*_8h.xml"):
        for member in ET.parse(xml).getroot().iter("memberdef"):
            if member.get("kind") != "function":
                continue
            params = [p.findtext("declname") for p in member.iter("param")]
            items = member.findall(".//parameteritem")
            named = {n.text: n.get("direction") for i in items for n in i.iter("parametername")}
            assert set(params) <= set(named), (member.findtext("name"), params, named)
            assert all(named[p] for p in params), (member.findtext("name"), named)


@pytest.mark.parametrize("name", sorted(HEADERS))
def test_headers_have_file_brief_member_docs_and_the_algorithm(name):
    text = HEADERS[name]
    lines = text.splitlines()
    assert lines[0] == "/**" and "do not edit" in lines[1], lines[:3]
    assert lines[2] == " * @file " + name and lines[3].startswith(" * @brief "), lines[:4]
    start = text.index("typedef struct {")
    body = text[start : text.index("} ", start)].splitlines()[1:]
    declarations = [line for line in body if ";" in line]
    assert declarations and all("; /**< " in line for line in declarations), body
    assert "@par Algorithm" in text
