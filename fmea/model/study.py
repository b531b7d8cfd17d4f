"""``Study``: everything one analysis needs, loaded from a study folder of TOML files.

A study folder holds ``study.toml`` (what the study is and its settings), ``architecture.toml``
(positions, their groups, layouts), ``technologies.toml``, ``failures.toml``, ``schemes.toml``,
``conditions.toml``, ``scales.toml`` and ``action-priority.toml``; optionally ``actions.toml``
(the engineer's per-row entries), ``fault-trees.toml`` (own trees, which may be the occurrence
model of cells) and ``reference-results.toml`` (published results to validate against). The
formats are the schemas of :mod:`fmea.model.formats` (documented in docs/study-format.md);
every key is checked and every error names the file and the field.

Only the rating conventions (scales, Action Priority grid) are taken from the bundled paper
study when a folder lacks them (``Study.defaults_from`` lists them); a ``.toml`` file that is
not a study file is an error, so a misspelt name is never silently ignored. Nothing here
computes results, and nothing after :func:`fmea.model.system.build_system_graph` reads the
study's structure.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import re
import tomllib
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from fmea.errors import FmeaNote, StudyError
from fmea.model import formats as F
from fmea.model.hazards import LOSS_OF_FUNCTION, Hazard, hazards_of_targets
from fmea.model.priority import ActionPriorityTable
from fmea.model.riskmatrix import RiskMatrix, risk_matrix_from_data
from fmea.model.scales import Scales, scale_from_dict
from fmea.model.schema import check_id, suggestion, validate
from fmea.plain import plain as to_plain

FILES = {
    "study": "study.toml",
    "architecture": "architecture.toml",
    "technologies": "technologies.toml",
    "failures": "failures.toml",
    "schemes": "schemes.toml",
    "conditions": "conditions.toml",
    "scales": "scales.toml",
    "action_priority": "action-priority.toml",
    "risk_matrix": "risk-matrix.toml",
    "hazards": "hazards.toml",
    "actions": "actions.toml",
    "fault_trees": "fault-trees.toml",
    "reference": "reference-results.toml",
    "design_space": "design-space.toml",
}
#: Files a folder may lack: the engineer's own entries, trees and references.
OPTIONAL = ("actions", "fault_trees", "reference", "hazards", "design_space")
#: Files taken from the bundled study when a folder lacks them: the rating conventions.
FALLBACK = ("scales", "action_priority", "risk_matrix")
#: The largest study file read (a study is text a person edits).
MAX_FILE_BYTES = 16 * 2**20

SCOPES = F.SCOPES
CONFIGURATIONS = F.CONFIGURATIONS
BACKUPS = F.BACKUPS
ROLES = F.ROLES


# --------------------------------------------------------------------------- data classes


@dataclass(frozen=True)
class Subsystem:
    """A sub-system of an actuator technology: its failure rate per unit (per hour), source,
    the scope of its instances ("" = as the failure case says) and, for a vote, the units that
    must work of the units it has (``vote_m`` of ``vote_n``) with the common cause among them."""

    id: str
    label: str
    rate_per_h: float
    source: str = ""
    scope: str = ""
    vote_m: int = 1
    vote_n: int = 1
    vote_beta: float | None = None

    @property
    def is_vote(self) -> bool:
        return self.vote_n > 1


@dataclass(frozen=True)
class Technology:
    """An actuator technology and its sub-systems."""

    id: str
    label: str
    subsystems: Mapping[str, Subsystem]
    description: str = ""
    force_max_kN: float = 0.0


@dataclass(frozen=True)
class Position:
    """Where an actuator can sit, and the groups it belongs to (group kind → group name)."""

    id: str
    label: str = ""
    groups: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Layout:
    """A named set of positions that carry actuators; ``linkage`` is a group kind whose
    positions a passive linkage couples (the unactuated one follows the actuated one)."""

    id: str
    label: str
    positions: Any  # the selection as written: "all", a list of ids, or {group kind: name(s)}
    linkage: str = ""
    passive_element: str = ""


@dataclass(frozen=True)
class Architecture:
    """The vehicle's positions, their groups and the layouts schemes use."""

    label: str
    positions: Mapping[str, Position]
    layouts: Mapping[str, Layout]
    description: str = ""
    drawing: Mapping[str, str] = field(default_factory=dict)

    def select(self, selection: Any) -> tuple[str, ...]:
        """The position ids a selection names, in architecture order: ``"all"``, a list of
        ids, or ``{group kind: name or [names]}`` (every kind must match)."""
        if selection == "all":
            return tuple(self.positions)
        if isinstance(selection, (list, tuple)):
            wanted = set(selection)
            return tuple(p for p in self.positions if p in wanted)
        if isinstance(selection, Mapping):

            def hit(pos: Position) -> bool:
                for kind, names in selection.items():
                    names = [names] if isinstance(names, str) else list(names)
                    if pos.groups.get(kind) not in names:
                        return False
                return True

            return tuple(p for p, pos in self.positions.items() if hit(pos))
        return ()

    def group_kinds(self) -> tuple[str, ...]:
        """Every group kind some position belongs to, in first-seen order."""
        seen: dict[str, None] = {}
        for pos in self.positions.values():
            for kind in pos.groups:
                seen.setdefault(kind, None)
        return tuple(seen)


@dataclass(frozen=True)
class FailureCase:
    """A failure case and the sub-systems whose failure causes it (per technology)."""

    id: str
    type: str
    label: str
    configuration: str
    targets: Any  # the selection as written ("all", ids, or a group selection)
    scope: str
    conditions: tuple[str, ...]
    subsystems: Mapping[str, tuple[str, ...]]
    effect: str = ""
    #: Time from this failure to the stand-by taking over [s], in every redundant scheme;
    #: ``None``: the scheme's.
    detection_delay_s: float | None = None


@dataclass(frozen=True)
class Channel:
    """One set of actuators of a scheme, one at each of its positions.

    ``technology`` is the technology of every actuator of the channel; a channel whose
    technology differs by position group has ``technology == ""``, the groups as written in
    ``by_group`` (group kind, ((group, technology), …)) and each position's technology in
    ``at_positions`` ((position id, technology), … in layout order)."""

    id: str
    role: str
    technology: str
    force_max_kN: float
    by_group: tuple[str, tuple[tuple[str, str], ...]] | None = None
    at_positions: tuple[tuple[str, str], ...] = ()

    @property
    def mixed(self) -> bool:
        """True if the technology differs by position group."""
        return self.by_group is not None

    def technology_at(self, position: str) -> str:
        """The technology of the channel's actuator at ``position``."""
        if self.by_group is None:
            return self.technology
        return self._by_position[position]

    @functools.cached_property
    def _by_position(self) -> dict[str, str]:
        return dict(self.at_positions)

    @property
    def technologies(self) -> tuple[str, ...]:
        """The channel's technologies, in first-seen order."""
        if self.by_group is None:
            return (self.technology,)
        return tuple(dict.fromkeys(t for _, t in self.at_positions))

    @property
    def technology_text(self) -> str:
        """The technology as a person reads it: ``EHA``, or ``bogie front: EHA, rear: HSA``."""
        if self.by_group is None:
            return self.technology
        kind, pairs = self.by_group
        return f"{kind} " + ", ".join(f"{name}: {tech}" for name, tech in pairs)


@dataclass(frozen=True)
class Scheme:
    """An actuation scheme, or the passive vehicle (a layout without positions)."""

    id: str
    label: str
    layout: str
    backup: str
    channels: tuple[Channel, ...]
    column: str = ""
    row: int = 0
    needed: int = 1
    parallel_spring_N_per_m: float = 0.0
    bushing_stiffness_N_per_m: float = 0.0
    passive_stiffness_N_per_m: float = 0.0
    description: str = ""
    #: Redundant schemes: time from a channel's failure to the stand-by taking over [s]
    #: (0: the paper's instant take-over).
    detection_delay_s: float = 0.0

    @property
    def beta_identical(self) -> bool:
        """Whether its channels' common cause takes ``beta_identical``: channels of one
        technology; and a scheme with a technology per position group where, at some position,
        two channels are of one technology (the conservative β, as its trees take it)."""
        if not self.dissimilar:
            return True
        if not any(c.mixed for c in self.channels):
            return False
        return any(len(techs) < len(self.channels) for techs in self._technologies_per_position())

    @property
    def dissimilar(self) -> bool:
        """True if, at some position, the channels there are of more than one technology."""
        return any(len(techs) > 1 for techs in self._technologies_per_position())

    def _technologies_per_position(self) -> list[set[str]]:
        """The channels' technologies at each position (one set for a scheme whose channels
        each have one technology: it is the same everywhere)."""
        mixed = next((c for c in self.channels if c.mixed), None)
        if mixed is None:
            return [{c.technology for c in self.channels}]
        return [{c.technology_at(p) for c in self.channels} for p, _ in mixed.at_positions]


@dataclass(frozen=True)
class Condition:
    """A running condition: speed and, for a curve, radius, cant deficiency and transitions."""

    id: str
    label: str
    short: str
    speed_kmh: float
    radius_m: float = math.inf
    cant_deficiency_m_per_s2: float = 0.0
    transition_length_m: float = 0.0
    irregularity: str = ""
    hand: str = "left"

    @property
    def is_curve(self) -> bool:
        return math.isfinite(self.radius_m)


@dataclass(frozen=True)
class Settings:
    """How the study is rated."""

    severity_source: str = ""
    severity_exponent: float = 2.0
    default_detection: int = 1
    rpn_threshold: int = 100
    ap_flag: tuple[str, ...] = ("H",)


@dataclass(frozen=True)
class Limits:
    """EN 14363 limits used by the severity factor (Eq. 10)."""

    static_axle_load_kN: float
    y_over_q: float = 0.8
    track_shift_alpha: float = 1.0
    source: str = ""

    @property
    def track_shift_kN(self) -> float:
        """(ΣY)lim = α (10 + 2Q0/3) kN, with 2Q0 the static axle load in kN (EN 14363)."""
        return self.track_shift_alpha * (10.0 + self.static_axle_load_kN / 3.0)


#: How the channels of a redundant position share common causes (``redundancy.ccf``):
#: sub-systems of the same id form a β group (and the declared groups); only the declared
#: groups; no common cause between channels.
CCF_SAME_SUBSYSTEM, CCF_DECLARED, CCF_NONE = F.CCF_RULES


@dataclass(frozen=True)
class CcfGroup:
    """A declared common-cause group: the parts (``(technology, sub-system)``) of redundant
    channels that one cause can fail together, with its own β or ``None`` (then
    ``beta_identical`` where the parts it couples are of one technology, ``beta_dissimilar``
    where they differ)."""

    id: str
    members: tuple[tuple[str, str], ...]
    beta: float | None = None
    label: str = ""
    source: str = ""


@dataclass(frozen=True)
class Redundancy:
    """Common-cause and exposure settings of redundant channels: β, the rate rule, which parts
    share a common cause (``ccf`` and the declared ``ccf_groups``), and the exposure time [h]."""

    beta_identical: float = 0.10
    beta_dissimilar: float = 0.02
    beta_source: str = ""
    ccf_rate_rule: str = "geometric-mean"
    exposure_time_h: float = 24.0
    exposure_source: str = ""
    ccf: str = CCF_SAME_SUBSYSTEM
    ccf_groups: tuple[CcfGroup, ...] = ()


@dataclass(frozen=True)
class Target:
    """A tolerable hazard rate: of a failure case (its vehicle-level rate per hour) or of the
    ``loss-of-function`` hazard, given directly or as a SIL (the band's upper bound)."""

    hazard: str
    tolerable_per_h: float | None = None
    sil: int | None = None
    source: str = ""


@dataclass(frozen=True)
class RowEntry:
    """What an engineer entered for one worksheet row (scheme × failure × condition)."""

    scheme: str
    failure: str
    condition: str
    prevention_control: str = ""
    detection: int | None = None
    detection_control: str = ""
    recommended_action: str = ""
    responsibility: str = ""
    target_date: str = ""
    #: One of :data:`fmea.model.formats.ACTION_STATUSES`, or empty (no action).
    status: str = ""
    #: The follow-up of the action (AIAG-VDA step 6): what was done, when, and the ranks after it.
    action_taken: str = ""
    completion_date: str = ""
    severity_after: int | None = None
    occurrence_after: int | None = None
    #: The change that justifies an O after action below the row's O (counted only with one).
    occurrence_after_justification: str = ""
    detection_after: int | None = None
    remarks: str = ""
    severity_override: int | None = None
    severity_justification: str = ""
    occurrence_override: int | None = None
    occurrence_justification: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)

    @property
    def key(self) -> tuple[str, str, str]:
        return (self.scheme, self.failure, self.condition)


@dataclass(frozen=True)
class Revision:
    """One entry of a study's revision history: its id, date, author, description, and the
    change record from the revision before (written by ``fmea diff --record``)."""

    id: str
    date: str = ""
    author: str = ""
    description: str = ""
    changes: str = ""


def implicit_revisions(meta: Mapping[str, str], declared: Iterable[Revision] = ()) -> tuple[Revision, ...]:
    """The revision history of a study: the ``declared`` one, and the study's ``revision``
    (with its date and author) as the newest entry when it is not in it — the one revision of
    a study that declares none; nothing without a revision."""
    declared = tuple(declared)
    rev = str(meta.get("revision", "") or "")
    if not rev or rev in {r.id for r in declared}:
        return declared
    return (*declared, Revision(rev, str(meta.get("date", "") or ""), str(meta.get("author", "") or "")))


@dataclass(frozen=True)
class Study:
    """One analysis: system data, scales, conditions, settings and the engineer's entries."""

    meta: Mapping[str, str]
    architecture: Architecture
    technologies: Mapping[str, Technology]
    failures: Mapping[str, FailureCase]
    schemes: Mapping[str, Scheme]
    conditions: Mapping[str, Condition]
    scales: Scales
    action_priority: ActionPriorityTable
    limits: Limits
    settings: Settings = Settings()
    redundancy: Redundancy = Redundancy()
    entries: Mapping[tuple[str, str, str], RowEntry] = field(default_factory=dict)
    simulators: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    fault_trees: Mapping[str, Any] = field(default_factory=dict)
    reference: Mapping[str, Any] | None = None
    targets: Mapping[str, Target] = field(default_factory=dict)
    #: The hazard log of ``hazards.toml`` (the ``[targets]`` are read as hazards too: :attr:`hazard_log`).
    hazards: Mapping[str, Hazard] = field(default_factory=dict)
    #: How a hazard's tolerable rate is apportioned to its sub-systems: proportional or equal.
    apportionment_method: str = "proportional"
    #: The risk matrix hazards are classified with (``risk-matrix.toml``; a rating convention).
    risk_matrix: RiskMatrix | None = None
    error_factors: Mapping[tuple[str, str], float] = field(default_factory=dict)
    uncertainty_error_factor: float = 3.0
    #: Where the default error factor comes from.
    uncertainty_source: str = ""
    path: Path | None = None
    defaults_from: tuple[str, ...] = ()
    #: The file each ``simulators`` table came from (study.toml or a --simulators file):
    #: relative paths in it are relative to that file's folder.
    simulator_origin: Mapping[str, str] = field(default_factory=dict)
    #: The design space ``fmea explore`` searches (``design-space.toml``, validated data), or
    #: ``None``. Not an input of the analysis: :meth:`to_data` and the input hash leave it out.
    design_space: Mapping[str, Any] | None = field(default=None, compare=False)
    #: The revision history, oldest first: ``[[revisions]]``, or :func:`implicit_revisions`.
    revisions: tuple[Revision, ...] = ()

    @property
    def revision(self) -> str:
        """The current revision: the last entry's of the history (the study's ``revision``
        when it declares no history)."""
        return self.revisions[-1].id if self.revisions else str(self.meta.get("revision", "") or "")

    @property
    def current_revision(self) -> Revision | None:
        """The last entry of the revision history, if any."""
        return self.revisions[-1] if self.revisions else None

    @property
    def name(self) -> str:
        return str(self.meta.get("title") or self.meta.get("id") or "study")

    @property
    def hazard_log(self) -> dict[str, Hazard]:
        """Every hazard of the study: the ``[targets]`` of study.toml (one cause each) and the
        hazards of ``hazards.toml``, in that order."""
        labels = {f.id: f.label for f in self.failures.values()}
        return {**hazards_of_targets(dict(self.targets), labels), **self.hazards}

    def to_data(self) -> dict[str, Any]:
        """Everything that determines the study's results, as plain data (for hashing, export)."""

        def plain(obj: Any) -> Any:
            return to_plain(obj, nonfinite="str")

        return {
            "meta": dict(self.meta),
            "architecture": plain(self.architecture),
            "technologies": plain(self.technologies),
            "failures": plain(self.failures),
            "schemes": _schemes_data(plain(self.schemes)),
            "conditions": plain(self.conditions),
            "scales": {n: getattr(self.scales, n).to_dict() for n in ("occurrence", "severity", "detection")},
            "action_priority": self.action_priority.to_dict(),
            "settings": plain(self.settings),
            "limits": plain(self.limits),
            "redundancy": plain(self.redundancy),
            "entries": [plain(e) for _, e in sorted(self.entries.items())],
            "simulators": plain(self.simulators),
            "fault_trees": plain(self.fault_trees),
            "error_factors": {f"{t}/{s}": v for (t, s), v in sorted(self.error_factors.items())},
            "uncertainty_error_factor": self.uncertainty_error_factor,
            "uncertainty_source": self.uncertainty_source,
            "targets": plain(self.targets),
            "hazards": [plain(h) for h in self.hazards.values()],
            "apportionment_method": self.apportionment_method,
            "risk_matrix": self.risk_matrix.to_dict() if self.risk_matrix is not None else None,
            # a history beyond the study's own revision only: a study without one hashes as before
            **(
                {"revisions": [asdict(r) for r in self.revisions]}
                if self.revisions != implicit_revisions(self.meta)
                else {}
            ),
        }

    def input_hash(self) -> str:
        """SHA-256 of the study's data (not of its files: a TOML study and the workbook
        exported from it hash the same)."""
        blob = json.dumps(self.to_data(), sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(blob.encode()).hexdigest()


def _schemes_data(schemes: dict[str, Any]) -> dict[str, Any]:
    """The schemes' plain data with a channel of one technology as its four fields (id, role,
    technology, force): the per-group fields only where the technology differs by group, so
    that a study of one-technology channels hashes as those four fields say."""
    for scheme in schemes.values():
        for channel in scheme["channels"]:
            if channel["by_group"] is None:
                del channel["by_group"], channel["at_positions"]
    return schemes


# --------------------------------------------------------------------------- reading


class _Fields:
    """Errors that name a TOML file and a field path (the workbook reader's subclass names
    ``Sheet!Cell`` instead)."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def err(self, field_path: str, message: str) -> StudyError:
        return StudyError(f"{self.path}: {field_path}", message)


_TOML_TOKENS = re.compile(
    r'"""(?:[^\\]|\\.)*?"""|\'\'\'.*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\'|#[^\n]*|[\[\]{}]|\n', re.S
)


def _toml_nesting(text: str) -> tuple[int, int]:
    """(deepest nesting of arrays and inline tables, the line where it is) of TOML ``text``,
    strings and comments skipped: found by a scan, before the parser recurses into it."""
    depth = deepest = 0
    line = where = 1
    for match in _TOML_TOKENS.finditer(text):
        token = match.group()
        if token == "\n":
            line += 1
        elif token in "[{":
            depth += 1
            if depth > deepest:
                deepest, where = depth, line
        elif token in "]}":
            depth -= 1
        else:
            line += token.count("\n")  # a multi-line string
    return deepest, where


def _check_nesting(path: Path, text: str) -> None:
    """Refuse TOML nested deeper than :data:`fmea.bounds.MAX_NESTING` before it is parsed
    (the parser recurses once per level of arrays and inline tables: 1000 levels were a
    RecursionError)."""
    from fmea.bounds import MAX_NESTING

    deepest, line = _toml_nesting(text)
    if deepest > MAX_NESTING:
        raise StudyError(
            f"{path}: line {line}",
            f"arrays and tables nested {deepest} deep; a study file nests at most "
            f"{MAX_NESTING} (a bound of the toolkit: docs/hostile-inputs.md)",
        )


def _check_data_nesting(path: Path, data: Any) -> None:
    """Refuse parsed TOML whose tables nest deeper than :data:`fmea.bounds.MAX_NESTING`
    (dotted keys, ``[a.b.c…]``, nest without brackets), before anything walks it by recursion."""
    from fmea.bounds import MAX_NESTING
    from fmea.plain import nesting_problem

    where = nesting_problem(data, MAX_NESTING + 1)  # the document itself is no level
    if where:
        raise StudyError(
            f"{path}: {where}",
            f"tables nested deeper than {MAX_NESTING} levels; a study file nests at "
            f"most {MAX_NESTING} (a bound of the toolkit: docs/hostile-inputs.md)",
        )


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise StudyError(
                str(path), f"is {size / 2**20:.0f} MiB; a study file is at most {MAX_FILE_BYTES // 2**20} MiB"
            )
        raw = path.read_bytes()
    except FileNotFoundError:
        raise StudyError(str(path), "file not found") from None
    except IsADirectoryError:
        raise StudyError(str(path), "is a folder, expected a TOML file") from None
    except OSError as exc:
        raise StudyError(str(path), f"cannot be read: {exc.strerror or exc}") from None
    if raw.startswith(b"\xef\xbb\xbf"):
        raise StudyError(
            str(path),
            "starts with a UTF-8 byte-order mark (BOM), which TOML does not allow: save it as UTF-8 without BOM",
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise StudyError(str(path), f"is not UTF-8 text (byte {exc.start})") from None
    _check_nesting(path, text)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(str(path), f"not valid TOML: {exc}") from None
    _check_data_nesting(path, data)
    return data


def _vote(f: Any, text: str, where: str) -> tuple[int, int]:
    if not text:
        return 1, 1
    m, sep, n = text.lower().partition("oo")
    if not sep or not m.isdigit() or not n.isdigit() or not 1 <= int(m) <= int(n) or int(n) > 16:
        raise f.err(where, f"expected MooN with 1 <= M <= N <= 16, e.g. '2oo3', got {text!r}")
    return int(m), int(n)


def parse_technologies(
    f: Any, data: Mapping[str, Any], error_factors: dict[tuple[str, str], float] | None = None
) -> dict[str, Technology]:
    """Technologies and sub-systems (technologies.toml); error factors into ``error_factors``."""
    error_factors = {} if error_factors is None else error_factors
    data = validate(F.TECHNOLOGIES.root, data, "", f)
    out: dict[str, Technology] = {}
    for tid, raw in data["technologies"].items():
        subsystems = {}
        for sid, s in raw["subsystems"].items():
            if s["error_factor"] is not None:
                error_factors[(tid, sid)] = s["error_factor"]
            m, n = _vote(f, s["vote"], f"technologies.{tid}.subsystems.{sid}.vote")
            subsystems[sid] = Subsystem(
                sid, s["label"] or sid, s["rate_per_h"], s["source"], s["scope"], m, n, s["vote_beta"]
            )
        out[tid] = Technology(tid, raw["label"] or tid, subsystems, raw["description"], raw["force_max_kN"])
    return out


def canonical_positions(positions: Mapping[str, Position]) -> dict[str, Position]:
    """The positions with each one's groups in the study's order of group kinds (first seen
    over the positions): the order of a position's groups means nothing, and one order lets
    a study read from the workbook (one column per kind) equal the TOML study it came from."""
    order: dict[str, int] = {}
    for pos in positions.values():
        for kind in pos.groups:
            order.setdefault(kind, len(order))
    return {
        pid: replace(p, groups=dict(sorted(p.groups.items(), key=lambda kv: order[kv[0]])))
        for pid, p in positions.items()
    }


def canonical_selection(selection: Any) -> Any:
    """A selection in its one spelling: ``{kind: [name]}`` is ``{kind: name}`` (both select the
    same positions)."""
    if isinstance(selection, Mapping):
        return {k: v[0] if isinstance(v, list) and len(v) == 1 else v for k, v in selection.items()}
    return selection


def parse_architecture(f: Any, data: Mapping[str, Any]) -> Architecture:
    """Positions, groups and layouts (architecture.toml), with every reference checked. Group
    kinds and names are ids (a selection cell writes them as ``kind=name,name``)."""
    data = validate(F.ARCHITECTURE.root, data, "", f)
    for pid, p in data["positions"].items():
        if pid == "all":
            raise f.err(f"positions.{pid}", "'all' is not a position id: it selects every position")
        if pid == "none":
            raise f.err(
                f"positions.{pid}", "'none' is not a position id: a workbook writes it for a layout without positions"
            )
        for kind, name in p["groups"].items():
            check_id(kind, f"positions.{pid}.groups.{kind}", f)
            check_id(name, f"positions.{pid}.groups.{kind}", f)
    positions = canonical_positions(
        {pid: Position(pid, p["label"] or pid, dict(p["groups"])) for pid, p in data["positions"].items()}
    )
    kinds = {k for p in positions.values() for k in p.groups}
    arch = Architecture(
        data["vehicle"]["label"],
        positions,
        {},
        data["vehicle"]["description"],
        {k: v for k, v in data["drawing"].items() if v},
    )
    layouts = {}
    for lid, raw in data["layouts"].items():
        where = f"layouts.{lid}"
        _check_selection(f, arch, raw["positions"], f"{where}.positions")
        if raw["linkage"] and raw["linkage"] not in kinds:
            raise f.err(
                f"{where}.linkage",
                f"unknown group kind {raw['linkage']!r}{suggestion(raw['linkage'], sorted(kinds))} "
                f"(the positions' groups: {', '.join(sorted(kinds)) or 'none'})",
            )
        layouts[lid] = Layout(
            lid, raw["label"] or lid, canonical_selection(raw["positions"]), raw["linkage"], raw["passive_element"]
        )
    for key in ("columns", "rows", "frames"):
        kind = arch.drawing.get(key)
        if kind and kind not in kinds:
            raise f.err(f"drawing.{key}", f"unknown group kind {kind!r}{suggestion(kind, sorted(kinds))}")
    return replace(arch, layouts=layouts)


def _check_selection(f: Any, arch: Architecture, selection: Any, where: str) -> None:
    """Refuse a selection that names an unknown position, group kind or group, and an empty
    group table (``{}`` selected every position; ``{side = []}`` none)."""
    if selection == "all":
        return
    if isinstance(selection, Mapping) and not selection:
        raise f.err(
            where,
            'an empty group table selects nothing definite: write "all", a list of position ids, '
            'a table naming at least one group (e.g. { side = "left" }), or [] for a layout without '
            "positions",
        )
    if isinstance(selection, list):
        for i, pid in enumerate(selection):
            if pid not in arch.positions:
                raise f.err(
                    f"{where}[{i}]",
                    f"unknown position {pid!r}{suggestion(pid, list(arch.positions))} "
                    f"(positions: {', '.join(arch.positions)})",
                )
        return
    groups: dict[str, set[str]] = {}
    for pos in arch.positions.values():
        for kind, name in pos.groups.items():
            groups.setdefault(kind, set()).add(name)
    for kind, names in selection.items():
        if kind not in groups:
            raise f.err(
                f"{where}.{kind}",
                f"unknown group kind{suggestion(kind, sorted(groups))} (the positions' groups: "
                f"{', '.join(sorted(groups)) or 'none'})",
            )
        if isinstance(names, list) and not names:
            raise f.err(
                f"{where}.{kind}", f"no {kind} named: expected at least one (known: {', '.join(sorted(groups[kind]))})"
            )
        for wanted in [names] if isinstance(names, str) else names if isinstance(names, list) else [None]:
            if not isinstance(wanted, str) or wanted not in groups[kind]:
                raise f.err(f"{where}.{kind}", f"unknown {kind} {wanted!r} (known: {', '.join(sorted(groups[kind]))})")


def parse_failures(
    f: Any, data: Mapping[str, Any], techs: Mapping[str, Technology], arch: Architecture
) -> dict[str, FailureCase]:
    """Failure cases (failures.toml), their targets and sub-systems checked."""
    data = validate(F.FAILURES.root, data, "", f)
    out: dict[str, FailureCase] = {}
    for fid, raw in data["failures"].items():
        where = f"failures.{fid}"
        _check_selection(f, arch, raw["targets"], f"{where}.targets")
        if not arch.select(raw["targets"]):
            raise f.err(f"{where}.targets", 'selects no position: name the positions the case hits, or "all"')
        if not raw["conditions"]:  # it would have no worksheet row, silently
            raise f.err(f"{where}.conditions", "expected at least one condition the case is assessed in")
        for tid, names in raw["subsystems"].items():
            swhere = f"{where}.subsystems.{tid}"
            if tid not in techs:
                raise f.err(
                    swhere, f"unknown technology {tid!r}{suggestion(tid, list(techs))} (known: {', '.join(techs)})"
                )
            for i, name in enumerate(names):
                if name not in techs[tid].subsystems:
                    raise f.err(
                        f"{swhere}[{i}]",
                        f"unknown sub-system {name!r} of {tid}"
                        f"{suggestion(name, list(techs[tid].subsystems))} "
                        f"(known: {', '.join(techs[tid].subsystems)})",
                    )
        missing = [t for t in techs if t not in raw["subsystems"]]
        if missing:
            raise f.err(
                f"{where}.subsystems",
                f"no sub-systems given for technology {', '.join(missing)} "
                "(give an empty list if none causes this case)",
            )
        out[fid] = FailureCase(
            fid,
            raw["type"],
            raw["label"] or fid,
            raw["configuration"],
            canonical_selection(raw["targets"]),
            raw["scope"],
            tuple(raw["conditions"]),
            {t: tuple(v) for t, v in raw["subsystems"].items()},
            raw["effect"],
            raw["detection_delay_s"],
        )
    return out


def parse_schemes(
    f: Any, data: Mapping[str, Any], techs: Mapping[str, Technology], arch: Architecture
) -> dict[str, Scheme]:
    """Schemes (schemes.toml), their layouts and technologies checked."""
    data = validate(F.SCHEMES.root, data, "", f)
    out: dict[str, Scheme] = {}
    for sid, raw in data["schemes"].items():
        where = f"schemes.{sid}"
        if raw["layout"] not in arch.layouts:
            raise f.err(
                f"{where}.layout",
                f"unknown layout {raw['layout']!r}{suggestion(raw['layout'], list(arch.layouts))} "
                f"(architecture.toml has: {', '.join(arch.layouts)})",
            )
        has_positions = bool(arch.select(arch.layouts[raw["layout"]].positions))
        if has_positions and not raw["channels"]:
            raise f.err(f"{where}.channels", "a layout with positions needs at least one channel")
        if not has_positions and raw["channels"]:
            raise f.err(f"{where}.channels", "a layout without positions (the passive vehicle) has no channels")
        channels: list[Channel] = []
        seen: dict[str, int] = {}
        for i, c in enumerate(raw["channels"]):
            cwhere = f"{where}.channels[{i}]"
            seen[c["role"]] = seen.get(c["role"], 0) + 1
            cid = c["id"] or (c["role"] if seen[c["role"]] == 1 else f"{c['role']}-{seen[c['role']]}")
            check_id(cid, f"{cwhere}.id", f)
            if any(ch.id == cid for ch in channels):
                raise f.err(f"{cwhere}.id", f"duplicate channel id {cid!r}")
            channels.append(
                make_channel(
                    cid, c["role"], c["technology"], c["force_max_kN"], techs, arch, raw["layout"], f"{cwhere}", f
                )
            )
        out[sid] = Scheme(
            sid,
            raw["label"] or sid,
            raw["layout"],
            raw["backup"],
            tuple(channels),
            raw["column"],
            raw["row"],
            raw["needed"],
            raw["parallel_spring_N_per_m"],
            raw["bushing_stiffness_N_per_m"],
            raw["passive_stiffness_N_per_m"],
            raw["description"],
            raw["detection_delay_s"],
        )
    return out


def group_names(arch: Architecture, kind: Any, where: str, f: Any) -> list[str]:
    """The groups of ``kind`` the positions are in, in first-seen order; an unknown kind is an
    error at ``where``."""
    kinds = arch.group_kinds()
    if kind not in kinds:
        raise f.err(
            where,
            f"unknown group kind {kind!r}{suggestion(str(kind), list(kinds))} (architecture.toml's positions "
            f"have: {', '.join(kinds) or 'none'})",
        )
    return list(dict.fromkeys(p.groups[kind] for p in arch.positions.values() if kind in p.groups))


def make_channel(
    cid: str,
    role: str,
    technology: Any,
    force_max_kN: float | None,
    techs: Mapping[str, Technology],
    arch: Architecture,
    layout: str,
    where: str,
    f: Any,
) -> Channel:
    """A channel of a scheme with ``layout``: ``technology`` a technology id or a table
    ``{group kind: {group: technology}}`` (checked: one kind, known groups and technologies,
    every position of the layout in a named group); the force the given one, else the
    technologies' rated force where they agree. A table naming one technology for every group
    is that technology: the same channel, the same design. Errors name ``where``."""

    def known(tech: Any, at: str) -> str:
        if not isinstance(tech, str) or tech not in techs:
            raise f.err(
                at,
                f"unknown technology {tech!r}{suggestion(str(tech), list(techs))} (known: {', '.join(techs)})",
            )
        return tech

    def force_of(names: Sequence[str]) -> float:
        if force_max_kN is not None:
            return float(force_max_kN)
        forces = {techs[t].force_max_kN for t in names}
        if len(forces) > 1:
            rated = ", ".join(f"{t} {techs[t].force_max_kN:g} kN" for t in dict.fromkeys(names))
            raise f.err(
                f"{where}.force_max_kN",
                f"missing: the channel's technologies are rated differently ({rated}); give its force",
            )
        return forces.pop()

    if not isinstance(technology, Mapping):
        tech = known(technology, f"{where}.technology")
        return Channel(cid, role, tech, force_of([tech]))
    if len(technology) != 1:
        raise f.err(
            f"{where}.technology",
            f'expected one group kind with a technology per group, e.g. {{ bogie = {{ front = "EHA", '
            f'rear = "HSA" }} }}; got {len(technology)} kinds',
        )
    ((kind, groups),) = technology.items()
    at = f"{where}.technology.{kind}"
    names = group_names(arch, kind, at, f)
    if not isinstance(groups, Mapping) or not groups:
        raise f.err(at, f"expected a table of {kind} → technology, got {groups!r}")
    pairs = []
    for name, tech in groups.items():
        if name not in names:
            raise f.err(
                f"{at}.{name}",
                f"unknown {kind} {name!r}{suggestion(str(name), names)} (the positions have: {', '.join(names)})",
            )
        pairs.append((str(name), known(tech, f"{at}.{name}")))
    by_name = dict(pairs)
    positions = arch.select(arch.layouts[layout].positions)
    at_positions = []
    for p in positions:
        name = arch.positions[p].groups.get(kind)
        if name not in by_name:
            raise f.err(
                at,
                f"position {p} of layout {layout!r} is in no {kind} named here"
                + (f" (it is in {kind} {name!r})" if name is not None else f" (it has no {kind})"),
            )
        at_positions.append((p, by_name[name]))
    used = list(dict.fromkeys(t for _, t in at_positions))
    if len(used) == 1:
        return Channel(cid, role, used[0], force_of(used))
    return Channel(cid, role, "", force_of(used), (str(kind), tuple(pairs)), tuple(at_positions))


def parse_conditions(f: Any, data: Mapping[str, Any]) -> dict[str, Condition]:
    """Running conditions (conditions.toml)."""
    data = validate(F.CONDITIONS.root, data, "", f)
    return {
        cid: Condition(
            cid,
            c["label"] or cid,
            c["short"] or cid[:1].upper(),
            c["speed_kmh"],
            c["radius_m"],
            c["cant_deficiency_m_per_s2"],
            c["transition_length_m"],
            c["irregularity"],
            c["hand"],
        )
        for cid, c in data["conditions"].items()
    }


def _statuses_read(f: Any, data: Mapping[str, Any]) -> Mapping[str, Any]:
    """``data`` with each row's free-text status read as a status of the list
    (:data:`fmea.model.formats.STATUS_WORDS`, with a warning naming where); a status that
    means none is refused, naming the allowed ones."""
    rows = data.get("rows") if isinstance(data, Mapping) else None
    if not isinstance(rows, list):
        return data
    mapped: list[str] = []
    out = []
    for i, raw in enumerate(rows):
        status = raw.get("status") if isinstance(raw, Mapping) else None
        if not isinstance(status, str):
            out.append(raw)
            continue
        word = F.status_word(status)
        if word is None:
            raise f.err(
                f"rows[{i}].status",
                f"expected one of {', '.join(F.ACTION_STATUSES)} (or empty), got "
                f"{status!r}; earlier free text is read where it is plain "
                "(done, closed, verified: completed; in progress: decided; rejected: "
                "discarded) — type one of the list",
            )
        if word != status:
            if word != status.strip().lower():
                where = f.err(f"rows[{i}].status", "").location
                mapped.append(f"{where} {status!r} as {word!r}")
            raw = {**raw, "status": word}
        out.append(raw)
    if mapped:
        more = f" and {len(mapped) - 1} more" if len(mapped) > 1 else ""
        warnings.warn(
            f"status read as a status of the list: {mapped[0]}{more} (the statuses are {', '.join(F.ACTION_STATUSES)})",
            FmeaNote,
            stacklevel=3,
        )
    return {**data, "rows": out}


def parse_entries(f: Any, data: Mapping[str, Any], place: str | None = None) -> dict[tuple[str, str, str], RowEntry]:
    """The engineer's rows (actions.toml, or the FMEA sheet: ``place`` names it). Overrides
    without a justification are said in one :class:`~fmea.errors.OverrideWarning` line for
    ``place`` with their count and first fields (or cells): they are ignored and flagged. A
    free-text status of an earlier study is read as a status of the list where it plainly means
    one (:func:`_statuses_read`)."""
    data = validate(F.ACTIONS.root, _statuses_read(f, data), "", f)
    out: dict[tuple[str, str, str], RowEntry] = {}
    unjustified: list[str] = []
    for i, raw in enumerate(data["rows"]):
        # an own column's empty text is no value, as a blank cell is
        row_fields: dict[str, Any] = {
            k: ({c: x for c, x in v.items() if x != ""} if k == "extra" else v) for k, v in raw.items()
        }
        entry = RowEntry(**row_fields)
        if entry.key in out:
            raise f.err(f"rows[{i}]", f"duplicate row for {' / '.join(entry.key)}")
        out[entry.key] = entry
        for rank, field_name, reason in (
            ("S", "severity_override", entry.severity_justification),
            ("O", "occurrence_override", entry.occurrence_justification),
        ):
            value = getattr(entry, field_name)
            if value is not None and not reason.strip():
                where = f.err(f"rows[{i}].{field_name}", "").location.removeprefix(f"{f.path}: ")
                unjustified.append(f"{where} ({rank} {value})")
    if unjustified:
        from fmea.errors import OverrideWarning

        shown = ", ".join(unjustified[:3]) + (f" and {len(unjustified) - 3} more" if len(unjustified) > 3 else "")
        n = len(unjustified)
        warnings.warn(
            f"{place or f.path}: {n} override{'s' if n != 1 else ''} of S or O without a justification "
            f"{'are' if n != 1 else 'is'} ignored (flagged in {'their rows' if n != 1 else 'its row'}, kept "
            f"until a reason is given in the S / O justification): {shown}",
            OverrideWarning,
            stacklevel=2,
        )
    return out


def in_row_order(study: Study) -> Study:
    """``study`` with its engineer's rows in the worksheet's order (scheme, failure case,
    condition, each in study order): the order rows were typed in means nothing, and one order
    lets a study read from the workbook equal the TOML study it came from. Every row's key
    must name the study's scheme, failure case and condition (checked before)."""
    index = [{k: i for i, k in enumerate(m)} for m in (study.schemes, study.failures, study.conditions)]
    order = sorted(study.entries, key=lambda key: tuple(ix[k] for ix, k in zip(index, key)))
    return replace(study, entries={key: study.entries[key] for key in order})


def parse_revisions(f: Any, sdata: Mapping[str, Any]) -> tuple[Revision, ...]:
    """The revision history of ``study.toml`` (``[[revisions]]``; a workbook's Revisions
    sheet), validated; the study's own revision as its one entry when it declares none."""
    data = validate(F.STUDY.root, sdata, "", f)
    return implicit_revisions({k: str(v) for k, v in data["study"].items()}, (Revision(**r) for r in data["revisions"]))


def parse_study_data(
    f: Any, sdata: Mapping[str, Any]
) -> tuple[dict[str, str], Settings, Limits, Redundancy, dict[str, dict[str, Any]], tuple[float, str]]:
    """The data of ``study.toml`` (or a workbook's Cover and Settings sheets): meta, settings,
    limits, redundancy, simulator options and the default error factor with its source, validated (the
    targets: :func:`parse_targets`)."""
    data = validate(F.STUDY.root, sdata, "", f)
    meta = {k: str(v) for k, v in data["study"].items()}
    s = data["settings"]
    settings = Settings(
        s["severity_source"], s["severity_exponent"], s["default_detection"], s["rpn_threshold"], tuple(s["ap_flag"])
    )
    limits = Limits(**data["limits"])
    raw = dict(data["redundancy"])
    groups = tuple(
        CcfGroup(g["id"], tuple(_part(m) for m in g["members"]), g["beta"], g["label"], g["source"])
        for g in raw.pop("ccf_groups")
    )
    redundancy = Redundancy(**raw, ccf_groups=groups)
    simulators = {k: dict(v) for k, v in data["simulators"].items()}
    uncertainty = (data["uncertainty"]["error_factor"], data["uncertainty"]["source"])
    return meta, settings, limits, redundancy, simulators, uncertainty


def _part(text: str) -> tuple[str, str]:
    """``TECHNOLOGY/SUBSYSTEM`` as a pair (checked against the technologies by
    :func:`check_common_cause`; text without a ``/`` is kept whole as the technology there)."""
    tech, sep, sub = str(text).partition("/")
    return (tech, sub) if sep else (str(text), "")


def part_text(part: tuple[str, str]) -> str:
    """A common-cause group's member as the study writes it: ``TECHNOLOGY/SUBSYSTEM``."""
    return f"{part[0]}/{part[1]}"


def check_common_cause(study: Study, err: Any) -> None:
    """The declared common-cause groups against the technologies: every member an existing
    ``TECHNOLOGY/SUBSYSTEM``, at most one sub-system of a technology per group (a group pairs
    parts of different channels), no part in two groups, no group under ``ccf = "none"``, and
    under ``same-subsystem`` no group id that is also the id of a sub-system outside it (the
    sub-systems of that id form their own group). ``err(field_path, message)`` makes the
    located error (a field of study.toml or a cell of the Common cause sheet)."""
    red = study.redundancy
    if red.ccf == CCF_NONE and red.ccf_groups:
        raise err(
            "redundancy.ccf_groups",
            'ccf = "none" declares that the channels share no common cause: remove '
            'the groups, or set ccf = "declared" (only the groups) or "same-subsystem"',
        )
    claimed: dict[tuple[str, str], str] = {}
    ids: set[str] = set()
    parts = [(t, s) for t, tech in study.technologies.items() for s in tech.subsystems]
    for i, group in enumerate(red.ccf_groups):
        where = f"redundancy.ccf_groups[{i}]"
        check_id(group.id, f"{where}.id", _Reporter(err))
        if group.id in ids:
            raise err(f"{where}.id", f"duplicate group id {group.id!r}")
        ids.add(group.id)
        if not group.members:
            raise err(f"{where}.members", "expected at least one TECHNOLOGY/SUBSYSTEM")
        techs: dict[str, str] = {}
        for j, (tech, sub) in enumerate(group.members):
            mwhere = f"{where}.members[{j}]"
            if not sub:
                raise err(mwhere, f"expected TECHNOLOGY/SUBSYSTEM, e.g. 'HSA/controller', got {tech!r}")
            if tech not in study.technologies:
                raise err(
                    mwhere,
                    f"unknown technology {tech!r}{suggestion(tech, list(study.technologies))} "
                    f"(known: {', '.join(study.technologies)})",
                )
            subs = study.technologies[tech].subsystems
            if sub not in subs:
                raise err(
                    mwhere,
                    f"unknown sub-system {sub!r} of {tech}{suggestion(sub, list(subs))} (known: {', '.join(subs)})",
                )
            if tech in techs:
                raise err(
                    mwhere,
                    f"a second sub-system of {tech} ({techs[tech]}, {sub}): a group pairs parts of "
                    "different channels, at most one sub-system of each technology",
                )
            techs[tech] = sub
            if (tech, sub) in claimed:
                raise err(
                    mwhere,
                    f"{tech}/{sub} is already in group {claimed[(tech, sub)]!r}: a part is in one common-cause group",
                )
            claimed[(tech, sub)] = group.id
        if red.ccf == CCF_SAME_SUBSYSTEM:
            outside = [f"{t}/{s}" for t, s in parts if s == group.id and (t, s) not in group.members]
            if outside:
                raise err(
                    f"{where}.id",
                    f"{group.id!r} is also the id of sub-system {', '.join(outside)}, which is not "
                    'in the group (under ccf = "same-subsystem" the sub-systems of that id form '
                    "their own group): name the group otherwise",
                )


class _Reporter:
    """A schema reporter over an ``err(field_path, message)`` function."""

    def __init__(self, err: Any) -> None:
        self._err = err

    def err(self, field_path: str, message: str) -> StudyError:
        return self._err(field_path, message)


def parse_targets(f: Any, sdata: Mapping[str, Any]) -> dict[str, Target]:
    """The tolerable hazard rates of ``study.toml`` (``[targets.HAZARD]``)."""
    raw = validate(F.STUDY.root.fields["targets"], sdata.get("targets", {}), "targets", f)
    return {h: Target(h, t["tolerable_per_h"], t["sil"], t["source"]) for h, t in raw.items()}


def parse_scales(f: Any, data: Mapping[str, Any], location: str) -> Scales:
    """The three rating scales (scales.toml)."""
    data = validate(F.SCALES.root, data, "", f)
    scales = {}
    for name in ("occurrence", "severity", "detection"):
        raw = {k: v for k, v in data[name].items() if v not in (None, "")}
        raw["ranks"] = [{k: v for k, v in r.items() if v is not None} for r in data[name]["ranks"]]
        scales[name] = scale_from_dict(name, raw, location=location)
    for name in ("occurrence", "severity"):
        if scales[name].qualitative:
            raise f.err(f"{name}.quantity", "the occurrence and severity scales must be quantitative")
    return Scales(**scales)


def parse_action_priority(f: Any, data: Mapping[str, Any], location: str) -> ActionPriorityTable:
    """The Action Priority grid (action-priority.toml)."""
    return ActionPriorityTable.from_dict(validate(F.ACTION_PRIORITY.root, data, "", f), location=location)


def parse_fault_trees(f: Any, data: Mapping[str, Any]) -> dict[str, Any]:
    """Own fault trees (fault-trees.toml), validated; built into trees by the graph."""
    return validate(F.FAULT_TREES.root, data, "", f)


def parse_risk_matrix(f: Any, data: Mapping[str, Any]) -> RiskMatrix:
    """The risk matrix (risk-matrix.toml)."""
    return risk_matrix_from_data(validate(F.RISK_MATRIX.root, data, "", f))


def parse_hazards(f: Any, data: Mapping[str, Any]) -> tuple[dict[str, Hazard], str]:
    """The hazard log (hazards.toml) and its apportionment method."""
    raw = validate(F.HAZARDS.root, data, "", f)
    out = {}
    for hid, h in raw["hazards"].items():
        out[hid] = Hazard(
            hid,
            h["title"],
            h["severity"],
            tuple(h["causes"]),
            None if h["schemes"] == "all" else tuple(h["schemes"]),
            h["tolerable_per_h"],
            h["sil"],
            h["target_source"],
            h["description"],
            tuple(h["mitigations"]),
            tuple(h["mitigation_rows"]),
            h["owner"],
            h["status"],
            h["verification"],
            h["assumption"],
        )
    return out, raw["apportionment"]["method"]


def check_hazards(study: Study, err: Any) -> None:
    """Cross-file checks of the hazard log: each hazard's severity is a level of the risk
    matrix, its causes are failure cases or loss-of-function (a note when the study has no
    redundant scheme: the cause then applies to none), its schemes exist (a note for one that
    does not: a study cut down to some schemes keeps its log), its mitigation rows are rows of
    the worksheet. ``err(field, message)``
    makes the located error (a TOML field or a workbook cell)."""
    levels = [lv.id for lv in study.risk_matrix.levels] if study.risk_matrix is not None else []
    redundant = [sid for sid, sc in study.schemes.items() if sc.backup == "redundant"]
    causes = [*study.failures, LOSS_OF_FUNCTION]
    for hid, h in study.hazards.items():
        where = f"hazards.{hid}"
        if h.severity not in levels:
            raise err(
                f"{where}.severity",
                f"unknown severity level {h.severity!r}{suggestion(str(h.severity), levels)}: "
                f"expected one of the risk matrix's ({', '.join(levels)})",
            )
        for i, cause in enumerate(h.causes):
            if cause not in causes:
                raise err(
                    f"{where}.causes[{i}]",
                    f"unknown cause {cause!r}{suggestion(cause, causes)}: expected a failure "
                    "case id or loss-of-function",
                )
            if cause == LOSS_OF_FUNCTION and not redundant:
                # a note, not an error: a study cut down to a few schemes keeps its hazard log
                unused = err(
                    f"{where}.causes[{i}]",
                    "not used: no scheme of the study is redundant, and loss of "
                    "function is the hazard of a redundant scheme's channels",
                )
                warnings.warn(str(unused), FmeaNote, stacklevel=2)
        for i, sid in enumerate(h.schemes or ()):
            if sid not in study.schemes:
                # a note, as for loss-of-function: a study cut down to some schemes keeps its log
                unused = err(
                    f"{where}.schemes[{i}]",
                    f"not used: no scheme {sid!r} in the study{suggestion(sid, list(study.schemes))}",
                )
                warnings.warn(str(unused), FmeaNote, stacklevel=2)
        for i, rid in enumerate(h.mitigation_rows):
            parts = rid.split("/")
            ok = (
                len(parts) == 3
                and parts[0].removeprefix("scheme:") in study.schemes
                and parts[1].removeprefix("failure:") in study.failures
                and parts[2].removeprefix("condition:") in study.conditions
                and parts[0].startswith("scheme:")
                and parts[1].startswith("failure:")
                and parts[2].startswith("condition:")
            )
            if not ok:
                raise err(
                    f"{where}.mitigation_rows[{i}]",
                    f"{rid!r} is not a worksheet row id (expected scheme:S/failure:F/condition:C of the study's ids)",
                )


def parse_reference(f: Any, data: Mapping[str, Any]) -> dict[str, Any]:
    """Published reference results (reference-results.toml)."""
    return validate(F.REFERENCE.root, data, "", f)


def _check_references(study: Study, files: Mapping[str, Any]) -> None:
    """Cross-file checks: ids that refer to other files' ids."""
    ff = files["failures"]
    for fid, case in study.failures.items():
        for i, cid in enumerate(case.conditions):
            if cid not in study.conditions:
                raise ff.err(
                    f"failures.{fid}.conditions[{i}]",
                    f"unknown condition {cid!r}"
                    f"{suggestion(cid, list(study.conditions))} "
                    f"(known: {', '.join(study.conditions)})",
                )
    ids: dict[str, str] = {}
    for kind, names in (
        ("technology", study.technologies),
        ("failure case", study.failures),
        ("scheme", study.schemes),
        ("condition", study.conditions),
    ):
        for name in names:
            if name in ids and ids[name] != kind:
                raise files["study"].err("", f"id {name!r} is used for a {ids[name]} and a {kind}; ids must be unique")
            ids[name] = kind
    fe = files["actions"]
    for i, (key, _) in enumerate(study.entries.items()):
        for col, value, known in (
            ("scheme", key[0], study.schemes),
            ("failure", key[1], study.failures),
            ("condition", key[2], study.conditions),
        ):
            if value not in known:
                raise fe.err(f"rows[{i}].{col}", f"unknown {col} {value!r}{suggestion(value, list(known))}")
    for hazard in study.targets:
        if hazard != "loss-of-function" and hazard not in study.failures:
            raise files["study"].err(
                f"targets.{hazard}",
                f"not a hazard: expected a failure case id or "
                f"loss-of-function{suggestion(hazard, [*study.failures, 'loss-of-function'])}",
            )
        if hazard == "loss-of-function" and not any(s.backup == "redundant" for s in study.schemes.values()):
            # it was dropped silently: only a redundant scheme has that hazard (a note, not an error:
            # a study cut down to a few schemes keeps its targets)
            unused = files["study"].err(
                f"targets.{hazard}",
                "not used: no scheme of the study is redundant, and loss of "
                "function is the hazard of a redundant scheme's channels",
            )
            warnings.warn(str(unused), FmeaNote, stacklevel=2)
    ft = files["fault_trees"]
    for tid, tree in study.fault_trees.get("trees", {}).items():
        for i, target in enumerate(tree["model_of"]):
            where = f"trees.{tid}.model_of[{i}]"
            if target["scheme"] not in study.schemes:
                raise ft.err(
                    f"{where}.scheme",
                    f"unknown scheme {target['scheme']!r}{suggestion(target['scheme'], list(study.schemes))}",
                )
            if bool(target["failure"]) == bool(target["hazard"]):
                raise ft.err(where, "name a failure case (a cell) or a hazard, one of the two")
            if target["failure"] and target["failure"] not in study.failures:
                raise ft.err(
                    f"{where}.failure",
                    f"unknown failure case {target['failure']!r}{suggestion(target['failure'], list(study.failures))}",
                )
            if target["hazard"] and study.schemes[target["scheme"]].backup != "redundant":
                raise ft.err(
                    f"{where}.hazard", f"scheme {target['scheme']} is not redundant: it has no loss-of-function hazard"
                )
    _note_partly_modelled(study, ft)


def _note_partly_modelled(study: Study, ft: Any) -> None:
    """A note for an own tree that models a failure case (or the loss of function) in several
    schemes but not in every scheme that has it, no other own tree modelling it there: those
    schemes keep the generated tree, which is easily a scheme added after the tree was written."""
    trees = study.fault_trees.get("trees", {})
    modelled: dict[str, set[str]] = {}
    by_tree: dict[tuple[str, str], list[str]] = {}
    for tid, tree in trees.items():
        for target in tree["model_of"]:
            what = LOSS_OF_FUNCTION if target["hazard"] else target["failure"]
            modelled.setdefault(what, set()).add(target["scheme"])
            by_tree.setdefault((tid, what), []).append(target["scheme"])
    active = [s.id for s in study.schemes.values() if s.channels]
    redundant = [s.id for s in study.schemes.values() if s.backup == "redundant"]
    for (tid, what), schemes in by_tree.items():
        everyone = redundant if what == LOSS_OF_FUNCTION else active
        missing = [s for s in everyone if s not in modelled[what]]
        if len(set(schemes)) < 2 or not missing:
            continue
        kind = "redundant schemes" if what == LOSS_OF_FUNCTION else "schemes with actuators"
        note = ft.err(
            f"trees.{tid}.model_of",
            f"models {what} in {len(set(schemes))} of the {len(everyone)} {kind}; "
            f"{', '.join(missing)} {'keeps' if len(missing) == 1 else 'keep'} the generated tree "
            f"(add {'it' if len(missing) == 1 else 'them'} to model_of where this tree is "
            f"{'its' if len(missing) == 1 else 'their'} model too)",
        )
        warnings.warn(str(note), FmeaNote, stacklevel=3)


def check_size(study: Study, schemes: Any, failures: Any) -> None:
    """Refuse a study whose analysis would exceed the bounds of :mod:`fmea.bounds` before any
    of it is built: occurrence cells (scheme x failure case, one fault tree each), the
    actuators over all those trees, and worksheet rows (x conditions). ``schemes`` and
    ``failures`` are the field readers of the files (or sheets) the counts come from."""
    from fmea import bounds as B

    active = [s for s in study.schemes.values() if s.channels]
    cases = len(study.failures)
    cells = len(active) * cases
    if cells > B.MAX_OCCURRENCE_CELLS:
        raise schemes.err(
            "schemes",
            f"{len(active)} schemes with actuators x {cases} failure cases = {cells} "
            f"occurrence cells (one fault tree each); the toolkit builds at most "
            f"{B.MAX_OCCURRENCE_CELLS} (a bound far above any real study: docs/hostile-inputs.md)",
        )
    arch = study.architecture
    actuators = cases * sum(len(arch.select(arch.layouts[s.layout].positions)) * len(s.channels) for s in active)
    if actuators > B.MAX_TREE_ACTUATORS:
        raise schemes.err(
            "schemes",
            f"{actuators} actuators over the {cells} occurrence cells' fault trees (each "
            "cell's tree holds every actuator of its scheme); the toolkit builds at most "
            f"{B.MAX_TREE_ACTUATORS} (a bound far above any real study: docs/hostile-inputs.md)",
        )
    rows = len(active) * sum(len(f.conditions) for f in study.failures.values())
    if rows > B.MAX_WORKSHEET_ROWS:
        raise failures.err(
            "failures",
            f"{len(active)} schemes with actuators x the failure cases' conditions = {rows} "
            f"worksheet rows; the toolkit makes at most {B.MAX_WORKSHEET_ROWS} (a bound far "
            "above any real study: docs/hostile-inputs.md)",
        )


def study_files(folder: Path) -> tuple[dict[str, Path], tuple[str, ...]]:
    """The files of a study folder, the rating conventions falling back to the bundled
    study. A ``.toml`` file that is no study file is an error (a misspelt name)."""
    from fmea.resources import bundled_study_path

    known = set(FILES.values())
    for item in sorted(folder.glob("*.toml")):
        if item.name not in known:
            raise StudyError(
                str(item),
                f"not a study file{suggestion(item.name, sorted(known))} (a study folder holds "
                f"{', '.join(FILES.values())}); rename or remove it",
            )
    bundled = bundled_study_path()
    files: dict[str, Path] = {}
    defaults: list[str] = []
    for key, name in FILES.items():
        own = folder / name
        if own.is_file() or key not in FALLBACK:
            files[key] = own
        else:
            files[key] = bundled / name
            if folder.resolve() != bundled.resolve():
                defaults.append(name)
    return files, tuple(defaults)


#: File suffixes of FMEA workbooks (read by the workbook edge, :func:`fmea.load.load_study`).
WORKBOOK_SUFFIXES = (".xlsx", ".xlsm")


def load_study_folder(path: str | Path | None = None, simulators: str | Path | None = None) -> Study:
    """Load a study folder (or its ``study.toml``), or the bundled study when ``path`` is
    ``None``; with ``simulators``, the ``[simulators.NAME]`` tables of that TOML file over the
    study's own (:func:`with_simulators`). A workbook is the edge's to read
    (:func:`fmea.load.load_study` takes folders and workbooks alike)."""
    study = _load_study(path)
    return with_simulators(study, simulators) if simulators is not None else study


#: The folder loader under its old name: library code and tests load folders through it.
load_study = load_study_folder


def _load_study(path: str | Path | None) -> Study:
    from fmea.resources import bundled_study_path

    if path is None:
        folder = bundled_study_path()
    else:
        path = Path(path)
        if path.suffix.lower() in WORKBOOK_SUFFIXES:
            raise StudyError(
                str(path), "is an FMEA workbook: load it with fmea.load.load_study (the command line does)"
            )
        if path.is_dir():
            folder = path
        elif path.name.endswith(".toml") and path.is_file():
            folder = path.parent
        elif not path.exists():
            raise StudyError(str(path), "no such study: expected a study folder, its study.toml or an .xlsx workbook")
        else:
            raise StudyError(str(path), "expected a study folder, its study.toml or an .xlsx workbook")
    files, defaults = study_files(folder)
    return _load_files(files, defaults)


def _load_files(files: Mapping[str, Path], defaults: tuple[str, ...]) -> Study:
    for key in FILES:
        if key not in OPTIONAL and not files[key].is_file():
            raise StudyError(
                str(files[key]),
                f"missing: a study folder needs its own {FILES[key]} (docs/study-format.md describes it)",
            )
    fields = {key: _Fields(p) for key, p in files.items()}

    def data(key: str) -> dict[str, Any]:
        return _read_toml(files[key]) if files[key].is_file() else {}

    sdata = data("study")
    meta, settings, limits, redundancy, simulators, (error_factor, error_source) = parse_study_data(
        fields["study"], sdata
    )
    error_factors: dict[tuple[str, str], float] = {}
    technologies = parse_technologies(fields["technologies"], data("technologies"), error_factors)
    hazards, method = (
        parse_hazards(fields["hazards"], data("hazards")) if files["hazards"].is_file() else ({}, "proportional")
    )
    architecture = parse_architecture(fields["architecture"], data("architecture"))
    study = Study(
        meta=meta,
        architecture=architecture,
        technologies=technologies,
        failures=parse_failures(fields["failures"], data("failures"), technologies, architecture),
        schemes=parse_schemes(fields["schemes"], data("schemes"), technologies, architecture),
        conditions=parse_conditions(fields["conditions"], data("conditions")),
        scales=parse_scales(fields["scales"], data("scales"), str(files["scales"])),
        action_priority=parse_action_priority(
            fields["action_priority"], data("action_priority"), str(files["action_priority"])
        ),
        limits=limits,
        settings=settings,
        redundancy=redundancy,
        targets=parse_targets(fields["study"], sdata),
        hazards=hazards,
        apportionment_method=method,
        risk_matrix=parse_risk_matrix(fields["risk_matrix"], data("risk_matrix")),
        entries=parse_entries(fields["actions"], data("actions")) if files["actions"].is_file() else {},
        simulators=simulators,
        fault_trees=parse_fault_trees(fields["fault_trees"], data("fault_trees"))
        if files["fault_trees"].is_file()
        else {},
        reference=parse_reference(fields["reference"], data("reference")) if files["reference"].is_file() else None,
        error_factors=error_factors,
        uncertainty_error_factor=error_factor,
        uncertainty_source=error_source,
        path=files["study"].parent,
        defaults_from=defaults,
        simulator_origin={name: str(files["study"]) for name in simulators},
        revisions=parse_revisions(fields["study"], sdata),
    )
    _check_references(study, fields)
    check_common_cause(study, fields["study"].err)
    check_size(study, fields["schemes"], fields["failures"])
    check_hazards(study, fields["hazards"].err)
    study = in_row_order(study)
    if study.fault_trees:
        from fmea.model.usertrees import build_user_trees

        build_user_trees(study.fault_trees, technologies, files["fault_trees"])  # validate the logic now, located
    if files["design_space"].is_file():  # its references to the study: fmea.model.designspace.design_space_of
        space = validate(F.DESIGN_SPACE.root, data("design_space"), "", fields["design_space"])
        study = replace(study, design_space=space)
    return study


def with_simulators(study: Study, path: str | Path) -> Study:
    """``study`` with the ``[simulators.NAME]`` tables of the TOML file ``path`` (a
    simulators file, or any study's ``study.toml``) over its own. This is how a workbook
    study — which never carries simulator configuration — gets a program to run: from a file
    the user names on the command line."""
    path = Path(path)
    data = _read_toml(path)
    f = _Fields(path)
    raw = data.get("simulators", {})
    if not isinstance(raw, Mapping) or not raw:
        raise f.err("simulators", "no [simulators.NAME] table in this file")
    tables = {}
    for name, table in raw.items():
        if not isinstance(table, Mapping):
            raise f.err(f"simulators.{name}", "expected a table of the plugin's options")
        tables[str(name)] = dict(table)
    origin = {**study.simulator_origin, **{name: str(path.resolve()) for name in tables}}
    return replace(study, simulators={**study.simulators, **tables}, simulator_origin=origin)
