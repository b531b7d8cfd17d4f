"""Reduced ordered binary decision diagrams (ROBDD) and zero-suppressed ones (ZBDD).

A small, self-contained engine tuned for fault trees (see :mod:`fmea.faulttree.analysis`
for why it is used rather than the ``dd`` package). Nodes are integers into parallel lists
``var``, ``lo``, ``hi``; ids 0 and 1 are the terminals. Variables are levels 0..n-1 (the
order is fixed when the diagram is built). A unique table makes every function have exactly
one node (canonicity); ``apply`` results are memoised per operation.

Every node is created after its two children, so a node id is always larger than the ids
of the nodes below it: sorting reachable nodes by id gives a children-first order, which
the evaluation passes use instead of recursion.

No operation recurses in Python: every one runs on explicit stacks, so the depth of a
diagram (the number of variables on a path, 100 000 for an OR of 100 000 events) is
limited by memory only, never by the interpreter's recursion limit.

The ZBDD encodes families of sets (minimal cut sets): ``hi`` is the sub-family of sets
containing the variable (the variable removed), ``lo`` those without it; 0 is the empty
family and 1 the family holding only the empty set.
"""

from __future__ import annotations

from array import array
from collections.abc import Callable, Iterator, Sequence
from typing import Any, overload

from fmea.errors import FaultTreeError

#: Default size limit of one diagram manager (nodes). At roughly 250 bytes a node with its
#: tables this is about 2.5 GB; past it analysis stops with :class:`BddSizeError`.
DEFAULT_MAX_NODES = 10_000_000
#: Apply memo tables are emptied when they hold more entries than this (memory bound).
MAX_MEMO = 2_000_000
#: Diagrams of at least this many nodes are walked and evaluated with numpy, level by level
#: (when they have at most NUMPY_MAX_LEVELS levels: one numpy step per level).
NUMPY_NODES = 20_000
NUMPY_MAX_LEVELS = 5_000


class BddSizeError(FaultTreeError):
    """A decision diagram grew past the node limit of its manager."""

    def __init__(self, location: str, message: str, nodes: int = 0) -> None:
        super().__init__(location, message)
        self.nodes = nodes


def _key_shift(max_nodes: int) -> int:
    """Bits of one node id in a pair key (node ids never exceed ``max_nodes`` + 1)."""
    return max(24, (max_nodes + 2).bit_length())


def _size_error(limit: int) -> BddSizeError:
    return BddSizeError(
        "",
        f"the decision diagram grew past {limit:,} nodes (the size limit); "
        "the model is too large for exact analysis in memory",
        limit,
    )


def int_array(xs: Sequence[int]) -> Any:
    """A sequence of ints as an int64 numpy array (a list through ``array('q')``, ten
    times faster than ``np.asarray`` on a list)."""
    import numpy as np

    if isinstance(xs, list):
        return np.frombuffer(array("q", xs), dtype=np.int64)
    return np.asarray(xs, dtype=np.int64)


class HandOver(Exception):
    """A BDD reached the size set by ``hand_over_at``: the operation is to be done again by the
    compiled manager (the nodes made so far stay valid)."""


@overload
def reachable_nodes(lo: list[int], hi: list[int], roots: Sequence[int], limit: None = None) -> list[int]: ...
@overload
def reachable_nodes(lo: list[int], hi: list[int], roots: Sequence[int], limit: int) -> list[int] | None: ...
def reachable_nodes(lo: list[int], hi: list[int], roots: Sequence[int], limit: int | None = None) -> list[int] | None:
    """Internal nodes (ids >= 2) reachable from ``roots``, children first (ascending id);
    None if there are more than ``limit``."""
    seen: set[int] = set()
    stack = [r for r in roots if r >= 2]
    add = seen.add
    while stack:
        if limit is not None and len(seen) > limit:
            return None
        n = stack.pop()
        if n in seen:
            continue
        add(n)
        a = lo[n]
        b = hi[n]
        if a >= 2 and a not in seen:
            stack.append(a)
        if b >= 2 and b not in seen:
            stack.append(b)
    return sorted(seen)


def _reachable_numpy(lo: Any, hi: Any, root: int) -> list[int]:
    """Nodes reachable from ``root`` (ascending id) by waves with numpy, one wave per
    level at most: for large diagrams with few levels. ``lo`` and ``hi`` are int64 arrays."""
    import numpy as np

    seen = np.zeros(len(lo), dtype=bool)
    seen[root] = True
    frontier = np.array([root], dtype=np.int64)
    while frontier.size:
        nxt = np.concatenate((lo[frontier], hi[frontier]))
        nxt = nxt[(nxt >= 2) & ~seen[nxt]]
        nxt = np.unique(nxt)
        seen[nxt] = True
        frontier = nxt
    return np.flatnonzero(seen).tolist()


def _term_and(bdd: BDD, a: int, b: int) -> int:
    if a == 0 or b == 0:
        return 0
    if a == 1:
        return b
    if b == 1 or a == b:
        return a
    return -1


def _term_or(bdd: BDD, a: int, b: int) -> int:
    if a == 1 or b == 1:
        return 1
    if a == 0:
        return b
    if b == 0 or a == b:
        return a
    return -1


def _term_xor(bdd: BDD, a: int, b: int) -> int:
    if a == b:
        return 0
    if a == 0:
        return b
    if b == 0:
        return a
    if a == 1:
        return bdd.NOT(b)
    if b == 1:
        return bdd.NOT(a)
    return -1


_TERMINAL = (_term_and, _term_or, _term_xor)


class Combinators:
    """The gate combinators over a manager's ``mk``, ``AND``, ``OR``, ``XOR`` and its
    ``var``, ``lo``, ``hi`` (shared by :class:`BDD` and the compiled
    :class:`fmea.faulttree.bdd_fast.FastBdd`)."""

    var: Any
    lo: Any
    hi: Any
    mk: Callable[[int, int, int], int]
    variable: Callable[[int], int]
    NOT: Callable[[int], int]
    memo_size: Callable[[], int]
    clear_caches: Callable[[], None]
    #: f AND g (op 0), f OR g (op 1), f XOR g (op 2)
    _apply: Callable[[int, int, int], int]

    def AND(self, f: int, g: int) -> int:
        """f AND g."""
        return self._apply(0, f, g)

    def OR(self, f: int, g: int) -> int:
        """f OR g."""
        return self._apply(1, f, g)

    def XOR(self, f: int, g: int) -> int:
        """f XOR g."""
        return self._apply(2, f, g)

    def _literal_chain(self, fs: list[int], conj: bool) -> list[int]:
        """Replace the plain variables among ``fs`` by one chain node built directly (an
        AND or OR of n variables is n nodes; folding them pairwise would copy chains
        n log n times)."""
        var, lo, hi = self.var, self.lo, self.hi
        lits = sorted({var[f] for f in fs if f >= 2 and lo[f] == 0 and hi[f] == 1})
        if len(lits) < 2:
            return fs
        rest = [f for f in fs if not (f >= 2 and lo[f] == 0 and hi[f] == 1)]
        r = 1 if conj else 0
        for v in reversed(lits):
            r = self.mk(v, 0, r) if conj else self.mk(v, r, 1)
        return [r, *rest]

    def and_all(self, fs: Sequence[int]) -> int:
        """Conjunction of several functions (balanced, to keep intermediates small)."""
        return self._fold(self._literal_chain(list(fs), True), self.AND, 1)

    def or_all(self, fs: Sequence[int]) -> int:
        """Disjunction of several functions (balanced)."""
        return self._fold(self._literal_chain(list(fs), False), self.OR, 0)

    def xor_all(self, fs: Sequence[int]) -> int:
        """Parity of several functions (balanced)."""
        return self._fold(list(fs), self.XOR, 0)

    @staticmethod
    def _fold(fs: list[int], op: Callable[[int, int], int], unit: int) -> int:
        if not fs:
            return unit
        while len(fs) > 1:
            fs = [op(fs[i], fs[i + 1]) if i + 1 < len(fs) else fs[i] for i in range(0, len(fs), 2)]
        return fs[0]

    def atleast(self, k: int, fs: Sequence[int]) -> int:
        """True when at least ``k`` of ``fs`` are true: T(i, k) = f_i·T(i+1, k-1) + ¬f_i·T(i+1, k),
        built as OR(AND(f_i, T(i+1, k-1)), T(i+1, k)) with a table over (i, k)."""
        n = len(fs)
        # row[j] = T(i, j) for the current i, j = 0..k
        row = [1] + [0] * k  # i = n: T(n, 0) = 1, T(n, j>0) = 0
        for i in range(n - 1, -1, -1):
            new = [1] * (k + 1)
            for j in range(1, k + 1):
                if n - i < j:
                    new[j] = 0
                else:
                    new[j] = self.OR(self.AND(fs[i], row[j - 1]), row[j])
            row = new
        return row[k]


class BDD(Combinators):
    """An ROBDD manager over ``nvars`` variables (levels 0..nvars-1)."""

    def __init__(self, nvars: int, max_nodes: int | None = None) -> None:
        self.nvars = nvars
        terminal_level = nvars  # terminals sort after every variable
        self.var: list[int] = [terminal_level, terminal_level]
        self.lo: list[int] = [0, 1]
        self.hi: list[int] = [0, 1]
        self.max_nodes = DEFAULT_MAX_NODES if max_nodes is None else max_nodes
        #: the largest node id an operation may make: the size limit, or the size at which
        #: it hands over to the compiled manager (:meth:`hand_over_at`)
        self.stop_at = self.max_nodes
        #: pair keys are ``(a << shift) | b``: ints hash faster than tuples and are not
        #: tracked by the cyclic garbage collector (millions of tuples were)
        self.shift = _key_shift(self.max_nodes)
        self._unique: list[dict[int, int]] = [{} for _ in range(nvars)]
        self._and: dict[int, int] = {}
        self._or: dict[int, int] = {}
        self._xor: dict[int, int] = {}
        self._not: dict[int, int] = {}
        self._reach: dict[int, list[int]] = {}
        self._arrays: tuple[int, Any, Any, Any] | None = None
        #: nodes appended by the compiled manager, not yet in the unique tables (see
        #: :meth:`adopt`): (first id, their levels, their keys)
        self._unindexed: tuple[int, Any, Any] | None = None
        #: the compiled probability pass over the node rows of the manager whose nodes were
        #: adopted (:class:`fmea.faulttree.bdd_fast.ProbabilityPass`)
        self._compiled_probability: Any = None

    def __len__(self) -> int:
        return len(self.var)

    def arrays(self) -> tuple[Any, Any, Any]:
        """``var``, ``lo``, ``hi`` as int64 numpy arrays (kept while no node is added)."""
        n = len(self.var)
        if self._arrays is None or self._arrays[0] != n:
            self._arrays = (n, int_array(self.var), int_array(self.lo), int_array(self.hi))
        return self._arrays[1:]

    def adopt(self, rows: Any, probability: Any = None) -> None:
        """Take the nodes ``len(self)`` to ``len(rows) - 1`` made elsewhere with the same
        unique-table semantics (``rows``: an int64 array of every node's level and children,
        this manager's nodes first). Their unique-table entries are made when an operation
        first needs them: most diagrams are only evaluated once built. ``probability``, when
        given, evaluates the probability of a large diagram among them (see
        :class:`fmea.faulttree.bdd_fast.ProbabilityPass`)."""
        var, lo, hi = rows[:, 0], rows[:, 1], rows[:, 2]
        self._compiled_probability = probability
        start = len(self.var)
        self.var.extend(var[start:].tolist())
        self.lo.extend(lo[start:].tolist())
        self.hi.extend(hi[start:].tolist())
        self._unindexed = (start, var[start:], (lo[start:] << self.shift) | hi[start:])
        self._arrays = (len(self.var), var, lo, hi)

    def _index(self) -> None:
        """Enter the adopted nodes in the unique tables, level by level (grouped with
        numpy: a loop over a million nodes in Python costs what compiling them saved)."""
        import numpy as np

        assert self._unindexed is not None
        start, levels, keys = self._unindexed
        self._unindexed = None
        ids = np.arange(start, start + len(levels), dtype=np.int64)
        order = np.argsort(levels, kind="stable")
        found, starts = np.unique(levels[order], return_index=True)
        bounds = [*starts.tolist(), len(order)]
        for j, lv in enumerate(found.tolist()):
            part = order[bounds[j] : bounds[j + 1]]
            self._unique[lv].update(zip(keys[part].tolist(), ids[part].tolist()))

    def mk(self, v: int, lo: int, hi: int) -> int:
        """The node ``v ? hi : lo``, reduced and unique."""
        if lo == hi:
            return lo
        if self._unindexed is not None:
            self._index()
        table = self._unique[v]
        key = (lo << self.shift) | hi
        node = table.get(key)
        if node is None:
            node = len(self.var)
            if node > self.stop_at:
                raise self._over(node)
            self.var.append(v)
            self.lo.append(lo)
            self.hi.append(hi)
            table[key] = node
        return node

    def variable(self, v: int) -> int:
        """The function x_v."""
        return self.mk(v, 0, 1)

    def hand_over_at(self, nodes: int) -> None:
        """Past ``nodes`` nodes, an operation stops with :class:`HandOver`."""
        self.stop_at = min(self.max_nodes, nodes)

    def _over(self, node: int) -> Exception:
        """Why node number ``node`` may not be made."""
        return _size_error(self.max_nodes) if node > self.max_nodes else HandOver()

    # ------------------------------------------------------------------ apply
    def _apply(self, op: int, f: int, g: int) -> int:
        """f AND g (op 0), f OR g (op 1), f XOR g (op 2), on an explicit stack.

        A frame is pushed only for a pair that is neither terminal nor memoised; the two
        child pairs of a frame are resolved in place when they can be, so most nodes cost
        no stack traffic at all."""
        term = _TERMINAL[op]
        r: int | None  # a node, or a memo lookup that may miss; so are rl and rh below
        rl: int | None
        rh: int | None
        r = term(self, f, g)
        if r >= 0:
            return r
        cache = (self._and, self._or, self._xor)[op]
        s = self.shift
        if self._unindexed is not None:
            self._index()
        if f > g:
            f, g = g, f
        key = (f << s) | g
        r = cache.get(key)
        if r is not None:
            return r
        var, lo, hi = self.var, self.lo, self.hi
        unique = self._unique
        limit = self.stop_at
        stack: list[tuple] = []
        push = stack.append
        a, b = f, g
        while True:
            # (a, b) with memo key ``key`` needs computing: split on the top variable
            va = var[a]
            vb = var[b]
            if va == vb:
                v, la, lb, ha, hb = va, lo[a], lo[b], hi[a], hi[b]
            elif va < vb:
                v, la, lb, ha, hb = va, lo[a], b, hi[a], b
            else:
                v, la, lb, ha, hb = vb, a, lo[b], a, hi[b]
            if op == 0:  # AND and OR terminal cases inline (the hot path)
                if la == 0 or lb == 0:
                    rl = 0
                elif la == 1:
                    rl = lb
                elif lb == 1 or la == lb:
                    rl = la
                else:
                    rl = -1
            elif op == 1:
                if la == 1 or lb == 1:
                    rl = 1
                elif la == 0:
                    rl = lb
                elif lb == 0 or la == lb:
                    rl = la
                else:
                    rl = -1
            else:
                rl = term(self, la, lb)
            if rl < 0:
                k = (la << s) | lb if la < lb else (lb << s) | la
                rl = cache.get(k)
                if rl is None:  # descend into the low pair first
                    push((key, v, ha, hb, -1))
                    a, b, key = la, lb, k
                    continue
            # low result known: resolve the high pair, build, hand the node upwards
            while True:
                if op == 0:  # AND and OR terminal cases inline (the hot path)
                    if ha == 0 or hb == 0:
                        rh = 0
                    elif ha == 1:
                        rh = hb
                    elif hb == 1 or ha == hb:
                        rh = ha
                    else:
                        rh = -1
                elif op == 1:
                    if ha == 1 or hb == 1:
                        rh = 1
                    elif ha == 0:
                        rh = hb
                    elif hb == 0 or ha == hb:
                        rh = ha
                    else:
                        rh = -1
                else:
                    rh = term(self, ha, hb)
                if rh < 0:
                    k = (ha << s) | hb if ha < hb else (hb << s) | ha
                    rh = cache.get(k)
                    if rh is None:  # descend into the high pair
                        push((key, v, rl, 0, 1))
                        a, b, key = ha, hb, k
                        break
                while True:  # both children known: make the node, return it to its parent
                    if rl == rh:
                        r = rl
                    else:
                        table = unique[v]
                        k = (rl << s) | rh
                        r = table.get(k)
                        if r is None:
                            r = len(var)
                            if r > limit:
                                raise self._over(r)
                            var.append(v)
                            lo.append(rl)
                            hi.append(rh)
                            table[k] = r
                    cache[key] = r
                    if not stack:
                        return r
                    key, v, x, y, stage = stack.pop()
                    if stage < 0:  # r is the parent's low result: resolve its high pair
                        rl, ha, hb = r, x, y
                        break
                    rl, rh = x, r  # r is the parent's high result: build the parent

    def NOT(self, f: int) -> int:
        """NOT f (memoised both ways)."""
        if f < 2:
            return 1 - f
        memo = self._not
        r = memo.get(f)
        if r is not None:
            return r
        var, lo, hi = self.var, self.lo, self.hi
        for n in reachable_nodes(lo, hi, [f]):
            if n in memo:
                continue
            a = lo[n]
            b = hi[n]
            na = 1 - a if a < 2 else memo[a]
            nb = 1 - b if b < 2 else memo[b]
            r = self.mk(var[n], na, nb)
            memo[n] = r
            memo[r] = n
        return memo[f]

    def memo_size(self) -> int:
        """Entries in the apply memo tables."""
        return len(self._and) + len(self._or) + len(self._xor)

    def clear_caches(self) -> None:
        """Drop the apply memo tables (the nodes stay)."""
        self._and.clear()
        self._or.clear()
        self._xor.clear()

    # ------------------------------------------------------------------ evaluation
    def reachable(self, root: int) -> list[int]:
        """Internal nodes reachable from ``root``, children first (ascending id); cached
        (nodes never change)."""
        nodes = self._reach.get(root)
        if nodes is None:
            if self.nvars <= NUMPY_MAX_LEVELS:  # numpy only for a large diagram
                nodes = reachable_nodes(self.lo, self.hi, [root], NUMPY_NODES)
                if nodes is None:
                    nodes = self._reachable_numpy(root)
            else:
                nodes = reachable_nodes(self.lo, self.hi, [root])
            self._reach[root] = nodes
        return nodes

    def _reachable_numpy(self, root: int) -> list[int]:
        _, lo, hi = self.arrays()
        return _reachable_numpy(lo, hi, root)

    def eval_at_zero(self, root: int, zero: Sequence[int] | None = None) -> int:
        """Value of the function when every variable v is ``zero[v]`` (0 when omitted)."""
        n = root
        var, lo, hi = self.var, self.lo, self.hi
        while n >= 2:
            n = hi[n] if zero is not None and zero[var[n]] else lo[n]
        return n

    def probability(self, root: int, p: Sequence[Any]) -> Any:
        """P(f = 1) for independent variables with P(x_v = 1) = p[v] (Shannon expansion).

        ``p`` may hold floats or numpy arrays (one probability per sample): the expansion
        is then evaluated on the arrays, element by element."""
        if root < 2:
            return float(root)
        compiled = self._compiled_probability
        if compiled is not None and root not in self._reach and compiled.covers(root):
            # the compiled pass for a large diagram only: a small one (most modules) costs
            # less in Python than converting ``p`` for the kernel
            small = reachable_nodes(self.lo, self.hi, [root], NUMPY_NODES)
            if small is not None:
                self._reach[root] = small
            elif all(type(x) is float for x in p):
                return compiled(root, p)
        nodes = self.reachable(root)
        if len(nodes) >= NUMPY_NODES and all(type(x) is float for x in p):
            return self._probability_by_level(nodes, p)
        memo: dict[int, Any] = {0: 0.0, 1: 1.0}
        var, lo, hi = self.var, self.lo, self.hi
        for n in nodes:
            pv = p[var[n]]
            memo[n] = pv * memo[hi[n]] + (1.0 - pv) * memo[lo[n]]
        return memo[root]

    def _probability_by_level(self, nodes: list[int], p: Sequence[float]) -> float:
        """The same expansion with numpy, one level at a time from the bottom: the nodes
        of a level depend only on nodes of deeper levels (same sums, same order per node,
        so the same result to the last bit)."""
        import numpy as np

        var, lo, hi = self.arrays()
        ids = int_array(nodes)
        lv = var[ids]
        at = np.zeros(len(var), dtype=np.int64)  # 0 and 1 are the terminals, node ids[k] at k + 2
        at[1] = 1
        at[ids] = np.arange(2, len(ids) + 2)
        lo_pos = at[lo[ids]]
        hi_pos = at[hi[ids]]
        value = np.zeros(len(nodes) + 2)
        value[1] = 1.0
        pv = np.asarray(p, dtype=float)[lv]
        order = np.argsort(-lv, kind="stable")  # deepest level first
        bounds = np.flatnonzero(np.diff(lv[order])) + 1
        for group in np.split(order, bounds):
            q = pv[group]
            value[group + 2] = q * value[hi_pos[group]] + (1.0 - q) * value[lo_pos[group]]
        return float(value[len(nodes) + 1])  # the root is the largest id

    def birnbaum(
        self, root: int, p: Sequence[float], out: list[float] | None = None, scale: float = 1.0
    ) -> tuple[float, list[float]]:
        """P(f) and ∂P(f)/∂p_v for every variable, in two passes.

        Upward: P(n) per node. Downward: R(n), the probability of reaching node n from the
        root. Because a path meets level v at most once and R(n) depends only on variables
        above n, ∂P/∂p_v = Σ_{n at level v} R(n) (P(hi n) - P(lo n)). With ``out``, the
        derivatives times ``scale`` are added into ``out`` (indexed by level) and ``out``
        is returned.
        """
        grad = [0.0] * self.nvars if out is None else out
        if root < 2:
            return float(root), grad
        nodes = self.reachable(root)
        var, lo, hi = self.var, self.lo, self.hi
        prob = {0: 0.0, 1: 1.0}
        for n in nodes:
            pv = p[var[n]]
            prob[n] = pv * prob[hi[n]] + (1.0 - pv) * prob[lo[n]]
        reach = dict.fromkeys(nodes, 0.0)
        reach[0] = reach[1] = 0.0
        reach[root] = scale
        for n in reversed(nodes):  # parents before children
            r = reach[n]
            v = var[n]
            pv = p[v]
            reach[hi[n]] += r * pv
            reach[lo[n]] += r * (1.0 - pv)
            grad[v] += r * (prob[hi[n]] - prob[lo[n]])
        return prob[root], grad


class ZDD:
    """A zero-suppressed BDD manager for families of sets over levels 0..nvars-1."""

    def __init__(self, nvars: int, max_nodes: int | None = None) -> None:
        self.nvars = nvars
        self.var: list[int] = [nvars, nvars]
        self.lo: list[int] = [0, 1]
        self.hi: list[int] = [0, 0]
        self.max_nodes = DEFAULT_MAX_NODES if max_nodes is None else max_nodes
        self.shift = _key_shift(self.max_nodes)  # pair keys (a << shift) | b, as in BDD
        self._unique: list[dict[int, int]] = [{} for _ in range(nvars)]
        self._without: dict[int, int] = {}
        self._union: dict[int, int] = {}
        self._empty: dict[int, bool] = {}
        self._reach: dict[int, list[int]] = {}

    def __len__(self) -> int:
        return len(self.var)

    def mk(self, v: int, lo: int, hi: int) -> int:
        """Family lo ∪ {S ∪ {v} : S ∈ hi}, zero-suppressed (hi = ∅ gives lo)."""
        if hi == 0:
            return lo
        table = self._unique[v]
        key = (lo << self.shift) | hi
        node = table.get(key)
        if node is None:
            node = len(self.var)
            if node > self.max_nodes:
                raise _size_error(self.max_nodes)
            self.var.append(v)
            self.lo.append(lo)
            self.hi.append(hi)
            table[key] = node
        return node

    def has_empty(self, f: int) -> bool:
        """Whether the family holds the empty set (memoised along the low chain)."""
        memo = self._empty
        lo = self.lo
        path = []
        while f >= 2:
            r = memo.get(f)
            if r is not None:
                break
            path.append(f)
            f = lo[f]
        else:
            r = f == 1
        for n in path:
            memo[n] = r
        return r

    def reachable(self, root: int) -> list[int]:
        """Internal nodes reachable from ``root``, children first (ascending id); cached."""
        nodes = self._reach.get(root)
        if nodes is None:
            if self.nvars <= NUMPY_MAX_LEVELS:
                nodes = reachable_nodes(self.lo, self.hi, [root], NUMPY_NODES)
                if nodes is None:
                    nodes = _reachable_numpy(int_array(self.lo), int_array(self.hi), root)
            else:
                nodes = reachable_nodes(self.lo, self.hi, [root])
            self._reach[root] = nodes
        return nodes

    def without(self, f: int, g: int) -> int:
        """Sets of ``f`` that contain no set of ``g`` (Rauzy 1993, the "without" operator).

        With v the top variable of f: if v is above g's top, f \\ g = mk(v, f0 \\ g,
        f1 \\ g); if g's top is above v, f \\ g = f \\ g0; if both are v,
        f \\ g = mk(v, f0 \\ g0, (f1 \\ g1) \\ g0). One loop resolves a pair at once when
        it can (terminal, memoised) and hands the result to the frame waiting for it;
        only pairs to compute push a frame (stage 0 waits on the low part, 1 on the first
        high part, 2 on the second high part of equal tops)."""
        memo = self._without
        var, lo, hi = self.var, self.lo, self.hi
        unique = self._unique
        s = self.shift
        limit = self.max_nodes
        has_empty = self.has_empty
        stack: list[tuple[int, int, int, int, int, int]] = []
        push = stack.append
        pop = stack.pop
        a, b = f, g
        while True:
            # resolve a \ b
            while True:
                if a == 0 or b == 0:
                    r = a
                    break
                if a == b or b == 1:
                    r = 0  # every set contains the empty set
                    break
                if a == 1:
                    r = 0 if has_empty(b) else 1
                    break
                v = var[a]
                if var[b] < v:  # b's top is above a's: f \ g = f \ g0
                    b = lo[b]
                    continue
                key = (a << s) | b
                r = memo.get(key, -1)
                if r < 0:  # to compute: wait for the low part
                    if var[b] == v:
                        push((0, key, v, hi[a], hi[b], lo[b]))
                        b = lo[b]
                    else:
                        push((0, key, v, hi[a], b, -1))
                    a = lo[a]
                    continue
                break
            # hand r to the frames waiting for it
            while True:
                if not stack:
                    return r
                stage, key, v, x, y, g0 = pop()
                if stage == 0:  # r is the low part: the (first) high part next
                    push((1, key, v, r, 0, g0))
                    a, b = x, y
                    break
                if stage == 1 and g0 >= 0:  # (f1 \ g1) known: then \ g0
                    push((2, key, v, x, 0, -1))
                    a, b = r, g0
                    break
                # x is the low part, r the high part: build
                if r != 0:
                    table = unique[v]
                    k = (x << s) | r
                    n = table.get(k, -1)
                    if n < 0:
                        n = len(var)
                        if n > limit:
                            raise _size_error(limit)
                        var.append(v)
                        lo.append(x)
                        hi.append(r)
                        table[k] = n
                    r = n
                else:
                    r = x
                memo[key] = r

    def union(self, f: int, g: int) -> int:
        """The union of two families."""
        memo = self._union
        var, lo, hi = self.var, self.lo, self.hi
        s = self.shift
        mk = self.mk
        work: list[tuple] = [(0, f, g)]
        res: list[int] = []
        out = res.append
        r: int | None  # a node, or a memo lookup that may miss
        while work:
            t = work.pop()
            if t[0] == 1:
                h = res.pop()
                l_ = res.pop()
                r = mk(t[1], l_, h)
                memo[t[2]] = r
                out(r)
                continue
            if t[0] == 2:  # union(lo, other) done; hi stays
                l_ = res.pop()
                r = mk(t[1], l_, t[3])
                memo[t[2]] = r
                out(r)
                continue
            a, b = t[1], t[2]
            if a == 0 or a == b:
                out(b)
                continue
            if b == 0:
                out(a)
                continue
            if a > b:
                a, b = b, a
            key = (a << s) | b
            r = memo.get(key)
            if r is not None:
                out(r)
                continue
            va, vb = var[a], var[b]
            if va == vb:
                work.append((1, va, key))
                work.append((0, hi[a], hi[b]))
                work.append((0, lo[a], lo[b]))
            elif va < vb:
                work.append((2, va, key, hi[a]))
                work.append((0, lo[a], b))
            else:
                work.append((2, vb, key, hi[b]))
                work.append((0, a, lo[b]))
        return res[0]

    def count(self, f: int, weight: Sequence[int] | None = None) -> int:
        """Number of sets in the family; with ``weight``, Σ over sets of Π weight[v] (a
        variable standing for a family of ``weight[v]`` sets)."""
        c = {0: 0, 1: 1}
        var, lo, hi = self.var, self.lo, self.hi
        if f < 2:
            return f
        if weight is None:
            for n in self.reachable(f):
                c[n] = c[lo[n]] + c[hi[n]]
        else:
            for n in self.reachable(f):
                c[n] = c[lo[n]] + weight[var[n]] * c[hi[n]]
        return c[f]

    def sum_products(self, f: int, p: Sequence[float]) -> float:
        """Σ over sets S of Π_{v∈S} p[v] (the rare-event sum of the family)."""
        if f < 2:
            return float(f)
        s = {0: 0.0, 1: 1.0}
        var, lo, hi = self.var, self.lo, self.hi
        for n in self.reachable(f):
            s[n] = s[lo[n]] + p[var[n]] * s[hi[n]]
        return s[f]

    def by_order(self, f: int, k: int, dist: Sequence[Sequence[Any]], zero: Any = 0) -> list[Any]:
        """Σ over sets, split by real order 0..k: ``dist[v][j]`` is what variable v brings
        at order j (for a plain event [0, 1] or [0, p]; for a variable standing for a
        family, that family's own split). Returns the list for orders 0..k."""
        if f == 0:
            return [zero] * (k + 1)
        one = [zero] * (k + 1)
        one[0] = zero + 1
        memo: dict[int, list[Any]] = {0: [zero] * (k + 1), 1: one}
        var, lo, hi = self.var, self.lo, self.hi
        for n in self.reachable(f):
            a = memo[lo[n]]
            b = memo[hi[n]]
            d = dist[var[n]]
            row = list(a)
            for i, bi in enumerate(b):
                if not bi:
                    continue
                for j in range(1, k + 1 - i):
                    dj = d[j] if j < len(d) else zero
                    if dj:
                        row[i + j] += bi * dj
            memo[n] = row
        return memo[f]

    def enumerate(
        self, f: int, p: Sequence[float] | None = None, cutoff: float | None = None, max_order: int | None = None
    ) -> Iterator[tuple[tuple[int, ...], float]]:
        """Yield (levels, product of p) for each set; prunes sets whose product falls below
        ``cutoff`` or whose size exceeds ``max_order`` (both are monotone along a path)."""
        var, lo, hi = self.var, self.lo, self.hi
        limit = self.nvars + 1 if max_order is None else max_order
        cut = -1.0 if cutoff is None else cutoff
        stack: list[tuple[int, tuple[int, ...], float]] = [(f, (), 1.0)]
        while stack:
            n, path, prod = stack.pop()
            if n == 0:
                continue
            if n == 1:
                yield path, prod
                continue
            stack.append((lo[n], path, prod))
            if len(path) < limit:
                q = prod * (p[var[n]] if p is not None else 1.0)
                if q >= cut:
                    stack.append((hi[n], path + (var[n],), q))


def minimal_solutions(
    bdd: BDD,
    zdd: ZDD,
    root: int,
    max_order: int | None = None,
    flip: Sequence[bool] | None = None,
    weight: Sequence[int] | None = None,
    any_flip: bool | None = None,
) -> int:
    """ZBDD of the minimal solutions (minimal true points) of the BDD ``root``.

    Rauzy's algorithm (Rauzy 1993, "New algorithms for fault trees analysis"): for
    f = x·f1 + ¬x·f0, MinSol(f) = MinSol(f0) ∪ x·(MinSol(f1) without MinSol(f0)).
    With ``max_order`` = k, only sets of at most k elements are kept (memo on (node, k));
    ``weight[v]`` (default 1) is how much variable v adds to a set's order. ``flip[v]``
    reads variable v as its complement (its two branches swapped), which is how a module
    whose function is true when all its events work enters its parent (see
    :mod:`fmea.faulttree.modules`). The result is the set of minimal S such that f is true
    when exactly S is true; for a coherent f these are its minimal cut sets.
    ZBDD levels are the BDD's levels. ``any_flip`` says whether ``flip`` holds a True (a
    caller solving many modules knows it; scanning ``flip`` per module would be quadratic).
    """
    if root < 2:
        return root
    var, lo, hi = bdd.var, bdd.lo, bdd.hi
    unlimited = max_order is None
    if max_order is None:  # the same test as unlimited, written so that max_order is an int below
        if any_flip is None:
            any_flip = flip is not None and any(flip)
        return _minimal_solutions_all(bdd, zdd, root, flip if any_flip else None)
    memo: dict[tuple[int, int], int] = {}
    without, mk = zdd.without, zdd.mk

    zero_memo: dict[int, int] = {}

    def at_zero(n: int) -> int:  # f with every variable false (memoised along the path)
        path = []
        while n >= 2 and n not in zero_memo:
            path.append(n)
            n = hi[n] if flip is not None and flip[var[n]] else lo[n]
        r = zero_memo.get(n, n) if n >= 2 else n
        for x in path:
            zero_memo[x] = r
        return r

    def quick(n: int, k: int) -> int:
        if n < 2:
            return n
        if not unlimited and k <= 0:
            return at_zero(n)  # only the empty set may remain
        r = memo.get((n, k))
        return -1 if r is None else r

    # frame: (stage, node, k, low result); stage 0 waits on the low part, 1 on the high part
    stack: list[tuple[int, int, int, int]] = []
    n, k = root, (0 if unlimited else max_order)
    r = quick(n, k)
    if r >= 0:
        return r
    while True:
        v = var[n]
        f0, f1 = lo[n], hi[n]
        if flip is not None and flip[v]:
            f0, f1 = f1, f0
        low = quick(f0, k)
        if low < 0:
            stack.append((0, n, k, 0))
            n = f0
            continue
        while True:  # low part known: the high part, then build and return upwards
            if unlimited:
                kh = 0
            else:
                kh = k - (1 if weight is None else weight[v])
            if kh < 0:
                high = 0  # no set through this variable fits the order limit
            else:
                v2 = var[n]
                g1 = lo[n] if flip is not None and flip[v2] else hi[n]
                high = quick(g1, kh)
                if high < 0:
                    stack.append((1, n, k, low))
                    n, k = g1, kh
                    break
            while True:
                r = mk(var[n], low, without(high, low))
                memo[(n, k)] = r
                if not stack:
                    return r
                stage, n, k, x = stack.pop()
                if stage == 0:
                    low = r
                    v = var[n]
                    break
                low, high = x, r


def _minimal_solutions_all(bdd: BDD, zdd: ZDD, root: int, flip: Sequence[bool] | None) -> int:
    """:func:`minimal_solutions` without an order limit: memo by node, the trivial
    ``without`` cases and the ZBDD node creation inline (this loop visits every BDD node
    of the tree once: 1.1 million for CEA9601)."""
    var, lo, hi = bdd.var, bdd.lo, bdd.hi
    zvar, zlo, zhi, zunique = zdd.var, zdd.lo, zdd.hi, zdd._unique
    s = zdd.shift
    limit = zdd.max_nodes
    without = zdd.without
    wmemo = zdd._without
    flips = flip is not None
    memo: dict[int, int] = {}
    # frames: (node, -1) waits on the low part; (node, low) on the high part
    stack: list[tuple[int, int]] = []
    n = root
    while True:
        if flips and flip[var[n]]:  # type: ignore[index]
            f0 = hi[n]
        else:
            f0 = lo[n]
        if f0 < 2:
            low = f0
        else:
            low = memo.get(f0, -1)
            if low < 0:
                stack.append((n, -1))
                n = f0
                continue
        while True:  # low known: the high part, then build, then hand upwards
            v = var[n]
            g1 = lo[n] if flips and flip[v] else hi[n]  # type: ignore[index]
            if g1 < 2:
                high = g1
            else:
                high = memo.get(g1, -1)
                if high < 0:
                    stack.append((n, low))
                    n = g1
                    break
            while True:
                v = var[n]
                if high == 0 or low == 1 or high == low:
                    w = 0  # nothing left (every set contains the empty set of low = 1)
                elif low == 0:
                    w = high
                else:
                    w = wmemo.get((high << s) | low, -1)
                    if w < 0:
                        w = without(high, low)
                if w == 0:
                    r = low
                else:
                    table = zunique[v]
                    key = (low << s) | w
                    r = table.get(key, -1)
                    if r < 0:
                        r = len(zvar)
                        if r > limit:
                            raise _size_error(limit)
                        zvar.append(v)
                        zlo.append(low)
                        zhi.append(w)
                        table[key] = r
                memo[n] = r
                if not stack:
                    return r
                n, x = stack.pop()
                if x < 0:  # r is this frame's low part
                    low = r
                    break
                low, high = x, r
