"""Export: one FMEA workbook per study run (openpyxl).

The workbook is the engineer's interface to the whole study: a Cover sheet (study, revision,
date, author, tool and plugin versions, input hash, severity source), the FMEA worksheet (S,
O, D as validated 1-10 input cells; RPN and AP as live formulas; conditional formatting; a
proper Excel table with a frozen header and filters), the inputs as editable sheets (positions
and layouts, technologies and rates, failure cases and their mapping, schemes and channels,
conditions, scales, the AP grid, settings, own fault trees and reference results) and the
results behind the ranks (probabilities, hazards, indicators and severity factors per case, the
RPN matrix as live links).

The toolkit's numbers are written without cached formula values (openpyxl writes none): Excel
and LibreOffice compute RPN and AP when they open the file, and the import never trusts a
cached value but recomputes from the inputs.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fmea.errors import FmeaInputError, StudyError
from fmea.excel import layout as L
from fmea.excel.fastwrite import EMPTY, new_sheet, put_row, styles_for, workbook_bytes
from fmea.excel.limits import WorkbookWarning
from fmea.excel.safety import TextTooLong, set_text
from fmea.model.system import sil_text
from fmea.plain import scalar

if TYPE_CHECKING:
    from openpyxl import Workbook

    from fmea.analysis import Analysis
    from fmea.model.study import Study

HEADER_INPUT = "1F4E78"  # dark blue: a column the engineer edits
HEADER_COMPUTED = "595959"  # dark grey: a column the toolkit computes on every run
CENTRED = {
    "severity",
    "occurrence",
    "detection",
    "rpn",
    "ap",
    "severity_computed",
    "occurrence_computed",
    "severity_override",
    "occurrence_override",
    "configuration",
    "assessed",
    "severity_after",
    "occurrence_after",
    "detection_after",
    "rpn_after",
    "ap_after",
}
FMEA_FORMATS = {"probability_per_h": "0.00E+00", "occurrence_p_differs": "0.0%", "completion_date": "yyyy-mm-dd"}
#: Lines of wrapped text an FMEA row shows at most (4 lines, 60 pt): a long cause or effect is
#: whole in its cell and the formula bar, and the sheet stays a table one can scan.
FMEA_MAX_LINES = 4
SPARE_ROWS = 500  # validation and formatting reach this far below the last row (rows an engineer adds)


def _styles() -> dict[str, Any]:
    from openpyxl.styles import Alignment, Font, PatternFill

    return {
        "font_header": Font(bold=True, color="FFFFFF"),
        "fill_input": PatternFill("solid", fgColor=HEADER_INPUT),
        "fill_computed": PatternFill("solid", fgColor=HEADER_COMPUTED),
        "wrap_header": Alignment(wrap_text=True, vertical="center", horizontal="center"),
        "wrap": Alignment(wrap_text=True, vertical="top"),
        "top": Alignment(vertical="top"),
        "centre": Alignment(vertical="top", horizontal="center"),
        "title": Font(bold=True, size=14),
        "bold": Font(bold=True),
    }


def _style_arrays(ws: Any, st: Mapping[str, Any], looks: Sequence[tuple[str, str]]) -> Any:
    """The style of each column from its (alignment, number format), computed once per sheet:
    openpyxl hashes a style object on every assignment, so 10 000 rows share these instead."""
    from openpyxl.cell.cell import Cell

    cache: dict[tuple[str, str], Any] = {}
    for look in looks:
        if look not in cache:
            scratch = Cell(ws, row=1, column=1)  # never added to the sheet
            scratch.alignment = st[look[0]]
            scratch.number_format = look[1]
            cache[look] = scratch._style
    return styles_for([cache[look] for look in looks])


def _computed(columns: Sequence[L.Column]) -> frozenset[int]:
    """The columns the toolkit writes and never reads back: text too long for a cell is cut
    there (with a marker), refused in every other column."""
    return frozenset(j for j, c in enumerate(columns) if c.kind == "computed")


def _put_row(
    ws: Any,
    r: int,
    values: Sequence[Any],
    styles: Any,
    formulas: frozenset[int] = frozenset(),
    computed: frozenset[int] = frozenset(),
    height: float | None = None,
) -> None:
    """Write one row of plain values (text always as text) with precomputed styles; the
    toolkit's own formulas in the ``formulas`` columns; ``height`` in points if not the default."""
    put_row(ws, r, values, styles, formulas, computed, height)


def _plain(value: Any) -> Any:
    """pandas / numpy values to what a cell holds; NA and NaN to an empty cell."""
    return scalar(value)


def _lines(value: Any, width: float) -> int:
    """Lines a wrapped cell needs at a column width (in Excel's character units)."""
    if not isinstance(value, str) or not value:
        return 1
    per_line = width * 1.15 if width * 1.15 > 1.0 else 1.0
    if "\n" not in value:
        return math.ceil(len(value) / per_line) or 1
    return sum(math.ceil(len(part) / per_line) or 1 for part in value.split("\n"))


def _wrapped(columns: Sequence[L.Column]) -> list[tuple[int, float]]:
    """(index, width) of the columns whose text wraps."""
    return [(j, c.width) for j, c in enumerate(columns) if c.wrap]


def _fit_row(values: Sequence[Any], wrapped: Sequence[tuple[int, float]], max_lines: int = 8) -> float | None:
    """The height (points) a row needs to show its wrapped text, None for the default
    (Excel and LibreOffice do not re-fit rows of a file written by openpyxl)."""
    lines = 1
    n = len(values)
    for j, width in wrapped:
        if j >= n:
            continue
        v = values[j]
        if type(v) is str and (len(v) > width or "\n" in v):
            k = _lines(v, width)
            if k > lines:
                lines = k
                if lines >= max_lines:
                    break
    return 15 * min(lines, max_lines) if lines > 1 else None


def _note(text: str) -> Any:
    from openpyxl.comments import Comment

    c = Comment(text, L.TOOL_AUTHOR)
    c.width, c.height = 300, 110
    return c


def _header(ws: Any, row: int, columns: Sequence[L.Column], st: Mapping[str, Any]) -> None:
    from openpyxl.utils import get_column_letter

    for j, col in enumerate(columns, start=1):
        cell = ws.cell(row=row, column=j)
        set_text(cell, col.header)
        cell.font = st["font_header"]
        cell.fill = st["fill_computed"] if col.kind != "input" else st["fill_input"]
        cell.alignment = st["wrap_header"]
        if col.note:
            cell.comment = _note(col.note)
        dim = ws.column_dimensions[get_column_letter(j)]
        dim.width = col.width
        if col.kind == "hidden":
            dim.hidden = True


def _rows(
    ws: Any,
    first_row: int,
    columns: Sequence[L.Column],
    records: Iterable[Sequence[Any]],
    st: Mapping[str, Any],
    formats: Mapping[str, str] | None = None,
    align: Mapping[int, str] | None = None,
    max_lines: int = 8,
) -> int:
    """Write records (one value per column) from ``first_row``; returns the last row written.
    ``align`` names the alignment (a key of the styles) of columns that are not the default."""
    formats, align = formats or {}, align or {}
    r = first_row - 1
    styles = _style_arrays(
        ws,
        st,
        [(align.get(j, "wrap" if c.wrap else "top"), formats.get(c.field, "General")) for j, c in enumerate(columns)],
    )
    computed = _computed(columns)
    wrapped = _wrapped(columns)
    for r, rec in enumerate(records, start=first_row):
        _put_row(ws, r, rec, styles, computed=computed, height=_fit_row(rec, wrapped, max_lines))
    return r


def _table(ws: Any, name: str, n_cols: int, header_row: int, last_row: int) -> None:
    from openpyxl.utils import get_column_letter
    from openpyxl.worksheet.table import Table, TableStyleInfo

    last_row = max(last_row, header_row + 1)  # a table needs a data row
    ref = f"A{header_row}:{get_column_letter(n_cols)}{last_row}"
    table = Table(displayName=name, ref=ref)
    table.tableStyleInfo = TableStyleInfo(name="TableStyleLight9", showRowStripes=True)
    # name the columns from the header cells now: left to openpyxl, the writer would index
    # the whole table range (creating every empty cell of a 10 000-row sheet) to find them
    table._initialise_columns()
    for j, column in enumerate(table.tableColumns, start=1):
        header = ws._cells.get((header_row, j))
        column.name = str(header.value) if header is not None and header.value is not None else f"Column{j}"
    ws.add_table(table)


def _table_sheet(
    wb: Any,
    title: str,
    table_name: str,
    columns: Sequence[L.Column],
    records: Sequence[Sequence[Any]],
    st: Mapping[str, Any],
    formats: Mapping[str, str] | None = None,
    freeze: str = "B2",
    align: Mapping[int, str] | None = None,
    max_lines: int = 8,
) -> Any:
    ws = new_sheet(wb, title)
    _header(ws, 1, columns, st)
    last = _rows(ws, 2, columns, records, st, formats, align, max_lines)
    _table(ws, table_name, len(columns), 1, last)
    ws.freeze_panes = freeze
    return ws


# --------------------------------------------------------------------------- sheets


def _cover(wb: Any, analysis: Analysis, st: Mapping[str, Any]) -> None:
    ws = wb.active
    ws.title = L.COVER
    study = analysis.study
    ws["A1"] = f"FMEA workbook — {study.name}"
    ws["A1"].font = st["title"]
    ws["A2"] = (
        "The workbook is the study: edit the blue-headed columns and the input sheets, then run "
        "'fmea run THIS.xlsx --out DIR'. Grey-headed columns are computed on every run."
    )
    r = 4
    for j, text in enumerate((L.COVER_HEADER, "Value"), start=1):
        c = ws.cell(row=r, column=j, value=text)
        c.font, c.fill = st["font_header"], st["fill_input"]
    for key, value in study.meta.items():
        r += 1
        set_text(ws.cell(row=r, column=1), key)
        set_text(ws.cell(row=r, column=2), value)
        ws.cell(row=r, column=2).alignment = st["wrap"]
    r += 2
    c = ws.cell(row=r, column=1, value=L.PROVENANCE_HEADER)
    c.font, c.fill = st["font_header"], st["fill_computed"]
    ws.cell(row=r, column=2).fill = st["fill_computed"]
    r += 1  # the layout version, read back (fmea.excel.layout.WORKBOOK_FORMAT)
    ws.cell(row=r, column=1, value=L.FORMAT_KEY)
    ws.cell(row=r, column=2, value=L.WORKBOOK_FORMAT).alignment = st["wrap"]
    ws.cell(
        row=r,
        column=3,
        value="the workbook's layout version: read back; an older one is upgraded on reading "
        "('fmea upgrade'), a newer one is refused",
    )
    p = analysis.provenance
    for key in (
        "revision",
        "tool",
        "tool_version",
        "python",
        "input_hash",
        "severity_source",
        "severity_plugin",
        "generated",
        "defaults_from_bundled_study",
        "records",
        "uncertainty",
    ):
        if key not in p:
            continue
        r += 1
        value = p[key]
        if isinstance(value, dict):
            value = ", ".join(f"{k} {v}" for k, v in value.items())
        elif isinstance(value, (list, tuple)):
            value = ", ".join(map(str, value)) or "(none)"
        ws.cell(row=r, column=1, value="current revision (Revisions sheet)" if key == "revision" else key)
        set_text(ws.cell(row=r, column=2), str(value), computed=True)
        ws.cell(row=r, column=2).alignment = st["wrap"]
    r += 2
    c = ws.cell(row=r, column=1, value="Sheets")
    c.font = st["bold"]
    ws.cell(
        row=r,
        column=2,
        value="The results sheets are protected (computed on every run: nothing typed there is "
        "read); the inputs are on the other sheets.",
    )
    for name, what in (
        (L.FMEA, "the FMEA worksheet: S, O, D inputs, live RPN and AP, actions, ids and bases"),
        (L.POSITIONS, "where actuators can sit, and the groups each position belongs to"),
        (L.LAYOUTS, "the layouts: named sets of positions that carry actuators"),
        (L.TECHNOLOGIES, "actuator technologies"),
        (L.RATES, "sub-system failure rates per hour with sources, scopes and votes"),
        (L.CASES, "failure cases"),
        (L.MAPPING, _mapping_text(study)),
        (L.SCHEMES, "actuation schemes"),
        (L.CHANNELS, "the actuator channels of each scheme"),
        (L.CONDITIONS, "running conditions"),
        (L.SCALE_SHEETS["occurrence"], "occurrence scale"),
        (L.SCALE_SHEETS["severity"], "severity scale"),
        (L.SCALE_SHEETS["detection"], "detection scale"),
        (L.AP, "Action Priority grid: one row per (S, O), one column per D"),
        (
            L.SETTINGS,
            "settings, EN 14363 limits, redundancy (beta, exposure, ccf: which parts share a common cause), "
            "uncertainty, vehicle texts and drawing (never simulator configuration)",
        ),
        (L.COMMON_CAUSE, "the declared common-cause groups: parts of redundant channels one cause can fail together"),
        (
            L.REVISIONS,
            "the revision history, oldest first: the last row is the current revision; add a row for a new one",
        ),
        (L.FAULT_TREES, "the study's own fault trees (JSON), when it has any"),
        (
            L.DESIGN_SPACE,
            "the design space fmea explore searches (design-space.toml), one field per row, when the study has one",
        ),
        (L.REFERENCE, "published reference results the report validates against, when the study has any"),
        (L.OCCURRENCE, "results: probability per hour and rank per scheme and failure case"),
        (
            L.HAZARD,
            "results: loss of function at a redundant position (exposure-window frequency Σλᵢ·P(top | i failed))",
        ),
        (
            L.TARGETS,
            "results: each scheme against each tolerable hazard rate (set on the Settings sheet, section targets)",
        ),
        (
            L.SEVERITY,
            "results per case: each indicator's value, fault-free reference, limit, severity factor s (Eq. 10) and rank",
        ),
        (L.RPN_MATRIX, "results: RPN per scheme, failure case and condition, live links to the FMEA sheet's RPN"),
        (
            L.RANK_STABILITY,
            "results of the Monte Carlo over the failure rates: per scheme and failure case the "
            "probability that O differs from its nominal rank, and the spread of the probability",
        ),
    ):
        if (
            (name == L.FAULT_TREES and not study.fault_trees)
            or (name == L.DESIGN_SPACE and study.design_space is None)
            or (name == L.REFERENCE and not study.reference)
            or (name == L.TARGETS and not analysis.targets)
        ):
            continue
        if name == L.RANK_STABILITY and analysis.uncertainty is None:
            continue
        r += 1
        ws.cell(row=r, column=1, value=name)
        ws.cell(row=r, column=2, value=what)
    ws.column_dimensions["A"].width = 34
    ws.column_dimensions["B"].width = 90


def _numbered_cases(study: Study) -> list[str]:
    """The failure cases whose causes (of some technology) the study lists in another order than
    the Mapping sheet's rows: their ticks are order numbers 1, 2, … instead of x."""
    out = []
    for case in study.failures.values():
        for t in study.technologies.values():
            names = list(case.subsystems.get(t.id, ()))
            if names != [n for n in t.subsystems if n in names]:
                out.append(case.id)
                break
    return out


def _mapping_text(study: Study) -> str:
    """The Cover's line on the Mapping sheet: what its marks mean, as the sheet has them."""
    text = "which sub-system failures cause which failure case: x = ticked"
    numbered = _numbered_cases(study)
    if numbered:
        text += (
            f"; the columns {', '.join(numbered)} give order numbers 1, 2, … instead of x for a technology whose "
            "causes the case lists in another order than the rows (the order the cause text keeps)"
        )
    return text


def _fmea_records(analysis: Analysis) -> list[list[Any]]:
    """One list per worksheet row: the FMEA sheet's columns, then the row's extra fields (a dict).
    Built column by column (a pandas row is a dict of 50 boxed values; a column is one list)."""
    study = analysis.study
    df = analysis.worksheet
    n = len(df)
    plain = {name: [_plain(v) for v in df[name].tolist()] for name in df.columns}
    if "records" in plain:  # a count (the column is float where rows have none)
        plain["records"] = [int(v) if isinstance(v, float) else v for v in plain["records"]]
    entries = [study.entries.get(k) for k in zip(plain["scheme"], plain["failure"], plain["condition"])]
    none = [None] * n
    own = {
        "severity_override": [e.severity_override if e else None for e in entries],
        "occurrence_override": [e.occurrence_override if e else None for e in entries],
        "severity_justification": [e.severity_justification if e else "" for e in entries],
        "occurrence_justification": [e.occurrence_justification if e else "" for e in entries],
        "occurrence_after_justification": [e.occurrence_after_justification if e else "" for e in entries],
        "detection_entered": [e.detection if e else None for e in entries],
        # the ranks after the action as typed (an O after ignored for want of a justification stays, flagged)
        **{f: [getattr(e, f) if e else None for e in entries] for f in L.ENTRY_RANK_FIELDS},
        "completion_date": [_date_cell(e.completion_date) if e else None for e in entries],
        "severity_written": plain["severity"],
        "occurrence_written": plain["occurrence"],
        "detection_written": plain["detection"],
        "rpn": none,
        "ap": none,
        "rpn_after": none,
        "ap_after": none,  # formulas, below
    }
    columns = [
        own[c.field] if c.field in own else plain.get(c.field, none) for c in L.fmea_columns(analysis.indicators)
    ]
    extras = [dict(e.extra) if e else {} for e in entries]
    return [[*row, extra] for row, extra in zip(zip(*columns), extras)]


def _date_cell(text: str) -> Any:
    """An ISO date as a date cell (Excel's date validation and date format apply to it); other
    text, and a date before 1900-03-01 (Excel's serial dates start in 1900 and count a 29
    February 1900 that never was), as text."""
    import datetime as _dt

    if not text:
        return None
    try:
        day = _dt.date.fromisoformat(text)
    except ValueError:
        return text
    return day if day >= _dt.date(1900, 3, 1) else text


def _extra_headers(study: Study, indicators: Any) -> list[str]:
    known = {c.header for c in L.fmea_columns(indicators)}
    seen: dict[str, None] = {}
    for entry in study.entries.values():
        for k in entry.extra:
            if str(k) not in known and not L.is_indicator_column(str(k)):
                seen.setdefault(str(k), None)
    return list(seen)


def _fmea_sheet(wb: Any, analysis: Analysis, st: Mapping[str, Any]) -> dict[tuple[str, str, str], int]:
    from openpyxl.formatting.rule import CellIsRule, ColorScaleRule, FormulaRule
    from openpyxl.styles import Font, PatternFill
    from openpyxl.utils import get_column_letter
    from openpyxl.worksheet.datavalidation import DataValidation

    from fmea.model.formats import ACTION_STATUSES

    ws = new_sheet(wb, L.FMEA, 1)
    extra = _extra_headers(analysis.study, analysis.indicators)
    fmea_columns = L.fmea_columns(analysis.indicators)
    columns = list(fmea_columns) + [L.Column(h, h, 16, "input", True) for h in extra]
    _header(ws, 1, columns, st)
    ws.row_dimensions[1].height = 45
    records = _fmea_records(analysis)
    letter = {c.field: get_column_letter(j) for j, c in enumerate(fmea_columns, start=1)}
    s, o, d = letter["severity"], letter["occurrence"], letter["detection"]
    grid = f"'{L.AP}'!$C${L.AP_FIRST_ROW}:$L${L.AP_FIRST_ROW + 99}"
    styles = _style_arrays(
        ws,
        st,
        [
            ("wrap" if c.wrap else "centre" if c.field in CENTRED else "top", FMEA_FORMATS.get(c.field, "General"))
            for c in columns
        ],
    )
    rpn_j = [c.field for c in fmea_columns].index("rpn")
    ap_j = rpn_j + 1
    rpn_after_j = [c.field for c in fmea_columns].index("rpn_after")
    ap_after_j = rpn_after_j + 1
    sa, oa, da = letter["severity_after"], letter["occurrence_after"], letter["detection_after"]
    formulas = frozenset((rpn_j, ap_j, rpn_after_j, ap_after_j))
    computed = _computed(columns)
    wrapped = _wrapped(columns)
    fields = [c.field for c in fmea_columns]
    key_j = (fields.index("scheme"), fields.index("failure"), fields.index("condition"))
    rows: dict[tuple[str, str, str], int] = {}
    for r, rec in enumerate(records, start=2):
        *values, extra_values = rec
        if extra:
            values += [extra_values.get(h) for h in extra]
        values[rpn_j] = f'=IF(AND(ISNUMBER({s}{r}),ISNUMBER({o}{r}),ISNUMBER({d}{r})),{s}{r}*{o}{r}*{d}{r},"")'
        values[ap_j] = (
            f'=IF(AND(ISNUMBER({s}{r}),ISNUMBER({o}{r}),ISNUMBER({d}{r})),INDEX({grid},({s}{r}-1)*10+{o}{r},{d}{r}),"")'
        )
        values[rpn_after_j] = (
            f'=IF(AND(ISNUMBER({sa}{r}),ISNUMBER({oa}{r}),ISNUMBER({da}{r})),{sa}{r}*{oa}{r}*{da}{r},"")'
        )
        values[ap_after_j] = (
            f"=IF(AND(ISNUMBER({sa}{r}),ISNUMBER({oa}{r}),ISNUMBER({da}{r})),"
            f'INDEX({grid},({sa}{r}-1)*10+{oa}{r},{da}{r}),"")'
        )
        _put_row(ws, r, values, styles, formulas, computed, _fit_row(values, wrapped, FMEA_MAX_LINES))
        rows[(values[key_j[0]], values[key_j[1]], values[key_j[2]])] = r
    last = len(records) + 1
    _table(ws, "FMEA", len(columns), 1, last)
    ws.freeze_panes = "B2"
    reach = last + SPARE_ROWS
    dv = DataValidation(
        type="list",
        formula1='"1,2,3,4,5,6,7,8,9,10"',
        allow_blank=True,
        showErrorMessage=True,
        errorTitle="Rank 1-10",
        error="Enter a whole-number rank from 1 to 10 (see the scale sheets).",
        promptTitle="Rank",
        prompt="A rank from 1 to 10",
    )
    for col in (s, o, d, letter["severity_override"], letter["occurrence_override"], sa, oa, da):
        dv.add(f"{col}2:{col}{reach}")
    ws.add_data_validation(dv)
    status = DataValidation(
        type="list",
        formula1='"' + ",".join(ACTION_STATUSES) + '"',
        allow_blank=True,
        showErrorMessage=True,
        errorTitle="Status",
        error="One of " + ", ".join(ACTION_STATUSES) + " (or empty: no action).",
    )
    status.add(f"{letter['status']}2:{letter['status']}{reach}")
    ws.add_data_validation(status)
    done = DataValidation(
        type="date",
        operator="greaterThan",
        formula1="1",
        allow_blank=True,
        showErrorMessage=True,
        errorTitle="Completion date",
        error="A date, e.g. 2026-12-31.",
    )
    done.add(f"{letter['completion_date']}2:{letter['completion_date']}{reach}")
    ws.add_data_validation(done)
    threshold = analysis.study.settings.rpn_threshold
    for field in ("rpn", "rpn_after"):
        # RPN as a heat scale: white at 1, amber half-way, red at the threshold and over (the report's ramp)
        ws.conditional_formatting.add(
            f"{letter[field]}2:{letter[field]}{reach}",
            ColorScaleRule(
                start_type="num",
                start_value=1,
                start_color="FFFFFF",
                mid_type="num",
                mid_value=max(2, round(threshold**0.5)),
                mid_color="FEE8A0",
                end_type="num",
                end_value=threshold,
                end_color="D73027",
            ),
        )
        ws.conditional_formatting.add(
            f"{letter[field]}2:{letter[field]}{reach}",
            CellIsRule(operator="greaterThanOrEqual", formula=[str(threshold)], font=Font(bold=True, color="FFFFFF")),
        )
    for field in ("ap", "ap_after"):
        ap_col = letter[field]
        for level, colour in (("H", "F4B6B6"), ("M", "FFE699"), ("L", "C6EFCE")):
            ws.conditional_formatting.add(
                f"{ap_col}2:{ap_col}{reach}",
                FormulaRule(formula=[f'{ap_col}2="{level}"'], fill=PatternFill("solid", fgColor=colour)),
            )
    return rows


def _tech_sheets(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    _table_sheet(
        wb,
        L.TECHNOLOGIES,
        "Technologies",
        L.TECH_COLUMNS,
        [[t.id, t.label, t.description, t.force_max_kN] for t in study.technologies.values()],
        st,
    )
    _table_sheet(
        wb,
        L.RATES,
        "Rates",
        L.RATE_COLUMNS,
        [
            [
                t.id,
                s.id,
                s.label,
                s.rate_per_h,
                s.source,
                study.error_factors.get((t.id, s.id)),
                s.scope or None,
                f"{s.vote_m}oo{s.vote_n}" if s.is_vote else None,
                s.vote_beta,
            ]
            for t in study.technologies.values()
            for s in t.subsystems.values()
        ],
        st,
        formats={"rate_per_h": "0.00E+00"},
        freeze="C2",
    )


def _case_sheets(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    _table_sheet(
        wb,
        L.CASES,
        "Cases",
        L.CASE_COLUMNS,
        [
            [
                f.id,
                f.type,
                f.label,
                f.configuration,
                L.selection_text(f.targets),
                f.scope,
                " ".join(f.conditions),
                f.effect,
                f.detection_delay_s,
            ]
            for f in study.failures.values()
        ],
        st,
    )
    cols = [L.Column("technology", "technology", 12), L.Column("sub-system", "subsystem", 16)]
    cols += [
        L.Column(
            fid,
            fid,
            12,
            note=f"{case.label}: x where this sub-system's failure causes the case "
            "(numbers 1, 2, ... instead of x give the order the causes are listed in)",
        )
        for fid, case in study.failures.items()
    ]
    records = []
    for t in study.technologies.values():
        # per case: where each ticked sub-system stands in the case's list, and whether that list
        # follows the sheet's order (then x, else order numbers) -- once per technology, not per row
        ticks = []
        for case in study.failures.values():
            names = case.subsystems.get(t.id, ())
            position = {n: i for i, n in reversed(list(enumerate(names)))}
            in_order = list(names) == [n for n in t.subsystems if n in position]
            ticks.append((position, in_order))
        for sub in t.subsystems:
            rec: list[Any] = [t.id, sub]
            for position, in_order in ticks:
                i = position.get(sub)
                rec.append(EMPTY if i is None else ("x" if in_order else i + 1))  # unticked: a centred empty cell
            records.append(rec)
    ws = _table_sheet(
        wb, L.MAPPING, "Mapping", cols, records, st, freeze="C2", align={j: "centre" for j in range(2, len(cols))}
    )
    ws.row_dimensions[1].height = 45


def _architecture_sheets(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    arch = study.architecture
    kinds = arch.group_kinds()
    cols = [*L.POSITION_COLUMNS, *(L.Column(k, k, 12, note=f"the {k} this position belongs to") for k in kinds)]
    _table_sheet(
        wb,
        L.POSITIONS,
        "Positions",
        cols,
        [[p.id, p.label, *(p.groups.get(k) for k in kinds)] for p in arch.positions.values()],
        st,
    )
    _table_sheet(
        wb,
        L.LAYOUTS,
        "Layouts",
        L.LAYOUT_COLUMNS,
        [
            [lay.id, lay.label, L.selection_text(lay.positions), lay.linkage or None, lay.passive_element or None]
            for lay in arch.layouts.values()
        ],
        st,
    )


def _scheme_sheets(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    _table_sheet(
        wb,
        L.SCHEMES,
        "Schemes",
        L.SCHEME_COLUMNS,
        [
            [
                s.id,
                s.label,
                s.column or None,
                s.row,
                s.layout,
                s.backup,
                s.needed,
                s.parallel_spring_N_per_m,
                s.bushing_stiffness_N_per_m,
                s.passive_stiffness_N_per_m,
                s.description or None,
                s.detection_delay_s,
            ]
            for s in study.schemes.values()
        ],
        st,
    )
    _table_sheet(
        wb,
        L.CHANNELS,
        "Channels",
        L.CHANNEL_COLUMNS,
        [
            [s.id, c.id, c.role, L.technology_cell(c.by_group) if c.by_group else c.technology, c.force_max_kN]
            for s in study.schemes.values()
            for c in s.channels
        ],
        st,
    )
    _table_sheet(
        wb,
        L.CONDITIONS,
        "Conditions",
        L.CONDITION_COLUMNS,
        [
            [
                c.id,
                c.label,
                c.short,
                c.speed_kmh,
                c.radius_m if math.isfinite(c.radius_m) else None,
                c.cant_deficiency_m_per_s2,
                c.transition_length_m,
                c.hand,
                c.irregularity or None,
            ]
            for c in study.conditions.values()
        ],
        st,
    )


def _scale_sheets(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    for name, title in L.SCALE_SHEETS.items():
        scale = getattr(study.scales, name)
        ws = new_sheet(wb, title)
        data = scale.to_dict()
        for i, key in enumerate(L.SCALE_KEYS, start=1):
            ws.cell(row=i, column=1, value=key).font = st["bold"]
            ws.cell(row=i, column=1).alignment = st["top"]
            value = data.get(key, "")
            set_text(ws.cell(row=i, column=2), str(value) if value else None)
            ws.cell(row=i, column=2).alignment = st["wrap"]
        _header(ws, L.SCALE_HEADER_ROW, L.SCALE_COLUMNS, st)
        last = _rows(
            ws,
            L.SCALE_HEADER_ROW + 1,
            L.SCALE_COLUMNS,
            [
                [
                    r.rank,
                    r.impact or None,
                    r.description or None,
                    r.lower if math.isfinite(r.lower) else None,
                    r.upper if math.isfinite(r.upper) else None,
                ]
                for r in scale.ranks
            ],
            st,
        )
        _table(ws, f"Scale_{name}", len(L.SCALE_COLUMNS), L.SCALE_HEADER_ROW, last)
        ws.column_dimensions["A"].width = 12
        ws.column_dimensions["B"].width = 36
        for i, _key in enumerate(L.SCALE_KEYS, start=1):
            lines = _lines(ws.cell(row=i, column=2).value, 36)
            if lines > 1:
                ws.row_dimensions[i].height = 15 * min(lines, 14)
        if not scale.qualitative and name == "occurrence":
            for row in ws.iter_rows(min_row=L.SCALE_HEADER_ROW + 1, min_col=4, max_col=5):
                for cell in row:
                    cell.number_format = "0.0E+00"
        ws.freeze_panes = f"A{L.SCALE_HEADER_ROW + 1}"


def _ap_sheet(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    from openpyxl.formatting.rule import CellIsRule
    from openpyxl.styles import PatternFill

    ws = new_sheet(wb, L.AP)
    ws.cell(row=1, column=1, value="source").font = st["bold"]
    set_text(ws.cell(row=1, column=2), study.action_priority.source or None)
    cols = [L.Column("S", "s", 5), L.Column("O", "o", 5)] + [L.Column(f"D={d}", f"d{d}", 6) for d in range(1, 11)]
    _header(ws, L.AP_HEADER_ROW, cols, st)
    grid = study.action_priority.grid
    records = [[s, o, *grid[s - 1][o - 1]] for s in range(1, 11) for o in range(1, 11)]
    last = _rows(ws, L.AP_FIRST_ROW, cols, records, st)
    rng = f"C{L.AP_FIRST_ROW}:L{last}"
    for level, colour in (("H", "F4B6B6"), ("M", "FFE699"), ("L", "C6EFCE")):
        ws.conditional_formatting.add(
            rng, CellIsRule(operator="equal", formula=[f'"{level}"'], fill=PatternFill("solid", fgColor=colour))
        )
    ws.freeze_panes = f"C{L.AP_FIRST_ROW}"
    ws.cell(
        row=1,
        column=14,
        value="The FMEA sheet's AP formula looks up row 10 (S - 1) + O, column D of this grid: keep the rows in order.",
    )
    ws.column_dimensions["A"].width = 8


def workbook_severity_source(study: Study, folder: str | Path | None) -> str:
    """The study's ``settings.severity_source`` as a workbook written into ``folder`` records
    it; a workbook study's paths are relative to the workbook. A recorded table inside the
    study's folder keeps its relative path: ``fmea run`` exports the table next to the
    workbook at that path (:func:`fmea.commands.run.recorded_copy`), so the workbook and an
    ``fmea export-study`` of it find it there. A table outside the study's folder (``..``) is
    recorded by its path relative to ``folder``, which names the same file; an absolute path,
    a plugin or a dataset is written as it stands (``FILE.xlsx#Sheet`` keeps its sheet)."""
    import os

    from fmea.severity.assess import source_file

    text = study.settings.severity_source
    name, hash_, sheet = text.partition("#")
    if folder is None or Path(name).is_absolute() or ".." not in Path(name).parts:
        return text
    table = source_file(study, None)
    if table is None:
        return text
    relative = Path(os.path.relpath(os.path.abspath(table), os.path.abspath(folder))).as_posix()
    return relative + hash_ + sheet


def _settings_sheet(wb: Any, study: Study, st: Mapping[str, Any], severity_source: str | None = None) -> None:
    from dataclasses import asdict

    cols = [
        L.Column("section", "section", 12),
        L.Column("field", "field", 22),
        L.Column("value", "value", 40, wrap=True),
    ]
    records: list[list[Any]] = []
    for section, obj in (("settings", study.settings), ("limits", study.limits), ("redundancy", study.redundancy)):
        for key, value in asdict(obj).items():
            if key == "ccf_groups":  # the Common cause sheet
                continue
            if isinstance(value, (list, tuple)):
                value = " ".join(value)
            if section == "settings" and key == "severity_source" and severity_source is not None:
                value = severity_source  # a recorded table's path, relative to the workbook
            records.append([section, key, value if value != "" else None])
    records.append(["uncertainty", "error_factor", study.uncertainty_error_factor])
    records.append(["uncertainty", "source", study.uncertainty_source or None])
    for hazard, t in study.targets.items():  # field "HAZARD.tolerable_per_h" / "HAZARD.sil" / "HAZARD.source"
        for key in ("tolerable_per_h", "sil", "source"):
            value = getattr(t, key)
            if value not in (None, ""):
                records.append(["targets", f"{hazard}.{key}", value])
    arch = study.architecture
    records.append(["vehicle", "label", arch.label or None])
    records.append(["vehicle", "description", arch.description or None])
    for key in ("columns", "rows", "frames"):
        if arch.drawing.get(key):
            records.append(["drawing", key, arch.drawing[key]])
    # No simulator configuration: a workbook travels, and a simulator's options can name a
    # program to run. The reader refuses a workbook that has such rows.
    _table_sheet(wb, L.SETTINGS, "Settings", cols, records, st, freeze="A2")


def _common_cause_sheet(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    """The declared common-cause groups, one row each (written with its header when there are
    none, so that a group can be added); the rule for the other parts is on the Settings sheet."""
    from fmea.model.study import part_text

    records = [
        [grp.id, " ".join(part_text(m) for m in grp.members), grp.beta, grp.label or None, grp.source or None]
        for grp in study.redundancy.ccf_groups
    ]
    _table_sheet(wb, L.COMMON_CAUSE, "Common_cause", L.CCF_COLUMNS, records, st)


def _compact(data: Any) -> Any:
    """Validated data without the defaults it was filled with (None, empty text and lists),
    so the JSON a sheet holds reads back as what the study wrote."""
    if isinstance(data, dict):
        return {k: _compact(v) for k, v in data.items() if v not in (None, "", [], {})}
    if isinstance(data, list):
        return [_compact(v) for v in data]
    return data


def _json_sheet(wb: Any, title: str, data: Any) -> None:
    ws = wb.create_sheet(title)
    ws.column_dimensions["A"].width = 100
    for r, line in enumerate(json.dumps(_compact(data), indent=2, default=str).splitlines(), start=1):
        set_text(ws.cell(row=r, column=1), line)


def _hazard_log_sheet(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    """The hazard log as an input sheet (the hazards of hazards.toml; ``[targets]`` stay on the
    Settings sheet), the apportionment method above it."""
    from openpyxl.worksheet.datavalidation import DataValidation

    from fmea.model.formats import HAZARD_STATUSES

    ws = new_sheet(wb, L.HAZARD_LOG)
    ws.cell(row=1, column=1, value=L.HAZARD_METHOD_KEY).font = st["bold"]
    set_text(ws.cell(row=1, column=2), study.apportionment_method)
    dv_method = DataValidation(type="list", formula1='"proportional,equal"', allow_blank=False, showErrorMessage=True)
    ws.add_data_validation(dv_method)
    dv_method.add("B1")
    _header(ws, L.HAZARD_HEADER_ROW, L.HAZARD_COLUMNS, st)
    records = [
        [
            h.id,
            h.title,
            h.severity,
            " ".join(h.causes),
            "all" if h.schemes is None else " ".join(h.schemes),
            h.tolerable_per_h,
            h.sil,
            h.target_source or None,
            h.description or None,
            "\n".join(h.mitigations) or None,
            " ".join(h.mitigation_rows) or None,
            h.owner or None,
            h.status,
            h.verification or None,
            h.assumption or None,
        ]
        for h in study.hazards.values()
    ]
    last = _rows(ws, L.HAZARD_HEADER_ROW + 1, L.HAZARD_COLUMNS, records, st, {"tolerable_per_h": "0.00E+00"})
    _table(ws, "Hazard_log", len(L.HAZARD_COLUMNS), L.HAZARD_HEADER_ROW, last)
    status_col = [c.field for c in L.HAZARD_COLUMNS].index("status") + 1
    from openpyxl.utils import get_column_letter

    letter = get_column_letter(status_col)
    dv = DataValidation(
        type="list",
        formula1='"' + ",".join(HAZARD_STATUSES) + '"',
        allow_blank=False,
        showErrorMessage=True,
        errorTitle="Status",
        error="open, mitigated, closed or transferred",
    )
    ws.add_data_validation(dv)
    dv.add(f"{letter}{L.HAZARD_HEADER_ROW + 1}:{letter}{max(last, L.HAZARD_HEADER_ROW + 1) + 200}")
    ws.freeze_panes = f"C{L.HAZARD_HEADER_ROW + 1}"


def _risk_matrix_sheet(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    """The risk matrix as an input sheet: its source, then four sections read back by their
    titles in column A — frequency categories, severity levels, classes, and the matrix (a row
    per frequency category, a column per severity level)."""
    rm = study.risk_matrix
    if rm is None:
        return
    ws = new_sheet(wb, L.RISK_MATRIX)
    ws.cell(row=1, column=1, value=L.RISK_SOURCE_KEY).font = st["bold"]
    set_text(ws.cell(row=1, column=2), rm.source or None)
    data = rm.to_dict()
    r = 3
    tables = (
        ("frequency categories", L.RISK_CATEGORY_COLUMNS, data["frequency_categories"]),
        ("severity levels", L.RISK_LEVEL_COLUMNS, data["severity_levels"]),
        ("classes", L.RISK_CLASS_COLUMNS, data["classes"]),
    )
    for title, cols, items in tables:
        ws.cell(row=r, column=1, value=title).font = st["title"]
        r += 1
        _header(
            ws,
            r,
            [L.Column(c, c, 16 if c != "description" and c != "requirement" else 40, wrap=True) for c in cols],
            st,
        )
        for item in items:
            r += 1
            for j, c in enumerate(cols, start=1):
                value = item.get(c)
                cell = ws.cell(row=r, column=j)
                if isinstance(value, str):
                    set_text(cell, value or None)
                else:
                    cell.value = value
                cell.alignment = st["wrap"]
        r += 2
    ws.cell(row=r, column=1, value="matrix").font = st["title"]
    r += 1
    levels = [lv["id"] for lv in data["severity_levels"]]
    _header(ws, r, [L.Column("frequency \\ severity", "frequency", 16), *(L.Column(lv, lv, 16) for lv in levels)], st)
    fills = {c.id: c.colour for c in rm.classes if c.colour}
    from openpyxl.styles import PatternFill

    for cat in data["frequency_categories"]:
        r += 1
        set_text(ws.cell(row=r, column=1), cat["id"])
        for j, lv in enumerate(levels, start=2):
            cls = data["matrix"][cat["id"]][lv]
            cell = ws.cell(row=r, column=j)
            set_text(cell, cls)
            if cls in fills:
                cell.fill = PatternFill("solid", fgColor=fills[cls].lstrip("#"))


def _fault_tree_sheet(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    if study.fault_trees:
        _json_sheet(wb, L.FAULT_TREES, study.fault_trees)
    if study.reference:
        _reference_sheet(wb, study.reference, st)


def _design_space_sheet(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    """The design space, one field per row as design-space.toml names it (``choices.tech.options``),
    the fields the loader fills in left out, lists as comma-separated items, and what each
    field is beside it."""
    if study.design_space is None:
        return
    from fmea.formats.toml_study import complete, json_copy, strip
    from fmea.model import formats as F

    data = strip(F.DESIGN_SPACE.root, complete(F.DESIGN_SPACE, json_copy(study.design_space)))
    ws = new_sheet(wb, L.DESIGN_SPACE)
    for j, (head, width) in enumerate(zip(L.DESIGN_SPACE_HEADER, (44, 40, 90)), start=1):
        ws.cell(row=1, column=j, value=head).font = st["bold"]
        ws.column_dimensions["ABC"[j - 1]].width = width
    for r, (path, value, doc) in enumerate(_space_rows(F.DESIGN_SPACE.root, data, ""), start=2):
        set_text(ws.cell(row=r, column=1), path)
        cell = ws.cell(row=r, column=2)
        if isinstance(value, bool):
            set_text(cell, "true" if value else "false")
        elif isinstance(value, (list, tuple)):
            set_text(cell, ", ".join(repr(v) if isinstance(v, float) else str(v) for v in value))
        elif isinstance(value, str):
            set_text(cell, value)
        else:
            cell.value = value
        set_text(ws.cell(row=r, column=3), doc)
        ws.cell(row=r, column=3).alignment = st["wrap"]


def _space_rows(node: Any, data: Any, path: str) -> Iterator[tuple[str, Any, str]]:
    """(field path, value, what the field is) of every leaf of ``data``, in the schema's shape."""
    from fmea.model.schema import Choice, FreeTable, IdMap, Table

    def join(key: Any) -> str:
        return f"{path}.{key}" if path else str(key)

    if isinstance(node, Table) and isinstance(data, Mapping):
        for k, v in data.items():
            yield from _space_rows(node.fields.get(k), v, join(k))
    elif isinstance(node, IdMap) and isinstance(data, Mapping):
        for k, v in data.items():
            yield from _space_rows(node.item, v, join(k))
    elif isinstance(node, FreeTable) and isinstance(data, Mapping):
        for k, v in data.items():
            yield join(k), v, " ".join(node.doc.split())
    else:
        doc = (node.meaning if isinstance(node, Choice) and node.meaning else node.doc) if node is not None else ""
        yield path, data, " ".join(doc.split())


def _reference_sheet(wb: Any, reference: Mapping[str, Any], st: Mapping[str, Any]) -> None:
    """The published reference results as a table: source, label and tolerance above it, then
    one row per compared value (kind occurrence, rpn or severity)."""
    ws = new_sheet(wb, L.REFERENCE)
    for r, key in enumerate(L.REFERENCE_KEYS, start=1):
        ws.cell(row=r, column=1, value=key).font = st["bold"]
        value = reference.get(key)
        cell = ws.cell(row=r, column=2)
        if isinstance(value, str):
            set_text(cell, value or None)
        else:
            cell.value = value
        cell.alignment = st["top"]  # one line, running on over the empty cells beside it
    _header(ws, L.REFERENCE_HEADER_ROW, L.REFERENCE_COLUMNS, st)
    ws.row_dimensions[L.REFERENCE_HEADER_ROW].height = 30
    records = [
        [kind, *(item.get(c.field) for c in L.REFERENCE_COLUMNS[1:])]
        for kind in L.REFERENCE_KINDS
        for item in reference.get(kind, [])
    ]
    last = _rows(ws, L.REFERENCE_HEADER_ROW + 1, L.REFERENCE_COLUMNS, records, st, {"probability_per_h": "0.000E+00"})
    _table(ws, "Reference_results", len(L.REFERENCE_COLUMNS), L.REFERENCE_HEADER_ROW, last)
    ws.column_dimensions["A"].width = 18
    ws.column_dimensions["B"].width = 16
    ws.freeze_panes = f"A{L.REFERENCE_HEADER_ROW + 1}"


def _revisions_sheet(wb: Any, study: Study, st: Mapping[str, Any]) -> None:
    """The revision history as an input sheet, oldest first: the last row is the current
    revision; a new revision is a new row."""
    _table_sheet(
        wb,
        L.REVISIONS,
        "Revisions",
        L.REVISION_COLUMNS,
        [
            [r.id, _date_cell(r.date), r.author or None, r.description or None, r.changes or None]
            for r in study.revisions
        ],
        st,
        formats={"date": "yyyy-mm-dd"},
        freeze="B2",
        max_lines=45,
    )


def _results_sheets(
    wb: Any, analysis: Analysis, rows: Mapping[tuple[str, str, str], int], st: Mapping[str, Any]
) -> None:
    from openpyxl.utils import get_column_letter

    study = analysis.study
    occ_cols = [
        L.Column(h, h, w, "computed")
        for h, w in (
            ("scheme", 12),
            ("failure", 16),
            ("probability_per_h", 14),
            ("occurrence", 11),
            ("rare_event_per_h", 14),
            ("n_counted", 10),
            ("top_event", 30),
            ("cut_sets", 9),
        )
    ]
    _table_sheet(
        wb,
        L.OCCURRENCE,
        "Occurrence",
        occ_cols,
        [
            [
                c.scheme,
                c.failure,
                c.probability_per_h,
                c.occurrence,
                c.rare_event_per_h,
                c.n_counted,
                c.top_event,
                c.cut_sets,
            ]
            for c in analysis.occurrence
        ],
        st,
        formats={"probability_per_h": "0.00E+00", "rare_event_per_h": "0.00E+00"},
        freeze="C2",
    )
    from fmea.occurrence.trees import EXPOSURE_FREQUENCY

    hz_cols = [
        L.Column(h, h, 14, "computed", note=f"{EXPOSURE_FREQUENCY}, over the exposure time" if "per_h" in h else "")
        for h in (
            "scheme",
            "channels",
            "needed",
            "dissimilar",
            "beta",
            "exposure_time_h",
            "exposure_frequency_per_h",
            "without_ccf_per_h",
            "ccf_per_h",
            "ccf_share",
            "occurrence",
            "model",
            "top_event",
            "ccf_groups",
        )
    ]
    _table_sheet(
        wb,
        L.HAZARD,
        "Hazard",
        hz_cols,
        [
            [
                h.scheme,
                h.channels,
                h.needed,
                h.dissimilar,
                h.beta,
                h.exposure_time_h,
                h.frequency_per_h,
                h.without_ccf_per_h,
                h.ccf_per_h,
                h.ccf_share,
                h.occurrence,
                h.model,
                h.top_event,
                " ".join(h.ccf_groups) or None,
            ]
            for h in analysis.hazards
        ],
        st,
        formats={k: "0.00E+00" for k in ("exposure_frequency_per_h", "without_ccf_per_h", "ccf_per_h")},
    )
    if analysis.hazard_log:
        hv_cols = [
            L.Column(h, h, w, "computed", h in ("title", "cause_rows", "evidence"))
            for h, w in (
                ("hazard_id", 9),
                ("scheme", 11),
                ("title", 36),
                ("frequency_per_h", 13),
                ("frequency_category", 13),
                ("severity_category", 13),
                ("risk_class", 12),
                ("tolerable_per_h", 13),
                ("verdict", 9),
                ("margin", 9),
                ("p_met", 9),
                ("cause_rows", 40),
                ("evidence", 40),
                ("frequency_basis", 36),
            )
        ]
        _table_sheet(
            wb,
            L.HAZARD_VERDICTS,
            "Hazard_verdicts",
            hv_cols,
            [
                [
                    a.hazard.id,
                    a.scheme,
                    a.hazard.title,
                    a.frequency_per_h,
                    a.category.label if a.category else None,
                    a.hazard.severity,
                    a.risk_class.label if a.risk_class else None,
                    a.tolerable_per_h,
                    a.verdict,
                    a.margin if a.margin is not None and math.isfinite(a.margin) else None,
                    a.p_met,
                    "; ".join(a.cause_rows) or None,
                    "; ".join(a.evidence) or None,
                    a.frequency_basis,
                ]
                for a in analysis.hazard_log
            ],
            st,
            formats={"frequency_per_h": "0.000E+00", "tolerable_per_h": "0.00E+00", "margin": "0.000", "p_met": "0.0%"},
            freeze="C2",
        )
    if analysis.apportionment:
        ap_cols = [
            L.Column(h, h, w, "computed")
            for h, w in (
                ("hazard_id", 9),
                ("scheme", 11),
                ("subsystem", 30),
                ("rate_per_h", 12),
                ("tffr_per_h", 12),
                ("sil_required", 12),
                ("margin", 9),
                ("method", 12),
                ("tolerable_per_h", 12),
                ("frequency_at_tffr_per_h", 14),
            )
        ]
        _table_sheet(
            wb,
            L.APPORTIONMENT,
            "Apportionment",
            ap_cols,
            [
                [
                    x.hazard,
                    x.scheme,
                    x.subsystem,
                    x.rate_per_h,
                    x.tffr_per_h,
                    x.sil_required,
                    x.margin,
                    ap.method,
                    ap.tolerable_per_h,
                    ap.frequency_at_tffr_per_h,
                ]
                for ap in analysis.apportionment
                for x in ap.allocations
            ],
            st,
            formats={k: "0.000E+00" for k in ("rate_per_h", "tffr_per_h", "tolerable_per_h", "frequency_at_tffr_per_h")}
            | {"margin": "0.000"},
            freeze="D2",
        )
    if analysis.targets:
        _targets_sheet(wb, analysis, st)
    names = list(dict.fromkeys(i.indicator for sev in analysis.severity.values() if sev for i in sev.indicators))
    sev_cols = [
        L.Column(h, h, w, "computed")
        for h, w in (("scheme", 10), ("failure", 16), ("condition", 10), ("S", 5), ("decisive", 18), ("recorded", 9))
    ]
    for name in names:
        sev_cols += [
            L.Column(f"{name} {what}", f"{name}.{what}", 11, "computed")
            for what in ("value", "reference", "limit", "s", "rank")
        ]
    # with several records: each indicator's spread over them (the value above is the estimate)
    spread_names = list(dict.fromkeys(n for sev in analysis.severity.values() if sev for n in sev.spread))
    if spread_names:
        sev_cols.append(L.Column("records", "records", 9, "computed"))
    for name in spread_names:
        sev_cols += [
            L.Column(f"{name} {what}", f"{name}.{what}", 11, "computed")
            for what in ("records mean", "records std", "records min", "records max", "k")
        ]
    records = []
    for (scheme, failure, condition), sev in analysis.severity.items():
        if sev is None:
            continue
        per = {i.indicator: i for i in sev.indicators}
        rec: list[Any] = [scheme, failure, condition, sev.rank, sev.decisive, sev.recorded]
        for name in names:
            ind = per.get(name)
            rec += [ind.value, ind.reference, ind.limit, ind.factor, ind.rank] if ind else [None] * 5
        if spread_names:
            rec.append(max((e.records for e in sev.spread.values()), default=None))
        for name in spread_names:
            e = sev.spread.get(name)
            rec += [e.mean, e.std, e.minimum, e.maximum, e.k] if e else [None] * 5
        records.append(rec)
    ws = _table_sheet(wb, L.SEVERITY, "Severity", sev_cols, records, st, freeze="D2")
    ws.row_dimensions[1].height = 45
    _rank_stability_sheet(wb, analysis, st)
    # the RPN matrix: live links to the FMEA sheet's RPN cells
    ws = wb.create_sheet(L.RPN_MATRIX)
    ws["A1"] = "RPN = S x O x D: live links to the FMEA sheet"
    ws["A1"].font = st["bold"]
    pairs = list(dict.fromkeys((f, c) for (_, f, c) in rows))
    schemes = list(dict.fromkeys(s for (s, _, _) in rows))
    short = {c.id: c.short for c in study.conditions.values()}
    ws.cell(row=2, column=1, value="failure").font = st["bold"]
    ws.cell(row=3, column=1, value="scheme \\ condition").font = st["bold"]
    rpn_letter = get_column_letter([c.field for c in L.fmea_columns(analysis.indicators)].index("rpn") + 1)
    for j, (f, c) in enumerate(pairs, start=2):
        set_text(ws.cell(row=2, column=j), f, computed=True)
        set_text(ws.cell(row=3, column=j), short.get(c, c), computed=True)
        ws.cell(row=2, column=j).alignment = st["wrap_header"]
        ws.column_dimensions[get_column_letter(j)].width = 11
    for i, scheme in enumerate(schemes, start=4):
        set_text(ws.cell(row=i, column=1), scheme, computed=True)
        for j, (f, c) in enumerate(pairs, start=2):
            r = rows.get((scheme, f, c))
            if r is not None:
                ws.cell(row=i, column=j, value=f"='{L.FMEA}'!{rpn_letter}{r}")
    ws.column_dimensions["A"].width = 18
    ws.row_dimensions[2].height = 45
    ws.freeze_panes = "B4"


#: The Targets sheet's columns: (header in words, width).
TARGET_COLUMNS = (
    ("Scheme", 12),
    ("Hazard", 18),
    ("Rate per h", 13),
    ("Tolerable rate per h", 14),
    ("Target SIL", 10),
    ("SIL achieved", 12),
    ("Margin (tolerable / rate)", 13),
    ("Verdict", 9),
    ("P(target met)", 11),
    ("Source of the target", 34),
)


def _targets_sheet(wb: Any, analysis: Analysis, st: Mapping[str, Any]) -> None:
    """Each scheme against each tolerable hazard rate, headed in words: the verdict as met /
    not met in green / red, a rate within 1 % of its target with the digits that tell them apart."""
    from openpyxl.styles import Font, PatternFill

    from fmea.formats.text import digits_apart

    cols = [L.Column(h, h, w, "computed", h == "Source of the target") for h, w in TARGET_COLUMNS]
    ws = _table_sheet(
        wb,
        L.TARGETS,
        "Targets",
        cols,
        [
            [
                v.scheme,
                v.hazard,
                v.rate_per_h,
                v.tolerable_per_h,
                sil_text(v.sil),
                sil_text(v.achieved_sil, "below SIL 1"),
                v.margin if math.isfinite(v.margin) else None,
                "met" if v.met else "not met",
                v.p_met,
                v.source or None,
            ]
            for v in analysis.targets
        ],
        st,
        formats={
            "Rate per h": "0.00E+00",
            "Tolerable rate per h": "0.00E+00",
            "Margin (tolerable / rate)": "0.000",
            "P(target met)": "0.0%",
        },
    )
    ws.row_dimensions[1].height = 45
    looks = {
        True: (PatternFill("solid", fgColor="C6EFCE"), Font(color="006100", bold=True)),
        False: (PatternFill("solid", fgColor="F4B6B6"), Font(color="9C0006", bold=True)),
    }
    for r, v in enumerate(analysis.targets, start=2):
        verdict = ws.cell(row=r, column=8)
        verdict.fill, verdict.font = looks[bool(v.met)]
        n = digits_apart(v.rate_per_h, v.tolerable_per_h)
        if n > 3:  # within 1 % of the target: enough digits to see on which side
            fmt = "0." + "0" * (n - 1) + "E+00"
            ws.cell(row=r, column=3).number_format = ws.cell(row=r, column=4).number_format = fmt


def _rank_stability_sheet(wb: Any, analysis: Analysis, st: Mapping[str, Any]) -> None:
    """Per scheme and failure case, the Monte Carlo over the failure rates (only when it ran):
    nominal O, P(O differs / higher / lower), the probability's 5/50/95 % and the share of
    samples at each rank; the assumptions above the table."""
    unc = analysis.uncertainty
    if unc is None:
        return
    ranks = sorted({r for c in unc.cells.values() for r in c.rank_counts})
    cols = [
        L.Column(h, f, w, "computed")
        for h, f, w in (
            ("scheme", "scheme", 10),
            ("failure", "failure", 16),
            ("nominal O", "nominal", 10),
            ("nominal P per h", "nominal_p", 13),
            ("P(O differs)", "p_differs", 11),
            ("P(O higher)", "p_higher", 11),
            ("P(O lower)", "p_lower", 11),
            ("P 5 % per h", "p05", 12),
            ("P 50 % per h", "p50", 12),
            ("P 95 % per h", "p95", 12),
        )
    ]
    cols += [L.Column(f"share O={r}", f"rank{r}", 9, "computed") for r in ranks]
    records = [
        [
            c.scheme,
            c.failure,
            c.nominal_rank,
            c.nominal_probability_per_h,
            c.p_rank_differs,
            c.p_rank_higher,
            c.p_rank_lower,
            c.p05,
            c.p50,
            c.p95,
            *(c.rank_counts.get(r, 0) / c.samples for r in ranks),
        ]
        for c in unc.cells.values()
    ]
    ws = new_sheet(wb, L.RANK_STABILITY)
    ws["A1"] = (
        f"Monte Carlo over the failure rates: {unc.samples} samples, seed {unc.seed}; each sub-system rate "
        f"lognormal, median = nominal rate, error factor (95th percentile / median) {unc.default_error_factor:g} "
        "unless the Failure rates sheet gives its own"
    )
    ws["A1"].font = st["bold"]
    header_row = 3
    _header(ws, header_row, cols, st)
    pct = {c.field: "0.0%" for c in cols if c.field.startswith(("p_", "rank"))}
    pct.update({f: "0.00E+00" for f in ("nominal_p", "p05", "p50", "p95")})
    last = _rows(ws, header_row + 1, cols, records, st, pct)
    _table(ws, "RankStability", len(cols), header_row, last)
    ws.row_dimensions[header_row].height = 30
    ws.freeze_panes = f"C{header_row + 1}"


def build_workbook(analysis: Analysis, folder: str | Path | None = None) -> Workbook:
    """The FMEA workbook of one analysis, in memory (see the module docstring for its sheets);
    ``folder`` is where it will be written, which a recorded table's path on the Settings
    sheet is relative to (:func:`workbook_severity_source`)."""
    from openpyxl import Workbook

    st = _styles()
    wb = Workbook()
    _cover(wb, analysis, st)
    rows = _fmea_sheet(wb, analysis, st)
    study = analysis.study
    _architecture_sheets(wb, study, st)
    _tech_sheets(wb, study, st)
    _case_sheets(wb, study, st)
    _scheme_sheets(wb, study, st)
    _scale_sheets(wb, study, st)
    _ap_sheet(wb, study, st)
    _settings_sheet(wb, study, st, workbook_severity_source(study, folder))
    _common_cause_sheet(wb, study, st)
    _risk_matrix_sheet(wb, study, st)
    _hazard_log_sheet(wb, study, st)
    _revisions_sheet(wb, study, st)
    _fault_tree_sheet(wb, study, st)
    _design_space_sheet(wb, study, st)
    _results_sheets(wb, analysis, rows, st)
    _protect_results(wb)
    _page_setup(wb)
    wb.active = 1  # open on the FMEA sheet
    _warn_cut(wb)
    return wb


def _protect_results(wb: Any) -> None:
    """Protect the computed sheets (:data:`fmea.excel.layout.RESULT_SHEETS`), without a
    password: Excel and LibreOffice refuse an edit there, which the next run would otherwise
    recompute away unseen; sorting, filtering and widening columns stay allowed. The reader
    warns of a result sheet whose protection was removed."""
    from openpyxl.worksheet.protection import SheetProtection

    for name in L.RESULT_SHEETS:
        if name in wb.sheetnames:
            wb[name].protection = SheetProtection(
                sheet=True,
                autoFilter=False,
                sort=False,
                formatColumns=False,
                formatRows=False,
                selectLockedCells=False,
                selectUnlockedCells=False,
            )


def _warn_cut(wb: Any) -> None:
    cut = getattr(wb, "_fmea_cut", [])
    if cut:
        import warnings

        more = f" and {len(cut) - 1} more" if len(cut) > 1 else ""
        warnings.warn(
            f"{cut[0]}{more}: computed text over Excel's 32,767-character cell limit was cut; the cell ends "
            "with '… [cut by fmea-steering: N characters, ...]' (the study itself is unchanged)",
            WorkbookWarning,
            stacklevel=3,
        )
        cut.clear()


def _page_setup(wb: Any) -> None:
    """Printing as a reviewer would: landscape, one page wide; the FMEA sheet prints its usual
    columns (Item ... Flags) on A3 with the header row repeated on every page."""
    from openpyxl.utils import get_column_letter

    for ws in wb.worksheets:
        ws.page_setup.orientation = "landscape"
        ws.page_setup.fitToWidth = 1
        ws.page_setup.fitToHeight = 0
        ws.sheet_properties.pageSetUpPr.fitToPage = True
    ws = wb[L.FMEA]
    ws.page_setup.paperSize = ws.PAPERSIZE_A3
    last = get_column_letter([c.field for c in L.FMEA_COLUMNS].index("flags") + 1)
    ws.print_area = f"A1:{last}{ws.max_row}"
    ws.print_title_rows = "1:1"


def workbook_file_bytes(analysis: Analysis, path: str | Path) -> bytes:
    """The bytes of the FMEA workbook of ``analysis`` that is to be written to ``path``: comments
    and sheets an engineer added to the workbook the study was read from are carried over.
    Refuses ``path`` if it is the workbook the study was read from. A recorded table the study's
    severity source names is recorded by its path relative to the workbook
    (:func:`workbook_severity_source`), so the workbook runs where it is written."""
    from fmea.excel.carry import apply_carry_over, collect_carry_over

    path = Path(path)
    source = analysis.study.path
    book = source if source is not None and Path(source).suffix.lower() in (".xlsx", ".xlsm") else None
    if book is not None and path.exists() and path.resolve() == Path(book).resolve():
        raise FmeaInputError(str(path), "refusing to overwrite the input workbook; write the new workbook elsewhere")
    try:
        wb = build_workbook(analysis, path.parent)
        if book is not None and Path(book).is_file():
            apply_carry_over(wb, collect_carry_over(Path(book)))
            _warn_cut(wb)
    except TextTooLong as exc:
        raise StudyError(f"{path}: {exc.location}", exc.message) from None
    return workbook_bytes(wb)


def write_analysis_workbook(analysis: Analysis, path: str | Path) -> Path:
    """Write the FMEA workbook of ``analysis`` to ``path`` (atomically: a temporary file, then a
    rename; :func:`workbook_file_bytes`). Refuses to overwrite the workbook the study was read from."""
    from fmea.outputs import atomic_write_bytes

    return atomic_write_bytes(Path(path), workbook_file_bytes(analysis, path))


def write_study_workbook(study: Study, path: str | Path, severity: Any = None) -> Path:
    """Analyse ``study`` and write its FMEA workbook (convenience for scripts and tests)."""
    from fmea.analysis import analyse

    return write_analysis_workbook(analyse(study, severity), path)
