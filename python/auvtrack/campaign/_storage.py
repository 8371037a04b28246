"""A campaign's output folder: ``campaign.json``, ``runs/*.parquet``, ``trajectories/*.zarr``.

Every chunk is written under a temporary name and renamed when complete (the
trajectories first, then the rows), so a folder only ever holds whole chunks and a
chunk's rows are present only when its trajectories are; temporary leftovers of a killed
process are removed when the campaign resumes.
"""

from __future__ import annotations

import base64
import json
import os
import pickle
import shutil
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

DEFINITION = "campaign.json"
RUNS = "runs"
TRAJECTORIES = "trajectories"
TMP_PREFIX = ".tmp-"


def need(module: str) -> Any:
    """Import an optional dependency, or ImportError naming the extra to install."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(
            f"campaign storage and trajectories need {module}: pip install 'auvtrack[campaign]' "
            f"(pyarrow, xarray, zarr) ({exc})"
        ) from None


def encode(value: Any) -> Any:
    """JSON-able data: numbers, strings, lists, dicts as they are; tuples as lists;
    anything else pickled (base64) with its repr beside it for a reader."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if np.isfinite(value) else {"float": repr(value)}
    if isinstance(value, (np.integer, np.floating)):
        return encode(value.item())
    if isinstance(value, (list, tuple)):
        return [encode(v) for v in value]
    if isinstance(value, dict) and all(isinstance(k, str) for k in value):
        return {"dict": {k: encode(v) for k, v in value.items()}}
    return {"pickle": base64.b64encode(pickle.dumps(value)).decode("ascii"), "repr": repr(value)}


def decode(data: Any) -> Any:
    if isinstance(data, list):
        return [decode(v) for v in data]
    if isinstance(data, dict):
        if "pickle" in data:
            return pickle.loads(base64.b64decode(data["pickle"]))
        if "float" in data:
            return float(data["float"])
        if "dict" in data:
            return {k: decode(v) for k, v in data["dict"].items()}
    return data


def write_definition(out: Path, definition: Dict[str, Any]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / f"{TMP_PREFIX}{os.getpid()}-{DEFINITION}"
    tmp.write_text(json.dumps(definition, indent=2) + "\n")
    os.replace(tmp, out / DEFINITION)


def read_definition(out: Path) -> Dict[str, Any]:
    path = Path(out) / DEFINITION
    if not path.is_file():
        raise ValueError(f"out: {out} holds no campaign ({DEFINITION} is missing)")
    return json.loads(path.read_text())


def clean_temporaries(out: Path) -> None:
    """Remove what a killed process left half-written."""
    for folder in (out, out / RUNS, out / TRAJECTORIES):
        if folder.is_dir():
            for item in folder.iterdir():
                if item.name.startswith(TMP_PREFIX):
                    shutil.rmtree(item) if item.is_dir() else item.unlink()


def chunk_name(runs: Sequence[int]) -> str:
    """Unique per chunk: no two chunks share a run, so none share a first run."""
    return f"runs-{runs[0]:08d}-{len(runs)}"


def write_chunk(out: Path, runs: Sequence[int], table: Any, trajectories: Any) -> None:
    """One chunk: its trajectories (an xarray Dataset or None), then its rows."""
    pq = need("pyarrow.parquet")
    pa = need("pyarrow")
    name = chunk_name(runs)
    tmp_tag = f"{TMP_PREFIX}{os.getpid()}-"
    tmp: Optional[Path] = None
    try:
        if trajectories is not None:
            folder = out / TRAJECTORIES
            folder.mkdir(parents=True, exist_ok=True)
            tmp = folder / f"{tmp_tag}{name}.zarr"
            need("zarr")
            trajectories.to_zarr(tmp, mode="w", consolidated=False)
            final = folder / f"{name}.zarr"
            if final.exists():  # a chunk whose rows a killed process never renamed
                shutil.rmtree(final)
            os.replace(tmp, final)
        folder = out / RUNS
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f"{tmp_tag}{name}.parquet"
        pq.write_table(pa.Table.from_pandas(table, preserve_index=False), tmp)
        os.replace(tmp, folder / f"{name}.parquet")
    except BaseException:  # an interrupt while writing: nothing half-written stays
        if tmp is not None and tmp.exists():
            shutil.rmtree(tmp) if tmp.is_dir() else tmp.unlink()
        raise


def read_rows(out: Path) -> Optional[Any]:
    """Every stored row (a DataFrame sorted by run), or None when there is none."""
    folder = Path(out) / RUNS
    files = sorted(p for p in folder.glob("runs-*.parquet")) if folder.is_dir() else []
    if not files:
        return None
    pq = need("pyarrow.parquet")
    import pandas as pd

    table = pd.concat([pq.read_table(f).to_pandas() for f in files], ignore_index=True)
    return table.sort_values("run", kind="stable").reset_index(drop=True)


def read_trajectories(out: Path, runs: List[int]) -> Optional[Any]:
    """The stored trajectories of the chunks whose rows are stored (one Dataset)."""
    folder = Path(out) / TRAJECTORIES
    if not folder.is_dir():
        return None
    rows = Path(out) / RUNS
    names = sorted(p.stem for p in rows.glob("runs-*.parquet")) if rows.is_dir() else []
    stores = [folder / f"{n}.zarr" for n in names if (folder / f"{n}.zarr").is_dir()]
    if not stores:
        return None
    xr = need("xarray")
    parts = [xr.open_zarr(s, consolidated=False).load() for s in stores]
    # chunks of runs of different lengths: the union of the times, NaN where a run has none
    return xr.concat(parts, dim="run", join="outer").sortby("run").sel(run=runs)
