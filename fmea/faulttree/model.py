"""The fault-tree data model: basic, house and CCF events, gates, and their validation.

A :class:`FaultTree` holds a directed graph whose edges run from a gate to each of its children
(``ft.graph``, a :class:`networkx.DiGraph`; inside the package a lighter graph with the same
layout, :mod:`fmea.faulttree.digraph`, so that reading and analysing a tree never imports
networkx). Node ids are stable strings; a node may have several parents
(the tree is a DAG: events and gates can be shared between branches). Node attributes:

* ``kind``: ``"basic"``, ``"house"`` or ``"gate"``;
* basic events: ``probability`` (dimensionless, in [0, 1]), ``rate_per_h`` (failures per
  hour, or ``None``), ``label`` and any extra attributes given by the caller;
* house events: ``state`` (bool), ``label``;
* gates: ``type`` (one of :data:`GATE_TYPES`), ``children`` (ordered list), ``k`` for
  ``atleast``, ``label``.

``location`` (optional, e.g. ``model.xml:12``) is where a node was defined; validation
errors name it so that a user can find the faulty line.
"""

from __future__ import annotations

import copy as _copy
import math
from collections.abc import Iterable
from typing import Any

from fmea.errors import FaultTreeError
from fmea.faulttree.digraph import DiGraph, descendants, to_networkx
from fmea.faulttree.records import Record

#: Gate kinds. ``xor`` with more than two children is true when an odd number of children
#: are true; ``nand`` = NOT AND, ``nor`` = NOT OR; ``atleast`` needs ``k``.
GATE_TYPES = ("and", "or", "atleast", "not", "xor", "nand", "nor")
#: Gate kinds that make a tree non-coherent.
NON_COHERENT_TYPES = frozenset({"not", "xor", "nand", "nor"})
#: CCF parametric models.
CCF_MODELS = ("beta-factor", "MGL", "alpha-factor")


class CcfGroup(Record):
    """A common-cause failure group.

    ``probability`` is the total failure probability Q of each member (dimensionless) and
    ``rate_per_h`` its total failure rate (per hour); ``None`` means "take it from the
    members", which must then all have the same value. ``factors`` are, by model:
    beta-factor ``[β]``; MGL ``[β, γ, δ, ...]`` (m - 1 factors for m members);
    alpha-factor ``[α1, ..., αm]``.
    """

    _fields = ("id", "members", "model", "factors", "probability", "rate_per_h", "label", "location", "attrs")

    def __init__(
        self,
        id: str,
        members: list[str],
        model: str,
        factors: list[float],
        probability: float | None = None,
        rate_per_h: float | None = None,
        label: str = "",
        location: str | None = None,
        attrs: dict[str, Any] | None = None,
    ) -> None:
        self.id = id
        self.members = members
        self.model = model
        self.factors = factors
        self.probability = probability
        self.rate_per_h = rate_per_h
        self.label = label
        self.location = location
        self.attrs: dict[str, Any] = {} if attrs is None else attrs


def expected_factor_count(model: str, n_members: int) -> int:
    """How many factors a CCF model takes for a group of ``n_members``."""
    if model == "beta-factor":
        return 1
    if model == "MGL":
        return n_members - 1
    if model == "alpha-factor":
        return n_members
    raise ValueError(model)


def _check_probability(value: Any, where: str, what: str = "probability") -> float:
    try:
        p = float(value)
    except (TypeError, ValueError):
        raise FaultTreeError(where, f"{what} must be a number in [0, 1], got {value!r}") from None
    if not (0.0 <= p <= 1.0) or math.isnan(p):
        raise FaultTreeError(where, f"{what} must be in [0, 1], got {p!r}")
    return p


def _check_rate(value: Any, where: str) -> float | None:
    if value is None:
        return None
    try:
        r = float(value)
    except (TypeError, ValueError):
        raise FaultTreeError(where, f"rate_per_h must be a number >= 0, got {value!r}") from None
    if not (r >= 0.0) or math.isinf(r):
        raise FaultTreeError(where, f"rate_per_h must be a finite number >= 0 per hour, got {r!r}")
    return r


class _Store:
    """The graph of one or more trees. ``copy()`` shares it (copy on write); ``version`` is
    bumped by every change or public access to the graph, and keys what is cached here:
    the structural validation and the id lists of each kind."""

    __slots__ = ("graph", "sharers", "version", "valid_at", "ids", "ids_at")

    def __init__(self, graph: Any) -> None:
        self.graph = graph
        self.sharers = 1
        self.version = 0
        self.valid_at = -1
        self.ids: dict[str, list[str]] = {}
        self.ids_at = -1


def find_cycle(g: Any) -> list[str] | None:
    """A cycle of the graph as a list of node ids (first = last), or None: an iterative
    depth-first walk, linear in the size of the graph."""
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    succ = g._succ
    for start in g:
        if start in state:
            continue
        state[start] = 1
        path = [start]
        stack = [iter(succ[start])]
        while stack:
            for nxt in stack[-1]:
                st = state.get(nxt)
                if st == 1:
                    return [*path[path.index(nxt) :], nxt]
                if st is None:
                    state[nxt] = 1
                    path.append(nxt)
                    stack.append(iter(succ[nxt]))
                    break
            else:
                state[path.pop()] = 2
                stack.pop()
    return None


class FaultTree:
    """A fault tree: events and gates in a DAG, one top event, optional CCF groups."""

    def __init__(self, name: str = "") -> None:
        self.name = name
        self._store = _Store(DiGraph())
        self.ccf_groups: dict[str, CcfGroup] = {}
        self._top: str | None = None
        self._version = 0  # bumped on every change (O(1)); analysis caches key on it
        self._cache: dict[str, Any] = {}

    # ------------------------------------------------------------------ graph
    @property
    def graph(self) -> Any:
        """The tree's graph as a :class:`networkx.DiGraph`, to read or edit. Copies made by
        :meth:`copy` share one graph until one of them changes it or asks for it here; then
        that tree gets its own. Asking for it also drops the cached analysis results (the
        caller may edit it); after editing a graph kept from an earlier access, call
        :meth:`touch`. (The first access imports networkx.)"""
        g = self._edit()
        if type(g) is DiGraph:
            g = self._store.graph = to_networkx(g)
        return g

    @graph.setter
    def graph(self, value: Any) -> None:
        self._store = _Store(value)
        self._touch()

    def _edit(self) -> Any:
        """The graph for editing inside the package (this tree's own, caches dropped), without
        turning it into a networkx graph."""
        self._own()
        self._touch()
        return self._store.graph

    @property
    def _g(self) -> Any:
        """The graph for reading inside the package (no copy, caches kept): never edit it."""
        return self._store.graph

    def _own(self) -> None:
        """Give this tree a private graph if it shares one (before any change)."""
        st = self._store
        if st.sharers > 1:
            st.sharers -= 1
            self._store = _Store(_copy.deepcopy(st.graph))

    # ------------------------------------------------------------------ building
    def _where(self, node_id: str, location: str | None = None) -> str:
        if location:
            return location
        g = self._store.graph
        if node_id in g and g.nodes[node_id].get("location"):
            return str(g.nodes[node_id]["location"])
        return f"fault tree {self.name!r}: {node_id}" if self.name else str(node_id)

    def _touch(self, graph: bool = True) -> None:
        self._version += 1
        self._cache.clear()
        if graph:
            self._store.version += 1

    def touch(self) -> None:
        """Say that ``self.graph`` was edited directly (not through this class): the cached
        analysis results (compiled diagrams, cut sets, importance) are dropped. Changes
        made through the methods of this class do this themselves."""
        self._touch()

    def _define(self, node_id: str, attrs: dict[str, Any], location: str | None) -> None:
        if not isinstance(node_id, str) or not node_id:
            raise FaultTreeError(self._where(str(node_id), location), "a node id must be a non-empty string")
        g = self._store.graph
        if node_id in g and "kind" in g.nodes[node_id]:
            raise FaultTreeError(self._where(node_id, location), f"{node_id!r} is already defined")
        if node_id in self.ccf_groups:
            raise FaultTreeError(self._where(node_id, location), f"{node_id!r} is already a CCF group id")
        if location:
            attrs["location"] = location
        self._own()
        self._store.graph.add_node(node_id, **attrs)
        self._touch()

    def add_basic_event(
        self,
        event_id: str,
        probability: float,
        rate_per_h: float | None = None,
        label: str = "",
        *,
        location: str | None = None,
        **attrs: Any,
    ) -> None:
        """Add a basic event of failure ``probability`` (dimensionless, [0, 1]) and
        optional failure rate ``rate_per_h`` (per hour). Extra ``attrs`` stay on the node."""
        where = self._where(event_id, location)
        p = _check_probability(probability, where)
        r = _check_rate(rate_per_h, where)
        self._define(event_id, {**attrs, "kind": "basic", "probability": p, "rate_per_h": r, "label": label}, location)

    def add_house_event(
        self, event_id: str, state: bool, label: str = "", *, location: str | None = None, **attrs: Any
    ) -> None:
        """Add a house event: a constant, ``state=True`` (occurs) or ``False``."""
        if not isinstance(state, bool):
            raise FaultTreeError(
                self._where(event_id, location), f"house event state must be true or false, got {state!r}"
            )
        self._define(event_id, {**attrs, "kind": "house", "state": state, "label": label}, location)

    def add_gate(
        self,
        gate_id: str,
        type: str,
        children: Iterable[str],
        label: str = "",
        *,
        k: int | None = None,
        location: str | None = None,
        **attrs: Any,
    ) -> None:
        """Add a gate of ``type`` (see :data:`GATE_TYPES`) over ``children`` (ids, which may
        be defined later). ``atleast`` needs ``k`` (1 <= k <= number of children)."""
        where = self._where(gate_id, location)
        kind = str(type).lower()
        if kind not in GATE_TYPES:
            raise FaultTreeError(where, f"gate type must be one of {', '.join(GATE_TYPES)}, got {type!r}")
        kids = list(children)
        if len(set(kids)) != len(kids):
            raise FaultTreeError(where, f"gate {gate_id!r} lists a child twice: {kids}")
        if gate_id in kids:
            raise FaultTreeError(where, f"gate {gate_id!r} is its own child (a cycle)")
        if kind == "atleast":
            if k is None or isinstance(k, bool) or int(k) != k:
                raise FaultTreeError(where, f"atleast gate {gate_id!r} needs an integer k")
            k = int(k)
        elif k is not None:
            raise FaultTreeError(where, f"k is only for atleast gates, not {kind}")
        node_attrs = {**attrs, "kind": "gate", "type": kind, "children": kids, "label": label}
        if kind == "atleast":
            node_attrs["k"] = k
        self._check_arity(gate_id, kind, kids, k, where)
        self._define(gate_id, node_attrs, location)
        g = self._store.graph
        for child in kids:
            g.add_edge(gate_id, child)

    @staticmethod
    def _check_arity(gate_id: str, kind: str, kids: list[str], k: int | None, where: str) -> None:
        n = len(kids)
        if kind == "not" and n != 1:
            raise FaultTreeError(where, f"not gate {gate_id!r} needs exactly one child, got {n}")
        if kind == "xor" and n < 2:
            raise FaultTreeError(where, f"xor gate {gate_id!r} needs at least two children, got {n}")
        if kind in ("and", "or", "nand", "nor") and n < 1:
            raise FaultTreeError(where, f"{kind} gate {gate_id!r} needs at least one child")
        if kind == "atleast" and not (k is not None and 1 <= k <= n):
            raise FaultTreeError(
                where, f"atleast gate {gate_id!r} needs 1 <= k <= {n} (its number of children), got k={k}"
            )

    def add_ccf_group(
        self,
        group_id: str,
        members: Iterable[str],
        model: str,
        factors: Iterable[float],
        probability: float | None = None,
        rate_per_h: float | None = None,
        label: str = "",
        *,
        location: str | None = None,
        **attrs: Any,
    ) -> None:
        """Declare a common-cause failure group over existing (or later-defined) basic
        events. ``model``: beta-factor, MGL or alpha-factor; see :class:`CcfGroup`.
        ``probability`` / ``rate_per_h``, when given, are each member's total Q (and λ per
        hour) and replace the members' own values in the expansion; when omitted, the
        members' own values are used and must be equal across the group."""
        where = location or (
            f"fault tree {self.name!r}: CCF group {group_id}" if self.name else f"CCF group {group_id}"
        )
        g = self._store.graph
        if group_id in self.ccf_groups or (group_id in g and "kind" in g.nodes[group_id]):
            raise FaultTreeError(where, f"{group_id!r} is already defined")
        if model not in CCF_MODELS:
            raise FaultTreeError(where, f"CCF model must be one of {', '.join(CCF_MODELS)}, got {model!r}")
        prob = None if probability is None else _check_probability(probability, where)
        rate = _check_rate(rate_per_h, where)
        group = CcfGroup(
            group_id, list(members), model, [float(f) for f in factors], prob, rate, label, location, dict(attrs)
        )
        self._check_group_shape(group, where)
        self.ccf_groups[group_id] = group
        self._touch(graph=False)

    @staticmethod
    def _check_group_shape(group: CcfGroup, where: str) -> None:
        m = len(group.members)
        if m < 2:
            raise FaultTreeError(where, f"CCF group {group.id!r} needs at least two members, got {m}")
        if len(set(group.members)) != m:
            raise FaultTreeError(where, f"CCF group {group.id!r} lists a member twice")
        want = expected_factor_count(group.model, m)
        if len(group.factors) != want:
            raise FaultTreeError(
                where,
                f"CCF group {group.id!r} ({group.model}, {m} members) needs {want} factor(s), got {len(group.factors)}",
            )
        for f in group.factors:
            _check_probability(f, where, "a CCF factor")
        if group.model == "alpha-factor" and sum(group.factors) <= 0:
            raise FaultTreeError(where, f"CCF group {group.id!r}: alpha factors must not all be zero")

    # ------------------------------------------------------------------ access
    @property
    def top(self) -> str | None:
        """The top event id (a gate or an event)."""
        return self._top

    @top.setter
    def top(self, node_id: str) -> None:
        g = self._store.graph
        if node_id not in g or "kind" not in g.nodes[node_id]:
            raise FaultTreeError(self._where(str(node_id)), f"top event {node_id!r} is not a defined gate or event")
        self._top = node_id
        self._touch(graph=False)

    def _ids_cached(self, kind: str) -> list[str]:
        st = self._store
        if st.ids_at != st.version:
            st.ids = {}
            st.ids_at = st.version
        ids = st.ids.get(kind)
        if ids is None:
            ids = st.ids[kind] = [n for n, d in st.graph.nodes(data=True) if d.get("kind") == kind]
        return ids

    def _ids(self, kind: str) -> list[str]:
        return list(self._ids_cached(kind))

    def count(self, kind: str) -> int:
        """How many nodes of ``kind`` (``"basic"``, ``"house"``, ``"gate"``) the graph holds
        (cached: O(1) for the many trees of a model that share one graph)."""
        return len(self._ids_cached(kind))

    @property
    def basic_events(self) -> list[str]:
        """Ids of the basic events, in insertion order."""
        return self._ids("basic")

    @property
    def house_events(self) -> list[str]:
        """Ids of the house events, in insertion order."""
        return self._ids("house")

    @property
    def gates(self) -> list[str]:
        """Ids of the gates, in insertion order."""
        return self._ids("gate")

    def children(self, gate_id: str) -> list[str]:
        """The children of a gate, in the order given."""
        node = self._store.graph.nodes.get(gate_id)
        if not node or node.get("kind") != "gate":
            raise FaultTreeError(self._where(gate_id), f"{gate_id!r} is not a gate")
        return list(node["children"])

    @property
    def nodes(self) -> Any:
        """The nodes and their attributes, to read (``tree.nodes[id]["probability"]``, ``id in
        tree.nodes``): unlike :attr:`graph` it keeps the cached results. Never edit through it."""
        return self._store.graph.nodes

    def node(self, node_id: str) -> dict[str, Any]:
        """A copy of the attributes of a node."""
        g = self._store.graph
        if node_id not in g:
            raise FaultTreeError(self._where(node_id), f"{node_id!r} is not in the tree")
        return dict(g.nodes[node_id])

    def kind(self, node_id: str) -> str | None:
        """``"basic"``, ``"house"``, ``"gate"`` or ``None`` for a referenced but undefined id."""
        node = self._store.graph.nodes.get(node_id)
        return None if node is None else node.get("kind")

    def copy(self, name: str | None = None) -> FaultTree:
        """An independent copy (the graph is shared until either tree changes it or asks
        for ``graph``, so a copy costs O(1): a model with 10 000 top events is 10 000
        copies)."""
        new = FaultTree(self.name if name is None else name)
        new._store = self._store
        self._store.sharers += 1
        new.ccf_groups = _copy.deepcopy(self.ccf_groups)
        new._top = self._top
        return new

    def reachable_copy(self) -> FaultTree:
        """An independent copy holding only the nodes reachable from the top and the CCF
        groups' members (O(size of that part))."""
        g = self._store.graph
        keep = self.reachable()
        for group in self.ccf_groups.values():
            keep.update(m for m in group.members if m in g)
        sub = DiGraph()
        sub.add_nodes_from((n, _copy.deepcopy(g.nodes[n])) for n in g if n in keep)
        sub.add_edges_from((u, v) for u in sub for v in g._succ[u])
        new = FaultTree(self.name)
        new._store = _Store(sub)
        new.ccf_groups = _copy.deepcopy(self.ccf_groups)
        new._top = self._top
        return new

    @property
    def is_coherent(self) -> bool:
        """False if any gate reachable from the top is not, xor, nand or nor."""
        nodes = self.reachable()
        g = self._store.graph
        return not any(g.nodes[n].get("type") in NON_COHERENT_TYPES for n in nodes)

    def reachable(self) -> set[str]:
        """Ids of the nodes reachable from the top (the top included)."""
        if self._top is None:
            return set()
        return {self._top} | descendants(self._store.graph, self._top)

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        """Check the tree; raise :class:`fmea.errors.FaultTreeError` naming the first
        problem found: no or undefined top, an undefined child, a cycle, a probability
        outside [0, 1], a bad gate arity or k, a bad CCF group."""
        if self._top is None:
            raise FaultTreeError(self._where("top"), "no top event is set")
        st = self._store
        g = st.graph
        if st.valid_at != st.version:  # the graph itself, once per version (shared by copies)
            self._validate_graph(g)
            st.valid_at = st.version
        self._validate_groups(g)

    def _validate_graph(self, g: Any) -> None:
        for node_id, data in g.nodes(data=True):
            kind = data.get("kind")
            if kind is None:
                parents = sorted(g.predecessors(node_id))
                where = self._where(parents[0]) if parents else self._where(node_id)
                raise FaultTreeError(
                    where,
                    f"{node_id!r} (child of {', '.join(map(repr, parents))}) is not defined as a gate, basic or house event",
                )
            if kind == "basic":  # the location string is made only for an error
                p = data.get("probability")
                if not (type(p) is float and 0.0 <= p <= 1.0):
                    _check_probability(p, self._where(node_id))
                r = data.get("rate_per_h")
                if not (r is None or (type(r) is float and 0.0 <= r < math.inf)):
                    _check_rate(r, self._where(node_id))
            elif kind == "gate":
                t, kids = data["type"], data["children"]
                n = len(kids)
                ok = (
                    (n >= 1 and t in ("and", "or", "nand", "nor"))
                    or (t == "not" and n == 1)
                    or (t == "xor" and n >= 2)
                    or (t == "atleast" and type(data.get("k")) is int and 1 <= data["k"] <= n)
                )
                if not ok:
                    self._check_arity(node_id, t, kids, data.get("k"), self._where(node_id))
        cycle = find_cycle(g)
        if cycle:
            path = " -> ".join(cycle)
            raise FaultTreeError(self._where(cycle[0]), f"the gates form a cycle: {path}")

    def _validate_groups(self, g: Any) -> None:
        seen: dict[str, str] = {}
        for group in self.ccf_groups.values():
            where = group.location or f"CCF group {group.id}"
            self._check_group_shape(group, where)
            values: list[float] = []
            rates: list[float | None] = []
            for member in group.members:
                if g.nodes.get(member, {}).get("kind") != "basic":
                    raise FaultTreeError(
                        where, f"CCF group {group.id!r}: member {member!r} is not a basic event of the tree"
                    )
                if member in seen:
                    raise FaultTreeError(
                        where, f"basic event {member!r} is in two CCF groups: {seen[member]!r} and {group.id!r}"
                    )
                seen[member] = group.id
                values.append(g.nodes[member]["probability"])
                rates.append(g.nodes[member].get("rate_per_h"))
            if group.probability is None and len(set(values)) > 1:
                raise FaultTreeError(
                    where, f"CCF group {group.id!r} has no probability and its members' probabilities differ: {values}"
                )
            if group.rate_per_h is None and len(set(rates)) > 1:
                raise FaultTreeError(
                    where, f"CCF group {group.id!r} has no rate_per_h and its members' rates differ: {rates}"
                )

    def __repr__(self) -> str:
        return (
            f"FaultTree({self.name!r}, top={self._top!r}, gates={len(self.gates)}, "
            f"basic_events={len(self.basic_events)}, ccf_groups={len(self.ccf_groups)})"
        )


class MefModel(Record):
    """What a set of MEF files defines: one fault tree per top event."""

    _fields = ("name", "trees")

    def __init__(self, name: str, trees: list[FaultTree] | None = None) -> None:
        self.name = name
        self.trees: list[FaultTree] = [] if trees is None else trees

    @property
    def tree(self) -> FaultTree:
        """The fault tree, when the model has exactly one top event."""
        if len(self.trees) != 1:
            raise FaultTreeError(
                self.name,
                f"the model has {len(self.trees)} top events ({', '.join(str(t.top) for t in self.trees)}); pick one",
            )
        return self.trees[0]
