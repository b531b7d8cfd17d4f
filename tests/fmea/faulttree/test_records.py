"""The engine's plain records: equal by class and fields, shown by their fields, frozen ones
immutable and hashable, mutable ones not hashable (as dataclasses are)."""

from __future__ import annotations

import pytest

from fmea.faulttree.analysis import Importance
from fmea.faulttree.model import CcfGroup
from fmea.faulttree.records import FrozenRecord, Record


class _Point(Record):
    _fields = ("x", "y")
    _hidden = ("y",)

    def __init__(self, x: int, y: int) -> None:
        self.x, self.y = x, y


class _Other(_Point):
    pass


class _Frozen(FrozenRecord):
    _fields = ("a",)

    def __init__(self, a: int) -> None:
        object.__setattr__(self, "a", a)


def test_equal_by_class_and_every_field():
    assert _Point(1, 2) == _Point(1, 2)
    assert _Point(1, 2) != _Point(1, 3)  # a hidden field still counts
    assert _Point(1, 2) != _Other(1, 2)
    assert _Point(1, 2) != (1, 2)


def test_repr_names_the_class_and_the_shown_fields():
    assert repr(_Point(1, 2)) == "_Point(x=1)"
    assert repr(CcfGroup("G", ["a", "b"], "beta-factor", [0.1])) == (
        "CcfGroup(id='G', members=['a', 'b'], model='beta-factor', factors=[0.1], probability=None, "
        "rate_per_h=None, label='', location=None, attrs={})"
    )


def test_a_mutable_record_is_not_hashable_a_frozen_one_is_and_cannot_change():
    with pytest.raises(TypeError):
        hash(_Point(1, 2))
    assert hash(_Frozen(3)) == hash(_Frozen(3))
    assert {_Frozen(3), _Frozen(3)} == {_Frozen(3)}
    f = _Frozen(3)
    with pytest.raises(AttributeError, match="cannot assign"):
        f.a = 4  # type: ignore[misc]
    with pytest.raises(AttributeError, match="cannot delete"):
        del f.a
    assert f.a == 3


def test_importance_keeps_its_fields_in_order():
    m = Importance(0.5, 0.25, 2.0, 1.5, 0.75, 0.25)
    assert (m.birnbaum, m.fussell_vesely, m.raw, m.rrw, m.p_top_if_failed, m.p_top_if_working) == (
        0.5,
        0.25,
        2.0,
        1.5,
        0.75,
        0.25,
    )
    assert m == Importance(0.5, 0.25, 2.0, 1.5, 0.75, 0.25)
