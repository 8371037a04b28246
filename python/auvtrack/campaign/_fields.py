"""Dotted field paths into a Scenario's immutable objects.

``"plant_params.m22"`` reads ``scenario.plant_params``'s constructor argument ``m22`` and
writes it by rebuilding the VehicleParams with that argument changed, then the scenario
with the new VehicleParams (``Scenario.replace``). One mechanism serves every object:

* a dataclass (the Scenario itself): its fields, rebuilt with ``dataclasses.replace``;
* a compiled auvtrack object: its constructor's argument names (from the signature the
  bindings publish) with their values from the object's pickle state (the constructor
  arguments in order) or, when the state is grouped differently, from the attributes of
  the same names (or the entries of a dict attribute, such as a controller's
  ``gains``); the mapping is accepted only when ``type(obj)(**arguments)`` pickles to the
  same state as the object (checked on the first object of each class), so a class
  whose state cannot be read back as arguments is reported, never silently rebuilt
  wrong;
* a tuple (a vector such as ``initial_error``): its components by index,
  ``"initial_error.1"``.
"""

from __future__ import annotations

import dataclasses
import functools
import pickle
import re
from typing import Any, Dict, List, Optional, Tuple

__all__ = ["get_field", "set_field", "field_names"]


def _split_top(text: str) -> List[str]:
    """Split at the commas outside brackets and quotes."""
    parts, depth, quote, cur = [], 0, "", []
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    if "".join(cur).strip():
        parts.append("".join(cur))
    return parts


_SIGNATURE = re.compile(r"^(?:\d+\.\s*)?__init__\((.*)\)\s*->\s*None\s*$")


@functools.lru_cache(maxsize=None)  # noqa: UP033 (Python 3.9 has functools.cache too; kept explicit)
def _signatures(cls: type) -> Tuple[Tuple[str, ...], ...]:
    """The argument names of each constructor signature the class documents."""
    doc = getattr(cls.__init__, "__doc__", None) or ""
    out = []
    for line in doc.splitlines():
        m = _SIGNATURE.match(line.strip())
        if not m:
            continue
        names = []
        for part in _split_top(m.group(1)):
            name = part.split(":", 1)[0].split("=", 1)[0].strip()
            if name not in ("self", "*", "/", "") and not name.startswith("*"):
                names.append(name)
        out.append(tuple(names))
    return tuple(out)


def _same_state(a: Any, b: Any) -> bool:
    try:
        return pickle.dumps(a.__getstate__()) == pickle.dumps(b.__getstate__())
    except Exception:
        return False


def _attributes(obj: Any, names: Tuple[str, ...]) -> Dict[str, Any]:
    """The values of ``names`` among the object's attributes and the entries of its dict
    attributes (grouped arguments, such as a controller's ``gains``)."""
    found: Dict[str, Any] = {}
    for attr in dir(obj):
        if attr.startswith("_"):
            continue
        try:
            value = getattr(obj, attr)
        except Exception:
            continue
        if attr in names:
            found[attr] = value
        elif isinstance(value, dict):
            found.update({k: v for k, v in value.items() if k in names and k not in found})
    return found


#: The way each class's arguments were found to read back (signature, "state" or
#: "attributes"), checked by a rebuild on the first object of the class.
_READBACK: Dict[type, Tuple[Tuple[str, ...], str]] = {}


def _read(obj: Any, names: Tuple[str, ...], how: str) -> Optional[Dict[str, Any]]:
    if how == "state":
        state = obj.__getstate__() if hasattr(obj, "__getstate__") else None
        if isinstance(state, tuple) and len(state) == len(names):
            return dict(zip(names, state))
        return None
    found = _attributes(obj, names)
    return {n: found[n] for n in names} if len(found) == len(names) else None


def _arguments(obj: Any) -> Dict[str, Any]:
    """The constructor arguments that rebuild ``obj`` (see the module docstring)."""
    cls = type(obj)
    known = _READBACK.get(cls)
    if known is not None:
        args = _read(obj, *known)
        if args is not None:
            return args
    for names in _signatures(cls):
        for how in ("state", "attributes"):
            args = _read(obj, names, how)
            if args is None:
                continue
            try:
                rebuilt = cls(**args)
            except Exception:
                continue
            if _same_state(rebuilt, obj):
                _READBACK[cls] = (names, how)
                return args
    raise ValueError(
        f"{cls.__name__}: its fields cannot be varied (its constructor arguments cannot be "
        "read back from the object)"
    )


def field_names(obj: Any) -> List[str]:
    """The names a path may take below ``obj``."""
    try:
        return list(_children(obj))
    except ValueError:
        return []


@functools.lru_cache(maxsize=None)  # noqa: UP033 (as _signatures)
def _dataclass_fields(cls: type) -> Tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def _children(obj: Any) -> Dict[str, Any]:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {name: getattr(obj, name) for name in _dataclass_fields(type(obj))}
    if isinstance(obj, tuple):
        return {str(i): v for i, v in enumerate(obj)}
    if obj is None or isinstance(obj, (bool, int, float, str)):
        raise ValueError(f"it is {obj!r} in the base scenario, which has no fields")
    return _arguments(obj)


def _child(obj: Any, key: str, done: str, path: str) -> Any:
    where = done or "a Scenario"
    try:
        children = _children(obj)
    except ValueError as exc:
        raise ValueError(f"{path}: {where}: {exc}") from None
    if key not in children:
        raise ValueError(
            f"{path}: {where} ({type(obj).__name__}) has no field {key!r}; valid fields: "
            f"{', '.join(children) or 'none'}"
        )
    return children[key]


def get_field(root: Any, path: str) -> Any:
    """The value at the dotted ``path`` below ``root``; ValueError naming the path and the
    valid fields when it does not exist."""
    obj, done = root, ""
    for key in path.split("."):
        obj = _child(obj, key, done, path)
        done = f"{done}.{key}" if done else key
    return obj


def _with(obj: Any, key: str, value: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return dataclasses.replace(obj, **{key: value})
    if isinstance(obj, tuple):
        items = list(obj)
        items[int(key)] = value
        return tuple(items)
    args = _arguments(obj)
    old = args[key]
    args[key] = value
    try:
        return type(obj)(**args)
    except TypeError:
        # A compiled constructor's argument of the wrong type (a string for a number):
        # the same ValueError as a value of the right type that it rejects.
        raise ValueError(f"{key}: must be {_kind(old)}, got {value!r}") from None


def _kind(value: Any) -> str:
    """What a value like ``value`` (a field's base value) is, for a message."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return "a number"
    if isinstance(value, (tuple, list)):
        return "a sequence"
    return f"a {type(value).__name__} (as the base scenario's value)"


def set_field(root: Any, path: str, value: Any) -> Any:
    """A copy of ``root`` with the value at ``path`` replaced (each object on the way
    rebuilt); the constructors check the new value (ValueError naming it)."""
    return _set_below(root, path, value, "", path)


def _set_below(obj: Any, rest: str, value: Any, done: str, path: str) -> Any:
    key, _, tail = rest.partition(".")
    child = _child(obj, key, done, path)
    if tail:
        value = _set_below(child, tail, value, f"{done}.{key}" if done else key, path)
    return _with(obj, key, value)


def replaced_fields(root: Any, changes: Dict[str, Any]) -> Dict[str, Any]:
    """The fields of the dataclass ``root`` (a Scenario) with the value at each dotted path
    of ``changes`` replaced, in order (each object below the top rebuilt, its constructor
    checking the value), as a dict: the top level is not rebuilt, so its own checks are
    left to whoever uses the fields (a campaign's metrics-only runs are checked by the run
    itself)."""
    fields = _children(root)
    for path, value in changes.items():
        key, _, tail = path.partition(".")
        if key not in fields:
            _child(root, key, "", path)  # ValueError naming the path and the valid fields
        fields[key] = _set_below(fields[key], tail, value, key, path) if tail else value
    return fields
