"""The compiled apply against the Python loop: the same diagram, node for node (so every
later pass reads what it would have read), the brute-force probability, on random trees
(coherent or not: AND, OR, XOR, NOT, k-of-n, CCF groups), handed over at the start or in
the middle of an operation, with tables that must grow many times."""

from __future__ import annotations

import math
from contextlib import contextmanager

import pytest
from ft_helpers import brute_force, random_trees, vote_pairs
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_modules import modular_trees

from fmea.faulttree import FaultTree, bdd_fast
from fmea.faulttree.analysis import compile_tree
from fmea.faulttree.bdd import BDD, BddSizeError


@contextmanager
def handing_over(at: int, min_capacity_log2: int = 1, max_computed_log2: int = 2):
    """Every diagram handed to the compiled manager at ``at`` nodes, its tables tiny (a
    computed table of 4 rows is overwritten all the time: a hit must match both operands)."""
    saved = bdd_fast.FAST_MIN_NODES, bdd_fast.MIN_CAPACITY_LOG2, bdd_fast.MAX_COMPUTED_LOG2
    bdd_fast.FAST_MIN_NODES, bdd_fast.MIN_CAPACITY_LOG2 = at, min_capacity_log2
    bdd_fast.MAX_COMPUTED_LOG2 = max_computed_log2
    try:
        yield
    finally:
        bdd_fast.FAST_MIN_NODES, bdd_fast.MIN_CAPACITY_LOG2, bdd_fast.MAX_COMPUTED_LOG2 = saved


def python_only(ft: FaultTree):
    with handing_over(10**9):
        return compile_tree(ft)


def _same_diagram(ft: FaultTree, at: int) -> None:
    slow = python_only(ft)
    with handing_over(at):
        fast = compile_tree(ft)
    assert fast.roots == slow.roots
    assert (fast.bdd.var, fast.bdd.lo, fast.bdd.hi) == (slow.bdd.var, slow.bdd.lo, slow.bdd.hi)
    # the compiled probability pass: the Python expansion's result to the last bit
    assert fast.probability() == slow.probability()
    assert math.isclose(fast.probability(), brute_force(ft)[0], rel_tol=1e-9, abs_tol=1e-15)
    bdd = fast.bdd
    assert bdd.stop_at == bdd.max_nodes  # later passes may grow the diagram freely
    # the adopted nodes are in the unique tables: making one again finds it
    for n in range(2, len(bdd)):
        assert bdd.mk(bdd.var[n], bdd.lo[n], bdd.hi[n]) == n


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_trees(), st.integers(0, 12))
def test_compiled_apply_equals_python_on_random_dags(ft, at):
    _same_diagram(ft, at)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(modular_trees(), st.integers(0, 12))
def test_compiled_apply_equals_python_on_modular_trees(ft, at):
    _same_diagram(ft, at)


def _votes() -> FaultTree:
    ft = vote_pairs()
    ft.add_gate("x", "xor", ["v", "e7", "e12"])
    ft.add_gate("n", "not", ["x"])
    ft.add_gate("top", "and", ["n", "e5"])
    ft.top = "top"
    return ft


@pytest.mark.parametrize("at", [0, 40, 80])
def test_hand_over_mid_operation_on_a_larger_non_coherent_tree(at):
    """3-of-7 votes over pairs under an XOR, negated: about 100 nodes, so the hand-over
    falls inside a vote or the XOR, and the tables (starting at 2 rows) double many times."""
    slow = python_only(_votes())
    assert len(slow.bdd) > at + 25  # the hand-over falls well before the end
    _same_diagram(_votes(), at)


def test_negation_of_an_adopted_node_after_hand_over():
    """NOT on the BDD after the compiled manager handed its nodes back: the same nodes as
    a BDD that never handed over, and NOT NOT f is f."""
    slow = python_only(_votes())
    with handing_over(0):
        fast = compile_tree(_votes())
    for c in (slow, fast):
        top = c.roots[-1]
        assert c.bdd.NOT(c.bdd.NOT(top)) == top
    assert (fast.bdd.var, fast.bdd.lo, fast.bdd.hi) == (slow.bdd.var, slow.bdd.lo, slow.bdd.hi)


def test_compiled_size_limit_is_the_size_error():
    """Past ``max_nodes`` the compiled manager stops with the BDD's own error, naming the tree."""
    with handing_over(0):
        with pytest.raises(BddSizeError, match="the size limit") as err:
            compile_tree(_votes(), max_nodes=60)
    assert "votes" in str(err.value)


def test_python_bdd_hands_over_only_when_asked():
    """A BDD whose hand-over size is reached stops; at its own size limit it is the size
    error, whatever the hand-over size."""
    from fmea.faulttree.bdd import HandOver

    b = BDD(3, max_nodes=100)
    b.hand_over_at(3)  # ids 0-1 are the terminals, 2 and 3 the first two variables
    x, y = b.variable(0), b.variable(1)
    with pytest.raises(HandOver):
        b.AND(x, y)  # x0 AND x1 would be node 4
    assert len(b) == 4
    b.hand_over_at(10**6)
    assert b.stop_at == 100
    assert b.AND(x, y) == 4


@settings(max_examples=30, deadline=None)
@given(st.lists(st.lists(st.integers(0, 5), min_size=1, max_size=3), min_size=4, max_size=10))
def test_every_pair_of_functions_as_the_python_bdd(terms):
    """Sums of products over 6 variables, then AND, OR and XOR of every pair (many pairs
    share an operand, so a computed-table row that matched one operand only would give a
    wrong node): the compiled manager makes what a Python BDD in the same state makes."""
    py = BDD(6)
    fs = [py.or_all([py.and_all([py.variable(v) for v in t]) for t in terms[: i + 1]]) for i in range(len(terms))]
    with handing_over(0):
        fast = bdd_fast.FastBdd(py)
        got = [[(fast.AND(f, g), fast.OR(f, g), fast.XOR(f, g)) for g in fs] for f in fs]
        fast.export()
    ref = BDD(6)  # the same state, by the same steps
    ref_fs = [
        ref.or_all([ref.and_all([ref.variable(v) for v in t]) for t in terms[: i + 1]]) for i in range(len(terms))
    ]
    assert ref_fs == fs
    want = [[(ref.AND(f, g), ref.OR(f, g), ref.XOR(f, g)) for g in fs] for f in fs]
    assert got == want
    assert (py.var, py.lo, py.hi) == (ref.var, ref.lo, ref.hi)


def test_compiled_probability_visits_only_the_nodes_below_its_root():
    """A module's compiled probability costs its own diagram, not the whole manager's (a tree
    of 100 000 modules evaluated every node for every module): the pass marks exactly the
    nodes below the root, and gives the Python expansion's value for each module."""
    ft = vote_pairs()
    for j in range(5):  # independent modules beside the vote
        ft.add_basic_event(f"m{j}a", 0.1)
        ft.add_basic_event(f"m{j}b", 0.2)
        ft.add_gate(f"m{j}", "and", [f"m{j}a", f"m{j}b"])
    ft.add_gate("top", "or", ["v", *[f"m{j}" for j in range(5)]])
    ft.top = "top"
    slow = python_only(ft)
    with handing_over(0):
        fast = compile_tree(ft)
    assert fast.module_count >= 6
    q = [0.5] * fast.nlevels  # each event's probability at its level, 0.5 for a module's
    for level, p in zip(fast.event_levels, fast.p):
        q[level] = p
    run = fast.bdd._compiled_probability
    for root in fast.roots:
        if root < 2:
            continue
        value = run(root, q)
        assert int((run.done == run.epoch).sum()) == len(slow.bdd.reachable(root))
        assert value == slow.bdd.probability(root, q)
    assert fast.probability() == slow.probability()
