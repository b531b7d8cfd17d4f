"""``fmea explore`` end to end: a candidate equal to a declared scheme gets exactly the numbers
``fmea occurrence``, ``fmea hazards`` and ``fmea rpn`` give that scheme (compared with ``==``),
pareto.csv is the non-dominated set of the fully evaluated feasible candidates, the
locomotive's own space (votes, k stand-by channels, an own tree), the written schemes, errors
and the output rules."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from fmea.explore.pareto import dominates
from tests.conftest import ROOT, run_cli

LOCO = ROOT / "worksheets" / "locomotive"


def _csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _json(*args: str) -> dict:
    code, out, err = run_cli(*args)
    assert code == 0, err
    return json.loads(out)


def _objectives(row: dict[str, str]) -> list[float]:
    return [float(v) for k, v in row.items() if k.startswith("objective:")]


def _check_front(out: Path) -> list[dict[str, str]]:
    """pareto.csv is the brute-force non-dominated set of the full, feasible rows of candidates.csv."""
    rows = _csv(out / "candidates.csv")
    full = [r for r in rows if r["evaluated"] == "full" and r["feasible"] == "True"]
    front = [r["candidate"] for r in full if not any(dominates(_vec(o), _vec(r)) for o in full if o is not r)]
    assert [r["candidate"] for r in _csv(out / "pareto.csv")] == front
    assert {r["candidate"] for r in rows if r["pareto"] == "True"} == set(front)
    return rows


def _vec(row):
    import numpy as np

    return np.array(_objectives(row))


def _check_equal_to_declared(rows: list[dict[str, str]], study: str | None, severity: str | None) -> int:
    args = [study] if study else []
    occ = _json("occurrence", *args, "--format", "json")
    cells = {(c["scheme"], c["failure"]): c["probability_per_h"] for c in occ["cells"]}
    lof = {h["scheme"]: h["exposure_frequency_per_h"] for h in occ["hazards"]}
    log = _json("hazards", *args, "--format", "json")["hazard_log"]
    hazards = {(h["hazard_id"], h["scheme"]): h["frequency_per_h"] for h in log if h["causes"]}
    totals: dict[str, int] = {}
    assessed: dict[str, bool] = {}
    if severity:
        for r in _json("rpn", *args, "--severity", severity, "--format", "json")["rows"]:
            assessed[r["scheme"]] = assessed.get(r["scheme"], True) and bool(r["assessed"])
            totals[r["scheme"]] = totals.get(r["scheme"], 0) + (r["rpn"] or 0)
    checked = 0
    for row in rows:
        sid = row["equals_scheme"]
        if not sid:
            continue
        checked += 1
        for key, value in row.items():
            if key.startswith("probability_per_h:"):
                assert float(value) == cells[(sid, key.split(":", 1)[1])], (sid, key)
            elif key.startswith("objective:hazard:"):
                assert float(value) == hazards.get((key.split(":", 2)[2], sid), 0.0), (sid, key)
            elif key == "objective:total_rpn" and row["evaluated"] == "full" and severity:
                assert assessed[sid] and int(value) == totals[sid], sid
        if sid in lof:
            assert float(row["loss_of_function_per_h"]) == lof[sid]
    return checked


def test_paper_span_equals_the_declared_schemes_with_recorded_severity(tmp_path):
    out = tmp_path / "explore"
    code, stdout, err = run_cli("explore", "--span-declared", "--severity", "paper", "--out", str(out))
    assert code == 0, err
    rows = _check_front(out)
    assert _check_equal_to_declared(rows, None, "paper") == 11  # every actuated scheme of the paper study
    assert (out / "explore.html").read_text().count("<svg") >= 2  # the front plotted and its schemes drawn
    assert "Pareto front" in stdout and json.loads((out / "provenance.json").read_text())["output"] == "explore"


@pytest.mark.slow
def test_paper_span_equals_the_declared_schemes_with_the_vehicle(tmp_path):
    out = tmp_path / "explore"
    code, _, err = run_cli("explore", "--span-declared", "--severity", "vehicle", "--out", str(out))
    assert code == 0, err
    rows = _check_front(out)
    assert _check_equal_to_declared(rows, None, "vehicle") == 11
    assert all(r["evaluated"] in ("full", "bounded") for r in rows)  # the vehicle simulates every candidate's rows


def test_locomotive_space_votes_standby_and_own_tree(tmp_path):
    out, schemes = tmp_path / "explore", tmp_path / "with-front"
    code, _, err = run_cli("explore", str(LOCO), "--out", str(out), "--write-schemes", str(schemes))
    assert code == 0, err
    rows = _check_front(out)
    assert {r["equals_scheme"] for r in rows} >= {"L3", "L4", "L6"}  # identical, dissimilar stand-by, the 2oo3 vote
    assert _check_equal_to_declared(rows, str(LOCO), None) >= 3
    # the own tree models inverse-all in every declared scheme, so in every candidate
    tree = _json("occurrence", str(LOCO), "--format", "json")["fault_trees"][0]
    assert {float(r["probability_per_h:inverse-all"]) for r in rows} == {tree["probability"]}
    # the written study declares the front candidates, and fmea occurrence gives them the same numbers
    occ = _json("occurrence", str(schemes), "--format", "json")
    cells = {(c["scheme"], c["failure"]): c["probability_per_h"] for c in occ["cells"]}
    written = {r["candidate"]: r for r in _csv(out / "pareto.csv")}
    import tomllib

    declared = tomllib.loads((schemes / "schemes.toml").read_text())["schemes"]
    new = {sid: s for sid, s in declared.items() if sid.startswith("explore-")}
    assert len(new) == sum(1 for r in written.values() if not r["equals_scheme"])
    for sid, s in new.items():
        row = written[s["label"]]
        for key, value in row.items():
            if key.startswith("probability_per_h:"):
                assert float(value) == cells[(sid, key.split(":", 1)[1])]
    assert (schemes / "design-space.toml").is_file()


def _loco_copy(tmp_path: Path, space: str) -> Path:
    folder = tmp_path / "loco"
    shutil.copytree(LOCO, folder)
    (folder / "design-space.toml").write_text(space, encoding="utf-8")
    return folder


@pytest.mark.parametrize(
    "space, where, what",
    [
        ('[choices.layout]\noptions = ["outer-axles"]\ncolour = 1\n', "choices.layout.colour", "unknown field"),
        (
            '[choices.layout]\noptions = ["outer-axle"]\n[scheme]\ntechnology = "EMA"\n',
            "choices.layout.options[0]",
            "did you mean 'outer-axles'?",
        ),
        (
            '[choices.backup]\noptions = ["standby+EHA"]\n[scheme]\nlayout = "outer-axles"\ntechnology = "EMA"\n',
            "choices.backup.options[0]",
            "expected a back-up",
        ),
        ('[choices.layout]\noptions = ["outer-axles"]\n', "scheme.technology", "missing"),
        (
            '[choices.layout]\noptions = ["outer-axles"]\n[scheme]\ntechnology = "EMA"\n[objectives]\nminimise = ["price"]\n',
            "objectives.minimise[0]",
            "unknown objective",
        ),
    ],
)
def test_a_bad_space_is_one_located_line(tmp_path, space, where, what):
    folder = _loco_copy(tmp_path, space)
    code, _, err = run_cli("explore", str(folder), "--out", str(tmp_path / "out"))
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert f"design-space.toml: {where}" in err and what in err


def test_a_space_over_the_bound_is_refused_unless_searched(tmp_path, monkeypatch):
    import fmea.bounds

    monkeypatch.setattr(fmea.bounds, "MAX_EXHAUSTIVE_CANDIDATES", 10)
    code, _, err = run_cli("explore", "--span-declared", "--search", "exhaustive", "--out", str(tmp_path / "o"))
    assert code == 2 and "16 candidates" in err and "--search nsga2" in err


def test_nsga2_visiting_every_candidate_finds_the_exhaustive_front(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert run_cli("explore", str(LOCO), "--out", str(a))[0] == 0
    code, out, err = run_cli(
        "explore", str(LOCO), "--out", str(b), "--search", "nsga2", "--population", "20", "--generations", "6"
    )
    assert code == 0, err
    assert "NSGA-II" in out
    visited = _csv(b / "candidates.csv")
    if len(visited) == len(_csv(a / "candidates.csv")):  # 20 candidates: a population of 20 sees them all
        assert {r["candidate"] for r in _csv(b / "pareto.csv")} == {r["candidate"] for r in _csv(a / "pareto.csv")}
    _check_front(b)


def test_no_space_is_one_line(tmp_path):
    code, _, err = run_cli("explore", "--out", str(tmp_path / "o"))
    assert code == 2 and "--span-declared" in err and err.count("\n") == 1


def test_outputs_follow_the_rules(tmp_path):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    code, _, err = run_cli("explore", str(LOCO), "--out", str(foreign), "--force")
    assert code == 2 and (foreign / "notes.txt").read_text() == "mine"
    out = tmp_path / "out"
    assert run_cli("explore", str(LOCO), "--out", str(out))[0] == 0
    assert run_cli("explore", str(LOCO), "--out", str(out))[0] == 2  # exists: --force needed
    assert run_cli("explore", str(LOCO), "--out", str(out), "--force")[0] == 0
    code, _, err = run_cli(
        "explore", str(LOCO), "--out", str(tmp_path / "o2"), "--write-schemes", str(foreign), "--force"
    )
    assert code == 2 and (foreign / "notes.txt").read_text() == "mine"


def test_diff_lists_a_changed_space(tmp_path):
    old = _loco_copy(tmp_path, (LOCO / "design-space.toml").read_text())
    new = tmp_path / "new"
    shutil.copytree(old, new)
    text = (new / "design-space.toml").read_text().replace('"cost:price" = 500.0', '"cost:price" = 300.0')
    (new / "design-space.toml").write_text(text)
    code, out, err = run_cli("diff", str(old), str(new), "--inputs-only", "--format", "csv")
    assert code == 0, err
    assert "Design space,constraints.maximum,cost:price,500.0,300.0,changed" in out


def test_export_study_writes_the_space_back(tmp_path):
    from fmea.model.study import load_study

    out = tmp_path / "exported"
    code, _, err = run_cli("export-study", str(LOCO), "--out", str(out))
    assert code == 0, err
    assert load_study(out).design_space == load_study(LOCO).design_space


MIXED = """
[schemes.M1]
layout = "both-sides"
bushing_stiffness_N_per_m = 50e6
channels = [{ role = "active", technology = { bogie = { front = "EHA", rear = "HSA" } } }]

[schemes.M3]
layout = "both-sides"
backup = "redundant"
bushing_stiffness_N_per_m = 50e6
channels = [
    { role = "active", technology = { bogie = { front = "EHA", rear = "HSA" } } },
    { role = "standby", technology = "HSA" },
]
"""
PER_BOGIE = """
[choices.tech]
kind = "technology"
options = ["HSA", "EHA"]
per_group = "bogie"
[choices.backup]
options = ["none", "standby:HSA", "standby"]
[scheme]
layout = "both-sides"
bushing_stiffness_N_per_m = 50e6
[costs.price]
per_actuator = { HSA = 3.0, EHA = 5.0 }
per_channel = { HSA = 20.0, EHA = 2.0 }
[objectives]
minimise = ["cost:price", "hazard:H01", "hazard:H03", "actuators"]
"""


def test_a_technology_per_bogie_explored_and_equal_to_the_declared_schemes(study_copy, tmp_path):
    (study_copy / "schemes.toml").write_text((study_copy / "schemes.toml").read_text() + MIXED)
    (study_copy / "design-space.toml").write_text(PER_BOGIE)
    out = tmp_path / "explore"
    code, _, err = run_cli("explore", str(study_copy), "--out", str(out))
    assert code == 0, err
    rows = _check_front(out)
    # by hand: 2 technologies for 2 bogies = 4 options × 3 back-ups
    assert len(rows) == 12
    by_id = {r["candidate"]: r for r in rows}
    assert by_id["tech=front:EHA+rear:HSA/backup=none"]["equals_scheme"] == "M1"
    assert by_id["tech=front:EHA+rear:HSA/backup=standby:HSA"]["equals_scheme"] == "M3"
    assert by_id["tech=EHA/backup=none"]["equals_scheme"] == "B1"
    # the cost by hand: 4 EHA actuators × 5 + 4 HSA actuators × 3 + one channel with parts of each (2 + 20)
    assert float(by_id["tech=front:EHA+rear:HSA/backup=none"]["objective:cost:price"]) == 4 * 5 + 4 * 3 + 2 + 20
    assert _check_equal_to_declared(rows, str(study_copy), None) >= 3


def test_the_declared_schemes_span_a_technology_per_bogie(study_copy, tmp_path):
    (study_copy / "schemes.toml").write_text((study_copy / "schemes.toml").read_text() + MIXED)
    out = tmp_path / "explore"
    code, _, err = run_cli("explore", str(study_copy), "--span-declared", "--out", str(out))
    assert code == 0, err
    rows = _csv(out / "candidates.csv")
    assert {r["tech"] for r in rows} == {"HSA", "EHA", "front:HSA+rear:EHA", "front:EHA+rear:HSA"}
    assert {"M1", "M3", "A1", "B1"} <= {r["equals_scheme"] for r in rows}
    assert _check_equal_to_declared(rows, str(study_copy), None) >= 13
