"""The design space as study data (``design-space.toml``): choices, costs, objectives and
constraints, and how one option per choice becomes a scheme of the study.

A *candidate* is one option per choice. :func:`candidate_scheme` turns it into a
:class:`~fmea.model.study.Scheme` — the same dataclass ``schemes.toml`` is read into — so that
:func:`fmea.model.system.build_system_graph` and every query after it treat a candidate exactly
as a declared scheme; nothing here computes a result. A choice that does not apply to a
candidate (β or the detection delay of a scheme without redundancy, the spring stiffness of one
without a spring) takes no option there: the candidate's id leaves it out.

:func:`span_declared` is the space the study's declared schemes span (their layouts,
technologies and back-ups as choices), with the values that do not vary taken from them, so
that every declared scheme is one of its candidates.
"""

from __future__ import annotations

import itertools
import math
import re
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from fmea.errors import StudyError
from fmea.model import formats as F
from fmea.model.hazards import LOSS_OF_FUNCTION
from fmea.model.schema import key_error, suggestion, validate

if TYPE_CHECKING:
    from fmea.model.study import Scheme, Study

FILE = "design-space.toml"
CHOICE_KINDS = F.CHOICE_KINDS
BACKUP_KINDS = F.BACKUP_KINDS
#: Kinds whose options are texts (ids); the others are numbers.
TEXT_KINDS = ("layout", "technology", "backup")
#: Kinds that apply only to some back-ups: β and the detection delay to redundant candidates,
#: the spring stiffness to parallel-spring ones.
REDUNDANT_ONLY = ("beta", "detection_delay_s")
SPRING_ONLY = ("parallel_spring_N_per_m",)
#: Objectives that are not a cost or a hazard.
NAMED_OBJECTIVES = ("total_rpn", "worst_rpn", "actuators")
#: Objectives that need the severity of every row.
SEVERITY_OBJECTIVES = ("total_rpn", "worst_rpn")

_BACKUP = re.compile(r"^(?:(none)|(parallel-spring)|standby(?:\*(\d+))?(?::([A-Za-z0-9_.-]+))?|vote:(\d+)oo(\d+))$")
BACKUP_GRAMMAR = (
    "none, parallel-spring, standby, standby:TECH, standby*K, standby*K:TECH (K stand-by channels "
    "of TECH, default the active technology) or vote:MooN (N active channels, M must work)"
)


@dataclass(frozen=True)
class Backup:
    """A back-up option: its kind (:data:`BACKUP_KINDS`), for stand-by the number of stand-by
    channels and their technology ("" = the active one), for a vote M of N channels."""

    text: str
    kind: str
    standbys: int = 0
    standby_technology: str = ""
    needed: int = 1
    channels: int = 1


def parse_backup(text: str) -> Backup | None:
    """The back-up an option's text names (:data:`BACKUP_GRAMMAR`), or ``None``."""
    m = _BACKUP.match(text) if isinstance(text, str) else None
    if m is None:
        return None
    if m.group(1):
        return Backup(text, "none")
    if m.group(2):
        return Backup(text, "parallel-spring")
    if m.group(5):
        needed, n = int(m.group(5)), int(m.group(6))
        return Backup(text, "vote", needed=needed, channels=n)
    k = int(m.group(3)) if m.group(3) else 1
    return Backup(text, "standby", standbys=k, standby_technology=m.group(4) or "", channels=1 + k)


@dataclass(frozen=True)
class DesignChoice:
    """One choice: its id (in candidate ids), what it sets (:data:`CHOICE_KINDS`) and its options."""

    id: str
    kind: str
    options: tuple[Any, ...]
    label: str = ""
    #: A technology chosen per group of this kind of the positions: each option is then a
    #: :data:`TechnologyByGroup` (or one technology id where every group has the same).
    per_group: str = ""

    def option_text(self, option: Any) -> str:
        """An option as a candidate's id writes it (numbers in their shortest form, a
        technology per group as ``front:EHA+rear:HSA``)."""
        if isinstance(option, tuple):
            return "+".join(f"{name}:{tech}" for name, tech in option[1])
        return f"{option:g}" if isinstance(option, float) else str(option)


#: A technology per position group: (group kind, ((group, technology), …)).
TechnologyByGroup = tuple[str, tuple[tuple[str, str], ...]]


@dataclass(frozen=True)
class Cost:
    """A named cost: the unit cost of each part a candidate has."""

    id: str
    label: str = ""
    unit: str = ""
    per_actuator: Mapping[str, float] = field(default_factory=dict)
    per_channel: Mapping[str, float] = field(default_factory=dict)
    per_spring: float = 0.0
    per_linkage: float = 0.0


@dataclass(frozen=True)
class Constraints:
    """What a feasible candidate meets: every tolerable rate (``targets_met``), no flagged row,
    a worst severity, and upper bounds of objectives by name."""

    targets_met: bool = True
    no_flagged_rows: bool = False
    max_severity: int | None = None
    maximum: Mapping[str, float] = field(default_factory=dict)

    @property
    def need_severity(self) -> bool:
        """Whether checking them needs every row's severity."""
        return (
            self.no_flagged_rows or self.max_severity is not None or any(k in SEVERITY_OBJECTIVES for k in self.maximum)
        )


@dataclass(frozen=True)
class SchemeBase:
    """What every candidate has that no choice sets (``[scheme]``), with per-layout values."""

    layout: str = ""
    technology: str = ""
    backup: str = "none"
    force_max_kN: float | None = None
    parallel_spring_N_per_m: float = 0.0
    bushing_stiffness_N_per_m: float = 0.0
    passive_stiffness_N_per_m: float = 0.0
    detection_delay_s: float = 0.0
    beta: float | None = None
    layouts: Mapping[str, Mapping[str, float | None]] = field(default_factory=dict)


@dataclass(frozen=True)
class DesignSpace:
    """A design space: its choices (in the file's order), the base of every candidate, costs,
    objectives (all minimised), constraints, which back-ups a hazard limited to some schemes
    applies to, and where it came from (a file, or the declared schemes)."""

    choices: tuple[DesignChoice, ...]
    base: SchemeBase = SchemeBase()
    costs: Mapping[str, Cost] = field(default_factory=dict)
    objectives: tuple[str, ...] = ()
    constraints: Constraints = Constraints()
    hazard_backups: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    label: str = ""
    description: str = ""
    origin: str = ""
    #: The file's data as validated (what ``fmea diff`` and ``fmea export-study`` see).
    data: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def choice(self, kind: str) -> DesignChoice | None:
        return next((c for c in self.choices if c.kind == kind), None)

    @property
    def need_severity(self) -> bool:
        """Whether any objective or constraint needs the rows' severity (a simulation)."""
        return any(o in SEVERITY_OBJECTIVES for o in self.objectives) or self.constraints.need_severity


# --------------------------------------------------------------------------- reading


class _Fields:
    def __init__(self, path: Any) -> None:
        self.path = path

    def err(self, field_path: str, message: str) -> StudyError:
        return StudyError(f"{self.path}: {field_path}" if field_path else str(self.path), message)


def parse_design_space(path: Path | str, data: Mapping[str, Any]) -> dict[str, Any]:
    """The file's data validated against its schema (:data:`fmea.model.formats.DESIGN_SPACE`),
    defaults filled in; the checks against the study are :func:`design_space_of`'s."""
    return validate(F.DESIGN_SPACE.root, data, "", _Fields(path))


def design_space_of(study: Study, data: Mapping[str, Any], origin: str, fields: Any = None) -> DesignSpace:
    """The design space of validated file data, every reference checked against the study:
    layouts with positions, technologies, back-ups, cost technologies, objective and hazard
    names. Errors name ``origin`` (the file) and the field, or are ``fields``'s (a reader with
    ``err(field_path, message)``: a workbook's names the cell)."""
    f = fields if fields is not None else _Fields(origin)
    choices = []
    kinds: dict[str, str] = {}
    for cid, raw in data["choices"].items():
        where = f"choices.{cid}"
        kind = raw["kind"] or cid
        if kind not in CHOICE_KINDS:
            raise f.err(
                f"{where}.kind",
                f"the choice {cid!r} sets nothing known: give kind = one of "
                f"{', '.join(CHOICE_KINDS)}{suggestion(cid, list(CHOICE_KINDS))}",
            )
        if kind in kinds:
            raise f.err(where, f"sets {kind}, as choice {kinds[kind]!r} does: one choice per kind")
        kinds[kind] = cid
        options = []
        for i, opt in enumerate(raw["options"]):
            options.append(_option(study, f, kind, opt, f"{where}.options[{i}]"))
        texts = [DesignChoice(cid, kind, ()).option_text(o) for o in options]
        dup = next((t for t in texts if texts.count(t) > 1), None)
        if dup is not None:
            raise f.err(f"{where}.options", f"duplicate option {dup!r}")
        if raw["per_group"]:
            if kind != "technology":
                raise f.err(f"{where}.per_group", f"only a technology choice is made per group (this one sets {kind})")
            options = _per_group_options(study, f, raw["per_group"], options, f"{where}.per_group")
        choices.append(DesignChoice(cid, kind, tuple(options), raw["label"], raw["per_group"]))
    s = data["scheme"]
    layouts = {}
    for lid, values in s["layouts"].items():
        _check_layout(study, f, lid, f"scheme.layouts.{lid}")
        layouts[lid] = dict(values)
    base = SchemeBase(
        s["layout"],
        s["technology"],
        s["backup"],
        s["force_max_kN"],
        s["parallel_spring_N_per_m"],
        s["bushing_stiffness_N_per_m"],
        s["passive_stiffness_N_per_m"],
        s["detection_delay_s"],
        s["beta"],
        layouts,
    )
    _check_mixed_force(study, f, choices, base)
    for kind, value in (("layout", base.layout), ("technology", base.technology), ("backup", base.backup)):
        if kind in kinds:
            continue
        if not value:
            raise f.err(f"scheme.{kind}", f"missing: no choice sets the {kind}, so [scheme] must give it")
        _option(study, f, kind, value, f"scheme.{kind}")
    spring = kinds.get("parallel_spring_N_per_m") is not None or base.parallel_spring_N_per_m > 0
    backups = list(choices[[c.kind for c in choices].index("backup")].options) if "backup" in kinds else [base.backup]
    # every back-up here has been read by _option (above, or as a choice's option): none is None
    if any(cast(Backup, parse_backup(b)).kind == "parallel-spring" for b in backups) and not spring:
        raise f.err(
            "scheme.parallel_spring_N_per_m",
            "a parallel-spring back-up needs a positive stiffness: give it here or as a choice",
        )
    costs = {}
    for kid, raw in data["costs"].items():
        for part in ("per_actuator", "per_channel"):
            for tech, value in raw[part].items():
                if tech not in study.technologies:
                    raise key_error(
                        f,
                        f"costs.{kid}.{part}.{tech}",
                        f"unknown technology{suggestion(tech, list(study.technologies))} "
                        f"(known: {', '.join(study.technologies)})",
                    )
                if not (math.isfinite(value) and value >= 0):
                    raise f.err(f"costs.{kid}.{part}.{tech}", f"expected a cost >= 0, got {value!r}")
        costs[kid] = Cost(
            kid,
            raw["label"] or kid,
            raw["unit"],
            dict(raw["per_actuator"]),
            dict(raw["per_channel"]),
            raw["per_spring"],
            raw["per_linkage"],
        )
    hazards = study.hazard_log
    objectives = tuple(data["objectives"]["minimise"]) or default_objectives(study, costs)
    known = [*(f"cost:{k}" for k in costs), *(f"hazard:{h}" for h in hazards), *NAMED_OBJECTIVES]
    for i, name in enumerate(objectives):
        if name not in known:
            raise f.err(
                f"objectives.minimise[{i}]",
                f"unknown objective {name!r}{suggestion(name, known)} (expected one of {', '.join(known)})",
            )
    c = data["constraints"]
    for name in c["maximum"]:
        if name not in known:
            raise key_error(
                f,
                f"constraints.maximum.{name}",
                f"unknown objective{suggestion(name, known)} (expected one of {', '.join(known)})",
            )
    constraints = Constraints(c["targets_met"], c["no_flagged_rows"], c["max_severity"], dict(c["maximum"]))
    hazard_backups = {}
    for hid, raw in data["hazards"].items():
        if hid not in hazards:
            raise f.err(
                f"hazards.{hid}",
                f"unknown hazard{suggestion(hid, list(hazards))} (the hazard log has: {', '.join(hazards) or 'none'})",
            )
        hazard_backups[hid] = tuple(raw["backups"])
    return DesignSpace(
        tuple(choices),
        base,
        costs,
        objectives,
        constraints,
        hazard_backups,
        data["space"]["label"],
        data["space"]["description"],
        origin,
        dict(data),
    )


def default_objectives(study: Study, costs: Mapping[str, Cost]) -> tuple[str, ...]:
    """Every cost, every hazard with a tolerable rate, total and worst RPN, and the actuators."""
    hazards = [h.id for h in study.hazard_log.values() if h.has_target]
    return (*(f"cost:{k}" for k in costs), *(f"hazard:{h}" for h in hazards), "total_rpn", "worst_rpn", "actuators")


def _per_group_options(study: Study, f: _Fields, kind: str, techs: list[Any], where: str) -> list[Any]:
    """Every assignment of the technologies ``techs`` to the groups of ``kind``, in order: the
    ones that give every group one technology first, as that technology's id (the same design
    as a choice without groups), then the mixed ones as :data:`TechnologyByGroup`."""
    from fmea.bounds import MAX_DESIGN_OPTIONS
    from fmea.model.study import group_names

    arch = study.architecture
    names = group_names(arch, kind, where, f)
    missing = [p for p, pos in arch.positions.items() if kind not in pos.groups]
    if missing:
        raise f.err(where, f"position {missing[0]} is in no {kind}: every position needs one to choose per {kind}")
    n = len(techs) ** len(names)
    if n > MAX_DESIGN_OPTIONS:
        raise f.err(
            where,
            f"{len(techs)} technologies for {len(names)} groups make {n} options; a choice has at most "
            f"{MAX_DESIGN_OPTIONS} (a bound of the toolkit: docs/hostile-inputs.md)",
        )
    uniform: list[Any] = list(techs)
    mixed: list[Any] = [
        (kind, tuple(zip(names, combo))) for combo in itertools.product(techs, repeat=len(names)) if len(set(combo)) > 1
    ]
    return uniform + mixed


def _check_mixed_force(study: Study, f: _Fields, choices: list[DesignChoice], base: SchemeBase) -> None:
    """A channel of technologies rated differently needs its force: a force choice, ``[scheme]
    force_max_kN`` or one per layout."""
    tech = next((c for c in choices if c.kind == "technology" and c.per_group), None)
    if tech is None or any(c.kind == "force_max_kN" for c in choices) or base.force_max_kN is not None:
        return
    rated = {study.technologies[t].force_max_kN for o in tech.options if isinstance(o, tuple) for _, t in o[1]}
    if len(rated) < 2:
        return
    layout = next((c for c in choices if c.kind == "layout"), None)
    for lid in layout.options if layout is not None else (base.layout,):
        if base.layouts.get(lid, {}).get("force_max_kN") is None:
            raise f.err(
                "scheme.force_max_kN",
                f"missing: choice {tech.id!r} mixes technologies of different rated forces per {tech.per_group}; "
                f"give the force here or in [scheme.layouts.{lid}]",
            )


def _check_layout(study: Study, f: _Fields, lid: Any, where: str) -> None:
    arch = study.architecture
    if not isinstance(lid, str) or lid not in arch.layouts:
        raise f.err(
            where,
            f"unknown layout {lid!r}{suggestion(str(lid), list(arch.layouts))} (architecture.toml has: "
            f"{', '.join(arch.layouts)})",
        )
    if not arch.select(arch.layouts[lid].positions):
        raise f.err(where, f"layout {lid!r} has no positions: the passive vehicle is no candidate")


def _option(study: Study, f: _Fields, kind: str, option: Any, where: str) -> Any:
    """An option checked for its kind and the study."""
    if kind in TEXT_KINDS:
        if not isinstance(option, str):
            raise f.err(where, f"expected text (a {kind}), got {option!r}")
        if kind == "layout":
            _check_layout(study, f, option, where)
        elif kind == "technology":
            if option not in study.technologies:
                raise f.err(
                    where,
                    f"unknown technology {option!r}{suggestion(option, list(study.technologies))} "
                    f"(known: {', '.join(study.technologies)})",
                )
        else:
            b = parse_backup(option)
            if b is None:
                raise f.err(where, f"expected a back-up: {BACKUP_GRAMMAR}; got {option!r}")
            if b.standby_technology and b.standby_technology not in study.technologies:
                raise f.err(
                    where,
                    f"unknown technology {b.standby_technology!r}"
                    f"{suggestion(b.standby_technology, list(study.technologies))} (known: "
                    f"{', '.join(study.technologies)})",
                )
            if b.kind == "vote" and not 1 <= b.needed < b.channels:
                raise f.err(where, f"expected a vote M-out-of-N with 1 <= M < N, got {option!r}")
            if b.channels > 16:
                raise f.err(where, f"{b.channels} channels; a scheme has at most 16")
        return option
    if isinstance(option, bool) or not isinstance(option, (int, float)) or not math.isfinite(option):
        raise f.err(where, f"expected a number ({kind}), got {option!r}")
    value = float(option)
    if kind == "beta" and not 0.0 <= value <= 1.0:
        raise f.err(where, f"expected a β from 0 to 1, got {option!r}")
    if kind == "force_max_kN" and not 0.0 < value <= 10000.0:
        raise f.err(where, f"expected a force > 0 and <= 10000 kN, got {option!r}")
    if kind == "detection_delay_s":
        from fmea.bounds import MAX_DETECTION_DELAY_S

        if not 0.0 <= value <= MAX_DETECTION_DELAY_S:
            raise f.err(where, f"expected a delay from 0 to {MAX_DETECTION_DELAY_S:g} s, got {option!r}")
    if kind == "parallel_spring_N_per_m" and not value > 0:
        raise f.err(where, f"expected a positive stiffness, got {option!r}")
    if value < 0:
        raise f.err(where, f"expected a number >= 0, got {option!r}")
    return value


# --------------------------------------------------------------------------- candidates


def applies(kind: str, backup: Backup) -> bool:
    """Whether a choice of ``kind`` applies to a candidate with this back-up."""
    if kind in REDUNDANT_ONLY:
        return backup.kind in ("standby", "vote")
    if kind in SPRING_ONLY:
        return backup.kind == "parallel-spring"
    return True


def candidate_values(space: DesignSpace, picks: Mapping[str, Any]) -> dict[str, Any]:
    """Every kind's value of a candidate: its choices' picks (kind → option; ``None`` where a
    choice does not apply) over the space's base and its per-layout values."""
    b = space.base
    values: dict[str, Any] = {
        "layout": b.layout,
        "technology": b.technology,
        "backup": b.backup,
        "force_max_kN": b.force_max_kN,
        "parallel_spring_N_per_m": b.parallel_spring_N_per_m,
        "bushing_stiffness_N_per_m": b.bushing_stiffness_N_per_m,
        "passive_stiffness_N_per_m": b.passive_stiffness_N_per_m,
        "detection_delay_s": b.detection_delay_s,
        "beta": b.beta,
    }
    per_layout = b.layouts.get(picks.get("layout") or b.layout, {})
    for key, value in per_layout.items():
        if value is not None:
            values[key] = value
    for kind, value in picks.items():
        if value is not None:
            values[kind] = value
    backup = parse_backup(values["backup"])
    assert backup is not None  # checked when the space was read
    if backup.kind != "parallel-spring":
        values["parallel_spring_N_per_m"] = 0.0
    if backup.kind not in ("standby", "vote"):
        values["detection_delay_s"] = 0.0
        values["beta"] = None
    return values


def candidate_scheme(study: Study, values: Mapping[str, Any], scheme_id: str, label: str = "") -> Scheme:
    """The scheme a candidate's values (:func:`candidate_values`) make: the layout, the active
    channels of the technology, the back-up's channels (stand-by ones of their technology, or
    the N active channels of a vote), the channels named as ``schemes.toml`` names them by
    default (``active``, ``standby``, ``standby-2`` …)."""
    from fmea.model.study import Scheme, make_channel

    backup = parse_backup(values["backup"])
    assert backup is not None
    tech = values["technology"]
    written = {tech[0]: dict(tech[1])} if isinstance(tech, tuple) else tech

    roles = ["active"] * (backup.channels if backup.kind == "vote" else 1)
    techs: list[Any] = [written] * len(roles)
    if backup.kind == "standby":
        roles += ["standby"] * backup.standbys
        techs += [backup.standby_technology or written] * backup.standbys
    seen: dict[str, int] = {}
    channels = []
    for role, t in zip(roles, techs):
        seen[role] = seen.get(role, 0) + 1
        cid = role if seen[role] == 1 else f"{role}-{seen[role]}"
        channels.append(
            make_channel(
                cid,
                role,
                t,
                values["force_max_kN"],
                study.technologies,
                study.architecture,
                values["layout"],
                f"candidate {scheme_id}",
                _Fields("design space"),
            )
        )
    kind = {"none": "none", "parallel-spring": "parallel-spring"}.get(backup.kind, "redundant")
    return Scheme(
        scheme_id,
        label or scheme_id,
        values["layout"],
        kind,
        tuple(channels),
        needed=backup.needed if backup.kind == "vote" else 1,
        parallel_spring_N_per_m=float(values["parallel_spring_N_per_m"]),
        bushing_stiffness_N_per_m=float(values["bushing_stiffness_N_per_m"]),
        passive_stiffness_N_per_m=float(values["passive_stiffness_N_per_m"]),
        detection_delay_s=float(values["detection_delay_s"]),
    )


def scheme_form(scheme: Scheme) -> tuple:
    """What makes two schemes the same design, whatever their ids, labels, channel ids and
    place in the scheme matrix: layout, back-up, channels (role, technology, force), votes,
    stiffnesses and the detection delay."""
    return (
        scheme.layout,
        scheme.backup,
        scheme.needed,
        tuple((c.role, c.technology, c.at_positions, float(c.force_max_kN)) for c in scheme.channels),
        float(scheme.parallel_spring_N_per_m) if scheme.backup == "parallel-spring" else 0.0,
        float(scheme.bushing_stiffness_N_per_m),
        float(scheme.passive_stiffness_N_per_m),
        float(scheme.detection_delay_s) if scheme.backup == "redundant" else 0.0,
    )


def backup_kind(scheme: Scheme) -> str:
    """The back-up kind of a scheme (:data:`BACKUP_KINDS`)."""
    if scheme.backup != "redundant":
        return scheme.backup
    return "standby" if sum(c.role == "active" for c in scheme.channels) == 1 else "vote"


def declared_backup(scheme: Scheme) -> str | None:
    """A declared scheme's back-up as a design-space option (:data:`BACKUP_GRAMMAR`), or
    ``None`` where the grammar cannot say it (stand-by channels of two technologies, a vote of
    mixed technologies, several active channels with stand-by)."""
    kind = backup_kind(scheme)
    if kind in ("none", "parallel-spring"):
        return kind
    active = [c for c in scheme.channels if c.role == "active"]
    standby = [c for c in scheme.channels if c.role == "standby"]
    if kind == "vote":
        if standby or len({_design(c) for c in active}) != 1:
            return None
        return f"vote:{scheme.needed}oo{len(active)}"
    if scheme.needed != 1 or len({_design(c) for c in standby}) != 1:
        return None
    k = len(standby)
    times = f"*{k}" if k > 1 else ""
    if standby[0].mixed:  # the grammar says "of the active channel's technologies" only
        return f"standby{times}" if _design(standby[0]) == _design(active[0]) else None
    return f"standby{times}:{standby[0].technology}"


def _design(channel: Any) -> tuple:
    """A channel's technologies as a design: its one technology, or the one at each position."""
    return (channel.technology, channel.at_positions)


def hazard_applies(study: Study, space: DesignSpace, hazard_id: str, scheme: Scheme, declared: str | None) -> bool:
    """Whether a hazard of the log is assessed for a candidate: every hazard for every
    candidate, except one the log limits to some schemes, which applies to a candidate equal to
    one of them (``declared``), and to another candidate when its back-up is of a kind the
    space names for the hazard (``[hazards.ID] backups``), else of a kind one of those schemes
    has."""
    hazard = study.hazard_log[hazard_id]
    if hazard.schemes is None:
        return True
    if declared is not None:
        return hazard.applies_to(declared)
    kinds = space.hazard_backups.get(hazard_id)
    if kinds is None:
        kinds = tuple({backup_kind(study.schemes[s]) for s in hazard.schemes if s in study.schemes})
    return backup_kind(scheme) in kinds


def own_tree_models(study: Study) -> dict[tuple[str, str], str]:
    """The study's own trees that model a failure case (or the loss of function, ``failure =
    loss-of-function``) in *every* declared scheme that has it: (``"failure"``, id) → tree id.
    They model it in every candidate too; a tree that models it in some declared schemes only
    stays theirs."""
    out: dict[tuple[str, str], str] = {}
    trees = study.fault_trees.get("trees", {}) if study.fault_trees else {}
    active = [s for s in study.schemes.values() if s.channels]
    redundant = [s for s in active if s.backup == "redundant"]
    for tid, tree in trees.items():
        targets: dict[str, set[str]] = {}
        for t in tree["model_of"]:
            what = LOSS_OF_FUNCTION if t["hazard"] else t["failure"]
            targets.setdefault(what, set()).add(t["scheme"])
        for what, schemes in targets.items():
            everyone = {s.id for s in (redundant if what == LOSS_OF_FUNCTION else active)}
            if everyone and everyone <= schemes:
                out[("failure", what)] = tid
    return out


def _modelled(models: Mapping[tuple[str, str], str], tree: str, sid: str, scheme: Scheme) -> list[dict[str, str]]:
    """The ``model_of`` entries the own tree ``tree`` gets for a candidate ``sid`` (see
    :func:`own_tree_models`)."""
    out = []
    for (_, what), owner in models.items():
        if owner != tree:
            continue
        if what == LOSS_OF_FUNCTION:
            if scheme.backup == "redundant":
                out.append({"scheme": sid, "failure": "", "hazard": LOSS_OF_FUNCTION})
        else:
            out.append({"scheme": sid, "failure": what, "hazard": ""})
    return out


def candidate_study(
    study: Study, space: DesignSpace, schemes: Mapping[str, tuple[Scheme, str | None]], beta: float | None = None
) -> Study:
    """``study`` with ``schemes`` (scheme id → (scheme, the declared scheme it equals or
    ``None``)) as its only schemes, each hazard the log limits to some schemes limited to the
    candidates it applies to (:func:`hazard_applies`), the own trees that model a case in every
    declared scheme modelling it in every candidate (:func:`own_tree_models`), and, with
    ``beta``, that β between the channels (``beta_identical`` for identical channels,
    ``beta_dissimilar`` for dissimilar ones: all ``schemes`` must be of one kind then). The
    system graph of this study is the candidates' graph: the model does the rest."""
    hazards = {}
    for hid, h in study.hazards.items():
        if h.schemes is None:
            hazards[hid] = h
            continue
        hazards[hid] = replace(
            h,
            schemes=tuple(
                sid for sid, (sch, declared) in schemes.items() if hazard_applies(study, space, hid, sch, declared)
            ),
        )
    targets = dict(study.targets)  # targets apply to every scheme
    trees = study.fault_trees
    if trees:
        models = own_tree_models(study)
        new_trees = {}
        for tid, tree in trees.get("trees", {}).items():
            model_of = []
            for sid, (sch, declared) in schemes.items():
                if declared is not None:
                    model_of += [{**t, "scheme": sid} for t in tree["model_of"] if t["scheme"] == declared]
                    continue
                model_of += _modelled(models, tid, sid, sch)
            new_trees[tid] = {**tree, "model_of": model_of}
        trees = {**trees, "trees": new_trees}
    redundancy = study.redundancy
    if beta is not None:
        dissimilar = {not sch.beta_identical for sch, _ in schemes.values() if sch.backup == "redundant"}
        if len(dissimilar) > 1:
            raise ValueError("a β for identical and dissimilar candidates at once")
        if dissimilar == {True}:
            redundancy = replace(redundancy, beta_dissimilar=beta)
        else:
            redundancy = replace(redundancy, beta_identical=beta)
    declared_ids = {sid for sid, (_, declared) in schemes.items() if declared == sid}
    entries = {k: e for k, e in study.entries.items() if k[0] in declared_ids}
    return replace(
        study,
        schemes={sid: sch for sid, (sch, _) in schemes.items()},
        hazards=hazards,
        targets=targets,
        fault_trees=trees,
        redundancy=redundancy,
        entries=entries,
    )


# --------------------------------------------------------------------------- the declared schemes' space


def _most_common(values: list[Any], default: Any) -> Any:
    return Counter(values).most_common(1)[0][0] if values else default


def span_declared(study: Study, file_space: DesignSpace | None = None) -> DesignSpace:
    """The space the declared schemes span: as choices, the layouts, active technologies and
    back-ups they use (in study order); as base, the values they share (the most common
    force, stiffness and delay, per layout where a layout's schemes differ from the rest), so
    that every declared scheme the back-up grammar can say is a candidate. Costs, objectives,
    constraints and hazard rules come from ``file_space`` (the study's design-space.toml) when
    there is one, else the defaults."""
    active = [s for s in study.schemes.values() if s.channels]
    usable = [
        s
        for s in active
        if declared_backup(s) is not None and len({_design(c) for c in s.channels if c.role == "active"}) == 1
    ]
    group_kinds = {c.by_group[0] for s in usable for c in s.channels if c.by_group is not None}
    if len(group_kinds) > 1:  # one choice per kind: the schemes mixing by a second kind stay out
        first = next(c.by_group[0] for s in usable for c in s.channels if c.by_group is not None)
        usable = [s for s in usable if all(c.by_group is None or c.by_group[0] == first for c in s.channels)]
        group_kinds = {first}
    if not usable:
        raise StudyError(
            f"{study.path or 'the study'}: schemes",
            f"no declared scheme with actuators whose back-up a design space can say ({BACKUP_GRAMMAR})",
        )
    layouts = list(dict.fromkeys(s.layout for s in usable))
    techs: list[Any] = list(
        dict.fromkeys(t for s in usable for c in s.channels if c.role == "active" for t in c.technologies)
    )
    per_group = next(iter(group_kinds), "")
    if per_group:
        techs = _per_group_options(study, _Fields("the declared schemes"), per_group, techs, "per_group")
    # usable keeps only the schemes whose back-up the grammar says: none is None
    backups = cast("list[str]", list(dict.fromkeys(declared_backup(s) for s in usable)))
    forces = [c.force_max_kN for s in usable for c in s.channels]
    force = _most_common(forces, None)
    per_layout: dict[str, dict[str, float | None]] = {}
    for lid in layouts:
        mine = [s for s in usable if s.layout == lid]
        f_l = _most_common([c.force_max_kN for s in mine for c in s.channels], force)
        k_b = _most_common([s.bushing_stiffness_N_per_m for s in mine], 0.0)
        k_p = _most_common([s.passive_stiffness_N_per_m for s in mine], 0.0)
        per_layout[lid] = {"force_max_kN": f_l, "bushing_stiffness_N_per_m": k_b, "passive_stiffness_N_per_m": k_p}
    springs = [s.parallel_spring_N_per_m for s in usable if s.backup == "parallel-spring"]
    delays = [s.detection_delay_s for s in usable if s.backup == "redundant"]
    base = SchemeBase(
        layouts[0],
        techs[0],
        backups[0],
        force,
        _most_common(springs, 0.0),
        _most_common([s.bushing_stiffness_N_per_m for s in usable], 0.0),
        _most_common([s.passive_stiffness_N_per_m for s in usable], 0.0),
        _most_common(delays, 0.0),
        None,
        per_layout,
    )
    choices = (
        DesignChoice("layout", "layout", tuple(layouts), "Layout of the declared schemes"),
        DesignChoice("tech", "technology", tuple(techs), "Active technology of the declared schemes", per_group),
        DesignChoice("backup", "backup", tuple(backups), "Back-up of the declared schemes"),
    )
    if file_space is not None:
        return replace(
            file_space,
            choices=choices,
            base=base,
            origin="spanned by the declared schemes",
            label="The space the declared schemes span",
            description="",
        )
    return DesignSpace(
        choices,
        base,
        {},
        default_objectives(study, {}),
        Constraints(),
        {},
        "The space the declared schemes span",
        "",
        "spanned by the declared schemes",
        {},
    )


def with_candidates(study: Study, space: DesignSpace, new: Mapping[str, Scheme]) -> Study:
    """``study`` with the candidate schemes ``new`` (id → scheme, none equal to a declared one)
    declared beside its own, each as the exploration evaluated it: in the hazard log's scheme
    lists where a hazard applies to it (:func:`hazard_applies`) and in the ``model_of`` of an
    own tree that models a case in every declared scheme (:func:`own_tree_models`)."""
    hazards = {}
    for hid, h in study.hazards.items():
        if h.schemes is None:  # a hazard of every scheme is one of the candidates too
            hazards[hid] = h
            continue
        extra = tuple(sid for sid, sch in new.items() if hazard_applies(study, space, hid, sch, None))
        hazards[hid] = replace(h, schemes=h.schemes + extra) if extra else h
    trees = study.fault_trees
    if trees:
        models = own_tree_models(study)
        new_trees = {}
        for tid, tree in trees.get("trees", {}).items():
            model_of = list(tree["model_of"])
            for sid, sch in new.items():
                model_of += _modelled(models, tid, sid, sch)
            new_trees[tid] = {**tree, "model_of": model_of}
        trees = {**trees, "trees": new_trees}
    return replace(study, schemes={**study.schemes, **new}, hazards=hazards, fault_trees=trees)
