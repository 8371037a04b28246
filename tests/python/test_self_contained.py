"""Everything auvtrack ships speaks for itself: no references a user cannot follow.

A user has the README, the documentation, the changelog, the command's help, the
docstrings and type stubs, the installed C++ headers, the report ``auvtrack paper``
writes, the FMUs' documentation and the benchmark's output. None of these may point to
the design documents or the development tickets the project was built from, or to
revisions of its history: the documentation states everything itself (docs/theory.md,
docs/paper.md) and the history is in CHANGELOG.md, told without revision numbers.

Each surface is gathered from the product itself (the parser of the installed command,
the installed package's modules, the shipped FMUs, a report generated here), so a new
command, module or FMU is scanned without changing this file.

Forbidden (``FORBIDDEN``): the word SPEC (the design document) or "section N of the
spec"; the developers' guide (DEVELOPERS.md); tickets ("issue 2", "issues #3", "#12");
git revisions, i.e. words of 7-40 hexadecimal digits holding both a digit and a letter,
except inside a GUID (8-4-4-4-12) or after ``0x``.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import os
import pkgutil
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Dict, Iterator, List, Tuple

import pytest

import auvtrack

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = Path(sys.executable).with_name("auvtrack")

FORBIDDEN: Dict[str, re.Pattern[str]] = {
    "design document (SPEC)": re.compile(r"\bSPEC(?:\.md)?\b|\bsection\s+\d+\s+of\s+the\s+spec\b"
                                         r"|\bspec(?:\.md)?,?\s+section\b", re.IGNORECASE),
    "developers' guide": re.compile(r"DEVELOPERS(?:\.md)?\b|\bdevelopers'?\s+guide\b",
                                    re.IGNORECASE),
    "ticket number": re.compile(r"\b(?:issue|ticket|bug)s?\s*#?\s*\d+\b|(?<![\w&#/])#\d+\b",
                                re.IGNORECASE),
}
_HEX = re.compile(r"(?<![\w-])(?:0x)?[0-9a-fA-F]{7,40}(?![\w-])")
_GUID = re.compile(r"\{?[0-9a-fA-F]{8}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-"
                   r"[0-9a-fA-F]{12}\}?")


def _revisions(text: str) -> List[str]:
    """Words that look like git revisions (see the module docstring)."""
    text = _GUID.sub(" ", text)
    found = []
    for match in _HEX.finditer(text):
        word = match.group(0)
        if word.lower().startswith("0x"):
            continue
        if re.search(r"\d", word) and re.search(r"[a-fA-F]", word):
            found.append(word)
    return found


def offences(text: str) -> List[str]:
    """Every forbidden reference in ``text``, each with its line."""
    out = []
    for number, line in enumerate(text.splitlines(), 1):
        for what, pattern in FORBIDDEN.items():
            for match in pattern.finditer(line):
                out.append(f"line {number}: {what}: {match.group(0)!r} in {line.strip()[:160]!r}")
        for word in _revisions(line):
            out.append(f"line {number}: revision-like {word!r} in {line.strip()[:160]!r}")
    return out


def assert_self_contained(surface: str, text: str) -> None:
    assert text.strip(), f"{surface}: nothing to scan"
    found = offences(text)
    assert not found, f"{surface} refers to what does not ship:\n  " + "\n  ".join(found)


# ------------------------------------------------------------------ the scanner itself


@pytest.mark.parametrize("text", [
    "see SPEC section 4", "SPEC.md section 9 lists", "(section 3 of the spec)",
    "as DEVELOPERS.md says", "Issue 2 asks for 100x", "fixed in #12", "issues #3 and 4",
    "until commit 84f53dd this page", "at c3975d5", "2db69e2",
    "0123456789abcdef0123456789abcdef01234567",
])
def test_scanner_finds(text):
    assert offences(text)


@pytest.mark.parametrize("text", [
    "docs/theory.md#reference-generator", "the paper's section 6", "eq. 23 gives 0.1 m/s",
    "x_e = 1.2e-06 m", "1987 solver steps", "guid {12345678-abcd-4ef0-9abc-0123456789ab}",
    "checksum 0xdeadbeef12", "&#160;", "decade 1234567", "face cafe", "fig03_F_u.png",
    "the specification of FMI 2.0", "inspect the spectrum",
])
def test_scanner_passes(text):
    assert not offences(text)


# ------------------------------------------------------------------ documentation files


def _documents() -> List[Path]:
    return [ROOT / "README.md", ROOT / "CHANGELOG.md"] + sorted((ROOT / "docs").glob("*.md"))


@pytest.mark.parametrize("path", _documents(), ids=lambda p: str(p.relative_to(ROOT)))
def test_documents(path):
    assert path.exists(), f"{path.relative_to(ROOT)} is missing"
    assert_self_contained(str(path.relative_to(ROOT)), path.read_text(encoding="utf-8"))


def test_license_is_bsd_3_clause():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert "BSD 3-Clause License" in text
    assert "Copyright (c) 2026, the auvtrack developers" in text
    assert "Neither the name of the copyright holder" in text


# ------------------------------------------------------------------ command help


def _commands() -> List[Tuple[str, ...]]:
    """Every command path of the installed ``auvtrack`` parser: (), ("paper",), ..."""
    from auvtrack.cli import build_parser

    found: List[Tuple[str, ...]] = []

    def walk(parser: argparse.ArgumentParser, words: Tuple[str, ...]) -> None:
        found.append(words)
        for action in parser._actions:  # argparse has no public accessor for subparsers
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, words + (name,))

    walk(build_parser(), ())
    return found


def test_every_command_is_found():
    commands = _commands()
    assert len(commands) >= 5 and () in commands and ("paper",) in commands


@pytest.mark.parametrize("words", _commands(), ids=lambda w: " ".join(("auvtrack",) + w))
def test_command_help(words):
    proc = subprocess.run([str(SCRIPT), *words, "--help"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert_self_contained("auvtrack " + " ".join(words) + " --help", proc.stdout + proc.stderr)


# ------------------------------------------------------------------ docstrings and stubs


def _modules() -> List[str]:
    names = ["auvtrack"]
    for info in pkgutil.walk_packages(auvtrack.__path__, "auvtrack."):
        if info.name.split(".")[-1] == "__main__":
            continue  # importing it runs the command
        names.append(info.name)
    assert "auvtrack._core" in names
    return sorted(names)


def _docstrings(module_name: str) -> Iterator[Tuple[str, str]]:
    module = importlib.import_module(module_name)
    yield module_name, module.__doc__ or ""
    for attr in dir(module):
        if attr.startswith("_"):
            continue
        obj = getattr(module, attr)
        home = getattr(obj, "__module__", None) or ""
        if not (inspect.isclass(obj) or inspect.isroutine(obj)) or not home.startswith("auvtrack"):
            continue
        yield f"{module_name}.{attr}", obj.__doc__ or ""
        if inspect.isclass(obj):
            for member, value in vars(obj).items():
                if member.startswith("_") and member != "__init__":
                    continue
                if isinstance(value, (staticmethod, classmethod)):
                    value = value.__func__
                doc = getattr(value, "__doc__", None)
                if isinstance(value, property) and not doc and value.fget is not None:
                    doc = value.fget.__doc__
                if isinstance(doc, str):
                    yield f"{module_name}.{attr}.{member}", doc


@pytest.mark.parametrize("module_name", _modules())
def test_docstrings(module_name):
    problems = []
    for name, doc in _docstrings(module_name):
        for found in offences(doc):
            problems.append(f"{name}: {found}")
    assert not problems, "docstrings refer to what does not ship:\n  " + "\n  ".join(problems)


def test_type_stubs():
    stub = Path(auvtrack.__file__).with_name("_core.pyi")
    assert stub.exists(), "the installed package has no _core.pyi"
    assert_self_contained(str(stub.name), stub.read_text(encoding="utf-8"))


# ------------------------------------------------------------------ C++ headers


@pytest.mark.parametrize("header", sorted((ROOT / "cpp" / "include" / "auvtrack").glob("*.hpp")),
                         ids=lambda p: p.name)
def test_installed_headers(header):
    assert_self_contained(f"cpp/include/auvtrack/{header.name}", header.read_text(encoding="utf-8"))


# ------------------------------------------------------------------ generated report


@pytest.fixture(scope="module")
def paper_output(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    env = dict(os.environ, MPLBACKEND="Agg")
    start = time.perf_counter()
    proc = subprocess.run([str(SCRIPT), "paper", "--out", str(out)], capture_output=True,
                          text=True, env=env, timeout=900)
    elapsed = time.perf_counter() - start
    assert proc.returncode == 0, proc.stderr
    print(f"auvtrack paper took {elapsed:.1f} s")  # about 35 s on the 2-core CI machine
    return out, proc.stdout + proc.stderr


def test_generated_report(paper_output):
    out, printed = paper_output
    assert_self_contained("auvtrack paper (terminal output)", printed)
    assert_self_contained("report.md written by auvtrack paper",
                          (out / "report.md").read_text(encoding="utf-8"))


# ------------------------------------------------------------------ FMU documentation


def _fmu_names() -> List[str]:
    import auvtrack.fmu

    return list(auvtrack.fmu.names())


@pytest.mark.parametrize("page", sorted((ROOT / "fmu").glob("*/description.html")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_fmu_description_sources(page):
    assert_self_contained(str(page.relative_to(ROOT)), page.read_text(encoding="utf-8"))


@pytest.mark.parametrize("fmi_version", [2, 3])
@pytest.mark.parametrize("name", _fmu_names())
def test_built_fmu_documentation(name, fmi_version):
    import auvtrack.fmu

    with zipfile.ZipFile(auvtrack.fmu.path(name, fmi_version=fmi_version)) as archive:
        docs = [n for n in archive.namelist() if n.startswith("documentation/")
                and not n.endswith("/")]
        assert docs, f"{name}.fmu has no documentation/"
        for member in docs:
            assert_self_contained(f"{name}.fmu:{member}",
                                  archive.read(member).decode("utf-8", errors="replace"))
        root = ET.fromstring(archive.read("modelDescription.xml"))
    descriptions = [f"{element.tag} {element.get('name', '')}: {element.get('description')}"
                    for element in root.iter() if element.get("description")]
    assert descriptions, f"{name}.fmu: modelDescription.xml has no descriptions"
    assert_self_contained(f"{name}.fmu:modelDescription.xml (descriptions)",
                          "\n".join(descriptions))


# ------------------------------------------------------------------ benchmark output


BENCHMARK = ROOT / "benchmarks" / "bench_closed_loop.py"


def test_benchmark_help():
    proc = subprocess.run([sys.executable, str(BENCHMARK), "--help"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert_self_contained("benchmarks/bench_closed_loop.py --help", proc.stdout)


def test_benchmark_output(tmp_path):
    """A short run of the benchmark (20 s of the scenario, one repetition each, without the
    slow numpy-array baseline): what it prints around the figures."""
    proc = subprocess.run([sys.executable, str(BENCHMARK), "--repeat", "1", "--repeat-scipy",
                           "1", "--t-end", "20", "--no-numpy-style", "--no-reference"],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert_self_contained("benchmarks/bench_closed_loop.py (output)", proc.stdout + proc.stderr)
