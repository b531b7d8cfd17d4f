"""The values a gate's event children fix below it, so that a module's diagram is built from
smaller ones.

In ``x OR F`` only the part of ``F`` where ``x`` is false matters: ``x OR F = x OR F[x := 0]``;
dually ``x AND F = x AND F[x := 1]`` (Shannon's expansion on ``x``). Applied from the top of a
module down, each gate's sub-functions can be built with the variables that an ancestor AND or
OR gate has as direct children replaced by those constants (a module's variables are its
events and the pseudo-variables of its sub-modules; "events" below means both). The function of the module is
unchanged — the diagram of its root is the same canonical diagram — but the intermediate
diagrams are smaller and some gates need not be built at all: in ``x OR (x AND G)`` the AND is
false under ``x := 0`` and ``G`` is never built. (On the public ``200_event`` model its one
large module makes about 5 000 nodes instead of 113 000.)

The substitution is only made where it is exact whatever else the tree does: a gate ``n`` is
built under an ancestor ``a``'s values only when every gate on the way from ``a`` down to ``n``
has exactly one parent in the module, so that ``n``'s function is only ever used inside
``a``'s child. The gates of a module that have one parent form a forest under that relation;
one depth-first walk stamps it with entry and exit dates, and an event's occurrence at ``n``
is replaced when ``n`` lies strictly inside the interval of the outermost AND or OR gate that
also has the event as a direct child. Only the outermost counts: the inner occurrences are
replaced by it, so they fix nothing of their own. Each gate is still built at most once, and
the cost is linear in the module's size (plus sorting each event's occurrences).

A gate is then **constant** when one of its children is fixed to its absorbing value (an AND
with a child fixed to false, an OR with one fixed to true), or, in turn, when a gate child is
constant at that value (and a NOT of a constant gate); the gates only such a gate uses are
not built.
"""

from __future__ import annotations

from fmea.faulttree.modules import AND, FALSE, NOT, OR, TRUE, Circuit
from fmea.faulttree.records import FrozenRecord


class SiblingFixing(FrozenRecord):
    """How to build one module's gates: ``build`` the gates to build, children first (the
    module's root last); ``fixed[n]`` maps the event children of gate ``n`` that an ancestor
    fixes to their constant (:data:`~fmea.faulttree.modules.FALSE` or
    :data:`~fmea.faulttree.modules.TRUE`); ``constant[n]`` is the constant value of a gate
    found constant (it is in ``build`` but needs no diagram operation)."""

    _fields = ("build", "fixed", "constant")

    def __init__(self, build: list[int], fixed: dict[int, dict[int, int]], constant: dict[int, int]) -> None:
        object.__setattr__(self, "build", build)
        object.__setattr__(self, "fixed", fixed)
        object.__setattr__(self, "constant", constant)

    build: list[int]
    fixed: dict[int, dict[int, int]]
    constant: dict[int, int]


def sibling_fixing(c: Circuit, gates: list[int]) -> SiblingFixing:
    """The :class:`SiblingFixing` of the module whose gates are ``gates`` (children first, its
    root last, as :attr:`fmea.faulttree.modules.Module.gates`); every child of those gates
    that is not one of them is one of the module's variables (an event or a sub-module)."""
    op, kids = c.op, c.kids
    if len(gates) < 2:
        return SiblingFixing(list(gates), {}, {})
    inside = set(gates)
    parents: dict[int, int] = {}
    parent_of: dict[int, int] = {}
    occurrences: dict[int, list[int]] = {}  # variable -> the gates that have it as a child
    for n in gates:
        for h in kids[n]:
            if h in inside:
                parents[h] = parents.get(h, 0) + 1
                parent_of[h] = n
            elif h >= 2:
                seen = occurrences.setdefault(h, [])
                if not seen or seen[-1] != n:
                    seen.append(n)
    shared = [x for x, at in occurrences.items() if len(at) > 1]
    if not shared:
        return SiblingFixing(list(gates), {}, {})

    children: dict[int, list[int]] = {}
    for h, count in parents.items():
        if count == 1:
            children.setdefault(parent_of[h], []).append(h)
    enter: dict[int, int] = {}
    leave: dict[int, int] = {}
    clock = 0
    for root in (n for n in gates if parents.get(n, 0) != 1):
        stack = [(root, 0)]
        enter[root] = clock
        clock += 1
        while stack:
            n, i = stack[-1]
            below = children.get(n, ())
            if i < len(below):
                stack[-1] = (n, i + 1)
                h = below[i]
                enter[h] = clock
                clock += 1
                stack.append((h, 0))
            else:
                stack.pop()
                leave[n] = clock
                clock += 1

    fixed: dict[int, dict[int, int]] = {}
    for x in shared:
        outer = -1
        for n in sorted(occurrences[x], key=enter.__getitem__):
            if outer >= 0 and enter[outer] < enter[n] < leave[outer]:
                fixed.setdefault(n, {})[x] = TRUE if op[outer] == AND else FALSE
            else:
                outer = n if op[n] in (AND, OR) else -1
    if not fixed:
        return SiblingFixing(list(gates), {}, {})

    constant: dict[int, int] = {}
    for n in gates:
        t = op[n]
        if t == NOT:
            h = kids[n][0]
            if h in constant:
                constant[n] = TRUE - constant[h]
            continue
        if t not in (AND, OR):
            continue
        absorbing = FALSE if t == AND else TRUE
        values = fixed.get(n)
        if (values is not None and absorbing in values.values()) or any(constant.get(h) == absorbing for h in kids[n]):
            constant[n] = absorbing

    needed = {gates[-1]}
    for n in reversed(gates):
        if n in needed and n not in constant:
            needed.update(h for h in kids[n] if h in inside)
    return SiblingFixing([n for n in gates if n in needed], fixed, constant)
