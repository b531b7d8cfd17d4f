"""Building a module under the values its gates' event children fix: the hand-worked cases
(what is fixed, what is constant, what is never built, what must not be fixed because it is
shared), and on random trees the same top diagram as a build that fixes nothing, and the
brute-force probability."""

from __future__ import annotations

import math

import pytest
from ft_helpers import brute_force, random_trees
from hypothesis import HealthCheck, given, settings
from test_modules import modular_trees

from fmea.faulttree import FaultTree
from fmea.faulttree.analysis import compile_tree
from fmea.faulttree.modules import AND, ATLEAST, FALSE, OR, TRUE, XOR, Circuit
from fmea.faulttree.sibling_events import SiblingFixing, sibling_fixing


def _events(c: Circuit, *names: str) -> list[int]:
    return [c.add_event(n) for n in names]


def test_an_or_sibling_makes_an_and_false_and_its_gates_unbuilt():
    """x OR (x AND (y OR z)): under x := 0 the AND is false, so y OR z is not built."""
    c = Circuit()
    x, y, z = _events(c, "x", "y", "z")
    g = c.gate(OR, [y, z])
    a = c.gate(AND, [x, g])
    top = c.gate(OR, [x, a])
    fix = sibling_fixing(c, [g, a, top])
    assert fix.fixed == {a: {x: FALSE}}
    assert fix.constant == {a: FALSE}
    assert fix.build == [a, top]


def test_an_and_sibling_is_true_below_and_an_or_under_it_is_constant():
    """x AND (y OR (z AND x) OR (v AND (x OR w))): below the top x is true, two and three
    levels down; an OR with x true is true."""
    c = Circuit()
    x, y, z, w, v = _events(c, "x", "y", "z", "w", "v")
    inner_and = c.gate(AND, [z, x])
    inner_or = c.gate(OR, [x, w])
    deeper = c.gate(AND, [v, inner_or])
    mid = c.gate(OR, [y, inner_and, deeper])
    top = c.gate(AND, [x, mid])
    fix = sibling_fixing(c, [inner_and, inner_or, deeper, mid, top])
    assert fix.fixed == {inner_and: {x: TRUE}, inner_or: {x: TRUE}}
    assert fix.constant == {inner_or: TRUE}  # an OR with x true; the AND above it is not constant
    assert fix.build == [inner_and, inner_or, deeper, mid, top]


def test_a_gate_with_two_parents_is_not_fixed():
    """(x OR (H AND y)) AND (H OR w) with H = x OR u: H is also used where x is not fixed,
    so its x stays (fixing it would make the second child u OR w)."""
    c = Circuit()
    x, y, u, w = _events(c, "x", "y", "u", "w")
    h = c.gate(OR, [x, u])
    a = c.gate(AND, [h, y])
    left = c.gate(OR, [x, a])
    d = c.gate(OR, [h, w])
    top = c.gate(AND, [left, d])
    fix = sibling_fixing(c, [h, a, left, d, top])
    assert h not in fix.fixed
    assert fix == SiblingFixing([h, a, left, d, top], {}, {})
    ft = FaultTree("shared")
    for e, p in (("x", 0.3), ("y", 0.2), ("u", 0.6), ("w", 0.1)):
        ft.add_basic_event(e, p)
    ft.add_gate("h", "or", ["x", "u"])
    ft.add_gate("a", "and", ["h", "y"])
    ft.add_gate("left", "or", ["x", "a"])
    ft.add_gate("d", "or", ["h", "w"])
    ft.add_gate("top", "and", ["left", "d"])
    ft.top = "top"
    # top = (x OR u y) AND (x OR u OR w) = x OR u y: 0.3 + 0.7 * 0.6 * 0.2
    assert compile_tree(ft).probability() == pytest.approx(0.3 + 0.7 * 0.6 * 0.2, rel=1e-12)


def test_a_vote_or_parity_fixes_nothing_below_but_passes_its_ancestors_values_on():
    """x OR XOR(y, AND(x, z)) : the XOR fixes nothing, the AND below it has x := 0 from the
    OR above; x OR atleast(2; x, y, z) substitutes x inside the vote."""
    c = Circuit()
    x, y, z = _events(c, "x", "y", "z")
    a = c.gate(AND, [x, z])
    p = c.gate(XOR, [y, a])
    top = c.gate(OR, [x, p])
    assert sibling_fixing(c, [a, p, top]).fixed == {a: {x: FALSE}}
    c2 = Circuit()
    x, y, z = _events(c2, "x", "y", "z")
    v = c2.gate(ATLEAST, [x, y, z], k=2)
    top2 = c2.gate(OR, [x, v])
    assert sibling_fixing(c2, [v, top2]).fixed == {v: {x: FALSE}}


def test_shared_event_tree_keeps_its_probability():
    """Worked example of the first case: P(x OR (x AND (y OR z))) = P(x)."""
    ft = FaultTree("absorbed")
    for e, p in (("x", 0.3), ("y", 0.2), ("z", 0.6)):
        ft.add_basic_event(e, p)
    ft.add_gate("g", "or", ["y", "z"])
    ft.add_gate("a", "and", ["x", "g"])
    ft.add_gate("top", "or", ["x", "a"])
    ft.top = "top"
    assert compile_tree(ft).probability() == pytest.approx(0.3, rel=1e-15)


def _contradiction(top_kind: str) -> FaultTree:
    """m = x AND NOT(x OR y) is false: under x := 1 the OR is true and its negation false."""
    ft = FaultTree(f"contradiction-{top_kind}")
    for e, p in (("x", 0.3), ("y", 0.2), ("z", 0.1)):
        ft.add_basic_event(e, p)
    ft.add_gate("o", "or", ["x", "y"])
    ft.add_gate("n", "not", ["o"])
    ft.add_gate("m", "and", ["x", "n"])
    if top_kind == "or":
        ft.add_gate("top", "or", ["m", "z"])
        ft.top = "top"
    else:
        ft.top = "m"
    return ft


def test_a_module_found_constant_is_a_constant_diagram():
    """The false AND alone: P = 0, no cut set, MCUB +0.0 (not -0.0 printed as such); under an
    OR with z: P = P(z) = 0.1, the one cut set {z}."""
    from fmea.faulttree import cut_set_count, mcub_probability, probability
    from fmea.faulttree.analysis import minimal_cut_sets

    alone = _contradiction("alone")
    assert compile_tree(alone).roots[-1] == FALSE
    assert probability(alone) == 0.0 and cut_set_count(alone) == 0
    assert math.copysign(1.0, mcub_probability(alone)) == 1.0
    under = _contradiction("or")
    assert probability(under) == pytest.approx(0.1, rel=1e-15)
    assert minimal_cut_sets(under) == [frozenset({"z"})]


def _canonical(bdd, root: int) -> object:
    """The diagram below ``root`` as nested tuples (independent of node ids)."""
    memo: dict[int, object] = {0: False, 1: True}
    stack = [root]
    while stack:
        n = stack[-1]
        if n in memo:
            stack.pop()
            continue
        todo = [k for k in (bdd.lo[n], bdd.hi[n]) if k not in memo]
        if todo:
            stack.extend(todo)
            continue
        memo[n] = (bdd.var[n], memo[bdd.lo[n]], memo[bdd.hi[n]])
        stack.pop()
    return memo[root]


def _same_as_unfixed(ft: FaultTree) -> None:
    fixed = compile_tree(ft)
    plain = compile_tree(ft, fix_siblings=False)
    assert [_canonical(fixed.bdd, r) for r in fixed.roots] == [_canonical(plain.bdd, r) for r in plain.roots]
    assert math.isclose(fixed.probability(), brute_force(ft)[0], rel_tol=1e-9, abs_tol=1e-15)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_trees(max_events=5))
def test_random_dags_build_the_same_diagrams(ft):
    _same_as_unfixed(ft)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(modular_trees())
def test_modular_trees_build_the_same_diagrams(ft):
    _same_as_unfixed(ft)
