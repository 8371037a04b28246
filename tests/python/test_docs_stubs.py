"""The type stubs python/auvtrack/_core.pyi describe the compiled module as built.

Every public name of ``auvtrack._core`` (functions, classes, their methods and
properties) is in the stub and nothing else is; every function's parameters, defaults and
keyword-only markers equal the signature pybind11 records in the docstring. So editors
and mypy see the real API, and a binding change without a stub change fails here.
"""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pytest

import auvtrack
from auvtrack import _core

STUB = Path(auvtrack.__file__).with_name("_core.pyi")
DUNDERS_CHECKED = {"__init__"}


def _stub_tree():
    assert STUB.exists(), f"{STUB} is not installed with the package"
    return ast.parse(STUB.read_text())


def _public(name):
    return not name.startswith("_") or name in DUNDERS_CHECKED


def _stub_names():
    """{name: node} of the stub's top level; classes map to {member: node}."""
    out = {}
    for node in _stub_tree().body:
        if isinstance(node, ast.ClassDef):
            members = {}
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    members[item.name] = item
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    members[item.target.id] = item
            out[node.name] = (node, members)
        elif isinstance(node, ast.FunctionDef):
            out[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = node
    return out


STUBS = _stub_names()


def _runtime_signature(obj):
    """The pybind11 signature (first docstring line) parsed as a Python def."""
    first = (obj.__doc__ or "").strip().splitlines()[0]
    tree = ast.parse(f"def {first}: pass")
    return tree.body[0].args


class _Infinity(ast.NodeTransformer):
    """The name ``inf`` (a default such as ``(0.0, inf)``) as the float constant."""

    def visit_Name(self, node):
        if node.id == "inf":
            return ast.copy_location(ast.Constant(float("inf")), node)
        return node


def _literal(node):
    return ast.literal_eval(_Infinity().visit(node))


def _params(args, drop_self):
    positional = [a.arg for a in args.posonlyargs + args.args]
    if drop_self and positional and positional[0] in ("self", "arg0"):
        positional = positional[1:]
    defaults = {}
    names = [a.arg for a in args.posonlyargs + args.args]
    for name, default in zip(names[len(names) - len(args.defaults):], args.defaults):
        defaults[name] = _literal(default)
    for arg, default in zip(args.kwonlyargs, args.kw_defaults):
        if default is not None:
            defaults[arg.arg] = _literal(default)
    return {
        "positional": positional,
        "kwonly": [a.arg for a in args.kwonlyargs],
        "varkw": args.kwarg is not None,
        "defaults": defaults,
    }


def test_module_names_match():
    runtime = {n for n in dir(_core) if not n.startswith("_")} | {"__version__"}
    stub = {n for n in STUBS if not n.startswith("_") or n == "__version__"}
    assert runtime == stub


@pytest.mark.parametrize("name", sorted(n for n in dir(_core)
                                        if inspect.isclass(getattr(_core, n))
                                        and not n.startswith("_")))
def test_class_members_match(name):
    cls = getattr(_core, name)
    node, members = STUBS[name]
    bases = {b.id if isinstance(b, ast.Name) else ast.unparse(b) for b in node.bases}
    runtime_bases = {b.__name__ for b in cls.__bases__} - {"pybind11_object", "object"}
    assert bases == runtime_bases or (not runtime_bases and not bases), name
    if issubclass(cls, BaseException):
        for attr in ("time", "flag", "flag_name"):
            assert hasattr(cls, attr) == (attr in members), (name, attr)
        return
    runtime = {m for m, v in vars(cls).items() if _public(m)
               and not (m == "__init__" and "Initialize self" in (v.__doc__ or ""))}
    stub = {m for m in members if _public(m)}
    assert runtime == stub, name
    for member in sorted(runtime):
        value = vars(cls)[member]
        stub_node = members[member]
        if isinstance(value, property):
            assert any(isinstance(d, ast.Name) and d.id == "property"
                       for d in stub_node.decorator_list), (name, member)
            continue
        static = isinstance(inspect.getattr_static(cls, member), staticmethod)
        if static:
            assert any(isinstance(d, ast.Name) and d.id == "staticmethod"
                       for d in stub_node.decorator_list), (name, member)
        want = _params(_runtime_signature(getattr(cls, member)), drop_self=not static)
        got = _params(stub_node.args, drop_self=not static)
        assert got == want, (name, member)


@pytest.mark.parametrize("name", sorted(n for n in dir(_core) if not n.startswith("_")
                                        and callable(getattr(_core, n))
                                        and not inspect.isclass(getattr(_core, n))))
def test_function_signatures_match(name):
    want = _params(_runtime_signature(getattr(_core, name)), drop_self=False)
    got = _params(STUBS[name].args, drop_self=False)
    assert got == want


def test_py_typed_marker_installed():
    assert Path(auvtrack.__file__).with_name("py.typed").exists()
