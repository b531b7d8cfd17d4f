"""Open-PSA MEF identifiers: which names are valid, and a readable, deterministic mapping of
the toolkit's graph ids onto them.

An MEF name (the RelaxNG schema's ``Identifier``) is an XML NCName that also matches
``[^\\-.]+(-[^\\-.]+)*``: no ``:``, ``/``, space or ``.``, no leading, trailing or double
hyphen, and (NCName) no leading digit. Graph ids such as
``scheme:A1/actuator:w1-left/active/subsystem:cylinder`` are not, so :func:`mef_name` maps
them: ``/`` becomes ``__``; ``:``, ``.``, whitespace and other punctuation become ``_``;
accented letters lose their accents; other characters become ``_uXXXX_``; hyphens and a
leading digit are repaired. A name that is already a portable identifier (ASCII letters,
digits, ``_`` and single inner hyphens, not starting with a digit) is kept as it is.

The mapping is many-to-one (``a:b`` and ``a_b`` both give ``a_b``), so a writer assigns names
through a :class:`NameTable`, which refuses a collision with a located error, and stores the
original id beside the name (``<attribute name="id" value="..."/>``, see
:data:`ORIGINAL_ID_ATTRIBUTE`); :func:`original_id` is the reader's side: it accepts the
stored value only when it maps back onto the element's name, so an unrelated ``id``
attribute written by another tool is never taken for one.
"""

from __future__ import annotations

import functools
import re
import unicodedata
from collections.abc import Callable, Iterable

from fmea.errors import FaultTreeError

#: the MEF attribute that keeps an element's original (toolkit) id when its name differs
ORIGINAL_ID_ATTRIBUTE = "id"

_PORTABLE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(-[A-Za-z0-9_]+)*\Z")
_MEF_PATTERN = re.compile(r"[^\-.]+(-[^\-.]+)*\Z")
# XML 1.0 (5th edition) NameStartChar and NameChar, without ':' (NCName)
_START = (
    "A-Z_a-z\u00c0-\u00d6\u00d8-\u00f6\u00f8-\u02ff\u0370-\u037d\u037f-\u1fff"
    "\u200c-\u200d\u2070-\u218f\u2c00-\u2fef\u3001-\ud7ff\uf900-\ufdcf\ufdf0-\ufffd"
    "\U00010000-\U000effff"
)


@functools.cache
def _ncname() -> re.Pattern[str]:
    """XML's NCName (its many Unicode ranges take milliseconds to compile: once, when a name is
    first checked)."""
    return re.compile(f"[{_START}][{_START}\\-.0-9\u00b7\u0300-\u036f\u203f-\u2040]*\\Z")


_REFERENCE = re.compile(r"[^\-.]+(-[^\-.]+)*(\.[^\-.]+(-[^\-.]+)*)*\Z")
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")
_WINDOWS_RESERVED = {"con", "prn", "aux", "nul", *(f"com{i}" for i in range(10)), *(f"lpt{i}" for i in range(10))}
MAX_FILE_STEM = 100
#: a location, or a function that gives it (computed only for an error)
Where = str | Callable[[], str]


def where_text(where: Where) -> str:
    """The text of a location given as text or as a function that gives it."""
    return where() if callable(where) else where


def is_mef_identifier(name: str) -> bool:
    """True if ``name`` is a valid MEF identifier (NCName and the schema's pattern)."""
    return bool(name) and _ncname().match(name) is not None and _MEF_PATTERN.match(name) is not None


def is_mef_reference(name: str) -> bool:
    """True if ``name`` is a valid MEF reference: identifiers joined by ``.`` (component paths)."""
    return bool(name) and _ncname().match(name) is not None and _REFERENCE.match(name) is not None


def is_portable_identifier(name: str) -> bool:
    """True if ``name`` is an MEF identifier made of ASCII letters, digits, ``_`` and inner
    single hyphens only — the names :func:`mef_name` keeps unchanged."""
    return _PORTABLE.match(name) is not None


_ASCII_MAP = str.maketrans(
    {chr(i): ("__" if chr(i) == "/" else chr(i) if (chr(i).isalnum() or chr(i) in "_-") else "_") for i in range(128)}
)
_SLASH_BLANKS = re.compile(r"\s*/\s*")


def _map_char(c: str) -> str:
    if c.isascii():
        return c.translate(_ASCII_MAP)
    folded = "".join(ch for ch in unicodedata.normalize("NFKD", c) if ch.isascii() and ch.isalnum())
    if folded:
        return folded
    if unicodedata.category(c) == "Mn":  # a lone combining mark: drop it, like NFKD does
        return ""
    return f"_u{ord(c):04x}_"


def mef_name(original: str) -> str:
    """The MEF identifier for a graph id (deterministic; see the module docstring).

    ``mef_name("scheme:A1/actuator:w1-left/active") == "scheme_A1__actuator_w1-left__active"``;
    a portable identifier maps to itself. The result always satisfies
    :func:`is_mef_identifier` and uses ASCII only.
    """
    if not isinstance(original, str) or not original:
        raise ValueError("an MEF name needs a non-empty string")
    if is_portable_identifier(original):
        return original
    s = original.strip() or original
    if "/" in s:
        s = _SLASH_BLANKS.sub("/", s)
    s = s.translate(_ASCII_MAP) if s.isascii() else "".join(_map_char(c) for c in s)
    s = s or "_"
    while "--" in s:
        s = s.replace("--", "-_-")
    if s.startswith("-"):
        s = "_" + s
    if s.endswith("-"):
        s += "_"
    if s[0].isdigit():
        s = "_" + s
    return s


def original_id(name: str, stored: object) -> str | None:
    """The original id an element's stored ``id`` attribute gives back, or None.

    ``stored`` counts only when it is a string that :func:`mef_name` maps onto ``name``
    (what the writer guarantees); anything else is an ordinary attribute.
    """
    if isinstance(stored, str) and stored and mef_name(stored) == name:
        return stored
    return None


def check_writable_id(original: str, where: Where) -> None:
    """Refuse an id that an MEF attribute cannot carry unchanged: control characters (tab,
    newline, ...), or blanks only (the schema's non-empty string refuses them)."""
    if _CONTROL.search(original):
        raise FaultTreeError(
            where_text(where),
            f"the id {original!r} contains a control character (tab, newline, ...), "
            "which an MEF file cannot carry; rename it",
        )
    if not original.strip():
        raise FaultTreeError(
            where_text(where), f"the id {original!r} is blank, which an MEF file cannot carry; rename it"
        )


class NameTable:
    """MEF names of one namespace (events, CCF groups, fault trees, parameters), assigned
    from original ids; refuses two ids that map to the same name."""

    def __init__(self, what: str) -> None:
        self.what = what
        self._name: dict[str, str] = {}  # original -> MEF name
        self._orig: dict[str, str] = {}  # MEF name -> original
        self._where: dict[str, Where] = {}  # MEF name -> where its original was defined

    def assign(self, original: str, where: Where) -> str:
        """The MEF name of ``original`` (the same on every call); a located
        :class:`FaultTreeError` if another id already has that name."""
        name = self._name.get(original)
        if name is not None:
            return name
        check_writable_id(original, where)
        name = mef_name(original)
        other = self._orig.get(name)
        if other is not None:
            raise FaultTreeError(
                where_text(where),
                f"the MEF name {name!r} of {self.what} {original!r} is also the MEF "
                f"name of {other!r} (defined at {where_text(self._where[name])}); MEF names allow "
                "only letters, digits, '_' and inner '-', so rename one of them",
            )
        self._name[original] = name
        self._orig[name] = original
        self._where[name] = where
        return name

    def name(self, original: str) -> str:
        """The name already assigned to ``original`` (KeyError if none)."""
        return self._name[original]

    def original(self, name: str) -> str:
        """The original id behind an assigned MEF name (KeyError if none)."""
        return self._orig[name]

    def __contains__(self, original: object) -> bool:
        return original in self._name

    def items(self) -> Iterable[tuple[str, str]]:
        """(original id, MEF name) pairs in assignment order."""
        return self._name.items()


def mef_file_name(tree_id: str, suffix: str = ".xml") -> str:
    """A portable file name for a tree or graph id: the :func:`mef_name` of the id (ASCII
    letters, digits, ``_`` and ``-``; never a Windows device name), at most
    :data:`MAX_FILE_STEM` characters before ``suffix`` (a longer one is cut and ends in
    8 hex digits of the id's SHA-256, so that it stays unique)."""
    stem = mef_name(tree_id).strip("_") or "tree"
    if stem.lower() in _WINDOWS_RESERVED:
        stem += "_"
    if len(stem) > MAX_FILE_STEM:
        import hashlib

        digest = hashlib.sha256(tree_id.encode("utf-8")).hexdigest()[:8]
        stem = f"{stem[: MAX_FILE_STEM - 9].rstrip('-')}-{digest}"
    return stem + suffix


def mef_file_names(tree_ids: Iterable[str], suffix: str = ".xml") -> dict[str, str]:
    """A file name for each of several ids, unique even on case-insensitive file systems:
    :func:`mef_file_name`, and for ids whose names would clash, that name with 8 hex digits
    of the id's SHA-256 before ``suffix``. Deterministic for a given set of ids."""
    ids = list(dict.fromkeys(tree_ids))
    plain = {i: mef_file_name(i, suffix) for i in ids}
    count: dict[str, int] = {}
    for name in plain.values():
        count[name.lower()] = count.get(name.lower(), 0) + 1
    out = {}
    for i in ids:
        name = plain[i]
        if count[name.lower()] > 1:
            import hashlib

            digest = hashlib.sha256(i.encode("utf-8")).hexdigest()[:8]
            name = f"{name[: -len(suffix)] if suffix else name}-{digest}{suffix}"
        out[i] = name
    return out
