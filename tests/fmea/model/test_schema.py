"""The schema's error placement: an error about a field's name goes where the reporter keeps
names when it keeps them apart, else where it keeps the field."""

from __future__ import annotations

import pytest

from fmea.model.schema import Table, Value, key_error, validate


class _ByField:
    def err(self, field_path: str, message: str) -> Exception:
        return ValueError(f"field {field_path}: {message}")


class _ByName(_ByField):
    def key_err(self, field_path: str, message: str) -> Exception:
        return ValueError(f"name {field_path}: {message}")


SCHEMA = Table("a table", {"size": Value("number", "a size")})


def test_an_unknown_field_is_a_name_error_a_wrong_value_a_field_error():
    with pytest.raises(ValueError, match=r"^name colour: unknown field"):
        validate(SCHEMA, {"colour": 1}, "", _ByName())
    with pytest.raises(ValueError, match=r"^field size: expected"):
        validate(SCHEMA, {"size": "big"}, "", _ByName())


def test_a_reporter_without_names_places_both_at_the_field():
    assert str(key_error(_ByField(), "x.y", "unknown")) == "field x.y: unknown"
    with pytest.raises(ValueError, match=r"^field colour: unknown field"):
        validate(SCHEMA, {"colour": 1}, "", _ByField())
