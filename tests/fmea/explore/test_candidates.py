"""The candidates of a design space: counted, enumerated, named and built into schemes."""

from __future__ import annotations

import itertools

import pytest

from fmea.explore.candidates import candidate_id, count_candidates, decode, enumerate_candidates, picked
from fmea.model.designspace import (
    candidate_scheme,
    candidate_values,
    design_space_of,
    parse_backup,
    parse_design_space,
    span_declared,
)
from fmea.model.study import load_study


@pytest.fixture(scope="module")
def paper():
    return load_study()


def _space(study, text):
    import tomllib

    return design_space_of(study, parse_design_space("space.toml", tomllib.loads(text)), "space.toml")


SPACE = """
[choices.layout]
options = ["both-sides", "one-side-linkage"]
[choices.backup]
options = ["none", "parallel-spring", "standby:EHA", "vote:2oo3"]
[choices.beta]
options = [0.02, 0.05, 0.1]
[choices.spring]
kind = "parallel_spring_N_per_m"
options = [2e6, 5e6]
[scheme]
technology = "HSA"
"""


def test_a_choice_that_does_not_apply_counts_once(paper):
    # by hand: per layout, none 1 + parallel-spring 2 (stiffness) + standby 3 (beta) + vote 3 (beta) = 9
    space = _space(paper, SPACE)
    assert count_candidates(space) == 2 * 9
    listed = list(enumerate_candidates(space))
    assert len(listed) == len(set(listed)) == 18


def test_ids_name_the_options_a_candidate_has(paper):
    space = _space(paper, SPACE)
    ids = [candidate_id(space, p) for p in enumerate_candidates(space)]
    assert ids[0] == "layout=both-sides/backup=none"
    assert "layout=one-side-linkage/backup=parallel-spring/spring=5e+06" in ids
    assert "layout=both-sides/backup=vote:2oo3/beta=0.05" in ids


def test_a_genome_decodes_to_an_enumerated_candidate(paper):
    space = _space(paper, SPACE)
    listed = set(enumerate_candidates(space))
    for genome in itertools.product(range(2), range(4), range(3), range(2)):
        assert decode(space, genome) in listed


@pytest.mark.parametrize(
    "text, kind, standbys, tech, needed, channels",
    [
        ("none", "none", 0, "", 1, 1),
        ("parallel-spring", "parallel-spring", 0, "", 1, 1),
        ("standby", "standby", 1, "", 1, 2),
        ("standby:EHA", "standby", 1, "EHA", 1, 2),
        ("standby*2:EHA", "standby", 2, "EHA", 1, 3),
        ("vote:2oo3", "vote", 0, "", 2, 3),
    ],
)
def test_backup_grammar(text, kind, standbys, tech, needed, channels):
    b = parse_backup(text)
    assert (b.kind, b.standbys, b.standby_technology, b.needed, b.channels) == (kind, standbys, tech, needed, channels)


@pytest.mark.parametrize("text", ["standby:", "vote:3", "spring", "standby*x", "vote:2of3"])
def test_backup_grammar_refuses(text):
    assert parse_backup(text) is None


def test_a_vote_candidate_is_the_locomotives_triplex_scheme():
    loco = load_study("worksheets/locomotive")
    space = span_declared(loco)
    values = candidate_values(space, {"layout": "all-axle-boxes", "technology": "EMA", "backup": "vote:2oo3"})
    scheme = candidate_scheme(loco, values, "c")
    l6 = loco.schemes["L6"]
    assert (scheme.backup, scheme.needed, [c.role for c in scheme.channels]) == (
        l6.backup,
        l6.needed,
        [c.role for c in l6.channels],
    )


def test_the_declared_schemes_span_their_own_options(paper):
    space = span_declared(paper)
    assert [c.options for c in space.choices] == [
        ("both-sides", "one-side-linkage"),
        ("HSA", "EHA"),
        ("none", "parallel-spring", "standby:HSA", "standby:EHA"),
    ]
    # the linkage layout's channels are rated 40 kN in every declared scheme (C1-C3, AB3-linkage)
    values = candidate_values(space, picked(space, (1, 1, 0)))
    assert values["force_max_kN"] == 40.0


def test_a_technology_per_group_enumerates_every_assignment(paper):
    space = _space(
        paper,
        '[choices.tech]\nkind = "technology"\noptions = ["HSA", "EHA"]\nper_group = "wheelset"\n'
        '[scheme]\nlayout = "both-sides"\n',
    )
    # by hand: 2 technologies for 4 wheelsets = 2**4 = 16, the 2 uniform ones first and named by their id
    assert count_candidates(space) == 16
    ids = [candidate_id(space, p) for p in enumerate_candidates(space)]
    assert ids[:2] == ["tech=HSA", "tech=EHA"] and len(set(ids)) == 16
    assert "tech=w1:EHA+w2:HSA+w3:HSA+w4:HSA" in ids
    picks = next(p for p in enumerate_candidates(space) if candidate_id(space, p) == "tech=w1:EHA+w2:HSA+w3:HSA+w4:HSA")
    (channel,) = candidate_scheme(paper, candidate_values(space, picked(space, picks)), "c").channels
    assert channel.technology_at("w1-right") == "EHA" and channel.technology_at("w2-left") == "HSA"


@pytest.mark.parametrize(
    "choice, words",
    [
        ('kind = "layout"\noptions = ["both-sides"]\nper_group = "bogie"', "only a technology choice"),
        ('kind = "technology"\noptions = ["HSA"]\nper_group = "bogy"', "unknown group kind 'bogy'"),
        ('kind = "technology"\noptions = ["HSA", "EHA"]\nper_group = "side"', None),
    ],
)
def test_a_wrong_per_group_is_one_located_line(paper, choice, words):
    text = f'[choices.c]\n{choice}\n[scheme]\nlayout = "both-sides"\ntechnology = "HSA"\n'
    if words is None:
        assert count_candidates(_space(paper, text)) == 4  # 2 technologies for 2 sides
        return
    from fmea.errors import StudyError

    with pytest.raises(StudyError) as err:
        _space(paper, text)
    assert "choices.c" in str(err.value) and words in str(err.value)
