"""The workbook's Design space sheet: design-space.toml one field per row, read back to the same
space (so ``fmea explore`` on the workbook finds the folder's candidates), edits read, and every
wrong cell one located line."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import openpyxl
import pytest

from fmea.errors import StudyError
from fmea.excel import layout as L
from fmea.excel.export import write_study_workbook
from fmea.load import load_study
from tests.conftest import ROOT, run_cli

LOCO = ROOT / "worksheets" / "locomotive"


@pytest.fixture(scope="module")
def book(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("space") / "loco.xlsx"
    write_study_workbook(load_study(LOCO), path)
    return path


def _rows(path: Path) -> dict[str, tuple[int, object]]:
    ws = openpyxl.load_workbook(path)[L.DESIGN_SPACE]
    return {row[0].value: (row[0].row, row[1].value) for row in ws.iter_rows(min_row=2) if row[0].value}


def test_the_sheet_reads_back_to_the_folders_space(book):
    assert load_study(book).design_space == load_study(LOCO).design_space
    rows = _rows(book)
    assert any(k.endswith(".options") for k in rows)  # lists as one cell of comma-separated items


def test_a_study_without_a_space_has_no_sheet(tmp_path):
    write_study_workbook(load_study(), tmp_path / "paper.xlsx", "paper")
    assert L.DESIGN_SPACE not in openpyxl.load_workbook(tmp_path / "paper.xlsx").sheetnames
    assert load_study(tmp_path / "paper.xlsx").design_space is None


def _csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_explore_on_the_workbook_finds_the_folders_candidates(book, tmp_path):
    for name, study in (("folder", str(LOCO)), ("book", str(book))):
        severity = str(LOCO / "results.csv")  # the workbook's recorded results stay beside the folder
        code, _, err = run_cli("explore", study, "--severity", severity, "--out", str(tmp_path / name))
        assert code == 0, err
    assert _csv(tmp_path / "book" / "candidates.csv") == _csv(tmp_path / "folder" / "candidates.csv")


def test_an_edit_is_read_and_listed_by_diff(book, tmp_path):
    edited = tmp_path / "edited.xlsx"
    shutil.copy(book, edited)
    wb = openpyxl.load_workbook(edited)
    ws = wb[L.DESIGN_SPACE]
    r = ws.max_row + 1
    ws.cell(row=r, column=1, value="constraints.max_severity")
    ws.cell(row=r, column=2, value=8)
    wb.save(edited)
    assert load_study(edited).design_space["constraints"]["max_severity"] == 8
    code, out, err = run_cli("diff", str(book), str(edited), "--severity", str(LOCO / "results.csv"))
    assert code == 0, err
    assert "Design space" in out and "max_severity" in out


@pytest.mark.parametrize(
    "field, value, cell, words",
    [
        ("constraints.max_severity", "high", "B", "expected"),
        ("choices.beta.options", "0.02, lots", "B", "expected numbers joined by commas"),
        # a wrong name is located at the name (column A), a wrong value at the value (B)
        ("choices.tech.oprions", "x", "A", "unknown field"),
        ("colour.tone", "x", "A", "unknown field"),
        ("constraints.maximum.cost:nothing", 5.0, "A", "unknown objective"),
        ("costs.price.per_actuator.HSX", 3.0, "A", "unknown technology"),
        (None, "orphan", "A", "a value without a field"),
        ("space.description", None, "B", "has no value"),
        ("space.label", "again", "A", "given twice"),
        (".".join(["a"] * 5000), "deep", "A", "at most 6 names"),
    ],
)
def test_a_wrong_row_is_one_located_line(book, tmp_path, field, value, cell, words):
    edited = tmp_path / "edited.xlsx"
    shutil.copy(book, edited)
    wb = openpyxl.load_workbook(edited)
    ws = wb[L.DESIGN_SPACE]
    if field == "choices.tech.oprions":
        tech = next(k for k in _rows(book) if k.startswith("choices.") and k.endswith(".kind"))
        field = tech.rsplit(".", 1)[0] + ".oprions"
    r = ws.max_row + 1
    ws.cell(row=r, column=1, value=field)
    ws.cell(row=r, column=2, value=value)
    if field == "space.label" and "space.label" not in _rows(book):
        ws.cell(row=r + 1, column=1, value=field).offset(0, 1).value = "twice"
        r += 1
    wb.save(edited)
    with pytest.raises(StudyError) as err:
        load_study(edited)
    text = str(err.value)
    assert f"{L.DESIGN_SPACE}!{cell}{r}" in text and words in text, text
