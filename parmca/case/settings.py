"""Machinery for typed, validated, documented settings.

Every setting is declared once, as a dataclass field made with :func:`setting`, which
carries its default, its SI unit, a one-line description and its allowed range or
choices. :func:`build` turns a TOML table into a frozen dataclass instance, with one
clear error per problem (:class:`CaseError`), and :func:`to_toml` writes an instance
back as complete, commented TOML.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
import typing
from dataclasses import MISSING, field, fields, is_dataclass


class CaseError(ValueError):
    """A case file or override is invalid. The message names the setting and what is allowed."""


def setting(default=MISSING, *, unit: str = "", doc: str = "", choices=None, ge=None, gt=None,
            le=None, lt=None, default_factory=MISSING):
    """Declare a setting.

    Parameters
    ----------
    default
        Default value (omit for a required setting).
    unit : str
        SI unit, written next to the value by ``parmca show``.
    doc : str
        One line: what the setting means.
    choices : sequence, optional
        Allowed values.
    ge, gt, le, lt : float, optional
        Bounds (greater-or-equal, greater-than, ...).
    """
    meta = dict(unit=unit, doc=doc, choices=tuple(choices) if choices else None, ge=ge, gt=gt, le=le, lt=lt)
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata=meta)
    return field(default=default, metadata=meta)


def _describe_bounds(meta) -> str:
    parts = []
    for key, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
        if meta.get(key) is not None:
            parts.append(f"{sym} {meta[key]:g}")
    return " and ".join(parts)


def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    if origin is tuple:
        return "list of " + _type_name(typing.get_args(tp)[0])
    if origin is dict:
        return "table of " + _type_name(typing.get_args(tp)[1])
    if is_dataclass(tp):
        return "table"
    return {float: "number", int: "integer", str: "string", bool: "true/false"}.get(tp, str(tp))


def _coerce(tp, value, where: str):
    """Check ``value`` against type ``tp`` and convert int->float where harmless."""
    origin = typing.get_origin(tp)
    if is_dataclass(tp):
        if not isinstance(value, dict):
            raise CaseError(f"{where}: expected a table, got {type(value).__name__} {value!r}")
        return build(tp, value, where)
    if origin is tuple:
        (item,) = [a for a in typing.get_args(tp) if a is not Ellipsis]
        if not isinstance(value, (list, tuple)):
            raise CaseError(f"{where}: expected a list of {_type_name(item)}, got {value!r}")
        return tuple(_coerce(item, v, f"{where}[{k}]") for k, v in enumerate(value))
    if origin is dict:
        _, item = typing.get_args(tp)
        if not isinstance(value, dict):
            raise CaseError(f"{where}: expected a table of {_type_name(item)}, got {value!r}")
        return {k: _coerce(item, v, f"{where}.{k}") for k, v in value.items()}
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            if isinstance(value, str) and value.strip().lower() in ("inf", "+inf"):
                return math.inf
            raise CaseError(f"{where}: expected a number, got {value!r}")
        value = float(value)
        if math.isnan(value):
            raise CaseError(f"{where}: NaN is not allowed")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise CaseError(f"{where}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise CaseError(f"{where}: expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise CaseError(f"{where}: expected a string, got {value!r}")
        return value
    raise TypeError(f"unsupported setting type {tp} at {where}")


def _check_range(meta, value, where):
    if meta.get("choices") is not None and value not in meta["choices"]:
        allowed = ", ".join(repr(c) for c in meta["choices"])
        raise CaseError(f"{where} = {value!r} is not allowed; choose one of {allowed}")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        bad = ((meta.get("gt") is not None and not value > meta["gt"])
               or (meta.get("ge") is not None and not value >= meta["ge"])
               or (meta.get("lt") is not None and not value < meta["lt"])
               or (meta.get("le") is not None and not value <= meta["le"]))
        if bad:
            unit = f" {meta['unit']}" if meta.get("unit") else ""
            raise CaseError(f"{where} = {value:g}{unit} is out of range; allowed: {_describe_bounds(meta)}{unit}")


def build(cls, data: dict, where: str = ""):
    """Build a frozen settings dataclass ``cls`` from a TOML table, validating every key."""
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in fields(cls)}
    for key in data:
        if key not in known:
            close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.5)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            section = where or "top level"
            raise CaseError(f"unknown setting '{_join(where, key)}' in {section}{hint} "
                            f"(allowed: {', '.join(known)})")
    kwargs = {}
    for name, f in known.items():
        path = _join(where, name)
        if name in data:
            value = _coerce(hints[name], data[name], path)
            _check_range(f.metadata, value, path)
            kwargs[name] = value
        elif f.default is MISSING and f.default_factory is MISSING:
            raise CaseError(f"missing required setting '{path}' ({f.metadata.get('doc', '')})")
    obj = cls(**kwargs)
    check = getattr(obj, "check", None)
    if check is not None:
        check(where)
    return obj


def _join(where: str, key) -> str:
    return f"{where}.{key}" if where else str(key)


# -- writing TOML -----------------------------------------------------------------

def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(v)


def _comment(f) -> str:
    meta = f.metadata
    bits = []
    if meta.get("unit"):
        bits.append(f"[{meta['unit']}]")
    if meta.get("doc"):
        bits.append(meta["doc"])
    if meta.get("choices"):
        bits.append("(one of " + ", ".join(str(c) for c in meta["choices"]) + ")")
    rng = _describe_bounds(meta)
    if rng:
        bits.append(f"({rng})")
    return ("  # " + " ".join(bits)) if bits else ""


def _is_table(v) -> bool:
    return is_dataclass(v) or isinstance(v, dict) or (
        isinstance(v, tuple) and len(v) > 0 and is_dataclass(v[0]))


def _emit(obj, header: str, out: list, array: bool = False):
    scalars = [(f, getattr(obj, f.name)) for f in fields(obj) if not _is_table(getattr(obj, f.name))
               and not (isinstance(getattr(obj, f.name), tuple) and typing.get_origin(
                   typing.get_type_hints(type(obj))[f.name]) is tuple
                        and is_dataclass(typing.get_args(typing.get_type_hints(type(obj))[f.name])[0]))]
    if header:
        out.append("")
        doc = (type(obj).__doc__ or "").strip().splitlines()
        if doc and not array:
            out.append(f"# {doc[0]}")
        out.append(f"[[{header}]]" if array else f"[{header}]")
    for f, v in scalars:
        out.append(f"{f.name} = {_toml_value(v)}{_comment(f)}")
    for f in fields(obj):
        v = getattr(obj, f.name)
        sub = _join(header, f.name)
        if is_dataclass(v):
            _emit(v, sub, out)
        elif isinstance(v, dict):
            for k, item in v.items():
                _emit(item, f"{sub}.{k}", out)
        elif isinstance(v, tuple) and v and is_dataclass(v[0]):
            for item in v:
                _emit(item, sub, out, array=True)


def to_toml(obj) -> str:
    """Write a settings instance as complete TOML with units and descriptions as comments."""
    out: list = []
    _emit(obj, "", out)
    return "\n".join(out).lstrip("\n") + "\n"


def replace_path(data: dict, dotted: str, value) -> None:
    """Set ``section.key`` (or ``sources.0.x`` for list entries) in a raw TOML dict."""
    parts = dotted.split(".")
    node = data
    for k, part in enumerate(parts[:-1]):
        where = ".".join(parts[:k + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise CaseError(f"--set {dotted}: '{where}' needs an index 0..{len(node) - 1}")
            node = node[int(part)]
        else:
            node = node.setdefault(part, {})
        if not isinstance(node, (dict, list)):
            raise CaseError(f"--set {dotted}: '{where}' is a value, not a section")
    last = parts[-1]
    if isinstance(node, list):
        raise CaseError(f"--set {dotted}: name a key inside a list entry, e.g. {dotted}.0.x")
    node[last] = value


def asdict(obj):
    """Plain-dict view of a settings instance (for JSON/provenance)."""
    return dataclasses.asdict(obj)
