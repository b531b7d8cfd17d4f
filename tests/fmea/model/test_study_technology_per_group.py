"""A channel whose technology differs by position group (``technology = { bogie = { front =
"EHA", rear = "HSA" } }``): read, checked, built into the graph, evaluated (against hand
calculations and an independent enumeration), written back (TOML and workbook)."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest

from fmea.errors import StudyError
from fmea.model import system as S
from fmea.model.study import load_study
from fmea.occurrence.cells import occurrence_results
from fmea.occurrence.trees import exposure_frequency_per_h, hazard_tree

MIXED = """
[schemes.M1]
label = "EHA front bogie, HSA rear bogie"
layout = "both-sides"
backup = "none"
channels = [{ role = "active", technology = { bogie = { front = "EHA", rear = "HSA" } } }]

[schemes.M3]
label = "EHA front / HSA rear, HSA stand-by"
layout = "both-sides"
backup = "redundant"
channels = [
    { role = "active", technology = { bogie = { front = "EHA", rear = "HSA" } } },
    { role = "standby", technology = "HSA" },
]
"""


def _with(study_copy: Path, text: str) -> Path:
    (study_copy / "schemes.toml").write_text((study_copy / "schemes.toml").read_text() + text)
    return study_copy


@pytest.fixture
def mixed(study_copy):
    return load_study(_with(study_copy, MIXED))


def test_each_position_gets_its_groups_technology(mixed):
    ch = mixed.schemes["M1"].channels[0]
    assert ch.mixed and ch.technology == ""
    assert ch.technologies == ("EHA", "HSA")
    assert ch.technology_text == "bogie front: EHA, rear: HSA"
    front = [p for p, pos in mixed.architecture.positions.items() if pos.groups["bogie"] == "front"]
    for p in mixed.architecture.positions:
        assert ch.technology_at(p) == ("EHA" if p in front else "HSA")
    # dissimilar where the channels at a position differ: the front has EHA over an HSA stand-by
    assert mixed.schemes["M3"].dissimilar and not mixed.schemes["M1"].dissimilar
    # the rated force: both technologies are rated 20 kN in technologies.toml
    assert ch.force_max_kN == mixed.technologies["EHA"].force_max_kN == mixed.technologies["HSA"].force_max_kN


def test_one_technology_for_every_group_is_that_technology(study_copy):
    study = load_study(
        _with(
            study_copy,
            '\n[schemes.U]\nlayout = "both-sides"\n'
            'channels = [{ role = "active", technology = { bogie = { front = "EHA", rear = "EHA" } } }]\n',
        )
    )
    assert study.schemes["U"].channels == study.schemes["B1"].channels


@pytest.mark.parametrize(
    "technology, field, words",
    [
        ('{ bogie = { front = "EHA", rear = "HSX" } }', "technology.bogie.rear", "unknown technology 'HSX'"),
        ('{ bogie = { front = "EHA", reer = "HSA" } }', "technology.bogie.reer", "unknown bogie 'reer'"),
        ('{ bogi = { front = "EHA" } }', "technology.bogi", "unknown group kind 'bogi'"),
        ('{ bogie = { front = "EHA" } }', "technology.bogie", "position w3-left of layout 'both-sides' is in no bogie"),
        ('{ bogie = { front = "EHA" }, side = { left = "HSA" } }', "technology", "one group kind"),
        ('{ bogie = "EHA" }', "technology.bogie", "expected a table"),
    ],
)
def test_a_wrong_table_is_one_located_line(study_copy, technology, field, words):
    _with(
        study_copy,
        f'\n[schemes.X]\nlayout = "both-sides"\nchannels = [{{ role = "active", technology = {technology} }}]\n',
    )
    with pytest.raises(StudyError) as err:
        load_study(study_copy)
    assert f"schemes.X.channels[0].{field}" in str(err.value)
    assert words in str(err.value)


def test_technologies_rated_differently_need_the_channel_force(study_copy):
    text = (study_copy / "technologies.toml").read_text()
    (study_copy / "technologies.toml").write_text(text.replace("force_max_kN = 20.0", "force_max_kN = 25.0", 1))
    _with(study_copy, MIXED)
    with pytest.raises(StudyError) as err:
        load_study(study_copy)
    assert "schemes.M1.channels[0].force_max_kN" in str(err.value) and "give its force" in str(err.value)


def test_the_graph_puts_each_technology_where_it_is(mixed):
    g = S.build_system_graph(mixed)
    for a in S.actuators(g, "M1"):
        d = g.nodes[a]
        assert d["technology"] == ("EHA" if d["groups"]["bogie"] == "front" else "HSA")
        assert (a, S.tech_id(d["technology"])) in g.edges
    data = S.scheme_data(g, "M1")
    (active,) = data["channels"]
    assert active["technology"] is None  # a simulator reading one technology cannot miss it
    assert active["technology_by_position"]["w1-left"] == "EHA"
    assert active["technology_by_position"]["w4-right"] == "HSA"


def _rate(study, tech, subs):
    return [study.technologies[tech].subsystems[s].rate_per_h for s in subs]


def test_cells_against_a_hand_calculation(mixed):
    """Eq. 11-12 as an OR of independent instances, each with probability λ per hour: a
    per-actuator case over the 4 EHA and 4 HSA actuators, a per-channel case over the channel's
    EHA part and its HSA part (each drives its own technology's actuators)."""
    occ = occurrence_results(mixed, S.build_system_graph(mixed))
    cells = {(c.scheme, c.failure): c.probability_per_h for c in occ.cells}
    case = mixed.failures["zero-force-one"]

    def ok(rates):
        return math.prod(1 - r for r in rates)

    p_eha, p_hsa = (ok(_rate(mixed, t, case.subsystems[t])) for t in ("EHA", "HSA"))
    assert cells[("M1", "zero-force-one")] == pytest.approx(1 - p_eha**4 * p_hsa**4, rel=1e-12)
    case = mixed.failures["inverse-all"]
    both = _rate(mixed, "EHA", case.subsystems["EHA"]) + _rate(mixed, "HSA", case.subsystems["HSA"])
    assert cells[("M1", "inverse-all")] == pytest.approx(1 - ok(both), rel=1e-12)


def _independent_hazard(g, scheme: str, T: float) -> float:
    """The loss-of-function frequency without common cause by another method: f = Σ_i λ_i ·
    P(top | i failed) with P(top) enumerated over the states of the parts channels and the
    vehicle share, the positions then independent; an actuator is lost by its own parts or
    by a failed shared part of its own technology (in its own channel or the vehicle's)."""
    acts = S.actuators(g, scheme)
    chans = [c for c in g.successors(S.scheme_id(scheme)) if g.nodes[c].get("kind") == "channel"]
    shared = [e for c in chans for e in S.owned_events(g, c)] + S.owned_events(g, S.vehicle_id(scheme))
    own = {a: S.owned_events(g, a) for a in acts}
    every = shared + [e for a in acts for e in own[a]]
    lam = {e: g.nodes[e]["rate_per_h"] for e in every}
    q0 = {e: -math.expm1(-lam[e] * T) for e in every}
    by_position: dict[str, list[str]] = {}
    for a in acts:
        by_position.setdefault(g.nodes[a]["position"], []).append(a)

    def top(q):
        total = 0.0
        for state in itertools.product((False, True), repeat=len(shared)):
            failed = {e for e, s in zip(shared, state) if s}
            weight = math.prod(q[e] if s else 1 - q[e] for e, s in zip(shared, state))
            if weight == 0:
                continue
            survive = 1.0
            for members in by_position.values():
                lost_all = 1.0
                for a in members:
                    d = g.nodes[a]
                    mine = S.channel_id(scheme, d["channel"])
                    hit = any(
                        g.nodes[e]["technology"] == d["technology"]
                        and g.nodes[e]["owner"] in (mine, S.vehicle_id(scheme))
                        for e in failed
                    )
                    lost_all *= 1.0 if hit else 1 - math.prod(1 - q[e] for e in own[a])
                survive *= 1 - lost_all
            total += weight * (1 - survive)
        return total

    return sum(lam[e] * top({**q0, e: 1.0}) for e in every)


def test_the_loss_of_function_against_an_independent_enumeration(mixed):
    g = S.build_system_graph(mixed)
    (hz,) = [n for n in S.nodes_of_kind(g, "hazard") if g.nodes[n]["scheme"] == "M3"]
    T = mixed.redundancy.exposure_time_h
    tree = hazard_tree(g, hz, mixed.redundancy, beta=0.0)
    assert exposure_frequency_per_h(tree) == pytest.approx(_independent_hazard(g, "M3", T), rel=1e-9)


def test_an_actuator_depends_on_its_own_technologys_channel_parts(mixed):
    g = S.build_system_graph(mixed)
    (hz,) = [n for n in S.nodes_of_kind(g, "hazard") if g.nodes[n]["scheme"] == "M3"]
    tree = hazard_tree(g, hz, mixed.redundancy)
    for position, tech in (("w1-left", "EHA"), ("w4-right", "HSA")):
        kids = tree.children(f"{S.actuator_id('M3', position, 'active')}/lost")
        channel_parts = [k for k in kids if "/channel:active/" in k]
        assert channel_parts and all(f"/channel:active/{tech}/" in k for k in channel_parts)


def test_toml_and_workbook_give_the_same_study_back(mixed, tmp_path):
    from fmea.excel.export import write_study_workbook
    from fmea.formats.toml_study import write_study_folder

    write_study_folder(mixed, tmp_path / "again")
    again = load_study(tmp_path / "again")
    assert again.schemes["M1"].channels == mixed.schemes["M1"].channels
    assert again.schemes["M3"].channels == mixed.schemes["M3"].channels
    write_study_workbook(mixed, tmp_path / "book.xlsx", "paper")
    from fmea.load import load_study as load_any

    book = load_any(tmp_path / "book.xlsx")
    assert book.schemes["M3"].channels == mixed.schemes["M3"].channels


def test_a_wrong_workbook_cell_is_named(mixed, tmp_path):
    import openpyxl

    from fmea.excel.export import write_study_workbook
    from fmea.load import load_study as load_any

    write_study_workbook(mixed, tmp_path / "book.xlsx", "paper")
    wb = openpyxl.load_workbook(tmp_path / "book.xlsx")
    ws = wb["Channels"]
    row = next(r for r in ws.iter_rows(min_row=2) if r[0].value == "M1")
    row[3].value = "bogie front=EHA rear=HSA"
    wb.save(tmp_path / "book.xlsx")
    with pytest.raises(StudyError) as err:
        load_any(tmp_path / "book.xlsx")
    assert f"Channels!D{row[3].row}" in str(err.value) and "GROUP-KIND: GROUP=TECH" in str(err.value)


def test_a_one_technology_channel_hashes_as_its_four_fields(mixed):
    """A study's input hash is what its results are recorded under (provenance, workbooks, the
    results store): a channel of one technology is its id, role, technology and force there,
    and only a channel whose technology differs by group carries the groups."""
    schemes = mixed.to_data()["schemes"]
    assert set(schemes["A1"]["channels"][0]) == {"id", "role", "technology", "force_max_kN"}
    assert schemes["M1"]["channels"][0]["by_group"] == ["bogie", [["front", "EHA"], ["rear", "HSA"]]]


def test_the_beta_is_the_identical_one_where_identical_parts_meet(study_copy):
    crossed = (
        '\n[schemes.X3]\nlayout = "both-sides"\nbackup = "redundant"\nchannels = [\n'
        '    { role = "active", technology = { bogie = { front = "EHA", rear = "HSA" } } },\n'
        '    { role = "standby", technology = { bogie = { front = "HSA", rear = "EHA" } } },\n]\n'
    )
    study = load_study(_with(study_copy, MIXED + crossed))
    r = study.redundancy
    assert study.schemes["M3"].beta_identical  # the rear bogie: HSA over an HSA stand-by
    assert not study.schemes["X3"].beta_identical  # EHA over HSA and HSA over EHA everywhere
    assert not study.schemes["AB3"].beta_identical and study.schemes["A3"].beta_identical
    g = S.build_system_graph(study)
    beta = {g.nodes[h]["scheme"]: g.nodes[h]["beta"] for h in S.nodes_of_kind(g, "hazard")}
    assert (beta["M3"], beta["X3"], beta["AB3"]) == (r.beta_identical, r.beta_dissimilar, r.beta_dissimilar)
