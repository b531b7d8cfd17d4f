"""Fault trees as queries of the system graph: one per occurrence cell, one per hazard.

A cell's top event "this failure happens somewhere in the vehicle" (paper Section 4.4) is an
OR over the owners of its causing sub-system instances — every actuator (stand-by ones
included) for a per-actuator case, every channel for a per-channel one, the vehicle for a
shared part — each an OR of its instances the failure case marks. With independent basic
events this is exactly the paper's Eq. 11 and Eq. 12; the engine evaluates the tree exactly,
so the same code handles votes, common cause and any tree a study writes itself. A sub-system
that is a vote (``MooN``) is an atleast gate over its units with a beta-factor common cause.

Basic-event probabilities follow the paper's convention: a rate per hour is the probability
of failure within one hour of operation, so a cell's top-event probability is "per hour".

The loss-of-function hazard of a redundant scheme (:func:`hazard_tree`) is what the paper
leaves out: at some position fewer than the needed channels work (for a stand-by pair: both
lost), the later failures within an exposure time after the first, with common cause among
like-named sub-systems of the channels (β for identical channels, a lower β for dissimilar
ones).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import networkx as nx

from fmea.faulttree import FaultTree, importance
from fmea.model import system as S

#: The mission time behind the paper's "probability per hour".
MISSION_TIME_H = 1.0

#: The two frequencies the toolkit computes, as every output names them. The loss-of-function
#: hazards (and a hazard log's exposure-window convention) use the first: the rate at which
#: a first failure strikes times the probability that the rest fails within the exposure
#: window it opens. A study's own trees report the second, the Vesely failure frequency: the
#: rate of first system failure of a non-repairable system.
EXPOSURE_FREQUENCY = "exposure-window frequency Σλᵢ·P(top | i failed)"
VESELY_FREQUENCY = "Vesely frequency Σλᵢ·[P(top | i failed) − P(top | i working)]"


def actuator_probability(rates_per_h: Iterable[float]) -> float:
    """Probability that an actuator suffers a failure mode: paper Eq. 11,
    P_actuator = 1 − Π(1 − p_i) over the sub-systems marked in Table 9."""
    product = 1.0
    for p in rates_per_h:
        product *= 1.0 - p
    return 1.0 - product


def vehicle_probability(p_actuator: float, n: int) -> float:
    """Probability that at least one of n actuators suffers it: paper Eq. 12,
    P_vehicle = 1 − (1 − P_actuator)^n (≈ n · P_actuator)."""
    return 1.0 - (1.0 - p_actuator) ** n


def exposure_unavailability(rate_per_h: float, exposure_h: float) -> float:
    """Probability that a part with a constant failure rate fails within an exposure time:
    q = 1 − exp(−λT) (≈ λT when λT ≪ 1; never above 1, and exact where λT is not small)."""
    return -math.expm1(-rate_per_h * exposure_h)


def exposure_frequency_per_h(tree: FaultTree) -> float:
    """Frequency per hour of a top event that needs several failures within an exposure time
    (a failure that goes unrepaired for T hours): f = Σ_i λ_i · P(top | i failed), each basic
    event's probability being its unavailability over T (:func:`exposure_unavailability`).

    Each term is the rate at which event i strikes a working system times the probability
    that the rest of the system fails within the window it opens. For two channels A and S,
    f = λ_A q_S + λ_S q_A (+ λ_ccf for a common cause), the standard two-failure hazard with
    exposure time. Unlike the Vesely frequency Σ λ_i · Birnbaum_i — the rate of *first*
    system failure of a non-repairable system, which falls to 0 as T grows because the
    system has most likely failed already — it is non-decreasing in T, never 0 while some
    cut set can complete, and bounded by Σ λ_i. A second, unrelated loss completing inside
    the same window is counted from both windows (a term of order λ·q²): conservative.
    """
    from fmea.faulttree.analysis import compiled

    imp = importance(tree)
    nodes = compiled(tree).tree.nodes  # the events after common-cause expansion
    total = 0.0
    for eid, measures in imp.items():
        rate = nodes[eid].get("rate_per_h")
        if rate:
            total += float(rate) * measures.p_top_if_failed
    return total


def ccf_rate(rates: list[float], rule: str) -> float:
    """The rate that β multiplies for a common cause striking members of unequal rates."""
    if rule == "min":
        return min(rates)
    if rule == "max":
        return max(rates)
    return math.prod(rates) ** (1.0 / len(rates))


# --------------------------------------------------------------------------- cells


def _add_instance(tree: FaultTree, g: nx.DiGraph, eid: str, probability_of: Any, default_beta: float) -> str:
    """Add a sub-system instance to ``tree``: one basic event, or for a vote an atleast gate
    over its units with a beta-factor common-cause group among them. Returns its id."""
    d = g.nodes[eid]
    if eid in tree.nodes:
        return eid
    attrs = {"technology": d["technology"], "subsystem": d["subsystem"], "owner": d["owner"]}
    if d["vote_n"] <= 1:
        tree.add_basic_event(
            eid, probability=probability_of(d["rate_per_h"]), rate_per_h=d["rate_per_h"], label=d["label"], **attrs
        )
        return eid
    m, n = d["vote_m"], d["vote_n"]
    units = [f"{eid}/unit:{i}" for i in range(1, n + 1)]
    for i, u in enumerate(units, start=1):
        tree.add_basic_event(
            u,
            probability=probability_of(d["rate_per_h"]),
            rate_per_h=d["rate_per_h"],
            label=f"{d['label']}, unit {i} of {n}",
            **attrs,
        )
    fails_at = n - m + 1
    kind = "or" if fails_at == 1 else "and" if fails_at == n else "atleast"
    tree.add_gate(
        eid,
        kind,
        units,
        label=f"{d['label']} ({m}oo{n} vote fails)",
        k=fails_at if kind == "atleast" else None,
        **attrs,
    )
    beta = d["vote_beta"] if d["vote_beta"] is not None else default_beta
    if beta > 0:
        tree.add_ccf_group(f"{eid}/ccf", units, "beta-factor", [beta])
    return eid


def generated_cell_tree(g: nx.DiGraph, cell: str, beta_identical: float) -> FaultTree:
    """The tree the graph gives a cell (top event id = the cell id)."""
    d = g.nodes[cell]
    tree = FaultTree(name=f"{d['scheme']} / {d['failure']}")
    p_hour = lambda rate: rate * MISSION_TIME_H  # noqa: E731 - the paper's per-hour convention
    by_owner: dict[str, list[str]] = {}
    for e in S.cause_events(g, cell):
        by_owner.setdefault(g.nodes[e]["owner"], []).append(e)
    gates = []
    case_label = g.nodes[S.failure_id(d["failure"])]["label"]
    for owner, events in by_owner.items():
        ids = [_add_instance(tree, g, e, p_hour, beta_identical) for e in events]
        gid = f"{owner}/failure:{d['failure']}"
        od = g.nodes[owner]
        owner_text = (
            f"{od['technology']} actuator {od['position']} ({od['channel']})"
            if od["kind"] == "actuator"
            else f"{od['channel']} channel ({od['technology']})"
            if od["kind"] == "channel"
            else "shared by the vehicle"
        )
        tree.add_gate(gid, "or", ids, label=f"{case_label}: {owner_text}")
        gates.append(gid)
    tree.add_gate(cell, "or", gates, label=f"{case_label} — {d['scheme']}")
    tree.top = cell
    return tree


def cell_tree(g: nx.DiGraph, cell: str, beta_identical: float, user_trees: Mapping[str, FaultTree]) -> FaultTree:
    """The occurrence model of a cell: the study's own tree where one is declared for it,
    else the tree the graph gives."""
    model = g.nodes[cell].get("model", "generated")
    if model != "generated":
        return user_trees[g.nodes[model]["tree"]]
    return generated_cell_tree(g, cell, beta_identical)


# --------------------------------------------------------------------------- hazards


def _channel_events(g: nx.DiGraph, actuator: str) -> list[str]:
    """The sub-system instances whose failure loses a channel at a position: its actuator's,
    its channel's and the vehicle's shared ones (those some failure case marks)."""
    a = g.nodes[actuator]
    scheme = actuator.split("/", 1)[0].removeprefix("scheme:")
    channel = S.channel_id(scheme, a["channel"])
    vehicle_tech = f"{S.vehicle_id(scheme)}/{a['technology']}/"
    mine = [e for e in S.owned_events(g, channel) if g.nodes[e]["technology"] == a["technology"]]
    events = S.owned_events(g, actuator) + mine
    events += [e for e in S.owned_events(g, S.vehicle_id(scheme)) if e.startswith(vehicle_tech)]
    return events


def group_beta(g: nx.DiGraph, group: str, technologies: set[str], redundancy: Any) -> float:
    """β of a common-cause group where it couples parts of ``technologies``: the group's own,
    else ``beta_identical`` for parts of one technology and ``beta_dissimilar`` for parts of
    several (dissimilar redundancy)."""
    own = g.nodes[S.ccf_group_id(group)].get("beta")
    if own is not None:
        return float(own)
    return redundancy.beta_identical if len(technologies) == 1 else redundancy.beta_dissimilar


def couplings(g: nx.DiGraph, members: list[list[str]]) -> dict[str, list[tuple[int, str]]]:
    """Which common-cause groups couple one level of a redundant position — the channels of a
    scheme, or the actuators at one position — given each member's sub-system instances:
    group id → ``(member index, instance)`` of the members that have a part in it, for the
    groups at least two members have a part in. A vote (its units carry their own common
    cause) and a part the vehicle shares (one instance for all) couple nothing."""
    by_group: dict[str, list[tuple[int, str]]] = {}
    if len(members) < 2:
        return {}
    for k, events in enumerate(members):
        for e in events:
            d = g.nodes[e]
            if d["vote_n"] > 1 or d["scope"] == "per-vehicle":
                continue
            group = S.common_cause_group(g, e)
            if group is not None:
                by_group.setdefault(group, []).append((k, e))
    return {grp: items for grp, items in by_group.items() if len({k for k, _ in items}) >= 2}


def _hazard_levels(g: nx.DiGraph, hazard: str) -> list[tuple[str, list[str], list[list[str]]]]:
    """(tag, member nodes, each member's instances) of every level the hazard couples: the
    scheme's channels, then the actuators at each of its redundant positions."""
    scheme = g.nodes[hazard]["scheme"]
    chans = [c for c in g.successors(S.scheme_id(scheme)) if g.nodes[c].get("kind") == "channel"]
    levels = [(f"{S.scheme_id(scheme)}/channels", chans, [S.owned_events(g, c) for c in chans])]
    for pair in [p for p, _, k in g.in_edges(hazard, data="kind") if k == "lost_in"]:
        members = [a for a in g.successors(pair) if g.nodes[a].get("kind") == "actuator"]
        levels.append((pair, members, [S.owned_events(g, a) for a in members]))
    return levels


def hazard_ccf_groups(g: nx.DiGraph, hazard: str) -> list[str]:
    """The common-cause groups that couple some level of a hazard's channels, in order (empty:
    the channels share no common cause — declared by ``ccf = "none"``, or no group pairs
    their parts)."""
    seen: dict[str, None] = {}
    for _, _, members in _hazard_levels(g, hazard):
        for group in couplings(g, members):
            seen.setdefault(group, None)
    return list(seen)


def hazard_parts(g: nx.DiGraph, hazard: str) -> dict[str, list[str]]:
    """Per technology of a hazard's channels, the sub-systems a common-cause group could pair
    (those of its channels and actuators, votes and parts the vehicle shares left out)."""
    out: dict[str, list[str]] = {}
    for _, _, members in _hazard_levels(g, hazard):
        for events in members:
            for e in events:
                d = g.nodes[e]
                if d["vote_n"] > 1 or d["scope"] == "per-vehicle":
                    continue
                subs = out.setdefault(d["technology"], [])
                if d["subsystem"] not in subs:
                    subs.append(d["subsystem"])
    return out


def hazard_tree(g: nx.DiGraph, hazard: str, redundancy: Any, beta: float | None = None) -> FaultTree:
    """Fault tree of the loss-of-function hazard of a redundant scheme (see the module
    docstring). Each basic event's probability is its unavailability over the exposure time.
    At each level — the scheme's channels, the actuators at one position — each common-cause
    group (:func:`couplings`) that the parts of at least two members belong to gets one
    common-cause event: each coupled part keeps (1 − β)λ as its independent part, and the
    common event, which fails them all, has the rate β·λ_ccf with λ_ccf from ``ccf_rate_rule``
    over the coupled parts' rates (for identical parts simply λ: the standard beta-factor
    expansion); β is the group's (:func:`group_beta`), or ``beta`` for every group when given
    (0: the hazard without common cause). A part the channels really share (scope
    per-vehicle) is one event."""
    hd = g.nodes[hazard]
    scheme = hd["scheme"]
    redundancy_beta = redundancy.beta_identical  # a vote's own units are identical
    T = redundancy.exposure_time_h
    q = lambda rate: exposure_unavailability(rate, T)  # noqa: E731 - a one-line map, rate to probability
    tree = FaultTree(name=f"{scheme} / loss of function at a position")
    added: set[str] = set()
    chans = [c for c in g.successors(S.scheme_id(scheme)) if g.nodes[c].get("kind") == "channel"]
    mixed = any(len(g.nodes[c]["technologies"]) > 1 for c in chans)

    def coupled(groups: list[list[str]], tag: str) -> list[list[str]]:
        """Events of each member, with a CCF event for each common-cause group that couples them."""
        betas = {}
        for grp, items in couplings(g, groups).items():
            techs = _coupled_technologies(g, items) if mixed else {g.nodes[e]["technology"] for _, e in items}
            b = beta if beta is not None else group_beta(g, grp, techs, redundancy)
            if b > 0:
                betas[grp] = (b, items)
        split = {e: b for b, items in betas.values() for _, e in items}
        out: list[list[str]] = [[] for _ in groups]
        for k, channel_events in enumerate(groups):
            for e in channel_events:
                d = g.nodes[e]
                if d["vote_n"] > 1:  # a vote: its units and their own common cause, no group across channels
                    out[k].append(_add_instance(tree, g, e, q, redundancy_beta))
                    added.add(e)
                    continue
                is_shared = e in split
                eid = e + ("/independent" if is_shared else "")
                if eid not in added:
                    lam = d["rate_per_h"] * ((1.0 - split[e]) if is_shared else 1.0)
                    tree.add_basic_event(
                        eid,
                        probability=q(lam),
                        rate_per_h=lam,
                        label=d["label"],
                        technology=d["technology"],
                        subsystem=d["subsystem"],
                        owner=d["owner"],
                    )
                    added.add(eid)
                out[k].append(eid)
        for grp, (b, items) in betas.items():
            members = [e for _, e in items]
            cid = f"{tag}/ccf:{grp}"
            if cid not in added:
                lam = b * ccf_rate([g.nodes[m]["rate_per_h"] for m in members], redundancy.ccf_rate_rule)
                label = g.nodes[S.ccf_group_id(grp)]["label"]
                tree.add_basic_event(
                    cid,
                    probability=q(lam),
                    rate_per_h=lam,
                    label=f"Common cause: {label} of {len(members)} channels",
                    subsystem=g.nodes[members[0]]["subsystem"],
                    ccf_group=cid,
                    ccf_members=tuple(members),
                    beta=b,
                    ccf_keys=tuple((g.nodes[m]["technology"], g.nodes[m]["subsystem"]) for m in members),
                    ccf_rule=redundancy.ccf_rate_rule,
                )
                added.add(cid)
            for k in dict.fromkeys(k for k, _ in items):  # a channel of several technologies: once
                out[k].append(cid)
        return out

    shared_events = coupled([[e for e in S.owned_events(g, c)] for c in chans], f"{S.scheme_id(scheme)}/channels")
    vehicle = S.owned_events(g, S.vehicle_id(scheme))
    for e in vehicle:
        d = g.nodes[e]
        if e not in added:
            tree.add_basic_event(
                e,
                probability=q(d["rate_per_h"]),
                rate_per_h=d["rate_per_h"],
                label=d["label"],
                technology=d["technology"],
                subsystem=d["subsystem"],
                owner=d["owner"],
            )
            added.add(e)
    needed, n = hd["needed"], hd["n"]
    fails_at = n - needed + 1
    position_gates = []
    for pair in [p for p, _, k in g.in_edges(hazard, data="kind") if k == "lost_in"]:
        members = [a for a in g.successors(pair) if g.nodes[a].get("kind") == "actuator"]
        local = coupled([S.owned_events(g, a) for a in members], pair)
        lost = []
        for k, a in enumerate(members):
            tech = g.nodes[a]["technology"]
            ch = chans.index(S.channel_id(scheme, g.nodes[a]["channel"]))
            own_vehicle = [e for e in vehicle if g.nodes[e]["technology"] == tech]
            channel_node = chans[ch]
            own_channel = shared_events[ch]
            if len(g.nodes[channel_node]["technologies"]) > 1:
                own_channel = [e for e in own_channel if _fails_part(tree, g, e, channel_node, tech)]
            gid = f"{a}/lost"
            tree.add_gate(
                gid,
                "or",
                local[k] + own_channel + own_vehicle,
                label=f"{tech} {g.nodes[a]['position']} ({g.nodes[a]['channel']}) lost",
            )
            lost.append(gid)
        gid = f"{pair}/lost"
        kind = "and" if fails_at == n else "or" if fails_at == 1 else "atleast"
        what = "Both channels lost" if n == 2 and needed == 1 else f"Fewer than {needed} of {n} channels working"
        tree.add_gate(
            gid, kind, lost, label=f"{what} at {g.nodes[pair]['position']}", k=fails_at if kind == "atleast" else None
        )
        position_gates.append(gid)
    tree.add_gate(hazard, "or", position_gates, label=hd["label"])
    tree.top = hazard
    return tree


def _coupled_technologies(g: nx.DiGraph, items: list[tuple[int, str]]) -> set[str]:
    """The technologies a common-cause group couples at one level of a scheme with a technology
    per position group, for its β: one technology where two members have a part of it in the
    group (identical parts are coupled somewhere, as the rear bogie's HSA over an HSA stand-by),
    else every technology of the coupled parts."""
    members: dict[str, set[int]] = {}
    for k, e in items:
        members.setdefault(g.nodes[e]["technology"], set()).add(k)
    identical = [t for t, ks in members.items() if len(ks) >= 2]
    return {identical[0]} if identical else set(members)


def _fails_part(tree: FaultTree, g: nx.DiGraph, event: str, channel: str, tech: str) -> bool:
    """Whether ``event`` of a hazard tree (a channel part's instance, its independent part, or
    a common-cause event) fails the part of ``tech`` of ``channel``: in a channel whose
    technology differs by position group, an actuator depends on its own technology's
    channel parts only."""
    members = tree.nodes[event].get("ccf_members") if event in tree.nodes else None
    parts = members if members else (event.removesuffix("/independent"),)
    return any(g.nodes[m]["owner"] == channel and g.nodes[m]["technology"] == tech for m in parts)


# --------------------------------------------------------------------------- hazard-log trees

_RESERVED = frozenset({"kind", "probability", "rate_per_h", "label", "type", "children", "k", "state", "location"})


def union_tree(
    top: str, label: str, parts: Iterable[tuple[FaultTree, str]], exposure_h: float | None = None
) -> FaultTree:
    """The OR of several trees as one tree, with id ``top``: a node two trees share is one node
    (a failure that causes two of the causes is counted once). ``parts`` are ``(tree, prefix)``;
    a non-empty prefix namespaces a tree whose ids are its own (a study's own tree: ``tree:ID/``),
    the generated trees keep the graph's ids so that they meet on them.

    ``exposure_h`` ``None`` keeps every basic event's probability (the cells' per-hour
    convention, Eq. 11–12). A number puts every event with a rate on the exposure-window
    convention of the loss-of-function hazard — its probability the unavailability
    1 − e^(−λT) over ``exposure_h`` — and, where a loss-of-function tree splits a sub-system
    instance into an independent part (``…/independent``) and common causes, makes that
    instance in the other trees the OR of those parts: one physical failure, not two.
    Two trees that define one id differently are a :class:`~fmea.errors.FaultTreeError`."""
    from fmea.errors import FaultTreeError

    out = FaultTree(name=label)
    defined: dict[str, dict[str, Any]] = {}
    tops = []

    def convert(d: dict[str, Any]) -> dict[str, Any]:
        d = dict(d)
        if exposure_h is not None and d.get("kind") == "basic" and d.get("rate_per_h") is not None:
            d["probability"] = exposure_unavailability(float(d["rate_per_h"]), exposure_h)
        return d

    def same(a: dict[str, Any], b: dict[str, Any]) -> bool:
        keys = ("kind", "type", "children", "k", "state", "rate_per_h")
        if any(a.get(k) != b.get(k) for k in keys):
            return False
        pa, pb = a.get("probability"), b.get("probability")
        return (
            pa is None
            and pb is None
            or (pa is not None and pb is not None and math.isclose(pa, pb, rel_tol=1e-12, abs_tol=1e-300))
        )

    groups: dict[str, Any] = {}
    for tree, prefix in parts:

        def name(n: str, p: str = prefix) -> str:
            return f"{p}{n}" if p else n

        g = tree._g
        for node in tree.reachable() | {m for grp in tree.ccf_groups.values() for m in grp.members}:
            if node not in g or "kind" not in g.nodes[node]:
                continue
            d = convert(g.nodes[node])
            if d["kind"] == "gate":
                d["children"] = [name(c) for c in d["children"]]
            nid = name(node)
            if nid in defined:
                if not same(defined[nid], d):
                    raise FaultTreeError(
                        f"{top}: {nid}",
                        "defined differently by two of the hazard's causes' trees; "
                        "give the nodes of a study's own tree ids of their own",
                    )
                continue
            defined[nid] = d
        for gid, grp in tree.ccf_groups.items():
            new_id = name(gid)
            if new_id in groups:
                continue
            groups[new_id] = (grp, [name(m) for m in grp.members])
        tops.append(name(str(tree.top)))
    if exposure_h is not None:  # one physical failure: the instance as its independent part OR its common causes
        ccf_of: dict[str, list[str]] = {}
        for nid, d in defined.items():
            for member in d.get("ccf_members") or ():
                ccf_of.setdefault(str(member), []).append(nid)
        for nid in [n for n, d in defined.items() if d["kind"] == "basic" and f"{n}/independent" in defined]:
            d = defined[nid]
            defined[nid] = {
                "kind": "gate",
                "type": "or",
                "children": [f"{nid}/independent", *ccf_of.get(nid, [])],
                "label": d.get("label", nid),
                **{k: v for k, v in d.items() if k not in _RESERVED},
            }
    for nid, d in defined.items():
        extra = {k: v for k, v in d.items() if k not in _RESERVED}
        if d["kind"] == "basic":
            out.add_basic_event(
                nid, probability=d["probability"], rate_per_h=d.get("rate_per_h"), label=d.get("label", ""), **extra
            )
        elif d["kind"] == "house":
            out.add_house_event(nid, d["state"], label=d.get("label", ""), **extra)
        else:
            out.add_gate(nid, d["type"], d["children"], label=d.get("label", ""), k=d.get("k"), **extra)
    for gid, (grp, members) in groups.items():
        prob = grp.probability
        if exposure_h is not None and grp.rate_per_h is not None:
            prob = exposure_unavailability(float(grp.rate_per_h), exposure_h)
        out.add_ccf_group(gid, members, grp.model, grp.factors, prob, grp.rate_per_h, grp.label, **grp.attrs)
    out.add_gate(top, "or", list(dict.fromkeys(tops)), label=label)
    out.top = top
    return out
