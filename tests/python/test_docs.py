"""Every code example in README.md and docs/*.md runs, and every output they show is checked.

Fenced blocks, per file, in document order, in a fresh working directory:

- ```python blocks are executed in one namespace per file (a later block may use names
  and files of an earlier one);
- ```bash lines starting with ``auvtrack `` (or ``python -m auvtrack``) are run with the
  installed console script; a trailing ``# exit N`` comment gives the expected status
  (default 0); other shell lines (cmake, pip, ...) are build instructions, not run;
- a block preceded by ``<!-- doctest: file NAME -->`` is written to NAME (e.g. a TOML
  file the next command reads); ``<!-- doctest: skip -->`` skips a block;
- ```cpp blocks that define ``main`` are compiled against the installed C++ package and
  run (CI installs it into build/ci/install before pytest; elsewhere set
  AUVTRACK_CPP_PREFIX); docs/cpp.md's main example must be examples/cpp itself.

Printed output, one convention everywhere: a ```text block that directly follows a
runnable block (only blank lines between them) is that block's output, exactly as a
user sees it: everything a python block prints (stdout), or for a shell block the
stdout then the stderr of each of its commands, in order (every command of such a
block must be one this test runs). The comparison (``match_output``):

- text must be equal, except that a run of spaces matches any run of spaces (column
  alignment) and trailing spaces and blank edge lines are ignored;
- a number matches a printed number that rounds to it: the shown ``8.0036`` matches a
  printed ``8.003610246``, ``1.5e-06`` a printed ``1.4987e-06`` (within half a unit of
  the shown last digit), so a page may show fewer digits than the program prints;
- ``...`` matches any text (also across lines), for what differs between machines
  (install paths, timings).

A ```text block anywhere else is an error, so every shown output is checked.

The README's two quick-start commands (set up the machine, then run ``auvtrack paper``
or the whole test suite) are never run here: the test command would call itself. They
are listed explicitly in QUICK_START and checked to be present.
"""

from __future__ import annotations

import contextlib
import difflib
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC_FILES = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]
SCRIPT = Path(sys.executable).with_name("auvtrack")
QUICK_START = (
    "bash .ci/setup && .venv/bin/auvtrack paper",
    "bash .ci/setup && bash .ci/test",
)
#: Files whose examples are the point of the file: each must have runnable examples.
MUST_RUN = {"README.md", "cli.md", "python.md", "paper.md", "cpp.md"}
#: Files whose examples must show (and so check) printed output.
MUST_SHOW_OUTPUT = {"README.md", "cli.md", "python.md", "paper.md", "fmu.md"}

MARKER = re.compile(r"^<!--\s*doctest:\s*(.*?)\s*-->$")
EXIT = re.compile(r"\s+#\s*exit\s+(\d+)\s*$")
OUTPUT_LANG = "text"
SHELL_LANGS = ("bash", "sh", "shell", "console")
RUNNABLE_LANGS = ("python", "cpp", "c++") + SHELL_LANGS


@dataclass
class Block:
    path: Path
    line: int  # 1-based line of the opening fence
    lang: str
    text: str
    markers: List[str] = field(default_factory=list)
    output: Optional[Block] = None  # the ```text block showing what this block prints

    @property
    def where(self) -> str:
        path = self.path.relative_to(ROOT) if ROOT in self.path.parents else self.path
        return f"{path}:{self.line}"


class OrphanOutput(AssertionError):
    """A ```text block that does not directly follow a runnable block."""


def parse_blocks(path: Path) -> List[Block]:
    """The fenced blocks of a Markdown file; output blocks are attached to their block."""
    blocks: List[Block] = []
    lines = path.read_text(encoding="utf-8").splitlines()
    i = 0
    pending: List[str] = []
    previous: Optional[Block] = None  # the block closed just before, if only blank lines since
    while i < len(lines):
        stripped = lines[i].strip()
        marker = MARKER.match(stripped)
        if marker:
            pending.append(marker.group(1))
            previous = None
        elif stripped.startswith("```"):
            lang = stripped[3:].strip().lower()
            start = i + 1
            i += 1
            body = []
            while i < len(lines) and lines[i].strip() != "```":
                body.append(lines[i])
                i += 1
            block = Block(path, start, lang, "\n".join(body) + "\n", pending)
            pending = []
            if lang == OUTPUT_LANG:
                if previous is None or previous.lang not in RUNNABLE_LANGS or previous.output:
                    raise OrphanOutput(f"{block.where}: a ```text block must directly follow "
                                       "the python, bash or cpp block whose output it shows")
                previous.output = block
                previous = None
            else:
                blocks.append(block)
                previous = block
        elif stripped:
            pending = []
            previous = None
        i += 1
    return blocks


def shell_commands(text: str) -> List[str]:
    """Logical lines of a shell block (backslash continuations joined)."""
    out, current = [], ""
    for raw in text.splitlines():
        line = raw.rstrip()
        if line.endswith("\\"):
            current += line[:-1] + " "
            continue
        current += line
        if current.strip():
            out.append(current.strip())
        current = ""
    return out


# ------------------------------------------------------------------ output comparison

_NUMBER = r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?"
_BOUNDED_NUMBER = rf"(?<![\w.]){_NUMBER}(?![\w.])"
_TOKEN = re.compile(rf"(?P<ellipsis>\.\.\.)|(?P<number>{_BOUNDED_NUMBER})")


def _normalize(text: str) -> str:
    lines = [line.rstrip() for line in text.replace("\r\n", "\n").split("\n")]
    while lines and not lines[0]:
        lines.pop(0)
    while lines and not lines[-1]:
        lines.pop()
    return "\n".join(lines)


def _literal(text: str) -> str:
    out = []
    for piece in re.split(r"(\s+)", text):
        if not piece:
            continue
        if piece.isspace():
            newlines = piece.count("\n")
            out.append(r"[ \t]*(?:\n[ \t]*)" + f"{{{newlines}}}" if newlines else r"[ \t]+")
        else:
            out.append(re.escape(piece))
    return "".join(out)


def half_unit(shown: str) -> float:
    """Half a unit of the last digit of a number as written: 8.0036 -> 5e-5,
    1.5e-06 -> 5e-8, 6001 -> 0.5."""
    mantissa, _, exponent = shown.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (int(exponent or 0) - decimals)


def match_output(expected: str, actual: str) -> Optional[str]:
    """None if ``actual`` is what ``expected`` shows (module docstring), else why not."""
    expected, actual = _normalize(expected), _normalize(actual)
    pattern, shown, pos = [], [], 0
    for token in _TOKEN.finditer(expected):
        pattern.append(_literal(expected[pos:token.start()]))
        if token.group("ellipsis"):
            pattern.append(r"[\s\S]*?")
        else:
            pattern.append(f"({_BOUNDED_NUMBER})")
            shown.append(token.group("number"))
        pos = token.end()
    pattern.append(_literal(expected[pos:]))
    found = re.fullmatch("".join(pattern), actual)
    diff = "\n".join(difflib.unified_diff(expected.splitlines(), actual.splitlines(),
                                          "shown", "printed", lineterm=""))
    if found is None:
        return f"the printed text differs from the one shown:\n{diff}"
    for text, printed in zip(shown, found.groups()):
        if abs(float(printed) - float(text)) > half_unit(text) * (1.0 + 1e-9):
            return f"printed {printed} where the page shows {text}:\n{diff}"
    return None


def check_output(block: Block, printed: str) -> None:
    if block.output is None:
        return
    problem = match_output(block.output.text, printed)
    assert problem is None, f"{block.output.where}: {problem}"


# ------------------------------------------------------------------ running


def _env():
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    env["MPLBACKEND"] = "Agg"
    return env


def _argv(words: List[str]) -> Optional[List[str]]:
    if words[:1] == ["auvtrack"]:
        return [str(SCRIPT)] + words[1:]
    if words[:3] == ["python", "-m", "auvtrack"]:
        return [sys.executable, "-m", "auvtrack"] + words[3:]
    return None


def run_shell_command(command: str, cwd: Path, where: str) -> Optional[str]:
    """Run one documented command if it is an auvtrack command; returns what it printed
    (stdout, then stderr), or None if it is not one this test runs."""
    if command in QUICK_START:
        return None
    expected = 0
    match = EXIT.search(command)
    if match:
        expected = int(match.group(1))
        command = command[: match.start()]
    words = shlex.split(command, comments=True)
    argv = _argv(words) if words else None
    if argv is None:
        return None
    proc = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, env=_env(),
                          timeout=900)
    assert proc.returncode == expected, (
        f"{where}: `{command}` exited {proc.returncode}, expected {expected}\n"
        f"stdout:\n{proc.stdout[-2000:]}\nstderr:\n{proc.stderr[-2000:]}")
    if expected:
        assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, \
            f"{where}: `{command}`: the error must be one line:\n{proc.stderr}"
    else:
        assert "Traceback" not in proc.stderr, f"{where}: `{command}`:\n{proc.stderr}"
    return proc.stdout + proc.stderr


def run_document(path: Path, cwd: Path) -> Dict[str, int]:
    """Run every example of one file; returns how many blocks or commands ran and how many
    shown outputs were compared."""
    namespace: Dict[str, object] = {"__name__": f"doc_{path.stem}"}
    counts = {"executed": 0, "outputs": 0}
    old = os.getcwd()
    os.chdir(cwd)
    try:
        for block in parse_blocks(path):
            if "skip" in block.markers:
                assert block.output is None, f"{block.where}: a skipped block shows output"
                continue
            files = [m.split(None, 1)[1] for m in block.markers if m.startswith("file ")]
            if files:
                (cwd / files[0]).write_text(block.text, encoding="utf-8")
                continue
            if block.lang == "python":
                code = compile(block.text, block.where, "exec")
                printed = io.StringIO()
                try:
                    with contextlib.redirect_stdout(printed):
                        exec(code, namespace)  # noqa: S102 - documentation examples
                except Exception as exc:  # pragma: no cover - reported as a failure
                    raise AssertionError(f"{block.where}: python example failed: "
                                         f"{type(exc).__name__}: {exc}") from exc
                counts["executed"] += 1
                check_output(block, printed.getvalue())
            elif block.lang in SHELL_LANGS:
                printed_all = []
                for command in shell_commands(block.text):
                    printed = run_shell_command(command, cwd, block.where)
                    if printed is None:
                        assert block.output is None, (
                            f"{block.where}: output is shown for `{command}`, which this "
                            "test does not run")
                        continue
                    counts["executed"] += 1
                    printed_all.append(printed)
                check_output(block, "".join(printed_all))
            else:
                continue
            counts["outputs"] += block.output is not None
    finally:
        os.chdir(old)
        import matplotlib.pyplot as plt

        plt.close("all")
    return counts


@pytest.mark.parametrize("path", DOC_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_examples_run(path, tmp_path):
    counts = run_document(path, tmp_path)
    if path.name in MUST_RUN and path.name != "cpp.md":
        assert counts["executed"] > 0, f"{path.name}: no runnable example found"
    if path.name in MUST_SHOW_OUTPUT:
        assert counts["outputs"] > 0, f"{path.name}: no checked output shown"


def test_readme_quick_start_is_the_two_skipped_commands():
    readme = ROOT / "README.md"
    commands = [c for b in parse_blocks(readme) if b.lang == "bash"
                for c in shell_commands(b.text)]
    for command in QUICK_START:
        assert command in commands, f"README quick start changed: {command!r} not found"
    assert len([c for c in commands if c.startswith("bash .ci/setup")]) == 2


def test_parser_sees_markers_and_continuations(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text("text\n<!-- doctest: skip -->\n```python\nraise SystemExit\n```\n\n"
                   "```bash\nauvtrack --version \\\n  --help   # exit 0\n```\n\n"
                   "```text\nauvtrack 0.1.0\n```\n")
    blocks = parse_blocks(doc)
    assert [b.lang for b in blocks] == ["python", "bash"]
    assert blocks[0].markers == ["skip"] and blocks[1].markers == []
    assert shell_commands(blocks[1].text) == ["auvtrack --version    --help   # exit 0"]
    assert blocks[0].output is None and blocks[1].output.text == "auvtrack 0.1.0\n"


def test_parser_rejects_an_output_block_after_prose(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text("```python\nprint(1)\n```\n\nprints:\n\n```text\n1\n```\n")
    with pytest.raises(OrphanOutput):
        parse_blocks(doc)


@pytest.mark.parametrize("shown, printed", [
    ("F_uR = 8.0036 N", "F_uR = 8.003610246290356 N"),
    ("x = -1.5e-06 m", "x = -1.4987e-06 m"),
    ("peak 8380 N", "peak 8379.6 N"),
    ("a    b  1.000", "a b 1.0004"),
    ("(6001,) [0.  0.1]", "(6001,) [0.  0.1]"),
    ("path .../auvtrack/fmus/AUVPlant.fmu\nend", "path /x/y/auvtrack/fmus/AUVPlant.fmu\nend"),
    ("m11=215, m22=265", "m11=215, m22=265\n\n"),
])
def test_output_matches(shown, printed):
    assert match_output(shown, printed) is None


@pytest.mark.parametrize("shown, printed", [
    ("F_uR = 8.0036 N", "F_uR = 8.0037 N"),        # off by more than the shown digit
    ("x = -1.5e-06 m", "x = 1.5e-06 m"),           # sign
    ("x = 1e-11 rad", "x = -4.6e-09 rad"),         # a claimed size the code does not give
    ("from t = 42.5 s", "from t = never s"),       # text
    ("m11=215", "m11=215, m22=265"),               # missing text
    ("6001", "6002"),                              # integers are exact
    ("m11 = 215 kg", "m11=215"),                    # words must match
])
def test_output_mismatches_are_found(shown, printed):
    assert match_output(shown, printed) is not None


def test_half_unit():
    assert half_unit("8.0036") == pytest.approx(5e-5)
    assert half_unit("1.5e-06") == pytest.approx(5e-8)
    assert half_unit("6001") == 0.5
    assert half_unit("2e3") == 500.0


# ------------------------------------------------------------------ C++


def _cpp_blocks():
    return [b for path in DOC_FILES for b in parse_blocks(path)
            if b.lang in ("cpp", "c++") and "skip" not in b.markers
            and re.search(r"\bint\s+main\s*\(", b.text)]


def test_cpp_guide_shows_the_built_example():
    """docs/cpp.md's complete example is examples/cpp, which CI builds against the
    installed package and runs."""
    texts = [b.text for b in parse_blocks(ROOT / "docs" / "cpp.md")]
    for name in ("paper_scenario.cpp", "CMakeLists.txt"):
        source = (ROOT / "examples" / "cpp" / name).read_text(encoding="utf-8")
        assert source in texts, f"docs/cpp.md must show examples/cpp/{name} verbatim"


def _installed_prefix():
    candidates = [os.environ.get("AUVTRACK_CPP_PREFIX"), str(ROOT / "build" / "ci" / "install")]
    for prefix in filter(None, candidates):
        if list(Path(prefix).glob("lib*/cmake/auvtrack/auvtrackConfig.cmake")):
            return prefix
    return None


def test_cpp_examples_compile_and_run(tmp_path):
    blocks = _cpp_blocks()
    assert blocks, "no C++ example with main() found"
    prefix = _installed_prefix()
    if prefix is None:
        pytest.skip("no installed auvtrack C++ package (CI installs one into build/ci/install; "
                    "or set AUVTRACK_CPP_PREFIX)")
    cmake = shutil.which("cmake")
    assert cmake, "cmake not found"
    project = tmp_path / "project"
    project.mkdir()
    lines = ["cmake_minimum_required(VERSION 3.18)", "project(doc_examples LANGUAGES C CXX)",
             "find_package(auvtrack CONFIG REQUIRED)"]
    names = []
    for k, block in enumerate(blocks):
        name = f"example_{k}"
        (project / f"{name}.cpp").write_text(block.text, encoding="utf-8")
        lines.append(f"add_executable({name} {name}.cpp)")
        lines.append(f"target_link_libraries({name} PRIVATE auvtrack::auvtrack)")
        names.append((name, block))
    (project / "CMakeLists.txt").write_text("\n".join(lines) + "\n")
    build = tmp_path / "build"
    generator = ["-G", "Ninja"] if shutil.which("ninja") else []
    for cmd in ([cmake, "-S", project, "-B", build, *generator, "-DCMAKE_BUILD_TYPE=Release",
                 f"-DCMAKE_PREFIX_PATH={prefix}"],
                [cmake, "--build", build, "-j", "2"]):
        proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                              timeout=1800)
        assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    for name, block in names:
        proc = subprocess.run([str(build / name)], capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, (f"{block.where}: exit {proc.returncode}\n"
                                      f"{proc.stdout}{proc.stderr}")
        assert proc.stdout.strip(), f"{block.where}: printed nothing"
        check_output(block, proc.stdout + proc.stderr)
