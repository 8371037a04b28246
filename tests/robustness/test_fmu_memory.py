"""Loading and unloading an FMU binary must not grow the heap.

Each fmpy instance loads the binary (dlopen) and fmi2FreeInstance unloads it (dlclose).
The binaries carry libstdc++ statically; its exception emergency pool (about 72 kB,
allocated when the binary is loaded) is freed again when it is unloaded
(fmu/common/unload.cpp). Measured with glibc's mallinfo2 (bytes in use by malloc) in a
child process: after a warm-up, further load/run/unload cycles may only grow the heap by
much less than one pool each (glibc keeps a few hundred bytes of loader bookkeeping
once; Python's own allocations vary by a few kB).
"""

from __future__ import annotations

import ctypes

import pytest
from fmu_robustness import NAMES, Fmu, child_main, emit, run_child

WARMUP, CYCLES = 5, 60
POOL = 72 * 1024  # what every cycle leaked before


class _MallInfo2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in (
        "arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks",
        "fordblks", "keepcost")]


def _in_use() -> int:
    libc = ctypes.CDLL(None)
    libc.mallinfo2.restype = _MallInfo2
    info = libc.mallinfo2()
    return int(info.uordblks + info.hblkhd)


def load_cycles(name: str, warmup: int, cycles: int) -> None:
    import gc

    def cycle():
        inst = Fmu(name)
        inst.initialize(dict(F_u=30.0) if name == "AUVPlant" else None)
        for k in range(3):
            inst.advance(k * 0.1, 0.1)
        inst.call(inst.fmu.terminate)
        inst.free()  # fmi2FreeInstance and dlclose

    for _ in range(warmup):
        cycle()
    gc.collect()
    before = _in_use()
    for _ in range(cycles):
        cycle()
    gc.collect()
    emit({"case": name, "growth": _in_use() - before})


@pytest.mark.parametrize("name", NAMES)
def test_loading_and_unloading_does_not_grow_the_heap(name):
    [record] = run_child(__file__, "load_cycles", dict(name=name, warmup=WARMUP, cycles=CYCLES))
    # before the fix: CYCLES * POOL = 4.3 MB; allow a tenth of one pool per cycle
    assert record["growth"] < CYCLES * POOL / 10, record


def test_simulate_fmu_in_a_loop_does_not_grow_the_heap():
    [record] = run_child(__file__, "simulate_loop", dict(warmup=WARMUP, cycles=30))
    assert record["growth"] < 30 * POOL / 10, record


def simulate_loop(warmup: int, cycles: int) -> None:
    import gc

    from fmpy import extract, simulate_fmu
    from fmu_robustness import fmu_path
    folder = extract(fmu_path("AUVClosedLoop"))
    for _ in range(warmup):
        simulate_fmu(folder, stop_time=1.0, output_interval=0.5)
    gc.collect()
    before = _in_use()
    for _ in range(cycles):
        simulate_fmu(folder, stop_time=1.0, output_interval=0.5)
    gc.collect()
    emit({"case": "simulate_fmu", "growth": _in_use() - before})


if __name__ == "__main__":
    child_main(globals())
