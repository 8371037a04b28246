"""The FMU binaries are self-contained: readelf shows no NEEDED library beyond glibc's
(libc, libm and the loader libraries glibc splits out) except exactly those configure
reported (runtime-dependencies.txt: an MPI-enabled SUNDIALS, Debian 13), the C++ runtime
and libgcc are linked statically, and only the FMI functions of the binary's version are
exported (all of fmi2Functions.h / fmi3Functions.h: every test runs for both builds).
Built on Debian 12 they need nothing newer than glibc 2.28
(docs/fmu.md#supported-platforms)."""

from __future__ import annotations

import pathlib
import re
import shutil
import subprocess
import sys
import zipfile

import fmpy
import pytest

# glibc itself: libc, libm and the libraries it splits out (loader, dl, pthread, rt).
GLIBC = re.compile(r"^(libc\.so\.6|libm\.so\.6|ld-linux[-\w.]*\.so\.\d+|libdl\.so\.2|"
                   r"libpthread\.so\.0|librt\.so\.1)$")


def tool(name):
    path = shutil.which(name)
    if path is None:
        pytest.fail(f"{name} (binutils) is needed for the binary checks")
    return path


class Binaries(dict):
    """{name: extracted .so} of one FMI version (`version`)."""
    version = 2


@pytest.fixture(scope="module")
def binaries(fmus_any, tmp_path_factory):
    out = Binaries()
    d = tmp_path_factory.mktemp("so")
    for name, fmu in fmus_any.items():
        with zipfile.ZipFile(fmu) as z:
            out.version = 3 if 'fmiVersion="3.0"' in z.read("modelDescription.xml").decode() else 2
            platform = "linux64" if out.version == 2 else "x86_64-linux"
            target = d / f"{name}.so"
            target.write_bytes(z.read(f"binaries/{platform}/{name}.so"))
        out[name] = target
    return out


def reported_dependencies(fmu_folder: pathlib.Path):
    f = fmu_folder / "runtime-dependencies.txt"
    assert f.is_file(), f"{f} (written by configure) is missing"
    return {line.strip() for line in f.read_text().splitlines() if line.strip()}


def fmi_function_names(version: int = 2):
    header = pathlib.Path(fmpy.__file__).parent / "c-code" / f"fmi{version}Functions.h"
    return set(re.findall(rf"#define (fmi{version}\w+)\s+fmi{version}FullName\(",
                          header.read_text()))


def test_needed_libraries_are_glibc_plus_exactly_the_reported_ones(binaries, fmu_folder):
    reported = reported_dependencies(fmu_folder)
    for name, so in binaries.items():
        out = subprocess.run([tool("readelf"), "-d", str(so)], capture_output=True, text=True,
                             check=True).stdout
        needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^]]+)\]", out))
        assert needed, out
        extra = {n for n in needed if not GLIBC.match(n)}
        assert extra == reported, (name, sorted(needed), sorted(reported))
        assert not any(n.startswith(("libstdc++", "libgcc_s", "libsundials")) for n in needed)


def test_no_libstdcxx_or_libgcc_symbol_versions(binaries):
    for name, so in binaries.items():
        out = subprocess.run([tool("readelf"), "-V", "-W", str(so)], capture_output=True,
                             text=True, check=True).stdout
        for tag in ("GLIBCXX_", "CXXABI_", "GCC_"):
            assert tag not in out, (name, tag)


def reported_extra_allowed(symbols):
    """Symbols of a reported runtime dependency (MPI) are the only non-glibc ones allowed."""
    return all(u.startswith(("MPI_", "ompi_", "PMPI_")) for u in symbols)


def test_only_the_fmi_functions_are_exported(binaries, fmu_folder):
    mpi = bool(reported_dependencies(fmu_folder))
    expected = fmi_function_names(binaries.version)
    # FMI 2.0: 25 common + 10 model exchange + 9 co-simulation; FMI 3.0: the whole API
    assert len(expected) == (44 if binaries.version == 2 else 75)
    for name, so in binaries.items():
        out = subprocess.run([tool("nm"), "-D", "--defined-only", str(so)], capture_output=True,
                             text=True, check=True).stdout
        exported = {line.split()[-1] for line in out.splitlines() if line.strip()}
        assert exported == expected, (name, sorted(exported ^ expected))
        # every strong undefined symbol is resolved by glibc (versioned GLIBC_*); weak
        # ones (transactional-memory and profiling hooks) may stay unresolved
        out = subprocess.run([tool("nm"), "-D", "--undefined-only", str(so)],
                             capture_output=True, text=True, check=True).stdout
        strong = [line.split()[-1] for line in out.splitlines() if line.split()[:1] == ["U"]]
        assert strong
        not_glibc = [u for u in strong if "@GLIBC_" not in u]
        assert not_glibc == [] or (mpi and reported_extra_allowed(not_glibc)), (name, not_glibc)


# The oldest glibc the binaries built on Debian 12 may need (docs/fmu.md#supported-platforms).
GLIBC_MAX = (2, 28)


def os_release():
    f = pathlib.Path("/etc/os-release")
    if not f.is_file():
        return {}
    pairs = (line.split("=", 1) for line in f.read_text().splitlines() if "=" in line)
    return {k: v.strip().strip('"') for k, v in pairs}


def glibc_versions(so):
    """The GLIBC_x.y[.z] versions of the dynamic symbols objdump -T lists."""
    out = subprocess.run([tool("objdump"), "-T", str(so)], capture_output=True, text=True,
                         check=True).stdout
    return {tuple(int(p) for p in v.split(".")) for v in re.findall(r"\bGLIBC_([\d.]+)\b", out)}


def test_glibc_versions_are_parsed():
    # the parser the glibc 2.28 check relies on, on this interpreter (needs glibc)
    versions = glibc_versions(sys.executable)
    assert versions and all(len(v) >= 2 for v in versions), versions
    assert (2, 2, 5) in versions  # x86_64's base version, always among them


def test_binaries_need_at_most_glibc_2_28_on_debian_12(binaries, fmu_folder):
    if reported_dependencies(fmu_folder):
        pytest.skip("SUNDIALS is MPI-enabled: the FMUs need this machine's libmpi, and with "
                    "it its glibc, anyway (docs/fmu.md states the requirement)")
    release = os_release()
    if (release.get("ID"), release.get("VERSION_ID")) != ("debian", "12"):
        pytest.skip(f"the glibc 2.28 target is checked on Debian 12 ({release.get('PRETTY_NAME')})")
    for name, so in binaries.items():
        versions = glibc_versions(so)
        assert versions, name
        too_new = sorted(v for v in versions if v[:2] > GLIBC_MAX)
        assert too_new == [], (
            f"{name} needs glibc {'.'.join(map(str, too_new[-1]))}: the portable build "
            f"(zig, AUVTRACK_PORTABLE_FMUS) was not used; see docs/fmu.md#supported-platforms")


def test_math_functions_come_from_glibc(binaries):
    # A private copy of libm (e.g. the weak sin/cos/exp of zig's compiler_rt) would make
    # the FMUs' numbers differ from the Python module's and from the reference CSVs.
    for name, so in binaries.items():
        out = subprocess.run([tool("nm"), "-D", "--undefined-only", str(so)],
                             capture_output=True, text=True, check=True).stdout
        imported = {line.split()[-1].split("@")[0] for line in out.splitlines()
                    if "@GLIBC_" in line}
        assert {"sin", "cos", "exp", "pow", "atan2"} <= imported, (name, sorted(imported))


def test_unloading_a_binary_leaves_no_exit_handler_behind(binaries):
    # Static destructors registered by the binary must run when it is unloaded (dlclose,
    # as fmpy does after each simulation), not at process exit into unmapped code.
    script = ("import ctypes, sys, _ctypes\n"
              "for path in sys.argv[1:]:\n"
              "    _ctypes.dlclose(ctypes.CDLL(path)._handle)\n"
              "print('unloaded')\n")
    run = subprocess.run([sys.executable, "-c", script, *map(str, binaries.values())],
                         capture_output=True, text=True, timeout=60)
    assert (run.returncode, run.stdout.strip()) == (0, "unloaded"), run
