"""The compiled kernels of :mod:`fmea.faulttree.bdd_fast` (numba; module-level functions so
that numba can cache them on disk). Imported only by :func:`fmea.faulttree.bdd_fast._load`.

The same algorithms as :class:`fmea.faulttree.bdd.BDD`'s ``mk``, ``_apply`` and ``NOT``, in
the same order (low pair before high pair, a node made after both its children), so they
make the same nodes with the same ids. A kernel never allocates: when the node arrays or
the unique table are full it returns FULL, the caller enlarges them and calls again (every
node made so far stays, so the repeated call makes nothing twice)."""

import numba
import numpy as np

OK, FULL, SIZE = 0, 1, 2
AND, OR, XOR = 0, 1, 2

_jit = numba.njit(cache=True, nogil=True)

# The two hashes are _zdd_kernels' own, repeated here: numba's disk cache of a function
# checks its own file only, so a kernel that called into another module would keep running
# a stale copy of the callee after that module changed.


@_jit
def h3(v, lo, hi, mask):
    x = (v * 0x9E3779B1 + lo * 0x85EBCA77 + hi * 0xC2B2AE3D) & 0x7FFFFFFFFFFFFFFF
    x ^= x >> 29
    return x & mask


@_jit
def h2(a, b, mask):
    x = (a * 0x9E3779B1 + b * 0xC2B2AE3D) & 0x7FFFFFFFFFFFFFFF
    x ^= x >> 29
    return x & mask


@_jit
def mk(v, lo, hi, nodes, utab, cnt, limit):
    """The node v ? hi : lo, reduced and unique; -1 when a table is full, -2 past the
    size limit (the node would be number ``limit + 1``)."""
    if lo == hi:
        return lo
    mask = utab.size - 1
    s = h3(v, lo, hi, mask)
    while True:
        n = utab[s]
        if n == 0:  # an empty slot (node ids in the table are >= 2)
            break
        if nodes[n, 0] == v and nodes[n, 1] == lo and nodes[n, 2] == hi:
            return n
        s = (s + 1) & mask
    n = cnt[0]
    if n > limit:
        return -2
    if n >= nodes.shape[0] or 2 * (n + 1) > utab.size:
        return -1
    nodes[n, 0] = v
    nodes[n, 1] = lo
    nodes[n, 2] = hi
    utab[s] = n
    cnt[0] = n + 1
    return n


@_jit
def negate(f, nodes, utab, neg, cnt, limit):
    """NOT f, memoised both ways in ``neg`` (0: not known; the negation of an inner node
    is an inner node); returns (node, status).

    As ``BDD.NOT``: the nodes below ``f`` whose negation is not known are negated in
    ascending id order (below a node with a known negation every node has one)."""
    if f < 2:
        return 1 - f, OK
    if neg[f] >= 2:
        return neg[f], OK
    todo = np.empty(cnt[0], dtype=np.int64)
    todo[0] = f
    neg[f] = 1  # found, not yet negated
    m = 1
    i = 0
    while i < m:
        n = todo[i]
        i += 1
        for c in (nodes[n, 1], nodes[n, 2]):
            if c >= 2 and neg[c] == 0:
                neg[c] = 1
                todo[m] = c
                m += 1
    todo = np.sort(todo[:m])
    for j in range(m):
        n = todo[j]
        if neg[n] >= 2:  # the negation of a node negated before it
            continue
        a = nodes[n, 1]
        b = nodes[n, 2]
        r = mk(nodes[n, 0], 1 - a if a < 2 else neg[a], 1 - b if b < 2 else neg[b], nodes, utab, cnt, limit)
        if r < 0:
            for k in range(j, m):  # leave no marks: the caller grows the tables and calls again
                if neg[todo[k]] == 1:
                    neg[todo[k]] = 0
            return -1, FULL if r == -1 else SIZE
        neg[n] = r
        neg[r] = n
    return neg[f], OK


@_jit
def _resolve(op, a, b, nodes, utab, neg, ctab, cnt, limit):
    """f op g when it is a terminal case or in the computed table, else -1; (value, status)."""
    if op == AND:
        if a == 0 or b == 0:
            return 0, OK
        if a == 1:
            return b, OK
        if b == 1 or a == b:
            return a, OK
    elif op == OR:
        if a == 1 or b == 1:
            return 1, OK
        if a == 0:
            return b, OK
        if b == 0 or a == b:
            return a, OK
    else:
        if a == b:
            return 0, OK
        if a == 0:
            return b, OK
        if b == 0:
            return a, OK
        if a == 1:
            return negate(b, nodes, utab, neg, cnt, limit)
        if b == 1:
            return negate(a, nodes, utab, neg, cnt, limit)
    if a > b:
        a, b = b, a
    s = h2(a * 4 + op, b, ctab.shape[0] - 1)
    if ctab[s, 0] == a * 4 + op and ctab[s, 1] == b:
        return ctab[s, 2], OK
    return -1, OK


@_jit
def apply(op, f, g, nodes, utab, neg, ctab, cnt, limit, stk):
    """f AND g (op 0), f OR g (op 1), f XOR g (op 2); returns (node, status).

    The computed table ``ctab`` (rows: first operand * 4 + op, never 0 as operands are
    inner nodes, or 0 for an empty row; second operand; result) is direct-mapped and lossy: an entry
    overwritten is only computed again. A frame of ``stk`` is (a, b, level, high a,
    high b, low result, stage); each one is a level deeper than the one below it."""
    r, st = _resolve(op, f, g, nodes, utab, neg, ctab, cnt, limit)
    if st != OK or r >= 0:
        return r, st
    mask = ctab.shape[0] - 1
    top = 0
    a = f
    b = g
    descend = True
    while True:
        if descend:  # the pair (a, b) must be computed: split on its top variable
            va = nodes[a, 0]
            vb = nodes[b, 0]
            if va == vb:
                v, la, lb, ha, hb = va, nodes[a, 1], nodes[b, 1], nodes[a, 2], nodes[b, 2]
            elif va < vb:
                v, la, lb, ha, hb = va, nodes[a, 1], b, nodes[a, 2], b
            else:
                v, la, lb, ha, hb = vb, a, nodes[b, 1], a, nodes[b, 2]
            stk[top, 0] = a
            stk[top, 1] = b
            stk[top, 2] = v
            stk[top, 3] = ha
            stk[top, 4] = hb
            stk[top, 6] = 0
            top += 1
            r, st = _resolve(op, la, lb, nodes, utab, neg, ctab, cnt, limit)
            if st != OK:
                return -1, st
            if r < 0:
                a = la
                b = lb
                continue
            descend = False
        # r is the result the top frame waits for
        t = top - 1
        if stk[t, 6] == 0:  # its low result: now the high pair
            stk[t, 5] = r
            stk[t, 6] = 1
            r, st = _resolve(op, stk[t, 3], stk[t, 4], nodes, utab, neg, ctab, cnt, limit)
            if st != OK:
                return -1, st
            if r < 0:
                a = stk[t, 3]
                b = stk[t, 4]
                descend = True
                continue
        n = mk(stk[t, 2], stk[t, 5], r, nodes, utab, cnt, limit)
        if n < 0:
            return -1, FULL if n == -1 else SIZE
        x = stk[t, 0]
        y = stk[t, 1]
        if x > y:
            x, y = y, x
        s = h2(x * 4 + op, y, mask)
        ctab[s, 0] = x * 4 + op
        ctab[s, 1] = y
        ctab[s, 2] = n
        top = t
        r = n
        if top == 0:
            return r, OK


@_jit
def rehash_computed(ctab, size):
    """The computed table's rows in a table of ``size`` rows (a power of two; a row that
    collides with one already moved is dropped)."""
    new = np.zeros((size, 3), dtype=np.int64)
    mask = size - 1
    for i in range(ctab.shape[0]):
        if ctab[i, 0] != 0:
            s = h2(ctab[i, 0], ctab[i, 1], mask)
            new[s, 0] = ctab[i, 0]
            new[s, 1] = ctab[i, 1]
            new[s, 2] = ctab[i, 2]
    return new


@_jit
def rehash_unique(nodes, n, size):
    """A unique table of ``size`` slots (a power of two) for nodes 2..n-1."""
    utab = np.zeros(size, dtype=np.int64)
    mask = size - 1
    for i in range(2, n):
        s = h3(nodes[i, 0], nodes[i, 1], nodes[i, 2], mask)
        while utab[s] != 0:
            s = (s + 1) & mask
        utab[s] = i
    return utab


@_jit
def probability(nodes, root, p, value, done, epoch, stk):
    """P(f = 1) of node ``root`` for independent levels with P(x_v = 1) = p[v], by the
    Shannon expansion over the nodes below it, children first, with ``BDD.probability``'s
    expression per node, so the same result to the last bit. Only the nodes below ``root``
    are visited (a depth-first walk on ``stk``, one frame per level): ``done[n] == epoch``
    marks the nodes of this call whose ``value`` is known, so the work arrays serve every
    call without being cleared."""
    if root < 2:
        return float(root)
    value[0] = 0.0
    value[1] = 1.0
    stk[0] = root
    top = 1
    while top > 0:
        n = stk[top - 1]
        a = nodes[n, 1]
        b = nodes[n, 2]
        if a >= 2 and done[a] != epoch:
            stk[top] = a
            top += 1
            continue
        if b >= 2 and done[b] != epoch:
            stk[top] = b
            top += 1
            continue
        pv = p[nodes[n, 0]]
        value[n] = pv * value[b] + (1.0 - pv) * value[a]
        done[n] = epoch
        top -= 1
    return value[root]
