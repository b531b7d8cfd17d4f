"""The system graph: the study as one networkx graph with stable string ids on every node.

:func:`build_system_graph` is the only code that reads a :class:`~fmea.model.study.Study`'s
structure; the fault tree of every occurrence cell, the loss-of-function hazards, the
worksheet rows, the run specs of simulators and the cause texts are queries of this graph.

Node ids (every later view — fault trees, worksheet rows, workbook, report — carries them):

- ``position:w1-left`` — a position of the architecture, with its ``groups``;
  ``layout:both-sides`` — a layout, with edges ``includes`` to its positions;
- ``tech:HSA`` — a technology; ``tech:HSA/subsystem:valves`` — one of its sub-systems with
  ``rate_per_h``, ``scope`` and, for a vote, ``vote_m`` of ``vote_n`` units;
- ``failure:max-force-one`` — a failure case, with edges ``causes`` from the sub-systems whose
  failure produces it, ``targets`` to the positions it hits and ``assessed_in`` to conditions;
- ``condition:curve`` — a running condition;
- ``scheme:A3`` — a scheme (edge ``uses`` to its layout); ``scheme:A3/channel:standby`` — a
  channel; ``scheme:A3/actuator:w1-left/standby`` — an actuator (position, technology, role);
  ``scheme:A3/pair:w1-left`` — the channels at a position of a redundant scheme (``needed`` of
  ``n`` must work); ``scheme:A2/spring:w1-left`` — a parallel spring; ``scheme:C1/linkage:w1``
  — a passive linkage of a group; ``scheme:passive/rod:w1-left`` — the passive element at a
  position without actuator; ``scheme:X/vehicle`` — what the scheme's channels share;
- ``scheme:A1/failure:max-force-one`` — an occurrence cell (the top event of its tree), with
  ``causes`` edges from its basic events, e.g.
  ``scheme:A1/actuator:w1-left/active/subsystem:valves`` or
  ``scheme:A1/channel:active/subsystem:controller`` (each owned, edge ``has``, by its
  actuator, channel or the scheme's vehicle node);
- ``scheme:A3/hazard:loss-of-function`` — fewer than ``needed`` channels working at a position
  of a redundant scheme (both channels lost, for a stand-by pair);
- ``tree:ID`` — a study's own fault tree, with ``models`` edges to the cells and hazards it is
  the occurrence model of;
- ``ccf:controller`` — a common-cause group (``redundancy.ccf``: one per sub-system id under
  ``same-subsystem``, and each declared ``ccf_groups`` entry), with ``common_cause`` edges from
  the sub-systems it pairs; each sub-system node names its group in ``ccf_group`` (``None``:
  in none). The loss-of-function hazard couples the channels through these groups only.

Each node has ``kind`` and ``label``; edges have ``kind``.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import networkx as nx

if TYPE_CHECKING:
    from fmea.model.study import Scheme, Study

HAZARD = "loss-of-function"


def tech_id(tech: str) -> str:
    return f"tech:{tech}"


def subsystem_id(tech: str, subsystem: str) -> str:
    return f"tech:{tech}/subsystem:{subsystem}"


def failure_id(failure: str) -> str:
    return f"failure:{failure}"


def condition_id(condition: str) -> str:
    return f"condition:{condition}"


def position_id(position: str) -> str:
    return f"position:{position}"


def scheme_id(scheme: str) -> str:
    return f"scheme:{scheme}"


def channel_id(scheme: str, channel: str) -> str:
    return f"scheme:{scheme}/channel:{channel}"


def actuator_id(scheme: str, position: str, channel: str) -> str:
    return f"scheme:{scheme}/actuator:{position}/{channel}"


def pair_id(scheme: str, position: str) -> str:
    return f"scheme:{scheme}/pair:{position}"


def vehicle_id(scheme: str) -> str:
    return f"scheme:{scheme}/vehicle"


def cell_id(scheme: str, failure: str) -> str:
    """The occurrence cell of a scheme and failure case (the top event of its tree)."""
    return f"{scheme_id(scheme)}/failure:{failure}"


def hazard_id(scheme: str) -> str:
    return f"{scheme_id(scheme)}/hazard:{HAZARD}"


def tree_id(tree: str) -> str:
    return f"tree:{tree}"


def ccf_group_id(group: str) -> str:
    """The node of a common-cause group."""
    return f"ccf:{group}"


def event_id(owner: str, subsystem: str) -> str:
    """Basic-event id: the owning actuator, channel or vehicle node id plus the sub-system."""
    return f"{owner}/subsystem:{subsystem}"


def row_id(scheme: str, failure: str, condition: str) -> str:
    return f"{cell_id(scheme, failure)}/condition:{condition}"


def loss_of_function_text(needed: int, channels: int) -> str:
    """When a redundant position loses its function, in words — the one wording every output
    uses: both channels lost (a stand-by pair), all N channels lost (more stand-by channels),
    or fewer than M of N channels working (an M-out-of-N vote)."""
    if needed == 1:
        return "both channels lost" if channels == 2 else f"all {channels} channels lost"
    return f"fewer than {needed} of {channels} channels working"


def sil_text(sil: int | None, none: str = "THR") -> str:
    """A safety integrity level as outputs print it (``SIL 2``), ``none`` without one."""
    return f"SIL {sil}" if sil else none


def pair_beta(study: Study, scheme: Scheme) -> float:
    """The common-cause β of a scheme's redundant positions: lower for dissimilar channels."""
    r = study.redundancy
    return r.beta_identical if scheme.beta_identical else r.beta_dissimilar


# --------------------------------------------------------------------------- building


def build_system_graph(study: Study) -> nx.DiGraph:
    """The study as a directed graph (see the module docstring for the node ids)."""
    g = nx.DiGraph(study=study.meta.get("id", ""), input_hash=study.input_hash(), name=study.name)
    arch = study.architecture
    g.graph["vehicle"] = arch.label
    g.graph["vehicle_description"] = arch.description
    g.graph["drawing"] = dict(arch.drawing)
    for pos in arch.positions.values():
        g.add_node(position_id(pos.id), kind="position", label=pos.label, position=pos.id, groups=dict(pos.groups))
    for lay in arch.layouts.values():
        lid = f"layout:{lay.id}"
        g.add_node(
            lid, kind="layout", label=lay.label, layout=lay.id, linkage=lay.linkage, passive_element=lay.passive_element
        )
        for p in arch.select(lay.positions):
            g.add_edge(lid, position_id(p), kind="includes")
    for tech in study.technologies.values():
        t = tech_id(tech.id)
        g.add_node(
            t,
            kind="technology",
            label=tech.label,
            technology=tech.id,
            force_max_kN=tech.force_max_kN,
            description=tech.description,
        )
        for sub in tech.subsystems.values():
            s = subsystem_id(tech.id, sub.id)
            g.add_node(
                s,
                kind="subsystem",
                label=sub.label,
                technology=tech.id,
                subsystem=sub.id,
                rate_per_h=sub.rate_per_h,
                source=sub.source,
                scope=sub.scope,
                vote_m=sub.vote_m,
                vote_n=sub.vote_n,
                vote_beta=sub.vote_beta,
                ccf_group=None,
            )
            g.add_edge(t, s, kind="has")
    _add_common_cause(g, study)
    for cond in study.conditions.values():
        g.add_node(
            condition_id(cond.id),
            kind="condition",
            condition=cond.id,
            label=cond.label,
            short=cond.short,
            speed_kmh=cond.speed_kmh,
            radius_m=cond.radius_m,
            cant_deficiency_m_per_s2=cond.cant_deficiency_m_per_s2,
            transition_length_m=cond.transition_length_m,
            irregularity=cond.irregularity,
            hand=cond.hand,
        )
    for case in study.failures.values():
        f = failure_id(case.id)
        targets = arch.select(case.targets)
        g.add_node(
            f,
            kind="failure",
            failure=case.id,
            label=case.label,
            type=case.type,
            configuration=case.configuration,
            scope=case.scope,
            effect=case.effect,
            targets=list(targets),
            targets_all=case.targets == "all",
            detection_delay_s=case.detection_delay_s,
        )
        for tech_name, sub_names in case.subsystems.items():
            for sub_name in sub_names:
                g.add_edge(subsystem_id(tech_name, sub_name), f, kind="causes")
        for p in targets:
            g.add_edge(f, position_id(p), kind="targets")
        for cond_name in case.conditions:
            g.add_edge(f, condition_id(cond_name), kind="assessed_in")
    for scheme in study.schemes.values():
        _add_scheme(g, study, scheme)
    for tid, data in study.fault_trees.get("trees", {}).items():
        t = tree_id(tid)
        g.add_node(t, kind="tree", tree=tid, label=data["label"] or tid, data=data)
        for target in data["model_of"]:
            node = hazard_id(target["scheme"]) if target["hazard"] else cell_id(target["scheme"], target["failure"])
            g.add_edge(t, node, kind="models")
            g.nodes[node]["model"] = t
    index_kinds(g)
    return g


def _add_common_cause(g: nx.DiGraph, study: Study) -> None:
    """The common-cause groups of ``redundancy.ccf``: the declared ones, then (under
    ``same-subsystem``) one per sub-system id for the sub-systems no declared group holds."""
    red = study.redundancy
    g.graph["ccf"] = red.ccf
    for grp in red.ccf_groups:
        node = ccf_group_id(grp.id)
        g.add_node(
            node,
            kind="ccf_group",
            group=grp.id,
            label=grp.label or grp.id,
            beta=grp.beta,
            source=grp.source,
            declared=True,
            members=[f"{t}/{s}" for t, s in grp.members],
        )
        for t, s in grp.members:
            g.add_edge(subsystem_id(t, s), node, kind="common_cause")
            g.nodes[subsystem_id(t, s)]["ccf_group"] = grp.id
    if red.ccf != "same-subsystem":
        return
    for tech in study.technologies.values():
        for sub in tech.subsystems.values():
            s = subsystem_id(tech.id, sub.id)
            if g.nodes[s]["ccf_group"] is not None:
                continue
            node = ccf_group_id(sub.id)
            if node not in g:
                g.add_node(
                    node, kind="ccf_group", group=sub.id, label=sub.id, beta=None, source="", declared=False, members=[]
                )
            g.nodes[node]["members"].append(f"{tech.id}/{sub.id}")
            g.add_edge(s, node, kind="common_cause")
            g.nodes[s]["ccf_group"] = sub.id


def _add_scheme(g: nx.DiGraph, study: Study, scheme: Scheme) -> None:
    arch = study.architecture
    layout = arch.layouts[scheme.layout]
    positions = arch.select(layout.positions)
    s = scheme_id(scheme.id)
    g.add_node(
        s,
        kind="scheme",
        scheme=scheme.id,
        label=scheme.label,
        layout=scheme.layout,
        backup=scheme.backup,
        column=scheme.column,
        row=scheme.row,
        needed=scheme.needed,
        description=scheme.description,
        n_actuators=len(positions) * len(scheme.channels),
        positions=list(positions),
        dissimilar=scheme.dissimilar,
        parallel_spring_N_per_m=scheme.parallel_spring_N_per_m,
        bushing_stiffness_N_per_m=scheme.bushing_stiffness_N_per_m,
        passive_stiffness_N_per_m=scheme.passive_stiffness_N_per_m,
        detection_delay_s=scheme.detection_delay_s,
    )
    g.add_edge(s, f"layout:{scheme.layout}", kind="uses")
    linked: dict[str, list[str]] = {}
    if layout.linkage:
        for pos in arch.positions.values():
            name = pos.groups.get(layout.linkage)
            if name is not None:
                linked.setdefault(name, []).append(pos.id)
        linked = {
            name: members
            for name, members in linked.items()
            if any(m in positions for m in members) and any(m not in positions for m in members)
        }
    coupled = {m for members in linked.values() for m in members}
    for p in arch.positions:
        if p not in positions and p not in coupled:
            rod = f"{s}/rod:{p}"
            g.add_node(
                rod,
                kind="passive_element",
                label=f"{layout.passive_element or 'Passive element'} {p}",
                position=p,
                stiffness_N_per_m=scheme.passive_stiffness_N_per_m,
            )
            g.add_edge(s, rod, kind="has")
    if scheme.channels:
        v = vehicle_id(scheme.id)
        g.add_node(v, kind="vehicle", label=f"{scheme.id}: shared by the vehicle")
        g.add_edge(s, v, kind="has")
    for channel in scheme.channels:
        c = channel_id(scheme.id, channel.id)
        g.add_node(
            c,
            kind="channel",
            label=f"{channel.role} channel ({channel.technology_text})",
            channel=channel.id,
            role=channel.role,
            technology=channel.technology,
            technologies=list(channel.technologies),
            technology_text=channel.technology_text,
            technology_by_position={p: channel.technology_at(p) for p in positions},
            force_max_kN=channel.force_max_kN,
        )
        g.add_edge(s, c, kind="has")
        for tech in channel.technologies:
            g.add_edge(c, tech_id(tech), kind="instance_of")
        for p in positions:
            a = actuator_id(scheme.id, p, channel.id)
            tech = channel.technology_at(p)
            g.add_node(
                a,
                kind="actuator",
                label=f"{tech} {p} ({channel.id})",
                position=p,
                groups=dict(arch.positions[p].groups),
                technology=tech,
                role=channel.role,
                channel=channel.id,
                force_max_kN=channel.force_max_kN,
            )
            g.add_edge(c, a, kind="has")
            g.add_edge(a, tech_id(tech), kind="instance_of")
            g.add_edge(a, position_id(p), kind="at")
    for p in positions:
        if scheme.backup == "parallel-spring":
            sp = f"{s}/spring:{p}"
            g.add_node(
                sp,
                kind="spring",
                label=f"Parallel spring {p}",
                position=p,
                stiffness_N_per_m=scheme.parallel_spring_N_per_m,
            )
            g.add_edge(s, sp, kind="has")
        if scheme.backup == "redundant":
            pr = pair_id(scheme.id, p)
            g.add_node(
                pr,
                kind="redundant_position",
                label=f"Redundant channels at {p}",
                position=p,
                dissimilar=scheme.dissimilar,
                beta=pair_beta(study, scheme),
                needed=scheme.needed,
                n=len(scheme.channels),
            )
            g.add_edge(s, pr, kind="has")
            for channel in scheme.channels:
                g.add_edge(pr, actuator_id(scheme.id, p, channel.id), kind="member")
    for name, members in linked.items():
        lk = f"{s}/linkage:{name}"
        g.add_node(
            lk,
            kind="linkage",
            label=f"Passive linkage {name} (the actuated position moves the others)",
            group=name,
            group_kind=layout.linkage,
            positions=members,
        )
        g.add_edge(s, lk, kind="has")
    if not scheme.channels:
        return
    for case in study.failures.values():
        _add_cell(g, study, scheme, case.id)
    if scheme.backup == "redundant":
        h = hazard_id(scheme.id)
        n = len(scheme.channels)
        what = loss_of_function_text(scheme.needed, n)
        g.add_node(
            h,
            kind="hazard",
            scheme=scheme.id,
            label=f"Loss of function at a position ({what}) — {scheme.id}",
            needed=scheme.needed,
            n=n,
            dissimilar=scheme.dissimilar,
            beta=pair_beta(study, scheme),
            model="generated",
        )
        g.add_edge(s, h, kind="has")
        for p in positions:
            g.add_edge(pair_id(scheme.id, p), h, kind="lost_in")


def _owners(g: nx.DiGraph, scheme: Scheme, scope: str) -> list[tuple[str, str]]:
    """(owner node, technology) of the instances a scope puts in a scheme."""
    if scope == "per-vehicle":
        return [(vehicle_id(scheme.id), t) for ch in scheme.channels for t in ch.technologies]
    if scope == "per-channel":
        return [(channel_id(scheme.id, ch.id), t) for ch in scheme.channels for t in ch.technologies]
    return [
        (a, g.nodes[a]["technology"])
        for ch in scheme.channels
        for a in g.successors(channel_id(scheme.id, ch.id))
        if g.nodes[a].get("kind") == "actuator"
    ]


def _add_cell(g: nx.DiGraph, study: Study, scheme: Scheme, failure: str) -> None:
    case = study.failures[failure]
    cell = cell_id(scheme.id, failure)
    counted: set[str] = set()
    g.add_node(
        cell,
        kind="cell",
        scheme=scheme.id,
        failure=failure,
        label=f"{case.label} — {scheme.id}",
        model="generated",
        scope=case.scope,
    )
    g.add_edge(scheme_id(scheme.id), cell, kind="has")
    g.add_edge(cell, failure_id(failure), kind="of")
    by_scope: dict[str, list[tuple[str, str]]] = {}
    for ch in scheme.channels:
        for tech in ch.technologies:
            for sub_name in case.subsystems.get(tech, ()):
                sub = study.technologies[tech].subsystems[sub_name]
                by_scope.setdefault(sub.scope or case.scope, [])
    for scope in by_scope:
        for owner, tech in _owners(g, scheme, scope):
            for sub_name in case.subsystems.get(tech, ()):
                sub = study.technologies[tech].subsystems[sub_name]
                if (sub.scope or case.scope) != scope:
                    continue
                # a channel of several technologies has per-channel parts of each: one per technology
                shared_by_tech = scope == "per-vehicle" or (
                    scope == "per-channel" and len(g.nodes[owner]["technologies"]) > 1
                )
                key = f"{tech}/{sub_name}" if shared_by_tech else sub_name
                e = event_id(f"{owner}/{tech}" if shared_by_tech else owner, sub_name)
                if e not in g:
                    owner_label = (
                        g.nodes[owner]["label"] if scope != "per-vehicle" else f"{tech}, shared by the vehicle"
                    )
                    g.add_node(
                        e,
                        kind="event",
                        label=f"{sub.label}, {_owner_text(g, owner, tech, scope)}",
                        technology=tech,
                        subsystem=sub_name,
                        owner=owner,
                        scope=scope,
                        rate_per_h=sub.rate_per_h,
                        vote_m=sub.vote_m,
                        vote_n=sub.vote_n,
                        vote_beta=sub.vote_beta,
                        source_node=subsystem_id(tech, sub_name),
                    )
                    del owner_label
                    g.add_edge(owner, e, kind="has")
                g.add_edge(e, cell, kind="causes", key=key)
                counted.add(owner)
    g.nodes[cell]["n_counted"] = len(counted)


def _owner_text(g: nx.DiGraph, owner: str, tech: str, scope: str) -> str:
    d = g.nodes[owner]
    if d["kind"] == "actuator":
        return f"{tech} actuator {d['position']} ({d['channel']})"
    if d["kind"] == "channel":
        if len(d["technologies"]) > 1:
            where = ", ".join(p for p, t in d["technology_by_position"].items() if t == tech)
            return f"{d['channel']} channel, its {tech} actuators ({where})"
        return f"{d['channel']} channel ({tech})"
    return f"{tech}, shared by the vehicle"


# --------------------------------------------------------------------------- queries


def index_kinds(g: nx.DiGraph) -> None:
    """Index the graph's node ids by kind (in insertion order) in ``g.graph["kinds"]``, so that
    the queries below cost the size of what they return, not of the whole graph (a campaign of
    many schemes asks for each scheme's data). :func:`build_system_graph` calls it last; a graph
    changed afterwards must call it again."""
    kinds: dict[str, list[str]] = {}
    for n, d in g.nodes(data=True):
        kinds.setdefault(d.get("kind"), []).append(n)
    g.graph["kinds"] = kinds


def nodes_of_kind(g: nx.DiGraph, kind: str) -> Iterator[str]:
    """Node ids of one kind, in insertion order (from the kind index when the graph has one)."""
    index = g.graph.get("kinds")
    if index is not None:
        return iter(index.get(kind, ()))
    return (n for n, d in g.nodes(data=True) if d.get("kind") == kind)


def technologies(g: nx.DiGraph) -> list[dict[str, Any]]:
    """Every technology's node data (``technology`` id, ``label``, ``description``,
    ``force_max_kN``), in study order."""
    return [g.nodes[n] for n in nodes_of_kind(g, "technology")]


def subsystems(g: nx.DiGraph, tech: str) -> list[dict[str, Any]]:
    """A technology's sub-systems' node data (``subsystem`` id, ``label``, ``rate_per_h``,
    ``source``, ``scope``, vote), in study order."""
    return [g.nodes[n] for n in g.successors(tech_id(tech)) if g.nodes[n].get("kind") == "subsystem"]


def positions(g: nx.DiGraph) -> list[dict[str, Any]]:
    """Every position's node data (``position`` id, ``label``, ``groups``), in study order."""
    return [g.nodes[n] for n in nodes_of_kind(g, "position")]


def group_kinds(g: nx.DiGraph) -> list[str]:
    """Every group kind some position belongs to, in first-seen order."""
    seen: dict[str, None] = {}
    for p in positions(g):
        for kind in p["groups"]:
            seen.setdefault(kind, None)
    return list(seen)


def failure_cases(g: nx.DiGraph) -> list[dict[str, Any]]:
    """Every failure case's node data with what its edges say: ``subsystems`` (technology →
    the sub-systems whose failure causes it) and ``conditions`` (the conditions it is assessed
    in), in study order."""
    out = []
    for n in nodes_of_kind(g, "failure"):
        d = dict(g.nodes[n])
        causes: dict[str, list[str]] = {}
        for src, _, kind in g.in_edges(n, data="kind"):
            if kind == "causes":
                causes.setdefault(g.nodes[src]["technology"], []).append(g.nodes[src]["subsystem"])
        d["subsystems"] = causes
        d["conditions"] = conditions_of(g, d["failure"])
        out.append(d)
    return out


def conditions(g: nx.DiGraph) -> list[dict[str, Any]]:
    """Every running condition's node data (``condition`` id, ``label``, ``short``,
    ``speed_kmh``, ``radius_m`` (inf on straight track), cant deficiency, transition,
    irregularity, hand), in study order."""
    return [g.nodes[n] for n in nodes_of_kind(g, "condition")]


def schemes(g: nx.DiGraph, with_actuators: bool = True) -> list[str]:
    """Scheme ids in study order (those with actuators unless ``with_actuators`` is False)."""
    return [
        g.nodes[n]["scheme"] for n in nodes_of_kind(g, "scheme") if not with_actuators or g.nodes[n]["n_actuators"] > 0
    ]


def failures(g: nx.DiGraph) -> list[str]:
    """Failure case ids in study order."""
    return [g.nodes[n]["failure"] for n in nodes_of_kind(g, "failure")]


def actuators(g: nx.DiGraph, scheme: str) -> list[str]:
    """Actuator node ids of a scheme (all channels), in insertion order."""
    return [
        a
        for c in g.successors(scheme_id(scheme))
        if g.nodes[c].get("kind") == "channel"
        for a in g.successors(c)
        if g.nodes[a].get("kind") == "actuator"
    ]


def channels(g: nx.DiGraph, scheme: str) -> list[dict[str, Any]]:
    """The channels of a scheme (node data), in order."""
    return [g.nodes[n] for n in g.successors(scheme_id(scheme)) if g.nodes[n].get("kind") == "channel"]


def cells(g: nx.DiGraph) -> list[str]:
    """Occurrence cell ids: every scheme with actuators × every failure case, in study order."""
    return list(nodes_of_kind(g, "cell"))


def hazards(g: nx.DiGraph) -> list[str]:
    """Loss-of-function hazard ids of the redundant schemes, in study order."""
    return list(nodes_of_kind(g, "hazard"))


def conditions_of(g: nx.DiGraph, failure: str) -> list[str]:
    """The conditions a failure case is assessed in, in the case's order."""
    return [g.nodes[c]["condition"] for c in g.successors(failure_id(failure)) if g.nodes[c].get("kind") == "condition"]


def row_keys(g: nx.DiGraph) -> list[tuple[str, str, str]]:
    """(scheme, failure, condition) of every worksheet row, in study order."""
    return [
        (g.nodes[c]["scheme"], g.nodes[c]["failure"], cond)
        for c in cells(g)
        for cond in conditions_of(g, g.nodes[c]["failure"])
    ]


def common_cause_group(g: nx.DiGraph, event: str) -> str | None:
    """The common-cause group of a sub-system instance (its sub-system's), or ``None``."""
    return g.nodes[g.nodes[event]["source_node"]].get("ccf_group")


def common_cause_groups(g: nx.DiGraph) -> list[dict[str, Any]]:
    """Every common-cause group's node data (``group`` id, ``label``, ``beta`` or ``None``,
    ``source``, ``declared``, ``members`` as ``TECH/SUB``), declared ones first."""
    return [g.nodes[n] for n in nodes_of_kind(g, "ccf_group")]


def common_cause_text(g: nx.DiGraph) -> str:
    """Which parts of redundant channels share a common cause, in words (``redundancy.ccf``
    and the declared groups), for the report and summaries."""
    rule = g.graph.get("ccf", "same-subsystem")
    head = {
        "same-subsystem": "ccf = same-subsystem: the sub-systems of one id share a common cause",
        "declared": "ccf = declared: only the declared groups share a common cause",
        "none": "ccf = none: the channels are declared independent (no common cause between them)",
    }[rule]
    declared = [d for d in common_cause_groups(g) if d["declared"]]
    if not declared:
        return head
    groups = "; ".join(
        f"{d['group']} ({', '.join(d['members'])}" + (f", β {d['beta']:g}" if d["beta"] is not None else "") + ")"
        for d in declared
    )
    return f"{head}; declared groups: {groups}"


def cause_events(g: nx.DiGraph, cell: str) -> list[str]:
    """The basic events (sub-system instances) whose failure causes a cell, in order."""
    return [e for e, _, d in g.in_edges(cell, data=True) if d.get("kind") == "causes"]


def owned_events(g: nx.DiGraph, owner: str) -> list[str]:
    """The sub-system instances an actuator, channel or vehicle node owns."""
    return [e for e in g.successors(owner) if g.nodes[e].get("kind") == "event"]


def cause_text(g: nx.DiGraph, cell: str) -> tuple[str, str]:
    """The cause of a cell in words (sub-systems per technology by their labels, as the study
    writes them, and how many instances are counted) and the ids of the causing sub-systems."""
    d = g.nodes[cell]
    by_tech: dict[str, list[str]] = {}
    for e in cause_events(g, cell):
        ev = g.nodes[e]
        subs = by_tech.setdefault(ev["technology"], [])
        if ev["subsystem"] not in subs:
            subs.append(ev["subsystem"])
    text = "; ".join(
        f"{tech}: " + ", ".join(g.nodes[subsystem_id(tech, s)]["label"] for s in subs) for tech, subs in by_tech.items()
    )  # the study's labels as written (PMSM, 24 V)
    n = d.get("n_counted", 0)
    owners = {g.nodes[e]["scope"] for e in cause_events(g, cell)}
    if owners == {"per-actuator"}:
        where = f" (any of the {n} actuators)"
    elif owners == {"per-channel"}:
        where = f" (shared by a channel; {n} channel{'s' if n != 1 else ''})"
    elif owners == {"per-vehicle"}:
        where = " (shared by the vehicle)"
    else:
        where = f" ({n} actuators, channels or vehicle parts)"
    mixed = [
        o
        for o in dict.fromkeys(g.nodes[e]["owner"] for e in cause_events(g, cell))
        if g.nodes[o]["kind"] == "channel" and len(g.nodes[o]["technologies"]) > 1
    ]
    if mixed:
        where += (
            "; in a channel whose technology differs by position group each technology's channel part "
            "drives only its own actuators; the row is rated with every target of the case failed"
        )
    ids = " ".join(subsystem_id(tech, s) for tech, subs in by_tech.items() for s in subs)
    return text + where, ids


def scheme_data(g: nx.DiGraph, scheme: str) -> dict[str, Any]:
    """What a simulator needs to know of a scheme, as plain data."""
    d = g.nodes[scheme_id(scheme)]
    layout = g.nodes[f"layout:{d['layout']}"]
    linkages = [
        {"group": g.nodes[n]["group"], "group_kind": g.nodes[n]["group_kind"], "positions": g.nodes[n]["positions"]}
        for n in g.successors(scheme_id(scheme))
        if g.nodes[n].get("kind") == "linkage"
    ]
    return {
        "label": d["label"],
        "layout": d["layout"],
        "backup": d["backup"],
        "needed": d["needed"],
        "positions": list(d["positions"]),
        "position_groups": {p: dict(g.nodes[position_id(p)]["groups"]) for p in d["positions"]},
        "vehicle_positions": [g.nodes[n]["position"] for n in nodes_of_kind(g, "position")],
        "linkage": layout["linkage"],
        "linkages": linkages,
        "channels": [
            {
                "id": c["channel"],
                "role": c["role"],
                "technology": c["technology"] or None,
                "technology_by_position": dict(c["technology_by_position"]),
                "force_max_kN": c["force_max_kN"],
            }
            for c in channels(g, scheme)
        ],
        "parallel_spring_N_per_m": d["parallel_spring_N_per_m"],
        "bushing_stiffness_N_per_m": d["bushing_stiffness_N_per_m"],
        "passive_stiffness_N_per_m": d["passive_stiffness_N_per_m"],
    }


def detection_delay_s(g: nx.DiGraph, scheme: str, failure: str) -> float | None:
    """Time [s] from ``failure`` to the stand-by taking over in ``scheme``: the failure case's
    own, else the scheme's; ``None`` for a scheme without a stand-by (no switch-over)."""
    d = g.nodes[scheme_id(scheme)]
    if d["backup"] != "redundant":
        return None
    own = g.nodes[failure_id(failure)].get("detection_delay_s")
    return float(own if own is not None else d["detection_delay_s"])


def failure_data(g: nx.DiGraph, failure: str, scheme: str | None = None) -> dict[str, Any]:
    """What a simulator needs to know of a failure case, as plain data; in a redundant
    ``scheme`` also ``detection_delay_s``, the time the stand-by takes to take over."""
    d = g.nodes[failure_id(failure)]
    data = {
        "type": d["type"],
        "configuration": d["configuration"],
        "targets": [] if d["targets_all"] else list(d["targets"]),
        "label": d["label"],
    }
    delay = detection_delay_s(g, scheme, failure) if scheme is not None else None
    if delay is not None:
        data["detection_delay_s"] = delay
    return data


def condition_data(g: nx.DiGraph, condition: str) -> dict[str, Any]:
    """What a simulator needs to know of a running condition, as plain data (radius None on
    straight track)."""
    import math

    d = g.nodes[condition_id(condition)]
    return {
        "label": d["label"],
        "speed_kmh": d["speed_kmh"],
        "radius_m": d["radius_m"] if math.isfinite(d["radius_m"]) else None,
        "cant_deficiency_m_per_s2": d["cant_deficiency_m_per_s2"],
        "transition_length_m": d["transition_length_m"],
        "irregularity": d["irregularity"],
        "hand": d["hand"],
    }
