"""Every code example in README.md and docs/*.md runs, so the documentation cannot rot.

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

The README's two quick-start commands (set up the machine, then run ``auvtrack paper``
or the whole test suite) are never run here: the test command would call itself. They
are listed explicitly in QUICK_START and checked to be present.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List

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

MARKER = re.compile(r"^<!--\s*doctest:\s*(.*?)\s*-->$")
EXIT = re.compile(r"\s+#\s*exit\s+(\d+)\s*$")


@dataclass
class Block:
    path: Path
    line: int  # 1-based line of the opening fence
    lang: str
    text: str
    markers: List[str] = field(default_factory=list)

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def parse_blocks(path: Path) -> List[Block]:
    blocks: List[Block] = []
    lines = path.read_text(encoding="utf-8").splitlines()
    i = 0
    pending: List[str] = []
    while i < len(lines):
        stripped = lines[i].strip()
        marker = MARKER.match(stripped)
        if marker:
            pending.append(marker.group(1))
        elif stripped.startswith("```"):
            lang = stripped[3:].strip().lower()
            start = i + 1
            i += 1
            body = []
            while i < len(lines) and lines[i].strip() != "```":
                body.append(lines[i])
                i += 1
            blocks.append(Block(path, start, lang, "\n".join(body) + "\n", pending))
            pending = []
        elif stripped:
            pending = []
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


def _env():
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    env["MPLBACKEND"] = "Agg"
    return env


def run_shell_command(command: str, cwd: Path, where: str) -> bool:
    """Run one documented command if it is an auvtrack command; True if it ran."""
    if command in QUICK_START:
        return False
    expected = 0
    match = EXIT.search(command)
    if match:
        expected = int(match.group(1))
        command = command[: match.start()]
    words = shlex.split(command, comments=True)
    if not words:
        return False
    if words[0] == "auvtrack":
        argv = [str(SCRIPT)] + words[1:]
    elif words[:3] == ["python", "-m", "auvtrack"]:
        argv = [sys.executable, "-m", "auvtrack"] + words[3:]
    else:
        return False
    proc = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, env=_env(),
                          timeout=900)
    assert proc.returncode == expected, (
        f"{where}: `{command}` exited {proc.returncode}, expected {expected}\n"
        f"stdout:\n{proc.stdout[-2000:]}\nstderr:\n{proc.stderr[-2000:]}")
    if expected:
        assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, \
            f"{where}: `{command}`: the error must be one line:\n{proc.stderr}"
    return True


def run_document(path: Path, cwd: Path) -> int:
    """Run every example of one file; returns how many blocks or commands ran."""
    namespace: Dict[str, object] = {"__name__": f"doc_{path.stem}"}
    executed = 0
    old = os.getcwd()
    os.chdir(cwd)
    try:
        for block in parse_blocks(path):
            if "skip" in block.markers:
                continue
            files = [m.split(None, 1)[1] for m in block.markers if m.startswith("file ")]
            if files:
                (cwd / files[0]).write_text(block.text, encoding="utf-8")
                continue
            if block.lang == "python":
                code = compile(block.text, block.where, "exec")
                try:
                    exec(code, namespace)  # noqa: S102 - documentation examples
                except Exception as exc:  # pragma: no cover - reported as a failure
                    raise AssertionError(f"{block.where}: python example failed: "
                                         f"{type(exc).__name__}: {exc}") from exc
                executed += 1
            elif block.lang in ("bash", "sh", "shell", "console"):
                for command in shell_commands(block.text):
                    executed += run_shell_command(command, cwd, block.where)
    finally:
        os.chdir(old)
        import matplotlib.pyplot as plt

        plt.close("all")
    return executed


@pytest.mark.parametrize("path", DOC_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_examples_run(path, tmp_path):
    executed = run_document(path, tmp_path)
    if path.name in MUST_RUN and path.name != "cpp.md":
        assert executed > 0, f"{path.name}: no runnable example found"


def test_readme_quick_start_is_the_two_skipped_commands():
    readme = ROOT / "README.md"
    commands = [c for b in parse_blocks(readme) if b.lang == "bash"
                for c in shell_commands(b.text)]
    for command in QUICK_START:
        assert command in commands, f"README quick start changed: {command!r} not found"


def test_parser_sees_markers_and_continuations(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text("text\n<!-- doctest: skip -->\n```python\nraise SystemExit\n```\n\n"
                   "```bash\nauvtrack --version \\\n  --help   # exit 0\n```\n")
    blocks = parse_blocks(doc)
    assert [b.lang for b in blocks] == ["python", "bash"]
    assert blocks[0].markers == ["skip"] and blocks[1].markers == []
    assert shell_commands(blocks[1].text) == ["auvtrack --version    --help   # exit 0"]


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
