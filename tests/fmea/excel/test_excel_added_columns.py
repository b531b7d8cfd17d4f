"""A workbook written before the toolkit had a column (detection_delay_s on Schemes, hand on
Conditions) reads with that column's default and a warning that names the sheet; a blank cell
in the column is still an error."""

from __future__ import annotations

import pytest

from fmea.errors import StudyError
from fmea.excel import read_workbook, write_study_workbook
from fmea.excel.importer import WorkbookReadWarning
from fmea.model.study import load_study


def _drop_column(path, sheet: str, header: str) -> None:
    from openpyxl import load_workbook

    wb = load_workbook(path)
    ws = wb[sheet]
    (col,) = [c.column for c in ws[1] if c.value == header]
    ws.delete_cols(col)
    wb.save(path)


def _blank(path, sheet: str, header: str) -> None:
    from openpyxl import load_workbook

    wb = load_workbook(path)
    ws = wb[sheet]
    (col,) = [c.column for c in ws[1] if c.value == header]
    ws.cell(row=2, column=col).value = None
    wb.save(path)


@pytest.mark.parametrize("sheet, header", [("Schemes", "detection_delay_s"), ("Conditions", "hand")])
def test_a_workbook_without_a_later_column_reads_with_its_default(tmp_path, sheet, header):
    study = load_study()
    book = write_study_workbook(study, tmp_path / "old.xlsx")
    _drop_column(book, sheet, header)
    with pytest.warns(WorkbookReadWarning, match=rf"{sheet}!1:1: no column '{header}' \(a workbook written before"):
        back = read_workbook(book)
    # the paper's schemes take over at once and its curves are left-hand: the defaults
    assert back.input_hash() == study.input_hash()


@pytest.mark.parametrize("sheet, header", [("Schemes", "detection_delay_s"), ("Conditions", "hand")])
def test_a_blank_cell_in_the_column_is_still_an_error(tmp_path, sheet, header):
    book = write_study_workbook(load_study(), tmp_path / "blank.xlsx")
    _blank(book, sheet, header)
    with pytest.raises(StudyError, match="blank; expected a value"):
        read_workbook(book)
