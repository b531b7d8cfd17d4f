"""Plain records for the fault-tree engine: a class lists its fields in ``_fields`` and sets
them in its own ``__init__``; :class:`Record` gives it equality and a readable ``repr`` over
those fields.

The engine does not use :mod:`dataclasses` because ``fmea fta`` on a small tree is a
start-up race: :mod:`dataclasses` imports :mod:`inspect` (and with it :mod:`ast`, :mod:`dis`
and :mod:`tokenize`), about 7 ms of a 50 ms command.
"""

from __future__ import annotations

from typing import Any, ClassVar


class Record:
    """Equality and ``repr`` over the fields named in ``_fields`` (in that order). Records are
    not hashable unless a class says so (as a mutable dataclass is not)."""

    _fields: ClassVar[tuple[str, ...]] = ()
    #: fields left out of ``repr`` (large tables)
    _hidden: ClassVar[tuple[str, ...]] = ()

    def _values(self) -> tuple[Any, ...]:
        return tuple(getattr(self, f) for f in self._fields)

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        return self._values() == other._values()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        shown = ", ".join(f"{f}={getattr(self, f)!r}" for f in self._fields if f not in self._hidden)
        return f"{type(self).__name__}({shown})"


class FrozenRecord(Record):
    """A :class:`Record` whose fields cannot be set again after ``__init__`` (which sets them
    with ``object.__setattr__``); hashable over its fields."""

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"cannot assign to field {name!r} of a {type(self).__name__}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"cannot delete field {name!r} of a {type(self).__name__}")

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(self._values())
