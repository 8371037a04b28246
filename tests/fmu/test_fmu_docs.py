"""docs/fmu.md lists the variables generated from the C++ tables: they must match the
built FMUs row by row (regenerate with `cmake --build <build> --target auvtrack_fmu_docs`)."""

from __future__ import annotations

import pathlib
import re

import pytest
from fmpy import read_model_description

DOC = pathlib.Path(__file__).resolve().parents[2] / "docs" / "fmu.md"


def table(name):
    text = DOC.read_text()
    m = re.search(rf"<!-- BEGIN GENERATED: {name} variables -->\n(.*?)<!-- END GENERATED: "
                  rf"{name} variables -->", text, re.S)
    assert m, f"docs/fmu.md has no generated table for {name}"
    rows = [line for line in m.group(1).splitlines() if line.startswith("| `")]
    return [[c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", r)[1:-1]]
            for r in rows]


@pytest.mark.parametrize("name", ["AUVClosedLoop", "AUVPlant", "AUVTracker"])
def test_docs_variable_tables_match_the_fmus(fmus, name):
    md = read_model_description(fmus[name])
    rows = table(name)
    assert len(rows) == len(md.modelVariables)
    for row, v in zip(rows, md.modelVariables):
        doc_name, vr, causality, variability, type_, start, unit, description = row
        assert doc_name == f"`{v.name}`"
        assert (int(vr), causality, variability, type_) == (
            v.valueReference, v.causality, v.variability, v.type), v.name
        assert (start == "-") == (v.start is None), v.name
        if v.type in ("Boolean", "String"):
            assert start == v.start, v.name  # "true" / "false", the text as is
        elif v.start is not None:
            assert float(start) == float(v.start), v.name
        assert unit == (v.unit or "-"), v.name
        assert description == v.description, v.name
