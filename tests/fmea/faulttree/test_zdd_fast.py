"""The compiled minimal-solutions kernel against the Python loop: the same ZBDD, node for
node, and the brute-force minimal failure sets, on random trees (coherent or not, with
modules that enter their parent complemented), with tables that must grow many times."""

from __future__ import annotations

from contextlib import contextmanager

import pytest
from ft_helpers import brute_force, random_trees, vote_pairs
from hypothesis import HealthCheck, given, settings
from test_modules import modular_trees

from fmea.faulttree import FaultTree, zdd_fast
from fmea.faulttree.analysis import compile_tree, families_of
from fmea.faulttree.bdd import BddSizeError


@contextmanager
def fast_kernel(min_capacity_log2: int = 1):
    """Every diagram through the compiled kernel, its tables starting tiny."""
    saved = zdd_fast.FAST_MIN_NODES, zdd_fast.MIN_CAPACITY_LOG2
    zdd_fast.FAST_MIN_NODES, zdd_fast.MIN_CAPACITY_LOG2 = 0, min_capacity_log2
    try:
        yield
    finally:
        zdd_fast.FAST_MIN_NODES, zdd_fast.MIN_CAPACITY_LOG2 = saved


def _same_families(ft: FaultTree) -> None:
    c = compile_tree(ft)
    for k in (1, 2, 3):  # the order-limited kernel: the same families, order by order
        slow_k = families_of(c, k)
        with fast_kernel():
            fast_k = families_of(c, k)
        assert fast_k.roots == slow_k.roots
        assert (fast_k.zdd.var, fast_k.zdd.lo, fast_k.zdd.hi) == (slow_k.zdd.var, slow_k.zdd.lo, slow_k.zdd.hi)
        assert fast_k.min_order == slow_k.min_order
        assert fast_k.sets() == {s for s in brute_force(ft)[1] if len(s) <= k}
    slow = families_of(c)
    with fast_kernel():
        fast = families_of(c)
    assert fast.roots == slow.roots
    assert (fast.zdd.var, fast.zdd.lo, fast.zdd.hi) == (slow.zdd.var, slow.zdd.lo, slow.zdd.hi)
    assert fast.min_order == slow.min_order
    assert fast.count() == slow.count()
    assert fast.sets() == {s for s in brute_force(ft)[1]}
    # the exported unique tables work: making an existing node again finds it
    z = fast.zdd
    for n in range(2, len(z)):
        assert z.mk(z.var[n], z.lo[n], z.hi[n]) == n


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(modular_trees())
def test_kernel_equals_python_on_modular_trees(ft):
    _same_families(ft)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_trees())
def test_kernel_equals_python_on_random_dags(ft):
    _same_families(ft)


def test_kernel_on_a_larger_non_coherent_tree():
    """3-of-7 votes over pairs, an XOR and a NOT: thousands of ZBDD nodes, so the tables
    (starting at 2 entries) double many times while the kernel resumes."""
    ft = vote_pairs()
    ft.add_gate("x", "xor", ["e0", "e7"])
    ft.add_gate("n", "not", ["e5"])
    ft.add_gate("top", "or", ["v", "x", "n"])
    ft.top = "top"
    c = compile_tree(ft)
    slow = families_of(c)
    with fast_kernel():
        fast = families_of(c)
    assert len(fast.zdd) == len(slow.zdd) > 8
    assert (fast.zdd.var, fast.zdd.lo, fast.zdd.hi) == (slow.zdd.var, slow.zdd.lo, slow.zdd.hi)
    assert fast.count() == slow.count()
    assert fast.rare_event() == slow.rare_event()


def test_kernel_size_limit_is_the_size_error():
    ft = FaultTree("wide")
    for i in range(10):
        ft.add_basic_event(f"e{i}", 0.1)
    ft.add_gate("top", "atleast", [f"e{i}" for i in range(10)], k=5)
    ft.top = "top"
    c = compile_tree(ft)
    with fast_kernel():
        fast = zdd_fast.FastZdd(c.bdd, c.nlevels, max_nodes=10)
        with pytest.raises(BddSizeError, match="10 nodes"):
            fast.solve(c.roots[-1], None)
