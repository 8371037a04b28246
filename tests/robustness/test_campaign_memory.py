"""A stored campaign without trajectories holds no more memory after 2,000 runs than after
the first chunks: nothing of a finished run (its SimulationResult, its rows) stays in the
process once its chunk is on disk."""

from __future__ import annotations

import tracemalloc

import pytest

import auvtrack as at
from auvtrack import dist
from auvtrack.campaign import _storage

pytest.importorskip("pyarrow")

RUNS = 2000
# A SimulationResult of a 5 s run at dt = 0.1 s holds about 40 arrays of 51 points
# (16 kB); keeping every run's would add some 30 MB, its row alone about 1 MB.
GROWTH_BOUND = 1_000_000  # bytes


def test_memory_is_flat_in_the_number_of_runs(tmp_path, monkeypatch):
    campaign = at.Campaign(at.Scenario.paper().replace(t_end=5.0),
                           {"plant_params.m22": dist.Relative(0.2)}, n=RUNS)
    current = []
    write = _storage.write_chunk

    def measured(*args, **kwargs):
        write(*args, **kwargs)
        current.append(tracemalloc.get_traced_memory()[0])

    monkeypatch.setattr(_storage, "write_chunk", measured)
    tracemalloc.start()
    try:
        result = campaign.run(executor="threads", workers=2, out=tmp_path / "study",
                              chunk_size=50, progress=False)
    finally:
        tracemalloc.stop()
    assert len(current) == RUNS // 50 and len(result.table) == RUNS
    settled = min(current[2:6])  # after the first chunks (imports, caches)
    assert max(current[6:]) - settled < GROWTH_BOUND, current
