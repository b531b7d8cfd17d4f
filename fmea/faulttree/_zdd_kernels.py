"""The compiled kernels of :mod:`fmea.faulttree.zdd_fast` (numba; module-level functions so
that numba can cache them on disk). Imported only by :func:`fmea.faulttree.zdd_fast._load`."""

import numba
import numpy as np

OK, FULL, SIZE = 0, 1, 2

_jit = numba.njit(cache=True, nogil=True)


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
def mk(v, lo, hi, zvar, zlo, zhi, utab, cnt, limit):
    """Node v ? hi : lo (zero-suppressed), or -1 when a table is full, -2 past
    the size limit."""
    if hi == 0:
        return lo
    mask = utab.size - 1
    s = h3(v, lo, hi, mask)
    while True:
        n = utab[s]
        if n < 0:
            break
        if zvar[n] == v and zlo[n] == lo and zhi[n] == hi:
            return n
        s = (s + 1) & mask
    n = cnt[0]
    if n > limit:
        return -2
    if n >= zvar.size or 2 * (n + 1) > utab.size:
        return -1
    zvar[n] = v
    zlo[n] = lo
    zhi[n] = hi
    utab[s] = n
    cnt[0] = n + 1
    return n


@_jit
def memo_get(a, b, wa, wb, wr):
    mask = wa.size - 1
    s = h2(a, b, mask)
    while True:
        if wa[s] < 0:
            return -1
        if wa[s] == a and wb[s] == b:
            return wr[s]
        s = (s + 1) & mask


@_jit
def memo_put(a, b, r, wa, wb, wr, cnt):
    """False when the memo is full (the caller grows it)."""
    if 2 * (cnt[1] + 1) > wa.size:
        return False
    mask = wa.size - 1
    s = h2(a, b, mask)
    while wa[s] >= 0:
        s = (s + 1) & mask
    wa[s] = a
    wb[s] = b
    wr[s] = r
    cnt[1] += 1
    return True


@_jit
def has_empty(f, zlo):
    while f >= 2:
        f = zlo[f]
    return f == 1


@_jit
def without(f, g, zvar, zlo, zhi, utab, wa, wb, wr, cnt, limit, stk):
    """f \\ g as in ZDD.without; returns (result, status)."""
    top = 0
    a = f
    b = g
    while True:
        r = -1
        key_a = 0
        key_b = 0
        v = 0
        while True:
            if a == 0 or b == 0:
                r = a
                break
            if a == b or b == 1:
                r = 0
                break
            if a == 1:
                r = 0 if has_empty(b, zlo) else 1
                break
            v = zvar[a]
            if zvar[b] < v:
                b = zlo[b]
                continue
            r = memo_get(a, b, wa, wb, wr)
            if r < 0:
                stk[top, 0] = 0
                stk[top, 1] = a
                stk[top, 2] = b
                stk[top, 3] = v
                stk[top, 4] = zhi[a]
                if zvar[b] == v:
                    stk[top, 5] = zhi[b]
                    stk[top, 6] = zlo[b]
                    b = zlo[b]
                else:
                    stk[top, 5] = b
                    stk[top, 6] = -1
                top += 1
                a = zlo[a]
                continue
            break
        while True:
            if top == 0:
                return r, OK
            top -= 1
            stage = stk[top, 0]
            key_a = stk[top, 1]
            key_b = stk[top, 2]
            v = stk[top, 3]
            x = stk[top, 4]
            y = stk[top, 5]
            g0 = stk[top, 6]
            if stage == 0:
                stk[top, 0] = 1
                stk[top, 4] = r
                top += 1
                a = x
                b = y
                break
            if stage == 1 and g0 >= 0:
                stk[top, 0] = 2
                stk[top, 6] = -1
                top += 1
                a = r
                b = g0
                break
            n = mk(v, x, r, zvar, zlo, zhi, utab, cnt, limit)
            if n < 0:
                return -1, FULL if n == -1 else SIZE
            if not memo_put(key_a, key_b, n, wa, wb, wr, cnt):
                return -1, FULL
            r = n


@_jit
def minsol(bvar, blo, bhi, root, flip, memo, zvar, zlo, zhi, utab, wa, wb, wr, cnt, limit, stk, wstk):
    """MinSol(root) as in _minimal_solutions_all; returns (result, status)."""
    top = 0
    n = root
    while True:  # node n: its low part first
        f0 = bhi[n] if flip[bvar[n]] else blo[n]
        low = f0 if f0 < 2 else memo[f0]
        if low < 0:
            stk[top, 0] = n
            stk[top, 1] = -1
            top += 1
            n = f0
            continue
        while True:  # low known: the high part
            g1 = blo[n] if flip[bvar[n]] else bhi[n]
            high = g1 if g1 < 2 else memo[g1]
            if high < 0:
                stk[top, 0] = n
                stk[top, 1] = low
                top += 1
                n = g1
                break
            while True:  # both known: build, hand upwards
                v = bvar[n]
                if high == 0 or low == 1 or high == low:
                    w = 0
                elif low == 0:
                    w = high
                else:
                    w, st = without(high, low, zvar, zlo, zhi, utab, wa, wb, wr, cnt, limit, wstk)
                    if st != OK:
                        return -1, st
                if w == 0:
                    r = low
                else:
                    r = mk(v, low, w, zvar, zlo, zhi, utab, cnt, limit)
                    if r < 0:
                        return -1, FULL if r == -1 else SIZE
                memo[n] = r
                if top == 0:
                    return r, OK
                top -= 1
                n = stk[top, 0]
                x = stk[top, 1]
                if x < 0:
                    low = r
                    break
                low = x
                high = r


@_jit
def rehash_unique(zvar, zlo, zhi, n, size):
    utab = np.full(size, -1, dtype=np.int64)
    mask = size - 1
    for i in range(2, n):
        s = h3(zvar[i], zlo[i], zhi[i], mask)
        while utab[s] >= 0:
            s = (s + 1) & mask
        utab[s] = i
    return utab


@_jit
def rehash_memo(wa, wb, wr, size):
    na = np.full(size, -1, dtype=np.int64)
    nb = np.zeros(size, dtype=np.int64)
    nr = np.zeros(size, dtype=np.int64)
    mask = size - 1
    for i in range(wa.size):
        if wa[i] >= 0:
            s = h2(wa[i], wb[i], mask)
            while na[s] >= 0:
                s = (s + 1) & mask
            na[s] = wa[i]
            nb[s] = wb[i]
            nr[s] = wr[i]
    return na, nb, nr


@_jit
def minsol_limited(
    bvar,
    blo,
    bhi,
    root,
    k0,
    flip,
    weight,
    zm,
    ma,
    mb,
    mr,
    mcnt,
    zvar,
    zlo,
    zhi,
    utab,
    wa,
    wb,
    wr,
    cnt,
    limit,
    stk,
    wstk,
):
    """MinSol(root) with at most ``k0`` elements per set, as the order-limited loop of
    ``minimal_solutions``: memo on (node, k) in ``ma``/``mb``/``mr`` (its count in
    ``mcnt[1]``), ``weight[v]`` what level v adds to a set's order, ``flip[v]`` level v read
    as its complement, ``zm[n]`` f with every variable false at node n (-1: not known);
    returns (result, status)."""
    top = 0
    n = root
    k = k0
    r = _quick(n, k, bvar, blo, bhi, flip, zm, ma, mb, mr)
    if r >= 0:
        return r, OK
    while True:  # node n with budget k: its low part first
        v = bvar[n]
        f0 = bhi[n] if flip[v] else blo[n]
        low = _quick(f0, k, bvar, blo, bhi, flip, zm, ma, mb, mr)
        if low < 0:
            stk[top, 0] = 0
            stk[top, 1] = n
            stk[top, 2] = k
            top += 1
            n = f0
            continue
        while True:  # low known: the high part with the budget less v's weight
            kh = k - weight[bvar[n]]
            high = 0  # no set through this variable fits the order limit
            if kh >= 0:
                g1 = blo[n] if flip[bvar[n]] else bhi[n]
                high = _quick(g1, kh, bvar, blo, bhi, flip, zm, ma, mb, mr)
                if high < 0:
                    stk[top, 0] = 1
                    stk[top, 1] = n
                    stk[top, 2] = k
                    stk[top, 3] = low
                    top += 1
                    n = g1
                    k = kh
                    break  # descend into the high part
            while True:  # both known: build, memoise, hand upwards
                w, st = without(high, low, zvar, zlo, zhi, utab, wa, wb, wr, cnt, limit, wstk)
                if st != OK:
                    return -1, st
                r = mk(bvar[n], low, w, zvar, zlo, zhi, utab, cnt, limit)
                if r < 0:
                    return -1, FULL if r == -1 else SIZE
                if not memo_put(n, k, r, ma, mb, mr, mcnt):
                    return -1, FULL
                if top == 0:
                    return r, OK
                top -= 1
                n = stk[top, 1]
                k = stk[top, 2]
                if stk[top, 0] == 0:
                    low = r
                    break  # the parent's high part
                low = stk[top, 3]
                high = r


@_jit
def _quick(n, k, bvar, blo, bhi, flip, zm, ma, mb, mr):
    """The result for (n, k) when it needs no work: a terminal, the empty set only (k <= 0:
    f with every variable false), or memoised; else -1."""
    if n < 2:
        return n
    if k <= 0:
        m = n
        while m >= 2 and zm[m] < 0:
            m = bhi[m] if flip[bvar[m]] else blo[m]
        r = m if m < 2 else zm[m]
        m = n
        while m >= 2 and zm[m] < 0:  # memoise along the path
            zm[m] = r
            m = bhi[m] if flip[bvar[m]] else blo[m]
        return r
    return memo_get(n, k, ma, mb, mr)


@_jit
def min_order(root, zvar, zlo, zhi, weight, value, done, epoch, stk):
    """The smallest weighted order of a set of ZBDD ``root`` (1 << 60 for the empty
    family), visiting only the nodes below ``root`` (``done[n] == epoch``: ``value[n]``
    known in this call)."""
    big = 1 << 60
    if root < 2:
        return 0 if root == 1 else big
    stk[0] = root
    top = 1
    while top > 0:
        n = stk[top - 1]
        a = zlo[n]
        b = zhi[n]
        if a >= 2 and done[a] != epoch:
            stk[top] = a
            top += 1
            continue
        if b >= 2 and done[b] != epoch:
            stk[top] = b
            top += 1
            continue
        x = value[a] if a >= 2 else (0 if a == 1 else big)
        y = weight[zvar[n]] + (value[b] if b >= 2 else (0 if b == 1 else big))
        value[n] = x if x < y else y
        done[n] = epoch
        top -= 1
    return value[root]
