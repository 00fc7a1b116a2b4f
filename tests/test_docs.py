"""Every code block of README.md and docs/*.md runs, so the documentation cannot go stale.

The blocks of one Markdown file run in order, in one temporary folder (the current directory
while they run) and one Python namespace, so a block may use names and files made by earlier
blocks of the same file. Each block is one test, named by file, line and tag
(``docs/fit.md:212 python``); after a block fails, the later blocks of its file are skipped
with the name of the failed one.

The fence's language tag says how a block runs (docs/index.md explains it for writers):

``python``
    run with :func:`exec`; a block whose first line starts with ``>>>`` (or tagged
    ``pycon``) is a doctest instead (ELLIPSIS, NORMALIZE_WHITESPACE).
``console``, ``sh``, ``bash``, ``shell``
    command lines: ``ffgen ...`` runs as ``python -m ffgen ...``, ``python ...`` with this
    interpreter, anything else is refused. A command must exit 0, or N when the line ends
    with the comment ``# exit N``; a trailing backslash continues it. In a ``console`` block
    with ``$ `` prompts the prompted lines are the commands and the lines after one are its
    expected output, compared with its stdout and stderr (``...`` matches anything);
    otherwise every line that is not blank or a comment (``#``) is a command.
``toml``
    written to a file and loaded with the design-file loader.
``text``
    nothing to run: formulas, symbols, sample output. A line starting with ``ffgen `` or
    ``$ `` in it (a usage synopsis) needs the not-executed marker.

HTML comments on the lines right before a block (blank lines may separate them):

``<!-- not executed: REASON -->``
    the block is shown, not run (C declarations, MATLAB commands, installs, benchmarks,
    usage synopses). The reason is required.
``<!-- file: NAME -->``
    the block's text is also saved as NAME in the folder, for later blocks.
``<!-- fragment: REASON -->``
    a ``toml`` block that is only part of a file: parsed, not loaded as a design file.

Any other block (indented, untagged, or with a tag not listed here) fails unless it carries
the not-executed marker.

Also here: the wording rules of the docs, and that docs/api/ documents every module.
"""

from __future__ import annotations

import doctest
import importlib
import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

import ffgen
from ffgen.config.designfile import load_design_file

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
DOC_FILES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

PYTHON_TAGS = {"python", "py", "pycon"}
SHELL_TAGS = {"console", "sh", "bash", "shell"}
TEXT_TAGS = {"text"}
TOML_TAGS = {"toml"}
MARKERS = ("not executed", "file", "fragment")
COMMAND_TIMEOUT_S = 120
DOCTEST_FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE | doctest.REPORT_ONLY_FIRST_FAILURE

_FENCE = re.compile(r"^(?P<indent>\s*)(?P<fence>`{3,}|~{3,})\s*(?P<info>[^`]*)$")
_LIST_ITEM = re.compile(r"^(?P<indent>\s{0,3})(?:[-*+]|\d+[.)])(?P<gap>\s+)\S")
_MARKER = re.compile(r"^\s*<!--\s*(?P<key>[a-z][a-z -]*?)\s*(?::\s*(?P<value>.*?))?\s*-->\s*$")
_EXIT_COMMENT = re.compile(r"^#\s*exit\s+(?P<status>\d+)\b")


class MarkupError(AssertionError):
    """A block the test cannot run as written (unknown tag, missing reason): nothing ran, so
    the later blocks of the file still run."""


@dataclass
class Block:
    """One code block of a Markdown file."""

    path: Path
    line: int  # 1-based line of the first content line
    tag: str  # first word of the fence's info string ("" if none/indented)
    text: str
    fenced: bool
    markers: dict = field(default_factory=dict)

    @property
    def id(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line} {self.tag or 'untagged'}"


def _indent(line: str) -> int:
    return len(line.expandtabs(4)) - len(line.expandtabs(4).lstrip(" "))


def parse_blocks(path: Path) -> list[Block]:
    """The fenced and indented code blocks of a Markdown file, with the markers before each.

    A small reading of CommonMark: fences at any indentation, and indented (4 spaces) code
    blocks after a blank line outside list items.
    """
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    markers: dict = {}
    list_content = None  # content indentation of the current list item, or None
    previous_blank = True
    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        fence = _FENCE.match(line)
        if fence:
            indent, mark = len(fence["indent"]), fence["fence"]
            info = fence["info"].strip()
            tag = info.split()[0].lower() if info else ""
            j = i + 1
            body = []
            while j < len(lines) and not (
                lines[j].strip().startswith(mark[0] * len(mark))
                and set(lines[j].strip()) == {mark[0]}
            ):
                body.append(lines[j][min(indent, _indent(lines[j])) :])
                j += 1
            blocks.append(Block(path, i + 2, tag, "\n".join(body) + "\n", True, markers))
            markers, previous_blank, i = {}, False, j + 1
            continue
        marker = _MARKER.match(line)
        if marker:
            markers = {**markers, marker["key"]: marker["value"] or ""}
            i += 1
            continue
        if not stripped:
            previous_blank = True
            i += 1
            continue
        item = _LIST_ITEM.match(line)
        code_indent = 4 if list_content is None else list_content + 4
        if previous_blank and not item and _indent(line) >= code_indent:
            j = i
            body = []
            while j < len(lines) and (not lines[j].strip() or _indent(lines[j]) >= code_indent):
                body.append(lines[j].expandtabs(4)[code_indent:])
                j += 1
            while body and not body[-1].strip():
                body.pop()
            blocks.append(Block(path, i + 1, "", "\n".join(body) + "\n", False, markers))
            markers, previous_blank, i = {}, False, j
            continue
        if item:
            list_content = len(item["indent"]) + len(line.split(None, 1)[0]) + len(item["gap"])
        elif previous_blank and list_content is not None and _indent(line) < list_content:
            list_content = None
        markers, previous_blank = {}, False
        i += 1
    return blocks


BLOCKS = [block for path in DOC_FILES for block in parse_blocks(path)]


# -- running ----------------------------------------------------------------------------------


@dataclass
class FileState:
    """What the blocks of one Markdown file share: folder, namespace, progress."""

    folder: Path
    namespace: dict
    done: int = 0  # blocks run so far
    failed: str | None = None  # id of the first failed block


_STATES: dict[Path, FileState] = {}


@pytest.fixture(scope="session")
def docs_tmp(tmp_path_factory):
    return tmp_path_factory.mktemp("docs")


def _state(path: Path, docs_tmp: Path) -> FileState:
    if path not in _STATES:
        folder = docs_tmp / path.stem
        folder.mkdir()
        _STATES[path] = FileState(folder, {"__name__": f"docs_{path.stem}"})
    return _STATES[path]


def _is_doctest(block: Block) -> bool:
    return block.tag == "pycon" or block.text.lstrip().startswith(">>>")


def _run_python(block: Block, state: FileState) -> None:
    if _is_doctest(block):
        parser, runner = doctest.DocTestParser(), doctest.DocTestRunner(optionflags=DOCTEST_FLAGS)
        test = parser.get_doctest(
            block.text, state.namespace, block.id, str(block.path), block.line - 1
        )
        report = []
        runner.run(test, out=report.append, clear_globs=False)
        state.namespace.update(test.globs)  # DocTest works on a copy of the namespace
        assert runner.failures == 0, "".join(report)
        return
    # Padding puts the Markdown line numbers into tracebacks.
    code = compile("\n" * (block.line - 1) + block.text, str(block.path), "exec")
    exec(code, state.namespace)


def _split_comment(line: str) -> tuple[str, str]:
    """``(command, comment)``: the comment starts at a ``#`` outside quotes after a blank."""
    quote = None
    for k, char in enumerate(line):
        if quote:
            quote = None if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char == "#" and (k == 0 or line[k - 1].isspace()):
            return line[:k].rstrip(), line[k:]
    return line, ""


def _commands(block: Block):
    """(line, argv, expected status, expected output lines) of each command of a shell block.

    In a ``console`` block with ``$ `` prompts only the prompted lines are commands and every
    other line is output; otherwise every line that is not blank or a comment is a command.
    """
    lines = block.text.splitlines()
    prompts = block.tag == "console" and any(line.startswith("$ ") for line in lines)
    commands = []
    k = 0
    while k < len(lines):
        number, line = block.line + k, lines[k].rstrip()
        k += 1
        if prompts and not line.startswith("$ "):
            if not commands:
                raise MarkupError(f"line {number}: output before any command: {line!r}")
            commands[-1][3].append(line)
            continue
        while line.endswith("\\") and k < len(lines):
            line = line[:-1] + " " + lines[k].strip()
            k += 1
        text, comment = _split_comment(line.removeprefix("$ ").strip())
        if not text:
            continue
        words = shlex.split(text)
        if words[0] == "ffgen":
            argv = [sys.executable, "-m", "ffgen", *words[1:]]
        elif words[0] in ("python", "python3"):
            argv = [sys.executable, *words[1:]]
        else:
            raise MarkupError(
                f"line {number}: {words[0]!r} is not ffgen or python; mark "
                "the block <!-- not executed: REASON --> if it is not run"
            )
        status = _EXIT_COMMENT.match(comment)
        commands.append((number, argv, int(status["status"]) if status else 0, []))
    return commands


def _run_shell(block: Block, state: FileState) -> None:
    commands = _commands(block)
    assert commands, "a shell block without any command"
    # The commands use the ffgen this test imports (the checkout, or the installed package).
    package_parent = str(Path(ffgen.__file__).resolve().parents[1])
    path = os.pathsep.join(p for p in (package_parent, os.environ.get("PYTHONPATH")) if p)
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": path}
    checker = doctest.OutputChecker()
    for number, argv, status, output in commands:
        shown = " ".join(argv[3:] if argv[1:3] == ["-m", "ffgen"] else argv[1:])
        done = subprocess.run(
            argv,
            cwd=state.folder,
            env=env,
            capture_output=True,
            text=True,
            timeout=COMMAND_TIMEOUT_S,
        )
        assert done.returncode == status, (
            f"line {number}: `{shown}` exited {done.returncode}, expected {status}\n"
            f"stderr: {done.stderr}"
        )
        if output:
            want = "\n".join(output) + "\n"
            got = done.stdout + done.stderr
            assert checker.check_output(want, got, DOCTEST_FLAGS), (
                f"line {number}: `{shown}` printed\n{got}\ninstead of\n{want}"
            )


def _run_toml(block: Block, state: FileState) -> None:
    data = tomllib.loads(block.text)
    if "fragment" in block.markers:
        assert data, "an empty TOML fragment"
        return
    path = state.folder / (block.markers.get("file") or f"block_{block.line}.toml")
    path.write_text(block.text, encoding="utf-8")
    load_design_file(path)


def _check_text(block: Block) -> None:
    for k, line in enumerate(block.text.splitlines()):
        if line.startswith(("ffgen ", "$ ")):
            raise MarkupError(
                f"line {block.line + k}: a command in a text block; run it in a console "
                "block, or mark the block <!-- not executed: usage synopsis -->"
            )


def run_block(block: Block, state: FileState) -> None:
    """Run one block in its file's folder and namespace (markers decide what runs)."""
    unknown = sorted(set(block.markers) - set(MARKERS))
    if unknown:
        raise MarkupError(f"unknown marker {unknown[0]!r}; the markers are {MARKERS}")
    for key in ("not executed", "fragment"):
        if key in block.markers and not block.markers[key]:
            raise MarkupError(f"<!-- {key}: REASON --> needs a reason")
    if "not executed" in block.markers:
        return
    if "file" in block.markers:
        name = block.markers["file"]
        if not name or "/" in name or "\\" in name:
            raise MarkupError(f"<!-- file: NAME -->: bad file name {name!r}")
        (state.folder / name).write_text(block.text, encoding="utf-8")
    if block.tag in TEXT_TAGS:
        _check_text(block)
        return
    runners = {
        **dict.fromkeys(PYTHON_TAGS, _run_python),
        **dict.fromkeys(SHELL_TAGS, _run_shell),
        **dict.fromkeys(TOML_TAGS, _run_toml),
    }
    if block.tag not in runners:
        what = (
            f"tag {block.tag!r}"
            if block.tag
            else ("no language tag" if block.fenced else "an indented code block")
        )
        raise MarkupError(
            f"{what}: use a fenced block tagged {sorted(runners) + sorted(TEXT_TAGS)}, or mark "
            "it <!-- not executed: REASON -->"
        )
    cwd = os.getcwd()
    os.chdir(state.folder)
    try:
        runners[block.tag](block, state)
    finally:
        os.chdir(cwd)


@pytest.mark.parametrize("block", BLOCKS, ids=[b.id for b in BLOCKS])
def test_doc_block(block, docs_tmp):
    state = _state(block.path, docs_tmp)
    blocks = [b for b in BLOCKS if b.path == block.path]
    index = blocks.index(block)
    while state.done <= index:
        current = blocks[state.done]
        state.done += 1
        if state.failed:
            pytest.skip(f"an earlier block failed: {state.failed}")
        try:
            run_block(current, state)
        except MarkupError:
            if current is block:
                raise
        except Exception:
            state.failed = current.id
            if current is block:
                raise
    if state.failed and state.failed != block.id:
        pytest.skip(f"an earlier block failed: {state.failed}")


# -- wording and the API reference --------------------------------------------------------------

WORDING = [
    (re.compile(r"discretis|Discretis"), "American spelling: discretization, discretize"),
    (re.compile(r"\b(issues?|tickets?)\b", re.IGNORECASE), "no wording about tickets or issues"),
]


@pytest.mark.parametrize("path", DOC_FILES, ids=[str(p.relative_to(ROOT)) for p in DOC_FILES])
def test_wording(path):
    bad = [
        f"{path.name}:{number}: {why}: {line.strip()}"
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        for pattern, why in WORDING
        if pattern.search(line)
    ]
    assert not bad, "\n".join(bad)


API_DIR = ROOT / "docs" / "api"
_DIRECTIVE = re.compile(r"^:::\s+(?P<name>[\w.]+)\s*$", re.MULTILINE)


def _documented_modules() -> set:
    return {
        match["name"]
        for page in API_DIR.glob("*.md")
        for match in _DIRECTIVE.finditer(page.read_text(encoding="utf-8"))
    }


def _package_modules() -> set:
    """Every module and package of ffgen except the argparse front end (ffgen.cli)."""
    package = Path(ffgen.__file__).resolve().parent
    names = set()
    for path in package.rglob("*.py"):
        parts = path.relative_to(package.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if "cli" in parts[1:2] or parts[-1] == "__main__" or "templates" in parts:
            continue
        names.add(".".join(parts))
    return names


def test_api_reference_covers_every_module():
    missing = sorted(_package_modules() - _documented_modules() - {"ffgen"})
    assert not missing, f"add `::: NAME` lines for these modules to docs/api/*.md: {missing}"


def test_api_reference_names_only_existing_modules():
    stale = sorted(_documented_modules() - _package_modules())
    assert not stale, f"docs/api/*.md document modules that do not exist: {stale}"


_DOTTED = re.compile(r"\bffgen(?:\.[A-Za-z_]\w*)+")


def _resolves(name: str) -> bool:
    """True when ``name`` is a module, or an attribute path inside one."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        try:
            target = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        try:
            for part in parts[k:]:
                target = getattr(target, part)
        except AttributeError:
            return False
        return True
    return False


@pytest.mark.parametrize("path", DOC_FILES, ids=[str(p.relative_to(ROOT)) for p in DOC_FILES])
def test_dotted_names_resolve(path):
    """Module and function names in the prose (``ffgen.designers.lqg.design_lqg``) exist."""
    text = path.read_text(encoding="utf-8")
    stale = sorted({m[0] for m in _DOTTED.finditer(text) if not _resolves(m[0])})
    assert not stale, f"{path.name} names what does not exist: {stale}"
