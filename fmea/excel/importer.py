"""Import: an FMEA workbook (as exported, then edited by an engineer) is a study.

``read_workbook(path) -> Study`` reads the input sheets into the same plain data the TOML
files hold and validates it with the very parsers of :mod:`fmea.model.study` and :mod:`fmea.model.scales`,
through a field reader whose errors name ``FILE: Sheet!B7`` instead of a TOML field path.
Nothing computed is read back: O, S, RPN and AP are recomputed by the next run (cached formula
values are never looked at). The engineer's per-row columns become the study's entries; an
edited S or O cell becomes an override (see :mod:`fmea.excel.layout` for how an edit is told
from the toolkit's own number), counted only with a justification.
"""

from __future__ import annotations

import datetime as _dt
import json
import re
import warnings
from collections.abc import Mapping
from dataclasses import MISSING, replace
from pathlib import Path
from typing import Any

from openpyxl.utils import get_column_letter

from fmea import bounds as B
from fmea.errors import FmeaInputError, FmeaWarning, OverrideWarning, StudyError, StudyWarning
from fmea.excel import layout as L
from fmea.excel import versions as V
from fmea.excel.fastread import CellBudget, SheetData, read_sheet
from fmea.excel.limits import DEFAULT_LIMITS, Limits
from fmea.excel.safety import open_workbook, refuse_merged
from fmea.model import formats as F
from fmea.model.schema import REQUIRED
from fmea.model.study import (
    Study,
    _check_references,
    _Fields,
    check_common_cause,
    check_hazards,
    check_size,
    in_row_order,
    parse_architecture,
    parse_conditions,
    parse_entries,
    parse_failures,
    parse_fault_trees,
    parse_reference,
    parse_revisions,
    parse_schemes,
    parse_study_data,
    parse_targets,
    parse_technologies,
)
from fmea.plain import loads_bounded
from fmea.worksheet import DEFAULT_CONTROL

_TRAIL = re.compile(r"(\.[^.\[\]]+|\[\d+\])$")


class _CellFields(_Fields):
    """The field reader of :mod:`fmea.model.study` with errors located at ``FILE: Sheet!Cell``.

    ``cells`` maps a field path (``technologies.HSA.subsystems.valves.rate_per_h``) to the cell
    that holds it; an error on a path without its own cell is located at its nearest parent's.
    ``keys`` maps a path to the cell that holds its *name*, where a sheet keeps names apart
    from values (the Design space sheet's column A): an error about the name (an unknown field)
    is located there (:func:`fmea.model.schema.key_error`).
    """

    def __init__(
        self, book: str, cells: Mapping[str, str], fallback: str, keys: Mapping[str, str] | None = None
    ) -> None:
        super().__init__(Path(book))
        self.book = book
        self.cells = cells
        self.fallback = fallback
        self.keys = {} if keys is None else keys  # filled as the sheet is read

    def where(self, field_path: str) -> str:
        path = field_path
        while path:
            if path in self.cells:
                return self.cells[path]
            shorter = _TRAIL.sub("", path)
            if shorter == path:
                break
            path = shorter
        return self.fallback

    def err(self, field_path: str, message: str) -> StudyError:
        return StudyError(f"{self.book}: {self.where(field_path)}", message)

    def key_err(self, field_path: str, message: str) -> StudyError:
        cell = self.keys.get(field_path)
        return self.err(field_path, message) if cell is None else StudyError(f"{self.book}: {cell}", message)


def _text(value: Any) -> Any:
    """A cell's value where text is expected: numbers and dates become their text."""
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, _dt.datetime):
        return value.date().isoformat() if value.time() == _dt.time() else value.isoformat()
    if isinstance(value, _dt.date):
        return value.isoformat()
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def _empty(value: Any) -> bool:
    return value is None or (isinstance(value, str) and value.strip() == "")


def _words(value: Any) -> list[str]:
    if _empty(value):
        return []
    return [w for w in re.split(r"[\s,;]+", str(_text(value))) if w]


def _pair(values: tuple[Any, ...]) -> tuple[Any, Any]:
    """The first two cells of a row (None where it has fewer)."""
    return (values[0] if values else None, values[1] if len(values) > 1 else None)


def _setting_default(section: str, key: str) -> Any:
    """The default of a Settings-sheet field from the schema of study.toml (architecture.toml
    for the vehicle and drawing sections); ``MISSING`` for a field there is no such default."""
    schema = F.ARCHITECTURE if section in L.ARCHITECTURE_SECTIONS else F.STUDY
    table = schema.root.fields.get(section)
    node = getattr(table, "fields", {}).get(key)
    default = getattr(node, "default", REQUIRED)
    return MISSING if default is REQUIRED or default is None else default


class WorkbookReadWarning(FmeaWarning):
    """A workbook read with a default where an earlier version of the toolkit wrote nothing."""


class RegeneratedRowWarning(StudyWarning):
    """Worksheet rows the study makes that the FMEA sheet lacks (a deleted row): made again."""


class HiddenSheetsWarning(WorkbookReadWarning):
    """A workbook with sheets Excel does not show (hidden or veryHidden): what a study reads
    from them cannot be reviewed in the workbook as it opens."""


class _Sheet:
    """A table sheet read by its header row: cells by header, with their coordinates.

    ``filled`` names the columns the toolkit always writes a value into: a blank there is an
    error, never read as the parser's default (a blank cant deficiency is not 0.0). A column of
    :data:`fmea.excel.layout.ADDED_COLUMNS` that the sheet lacks altogether (a workbook written
    before the toolkit had it) is read as that column's default, with a warning that says so.
    """

    def __init__(
        self,
        book: str,
        title: str,
        data: SheetData,
        header_row: int,
        required: tuple[str, ...],
        filled: tuple[str, ...] = (),
        defaults: list[str] | None = None,
    ) -> None:
        from openpyxl.utils import get_column_letter

        self.book, self.title = book, title
        refuse_merged(title, data.merged, book)
        self.col: dict[str, int] = {}
        self.letter: dict[str, str] = {}
        every = data.rows
        header = next((values for r, values in every if r == header_row), ())
        names = {str(text).strip() for text in header if not _empty(text)}
        added = L.ADDED_COLUMNS.get(title, {})
        absent = [name for name in (*required, *filled) if name in added and name not in names]
        for name in absent:
            if defaults is not None:  # an older format: said once, in the reader's note
                defaults.append(f"{title} column {name}: {added[name]}")
                continue
            warnings.warn(
                f"{book}: {title}!{header_row}:{header_row}: no column {name!r} (a workbook written before "
                f"the toolkit had it): read as {added[name]}",
                WorkbookReadWarning,
                stacklevel=2,
            )
        filled = tuple(f for f in filled if f not in absent)
        required = tuple(f for f in dict.fromkeys((*required, *filled)) if f not in absent)
        for j, text in enumerate(header, start=1):
            if _empty(text):
                continue
            name = str(text).strip()
            if name in self.col:
                raise StudyError(
                    f"{book}: {self.title}!{get_column_letter(j)}{header_row}",
                    f"duplicate column {name!r}: expected each header once",
                )
            self.col[name], self.letter[name] = j, get_column_letter(j)
        for name in required:
            if name not in self.col:
                raise StudyError(
                    f"{book}: {self.title}!{header_row}:{header_row}",
                    f"missing column {name!r} (expected the header row to hold {', '.join(required)})",
                )
        self.rows: list[tuple[int, tuple[Any, ...]]] = []
        named = set(self.col.values())
        for r, values in every:
            if r <= header_row or all(_empty(v) for v in values):
                continue
            for j in range(1, len(values) + 1):
                if j not in named and not _empty(values[j - 1]):
                    raise StudyError(
                        f"{book}: {self.title}!{get_column_letter(j)}{r}",
                        "a value in a column without a header: expected a header in row "
                        f"{header_row} for every column that holds values",
                    )
            for name in filled:
                if self.get(values, name) is None:
                    raise self.err(
                        name,
                        r,
                        "blank; expected a value — type it (the toolkit wrote one here; a blank "
                        "cell is not read as a default)",
                    )
            self.rows.append((r, values))

    def get(self, values: tuple[Any, ...], name: str) -> Any:
        j = self.col.get(name)
        if j is None or j > len(values):
            return None
        v = values[j - 1]
        return None if _empty(v) else v

    def cell(self, name: str, r: int) -> str:
        return f"{self.title}!{self.letter[name]}{r}" if name in self.letter else f"{self.title}!A{r}"

    def err(self, name: str, r: int, message: str) -> StudyError:
        return StudyError(f"{self.book}: {self.cell(name, r)}", message)


class _Reader:
    def __init__(self, path: Path, limits: Limits = DEFAULT_LIMITS) -> None:
        self.path = path
        self.book = str(path)
        self.wb = open_workbook(path, read_only=True, limits=limits)
        self.budget = CellBudget(limits.cells)  # shared by all the sheets read
        self._read: dict[str, SheetData] = {}
        #: What this workbook lacks and is read with a default, for the one note of :meth:`study`.
        self.defaults: list[str] = []
        self.format, self.written_by = self._format()
        missing = [s for s in L.INPUT_SHEETS if s not in self.wb.sheetnames]
        if (
            missing
            and L.POSITIONS in missing
            and self.format == L.FIRST_WORKBOOK_FORMAT
            and L.FMEA in self.wb.sheetnames
        ):
            raise StudyError(
                f"{self.book}: sheet {L.POSITIONS!r}",
                f"missing: the workbook predates workbook format {L.FIRST_WORKBOOK_FORMAT}, the first with "
                "the architecture on sheets (Positions, Layouts) and the oldest this version reads and "
                "upgrades; write it again from its study folder with 'fmea run STUDY --out DIR'",
            )
        if missing:
            raise StudyError(
                f"{self.book}: sheet {missing[0]!r}",
                f"missing: expected an FMEA workbook with the sheets {', '.join(L.INPUT_SHEETS)}",
            )
        self._note_hidden_sheets()
        if self.format >= 2:  # older formats wrote the results sheets unprotected
            self._note_unprotected_results()

    @property
    def older(self) -> bool:
        """Whether the workbook is of an older format than the one this version writes."""
        return self.format < L.WORKBOOK_FORMAT

    def _format(self) -> tuple[int, str]:
        """The workbook format and the version that wrote it (:func:`~fmea.excel.versions.workbook_format`)."""
        if L.COVER not in self.wb.sheetnames:
            return L.FIRST_WORKBOOK_FORMAT, ""
        cover = {
            r: tuple(_text(v) if j == 0 else v for j, v in enumerate(values))
            for r, values in self.cells(L.COVER).items()
        }
        return V.workbook_format(self.book, cover)

    def _note_unprotected_results(self) -> None:
        """Warn, naming them, of result sheets whose protection was removed (the toolkit writes
        them protected): what is typed there is recomputed away, never read."""
        names = [n for n in L.RESULT_SHEETS if n in self.wb.sheetnames and not V.sheet_protected(self.wb[n])]
        if names:
            warnings.warn(V.unprotected_text(self.book, names), V.ComputedSheetWarning, stacklevel=3)

    def _note_hidden_sheets(self) -> None:
        """Warn, naming them, of sheets hidden from view (the toolkit hides none): a hidden
        input sheet is read like any other, so what the study holds would not be seen."""
        read = {*L.INPUT_SHEETS, *L.OPTIONAL_INPUT_SHEETS, L.FAULT_TREES, L.REFERENCE}
        hidden = [
            (ws.title, ws.sheet_state)
            for ws in self.wb.worksheets
            if getattr(ws, "sheet_state", "visible") not in (None, "visible")
        ]
        if hidden:
            listed = ", ".join(
                f"{title!r} ({state}, {'read as input' if title in read else 'not read'})" for title, state in hidden
            )
            warnings.warn(
                f"{self.book}: sheets hidden from view: {listed}; unhide them to review what the study holds",
                HiddenSheetsWarning,
                stacklevel=3,
            )

    def data(self, name: str) -> SheetData:
        """A sheet's rows and merged ranges, read once, whole (the dimension a file declares is
        not trusted: a stale one would hide cells) and within the workbook's cell budget."""
        if name not in self._read:
            self._read[name] = read_sheet(self.wb[name], self.book, self.budget)
        return self._read[name]

    def cells(self, name: str) -> dict[int, tuple[Any, ...]]:
        """A sheet's rows by number, merged cells refused (for the sheets read by position)."""
        data = self.data(name)
        refuse_merged(name, data.merged, self.book)
        return dict(data.rows)

    def sheet(
        self,
        name: str,
        required: tuple[str, ...] = (),
        header_row: int = 1,
        filled: tuple[str, ...] = (),
        bound: tuple[int, str] | None = None,
    ) -> _Sheet:
        """A table sheet; with ``bound`` = (most rows, what they are), a sheet with more data
        rows is refused at the first row past the bound (:mod:`fmea.bounds`)."""
        sh = _Sheet(
            self.book, name, self.data(name), header_row, required, filled, self.defaults if self.older else None
        )
        if bound is not None and len(sh.rows) > bound[0]:
            most, what = bound
            raise sh.err(
                "id",
                sh.rows[most][0],
                f"more than {most} {what}: the toolkit reads at most {most} "
                "(a bound far above any real study: docs/hostile-inputs.md)",
            )
        return sh

    def fields(self, cells: Mapping[str, str], fallback: str, keys: Mapping[str, str] | None = None) -> _CellFields:
        return _CellFields(self.book, cells, fallback, keys)

    # ----------------------------------------------------------------- sheets

    def unique(self, sh: _Sheet, r: int, name: str, value: Any, seen: dict[Any, int]) -> None:
        if value in seen:
            raise sh.err(name, r, f"duplicate {value!r} (also in row {seen[value]}): expected each id once")
        seen[value] = r

    def study_data(self) -> tuple[dict[str, Any], dict[str, str]]:
        """Cover (meta) and Settings as the data of study.toml, with the cell of each field."""
        rows = self.cells(L.COVER)
        cells: dict[str, str] = {}
        meta: dict[str, Any] = {}
        start = next((r for r, values in sorted(rows.items()) if values[:1] == (L.COVER_HEADER,)), None)
        if start is None:
            raise StudyError(
                f"{self.book}: {L.COVER}!A1",
                f"no {L.COVER_HEADER!r} header: expected the study fields "
                "(id, title, revision, date, author, ...) under it",
            )
        for r in range(start + 1, start + 2 + len(rows)):  # the fields: consecutive rows, up to the first empty one
            key, value = _pair(rows.get(r, ()))
            if _empty(key):
                break
            key = str(_text(key)).strip()
            if key in meta:
                raise StudyError(f"{self.book}: {L.COVER}!A{r}", f"duplicate study field {key!r}")
            meta[key] = "" if _empty(value) else _text(value)
            cells[f"study.{key}"] = f"{L.COVER}!B{r}"
        sh = self.sheet(L.SETTINGS, ("section", "field", "value"))
        data: dict[str, Any] = {"study": meta}
        for r, row in sh.rows:
            section, key, value = (sh.get(row, "section"), sh.get(row, "field"), sh.get(row, "value"))
            if section == "simulators":
                raise sh.err(
                    "section",
                    r,
                    "a workbook cannot configure simulators (a simulator's program would run on "
                    "this machine): delete the row, and configure it in a study folder's study.toml "
                    "or a file named with --simulators FILE",
                )
            if section not in (*L.SETTINGS_SECTIONS, *L.ARCHITECTURE_SECTIONS):
                raise sh.err(
                    "section",
                    r,
                    f"expected one of {', '.join((*L.SETTINGS_SECTIONS, *L.ARCHITECTURE_SECTIONS))}, got {section!r}",
                )
            if _empty(key):
                raise sh.err("field", r, "missing: expected the name of a setting")
            key = str(_text(key))
            cells[f"{section}.{key}"] = sh.cell("value", r)
            if section == "targets":  # field HAZARD.KEY: a nested table of study.toml
                hazard, _, tkey = key.rpartition(".")
                if not hazard:
                    raise sh.err(
                        "field", r, f"expected HAZARD.tolerable_per_h, HAZARD.sil or HAZARD.source, got {key!r}"
                    )
                # errors about the hazard itself (unknown, a rate and a SIL both) name its first row
                cells.setdefault(f"targets.{hazard}", sh.cell("field", r))
                if value is None:
                    raise sh.err("value", r, "blank; expected a value — type it, or delete the row")
                data.setdefault("targets", {}).setdefault(hazard, {})[tkey] = (
                    _text(value) if tkey == "source" else value
                )
                continue
            if value is None:
                default = _setting_default(section, key)
                if key == "ap_flag":
                    value = ""  # no level flagged (what the export writes for an empty list)
                elif key == "severity_source":
                    raise sh.err(
                        "value",
                        r,
                        "blank; expected a severity source — a simulator plugin (fmea plugins), a "
                        "recorded dataset, or the path of a recorded table",
                    )
                elif default == "":
                    continue  # an empty source text
                elif default is not MISSING:
                    shown = " ".join(default) if isinstance(default, tuple) else default
                    raise sh.err(
                        "value", r, f"blank; expected a value — type it, or delete the row to use the default ({shown})"
                    )
            if key == "ap_flag":
                value = _words(value)
            elif (
                key in ("severity_source", "source", "beta_source", "ccf_rate_rule", "exposure_source", "ccf")
                or section in L.ARCHITECTURE_SECTIONS
            ):
                value = _text(value)
            data.setdefault(section, {})[key] = value
        return data, cells

    def architecture(self, vehicle: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, str]]:
        """Positions and Layouts (and the Settings sheet's vehicle and drawing rows) as the
        data of architecture.toml."""
        cells: dict[str, str] = {}
        positions: dict[str, Any] = {}
        sh = self.sheet(L.POSITIONS, ("id",), bound=(B.MAX_POSITIONS, "positions"))
        seen: dict[Any, int] = {}
        kinds = [h for h in sh.col if h not in ("id", "label")]
        for r, row in sh.rows:
            pid = _text(sh.get(row, "id"))
            if pid is None:
                raise sh.err("id", r, "missing: expected a position id")
            self.unique(sh, r, "id", pid, seen)
            raw: dict[str, Any] = {"groups": {}}
            if sh.get(row, "label") is not None:
                raw["label"] = _text(sh.get(row, "label"))
            for k in kinds:
                if sh.get(row, k) is not None:
                    raw["groups"][k] = _text(sh.get(row, k))
                    cells[f"positions.{pid}.groups.{k}"] = sh.cell(k, r)
            positions[pid] = raw
            cells[f"positions.{pid}"] = sh.cell("id", r)
            cells[f"positions.{pid}.label"] = sh.cell("label", r)
        layouts: dict[str, Any] = {}
        # an older format wrote a layout without positions as a blank cell (read as none, and said)
        sh = self.sheet(
            L.LAYOUTS,
            ("id", "positions"),
            bound=(B.MAX_LAYOUTS, "layouts"),
            filled=() if self.older else ("positions",),
        )
        seen = {}
        for r, row in sh.rows:
            lid = _text(sh.get(row, "id"))
            if lid is None:
                raise sh.err("id", r, "missing: expected a layout id")
            self.unique(sh, r, "id", lid, seen)
            if sh.get(row, "positions") is None:
                self.defaults.append(
                    f"{sh.cell('positions', r)} blank: layout {lid} without positions ({L.NO_POSITIONS})"
                )
            raw = {"positions": L.parse_selection(str(_text(sh.get(row, "positions")) or L.NO_POSITIONS))}
            for c in L.LAYOUT_COLUMNS[1:]:
                if c.field != "positions" and sh.get(row, c.header) is not None:
                    raw[c.field] = _text(sh.get(row, c.header))
                cells[f"layouts.{lid}.{c.field}"] = sh.cell(c.header, r)
            layouts[lid] = raw
            cells[f"layouts.{lid}"] = sh.cell("id", r)
        data = {
            "vehicle": dict(vehicle.get("vehicle", {})),
            "positions": positions,
            "layouts": layouts,
            "drawing": dict(vehicle.get("drawing", {})),
        }
        return data, cells

    def technologies(self) -> tuple[dict[str, Any], dict[str, str]]:
        cells: dict[str, str] = {}
        techs: dict[str, Any] = {}
        sh = self.sheet(L.TECHNOLOGIES, ("id",), filled=("force_max_kN",))
        seen: dict[Any, int] = {}
        for r, row in sh.rows:
            tid = _text(sh.get(row, "id"))
            if tid is None:
                raise sh.err("id", r, "missing: expected a technology id")
            self.unique(sh, r, "id", tid, seen)
            raw: dict[str, Any] = {"subsystems": {}}
            for name in ("label", "description"):
                if sh.get(row, name) is not None:
                    raw[name] = _text(sh.get(row, name))
            if sh.get(row, "force_max_kN") is not None:
                raw["force_max_kN"] = sh.get(row, "force_max_kN")
            techs[tid] = raw
            cells[f"technologies.{tid}"] = sh.cell("id", r)
            for name in ("label", "description", "force_max_kN"):
                cells[f"technologies.{tid}.{name}"] = sh.cell(name, r)
        sh = self.sheet(L.RATES, ("technology", "sub-system", "rate_per_h"))
        seen = {}
        for r, row in sh.rows:
            tid, sid = _text(sh.get(row, "technology")), _text(sh.get(row, "sub-system"))
            if tid not in techs:
                raise sh.err(
                    "technology",
                    r,
                    f"unknown technology {tid!r}: expected one of the {L.TECHNOLOGIES} sheet ({', '.join(techs)})",
                )
            if sid is None:
                raise sh.err("sub-system", r, "missing: expected a sub-system id")
            self.unique(sh, r, "sub-system", (tid, sid), seen)
            raw = {}
            for name in ("label", "source", "scope", "vote"):
                if name in sh.col and sh.get(row, name) is not None:
                    raw[name] = _text(sh.get(row, name))
            for name in ("rate_per_h", "error_factor", "vote_beta"):
                if name in sh.col and sh.get(row, name) is not None:
                    raw[name] = sh.get(row, name)
            techs[tid]["subsystems"][sid] = raw
            base = f"technologies.{tid}.subsystems.{sid}"
            cells[base] = sh.cell("sub-system", r)
            for name in ("label", "rate_per_h", "source", "error_factor", "scope", "vote", "vote_beta"):
                if name not in sh.col:
                    continue
                cells[f"{base}.{name}"] = sh.cell(name, r)
        return {"technologies": techs}, cells

    def failures(self, techs: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, str]]:
        cells: dict[str, str] = {}
        cases: dict[str, Any] = {}
        # targets and conditions are always written: a blank is an error, never "all" / "none"
        sh = self.sheet(
            L.CASES,
            ("id", "configuration", "scope"),
            bound=(B.MAX_FAILURE_CASES, "failure cases"),
            filled=("targets", "conditions"),
        )
        seen: dict[Any, int] = {}
        for r, row in sh.rows:
            fid = _text(sh.get(row, "id"))
            if fid is None:
                raise sh.err("id", r, "missing: expected a failure case id")
            self.unique(sh, r, "id", fid, seen)
            raw: dict[str, Any] = {"subsystems": {t: [] for t in techs}}
            for name in ("type", "label", "configuration", "scope", "effect"):
                if sh.get(row, name) is not None:
                    raw[name] = _text(sh.get(row, name))
            raw["conditions"] = _words(sh.get(row, "conditions"))
            if sh.get(row, "targets") is not None:
                raw["targets"] = L.parse_selection(str(_text(sh.get(row, "targets"))))
            if sh.get(row, "detection_delay_s") is not None:
                raw["detection_delay_s"] = sh.get(row, "detection_delay_s")
            cases[fid] = raw
            cells[f"failures.{fid}"] = sh.cell("id", r)
            for name in (
                "type",
                "label",
                "configuration",
                "targets",
                "scope",
                "conditions",
                "effect",
                "detection_delay_s",
            ):
                cells[f"failures.{fid}.{name}"] = sh.cell(name, r)
            cells[f"failures.{fid}.subsystems"] = f"{L.MAPPING}!A1"
        sh = self.sheet(L.MAPPING, ("technology", "sub-system"))
        for name in sh.col:
            if name in ("technology", "sub-system"):
                continue
            if name not in cases:
                raise sh.err(
                    name, 1, f"unknown failure case {name!r}: expected a column per case of the {L.CASES} sheet"
                )
            cells[f"failures.{name}.subsystems"] = sh.cell(name, 1)
        ticks: dict[tuple[str, str], list[tuple[int, int, str]]] = {}  # (case, tech) -> [(order, row, sub-system)]
        for r, row in sh.rows:
            tid, sid = _text(sh.get(row, "technology")), _text(sh.get(row, "sub-system"))
            if tid not in techs or sid not in techs[tid]["subsystems"]:
                raise sh.err("sub-system", r, f"unknown sub-system {tid}/{sid}: expected a row of the {L.RATES} sheet")
            for fid in cases:
                if fid not in sh.col:
                    continue
                v = sh.get(row, fid)
                if v is None:
                    continue
                if isinstance(v, str) and v.strip().lower() in ("x", "✓", "✔"):
                    order = 0
                elif isinstance(v, int) and not isinstance(v, bool) and v >= 1:
                    order = v
                else:
                    raise sh.err(fid, r, f"expected x (or an order number 1, 2, ...) or an empty cell, got {v!r}")
                ticks.setdefault((fid, tid), []).append((order, r, sid))
        for (fid, tid), items in ticks.items():
            numbered = {o > 0 for o, *_ in items}
            if len(numbered) > 1:
                r = items[0][1]
                raise sh.err(
                    fid, r, f"mixes x and order numbers for {tid}: expected x everywhere or numbers everywhere"
                )
            items.sort(key=lambda t: (t[0], t[1]))  # by order number, else in the rows' order
            cases[fid]["subsystems"][tid] = [sid for _, _, sid in items]
            for i, (_, r, _) in enumerate(items):
                cells[f"failures.{fid}.subsystems.{tid}[{i}]"] = sh.cell(fid, r)
        return {"failures": cases}, cells

    def schemes(self) -> tuple[dict[str, Any], dict[str, str]]:
        cells: dict[str, str] = {}
        schemes: dict[str, Any] = {}
        sh = self.sheet(L.SCHEMES, ("id", "layout"), filled=L.SCHEME_FILLED, bound=(B.MAX_SCHEMES, "schemes"))
        seen: dict[Any, int] = {}
        for r, row in sh.rows:
            sid = _text(sh.get(row, "id"))
            if sid is None:
                raise sh.err("id", r, "missing: expected a scheme id")
            self.unique(sh, r, "id", sid, seen)
            raw: dict[str, Any] = {"channels": []}
            for c in L.SCHEME_COLUMNS[1:]:
                v = sh.get(row, c.header)
                if v is not None:
                    raw[c.field] = _text(v) if c.field in ("label", "column", "layout", "backup", "description") else v
                cells[f"schemes.{sid}.{c.field}"] = sh.cell(c.header, r)
            schemes[sid] = raw
            cells[f"schemes.{sid}"] = sh.cell("id", r)
            cells[f"schemes.{sid}.channels"] = sh.cell("id", r)
        sh = self.sheet(L.CHANNELS, ("scheme", "role", "technology"), filled=("force_max_kN",))
        for r, row in sh.rows:
            sid = _text(sh.get(row, "scheme"))
            if sid not in schemes:
                raise sh.err("scheme", r, f"unknown scheme {sid!r}: expected an id of the {L.SCHEMES} sheet")
            raw = {}
            for c in L.CHANNEL_COLUMNS[1:]:
                v = sh.get(row, c.header)
                if v is not None:
                    raw[c.field] = _text(v) if c.field != "force_max_kN" else v
            if isinstance(raw.get("technology"), str):
                tech = L.parse_technology_cell(raw["technology"])
                if tech is None:
                    raise sh.err(
                        "technology",
                        r,
                        f"expected a technology id or GROUP-KIND: GROUP=TECH, … (bogie: front=EHA, rear=HSA), "
                        f"got {raw['technology']!r}",
                    )
                raw["technology"] = tech
            i = len(schemes[sid]["channels"])
            schemes[sid]["channels"].append(raw)
            cells[f"schemes.{sid}.channels[{i}]"] = sh.cell("scheme", r)
            for c in L.CHANNEL_COLUMNS[1:]:
                cells[f"schemes.{sid}.channels[{i}].{c.field}"] = sh.cell(c.header, r)
        return {"schemes": schemes}, cells

    def conditions(self) -> tuple[dict[str, Any], dict[str, str]]:
        cells: dict[str, str] = {}
        conds: dict[str, Any] = {}
        sh = self.sheet(
            L.CONDITIONS, ("id", "speed_kmh"), filled=L.CONDITION_FILLED, bound=(B.MAX_CONDITIONS, "conditions")
        )
        seen: dict[Any, int] = {}
        for r, row in sh.rows:
            cid = _text(sh.get(row, "id"))
            if cid is None:
                raise sh.err("id", r, "missing: expected a condition id")
            self.unique(sh, r, "id", cid, seen)
            raw: dict[str, Any] = {}
            for c in L.CONDITION_COLUMNS[1:]:
                v = sh.get(row, c.header)
                if v is not None:
                    raw[c.field] = _text(v) if c.field in ("label", "short", "irregularity", "hand") else v
                cells[f"conditions.{cid}.{c.field}"] = sh.cell(c.header, r)
            conds[cid] = raw
            cells[f"conditions.{cid}"] = sh.cell("id", r)
        return {"conditions": conds}, cells

    def scales(self) -> dict[str, Any]:
        from fmea.model.scales import Scales, scale_from_dict

        out = {}
        for name, title in L.SCALE_SHEETS.items():
            rows = self.cells(title)
            data: dict[str, Any] = {}
            cells: dict[str, str] = {}
            for r in range(1, L.SCALE_HEADER_ROW):
                key, value = _pair(rows.get(r, ()))
                if key in L.SCALE_KEYS:
                    cells[f"{name}.{key}"] = f"{title}!B{r}"
                    if not _empty(value):
                        data[key] = _text(value)
            sh = self.sheet(title, ("rank", "from", "below"), header_row=L.SCALE_HEADER_ROW)
            ranks = []
            for i, (r, row) in enumerate(sh.rows):
                raw = {}
                for c in L.SCALE_COLUMNS:
                    v = sh.get(row, c.header)
                    if v is not None:
                        raw[c.field] = _text(v) if c.field in ("impact", "description") else v
                    cells[f"{name}.ranks[{i}].{c.field}"] = sh.cell(c.header, r)
                cells[f"{name}.ranks[{i}]"] = sh.cell("from", r)
                ranks.append(raw)
            data["ranks"] = ranks
            cells[f"{name}.ranks"] = f"{title}!A{L.SCALE_HEADER_ROW}"
            fields = self.fields(cells, f"{title}!A1")
            try:
                scale = scale_from_dict(name, data)
            except FmeaInputError as exc:
                raise fields.err(exc.location, exc.message) from None
            if name != "detection" and scale.qualitative:
                raise fields.err(f"{name}.quantity", "the occurrence and severity scales must be quantitative")
            out[name] = scale
        return {"scales": Scales(**out)}

    def action_priority(self) -> Any:
        from fmea.model.priority import ActionPriorityTable

        source = _pair(self.cells(L.AP).get(1, ()))[1]
        cols = ("S", "O", *[f"D={d}" for d in range(1, 11)])
        sh = self.sheet(L.AP, cols, header_row=L.AP_HEADER_ROW)
        if len(sh.rows) != 100:
            raise StudyError(
                f"{self.book}: {L.AP}!A{L.AP_FIRST_ROW}",
                f"expected 100 rows, one per (S, O) with S and O from 1 to 10, got {len(sh.rows)}",
            )
        rules, cells = [], {}
        for i, (r, row) in enumerate(sh.rows):
            s, o = i // 10 + 1, i % 10 + 1
            if (sh.get(row, "S"), sh.get(row, "O")) != (s, o) or r != L.AP_FIRST_ROW + i:
                raise sh.err(
                    "S",
                    r,
                    f"expected S={s}, O={o} in row {L.AP_FIRST_ROW + i} (the AP formula looks rows up by "
                    "position: rows in order, none inserted)",
                )
            rules.append({"s": str(s), "o": str(o), "ap": [sh.get(row, f"D={d}") for d in range(1, 11)]})
            cells[f"rules[{i}]"] = sh.cell("S", r)
            for j in range(10):
                cells[f"rules[{i}].ap[{j}]"] = sh.cell(f"D={j + 1}", r)
        data = {
            "source": "" if _empty(source) else _text(source),
            "d_bands": [str(d) for d in range(1, 11)],
            "rules": rules,
        }
        try:
            return ActionPriorityTable.from_dict(data, location="")
        except FmeaInputError as exc:
            raise self.fields(cells, f"{L.AP}!A1").err(exc.location.lstrip(": "), exc.message) from None

    def _json(self, title: str, what: str) -> Any:
        """The JSON a sheet holds in column A (one line per row), or None without the sheet."""
        if title not in self.wb.sheetnames:
            return None
        rows = self.data(title).rows  # one JSON line per row of column A; row n is line n
        last = max((r for r, _ in rows), default=0)
        first_column = {r: values[0] for r, values in rows if values}
        lines = ["" if first_column.get(r) is None else str(first_column[r]) for r in range(1, last + 1)]
        text = "\n".join(lines).strip()
        if not text:
            return None
        try:
            data = loads_bounded(text)  # its depth checked before the parser recurses into it
        except json.JSONDecodeError as exc:
            raise StudyError(
                f"{self.book}: {title}!A{exc.lineno}", f"expected {what} as JSON (as exported): {exc.msg}"
            ) from None
        except ValueError as exc:
            raise StudyError(
                f"{self.book}: {title}!A1", f"the JSON is nested too deeply ({exc}): expected {what} as exported"
            ) from None
        if not isinstance(data, dict):
            raise StudyError(f"{self.book}: {title}!A1", f"expected {what} as a JSON object")
        return data

    def risk_matrix(self) -> Any:
        """The Risk matrix sheet (its sections by their titles in column A), or ``None`` for a
        workbook without one (the bundled study's matrix is taken then, with a note)."""
        from fmea.model.study import parse_risk_matrix

        if L.RISK_MATRIX not in self.wb.sheetnames:
            return None
        rows = self.cells(L.RISK_MATRIX)
        cells: dict[str, str] = {}
        data: dict[str, Any] = {
            "source": "",
            "frequency_categories": [],
            "severity_levels": [],
            "classes": [],
            "matrix": {},
        }
        key, value = _pair(rows.get(1, ()))
        if _text(key) == L.RISK_SOURCE_KEY:
            data["source"] = _text(value) or ""
            cells["source"] = f"{L.RISK_MATRIX}!B1"
        section, idx = None, 0
        header: list[str] = []
        for r in sorted(rows):
            values = rows[r]
            first = _text(values[0]) if values else None
            if all(_empty(v) for v in values):
                continue
            if first in L.RISK_SECTIONS and all(_empty(v) for v in values[1:]):
                section, header, idx = first, [], 0
                continue
            if section is None:
                continue
            if not header:
                header = [(_text(v) or "").strip() for v in values]
                continue
            if section == "matrix":
                fid = _text(values[0])
                row = {}
                for j, lv in enumerate(header[1:], start=1):
                    if lv:
                        row[lv] = _text(values[j]) if j < len(values) else None
                        cells[f"matrix.{fid}.{lv}"] = f"{L.RISK_MATRIX}!{get_column_letter(j + 1)}{r}"
                data["matrix"][str(fid)] = row
                cells[f"matrix.{fid}"] = f"{L.RISK_MATRIX}!A{r}"
                continue
            name = {
                "frequency categories": "frequency_categories",
                "severity levels": "severity_levels",
                "classes": "classes",
            }[section]
            item = {}
            for j, col in enumerate(header):
                if not col:
                    continue
                v = values[j] if j < len(values) else None
                if not _empty(v):
                    item[col] = v if col in ("from_per_h", "below_per_h") else _text(v)
                cells[f"{name}[{idx}].{col}"] = f"{L.RISK_MATRIX}!{get_column_letter(j + 1)}{r}"
            cells[f"{name}[{idx}]"] = f"{L.RISK_MATRIX}!A{r}"
            data[name].append(item)
            idx += 1
        return parse_risk_matrix(self.fields(cells, f"{L.RISK_MATRIX}!A1"), data)

    def hazards(self) -> tuple[dict[str, Any], str, Any]:
        """The Hazard log sheet: the hazards, the apportionment method and the cell fields (for
        the cross-file checks); none for a workbook without the sheet."""
        from fmea.model.study import parse_hazards

        if L.HAZARD_LOG not in self.wb.sheetnames:
            self.defaults.append(f"no {L.HAZARD_LOG} sheet: no hazard log")
            return {}, "proportional", self.fields({}, f"{L.HAZARD_LOG}!A1")
        rows = self.cells(L.HAZARD_LOG)
        key, value = _pair(rows.get(1, ()))
        cells: dict[str, str] = {}
        method = "proportional"
        if _text(key) == L.HAZARD_METHOD_KEY:
            if _empty(value):
                raise StudyError(
                    f"{self.book}: {L.HAZARD_LOG}!B1", "blank; expected the apportionment method: proportional or equal"
                )
            method = _text(value)
            cells["apportionment.method"] = f"{L.HAZARD_LOG}!B1"
        sh = self.sheet(
            L.HAZARD_LOG,
            ("id", "title", "severity", "causes"),
            header_row=L.HAZARD_HEADER_ROW,
            filled=("id", "title", "severity", "causes", "status", "schemes"),
            bound=(B.MAX_HAZARDS, "hazards"),
        )
        hazards: dict[str, Any] = {}
        seen: dict[Any, int] = {}
        lists = {"causes", "schemes", "mitigation_rows"}
        for r, row in sh.rows:
            hid = _text(sh.get(row, "id"))
            self.unique(sh, r, "id", hid, seen)
            raw: dict[str, Any] = {}
            for c in L.HAZARD_COLUMNS[1:]:
                v = sh.get(row, c.header)
                cells[f"hazards.{hid}.{c.field}"] = sh.cell(c.header, r)
                if v is None:
                    continue
                if c.field in lists:
                    words = str(_text(v)).split()
                    raw[c.field] = "all" if c.field == "schemes" and words == ["all"] else words
                elif c.field == "mitigations":
                    raw[c.field] = [line.strip() for line in str(_text(v)).splitlines() if line.strip()]
                elif c.field in ("tolerable_per_h", "sil"):
                    raw[c.field] = v
                else:
                    raw[c.field] = _text(v)
            hazards[str(hid)] = raw
            cells[f"hazards.{hid}"] = sh.cell("id", r)
        fields = self.fields(cells, f"{L.HAZARD_LOG}!A1")
        if not hazards:
            return {}, method, fields
        parsed, method = parse_hazards(fields, {"hazards": hazards, "apportionment": {"method": method}})
        return parsed, method, fields

    def _note_defaults(self) -> None:
        """One note naming what the workbook lacks and was read with (:func:`~fmea.excel.versions.defaults_note`)."""
        if self.defaults:
            warnings.warn(
                V.defaults_note(self.book, self.format, self.written_by, self.defaults),
                V.WorkbookUpgradeNote,
                stacklevel=4,
            )

    def _note_absent_settings(self, data: Mapping[str, Any]) -> None:
        """In a workbook of an older format, the Settings rows it lacks (read as their defaults;
        in a current workbook a deleted row is the documented way to ask for the default)."""
        if self.older:
            self.defaults += V.absent_settings(data)

    def common_cause(self, data: dict[str, Any], cells: dict[str, str]) -> None:
        """The Common cause sheet into ``data["redundancy"]["ccf_groups"]`` (the data of
        study.toml), with each field's cell; nothing for a workbook without the sheet (a
        workbook written before the toolkit had it: no group declared)."""
        if L.COMMON_CAUSE not in self.wb.sheetnames:
            self.defaults.append(f"no {L.COMMON_CAUSE} sheet: no common-cause group declared")
            return
        sh = self.sheet(L.COMMON_CAUSE, ("id", "members"), filled=("id", "members"))
        groups = []
        for i, (r, row) in enumerate(sh.rows):
            raw: dict[str, Any] = {
                "id": _text(sh.get(row, "id")),
                "members": str(_text(sh.get(row, "members"))).split(),
            }
            for name in ("beta", "label", "source"):
                v = sh.get(row, name)
                if v is not None:
                    raw[name] = v if name == "beta" else _text(v)
            where = f"redundancy.ccf_groups[{i}]"
            cells[where] = sh.cell("id", r)
            for c in L.CCF_COLUMNS:
                cells[f"{where}.{c.field}"] = sh.cell(c.header, r)
            for j in range(len(raw["members"])):
                cells[f"{where}.members[{j}]"] = sh.cell("members", r)
            groups.append(raw)
        if groups:
            data.setdefault("redundancy", {})["ccf_groups"] = groups
        cells.setdefault("redundancy.ccf_groups", f"{L.COMMON_CAUSE}!A1")

    def design_space(self) -> tuple[dict[str, Any] | None, _CellFields]:
        """The Design space sheet as design-space.toml's data (validated; its references to
        the study are checked by :func:`fmea.model.designspace.design_space_of`), and the
        reader that names its cells; ``None`` without the sheet."""
        from fmea.model.designspace import TEXT_KINDS
        from fmea.model.schema import validate

        cells: dict[str, str] = {}
        keys: dict[str, str] = {}
        fields = self.fields(cells, f"{L.DESIGN_SPACE}!A1", keys)
        if L.DESIGN_SPACE not in self.wb.sheetnames:
            return None, fields
        rows = self.cells(L.DESIGN_SPACE)
        header = tuple(_text(v) for v in rows.get(1, ()))[: len(L.DESIGN_SPACE_HEADER)]
        if header[:2] != L.DESIGN_SPACE_HEADER[:2]:
            raise StudyError(
                f"{self.book}: {L.DESIGN_SPACE}!A1",
                f"expected the header {', '.join(L.DESIGN_SPACE_HEADER)} in row 1",
            )
        data: dict[str, Any] = {}
        for r in sorted(k for k in rows if k > 1):
            key, value = _pair(rows[r])
            if _empty(key) and _empty(value):
                continue
            where = f"{self.book}: {L.DESIGN_SPACE}!A{r}"
            if _empty(key):
                raise StudyError(where, "a value without a field: expected the field's path, e.g. choices.tech.options")
            path = str(_text(key)).strip()
            parts = path.split(".")
            if any(not p.strip() for p in parts) or len(parts) > B.MAX_DESIGN_SPACE_DEPTH:
                raise StudyError(
                    where,
                    f"expected a field path of at most {B.MAX_DESIGN_SPACE_DEPTH} names joined by dots "
                    f"(choices.tech.options), got {path[:80]!r}",
                )
            if _empty(value):
                raise StudyError(
                    f"{self.book}: {L.DESIGN_SPACE}!B{r}",
                    f"missing: {path} has no value (delete the row to leave the field out)",
                )
            node = data
            for depth, part in enumerate(parts[:-1]):
                node = node.setdefault(part, {})
                if not isinstance(node, dict):
                    raise StudyError(where, f"{'.'.join(parts[: depth + 1])} has a value of its own on an earlier row")
                cells.setdefault(".".join(parts[: depth + 1]), f"{L.DESIGN_SPACE}!A{r}")
            if parts[-1] in node:
                raise StudyError(where, f"{path} is given twice (again on this row)")
            if parts[-1] in L.DESIGN_SPACE_LISTS:
                items = [value] if not isinstance(value, str) else [v.strip() for v in value.split(",")]
                if any(isinstance(v, str) and not v for v in items):
                    raise StudyError(
                        f"{self.book}: {L.DESIGN_SPACE}!B{r}", "an empty item: expected items joined by commas"
                    )
                value = items
                for i in range(len(items)):
                    cells[f"{path}[{i}]"] = f"{L.DESIGN_SPACE}!B{r}"
            elif parts[-1] in L.DESIGN_SPACE_FLAGS and isinstance(value, str):
                flag = value.strip().lower()
                value = {"true": True, "false": False, "=true()": True, "=false()": False}.get(flag, value)
            elif isinstance(value, str):
                value = value.strip()
            node[parts[-1]] = value
            cells[path] = f"{L.DESIGN_SPACE}!B{r}"
            keys[path] = f"{L.DESIGN_SPACE}!A{r}"
        for cid, choice in (data.get("choices") or {}).items():
            if not isinstance(choice, dict) or not isinstance(choice.get("options"), list):
                continue
            kind = choice.get("kind") or cid
            if kind in TEXT_KINDS:
                continue
            numbers = []
            for item in choice["options"]:
                try:
                    numbers.append(float(item) if isinstance(item, str) else item)
                except ValueError:
                    raise fields.err(
                        f"choices.{cid}.options", f"expected numbers joined by commas ({kind}), got {item!r}"
                    ) from None
            choice["options"] = numbers
        return validate(F.DESIGN_SPACE.root, data, "", fields), fields

    def fault_trees(self) -> dict[str, Any]:
        data = self._json(L.FAULT_TREES, "the fault trees")
        if data is None:
            return {}
        return parse_fault_trees(self.fields({}, f"{L.FAULT_TREES}!A1"), data)

    def reference(self) -> dict[str, Any] | None:
        """The Reference results sheet: a table (keys above it), or the JSON of a workbook
        written before the table."""
        if L.REFERENCE not in self.wb.sheetnames:
            return None
        rows = self.cells(L.REFERENCE)
        first = _text(_pair(rows.get(min(rows, default=1), ()))[0]) if rows else None
        if first is None or str(first).lstrip().startswith("{"):
            written = self._json(L.REFERENCE, "the reference results")
            return None if written is None else parse_reference(self.fields({}, f"{L.REFERENCE}!A1"), written)
        data: dict[str, Any] = {kind: [] for kind in L.REFERENCE_KINDS}
        cells: dict[str, str] = {}
        for r in range(1, L.REFERENCE_HEADER_ROW):
            key, value = _pair(rows.get(r, ()))
            if _text(key) in L.REFERENCE_KEYS:
                cells[str(_text(key))] = f"{L.REFERENCE}!B{r}"
                if not _empty(value):
                    data[str(_text(key))] = value if key == "relative_tolerance" else _text(value)
        sh = self.sheet(L.REFERENCE, ("kind", "scheme", "failure"), header_row=L.REFERENCE_HEADER_ROW)
        for r, row in sh.rows:
            kind = _text(sh.get(row, "kind"))
            if kind not in L.REFERENCE_KINDS:
                raise sh.err("kind", r, f"expected one of {', '.join(L.REFERENCE_KINDS)}, got {kind!r}")
            i = len(data[kind])
            item: dict[str, Any] = {}
            for c in L.REFERENCE_COLUMNS[1:]:
                v = sh.get(row, c.header)
                cells[f"{kind}[{i}].{c.field}"] = sh.cell(c.header, r)
                if v is not None:
                    item[c.field] = v if c.field in ("rank", "probability_per_h", "rpn") else _text(v)
            cells[f"{kind}[{i}]"] = sh.cell("kind", r)
            data[kind].append(item)
        return parse_reference(self.fields(cells, f"{L.REFERENCE}!A1"), data)

    def revisions(self, meta: Mapping[str, Any], cells: dict[str, str]) -> list[dict[str, Any]]:
        """The Revisions sheet as the ``[[revisions]]`` of study.toml (none without the sheet),
        with the cell of each field added to ``cells``."""
        if L.REVISIONS not in self.wb.sheetnames:
            return []
        sh = self.sheet(L.REVISIONS, ("id",), bound=(B.MAX_REVISIONS, "revisions"))
        out = []
        for i, (r, row) in enumerate(sh.rows):
            raw: dict[str, Any] = {}
            for c in L.REVISION_COLUMNS:
                v = sh.get(row, c.header)
                cells[f"revisions[{i}].{c.field}"] = sh.cell(c.header, r)
                raw[c.field] = "" if v is None else _text(v)
            cells[f"revisions[{i}]"] = sh.cell("id", r)
            out.append(raw)
        return out

    def entries(self, study: Study) -> tuple[dict[tuple[str, str, str], Any], _CellFields]:
        from fmea.model.system import build_system_graph
        from fmea.severity.plan import row_keys

        sh = self.sheet(L.FMEA, L.FMEA_REQUIRED)
        applicable = set(row_keys(build_system_graph(study)))
        extra_headers = [h for h in sh.col if h not in L.FMEA_BY_HEADER and not L.is_indicator_column(h)]
        rows: list[dict[str, Any]] = []
        cells: dict[str, str] = {}
        seen: dict[Any, int] = {}
        both: list[str] = []
        for r, row in sh.rows:
            key = []
            for header, known in zip(L.FMEA_KEY_HEADERS, (study.schemes, study.failures, study.conditions)):
                v = _text(sh.get(row, header))
                if v not in known:
                    what = {"Scheme": "scheme", "Failure case": "failure case", "Condition id": "condition"}[header]
                    raise sh.err(header, r, f"unknown {what} {v!r}: expected one of {', '.join(known)}")
                key.append(v)
            self.unique(sh, r, "Scheme", tuple(key), seen)
            raw: dict[str, Any] = dict(zip(("scheme", "failure", "condition"), key))
            i = len(rows)
            where = {}
            for rank, field in (("S", "severity_override"), ("O", "occurrence_override"), ("D", "detection")):
                cell, written = sh.get(row, rank), sh.get(row, f"{rank} written")
                stored = "D entered" if rank == "D" else f"{rank} override"
                if cell != written:  # the engineer typed a new rank in the rank cell
                    value, where[field] = cell, sh.cell(rank, r)
                    other = sh.get(row, stored)
                    if rank != "D" and cell is not None and other is not None and other != cell:
                        both.append(f"{sh.cell(rank, r)} = {cell} over {sh.cell(stored, r)} = {other}")
                    if rank != "D" and cell is not None and cell == sh.get(row, f"{rank} computed"):
                        value = None  # the computed rank typed back: no override
                else:
                    value, where[field] = sh.get(row, stored), sh.cell(stored, r)
                if value is not None:
                    raw[field] = value
            for field in L.ENTRY_RANK_FIELDS:  # the ranks after the action: as typed
                header = L.FMEA_BY_FIELD[field].header
                if header in sh.col:
                    where[field] = sh.cell(header, r)
                    if sh.get(row, header) is not None:
                        raw[field] = sh.get(row, header)
            for field in L.ENTRY_TEXT_FIELDS:
                header = L.FMEA_BY_FIELD[field].header
                if header not in sh.col:
                    continue
                v = sh.get(row, header)
                where[field] = sh.cell(header, r)
                if v is not None and not (field == "detection_control" and _text(v) == DEFAULT_CONTROL):
                    raw[field] = _text(v)
            for header in extra_headers:
                v = sh.get(row, header)
                if v is not None:
                    raw.setdefault("extra", {})[header] = v
                    where[f"extra.{header}"] = sh.cell(header, r)
            if len(raw) == 3 and tuple(key) in applicable:
                continue  # nothing entered for a row the study makes anyway
            for field, cell in where.items():
                cells[f"rows[{i}].{field}"] = cell
            cells[f"rows[{i}]"] = sh.cell("Scheme", r)
            rows.append(raw)
        fields = self.fields(cells, f"{L.FMEA}!A1")
        if both:
            n = len(both)
            shown = ", ".join(both[:3]) + (f" and {n - 3} more" if n > 3 else "")
            warnings.warn(
                f"{self.book}: {L.FMEA}: {n} row{'s' if n != 1 else ''} with a rank typed in S or O and another "
                f"in its override column: the typed rank wins ({shown})",
                OverrideWarning,
                stacklevel=2,
            )
        self._note_regenerated(sh, applicable, seen, {c.id: c.short for c in study.conditions.values()})
        return parse_entries(fields, {"rows": rows}, place=f"{self.book}: {L.FMEA}"), fields

    def _rows_written(self) -> set[tuple[str, str, str]]:
        """(scheme, failure case, condition short name) of every row the toolkit wrote, as its RPN
        matrix sheet records them (a link to each FMEA row; empty without the sheet)."""
        if L.RPN_MATRIX not in self.wb.sheetnames:
            return set()
        rows = self.cells(L.RPN_MATRIX)
        failures, shorts = rows.get(2, ()), rows.get(3, ())
        out = set()
        for r, values in rows.items():
            if r < 4 or not values or _empty(values[0]):
                continue
            for j in range(1, len(values)):
                if not _empty(values[j]) and j < len(failures) and j < len(shorts):
                    out.add((str(_text(values[0])), str(_text(failures[j])), str(_text(shorts[j]))))
        return out

    def _note_regenerated(
        self,
        sh: _Sheet,
        applicable: set[tuple[str, str, str]],
        seen: Mapping[tuple[str, str, str], int],
        shorts: Mapping[str, str],
    ) -> None:
        """Warn of the worksheet rows the study makes that the FMEA sheet lacks although the
        toolkit wrote them (its RPN matrix links each row it wrote), or although their scheme and
        their failure case are on the sheet: a deleted row, made again. A new scheme or failure
        case has no row yet, and is not said."""
        on_sheet = set(seen)
        schemes, failures = {k[0] for k in on_sheet}, {k[1] for k in on_sheet}
        written = self._rows_written()
        missing = [
            k
            for k in sorted(applicable - on_sheet)
            if (k[0] in schemes and k[1] in failures) or (k[0], k[1], shorts.get(k[2], k[2])) in written
        ]
        if not missing:
            return
        n = len(missing)
        shown = ", ".join(" / ".join(k) for k in missing[:3]) + (f" and {n - 3} more" if n > 3 else "")
        warnings.warn(
            f"{self.book}: {L.FMEA}: {n} row{'s' if n != 1 else ''} of the study not on the sheet (deleted, "
            f"or added by an input edit) {'are' if n != 1 else 'is'} made again from the study: {shown}; to "
            "drop a row, take its condition out of the failure case (Failure cases sheet) or the scheme out "
            "of the study",
            RegeneratedRowWarning,
            stacklevel=3,
        )

    def study(self) -> Study:
        sdata, scells = self.study_data()
        self._note_absent_settings(sdata)
        self.common_cause(sdata, scells)
        settings_fields = self.fields(scells, f"{L.SETTINGS}!A1")
        vehicle = {k: sdata.pop(k) for k in L.ARCHITECTURE_SECTIONS if k in sdata}
        sdata["revisions"] = self.revisions(sdata["study"], scells)
        meta, settings, limits, redundancy, simulators, (error_factor, error_source) = parse_study_data(
            settings_fields, sdata
        )
        revisions = parse_revisions(settings_fields, sdata)
        targets = parse_targets(settings_fields, sdata)
        adata, acells = self.architecture(vehicle)
        acells.update({k: v for k, v in scells.items() if k.split(".")[0] in L.ARCHITECTURE_SECTIONS})
        architecture = parse_architecture(self.fields(acells, f"{L.POSITIONS}!A1"), adata)
        tdata, tcells = self.technologies()
        error_factors: dict[tuple[str, str], float] = {}
        technologies = parse_technologies(self.fields(tcells, f"{L.TECHNOLOGIES}!A1"), tdata, error_factors)
        fdata, fcells = self.failures(tdata["technologies"])
        ff = self.fields(fcells, f"{L.CASES}!A1")
        failures = parse_failures(ff, fdata, technologies, architecture)
        sdata2, shcells = self.schemes()
        scheme_fields = self.fields(shcells, f"{L.SCHEMES}!A1")
        schemes = parse_schemes(scheme_fields, sdata2, technologies, architecture)
        cdata, ccells = self.conditions()
        conditions = parse_conditions(self.fields(ccells, f"{L.CONDITIONS}!A1"), cdata)
        trees_fields = self.fields({}, f"{L.FAULT_TREES}!A1")
        hazards, method, hazard_fields = self.hazards()
        risk_matrix = self.risk_matrix()
        defaults: tuple[str, ...] = ()
        if risk_matrix is None:  # a workbook from before the toolkit had the sheet: the bundled matrix
            from fmea.model.study import load_study_folder

            risk_matrix = load_study_folder().risk_matrix
            defaults = ("risk-matrix.toml",)
        study = Study(
            meta=meta,
            architecture=architecture,
            technologies=technologies,
            failures=failures,
            schemes=schemes,
            conditions=conditions,
            **self.scales(),
            action_priority=self.action_priority(),
            settings=settings,
            limits=limits,
            redundancy=redundancy,
            simulators=simulators,
            fault_trees=self.fault_trees(),
            reference=self.reference(),
            targets=targets,
            error_factors=error_factors,
            uncertainty_error_factor=error_factor,
            uncertainty_source=error_source,
            hazards=hazards,
            apportionment_method=method,
            risk_matrix=risk_matrix,
            path=self.path,
            defaults_from=defaults,
            revisions=revisions,
        )
        check_size(study, scheme_fields, ff)  # before the worksheet's rows are made
        entries, entry_fields = self.entries(study)
        study = replace(study, entries=entries)
        _check_references(
            study, {"study": settings_fields, "failures": ff, "actions": entry_fields, "fault_trees": trees_fields}
        )
        check_common_cause(study, settings_fields.err)
        check_hazards(study, hazard_fields.err)
        space, space_fields = self.design_space()
        if space is not None:  # its references to the study checked now, at their cells
            from fmea.model.designspace import design_space_of

            study = replace(study, design_space=space)
            design_space_of(study, space, f"{self.book}: {L.DESIGN_SPACE}", fields=space_fields)
        study = in_row_order(study)
        self._note_defaults()
        if study.fault_trees:
            from fmea.model.usertrees import build_user_trees

            try:
                build_user_trees(study.fault_trees, technologies, f"{self.book}: {L.FAULT_TREES}")
            except RecursionError:
                raise StudyError(
                    f"{self.book}: {L.FAULT_TREES}!A1",
                    "the trees are nested too deeply: expected the fault trees as exported",
                ) from None
        return study


def read_workbook(path: str | Path, limits: Limits = DEFAULT_LIMITS) -> Study:
    """Read an FMEA workbook (as written by :func:`fmea.excel.write_analysis_workbook`, edited
    or not) as a study. Errors are :class:`fmea.errors.StudyError` located at
    ``FILE: Sheet!Cell`` (or ``FILE: zip member``) and say what was expected; nothing beyond
    ``limits`` (:mod:`fmea.excel.limits`) is inflated or held in memory."""
    reader = _Reader(Path(path), limits)
    try:
        return reader.study()
    finally:
        reader.wb.close()
