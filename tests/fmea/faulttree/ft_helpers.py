"""Brute-force references and random trees shared by the fault-tree tests."""

from __future__ import annotations

import itertools
import math

from hypothesis import strategies as st

from fmea.faulttree import FaultTree, expand_ccf


def evaluate(ft: FaultTree, state: dict[str, bool]) -> bool:
    """Truth value of the top event for a full assignment of the basic events."""
    memo: dict[str, bool] = {}
    g = ft.graph

    def val(n: str) -> bool:
        if n in memo:
            return memo[n]
        d = g.nodes[n]
        if d["kind"] == "basic":
            r = state[n]
        elif d["kind"] == "house":
            r = d["state"]
        else:
            xs = [val(c) for c in d["children"]]
            t = d["type"]
            r = {
                "and": lambda: all(xs),
                "or": lambda: any(xs),
                "not": lambda: not xs[0],
                "xor": lambda: sum(xs) % 2 == 1,
                "nand": lambda: not all(xs),
                "nor": lambda: not any(xs),
                "atleast": lambda: sum(xs) >= d["k"],
            }[t]()
        memo[n] = r
        return r

    return val(ft.top)


def brute_force(ft: FaultTree) -> tuple[float, list[frozenset[str]]]:
    """Exact probability by enumerating all 2^n states of the CCF-expanded tree, and the
    minimal failure sets (minimal true points) found in the same enumeration."""
    tree = expand_ccf(ft)
    events = tree.basic_events
    p = {e: tree.graph.nodes[e]["probability"] for e in events}
    total = []
    true_sets = []
    for bits in itertools.product((False, True), repeat=len(events)):
        state = dict(zip(events, bits))
        if evaluate(tree, state):
            total.append(math.prod(p[e] if state[e] else 1 - p[e] for e in events))
            true_sets.append(frozenset(e for e in events if state[e]))
    minimal: list[frozenset[str]] = []
    for s in sorted(true_sets, key=len):
        if not any(t <= s for t in minimal):
            minimal.append(s)
    return math.fsum(total), minimal


GATES = ["and", "or", "atleast", "not", "xor", "nand", "nor"]


@st.composite
def random_trees(draw, coherent: bool = False, ccf: bool = True, max_events: int = 6) -> FaultTree:
    """A random small DAG: events shared across gates, k-of-n, negations, CCF groups."""
    n_ev = draw(st.integers(2, max_events))
    ft = FaultTree("random")
    probs = st.floats(0.0, 1.0, allow_nan=False) | st.sampled_from([0.0, 1.0, 0.5, 1e-3])
    events = [f"e{i}" for i in range(n_ev)]
    for e in events:
        ft.add_basic_event(e, draw(probs), rate_per_h=draw(st.none() | st.floats(0, 1e-3)))
    nodes = list(events)
    if draw(st.booleans()):
        ft.add_house_event("h", draw(st.booleans()))
        nodes.append("h")
    n_gates = draw(st.integers(1, 6))
    kinds = ["and", "or", "atleast"] if coherent else GATES
    for i in range(n_gates):
        kind = draw(st.sampled_from(kinds))
        if kind == "not":
            kids = [draw(st.sampled_from(nodes))]
        else:
            lo = 2 if kind == "xor" else 1
            kids = draw(st.lists(st.sampled_from(nodes), min_size=lo, max_size=4, unique=True))
        k = draw(st.integers(1, len(kids))) if kind == "atleast" else None
        gid = f"g{i}"
        ft.add_gate(gid, kind, kids, k=k)
        nodes.append(gid)
    ft.top = nodes[-1]
    if ccf and n_ev >= 3 and draw(st.booleans()):
        size = draw(st.integers(2, min(3, n_ev)))
        members = events[:size]
        model = draw(st.sampled_from(["beta-factor", "MGL", "alpha-factor"]))
        nf = {"beta-factor": 1, "MGL": size - 1, "alpha-factor": size}[model]
        factors = draw(st.lists(st.floats(0.01, 1.0), min_size=nf, max_size=nf))
        q = draw(st.floats(0.0, 0.3))
        ft.add_ccf_group("G", members, model, factors, probability=q, rate_per_h=draw(st.floats(0, 1e-3)))
    return ft


def vote_pairs(name: str = "votes") -> FaultTree:
    """3-of-7 votes over overlapping pairs of 14 events: a tree whose diagrams have hundreds
    of nodes, for the compiled kernels' tables to grow many times; the caller adds the
    non-coherent gates over the vote ``v``."""
    ft = FaultTree(name)
    for i in range(14):
        ft.add_basic_event(f"e{i}", 0.05 + 0.01 * i)
    for j in range(7):
        ft.add_gate(f"p{j}", "or", [f"e{2 * j}", f"e{(2 * j + 3) % 14}"])
    ft.add_gate("v", "atleast", [f"p{j}" for j in range(7)], k=3)
    return ft
