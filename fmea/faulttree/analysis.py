"""Exact fault-tree analysis: top-event probability, minimal cut sets, importance.

Method. The tree (CCF groups expanded first, :func:`fmea.faulttree.ccf.expand_ccf`) is
turned into a simplified Boolean circuit and cut into independent **modules**
(:mod:`fmea.faulttree.modules`: constants propagated, identical gates merged, same-type
gates coalesced, modules found by the linear-time Dutuit–Rauzy algorithm, modular
children of a gate grouped into new modules). Each module is compiled into a reduced
ordered BDD (:mod:`fmea.faulttree.bdd`, all modules in one manager, each on its own
levels) in which every sub-module is one pseudo-variable. Levels are static: depth-first
from the top, children in the order given, each event at its first visit, each module's
events in one contiguous block right after its pseudo-variable.

* The exact probability is the Shannon expansion over each module's BDD, children first:
  a pseudo-variable's probability is its module's.
* Importance (Birnbaum and the conditional probabilities) comes from one upward and one
  downward pass over each BDD, chained through the modules:
  ∂P(top)/∂p_x = ∂P(top)/∂P(M) · ∂P(M)/∂p_x for the module M holding x.
* Minimal cut sets come from each module's BDD by Rauzy's minimal-solutions algorithm into
  a ZBDD. A module whose function is true when all its events work enters its parent as
  the complement of its pseudo-variable (and its own family is that of its complement):
  then substituting each module's family for its pseudo-variable gives exactly the
  minimal failure sets of the whole tree, because the module's events appear nowhere
  else. Counts and the rare-event sum are computed on the module families with weights
  (no expansion: CEA9601's 130 281 976 sets are never built); listing expands the families
  into one ZBDD over the events and walks it. A large diagram's minimal solutions come
  from the compiled kernel of :mod:`fmea.faulttree.zdd_fast` (same ZBDD, node for node).

Results are cached on the tree and keyed on its change counter (every change through the
:class:`~fmea.faulttree.model.FaultTree` API bumps it; after editing ``ft.graph`` directly,
call ``ft.touch()``; asking for ``ft.graph`` does it too), so repeated calls cost a dictionary
look-up.

Variable order, measured (final BDD nodes / nodes created, all modules): the default
walks depth-first and visits each gate's children shortest first (events, then gates by
height; ``heuristic="height"``); against plain depth-first in the modeller's child order
(``"dfs"``) it gives CEA9601 0.91 M / 1.58 M against 1.09 M / 2.58 M (compile 20-26 s
against 33 s in one loaded session, minimal solutions 30 s against 35 s), 200_event
3 804 / 113 k against 5 441 / 260 k, baobab1 7 543 / 12.6 k against 7 361 / 13.9 k and
baobab2 704 / 6 260 against 196 / 5 051 (both under 0.1 s). Earlier measurements with one
diagram for CEA9601: children with most parents first 1.10 M / 3.19 M, largest subtree
first 1.17 M / 3.61 M, smallest subtree first 1.83 M / 3.20 M, events of a gate first
(without the height order of the gates) 2.25 M / 4.68 M, breadth-first and reverse child
order over 2.5 M created.

Why an own BDD and not ``dd``: measured with ``benchmarks/fault_trees.py`` on the 24 public
Open-PSA / Aralia models, same variable order for both, building the BDD and evaluating
the probability: CEA9601 (201 gates, 186 events, non-coherent) 12-18 s here versus 82 s
with the pure-Python ``dd.autoref``; baobab1 0.07 s vs 0.21 s, aralia/baobab3 0.06 s vs
0.30 s, aralia/edf9205 0.02 s vs 0.15 s; ``dd.autoref`` was as fast only on 200_event and
isp9605. ``dd.autoref`` also has no ZBDD, so minimal cut sets would still need an own ZBDD
over it; ``dd.cudd`` needs a C build that the base install must not require. So the own
engine is the only engine and no optional extra is needed for it.

Every walk and diagram operation is iterative: an OR of 100 000 events or a chain of
100 000 gates is limited by memory, not by the interpreter's recursion limit; past
:data:`fmea.faulttree.bdd.DEFAULT_MAX_NODES` nodes a diagram stops with a
:class:`~fmea.faulttree.bdd.BddSizeError` naming the tree.
"""

from __future__ import annotations

import gc
import math
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from typing import Any

from fmea.errors import FaultTreeError
from fmea.faulttree import bdd_fast
from fmea.faulttree.bdd import BDD, MAX_MEMO, ZDD, BddSizeError, Combinators, HandOver, minimal_solutions
from fmea.faulttree.model import FaultTree
from fmea.faulttree.modules import AND, ATLEAST, NOT, OR, XOR, ModulePlan, build_circuit, height_order, plan_modules
from fmea.faulttree.records import FrozenRecord, Record
from fmea.faulttree.sibling_events import SiblingFixing, sibling_fixing


class Importance(FrozenRecord):
    """Importance measures of one basic event (exact, from the BDD).

    * ``birnbaum`` = P(top | x failed) - P(top | x working) (= ∂P(top)/∂p_x);
    * ``fussell_vesely`` = (P(top) - P(top | x working)) / P(top): the exact
      ("risk-reduction") definition, not the cut-set-sum one;
    * ``raw`` (risk achievement worth) = P(top | x failed) / P(top);
    * ``rrw`` (risk reduction worth) = P(top) / P(top | x working), ``inf`` when
      P(top | x working) = 0 (x is in every cut set, e.g. a single point of failure).
    When P(top) = 0: fussell_vesely = 0, rrw = 1 and raw = inf if P(top | x failed) > 0 else 1.
    """

    _fields = ("birnbaum", "fussell_vesely", "raw", "rrw", "p_top_if_failed", "p_top_if_working")

    def __init__(
        self,
        birnbaum: float,
        fussell_vesely: float,
        raw: float,
        rrw: float,
        p_top_if_failed: float,
        p_top_if_working: float,
    ) -> None:
        for name, value in zip(self._fields, (birnbaum, fussell_vesely, raw, rrw, p_top_if_failed, p_top_if_working)):
            object.__setattr__(self, name, value)

    birnbaum: float
    fussell_vesely: float
    raw: float
    rrw: float
    p_top_if_failed: float
    p_top_if_working: float


class Compiled(Record):
    """A tree compiled to one BDD per module.

    ``events[i]`` is a basic event of the (CCF-expanded) tree reachable from the top, at
    level ``event_levels[i]``, with probability ``p[i]`` and rate ``rates[i]`` (per hour or
    None); events that constants make irrelevant come last and sit in no diagram.
    ``roots[j]`` is the BDD of ``plan.modules[j]`` (children first, the top last)."""

    _fields = ("tree", "plan", "bdd", "roots", "events", "event_levels", "p", "rates", "nlevels", "_module_of_level")
    _hidden = ("_module_of_level",)

    def __init__(
        self,
        tree: FaultTree,
        plan: ModulePlan,
        bdd: BDD,
        roots: list[int],
        events: list[str],
        event_levels: list[int],
        p: list[float],
        rates: list[float | None],
        nlevels: int,
        module_of_level: list[int] | None = None,
    ) -> None:
        self.tree = tree  # the CCF-expanded tree (the tree itself when it has no groups)
        self.plan = plan
        self.bdd = bdd
        self.roots = roots
        self.events = events
        self.event_levels = event_levels
        self.p = p
        self.rates = rates
        self.nlevels = nlevels
        self._module_of_level: list[int] = [] if module_of_level is None else module_of_level

    @property
    def node_count(self) -> int:
        """BDD nodes over all modules."""
        if len(self.roots) == 1:
            return len(self.bdd.reachable(self.roots[0]))
        return len(set().union(*(self.bdd.reachable(r) for r in self.roots)))

    @property
    def module_count(self) -> int:
        """Number of modules (the top included)."""
        return len(self.roots)

    def level_values(self, p: Sequence[Any] | None = None) -> list[Any]:
        """Probabilities by level: the events' (``p`` in the order of ``events``, default
        ``self.p``), the pseudo-variables' filled in by :meth:`module_pass`."""
        q: list[Any] = [0.0] * self.nlevels
        for lv, pv in zip(self.event_levels, self.p if p is None else p):
            q[lv] = pv
        return q

    def module_pass(self, q: list[Any]) -> Any:
        """Evaluate every module children first, writing each module's probability into
        its pseudo-variable's level of ``q``; return P(top)."""
        bdd = self.bdd
        r: Any = 0.0
        for mod, root in zip(self.plan.modules, self.roots):
            r = bdd.probability(root, q)
            if mod.level is not None:
                q[mod.level] = r
        return r

    def probability(self, p: Sequence[Any] | None = None) -> Any:
        """P(top) for event probabilities ``p`` (in the order of ``events``; floats, or
        numpy arrays of samples evaluated element-wise); default the tree's own."""
        return self.module_pass(self.level_values(p))

    def birnbaum(self, p: Sequence[Any] | None = None) -> tuple[Any, list[Any]]:
        """P(top) and ∂P(top)/∂p_x for every event (in the order of ``events``), for event
        probabilities ``p`` (floats, or numpy arrays of samples evaluated element-wise;
        default the tree's own)."""
        q = self.level_values(p)
        top = self.module_pass(q)
        grad: list[Any] = [0.0] * self.nlevels
        modules = self.plan.modules
        for j in range(len(modules) - 1, -1, -1):  # parents first
            mod = modules[j]
            scale = 1.0 if mod.level is None else grad[mod.level]
            if not (isinstance(scale, float) and scale == 0.0):
                self.bdd.birnbaum(self.roots[j], q, out=grad, scale=scale)
        return top, [grad[lv] for lv in self.event_levels]

    def probability_with(self, level: int, value: float, q: list[float]) -> float:
        """P(top) with the event at ``level`` set to probability ``value``; ``q`` holds the
        levels' probabilities from :meth:`module_pass` (restored on return). Only the
        modules between that event and the top are evaluated again."""
        saved = [(level, q[level])]
        q[level] = value
        j = self._module_of_level[level]
        modules = self.plan.modules
        r = q[level]
        try:
            if j < 0:  # the event is in no diagram
                return self.bdd.probability(self.roots[-1], q)
            while True:
                r = self.bdd.probability(self.roots[j], q)
                mod = modules[j]
                if mod.parent is None:
                    return r
                # a module's level is None only for the top, which has no parent: set here
                saved.append((mod.level, q[mod.level]))  # type: ignore[arg-type, index]  # level set, see above
                q[mod.level] = r  # type: ignore[index]  # level set: the module has a parent
                j = mod.parent
        finally:
            for lv, old in reversed(saved):
                q[lv] = old


def variable_order(ft: FaultTree) -> list[str]:
    """Basic events in depth-first order from the top (first visit wins)."""
    g = ft._g
    order: list[str] = []
    seen: set[str] = set()
    if ft.top is None:  # no top, no events below it (as FaultTree.reachable())
        return order
    stack = [ft.top]
    while stack:
        n = stack.pop()
        if n in seen:
            continue
        seen.add(n)
        data = g.nodes[n]
        if data["kind"] == "basic":
            order.append(n)
        elif data["kind"] == "gate":
            stack.extend(reversed([c for c in data["children"] if c not in seen]))
    return order


def _cached(ft: FaultTree, key: Any, build: Callable[[], Any]) -> Any:
    cache = ft._cache
    if cache.get("_version") != ft._version:
        cache.clear()
        cache["_version"] = ft._version
    if key not in cache:
        cache[key] = build()
    return cache[key]


@contextmanager
def _gc_paused():
    """Pause the cyclic garbage collector while diagrams are built: they allocate millions
    of small tuples and lists that hold no reference cycles, and the collector would walk
    them over and over (measured: 1.5-2x on a 30 000-gate chain)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _where(ft: FaultTree) -> str:
    return f"fault tree {ft.name!r}" if ft.name else f"fault tree with top {ft.top!r}"


def _gate(bdd: Combinators, t: int, k: int, fs: list[int]) -> int:
    if t == AND:
        return bdd.and_all(fs)
    if t == OR:
        return bdd.or_all(fs)
    if t == NOT:
        return bdd.NOT(fs[0])
    if t == XOR:
        return bdd.xor_all(fs)
    if t == ATLEAST:
        return bdd.atleast(k, fs)
    raise AssertionError(t)  # pragma: no cover - the circuit has no other gate kinds


def _build_module(bdd: Combinators, plan: ModulePlan, j: int, fix_siblings: bool = True) -> tuple[int, Combinators]:
    """Module ``j``'s diagram, and the manager that holds it: once the Python BDD reaches
    :data:`fmea.faulttree.bdd_fast.FAST_MIN_NODES` nodes, the compiled one, which does the
    operation that stopped again from its start (same nodes, same ids). With
    ``fix_siblings`` its gates are built under the values their ancestors' event children fix
    (:mod:`fmea.faulttree.sibling_events`)."""
    c = plan.circuit
    mod = plan.modules[j]
    op, kids, level_of = c.op, c.kids, plan.level_of
    node = mod.node
    if node < 2:  # a constant top
        return node, bdd
    value: dict[int, int] = {}
    for x in mod.vars:
        value[x], bdd = _handing_over(bdd, _variable, level_of[x])
    plan_of = sibling_fixing(c, mod.gates) if fix_siblings else SiblingFixing(mod.gates, {}, {})
    fixed, constant = plan_of.fixed, plan_of.constant
    for n in plan_of.build:
        if n in constant:
            value[n] = constant[n]
            continue
        given = fixed.get(n)
        fs = [value[x] for x in kids[n]] if given is None else [given.get(x, value[x]) for x in kids[n]]
        value[n], bdd = _handing_over(bdd, _gate, op[n], c.k[n], fs)
        if bdd.memo_size() > MAX_MEMO:
            bdd.clear_caches()
    return value[node], bdd


def _variable(bdd: Combinators, level: int) -> int:
    return bdd.variable(level)


def _handing_over(bdd: Combinators, work: Callable[..., int], *args: Any) -> tuple[int, Combinators]:
    """``work(bdd, *args)``, or, when the Python BDD stops with :class:`HandOver`, ``work``
    again on the compiled manager that takes it over; the result and the manager that holds it."""
    try:
        return work(bdd, *args), bdd
    except HandOver:
        assert isinstance(bdd, BDD)  # the compiled manager never hands over
        fast = bdd_fast.FastBdd(bdd)
        return work(fast, *args), fast


#: Variable order heuristics: ``"height"`` (the default) visits each gate's children
#: shortest first (events, then gates by height) in the depth-first walk that hands out the
#: levels; ``"dfs"`` keeps the children in the order given.
ORDER_HEURISTICS = ("height", "dfs")


def compile_tree(
    ft: FaultTree,
    order: Sequence[str] | None = None,
    max_nodes: int | None = None,
    modules: bool = True,
    heuristic: str = "height",
    fix_siblings: bool = True,
) -> Compiled:
    """Validate, expand CCF groups, cut into modules and build each module's BDD.

    ``order`` overrides the variable order (ids of the expanded tree's basic events; each
    module's block stays whole), else ``heuristic`` (see :data:`ORDER_HEURISTICS`) makes
    it; ``max_nodes`` is the diagram size limit (default
    :data:`fmea.faulttree.bdd.DEFAULT_MAX_NODES`), past which a
    :class:`~fmea.faulttree.bdd.BddSizeError` names the tree; ``modules=False`` builds one
    diagram for the whole tree (the reference the modular analysis is tested against);
    ``fix_siblings=False`` builds every gate as it stands, without the values its ancestors'
    event children fix (:mod:`fmea.faulttree.sibling_events`; the same diagrams, more nodes
    made on the way).
    """
    from fmea.faulttree.ccf import expand_ccf

    ft.validate()
    tree = expand_ccf(ft, reachable_only=True) if ft.ccf_groups else ft
    circuit = build_circuit(tree)
    if heuristic not in ORDER_HEURISTICS:
        raise ValueError(f"heuristic must be one of {ORDER_HEURISTICS}, got {heuristic!r}")
    key = None
    if heuristic == "height" and order is None:
        key = height_order(circuit).__getitem__
    if order is not None:
        rank = {e: i for i, e in enumerate(order)}
        for e in (x for x in circuit.event if x is not None):
            if e not in rank:
                raise FaultTreeError(str(e), "basic event missing from the variable order")
        key = rank.__getitem__
    plan = plan_modules(circuit, use_modules=modules, order_key=key)
    in_diagram = [e for e in plan.level_event if e is not None]
    present = set(in_diagram)
    pruned = [e for e in variable_order(tree) if e not in present]
    nlevels = plan.nlevels + len(pruned)
    bdd = BDD(nlevels, max_nodes=max_nodes)
    bdd.hand_over_at(bdd_fast.FAST_MIN_NODES)
    manager: Combinators = bdd
    roots = []
    try:
        for j in range(len(plan.modules)):
            root, manager = _build_module(manager, plan, j, fix_siblings)
            roots.append(root)
            if manager.memo_size() > MAX_MEMO // 4:
                manager.clear_caches()
    except BddSizeError as exc:
        raise BddSizeError(_where(ft), exc.message, exc.nodes) from None
    if isinstance(manager, bdd_fast.FastBdd):
        manager.export()
    bdd.hand_over_at(bdd.max_nodes)
    bdd.clear_caches()
    events = in_diagram + pruned
    event_levels = [lv for lv, e in enumerate(plan.level_event) if e is not None]
    event_levels += list(range(plan.nlevels, nlevels))
    g = tree._g
    p = [float(g.nodes[e]["probability"]) for e in events]
    rates = [g.nodes[e].get("rate_per_h") for e in events]
    module_of_level = [-1] * nlevels
    for j, mod in enumerate(plan.modules):
        for lv in mod.levels:
            module_of_level[lv] = j
    return Compiled(tree, plan, bdd, roots, events, event_levels, p, rates, nlevels, module_of_level)


def compiled(ft: FaultTree) -> Compiled:
    """The cached compilation of ``ft`` (see :func:`compile_tree`)."""

    def build() -> Compiled:
        with _gc_paused():
            return compile_tree(ft)

    return _cached(ft, "compiled", build)


def probability(ft: FaultTree) -> float:
    """EXACT top-event probability (dimensionless), CCF groups expanded, by BDD."""
    return _cached(ft, "probability", lambda: float(compiled(ft).probability()))


# ---------------------------------------------------------------------- cut sets
class CutSetFamilies(Record):
    """Each module's ZBDD of minimal solutions (for a flipped module, of its complement),
    over the levels of the compiled tree, with order limit ``max_order``; ``min_order`` is
    the smallest real order of each module's family (``max_order + 1`` if it is empty)."""

    _fields = ("compiled", "zdd", "roots", "max_order", "min_order")

    def __init__(
        self, compiled: Compiled, zdd: ZDD, roots: list[int], max_order: int | None, min_order: list[int]
    ) -> None:
        self.compiled = compiled
        self.zdd = zdd
        self.roots = roots
        self.max_order = max_order
        self.min_order = min_order

    def count(self) -> int:
        """Number of minimal cut sets (of order <= max_order)."""
        c = self.compiled
        z = self.zdd
        if self.max_order is None:
            weight = [1] * c.nlevels
            total = 0
            for mod, root in zip(c.plan.modules, self.roots):
                total = z.count(root, weight)
                if mod.level is not None:
                    weight[mod.level] = total
            return total
        return int(sum(self._by_order(True)))

    def rare_event(self) -> float:
        """Σ over minimal cut sets (order <= max_order) of Π p."""
        c = self.compiled
        z = self.zdd
        if self.max_order is None:
            q = c.level_values()
            total = 0.0
            for mod, root in zip(c.plan.modules, self.roots):
                total = z.sum_products(root, q)
                if mod.level is not None:
                    q[mod.level] = total
            return float(total)
        return math.fsum(self._by_order(False))

    def _by_order(self, counting: bool) -> list[Any]:
        """Per real order 0..k: the number of sets (``counting``) or their Σ Π p."""
        c = self.compiled
        k = self.max_order
        assert k is not None
        zero: Any = 0 if counting else 0.0
        q = c.level_values()
        dist: list[Any] = [[zero, 1 if counting else q[lv]] for lv in range(c.nlevels)]
        split: list[Any] = []
        for mod, root in zip(c.plan.modules, self.roots):
            split = self.zdd.by_order(root, k, dist, zero)
            if mod.level is not None:
                dist[mod.level] = split
        return split

    def expanded(self) -> int:
        """One ZBDD over the events (no pseudo-variables) holding every minimal cut set
        of order <= max_order: each module's family substituted for its pseudo-variable."""
        c = self.compiled
        z = self.zdd
        modules = c.plan.modules
        level_module = c.plan.level_module
        k = self.max_order
        done: list[Any] = [None] * len(modules)
        for j, (_mod, root) in enumerate(zip(modules, self.roots)):
            if k is None:
                done[j] = _expand_unlimited(z, root, level_module, done)
            else:
                done[j] = _expand_limited(z, root, k, level_module, done)
        top = done[-1]
        return top if k is None else top[k]

    def sets(self) -> set[frozenset[str]]:
        """Every minimal cut set (order <= max_order) as a set of event ids."""
        c = self.compiled
        name: list[str] = [""] * c.nlevels
        for e, lv in zip(c.events, c.event_levels):
            name[lv] = e
        return {
            frozenset(name[v] for v in levels)
            for levels, _ in self.zdd.enumerate(self.expanded(), None, None, self.max_order)
        }


def _expand_unlimited(z: ZDD, root: int, level_module: list[int | None], done: list[Any]) -> int:
    var, lo, hi = z.var, z.lo, z.hi
    e = {0: 0, 1: 1}
    for n in z.reachable(root):
        v = var[n]
        m = level_module[v]
        if m is None:
            e[n] = z.mk(v, e[lo[n]], e[hi[n]])
        else:  # the module's sets, each joined with the sets of hi, united with lo
            e[n] = z.union(e[lo[n]], _join_above(z, done[m], e[hi[n]]))
    return e[root]


def _join_above(z: ZDD, a: int, h: int) -> int:
    """{S ∪ T : S ∈ a, T ∈ h} when every level of a is above every level of h: a copy of
    a whose terminal 1 is h."""
    if a < 2 or h == 1:
        return h if a == 1 else a
    var, lo, hi = z.var, z.lo, z.hi
    e = {0: 0, 1: h}
    for n in z.reachable(a):
        e[n] = z.mk(var[n], e[lo[n]], e[hi[n]])
    return e[a]


def _expand_limited(z: ZDD, root: int, k: int, level_module: list[int | None], done: list[Any]) -> list[int]:
    """e[n][r]: the expanded sets below n of order <= r, for r = 0..k."""
    var, lo, hi = z.var, z.lo, z.hi
    e: dict[int, list[int]] = {0: [0] * (k + 1), 1: [1] * (k + 1)}
    for n in z.reachable(root):
        v = var[n]
        m = level_module[v]
        el, eh = e[lo[n]], e[hi[n]]
        if m is None:
            e[n] = [z.mk(v, el[r], eh[r - 1] if r >= 1 else 0) for r in range(k + 1)]
        else:
            joined = _join_budget(z, done[m][k], k, eh)
            e[n] = [z.union(el[r], joined[r]) for r in range(k + 1)]
    return e[root]


def _join_budget(z: ZDD, a: int, k: int, h: list[int]) -> list[int]:
    """For r = 0..k: {S ∪ T : S ∈ a, T ∈ h[r - |S|]}, the levels of a above those of h."""
    if a == 0:
        return [0] * (k + 1)
    var, lo, hi = z.var, z.lo, z.hi
    memo: dict[int, list[int]] = {0: [0] * (k + 1), 1: list(h)}
    for n in z.reachable(a):  # children first
        ml, mh = memo[lo[n]], memo[hi[n]]
        memo[n] = [z.mk(var[n], ml[r], mh[r - 1] if r >= 1 else 0) for r in range(k + 1)]
    return memo[a]


def _families(ft: FaultTree, max_order: int | None) -> CutSetFamilies:
    def build() -> CutSetFamilies:
        c = compiled(ft)
        try:
            with _gc_paused():
                return families_of(c, max_order)
        except BddSizeError as exc:
            raise BddSizeError(_where(ft), exc.message, exc.nodes) from None

    return _cached(ft, ("families", max_order), build)


def families_of(c: Compiled, max_order: int | None = None) -> CutSetFamilies:
    """The minimal-solution families of every module of ``c`` (order <= ``max_order``).

    A manager of at least :data:`fmea.faulttree.zdd_fast.FAST_MIN_NODES` nodes is solved
    by the compiled kernels (same algorithm, same ZBDD node for node), else by the Python
    loop."""
    from fmea.faulttree import zdd_fast

    bdd = c.bdd
    z = ZDD(c.nlevels)
    flip = [False] * c.nlevels
    zero = [0] * c.nlevels  # each level's value when every event works
    k = max_order
    weight = [1] * c.nlevels
    min_order = []
    roots = []
    any_flip = False
    fast = None
    if len(bdd) >= zdd_fast.FAST_MIN_NODES:
        import numpy as np

        fast = zdd_fast.FastZdd(bdd, c.nlevels, z.max_nodes)
        # the kernels read these as they are: a list would be converted for every module
        flip = np.zeros(c.nlevels, dtype=np.bool_)  # type: ignore[assignment]
        weight = np.ones(c.nlevels, dtype=np.int64)  # type: ignore[assignment]
    for mod, root in zip(c.plan.modules, c.roots):
        f = root
        if mod.level is not None and bdd.eval_at_zero(root, zero):
            # true with every event working: enter the parent as its complement
            f = bdd.NOT(root)
            flip[mod.level] = True
            zero[mod.level] = 1
            any_flip = True
        if fast is None:
            r = minimal_solutions(bdd, z, f, k, flip, weight if k is not None else None, any_flip)
            mo = _min_order(z, r, weight)
        elif k is None:  # the minimal orders after the export, below
            roots.append(fast.solve(f, flip if any_flip else None))
            continue
        else:
            r = fast.solve_limited(f, k, flip, weight)
            mo = fast.min_order(r, weight)
        roots.append(r)
        min_order.append(mo)
        if mod.level is not None:
            weight[mod.level] = mo if k is None or mo <= k else k + 1
    if fast is not None:
        fast.export(z)
        if k is None:
            weight = list(weight)  # read per ZBDD node below: a list's items are faster than an array's
            for mod, r in zip(c.plan.modules, roots):
                mo = _min_order(z, r, weight)
                min_order.append(mo)
                if mod.level is not None:
                    weight[mod.level] = mo
    return CutSetFamilies(c, z, roots, max_order, min_order)


def _min_order(z: ZDD, root: int, weight: Sequence[int]) -> int:
    big = 1 << 60
    if root < 2:
        return 0 if root == 1 else big
    m = {0: big, 1: 0}
    var, lo, hi = z.var, z.lo, z.hi
    for n in z.reachable(root):
        a = m[lo[n]]
        b = weight[var[n]] + m[hi[n]]
        m[n] = a if a < b else b
    return m[root]


def _expanded(ft: FaultTree, max_order: int | None) -> tuple[Compiled, ZDD, int]:
    """The listing ZBDD: (compiled tree, manager, root) over the events' levels."""

    def build() -> tuple[Compiled, ZDD, int]:
        fam = _families(ft, max_order)
        try:
            with _gc_paused():
                root = fam.expanded()
        except BddSizeError as exc:
            raise BddSizeError(_where(ft), exc.message, exc.nodes) from None
        return fam.compiled, fam.zdd, root

    return _cached(ft, ("expanded", max_order), build)


def cut_set_rows(
    ft: FaultTree, max_order: int | None = None, cutoff: float | None = None
) -> list[tuple[tuple[str, ...], float]]:
    """Minimal cut sets as (sorted event ids, probability Π p) rows, sorted by probability
    (descending), then size, then names; cached, so do not modify the list."""

    def build() -> list[tuple[tuple[str, ...], float]]:
        c, z, root = _expanded(ft, max_order)
        q = c.level_values()
        name: list[str] = [""] * c.nlevels
        for e, lv in zip(c.events, c.event_levels):
            name[lv] = e
        rows = []
        for levels, prob in z.enumerate(root, q, cutoff, max_order):
            names = tuple(sorted([name[v] for v in levels]))
            rows.append((-prob, len(names), names))
        rows.sort()
        return [(r[2], -r[0]) for r in rows]

    return _cached(ft, ("cut sets", max_order, cutoff), build)


def cut_sets_with_probability(
    ft: FaultTree, max_order: int | None = None, cutoff: float | None = None
) -> list[tuple[frozenset[str], float]]:
    """Minimal cut sets with their probabilities (Π p of their events), sorted by
    probability (descending), then size, then names; see :func:`minimal_cut_sets`."""
    return [(frozenset(s), prob) for s, prob in cut_set_rows(ft, max_order, cutoff)]


def minimal_cut_sets(ft: FaultTree, max_order: int | None = None, cutoff: float | None = None) -> list[frozenset[str]]:
    """Minimal cut sets of the (CCF-expanded) tree, sorted by probability (descending),
    then size, then names. ``max_order`` keeps sets of at most that many events;
    ``cutoff`` keeps sets of probability >= cutoff.

    Non-coherent trees (not, xor, nand, nor): the sets returned are the minimal failure
    sets of the top event — minimal S such that the top occurs when exactly the events of
    S fail and every other event works — i.e. the minimal cut sets of the smallest
    coherent function above the tree. Negated events do not appear in them; their
    rare-event sum is then not an upper bound of the exact probability.
    """
    return [s for s, _ in cut_sets_with_probability(ft, max_order, cutoff)]


def cut_set_count(ft: FaultTree, max_order: int | None = None) -> int:
    """Number of minimal cut sets (of order <= ``max_order``), without listing them."""
    return _cached(ft, ("count", max_order), lambda: _families(ft, max_order).count())


def cut_set_probability(ft: FaultTree, cut_set: frozenset[str]) -> float:
    """Product of the probabilities of the events of a cut set (of the expanded tree)."""
    c = compiled(ft)
    g = c.tree._g
    return math.prod(float(g.nodes[e]["probability"]) for e in cut_set)


def rare_event_probability(ft: FaultTree, max_order: int | None = None) -> float:
    """Rare-event APPROXIMATION of the top-event probability: Σ over minimal cut sets of
    Π p. For a coherent tree exact ≤ MCUB ≤ rare-event. Computed on the module families,
    so it does not list the cut sets."""
    return _cached(ft, ("rare", max_order), lambda: _families(ft, max_order).rare_event())


def mcub_probability(ft: FaultTree, max_order: int | None = None) -> float:
    """Min-cut upper bound APPROXIMATION: 1 - Π over minimal cut sets (1 - P(C))."""

    def build() -> float:
        c, z, root = _expanded(ft, max_order)
        logs = []
        for _, prob in z.enumerate(root, c.level_values(), None, max_order):
            if prob >= 1.0:
                return 1.0
            logs.append(math.log1p(-prob))
        return 0.0 - math.expm1(math.fsum(logs))  # +0.0, not -0.0, for no cut set

    return _cached(ft, ("mcub", max_order), build)


# ---------------------------------------------------------------------- importance
def _conditionals(c: Compiled) -> tuple[float, list[float], list[float], list[float]]:
    top, grad = c.birnbaum()
    q = c.level_values()
    c.module_pass(q)
    p1 = []
    p0 = []
    for lv, pv, b in zip(c.event_levels, c.p, grad):
        hi = top + (1.0 - pv) * b
        lo = top - pv * b
        # cancellation (a result far smaller than the terms): evaluate it directly
        if lo <= 1e-9 * top and pv * b != 0.0:
            lo = c.probability_with(lv, 0.0, q)
        if hi <= 1e-9 * top and (1.0 - pv) * b != 0.0:
            hi = c.probability_with(lv, 1.0, q)
        p1.append(min(1.0, max(0.0, hi)))
        p0.append(min(1.0, max(0.0, lo)))
    return top, grad, p1, p0


def importance(ft: FaultTree) -> dict[str, Importance]:
    """Exact importance measures of every basic event of the CCF-expanded tree reachable
    from the top (see :class:`Importance`); keys are basic-event ids (generated CCF events
    included, CCF members appear through their independent part)."""

    def build() -> dict[str, Importance]:
        c = compiled(ft)
        top, _grad, p1, p0 = _cached(ft, "conditionals", lambda: _conditionals(c))
        out = {}
        for i, e in enumerate(c.events):
            hi, lo = p1[i], p0[i]
            if top > 0.0:
                fv = (top - lo) / top
                raw = hi / top
                rrw = math.inf if lo == 0.0 else top / lo
            else:
                fv, rrw = 0.0, 1.0
                raw = math.inf if hi > 0.0 else 1.0
            out[e] = Importance(hi - lo, fv, raw, rrw, hi, lo)
        return out

    return dict(_cached(ft, "importance", build))


def frequency_per_h(ft: FaultTree) -> float:
    """Top-event failure frequency (per hour): Σ_i rate_i · Birnbaum_i (the Vesely failure
    frequency, unconditional). Basic events without a rate contribute 0."""
    c = compiled(ft)
    top, grad, _p1, _p0 = _cached(ft, "conditionals", lambda: _conditionals(c))
    return math.fsum(r * b for r, b in zip(c.rates, grad) if r)
