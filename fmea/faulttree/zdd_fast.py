"""Rauzy's minimal solutions of a large BDD, compiled (numba): the same algorithm as
:func:`fmea.faulttree.bdd.minimal_solutions` without an order limit, on arrays.

The pure-Python loop spends about a microsecond of interpreter work per ``without`` pair;
CEA9601 needs 1.2 million of them (5-6 s). Here the ZBDD lives in int64 arrays (its unique
table and the ``without`` memo are open-addressing hash tables over them), and the BDD's
lists are read as arrays. The kernels never allocate: when a table is full they return,
the caller enlarges it and calls again; every finished result is memoised, so the call
resumes where it stopped. :class:`FastZdd` copies the result back into a
:class:`~fmea.faulttree.bdd.ZDD` (same node ids) for the counting and listing passes.

numba is a base dependency (the vehicle kernel uses it); it is imported only for a
diagram of at least :data:`FAST_MIN_NODES` nodes, where its import (about 0.7 s) is small
against the work, and the compiled code is cached on disk (``cache=True``).
"""

from __future__ import annotations

from collections.abc import Sequence

#: BDDs of at least this many nodes get their minimal solutions from the compiled kernel.
FAST_MIN_NODES = 200_000

#: The tables start with room for 2**MIN_CAPACITY_LOG2 entries (or a quarter of the BDD's
#: nodes) and double when full.
MIN_CAPACITY_LOG2 = 16

OK, FULL, SIZE = 0, 1, 2  # kernel status (as in _zdd_kernels)

_kernels = None


def _load():
    """The compiled kernels (compiled, or loaded from numba's disk cache, on first use)."""
    global _kernels
    if _kernels is None:
        from fmea.faulttree import _zdd_kernels as k

        _kernels = (k.minsol, k.rehash_unique, k.rehash_memo, k.minsol_limited, k.min_order)
    return _kernels


class FastZdd:
    """The minimal solutions of the modules of one BDD manager into one ZBDD, by the
    compiled kernels; :meth:`export` hands the ZBDD to a :class:`~fmea.faulttree.bdd.ZDD`."""

    def __init__(self, bdd, nvars: int, max_nodes: int) -> None:
        import numpy as np

        self.kernels = _load()
        self.bdd = bdd
        self.nvars = nvars
        self.limit = max_nodes
        self.bvar = np.zeros(0, dtype=np.int64)
        self.blo = np.zeros(0, dtype=np.int64)
        self.bhi = np.zeros(0, dtype=np.int64)
        self.memo = np.zeros(0, dtype=np.int64)
        self._sync_bdd()
        cap = 1 << max(MIN_CAPACITY_LOG2, (len(bdd) // 4).bit_length())
        self.zvar = np.zeros(cap, dtype=np.int64)
        self.zlo = np.zeros(cap, dtype=np.int64)
        self.zhi = np.zeros(cap, dtype=np.int64)
        self.zvar[:2] = nvars
        self.zlo[1] = 1
        self.cnt = np.array([2, 0], dtype=np.int64)  # ZBDD nodes, memo entries
        self.utab = np.full(2 * cap, -1, dtype=np.int64)
        self.wa = np.full(2 * cap, -1, dtype=np.int64)
        self.wb = np.zeros(2 * cap, dtype=np.int64)
        self.wr = np.zeros(2 * cap, dtype=np.int64)
        # every frame of either walk goes one level down: nvars + 2 frames suffice
        self.stk = np.zeros((nvars + 2, 2), dtype=np.int64)
        self.wstk = np.zeros((nvars + 2, 7), dtype=np.int64)
        # the order-limited solve's tables (made at its first call) and at-zero values, and
        # the minimal-order walk's work arrays (reused by every call: a call visits only the
        # nodes below its root)
        self.limited: list | None = None
        self.zero = np.zeros(0, dtype=np.int8)
        self.order_work = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
        self.epoch = 0
        self.ostk = np.zeros(nvars + 2, dtype=np.int64)

    def _sync_bdd(self) -> None:
        """Read the BDD nodes made since the last call (NOT adds some): the first time the
        BDD's own arrays, then the new tail of its lists."""
        import numpy as np

        from fmea.faulttree.bdd import int_array

        bdd = self.bdd
        if self.bvar.size == 0:
            self.bvar, self.blo, self.bhi = (np.ascontiguousarray(a) for a in bdd.arrays())
            self.memo = np.full(self.bvar.size, -1, dtype=np.int64)
        old = self.bvar.size
        if len(bdd.var) == old:
            return
        tail = slice(old, len(bdd.var))
        self.bvar = np.concatenate((self.bvar, int_array(bdd.var[tail])))
        self.blo = np.concatenate((self.blo, int_array(bdd.lo[tail])))
        self.bhi = np.concatenate((self.bhi, int_array(bdd.hi[tail])))
        self.memo = np.concatenate((self.memo, np.full(len(bdd.var) - old, -1, dtype=np.int64)))

    def solve(self, root: int, flip: Sequence[bool] | None) -> int:
        """ZBDD of the minimal solutions of BDD node ``root``, ``flip[v]`` reading level v
        as its complement."""
        import numpy as np

        from fmea.faulttree.bdd import _size_error

        if root < 2:
            return root
        self._sync_bdd()
        fl = np.zeros(self.nvars + 1, dtype=np.bool_)
        if flip is not None:
            fl[: len(flip)] = np.asarray(flip, dtype=np.bool_)
        minsol = self.kernels[0]
        while True:
            r, status = minsol(
                self.bvar,
                self.blo,
                self.bhi,
                root,
                fl,
                self.memo,
                self.zvar,
                self.zlo,
                self.zhi,
                self.utab,
                self.wa,
                self.wb,
                self.wr,
                self.cnt,
                self.limit,
                self.stk,
                self.wstk,
            )
            if status == OK:
                return int(r)
            if status == SIZE:
                raise _size_error(self.limit)
            self._grow()

    def solve_limited(self, root: int, max_order: int, flip: Sequence[bool], weight: Sequence[int]) -> int:
        """ZBDD of the minimal solutions of BDD node ``root`` with an order of at most
        ``max_order``, level v adding ``weight[v]`` to a set's order and read as its
        complement when ``flip[v]``: the order-limited loop of
        :func:`fmea.faulttree.bdd.minimal_solutions`, same nodes."""
        import numpy as np

        from fmea.faulttree.bdd import _size_error

        if root < 2:
            return root
        self._sync_bdd()
        fl = np.asarray(flip, dtype=np.bool_)  # no copy for the arrays families_of keeps
        w = np.asarray(weight, dtype=np.int64)
        if self.limited is None:  # one (node, order) memo for every call: modules share no node
            size = 1 << MIN_CAPACITY_LOG2
            self.limited = [
                np.full(size, -1, dtype=np.int64),
                np.zeros(size, dtype=np.int64),
                np.zeros(size, dtype=np.int64),
                np.zeros(2, dtype=np.int64),  # its entries in [1], as memo_put counts
                np.zeros((self.nvars + 2, 4), dtype=np.int64),  # frames: stage, node, order, low
            ]
        ma, mb, mr, mcnt, stk = self.limited
        if self.zero.size < self.bvar.size:  # each BDD node's value with every variable false
            self.zero = np.concatenate((self.zero, np.full(self.bvar.size - self.zero.size, -1, dtype=np.int8)))
        solve = self.kernels[3]
        while True:
            r, status = solve(
                self.bvar, self.blo, self.bhi, root, max_order, fl, w, self.zero, ma, mb, mr, mcnt,
                self.zvar, self.zlo, self.zhi, self.utab, self.wa, self.wb, self.wr, self.cnt,
                self.limit, stk, self.wstk,
            )  # fmt: skip
            if status == OK:
                return int(r)
            if status == SIZE:
                raise _size_error(self.limit)
            if 2 * (int(mcnt[1]) + 1) > ma.size:
                self.limited[:3] = ma, mb, mr = self.kernels[2](ma, mb, mr, 2 * ma.size)
            self._grow()

    def min_order(self, root: int, weight: Sequence[int]) -> int:
        """The smallest weighted order of a set of ZBDD ``root`` (as ``_min_order`` of
        :mod:`fmea.faulttree.analysis`; 1 << 60 for the empty family)."""
        import numpy as np

        if self.order_work[0].size < self.zvar.size:
            self.order_work = (np.zeros(self.zvar.size, dtype=np.int64), np.zeros(self.zvar.size, dtype=np.int64))
        self.epoch += 1
        value, done = self.order_work
        w = np.asarray(weight, dtype=np.int64)  # no copy for the array families_of keeps
        return int(self.kernels[4](root, self.zvar, self.zlo, self.zhi, w, value, done, self.epoch, self.ostk))

    def _grow(self) -> None:
        import numpy as np

        rehash_unique, rehash_memo = self.kernels[1:3]
        n, m = int(self.cnt[0]), int(self.cnt[1])
        if n + 1 >= self.zvar.size:
            size = 2 * self.zvar.size
            for name in ("zvar", "zlo", "zhi"):
                a = getattr(self, name)
                b = np.zeros(size, dtype=np.int64)
                b[: a.size] = a
                setattr(self, name, b)
        if 2 * (n + 1) > self.utab.size:
            self.utab = rehash_unique(self.zvar, self.zlo, self.zhi, n, 2 * self.utab.size)
        if 2 * (m + 1) > self.wa.size:
            self.wa, self.wb, self.wr = rehash_memo(self.wa, self.wb, self.wr, 2 * self.wa.size)

    def export(self, zdd) -> None:
        """Make the empty ``zdd`` hold this ZBDD (same node ids)."""
        import numpy as np

        n = int(self.cnt[0])
        var = self.zvar[:n].tolist()
        lo = self.zlo[:n].tolist()
        hi = self.zhi[:n].tolist()
        zdd.var, zdd.lo, zdd.hi = var, lo, hi
        # the unique tables, level by level (grouped with numpy: a Python loop over the
        # nodes took half a second for CEA9601)
        zv = self.zvar[2:n]
        keys = (self.zlo[2:n] << zdd.shift) | self.zhi[2:n]
        ids = np.arange(2, n, dtype=np.int64)
        order = np.argsort(zv, kind="stable")
        levels, starts = np.unique(zv[order], return_index=True)
        bounds = [*starts.tolist(), len(order)]
        unique = zdd._unique
        for j, lv in enumerate(levels.tolist()):
            part = order[bounds[j] : bounds[j + 1]]
            unique[lv].update(zip(keys[part].tolist(), ids[part].tolist()))
