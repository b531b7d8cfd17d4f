"""The formats of a study's files, as data: one schema that the loader validates against and
that the format reference (``docs/study-format.md``) is generated from.

A schema is a tree of nodes:

- :class:`Value` — a leaf: text, number, integer, bool, a list of texts or numbers, with a
  default (or required), choices, bounds and a unit;
- :class:`Table` — a TOML table with fixed keys; an unknown key is an error that names the
  nearest valid key ("did you mean 'detection'?");
- :class:`IdMap` — a table of id → item (``[technologies.HSA]``): ids are checked, the item
  schema applies to each;
- :class:`ListOf` — an array of items (``[[rows]]``);
- :class:`FreeTable` — a table whose keys the study chooses (position groups, an engineer's
  own columns, a simulator's options); values must be plain data.
- :class:`Choice` — one of several forms (a list of positions, a group selection or "all").

:func:`validate` walks data and schema together and returns the data with defaults filled
in; every error goes through a reporter's ``err(field_path, message)`` so a TOML file reports
``file: field.path`` and a workbook ``file: Sheet!Cell``. :func:`markdown` writes the
reference, each file with its example (examples are validated in the tests).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from fmea.plain import plain

#: The default of a required field (``default=...`` in a schema).
REQUIRED = Ellipsis

_ID_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.")


class Reporter(Protocol):
    """Turns a field path and a message into the located error to raise. A reporter that
    keeps a field's name apart from its value (a workbook's key column) also has
    ``key_err(field_path, message)``, for errors about the name; see :func:`key_error`."""

    def err(self, field_path: str, message: str) -> Exception: ...


def key_error(r: Reporter, field_path: str, message: str) -> Exception:
    """The located error about a field's *name* (an unknown field, technology or objective):
    where the reporter keeps names when it has ``key_err`` (the Design space sheet's column A),
    else where :meth:`Reporter.err` puts the field (a TOML file's line holds both)."""
    key_err = getattr(r, "key_err", None)
    return key_err(field_path, message) if key_err is not None else r.err(field_path, message)


@dataclass(frozen=True)
class Value:
    """A leaf value. ``type`` is ``text``, ``number``, ``integer``, ``bool``, ``texts``,
    ``numbers``, ``date`` (a TOML date or text, kept as ISO text) or ``any`` (plain data)."""

    type: str
    doc: str
    default: Any = REQUIRED
    choices: tuple[str, ...] = ()
    minimum: float | None = None
    maximum: float | None = None
    positive: bool = False
    unit: str = ""
    unique: bool = True  # for lists
    allow_inf: bool = False  # +inf allowed (a straight track's radius)

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


@dataclass(frozen=True)
class Table:
    """A table with fixed keys."""

    doc: str
    fields: Mapping[str, Any]
    required: bool = False
    check: Callable[[Mapping[str, Any], str, Reporter], None] | None = None


@dataclass(frozen=True)
class IdMap:
    """A table of id → item; ``min_items`` ids at least, ``max_items`` at most (a bound of
    :mod:`fmea.bounds`, checked before any item is looked at)."""

    doc: str
    item: Any
    required: bool = True
    min_items: int = 0
    id_doc: str = "id"
    max_items: int | None = None


@dataclass(frozen=True)
class ListOf:
    """An array of items."""

    doc: str
    item: Any
    required: bool = False


@dataclass(frozen=True)
class FreeTable:
    """A table whose keys the study chooses; values are ``value_type`` (``text``, ``number``
    or ``any`` plain data)."""

    doc: str
    value_type: str = "any"
    required: bool = False


@dataclass(frozen=True)
class Choice:
    """One of several forms, tried in order; ``doc`` explains them, ``meaning`` what the field is."""

    doc: str
    forms: tuple[Any, ...]
    default: Any = REQUIRED
    meaning: str = ""

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


@dataclass(frozen=True)
class FileSchema:
    """The schema of one study file, with its documentation and an example."""

    name: str
    doc: str
    root: Table
    example: str
    optional: bool = False
    fallback: bool = False  # taken from the bundled study when the folder lacks it


# --------------------------------------------------------------------------- validation


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "text"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, Mapping):
        return "a table"
    return type(value).__name__


def suggestion(key: str, known: Sequence[str]) -> str:
    """`` (did you mean 'x'?)`` for the known key nearest to ``key``, or ''."""
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    if not close:  # a known key with a suffix or prefix added ('ccf_groups' for 'ccf')
        close = sorted(
            (k for k in known if len(k) >= 3 and (key.startswith(k) or k.startswith(key))), key=lambda k: -len(k)
        )[:1]
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_id(value: str, where: str, r: Reporter) -> str:
    """An id: non-empty letters, digits, '-', '_' or '.'."""
    if not isinstance(value, str) or not value or not set(value) <= _ID_CHARS:
        raise r.err(where, f"id {value!r} must be non-empty letters, digits, '-', '_' or '.'")
    return value


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _plain(value: Any, where: str, r: Reporter) -> Any:
    return plain(value, where, fail=r.err)


def _number(value: Any, node: Value, where: str, r: Reporter, integer: bool = False) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
        raise r.err(where, f"expected {'an integer' if integer else 'a number'}, got {value!r}")
    if isinstance(value, float) and math.isnan(value):
        raise r.err(where, "expected a number, got nan")
    if not math.isfinite(value) and not (node.allow_inf and value > 0):
        raise r.err(where, f"expected a finite number, got {value!r}")
    if integer and node.minimum is not None and node.maximum is not None and not node.minimum <= value <= node.maximum:
        raise r.err(where, f"expected an integer {node.minimum:g}-{node.maximum:g}, got {value}")
    if node.positive and not value > 0:
        raise r.err(where, f"expected a positive number, got {value:g}")
    if node.minimum is not None and value < node.minimum:
        raise r.err(where, f"expected a number >= {node.minimum:g}, got {value:g}")
    if node.maximum is not None and value > node.maximum:
        raise r.err(where, f"expected a number <= {node.maximum:g}, got {value:g}")
    return value if integer else float(value)


def _value(node: Value, value: Any, where: str, r: Reporter) -> Any:
    t = node.type
    if t == "any":
        return _plain(value, where, r)
    if t == "text":
        if not isinstance(value, str):
            raise r.err(where, f"expected text, got {value!r}")
        if node.choices and value not in node.choices:
            raise r.err(
                where, f"expected one of {', '.join(node.choices)}, got {value!r}{suggestion(value, node.choices)}"
            )
        return value
    if t == "date":
        import datetime as _dt

        if isinstance(value, (_dt.date, _dt.datetime)):
            return value.isoformat()
        if not isinstance(value, str):
            raise r.err(where, f"expected a date (2026-12-31) or text, got {value!r}")
        return value
    if t == "bool":
        if not isinstance(value, bool):
            raise r.err(where, f"expected true or false, got {value!r}")
        return value
    if t in ("number", "integer"):
        return _number(value, node, where, r, integer=t == "integer")
    if t in ("texts", "numbers"):
        if not isinstance(value, list):
            raise r.err(where, f"expected a list of {'text' if t == 'texts' else 'numbers'}, got {value!r}")
        out: list[str | float] = []
        for i, v in enumerate(value):
            if t == "texts":
                if not isinstance(v, str):
                    raise r.err(f"{where}[{i}]", f"expected text, got {v!r}")
                if node.choices and v not in node.choices:
                    raise r.err(f"{where}[{i}]", f"expected one of {', '.join(node.choices)}, got {v!r}")
                out.append(v)
            else:
                out.append(_number(v, node, f"{where}[{i}]", r))
        if node.unique and t == "texts" and len(set(out)) != len(out):
            dup = next(v for v in out if out.count(v) > 1)
            raise r.err(where, f"duplicate entry {dup!r}")
        return out
    raise ValueError(f"unknown schema value type {t!r}")  # pragma: no cover - a bug in a schema


def _is_required(node: Any) -> bool:
    return bool(getattr(node, "required", False))


def _default(node: Any) -> Any:
    if isinstance(node, (Value, Choice)):
        return None if node.default is REQUIRED else node.default
    if isinstance(node, Table):
        return {k: _default(v) for k, v in node.fields.items()}
    if isinstance(node, (IdMap, FreeTable)):
        return {}
    if isinstance(node, ListOf):
        return []
    return None  # pragma: no cover


def validate(node: Any, data: Any, where: str, r: Reporter) -> Any:
    """``data`` checked against ``node``, with defaults filled in (see the module docstring)."""
    if isinstance(node, Value):
        return _value(node, data, where, r)
    if isinstance(node, Choice):
        errors = []
        for form in node.forms:
            try:
                return validate(form, data, where, _Collect())
            except _Collected as exc:
                errors.append(exc)
        raise r.err(where, f"expected {node.doc}, got {data!r}")
    if isinstance(node, FreeTable):
        if not isinstance(data, Mapping):
            raise r.err(where, f"expected a table, got {_kind(data)}")
        out: dict[str, Any] = {}
        for k, v in data.items():
            kw = _join(where, str(k))
            if node.value_type == "text":
                if not isinstance(v, str):
                    raise r.err(kw, f"expected text, got {v!r}")
                out[str(k)] = v
            elif node.value_type == "number":
                out[str(k)] = _number(v, Value("number", "", allow_inf=True), kw, r)
            else:
                out[str(k)] = _plain(v, kw, r)
        return out
    if isinstance(node, ListOf):
        if not isinstance(data, list):
            raise r.err(where, f"expected a list, got {_kind(data)}")
        return [validate(node.item, v, f"{where}[{i}]", r) for i, v in enumerate(data)]
    if isinstance(node, IdMap):
        if not isinstance(data, Mapping):
            raise r.err(where, f"expected tables [{where}.ID], got {_kind(data)}")
        if len(data) < node.min_items:
            raise r.err(where, f"expected at least {node.min_items} {node.id_doc}{'s' if node.min_items > 1 else ''}")
        if node.max_items is not None and len(data) > node.max_items:
            raise r.err(
                where,
                f"{len(data)} {node.id_doc}s; the toolkit reads at most {node.max_items} (a bound far "
                "above any real study: docs/hostile-inputs.md)",
            )
        out = {}
        for k, v in data.items():
            kw = _join(where, str(k))
            check_id(str(k), kw, r)
            out[str(k)] = validate(node.item, v, kw, r)
        return out
    if isinstance(node, Table):
        if not isinstance(data, Mapping):
            raise r.err(where or "(top level)", f"expected a table, got {_kind(data)}")
        for k in data:
            if k not in node.fields:
                raise key_error(
                    r,
                    _join(where, str(k)) if where else str(k),
                    f"unknown field{suggestion(str(k), list(node.fields))} (expected one of {', '.join(node.fields)})",
                )
        out = {}
        for k, sub in node.fields.items():
            kw = _join(where, k)
            if k in data:
                out[k] = validate(sub, data[k], kw, r)
            elif _is_required(sub):
                raise r.err(kw, "missing")
            else:
                out[k] = _default(sub)
        if node.check is not None:
            node.check(out, where, r)
        return out
    raise ValueError(f"unknown schema node {node!r}")  # pragma: no cover


class _Collected(Exception):
    pass


class _Collect:
    """A reporter that lets :class:`Choice` try a form without raising the user's error."""

    def err(self, field_path: str, message: str) -> Exception:
        return _Collected(f"{field_path}: {message}")


# --------------------------------------------------------------------------- documentation


def _type_text(node: Any) -> str:
    if isinstance(node, Value):
        base = {
            "text": "text",
            "date": "date or text",
            "number": "number",
            "integer": "integer",
            "bool": "true/false",
            "texts": "list of text",
            "numbers": "list of numbers",
            "any": "any",
        }[node.type]
        if node.choices:
            base += ": " + " \\| ".join(f"`{c}`" for c in node.choices)
        if node.unit:
            base += f" [{node.unit}]"
        bounds = []
        if node.positive:
            bounds.append("> 0")
        if node.minimum is not None:
            bounds.append(f">= {node.minimum:g}")
        if node.maximum is not None:
            bounds.append(f"<= {node.maximum:g}")
        return base + (f" ({', '.join(bounds)})" if bounds else "")
    if isinstance(node, Choice):
        return "one of: " + node.doc
    if isinstance(node, Table):
        return "table"
    if isinstance(node, IdMap):
        return f"tables by {node.id_doc}" + (f" (at most {node.max_items})" if node.max_items is not None else "")
    if isinstance(node, ListOf):
        return "list of tables"
    if isinstance(node, FreeTable):
        return f"table of your own keys ({node.value_type})"
    return "?"  # pragma: no cover


def _default_text(node: Any) -> str:
    if _is_required(node):
        return "required"
    if isinstance(node, (Value, Choice)):
        d = node.default
        if d is None or d == "" or d == () or d == []:
            return "—"
        if isinstance(d, float) and math.isinf(d):
            return "inf"
        if isinstance(d, (list, tuple)):
            return "`" + ", ".join(map(str, d)) + "`"
        return f"`{d}`"
    return "—"


def _rows(node: Any, path: str, out: list[tuple[str, str, str, str]]) -> None:
    doc = " ".join((node.meaning if isinstance(node, Choice) and node.meaning else node.doc).split())
    out.append((path, _type_text(node), _default_text(node), doc))
    if isinstance(node, Table):
        for k, sub in node.fields.items():
            _rows(sub, _join(path, k), out)
    elif isinstance(node, IdMap):
        if not isinstance(node.item, Table):
            _rows(node.item, f"{path}.<{node.id_doc}>", out)
        else:
            for k, sub in node.item.fields.items():
                _rows(sub, _join(f"{path}.<{node.id_doc}>", k), out)
    elif isinstance(node, ListOf) and isinstance(node.item, Table):
        for k, sub in node.item.fields.items():
            _rows(sub, f"{path}[].{k}", out)


def markdown(files: Sequence[FileSchema], title: str, intro: str) -> str:
    """The format reference: every file, every field (type, default, meaning), an example."""
    lines = [f"# {title}", "", intro.strip(), "", "Files:", ""]
    for f in files:
        tag = " (optional)" if f.optional else (" (taken from the bundled study if absent)" if f.fallback else "")
        lines.append(f"- [`{f.name}`](#{f.name.replace('.', '')}){tag}")
    for f in files:
        lines += [
            "",
            f"## {f.name}",
            "",
            " ".join(f.doc.split()),
            "",
            "| field | type | default | meaning |",
            "|---|---|---|---|",
        ]
        rows: list[tuple[str, str, str, str]] = []
        for k, sub in f.root.fields.items():
            _rows(sub, k, rows)
        for path, typ, default, doc in rows:
            lines.append(f"| `{path}` | {typ} | {default} | {doc} |")
        lines += ["", "Example:", "", "```toml", f.example.strip(), "```"]
    return "\n".join(lines) + "\n"
