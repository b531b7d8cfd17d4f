"""What a candidate's exact evaluation gives without any severity: its occurrence cells, its
loss-of-function hazard, each hazard of the log, its parts and costs, and the lower bounds of
its RPN objectives — the trees of one shape evaluated once.

A candidate's occurrence depends on its scheme only through the layout, the back-up, the
channels (id, role, technology), the vote, the β between its channels and, for a candidate
equal to a declared scheme, that scheme's own trees and entries (:func:`structure_key`). Every
candidate of one key shares one :class:`Structure`: the one-scheme study of
:func:`fmea.model.designspace.candidate_study` built into its system graph and evaluated by
the same functions as ``fmea occurrence`` and ``fmea hazards``
(:func:`fmea.occurrence.cells.occurrence_results`, :func:`fmea.safetycase.hazardlog.assess_hazards`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from fmea.model import system as S
from fmea.model.designspace import Cost, DesignSpace, candidate_study
from fmea.occurrence.cells import OccurrenceCell, occurrence_results
from fmea.safetycase.hazardlog import assess_hazards
from fmea.worksheet import build_worksheet

if TYPE_CHECKING:
    from fmea.model.study import Scheme, Study


@dataclass(frozen=True)
class Parts:
    """What a candidate is made of: actuators and channels by technology, parallel springs,
    passive linkages (graph queries of its scheme)."""

    actuators: Mapping[str, int]
    channels: Mapping[str, int]
    springs: int
    linkages: int

    @property
    def n_actuators(self) -> int:
        return sum(self.actuators.values())


@dataclass(frozen=True)
class Structure:
    """The exact evaluation shared by the candidates of one :func:`structure_key`."""

    #: The occurrence cells by failure case (without their trees), in study order.
    cells: Mapping[str, OccurrenceCell]
    #: The loss-of-function frequency per hour (None without redundancy).
    loss_of_function_per_h: float | None
    #: Each hazard of the log assessed for the candidate: id → (frequency /h, tolerable /h or None).
    hazards: Mapping[str, tuple[float, float | None]]
    parts: Parts
    #: The worksheet rows without severity: (failure, condition, O, D, S override or None, flags).
    rows: tuple[tuple[str, str, int, int, int | None, str], ...]

    @property
    def targets_missed(self) -> list[str]:
        """The hazards whose frequency is over their tolerable rate."""
        return [h for h, (f, t) in self.hazards.items() if t is not None and f > t]


def structure_key(scheme: Scheme, beta: float | None, declared: str | None) -> tuple:
    """What a candidate's exact evaluation depends on (see the module docstring)."""
    return (
        scheme.layout,
        scheme.backup,
        scheme.needed,
        tuple((c.id, c.role, c.technology, c.at_positions) for c in scheme.channels),
        beta if scheme.backup == "redundant" else None,
        declared,
    )


def _parts(g: Any, sid: str) -> Parts:
    acts: dict[str, int] = {}
    for a in S.actuators(g, sid):
        t = g.nodes[a]["technology"]
        acts[t] = acts.get(t, 0) + 1
    chans: dict[str, int] = {}
    for c in S.channels(g, sid):
        for t in c["technologies"]:  # a channel of several technologies has each one's channel parts
            chans[t] = chans.get(t, 0) + 1
    kinds = [g.nodes[n].get("kind") for n in g.successors(S.scheme_id(sid))]
    return Parts(acts, chans, kinds.count("spring"), kinds.count("linkage"))


def evaluate_structure(
    study: Study, space: DesignSpace, scheme: Scheme, beta: float | None, declared: str | None
) -> Structure:
    """The exact evaluation of one candidate scheme (its id the declared scheme's when it
    equals one): its study built into a graph, every occurrence tree and hazard evaluated."""
    sid = scheme.id
    cs = candidate_study(study, space, {sid: (scheme, declared)}, beta if scheme.backup == "redundant" else None)
    g = S.build_system_graph(cs)
    occ = occurrence_results(cs, g)
    log = assess_hazards(cs, g, occ)
    cells = {c.failure: replace(c, analysis=None) for c in occ.cells}
    lof = occ.hazards[0].frequency_per_h if occ.hazards else None
    hazards = {a.hazard.id: (a.frequency_per_h, a.tolerable_per_h if a.causes else None) for a in log if a.causes}
    ws = build_worksheet(cs, {(c.scheme, c.failure): c for c in occ.cells}, {}, "", g)
    rows = tuple(
        (
            r.failure,
            r.condition,
            int(r.occurrence),
            int(r.detection),
            None if _na(r.severity) else int(r.severity),
            _own_flags(r.flags),
        )
        for r in ws.itertuples(index=False)
        if not _na(r.occurrence)
    )  # a row an engineer added has no cell
    return Structure(cells, lof, hazards, _parts(g, sid), rows)


def _na(value: Any) -> bool:
    try:
        return value is None or bool(value != value) or str(value) == "<NA>"
    except TypeError:
        return True


def _own_flags(flags: str) -> str:
    """A row's flags that do not depend on its severity (an override), without the note that
    it is not assessed yet."""
    return "; ".join(f for f in str(flags).split("; ") if f and not f.startswith("not assessed"))


def part_cost(cost: Cost, parts: Parts) -> float:
    """A candidate's cost: C = Σ_t c_actuator(t) · n_actuators(t) + Σ_t c_channel(t) ·
    n_channels(t) + c_spring · n_springs + c_linkage · n_linkages, in the cost's unit (a
    technology without a unit cost costs nothing; a channel whose technology differs by position
    group counts as a channel of each of its technologies)."""
    total = sum(cost.per_actuator.get(t, 0.0) * n for t, n in parts.actuators.items())
    total += sum(cost.per_channel.get(t, 0.0) * n for t, n in parts.channels.items())
    return total + cost.per_spring * parts.springs + cost.per_linkage * parts.linkages


def rpn_lower_bounds(structure: Structure) -> tuple[int, int, int]:
    """(total RPN, worst RPN, worst S) a candidate can have at best: Eq. 9, RPN = S × O × D,
    is monotone in S, and S ≥ 1 (a justified override fixes S), so every row's RPN is at least
    S_min × O × D with S_min = 1 where the severity is still to come."""
    rpns = [(s if s is not None else 1) * o * d for _, _, o, d, s, _ in structure.rows]
    worst_s = max((s if s is not None else 1 for *_, s, _ in structure.rows), default=1)
    return sum(rpns), max(rpns, default=0), worst_s
