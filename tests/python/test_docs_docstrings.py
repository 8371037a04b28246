"""Every public name of the package has a docstring (help(), editors, the API docs).

Public: the names in each module's ``__all__`` and, for classes, their public methods
and properties (compiled classes included: pybind11 carries the docstrings of
bindings/*.cpp).
"""

from __future__ import annotations

import importlib
import inspect

import pytest

MODULES = ["auvtrack", "auvtrack.result", "auvtrack.scenario", "auvtrack.tables",
           "auvtrack.plot", "auvtrack.paper", "auvtrack.cli", "auvtrack.fmu",
           "auvtrack.comparison", "auvtrack.missions"]


def _public_objects():
    for name in MODULES:
        module = importlib.import_module(name)
        assert (module.__doc__ or "").strip(), f"{name}: no module docstring"
        for attr in module.__all__:
            obj = getattr(module, attr)
            if inspect.isclass(obj) or inspect.isroutine(obj):
                yield f"{name}.{attr}", obj
                if inspect.isclass(obj):
                    for member, value in vars(obj).items():
                        if member.startswith("_"):
                            continue
                        if isinstance(value, (staticmethod, classmethod)):
                            value = value.__func__
                        if isinstance(value, property) or inspect.isroutine(value):
                            yield f"{name}.{attr}.{member}", value


@pytest.mark.parametrize("name, obj", list(_public_objects()),
                         ids=lambda v: v if isinstance(v, str) else "")
def test_public_name_has_a_docstring(name, obj):
    doc = obj.__doc__ if not isinstance(obj, property) else (obj.__doc__ or obj.fget.__doc__)
    assert (doc or "").strip(), f"{name} has no docstring"
