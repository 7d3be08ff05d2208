"""Typed dataclasses <-> plain dicts (JSON/YAML/TOML), with errors that name the offending field (shared by all packages).

Every config and the scene description go through `from_dict`, so a wrong or missing field in any file is
reported the same way: ``scene.json: objects[2].material: expected str, got int``.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import re
import types
import typing
from pathlib import Path
from typing import Any, Literal, Union

from clearstereo.errors import UserError


class SchemaError(UserError, ValueError):
    """A description or config file does not match the expected fields/types."""


def _type_name(tp: Any) -> str:
    """How an error names what a field takes: `'a', 'b'` for a Literal, `true/false`, `int`, `A or B` for a Union."""
    origin = typing.get_origin(tp)
    if origin is Literal:
        return ", ".join(map(repr, typing.get_args(tp)))
    if origin in (Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp) if a is not type(None))
    if tp is bool:
        return "true/false"
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _convert(tp: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for option in args:
            if option is type(None):
                continue
            try:
                return _convert(option, value, where)
            except SchemaError as e:
                errors.append(str(e))
        if len(errors) == 1 and type(None) in args:  # say that null is a choice too
            (option,) = [a for a in args if a is not type(None)]
            if typing.get_origin(option) is Literal:
                raise SchemaError(f"{where}: expected one of {', '.join(map(repr, typing.get_args(option)))} or null, got {value!r}")
        raise SchemaError(errors[0] if len(errors) == 1 else f"{where}: expected {_type_name(tp)}, got {value!r}")
    if origin is Literal:
        if value not in args:
            raise SchemaError(f"{where}: expected one of {', '.join(map(repr, args))}, got {value!r}")
        return value
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, where)
    if origin is tuple and len(args) == 2 and args[0] is args[1] and args[0] in (int, float) and not isinstance(value, (list, tuple)):
        v = _convert(args[0], value, where)  # a range given as one number: that constant
        return (v, v)
    if origin in (list, tuple):
        if not isinstance(value, (list, tuple)):
            raise SchemaError(f"{where}: expected a list, got {type(value).__name__}")
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise SchemaError(f"{where}: expected {len(args)} values, got {len(value)}")
            return tuple(_convert(a, v, f"{where}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
        item = args[0] if args else Any
        out = [_convert(item, v, f"{where}[{i}]") for i, v in enumerate(value)]
        return tuple(out) if origin is tuple else out
    if origin is dict:
        if not isinstance(value, dict):
            raise SchemaError(f"{where}: expected a mapping, got {type(value).__name__}")
        kt, vt = args if args else (Any, Any)
        return {_convert(kt, k, where): _convert(vt, v, field_path(where, str(k))) for k, v in value.items()}
    if tp is float:
        if isinstance(value, str):  # YAML 1.1 reads 1e-4 (no dot) as a string
            try:
                return float(value)
            except ValueError:
                pass
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SchemaError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SchemaError(f"{where}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise SchemaError(f"{where}: expected true/false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise SchemaError(f"{where}: expected a string, got {value!r}")
        return value
    raise TypeError(f"unsupported field type {tp!r} at {where}")


def field_path(where: str, name: str) -> str:
    """`where` extended by a field: 'FILE: scene.width' below a file (a `where` ending in ':'), else dotted."""
    return f"{where} {name}" if where.endswith(":") else f"{where}.{name}"


def from_dict(cls: type, data: Any, where: str = "config:") -> Any:
    """Build dataclass `cls` from `data`, checking names and types; `where` prefixes error messages (a file or
    other source ends in ':', as in 'config.yaml:', and its fields follow it: 'config.yaml: scene.width')."""
    if not isinstance(data, dict):
        raise SchemaError(f"{where.removesuffix(':')}: expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        close = difflib.get_close_matches(str(unknown[0]), fields, 1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise SchemaError(f"{where.removesuffix(':')}: unknown field {unknown[0]!r} ({hint}expected one of: {', '.join(fields)})")
    kwargs = {}
    for name, f in fields.items():
        if name in data:
            kwargs[name] = _convert(hints[name], data[name], field_path(where, name))
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise SchemaError(f"{field_path(where, name)}: missing required field")
    try:
        return cls(**kwargs)
    except (ValueError, TypeError) as e:
        if isinstance(e, SchemaError):
            raise
        raise SchemaError(f"{where.removesuffix(':')}: {e}") from None


# Field metadata of an optional field added after files were written: left out of to_dict while it holds its
# default, so the files of earlier scenes stay byte-identical.
OMIT_DEFAULT = {"omit_default": True}


def to_dict(obj: Any) -> Any:
    """Plain JSON-able structure (tuples become lists)."""
    if dataclasses.is_dataclass(obj):
        return {
            f.name: to_dict(getattr(obj, f.name))
            for f in dataclasses.fields(obj)
            if not (f.metadata.get("omit_default") and getattr(obj, f.name) == f.default)
        }
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj


def _unique_pairs(pairs: list[tuple]) -> dict:
    """JSON objects with a key given twice are refused (the last one would win in silence)."""
    out = {}
    for key, value in pairs:
        if key in out:
            raise SchemaError(f"key {key!r} given twice in one mapping")
        out[key] = value
    return out


def _load_yaml(text: str):
    """yaml.safe_load, but a key given twice in one mapping is an error naming the key and both lines (PyYAML
    keeps the last in silence)."""
    import yaml

    class UniqueKeys(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            seen = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *anchor`: its keys are defaults the mapping may override
                    continue
                key = self.construct_object(key_node, deep=True)
                if key in seen:
                    raise SchemaError(
                        f"key {key!r} given twice in one mapping (lines {seen[key] + 1} and {key_node.start_mark.line + 1}): keep one"
                    )
                seen[key] = key_node.start_mark.line
            self.flatten_mapping(node)
            return super().construct_mapping(node, deep)

    return yaml.load(text, Loader=UniqueKeys)  # noqa: S506 (a SafeLoader)


def read_mapping(path: str | Path) -> dict:
    """Load a YAML, TOML or JSON file into a dict; errors name the file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise SchemaError(f"{path}: cannot read ({e.strerror})") from None
    try:
        if path.suffix == ".toml":
            import tomllib

            data = tomllib.loads(text)
        elif path.suffix == ".json":
            data = json.loads(text, object_pairs_hook=_unique_pairs)
        else:
            data = _load_yaml(text)
    except SchemaError as e:
        raise SchemaError(f"{path}: {e}") from None
    except Exception as e:  # parser errors carry line numbers; keep them, on one line
        mark = getattr(e, "problem_mark", None)
        detail = f"line {mark.line + 1}, column {mark.column + 1}: {e.problem}" if mark is not None else " ".join(str(e).split())
        raise SchemaError(f"{path}: not valid {path.suffix.lstrip('.') or 'YAML'}: {detail}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise SchemaError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return data


def apply_overrides(data: dict, overrides: list[str], where: str = "--set", example: str = "scene.camera.baseline=[0.05,0.1]") -> dict:
    """Apply ``a.b=value`` overrides (value parsed as YAML) to a nested dict, in place."""
    import yaml

    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise SchemaError(f"{where} {item!r}: expected KEY=VALUE (e.g. {where} {example}; repeat {where} for more)")
        node = data
        parts = key.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise SchemaError(f"{where} {item!r}: {p!r} is not a section")
        try:
            node[parts[-1]] = yaml.safe_load(raw)
        except yaml.YAMLError as e:
            raise SchemaError(f"{where} {item!r}: the value is not valid YAML ({' '.join(str(e).split())})") from None
    return data


def layered_config(cls: type, data: dict, source: str, sets: list[str], flags: dict[str, tuple[str, Any]], example: str) -> Any:
    """Config precedence, in one place: `data` (from a preset or file, checked as `source`) < --set KEY=VALUE <
    flags ({field path: (flag as typed, value or None)}); a flag and a --set that give one field different values
    are refused. Each layer is checked on its own, so an error names what the user typed: 'FILE: scene.width',
    '--set lr=fast', '--width 0'. Returns the config."""
    from_dict(cls, data, f"{source}:")
    if sets:
        apply_overrides(data, list(sets), example=example)
        try:
            from_dict(cls, data, "--set:")
        except SchemaError as e:
            raise SchemaError(_name_override(str(e).removeprefix("--set: "), sets)) from None
    given = override_keys(list(sets))
    for field_name, (flag, value) in flags.items():
        if value is None:
            continue
        if field_name in given and given[field_name] != value:
            raise SchemaError(f"{flag} {value} and --set {field_name}={given[field_name]} disagree: give one of them")
        node = data
        *parents, last = field_name.split(".")
        for key in parents:
            node = node.setdefault(key, {})
        node[last] = value
        try:
            from_dict(cls, data, "command line:")
        except SchemaError as e:
            raise SchemaError(f"{flag} {value}: {str(e).rpartition(': ')[2]}") from None
    return from_dict(cls, data, "command line:")


def _name_override(message: str, sets: list[str]) -> str:
    """'lr: expected a number' -> '--set lr=fast: expected a number' for the override that set that field."""
    unknown = re.match(r"(?:(\S+): )?unknown field '([^']+)'", message)
    for item in sorted(sets, key=len, reverse=True):
        key = item.partition("=")[0]
        if unknown and key == ".".join(p for p in (unknown.group(1), unknown.group(2)) if p):
            return f"--set {item}: {message[unknown.start(2) - len('unknown field ') - 1 :]}"
        if message.startswith((f"{key}:", f"{key}[", f"{key}.")):
            rest = message[len(key) :]
            return f"--set {item}" + (rest if rest.startswith(":") else f": {rest.lstrip('.')}")
    return f"--set: {message}"


def override_keys(overrides: list[str]) -> dict[str, Any]:
    """{dotted key: parsed value} of ``a.b=value`` overrides (for precedence checks)."""
    import yaml

    out = {}
    for item in overrides:
        key, _, raw = item.partition("=")
        try:
            out[key] = yaml.safe_load(raw)
        except yaml.YAMLError:
            out[key] = raw
    return out


def differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    """The dotted names of the fields in which two nested mappings differ (a changed config names its field)."""
    if isinstance(old, dict) and isinstance(new, dict):
        return [d for k in sorted(set(old) | set(new)) for d in differences(old.get(k), new.get(k), f"{prefix}{k}.")]
    return [] if old == new else [prefix.rstrip(".")]


def resolve_path(value: str | None, base: Path | None) -> str | None:
    """A path from a config file, made absolute against that file's folder (`base`); ~ is expanded."""
    if value is None:
        return None
    p = Path(value).expanduser()
    if base is not None and not p.is_absolute():
        p = base / p
    return str(p)
