"""The layout of an FMEA workbook: sheet names, header texts and which study field each holds.

Export and import both read these tables, so a header written is a header read back. A
column is *input* (the engineer edits it; the import reads it), *computed* (the toolkit
writes it on every run; an edit is recomputed away) or *hidden* (what the toolkit wrote into
an input cell, kept so the import can tell an engineer's edit from the toolkit's own number).

How an edit of S (O, D alike) is read back: the hidden ``S written`` holds the S the toolkit
wrote. If the S cell differs from it, the engineer typed a new rank: it becomes the override
(none if it equals ``S computed``). Otherwise the ``S override`` column is the override (the
study's own, or one the engineer typed there). An override counts only with a justification.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fmea.severity import indicators as I

if TYPE_CHECKING:
    from fmea.severity.indicators import Indicator

TOOL_AUTHOR = "fmea-steering"  # author of the comments the toolkit writes (regenerated, not carried over)

#: The layout version of the workbooks this toolkit writes, on the Cover (``workbook_format``).
#: A workbook without one is format 1 (fmea-steering 0.1.0); an older format is read with the
#: defaults of what later formats added (a one-line note says which; ``fmea upgrade`` writes it
#: in this format); a newer one is refused, naming both versions.
WORKBOOK_FORMAT = 2
#: The first format the reader knows: the first with the architecture on sheets (Positions, Layouts).
FIRST_WORKBOOK_FORMAT = 1
FORMAT_KEY = "workbook_format"
#: The package version that introduced each workbook format (a new format is at least a minor
#: release: a test holds the package version to it).
FORMAT_VERSIONS: dict[int, str] = {1: "0.1.0", 2: "0.2.0"}
#: What each format added, and what a workbook of an earlier format is read with.
FORMAT_ADDITIONS: dict[int, tuple[str, ...]] = {
    2: (
        "the workbook format on the Cover",
        "the Common cause sheet (declared common-cause groups; an older workbook declares none)",
        "the Settings row redundancy ccf (which parts share a common cause; an older workbook: same-subsystem, the "
        "sub-systems of one id, as it was computed then)",
        "a layout without positions written as none (an older workbook's blank cell is read as none)",
        "the results sheets protected",
    ),
}

COVER = "Cover"
FMEA = "FMEA"
TECHNOLOGIES = "Technologies"
RATES = "Failure rates"
CASES = "Failure cases"
MAPPING = "Mapping"
SCHEMES = "Schemes"
CHANNELS = "Channels"
CONDITIONS = "Conditions"
POSITIONS = "Positions"
LAYOUTS = "Layouts"
SCALE_SHEETS = {"occurrence": "Occurrence scale", "severity": "Severity scale", "detection": "Detection scale"}
AP = "Action priority"
SETTINGS = "Settings"
FAULT_TREES = "Fault trees"
REFERENCE = "Reference results"
OCCURRENCE = "Occurrence"
HAZARD = "Hazards"
SEVERITY = "Severity"
RPN_MATRIX = "RPN matrix"
RANK_STABILITY = "Rank stability"
TARGETS = "Targets"
HAZARD_LOG = "Hazard log"
RISK_MATRIX = "Risk matrix"
REVISIONS = "Revisions"
HAZARD_VERDICTS = "Hazard verdicts"
APPORTIONMENT = "Apportionment"
COMMON_CAUSE = "Common cause"

#: Sheets the import reads (Fault trees and Reference results only when present).
INPUT_SHEETS = (
    COVER,
    FMEA,
    POSITIONS,
    LAYOUTS,
    TECHNOLOGIES,
    RATES,
    CASES,
    MAPPING,
    SCHEMES,
    CHANNELS,
    CONDITIONS,
    *SCALE_SHEETS.values(),
    AP,
    SETTINGS,
)
#: Sheets the toolkit writes from results (never read back).
RESULT_SHEETS = (OCCURRENCE, HAZARD, TARGETS, HAZARD_VERDICTS, APPORTIONMENT, SEVERITY, RPN_MATRIX, RANK_STABILITY)
#: Input sheets a workbook may lack: the hazard log (none then), the risk matrix (then the
#: bundled study's, with a note), the common-cause groups (none declared) and the revision
#: history (the study's revision alone) — a workbook written before the toolkit had them.
#: The design space ``fmea explore`` searches (design-space.toml): one row per field.
DESIGN_SPACE = "Design space"
#: Its columns: the field's path as in design-space.toml, its value, and what it is (not read).
DESIGN_SPACE_HEADER = ("field", "value", "what it is")
#: Fields whose value is a list, written as comma-separated items in one cell.
DESIGN_SPACE_LISTS = ("options", "minimise", "backups")
#: Fields that are true or false, written as the text ``true`` / ``false`` (a spreadsheet's own
#: booleans are read too, and the ``=TRUE()`` / ``=FALSE()`` LibreOffice saves them as).
DESIGN_SPACE_FLAGS = ("targets_met", "no_flagged_rows")
OPTIONAL_INPUT_SHEETS = (HAZARD_LOG, RISK_MATRIX, COMMON_CAUSE, REVISIONS, DESIGN_SPACE)
TOOL_SHEETS = (*INPUT_SHEETS, *OPTIONAL_INPUT_SHEETS, FAULT_TREES, REFERENCE, *RESULT_SHEETS)


@dataclass(frozen=True)
class Column:
    """One column of a table sheet: header text, the field it holds, width, and its kind."""

    header: str
    field: str
    width: float = 14
    kind: str = "input"  # input | computed | hidden
    wrap: bool = False
    note: str = ""


# --------------------------------------------------------------------------- the FMEA sheet

_FMEA_HEAD: tuple[Column, ...] = (
    Column("Item", "item", 22, "computed", True, "The scheme (from the Schemes sheet)"),
    Column("Function", "function", 30, "computed", True),
    Column("Failure mode", "failure_mode", 28, "computed", True, "From the Failure cases sheet"),
    Column("Condition", "condition_label", 24, "computed", True),
    Column("Effect", "effect", 32, "computed", True),
    Column(
        "S",
        "severity",
        5,
        "input",
        False,
        "Severity rank 1-10, computed from the severity source. Type another rank here AND a reason in "
        "'S justification' to override it; without a reason the override is ignored and flagged.",
    ),
    Column("Cause", "cause", 32, "computed", True, "From the Mapping sheet"),
    Column(
        "O",
        "occurrence",
        5,
        "input",
        False,
        "Occurrence rank 1-10, computed from the failure rates. Type another rank here AND a reason in "
        "'O justification' to override it; without a reason the override is ignored and flagged.",
    ),
    Column(
        "Prevention control",
        "prevention_control",
        18,
        "input",
        True,
        "The control that prevents the cause or lowers its occurrence (AIAG-VDA: current prevention control)",
    ),
    Column(
        "Detection control",
        "detection_control",
        18,
        "input",
        True,
        "The control that detects this failure (the engineer's entry; the toolkit notes a default D otherwise)",
    ),
    Column("D", "detection", 5, "input", False, "Detection rank 1-10 (Detection scale sheet)"),
    Column("RPN", "rpn", 7, "computed", False, "Live formula: S x O x D (Eq. 9 of the method)"),
    Column("AP", "ap", 6, "computed", False, "Live formula: Action Priority from the 'Action priority' sheet"),
    Column("Recommended action", "recommended_action", 30, "input", True),
    Column("Responsibility", "responsibility", 16, "input", True),
    Column("Target date", "target_date", 12, "input"),
    Column(
        "Status",
        "status",
        12,
        "input",
        True,
        "open, decided, implemented, completed or discarded (a drop-down; completed and discarded close the action)",
    ),
    Column("Action taken", "action_taken", 30, "input", True, "What was done, with a reference to its evidence"),
    Column("Completion date", "completion_date", 12, "input", False, "When the action was done (a date)"),
    Column("S after", "severity_after", 6, "input", False, "S after the action, 1-10 (AIAG-VDA step 6)"),
    Column(
        "O after",
        "occurrence_after",
        6,
        "input",
        False,
        "O after the action, 1-10; below the row's O it counts only with the change named in "
        "'O after justification' (ignored and flagged without)",
    ),
    Column("D after", "detection_after", 6, "input", False, "D after the action, 1-10"),
    Column("RPN after", "rpn_after", 7, "computed", False, "Live formula: S after x O after x D after"),
    Column(
        "AP after",
        "ap_after",
        6,
        "computed",
        False,
        "Live formula: Action Priority after the action, from the 'Action priority' sheet",
    ),
    Column("Remarks", "remarks", 30, "input", True),
    Column("S justification", "severity_justification", 24, "input", True),
    Column("O justification", "occurrence_justification", 24, "input", True),
    Column(
        "O after justification",
        "occurrence_after_justification",
        24,
        "input",
        True,
        "The change that lowers O after the action (a design change, a new failure rate, redundancy)",
    ),
    Column("Flags", "flags", 30, "computed", True),
    Column(
        "Scheme",
        "scheme",
        10,
        "input",
        False,
        "Scheme id (Schemes sheet); with Failure case and Condition id it names the row",
    ),
    Column("Failure case", "failure", 16, "input", False, "Failure case id (Failure cases sheet)"),
    Column("Condition id", "condition", 10, "input", False, "Condition id (Conditions sheet)"),
    Column("Configuration", "configuration", 10, "computed"),
    Column("S computed", "severity_computed", 9, "computed", False, "The rank the severity source gives"),
    Column("O computed", "occurrence_computed", 9, "computed", False, "The rank the failure rates give"),
    Column(
        "S override",
        "severity_override",
        9,
        "input",
        False,
        "The engineer's S override, counted only with an S justification (ignored and flagged without)",
    ),
    Column(
        "O override",
        "occurrence_override",
        9,
        "input",
        False,
        "The engineer's O override, counted only with an O justification (ignored and flagged without)",
    ),
    Column("D entered", "detection_entered", 8, "hidden"),
    Column("S written", "severity_written", 6, "hidden"),
    Column("O written", "occurrence_written", 6, "hidden"),
    Column("D written", "detection_written", 6, "hidden"),
    Column("Severity basis", "severity_basis", 30, "computed", True),
    Column("Decisive indicator", "severity_indicator", 12, "computed"),
    Column("Indicator value", "severity_value", 10, "computed"),
    Column("Reference value", "severity_reference", 10, "computed"),
    Column("Limit", "severity_limit", 8, "computed"),
    Column("Severity factor s", "severity_factor", 9, "computed"),
)
_FMEA_TAIL: tuple[Column, ...] = (
    Column("Severity source", "severity_source", 24, "computed", True),
    Column("P per h", "probability_per_h", 10, "computed"),
    Column("Occurrence basis", "occurrence_basis", 30, "computed", True),
    Column("Top event", "top_event", 24, "computed"),
    Column("Cause ids", "cause_ids", 30, "computed"),
    Column("Failure type", "failure_type", 12, "computed"),
    Column("Targets", "targets", 12, "computed"),
    Column("Row id", "row_id", 40, "computed"),
    Column("Assessed", "assessed", 8, "computed"),
    Column(
        "Records",
        "records",
        8,
        "computed",
        False,
        "Records (irregularity seeds) the severity rests on: 1 as in the paper; EN 14363's statistical "
        "treatment needs at least 20 ('fmea run --records 20')",
    ),
    Column(
        "Severity spread",
        "severity_spread",
        40,
        "computed",
        True,
        "With several records: each indicator's EN 14363 estimate = mean + k x s and its range over the records",
    ),
    Column(
        "P(O differs)",
        "occurrence_p_differs",
        9,
        "computed",
        False,
        "Monte Carlo over the failure rates: probability that O differs from its nominal rank "
        "(empty unless 'fmea run --samples N'; details on the Rank stability sheet)",
    ),
    Column("RPN 5 %", "rpn_p05", 8, "computed", False, "Monte Carlo: 5th percentile of S x O x D with S and D fixed"),
    Column("RPN 95 %", "rpn_p95", 8, "computed", False, "Monte Carlo: 95th percentile of S x O x D with S and D fixed"),
)


def indicator_columns(indicators: Iterable[Indicator] = I.CORE_INDICATORS) -> tuple[Column, ...]:
    """One computed column per ranked indicator: its rank by Eq. 10 (``S (Y/Q)``), from the
    indicator registry (:mod:`fmea.severity.indicators`)."""
    return tuple(Column(i.column_title, i.rank_column, 7, "computed", False, i.note) for i in I.ranked(indicators))


def fmea_columns(indicators: Iterable[Indicator] = I.CORE_INDICATORS) -> tuple[Column, ...]:
    """FMEA sheet columns: the usual FMEA order, then the toolkit's ids and bases, with a rank
    column for each ranked indicator of ``indicators`` (the core's and the severity source's own)."""
    return (*_FMEA_HEAD, *indicator_columns(indicators), *_FMEA_TAIL)


def is_indicator_column(header: str) -> bool:
    """Whether a FMEA-sheet header is a per-indicator rank column the toolkit writes
    (``S (…)``): computed on every run, never read back as the engineer's own column."""
    return header.startswith("S (") and header.endswith(")")


#: FMEA sheet columns with the core's indicators.
FMEA_COLUMNS: tuple[Column, ...] = fmea_columns()
FMEA_BY_HEADER = {c.header: c for c in FMEA_COLUMNS}
FMEA_BY_FIELD = {c.field: c for c in FMEA_COLUMNS}
FMEA_KEY_HEADERS = ("Scheme", "Failure case", "Condition id")
#: Headers the import cannot do without.
FMEA_REQUIRED = (
    *FMEA_KEY_HEADERS,
    "S",
    "O",
    "D",
    "S override",
    "O override",
    "D entered",
    "S written",
    "O written",
    "D written",
)
#: Engineer columns that become RowEntry text fields.
ENTRY_TEXT_FIELDS = (
    "prevention_control",
    "detection_control",
    "recommended_action",
    "responsibility",
    "target_date",
    "status",
    "action_taken",
    "completion_date",
    "remarks",
    "severity_justification",
    "occurrence_justification",
    "occurrence_after_justification",
)
#: Engineer columns that become RowEntry ranks as typed (no computed value behind them).
ENTRY_RANK_FIELDS = ("severity_after", "occurrence_after", "detection_after")

# --------------------------------------------------------------------------- input sheets

TECH_COLUMNS = (
    Column("id", "id", 10),
    Column("label", "label", 30, wrap=True),
    Column("description", "description", 60, wrap=True),
    Column("force_max_kN", "force_max_kN", 14),
)
RATE_COLUMNS = (
    Column("technology", "technology", 12),
    Column("sub-system", "subsystem", 16),
    Column("label", "label", 26, wrap=True),
    Column("rate_per_h", "rate_per_h", 12, note="Failure rate per hour (of one unit)"),
    Column("source", "source", 44, wrap=True),
    Column(
        "error_factor",
        "error_factor",
        12,
        note="Lognormal error factor of the rate (95th percentile / median); empty: the study default",
    ),
    Column(
        "scope", "scope", 13, note="per-actuator, per-channel or per-vehicle; empty: as each failure case's scope says"
    ),
    Column("vote", "vote", 8, note="MooN, e.g. 2oo3: N identical units of which M must work; empty: one unit"),
    Column(
        "vote_beta",
        "vote_beta",
        10,
        note="beta of the common cause among the vote's units; empty: redundancy.beta_identical",
    ),
)
CASE_COLUMNS = (
    Column("id", "id", 16),
    Column("type", "type", 16),
    Column("label", "label", 40, wrap=True),
    Column("configuration", "configuration", 13, note="one, group or all"),
    Column(
        "targets",
        "targets",
        18,
        note="all; position ids (Positions sheet) separated by spaces; or a "
        "group selection such as side=left or axle=a1,a6",
    ),
    Column("scope", "scope", 13, note="per-actuator, per-channel or per-vehicle"),
    Column("conditions", "conditions", 16, note="condition ids, separated by spaces"),
    Column("effect", "effect", 50, wrap=True),
    Column(
        "detection_delay_s",
        "detection_delay_s",
        12,
        note="seconds from this failure to the stand-by taking over in every redundant scheme; "
        "empty: each scheme's detection_delay_s",
    ),
)
SCHEME_COLUMNS = (
    Column("id", "id", 12),
    Column("label", "label", 36, wrap=True),
    Column("column", "column", 8),
    Column("row", "row", 6),
    Column("layout", "layout", 16, note="a layout of the Layouts sheet"),
    Column("backup", "backup", 16, note="none, parallel-spring or redundant"),
    Column(
        "needed", "needed", 8, note="channels that must work at a position (M of an M-out-of-N vote; 1 for stand-by)"
    ),
    Column("parallel_spring_N_per_m", "parallel_spring_N_per_m", 14),
    Column("bushing_stiffness_N_per_m", "bushing_stiffness_N_per_m", 14),
    Column(
        "passive_stiffness_N_per_m",
        "passive_stiffness_N_per_m",
        14,
        note="stiffness of the passive element at a position without an actuator",
    ),
    Column("description", "description", 30, wrap=True),
    Column(
        "detection_delay_s",
        "detection_delay_s",
        12,
        note="redundant schemes: seconds from a channel's failure to the stand-by taking over "
        "(0: at once, the paper's assumption); 0 for the others",
    ),
)
#: Columns the export always fills: a blank one is an error on import, never the parser's default.
SCHEME_FILLED = (
    "backup",
    "row",
    "needed",
    "parallel_spring_N_per_m",
    "bushing_stiffness_N_per_m",
    "passive_stiffness_N_per_m",
    "detection_delay_s",
)
CHANNEL_COLUMNS = (
    Column("scheme", "scheme", 12),
    Column("id", "id", 10, note="the channel's id"),
    Column("role", "role", 10, note="active or standby"),
    Column(
        "technology",
        "technology",
        24,
        note="a technology id, or one per position group: GROUP-KIND: GROUP=TECH, … (bogie: front=EHA, rear=HSA)",
    ),
    Column("force_max_kN", "force_max_kN", 14),
)
POSITION_COLUMNS = (Column("id", "id", 12), Column("label", "label", 36, wrap=True))
LAYOUT_COLUMNS = (
    Column("id", "id", 16),
    Column("label", "label", 40, wrap=True),
    Column(
        "positions",
        "positions",
        24,
        note="all; position ids separated by spaces; a group "
        "selection such as side=left or axle=a1,a6; or none "
        "(the passive vehicle)",
    ),
    Column("linkage", "linkage", 12, note="a group kind whose positions a passive linkage couples; empty: none"),
    Column("passive_element", "passive_element", 18, note="what sits at a position without an actuator"),
)
CONDITION_COLUMNS = (
    Column("id", "id", 10),
    Column("label", "label", 44, wrap=True),
    Column("short", "short", 7),
    Column("speed_kmh", "speed_kmh", 11),
    Column("radius_m", "radius_m", 10, note="empty for tangent (straight) track"),
    Column("cant_deficiency_m_per_s2", "cant_deficiency_m_per_s2", 14),
    Column("transition_length_m", "transition_length_m", 12),
    Column("hand", "hand", 7, note="left or right curve"),
    Column("irregularity", "irregularity", 22, wrap=True),
)
CONDITION_FILLED = ("cant_deficiency_m_per_s2", "transition_length_m", "hand")
#: The Common cause sheet: the declared common-cause groups (``redundancy.ccf_groups``); which
#: rule pairs the other parts is the Settings row ``redundancy ccf``.
CCF_COLUMNS = (
    Column("id", "id", 16, note="The group's id"),
    Column(
        "members",
        "members",
        40,
        wrap=True,
        note="The parts one cause can fail together: TECHNOLOGY/SUBSYSTEM separated by spaces, at most "
        "one sub-system of each technology, e.g. HSA/controller EHA/controller",
    ),
    Column(
        "beta",
        "beta",
        8,
        note="Its beta; empty: beta_identical for parts of one technology, "
        "beta_dissimilar for parts of several (Settings sheet)",
    ),
    Column("label", "label", 30, wrap=True, note="What the common cause is"),
    Column("source", "source", 40, wrap=True, note="Where the pairing and its beta come from"),
)
#: Per sheet, the columns the toolkit added after its first workbooks, and how a workbook
#: without the column altogether is read (their fields' defaults; a blank cell in the column
#: is still an error).
ADDED_COLUMNS: dict[str, dict[str, str]] = {
    SCHEMES: {"detection_delay_s": "0 s: the stand-by takes over at once, as before the column existed"},
    CONDITIONS: {"hand": "'left': left-hand curves, as before the column existed"},
}
SCALE_KEYS = ("quantity", "unit", "source", "correction")
SCALE_COLUMNS = (
    Column("rank", "rank", 7),
    Column("impact", "impact", 16, wrap=True),
    Column("description", "description", 50, wrap=True),
    Column("from", "from", 12, note="lower bound (inclusive); empty: open below"),
    Column("below", "below", 12, note="upper bound (exclusive); empty: open above"),
)
SCALE_HEADER_ROW = len(SCALE_KEYS) + 2
AP_HEADER_ROW = 2
AP_FIRST_ROW = 3  # row of S=1, O=1; the row of (S, O) is AP_FIRST_ROW + 10 (S - 1) + (O - 1)
SETTINGS_SECTIONS = ("settings", "limits", "redundancy", "uncertainty", "targets")
#: Settings-sheet sections that hold the architecture's vehicle texts and drawing settings.
ARCHITECTURE_SECTIONS = ("vehicle", "drawing")
COVER_HEADER = "Study field"
PROVENANCE_HEADER = "Provenance (written by the toolkit; only workbook_format is read back)"

#: Per table sheet: (header row, the headers that name a row). Used to carry comments over.
ROW_KEYS: dict[str, tuple[int, tuple[str, ...]]] = {
    FMEA: (1, FMEA_KEY_HEADERS),
    TECHNOLOGIES: (1, ("id",)),
    RATES: (1, ("technology", "sub-system")),
    CASES: (1, ("id",)),
    MAPPING: (1, ("technology", "sub-system")),
    SCHEMES: (1, ("id",)),
    CHANNELS: (1, ("scheme", "id")),
    POSITIONS: (1, ("id",)),
    LAYOUTS: (1, ("id",)),
    CONDITIONS: (1, ("id",)),
    SETTINGS: (1, ("section", "field")),
    COMMON_CAUSE: (1, ("id",)),
    AP: (AP_HEADER_ROW, ("S", "O")),
    REVISIONS: (1, ("id",)),
    **{name: (SCALE_HEADER_ROW, ("rank",)) for name in SCALE_SHEETS.values()},
}


#: The cell text of a layout without positions (the passive vehicle): a blank cell is an error.
NO_POSITIONS = "none"


def selection_text(selection: object) -> str:
    """A position selection as one cell's text: ``all``, ids separated by spaces, group
    selections ``kind=name[,name…]`` separated by spaces, or ``none`` for no position (never
    a blank cell: a blank is an error when read back)."""
    if selection == "all":
        return "all"
    if isinstance(selection, (list, tuple)):
        return " ".join(map(str, selection)) if selection else NO_POSITIONS
    if isinstance(selection, dict):
        return " ".join(f"{k}={','.join(v) if isinstance(v, (list, tuple)) else v}" for k, v in selection.items())
    return str(selection)


def parse_selection(text: str) -> object:
    """The inverse of :func:`selection_text`."""
    words = text.split()
    if words == ["all"]:
        return "all"
    if words == [NO_POSITIONS]:
        return []
    if words and all("=" in w for w in words):
        out: dict[str, object] = {}
        for w in words:
            kind, _, names = w.partition("=")
            parts = [n for n in names.split(",") if n]
            out[kind] = parts[0] if len(parts) == 1 else parts
        return out
    return words


# --------------------------------------------------------------------------- the hazard log and the risk matrix

#: The Hazard log sheet: the apportionment method in row 1, the table from HAZARD_HEADER_ROW.
HAZARD_HEADER_ROW = 3
HAZARD_METHOD_KEY = "apportionment method"
HAZARD_COLUMNS = (
    Column("id", "id", 8, note="The hazard's id (e.g. H01)"),
    Column("title", "title", 40, wrap=True),
    Column("severity", "severity", 13, note="A severity level id of the Risk matrix sheet"),
    Column("causes", "causes", 26, wrap=True, note="Failure case ids and/or loss-of-function, separated by spaces"),
    Column("schemes", "schemes", 14, wrap=True, note="all, or scheme ids separated by spaces"),
    Column(
        "tolerable_per_h",
        "tolerable_per_h",
        12,
        note="The tolerable hazard rate per hour, or leave it blank and give a SIL",
    ),
    Column("sil", "sil", 6, note="Or a SIL 1-4: the tolerable rate is its band's upper bound"),
    Column("target_source", "target_source", 24, wrap=True),
    Column("description", "description", 40, wrap=True),
    Column("mitigations", "mitigations", 36, wrap=True, note="One mitigation per line"),
    Column(
        "mitigation_rows",
        "mitigation_rows",
        30,
        wrap=True,
        note="Worksheet row ids whose actions mitigate it, separated by spaces",
    ),
    Column("owner", "owner", 18, wrap=True),
    Column("status", "status", 12, note="open, mitigated, closed or transferred"),
    Column("verification", "verification", 36, wrap=True),
    Column("assumption", "assumption", 30, wrap=True, note="What of the entry is assumed (blank: nothing)"),
)
#: The Revisions sheet: the revision history, oldest first (the last row is the current revision).
REVISION_COLUMNS = (
    Column(
        "id",
        "id",
        8,
        note="The revision's letter or number; the first is the study's revision (Cover), the "
        "last the current one — add a row for a new revision",
    ),
    Column("date", "date", 12),
    Column("author", "author", 18, wrap=True),
    Column("description", "description", 50, wrap=True),
    Column(
        "changes",
        "changes",
        70,
        wrap=True,
        note="The change record from the revision before, written by 'fmea diff OLD NEW --record'",
    ),
)
#: The Reference results sheet: its keys in column A (values in B), then the table.
REFERENCE_KEYS = ("source", "label", "relative_tolerance")
REFERENCE_HEADER_ROW = len(REFERENCE_KEYS) + 2
#: The kinds of reference result, one list each in reference-results.toml.
REFERENCE_KINDS = ("occurrence", "rpn", "severity")
REFERENCE_COLUMNS = (
    Column("kind", "kind", 11, note="occurrence, rpn or severity"),
    Column("scheme", "scheme", 10),
    Column("failure", "failure", 16),
    Column("condition", "condition", 11, note="rpn and severity rows"),
    Column("indicator", "indicator", 18, note="severity rows: overall or an indicator name"),
    Column("rank", "rank", 7, note="occurrence and severity rows"),
    Column("probability_per_h", "probability_per_h", 14, note="occurrence rows, where published"),
    Column("rpn", "rpn", 7, note="rpn rows"),
)
#: The Risk matrix sheet: sections, each a title in column A, then its header row and rows.
RISK_SOURCE_KEY = "source"
RISK_SECTIONS = ("frequency categories", "severity levels", "classes", "matrix")
RISK_CATEGORY_COLUMNS = ("id", "label", "description", "from_per_h", "below_per_h")
RISK_LEVEL_COLUMNS = ("id", "label", "description")
RISK_CLASS_COLUMNS = ("id", "label", "requirement", "colour")


def technology_cell(by_group: tuple[str, tuple[tuple[str, str], ...]]) -> str:
    """The Channels sheet's text of a technology per position group: ``bogie: front=EHA, rear=HSA``."""
    kind, pairs = by_group
    return f"{kind}: " + ", ".join(f"{name}={tech}" for name, tech in pairs)


_TECH_GROUP = re.compile(r"^\s*([^:=,\s]+)\s*:\s*(.+?)\s*$")
_TECH_PAIR = re.compile(r"^\s*([^:=,\s]+)\s*=\s*([^:=,\s]+)\s*$")


def parse_technology_cell(text: str) -> str | dict[str, dict[str, str]] | None:
    """A Channels sheet's technology: an id as it is, ``KIND: GROUP=TECH, …`` as the table
    ``{KIND: {GROUP: TECH}}`` of ``schemes.toml``; ``None`` for text of neither form."""
    if ":" not in text and "=" not in text:
        return text
    m = _TECH_GROUP.match(text)
    if m is None:
        return None
    groups: dict[str, str] = {}
    for part in m.group(2).split(","):
        p = _TECH_PAIR.match(part)
        if p is None or p.group(1) in groups:
            return None
        groups[p.group(1)] = p.group(2)
    return {m.group(1): groups}
