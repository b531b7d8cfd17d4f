"""The BDD's apply, compiled (numba), for the part of a large diagram past
:data:`FAST_MIN_NODES` nodes.

The Python ``BDD._apply`` costs about a microsecond of interpreter work per node it makes;
CEA9601 makes 1.6 million. :class:`FastBdd` takes over a :class:`~fmea.faulttree.bdd.BDD`
once it has :data:`FAST_MIN_NODES` nodes: its nodes live in int64 arrays with an
open-addressing unique table, its computed table is direct-mapped (an entry overwritten is
only computed again, so memory stays bounded without clearing), and the kernels of
:mod:`fmea.faulttree._bdd_kernels` make the same nodes, in the same order and with the
same ids, as the Python loop would. :meth:`FastBdd.export` appends them to the ``BDD``,
which every later pass (probability, importance, cut sets) reads as before.

numba is a base dependency (the vehicle kernel uses it); it is imported only when a
diagram reaches :data:`FAST_MIN_NODES` nodes, where its import (about 0.3 s) is small
against the work, and the compiled code is cached on disk (``cache=True``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from fmea.faulttree.bdd import BDD, Combinators, _size_error, int_array

#: A BDD manager takes the compiled apply once it has this many nodes.
FAST_MIN_NODES = 200_000

#: The node arrays start with room for 2**MIN_CAPACITY_LOG2 nodes, or GROWTH_ROOM times
#: the nodes taken over (a diagram that has grown to the hand-over size is likely to grow
#: several times more: CEA9601 hands over at 0.2 and ends at 1.6 million nodes; each
#: doubling copies and rehashes every table), and double when full.
MIN_CAPACITY_LOG2 = 16
GROWTH_ROOM = 8
#: The computed table has a row per node slot, up to 2**MAX_COMPUTED_LOG2 rows (24 bytes
#: each: 100 MB at most; a row overwritten is only computed again).
MAX_COMPUTED_LOG2 = 22

OK, FULL, SIZE = 0, 1, 2  # kernel status (as in _bdd_kernels)

_kernels = None


def _load():
    """The compiled kernels (compiled, or loaded from numba's disk cache, on first use)."""
    global _kernels
    if _kernels is None:
        from fmea.faulttree import _bdd_kernels as k

        _kernels = (k.apply, k.negate, k.mk, k.rehash_unique, k.rehash_computed, k.probability)
    return _kernels


class FastBdd(Combinators):
    """The diagram of ``bdd`` carried on by the compiled kernels; the same operations
    (``mk``, ``AND``, ``OR``, ``XOR``, ``NOT`` and the gate combinators), the same node ids.
    ``bdd`` must not be changed until :meth:`export` has handed the nodes back."""

    def __init__(self, bdd: BDD) -> None:
        import numpy as np

        self.kernels = _load()
        self.bdd = bdd
        self.nvars = bdd.nvars
        self.limit = bdd.max_nodes
        n = len(bdd)
        cap = 1 << max(MIN_CAPACITY_LOG2, (GROWTH_ROOM * n - 1).bit_length())
        # one row per node (level, low, high): a node is read from one cache line
        self.nodes = np.zeros((cap, 3), dtype=np.int64)
        self.nodes[:n, 0] = int_array(bdd.var)
        self.nodes[:n, 1] = int_array(bdd.lo)
        self.nodes[:n, 2] = int_array(bdd.hi)
        self.neg = np.zeros(cap, dtype=np.int64)  # 0: not known
        if bdd._not:
            known = np.array(list(bdd._not.items()), dtype=np.int64)
            self.neg[known[:, 0]] = known[:, 1]
        self.cnt = np.array([n], dtype=np.int64)
        self.utab = self.kernels[3](self.nodes, n, 2 * cap)
        self.ctab = np.zeros((self._computed_rows(cap), 3), dtype=np.int64)  # all rows empty
        # every frame of apply goes one level down: nvars + 2 frames suffice
        self.stk = np.zeros((self.nvars + 2, 7), dtype=np.int64)

    @staticmethod
    def _computed_rows(capacity: int) -> int:
        return min(capacity, 1 << MAX_COMPUTED_LOG2)

    @property
    def var(self) -> Any:
        """Each node's level (a view of the node rows)."""
        return self.nodes[:, 0]

    @property
    def lo(self) -> Any:
        """Each node's low child."""
        return self.nodes[:, 1]

    @property
    def hi(self) -> Any:
        """Each node's high child."""
        return self.nodes[:, 2]

    def __len__(self) -> int:
        return int(self.cnt[0])

    def _grow(self) -> None:
        """Double the node rows, the unique table and the computed table (rehashed: the
        operation that stopped resumes from its finished pairs)."""
        import numpy as np

        n = len(self)
        size = 2 * self.nodes.shape[0]
        nodes = np.zeros((size, 3), dtype=np.int64)
        nodes[:n] = self.nodes[:n]
        neg = np.zeros(size, dtype=np.int64)
        neg[:n] = self.neg[:n]
        self.nodes, self.neg = nodes, neg
        self.utab = self.kernels[3](self.nodes, n, 2 * size)
        rows = self._computed_rows(size)
        if rows != self.ctab.shape[0]:
            self.ctab = self.kernels[4](self.ctab, rows)

    def _status(self, r: int, status: int) -> int | None:
        if status == OK:
            return int(r)
        if status == SIZE:
            raise _size_error(self.limit)
        self._grow()
        return None

    def mk(self, v: int, lo: int, hi: int) -> int:
        """The node ``v ? hi : lo``, reduced and unique."""
        mk = self.kernels[2]
        while True:
            r = mk(v, lo, hi, self.nodes, self.utab, self.cnt, self.limit)
            done = self._status(r, OK if r >= 0 else FULL if r == -1 else SIZE)
            if done is not None:
                return done

    def variable(self, v: int) -> int:
        """The function x_v."""
        return self.mk(v, 0, 1)

    def _apply(self, op: int, f: int, g: int) -> int:
        apply = self.kernels[0]
        while True:
            r, status = apply(op, f, g, self.nodes, self.utab, self.neg, self.ctab, self.cnt, self.limit, self.stk)
            done = self._status(r, status)
            if done is not None:
                return done

    def NOT(self, f: int) -> int:
        """NOT f."""
        negate = self.kernels[1]
        while True:
            r, status = negate(f, self.nodes, self.utab, self.neg, self.cnt, self.limit)
            done = self._status(r, status)
            if done is not None:
                return done

    def memo_size(self) -> int:
        """0: the computed table is bounded by construction, never to be cleared."""
        return 0

    def clear_caches(self) -> None:
        """Nothing to drop (see :meth:`memo_size`)."""

    def export(self) -> BDD:
        """Append the nodes made here to the ``BDD`` taken over (lists and unique tables)
        and hand it back; this manager is not to be used afterwards."""
        import numpy as np

        bdd = self.bdd
        n = len(self)
        bdd.adopt(self.nodes[:n], ProbabilityPass(self.nodes[:n], self.nvars))
        known = np.flatnonzero(self.neg[:n])
        bdd._not.update(zip(known.tolist(), self.neg[known].tolist()))
        bdd.hand_over_at(bdd.max_nodes)
        return bdd


class ProbabilityPass:
    """The compiled probability of the nodes of one set of node rows (level, low, high),
    for a diagram that went through :class:`FastBdd` (its kernels are loaded by then): the
    work arrays are made once and serve every call, and a call visits only the nodes below
    its root, so the modules of a tree cost what their diagrams hold, not the whole
    diagram each."""

    def __init__(self, rows: Any, nvars: int) -> None:
        import numpy as np

        self.rows = rows
        self.value = np.zeros(rows.shape[0])
        self.done = np.zeros(rows.shape[0], dtype=np.int64)
        self.epoch = 0
        self.stk = np.zeros(nvars + 2, dtype=np.int64)

    def covers(self, root: int) -> bool:
        """Whether node ``root`` is among the rows (a node the BDD made later is not)."""
        return root < self.rows.shape[0]

    def __call__(self, root: int, p: Sequence[float]) -> float:
        """P(f = 1) of node ``root`` for independent levels with P(x_v = 1) = p[v]."""
        import numpy as np

        self.epoch += 1
        kernel = _load()[5]
        return float(
            kernel(self.rows, root, np.asarray(p, dtype=np.float64), self.value, self.done, self.epoch, self.stk)
        )
