"""A real spreadsheet engine checks the formulas: LibreOffice (headless) recalculates the
exported workbook, and its RPN and AP for every row must equal the toolkit's.

CI installs LibreOffice (.ci/system-packages); locally the test is skipped without soffice.
Both tests are in this one file so that the suite's ``--dist loadfile`` runs them in one worker,
one after the other: one soffice at a time on the machine.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import replace
from pathlib import Path

import openpyxl
import pytest

from fmea.analysis import analyse
from fmea.excel import layout as L
from fmea.excel import write_analysis_workbook
from fmea.model.study import RowEntry, load_study

SOFFICE = shutil.which("soffice") or shutil.which("libreoffice")
# Skipped on a developer machine without LibreOffice; in CI (CI=true) a missing soffice fails.
pytestmark = pytest.mark.skipif(
    SOFFICE is None and not os.environ.get("CI"),
    reason="LibreOffice (soffice) is not installed; CI installs it with .ci/system-packages",
)

# Always recalculate OOXML formulas on load (the exported file has no cached values anyway).
_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<oor:items xmlns:oor="http://openoffice.org/2001/registry" xmlns:xs="http://www.w3.org/2001/XMLSchema"
 xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
<item oor:path="/org.openoffice.Office.Calc/Formula/Load"><prop oor:name="OOXMLRecalcMode" oor:op="fuse"><value>0</value></prop></item>
</oor:items>
"""


def _recalculated(path: Path, tmp: Path) -> Path:
    """``path`` recalculated and saved by LibreOffice. A fresh LibreOffice install has been seen
    to abort once at start-up (signal 6 in its extension-repository sync, before it opens the
    file; CI log of 2026-12-22); such a crash, and only that, is retried once with a new
    profile — a conversion that runs and writes a wrong file still fails the test."""
    for attempt in range(2):
        profile = tmp / f"lo-profile-{attempt}"
        (profile / "user").mkdir(parents=True)
        (profile / "user" / "registrymodifications.xcu").write_text(_PROFILE)
        out = tmp / f"lo-out-{attempt}"
        proc = subprocess.run(
            [
                SOFFICE,
                f"-env:UserInstallation={profile.as_uri()}",
                "--headless",
                "--norestore",
                "--convert-to",
                "xlsx",
                "--outdir",
                str(out),
                str(path),
            ],
            capture_output=True,
            text=True,
            timeout=180,
        )
        result = out / path.name
        crashed_at_start = proc.returncode in (134, -6) and "syncRepositories" in proc.stderr
        if not (crashed_at_start and attempt == 0):
            break
    assert proc.returncode == 0 and result.is_file(), proc.stderr
    return result


def _study_with_many_ratings():
    """The paper study with justified S and O overrides and a D on every row but AB3-linkage's,
    so that the rows spread over the (S, O, D) grid instead of the paper's few low ranks."""
    from fmea.model.system import build_system_graph
    from fmea.severity.plan import row_keys

    study = load_study()
    entries = {}
    for i, key in enumerate(row_keys(build_system_graph(study))):
        if key[0] == "AB3-linkage":
            continue  # left not assessed (the paper has no severity for it): RPN and AP must be blank
        entries[key] = RowEntry(
            *key,
            detection=1 + (7 * i) % 10,
            severity_override=1 + i % 10,
            severity_justification="spread for the formula check",
            occurrence_override=1 + (3 * i + i // 10) % 10,
            occurrence_justification="spread for the formula check",
        )
    return replace(study, entries=entries)


@pytest.mark.slow
def test_libreoffice_computes_the_toolkits_rpn_and_ap(tmp_path):
    analysis = analyse(_study_with_many_ratings(), "paper")
    book = write_analysis_workbook(analysis, tmp_path / "fmea-workbook.xlsx")
    wb = openpyxl.load_workbook(_recalculated(book, tmp_path), data_only=True)
    ws = wb[L.FMEA]
    headers = [c.value for c in ws[1]]
    col = {h: headers.index(h) for h in ("Scheme", "Failure case", "Condition id", "RPN", "AP")}
    got = {}
    for row in ws.iter_rows(min_row=2, values_only=True):
        if row[col["Scheme"]] is None:
            continue
        key = (row[col["Scheme"]], row[col["Failure case"]], row[col["Condition id"]])
        got[key] = (row[col["RPN"]], row[col["AP"]])
    expected = {}
    for r in analysis.worksheet.itertuples():
        rpn = int(r.rpn) if r.assessed else ""
        expected[(r.scheme, r.failure, r.condition)] = (rpn, r.ap if r.assessed else "")
    assert len(got) == len(expected) == 110
    assert sum(1 for v in expected.values() if v == ("", "")) == 10  # AB3-linkage: not assessed, blank formulas
    mismatches = {k: (got[k], v) for k, v in expected.items() if (got[k][0] or "", got[k][1] or "") != v}
    assert not mismatches, list(mismatches.items())[:5]
    # the spread reaches every AP level, so the INDEX lookup is really exercised
    assert {v[1] for v in expected.values()} >= {"H", "M", "L"}
    # Table 13 on the RPN matrix sheet links to the same RPN cells
    m = wb[L.RPN_MATRIX]
    pairs = [(m.cell(row=2, column=j).value, m.cell(row=3, column=j).value) for j in range(2, m.max_column + 1)]
    short = {c.id: c.short for c in analysis.study.conditions.values()}
    for i in range(4, m.max_row + 1):
        scheme = m.cell(row=i, column=1).value
        for j, (failure, cond_short) in enumerate(pairs, start=2):
            cond = next(c for c, s in short.items() if s == cond_short)
            if (scheme, failure, cond) in expected:
                assert (m.cell(row=i, column=j).value or "") == expected[(scheme, failure, cond)][0]


@pytest.mark.slow
def test_a_workbook_saved_by_libreoffice_reads_back_as_the_same_study(tmp_path):
    """LibreOffice writes shared strings, its own styles and cached values: the import
    reads the same study from its copy, and the fast reader agrees with openpyxl on it."""
    from fmea.excel import read_workbook
    from fmea.excel.fastread import sheet_rows

    study = _study_with_many_ratings()
    book = write_analysis_workbook(analyse(study, "paper"), tmp_path / "fmea-workbook.xlsx")
    saved = _recalculated(book, tmp_path)
    assert read_workbook(saved).to_data() == study.to_data()
    wb = openpyxl.load_workbook(saved, read_only=True)
    try:
        ws = wb[L.FMEA]
        ws.reset_dimensions()
        theirs = [(r, v) for r, v in enumerate(ws.iter_rows(values_only=True), start=1) if v]
        assert sheet_rows(ws, str(saved)) == theirs
    finally:
        wb.close()


@pytest.mark.slow
def test_the_design_space_sheet_saved_by_libreoffice_reads_back(tmp_path):
    """LibreOffice saves the sheet's true/false as formulas (``=FALSE()``) and its numbers as
    its own: the space read from its copy is the folder's."""
    from fmea.excel import read_workbook
    from fmea.excel.export import write_study_workbook
    from fmea.model.study import load_study_folder

    loco = load_study_folder(Path(__file__).resolve().parents[3] / "worksheets" / "locomotive")
    book = write_study_workbook(loco, tmp_path / "loco.xlsx")
    assert read_workbook(_recalculated(book, tmp_path)).design_space == loco.design_space
