"""A fault tree as a Boolean circuit, simplified and cut into independent modules.

The analysis does not build one diagram for the whole tree. It first turns the
(CCF-expanded) tree into a small integer-indexed circuit (:class:`Circuit`):

* house events become constants and are propagated (AND with false is false, an
  ``atleast`` with a true child needs one child fewer, ...); NAND and NOR become NOT over
  AND and OR; one-child AND/OR gates disappear; a NOT of a NOT is its argument;
* identical gates (same type, same children) become one gate;
* an AND (OR) child of an AND (OR) gate that has no other parent is merged into it
  ("coalescing", which preserves the depth-first order of the events).

Then it finds the **modules**: gates whose sub-tree shares no event or gate with the rest
of the tree. The detection is the linear-time algorithm of Dutuit and Rauzy ("A
linear-time algorithm to find modules of fault trees", IEEE Trans. Reliability 45(3),
1996): one depth-first walk stamps each node with the date of its first and last visit
and each gate with the date it was left; a gate is a module exactly when every node below
it was first visited after the gate was entered and last visited before it was left.
Among the children of an AND, OR or XOR gate, those that are modules or events used
nowhere else are grouped into one new gate of the same type, itself a module (the
"modular arguments" of the gate).

Each module is then analysed on its own: in its parent it is one pseudo-variable whose
probability is the module's probability; see :mod:`fmea.faulttree.analysis`.

Variable levels are handed out depth-first, each event at its first visit (children in
their given order, or shortest first with :func:`height_order`), with a module's
pseudo-variable placed just before the block of levels of its own events, which are
contiguous. So a module's sets of events can be substituted for its pseudo-variable
without reordering anything.

Every walk here is iterative (explicit stacks), so a chain of 100 000 gates is fine.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import cast

from fmea.faulttree.model import FaultTree
from fmea.faulttree.records import Record

# node operators of the circuit (gates are the operators >= AND)
EVENT, CONST, AND, OR, ATLEAST, XOR, NOT = range(7)
#: the two constant nodes
FALSE, TRUE = 0, 1
_GATE_OPS = {"and": AND, "or": OR, "atleast": ATLEAST, "xor": XOR, "not": NOT}


class Circuit(Record):
    """An integer-indexed Boolean DAG. Node i has operator ``op[i]``, children
    ``kids[i]`` and, for ATLEAST, threshold ``k[i]``; EVENT nodes name their basic event
    in ``event[i]``. Nodes 0 and 1 are the constants false and true."""

    _fields = ("op", "kids", "k", "event", "root")

    def __init__(self) -> None:
        self.op: list[int] = [CONST, CONST]
        self.kids: list[list[int]] = [[], []]
        self.k: list[int] = [0, 0]
        self.event: list[str | None] = [None, None]
        self.root = 0
        self._hash: dict[tuple, int] = {}

    def _new(self, op: int, kids: list[int], k: int = 0, event: str | None = None) -> int:
        self.op.append(op)
        self.kids.append(kids)
        self.k.append(k)
        self.event.append(event)
        return len(self.op) - 1

    def add_event(self, event_id: str) -> int:
        """A new EVENT node."""
        return self._new(EVENT, [], 0, event_id)

    def negate(self, x: int) -> int:
        """NOT x, simplified."""
        if x < 2:
            return 1 - x
        if self.op[x] == NOT:
            return self.kids[x][0]
        return self._hashed(NOT, [x], 0)

    def _hashed(self, op: int, kids: list[int], k: int) -> int:
        key = (op, k, tuple(kids) if op == ATLEAST else tuple(sorted(kids)))
        node = self._hash.get(key)
        if node is None:
            node = self._new(op, kids, k)
            self._hash[key] = node
        return node

    def gate(self, op: int, kids: list[int], k: int = 0) -> int:
        """A gate over circuit nodes, with constants propagated and trivial gates removed;
        may return an existing node."""
        if op == NOT:
            return self.negate(kids[0])
        if op in (AND, OR):
            absorbing, neutral = (FALSE, TRUE) if op == AND else (TRUE, FALSE)
            out: list[int] = []
            seen: set[int] = set()
            for c in kids:
                if c == absorbing:
                    return absorbing
                if c == neutral or c in seen:
                    continue
                seen.add(c)
                out.append(c)
            if not out:
                return neutral
            if len(out) == 1:
                return out[0]
            return self._hashed(op, out, 0)
        if op == XOR:
            parity = 0
            count: dict[int, int] = {}
            order: list[int] = []
            for c in kids:
                if c == TRUE:
                    parity ^= 1
                elif c != FALSE:
                    if c not in count:
                        order.append(c)
                    count[c] = count.get(c, 0) + 1
            out = [c for c in order if count[c] % 2 == 1]
            if not out:
                return TRUE if parity else FALSE
            r = out[0] if len(out) == 1 else self._hashed(XOR, out, 0)
            return self.negate(r) if parity else r
        # ATLEAST: true children lower k, false ones drop out
        need = k
        out = []
        for c in kids:
            if c == TRUE:
                need -= 1
            elif c != FALSE:
                out.append(c)
        if need <= 0:
            return TRUE
        if need > len(out):
            return FALSE
        if need == 1:
            return self.gate(OR, out)
        if need == len(out):
            return self.gate(AND, out)
        return self._hashed(ATLEAST, out, need)

    def is_gate(self, n: int) -> bool:
        return self.op[n] >= AND

    def reachable_postorder(self, root: int | None = None) -> list[int]:
        """Gates reachable from ``root`` (default the root), children before parents."""
        start = self.root if root is None else root
        if not self.is_gate(start):
            return []
        op, kids = self.op, self.kids
        seen = {start}
        order: list[int] = []
        stack = [(start, 0)]
        while stack:
            n, i = stack[-1]
            ks = kids[n]
            if i < len(ks):
                stack[-1] = (n, i + 1)
                c = ks[i]
                if c not in seen and op[c] >= AND:
                    seen.add(c)
                    stack.append((c, 0))
            else:
                stack.pop()
                order.append(n)
        return order

    def parent_counts(self) -> list[int]:
        """Number of distinct reachable parents of each node."""
        counts = [0] * len(self.op)
        for n in self.reachable_postorder():
            for c in self.kids[n]:
                counts[c] += 1
        return counts


def build_circuit(tree: FaultTree) -> Circuit:
    """The circuit of the nodes reachable from ``tree.top`` (a validated tree without CCF
    groups), simplified as the module docstring says, then coalesced."""
    g = tree._g
    c = Circuit()
    node_of: dict[str, int] = {}
    top = cast(str, tree.top)  # a validated tree has a top (validate() refuses one without)
    stack: list[tuple[str, bool]] = [(top, False)]
    while stack:
        n, expanded = stack.pop()
        if n in node_of:
            continue
        data = g.nodes[n]
        kind = data["kind"]
        if kind == "basic":
            node_of[n] = c.add_event(n)
            continue
        if kind == "house":
            node_of[n] = TRUE if data["state"] else FALSE
            continue
        children = data["children"]
        if not expanded:
            stack.append((n, True))
            stack.extend((ch, False) for ch in reversed(children) if ch not in node_of)
            continue
        kids = [node_of[ch] for ch in children]
        t = data["type"]
        if t == "nand":
            node_of[n] = c.negate(c.gate(AND, kids))
        elif t == "nor":
            node_of[n] = c.negate(c.gate(OR, kids))
        else:
            node_of[n] = c.gate(_GATE_OPS[t], kids, int(data.get("k") or 0))
    c.root = node_of[top]
    coalesce(c)
    return c


def coalesce(c: Circuit) -> None:
    """Merge every AND (OR) gate that has one parent, itself an AND (OR), into that parent,
    keeping the children's order (so the depth-first order of the events is unchanged)."""
    parents = c.parent_counts()
    op, kids = c.op, c.kids
    for n in reversed(c.reachable_postorder()):  # parents first
        t = op[n]
        if t not in (AND, OR):
            continue
        ks = kids[n]
        if not any(op[x] == t and parents[x] == 1 for x in ks):
            continue
        out: list[int] = []
        seen: set[int] = set()
        stack = list(reversed(ks))
        while stack:
            x = stack.pop()
            if op[x] == t and parents[x] == 1 and x != n:
                parents[x] = 0
                stack.extend(reversed(kids[x]))
                continue
            if x not in seen:
                seen.add(x)
                out.append(x)
        kids[n] = out
    c._hash.clear()  # merged gates are no longer canonical; nothing is added after this


def height_order(c: Circuit) -> dict[str, int]:
    """Rank of each event in a depth-first walk from the root that visits every gate's
    children shortest first (events, then gates by height, the given order among equals).
    The walk only orders the variables; the gates keep their children as given."""
    height = [0] * len(c.op)
    post = c.reachable_postorder()
    for n in post:
        height[n] = 1 + max(height[x] for x in c.kids[n])
    rank: dict[str, int] = {}
    event_id = cast("list[str]", c.event)  # read only at EVENT nodes, whose entry is their event id
    if c.op[c.root] == EVENT:
        return {event_id[c.root]: 0}
    seen = {c.root}
    stack = [c.root]
    while stack:
        n = stack.pop()
        if c.op[n] == EVENT:
            rank[event_id[n]] = len(rank)
            continue
        kids = sorted((x for x in c.kids[n] if x not in seen and x >= 2), key=height.__getitem__)
        seen.update(kids)
        stack.extend(reversed(kids))
    return rank


def find_modules(c: Circuit) -> list[bool]:
    """``is_module[n]`` for every node: True for the gates whose sub-tree shares nothing
    with the rest of the circuit (Dutuit–Rauzy visit dates, one iterative walk)."""
    n_nodes = len(c.op)
    first = [-1] * n_nodes
    last = [-1] * n_nodes
    left = [-1] * n_nodes
    is_module = [False] * n_nodes
    if not c.is_gate(c.root):
        return is_module
    op, kids = c.op, c.kids
    t = 1
    first[c.root] = last[c.root] = t
    post: list[int] = []
    stack = [(c.root, 0)]
    while stack:
        n, i = stack[-1]
        ks = kids[n]
        if i < len(ks):
            stack[-1] = (n, i + 1)
            x = ks[i]
            t += 1
            if first[x] < 0:
                first[x] = last[x] = t
                if op[x] >= AND:
                    stack.append((x, 0))
            else:
                last[x] = t
        else:
            t += 1
            left[n] = t
            stack.pop()
            post.append(n)
    low = [0] * n_nodes
    high = [0] * n_nodes
    for n in post:
        lo_ = hi_ = None
        for x in kids[n]:
            a, b = first[x], last[x]
            if op[x] >= AND:
                a = min(a, low[x])
                b = max(b, high[x])
            lo_ = a if lo_ is None or a < lo_ else lo_
            hi_ = b if hi_ is None or b > hi_ else hi_
        low[n], high[n] = lo_, hi_  # type: ignore[assignment]  # set: a gate has at least one child
        is_module[n] = first[n] < lo_ and hi_ < left[n]  # type: ignore[operator]  # set, as on the line above
    return is_module


def group_modular_args(c: Circuit, is_module: list[bool]) -> int:
    """Regroup, under each AND, OR and XOR gate, the children that are modules or events
    used only there into one new gate of the same type (a module); returns how many new
    gates were made."""
    parents = c.parent_counts()
    made = 0
    for n in c.reachable_postorder():
        t = c.op[n]
        if t not in (AND, OR, XOR):
            continue
        ks = c.kids[n]
        if len(ks) < 3:
            continue
        modular = [x for x in ks if parents[x] == 1 and (c.op[x] == EVENT or is_module[x])]
        if len(modular) < 2 or len(modular) == len(ks):
            continue
        group = set(modular)
        new = c._new(t, modular)
        is_module.append(True)
        # the new gate takes the place of the first grouped child: event order unchanged
        out: list[int] = []
        for x in ks:
            if x not in group:
                out.append(x)
            elif x == modular[0]:
                out.append(new)
        c.kids[n] = out
        made += 1
    return made


class Module(Record):
    """One module: the circuit node it is rooted at, its own variables (circuit nodes: its
    events outside sub-modules and its sub-modules' gates) and their levels, in order, its
    pseudo-variable level in the parent (None for the top), its parent's index and its gates,
    children first (its root last)."""

    _fields = ("node", "vars", "levels", "level", "parent", "gates")

    def __init__(
        self,
        node: int,
        vars: list[int],
        levels: list[int],
        level: int | None,
        parent: int | None,
        gates: list[int] | None = None,
    ) -> None:
        self.node = node
        self.vars = vars
        self.levels = levels
        self.level = level
        self.parent = parent
        self.gates: list[int] = [] if gates is None else gates


class ModulePlan(Record):
    """The modules of a circuit, children before parents (the top is last), and the level
    of every event and pseudo-variable: ``level_of`` maps a circuit node (event or module
    gate) to its level, ``level_event`` is the event id of each level (None for
    pseudo-variables), ``level_module`` the module index of each pseudo-variable level;
    ``grouped`` counts the gates made by grouping modular arguments."""

    _fields = ("circuit", "modules", "level_of", "nlevels", "level_event", "level_module", "grouped")

    def __init__(
        self,
        circuit: Circuit,
        modules: list[Module],
        level_of: dict[int, int],
        nlevels: int,
        level_event: list[str | None],
        level_module: list[int | None],
        grouped: int = 0,
    ) -> None:
        self.circuit = circuit
        self.modules = modules
        self.level_of = level_of
        self.nlevels = nlevels
        self.level_event = level_event
        self.level_module = level_module
        self.grouped = grouped


def plan_modules(c: Circuit, use_modules: bool = True, order_key: Callable[[str], float] | None = None) -> ModulePlan:
    """Find the modules (when ``use_modules``) and hand out the levels.

    Without ``order_key`` the levels follow the depth-first first visit of the circuit;
    with it, each module's own variables are sorted by ``order_key(event id)`` (a
    sub-module by the smallest key among its events), keeping each module's block whole.
    """
    is_module = [False] * len(c.op)
    grouped = 0
    if use_modules:
        is_module = find_modules(c)
        grouped = group_modular_args(c, is_module)
    is_module[c.root] = c.is_gate(c.root)
    op, kids = c.op, c.kids

    # local walk of each module, from the root down: its gates (children first) and its
    # own variables (events and sub-module gates) in depth-first first-visit order
    module_of: dict[int, int] = {}
    raw: list[tuple[int, list[int], list[int], int | None]] = []  # node, vars, gates, parent
    work: list[tuple[int, int | None]] = [(c.root, None)]  # module node, index of its parent in raw
    while work:
        m, parent = work.pop()
        idx = len(raw)
        module_of[m] = idx
        local_vars: list[int] = []
        gates: list[int] = []
        if op[m] == EVENT:
            local_vars.append(m)
        elif op[m] >= AND:
            seen = {m}
            stack = [(m, 0)]
            while stack:
                n, i = stack[-1]
                ks = kids[n]
                if i < len(ks):
                    stack[-1] = (n, i + 1)
                    x = ks[i]
                    if x in seen or x < 2:
                        continue
                    seen.add(x)
                    if op[x] == EVENT:
                        local_vars.append(x)
                    elif is_module[x]:
                        local_vars.append(x)
                        work.append((x, idx))
                    else:
                        stack.append((x, 0))
                else:
                    stack.pop()
                    gates.append(n)
        raw.append((m, local_vars, gates, parent))

    if order_key is not None:
        # smallest key of each module's events, children before parents
        best: list[float] = [0.0] * len(raw)
        event_id = cast("list[str]", c.event)  # read only at EVENT nodes, whose entry is their event id
        for idx in range(len(raw) - 1, -1, -1):
            m, local_vars, _, _ = raw[idx]
            keys = [order_key(event_id[x]) if op[x] == EVENT else best[module_of[x]] for x in local_vars]
            best[idx] = min(keys) if keys else 0.0
            order = sorted(range(len(local_vars)), key=keys.__getitem__)
            raw[idx] = (m, [local_vars[i] for i in order], raw[idx][2], raw[idx][3])

    # levels: nested, a pseudo-variable just before its module's block
    level_of: dict[int, int] = {}
    level_event: list[str | None] = []
    level_module: list[int | None] = []
    stack2 = [(0, 0)]  # (raw index, position in its variables)
    while stack2:
        idx, pos = stack2[-1]
        local_vars = raw[idx][1]
        if pos == len(local_vars):
            stack2.pop()
            continue
        stack2[-1] = (idx, pos + 1)
        x = local_vars[pos]
        level_of[x] = len(level_event)
        if op[x] == EVENT:
            level_event.append(c.event[x])
            level_module.append(None)
        else:
            level_event.append(None)
            level_module.append(module_of[x])
            stack2.append((module_of[x], 0))

    # children-first order of the modules: reverse of the discovery order
    n_raw = len(raw)
    modules = []
    for idx in range(n_raw - 1, -1, -1):
        m, local_vars, gates, parent = raw[idx]
        modules.append(
            Module(
                m,
                local_vars,
                [level_of[x] for x in local_vars],
                None if parent is None else level_of[m],
                None if parent is None else n_raw - 1 - parent,
                gates,
            )
        )
    level_module = [None if i is None else n_raw - 1 - i for i in level_module]
    return ModulePlan(c, modules, level_of, len(level_event), level_event, level_module, grouped)
