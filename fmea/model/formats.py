"""The study files' formats: the schemas the loader validates against and the reference
``docs/study-format.md`` is generated from (``python -m fmea.model.formats`` prints it; a
test keeps the committed file equal to it, and validates every example).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from importlib import metadata
from typing import Any

from fmea import bounds as B
from fmea.model.schema import Choice, FileSchema, FreeTable, IdMap, ListOf, Reporter, Table, Value, markdown

T = "text"
N = "number"
I = "integer"

SCOPES = ("per-actuator", "per-channel", "per-vehicle")
CONFIGURATIONS = ("one", "group", "all")
BACKUPS = ("none", "parallel-spring", "redundant")
ROLES = ("active", "standby")
GATE_KINDS = ("and", "or", "atleast", "not", "xor", "nand", "nor")
CCF_MODELS = ("beta-factor", "MGL", "alpha-factor")
#: How redundant channels share common causes (``[redundancy] ccf``).
CCF_RULES = ("same-subsystem", "declared", "none")
AP_LEVELS = ("H", "M", "L")


def _text(doc: str, default: Any = "", **kw: Any) -> Value:
    return Value(T, doc, default=default, **kw)


def _selection(doc: str, default: Any = ...) -> Choice:
    """Positions chosen by id, by group or all of them."""
    forms = (Value(T, "all", choices=("all",)), Value("texts", "position ids"), FreeTable("group selection", "any"))
    text = (
        '`"all"`, a list of position ids, or a table selecting by group, e.g. `{ side = "left" }` or '
        '`{ axle = ["a1", "a6"] }`'
    )
    meaning = f"{doc} A group table selects the positions that, for each kind it names, are in one of its groups."
    return Choice(text, forms, **({} if default is ... else {"default": default}), meaning=meaning)


# --------------------------------------------------------------------------- study.toml


def _check_ap_flag(data: Mapping[str, Any], where: str, r: Reporter) -> None:
    for i, level in enumerate(data["ap_flag"]):
        if level not in AP_LEVELS:
            raise r.err(f"{where}.ap_flag[{i}]", f"expected H, M or L, got {level!r}")


def _check_revisions(data: Mapping[str, Any], where: str, r: Reporter) -> None:
    revisions = data["revisions"]
    if len(revisions) > B.MAX_REVISIONS:
        raise r.err(
            "revisions",
            f"{len(revisions)} revisions; a study has at most {B.MAX_REVISIONS} (a bound of the "
            "toolkit: docs/hostile-inputs.md)",
        )
    seen: dict[str, int] = {}
    for i, rev in enumerate(revisions):
        if not rev["id"].strip():
            raise r.err(f"revisions[{i}].id", "blank; expected the revision's letter or number")
        if rev["id"] in seen:
            raise r.err(f"revisions[{i}].id", f"duplicate revision {rev['id']!r} (also revisions[{seen[rev['id']]}])")
        seen[rev["id"]] = i


def _check_target(data: Mapping[str, Any], where: str, r: Reporter) -> None:
    if (data["tolerable_per_h"] is None) == (data["sil"] is None):
        raise r.err(where, "give a tolerable_per_h or a sil, one of the two")


STUDY = FileSchema(
    name="study.toml",
    doc="What the study is, how it is rated, the EN 14363 limits, the common-cause and exposure assumptions, "
    "and the configuration of simulator plugins.",
    root=Table(
        "",
        {
            "study": Table(
                "The study's identity and the texts the worksheet and report use.",
                {
                    "id": _text("A short id of the study.", default=...),
                    "title": _text("The study's title (cover of the workbook and report)."),
                    "revision": _text("Revision letter or number."),
                    "date": Value("date", "Date of the revision (text or a TOML date).", default=""),
                    "author": _text("Who wrote this revision."),
                    "approver": _text("Who approves it (sign-off block)."),
                    "system": _text("The system in one line (cover, summary)."),
                    "description": _text("The system in a paragraph (report: system description)."),
                    "function": _text("The function of the item (the FMEA worksheet's Function column)."),
                    "scheme_caption": _text("Caption of the figure that draws the schemes."),
                    "source": _text("Where the study's data come from."),
                    "document_id": _text("The document number the report carries (front matter, footer)."),
                },
                required=True,
            ),
            "revisions": ListOf(
                "The revision history, oldest first (the report's revision history table, the "
                "workbook's Revisions sheet). The study's `revision` starts it; the revision shown "
                "everywhere (report, summary, provenance, output names) is the last entry's. Without it "
                "the study's `revision`, `date` and `author` are its one revision; a `revision` that is "
                "not in it is taken as its newest entry (so changing the revision letter alone also "
                "makes a new revision).",
                Table(
                    "",
                    {
                        "id": _text("The revision's letter or number.", default=...),
                        "date": Value("date", "Its date (text or a TOML date).", default=""),
                        "author": _text("Who made it."),
                        "description": _text("What the revision is, in your words."),
                        "changes": _text(
                            "The change record from the previous revision, written by `fmea diff OLD NEW "
                            "--record` (replaced when recorded again)."
                        ),
                    },
                ),
            ),
            "settings": Table(
                "How the study is rated.",
                {
                    "severity_source": _text(
                        "Where severities come from unless --severity says otherwise: a simulator "
                        "plugin name (`fmea plugins`), a recorded dataset, or the path of a recorded "
                        "table relative to the study folder (`results.csv`, `results.xlsx#Sheet`)."
                    ),
                    "severity_exponent": Value(
                        N, "Exponent n of the severity factor (paper Eq. 10).", default=2.0, positive=True, maximum=10.0
                    ),
                    "default_detection": Value(
                        I, "Detection rank of every row the engineer has not rated.", default=1, minimum=1, maximum=10
                    ),
                    "rpn_threshold": Value(
                        I, "Rows with RPN at or above this are flagged.", default=100, minimum=1, maximum=1000
                    ),
                    "ap_flag": Value(
                        "texts", "Action Priority levels that flag a row.", default=["H"], choices=AP_LEVELS
                    ),
                },
                check=_check_ap_flag,
            ),
            "limits": Table(
                "EN 14363 limits of the severity factor (paper Eq. 10).",
                {
                    "y_over_q": Value(
                        N, "(Y/Q)lim, the derailment quotient's limit.", default=0.8, positive=True, maximum=5.0
                    ),
                    "track_shift_alpha": Value(
                        N,
                        "α of (ΣY)lim = α (10 + 2Q0/3) kN (1 for passenger vehicles, 0.85 for freight wagons).",
                        default=1.0,
                        positive=True,
                        maximum=2.0,
                    ),
                    "static_axle_load_kN": Value(
                        N, "2Q0, the static axle load.", default=..., unit="kN", positive=True, maximum=1000.0
                    ),
                    "source": _text("Where the limits come from."),
                },
                required=True,
            ),
            "redundancy": Table(
                "Common cause and exposure of redundant channels (the loss-of-function hazard).",
                {
                    "beta_identical": Value(
                        N,
                        "β of a common-cause group of identical members (same technology).",
                        default=0.10,
                        minimum=0.0,
                        maximum=1.0,
                    ),
                    "beta_dissimilar": Value(
                        N,
                        "β of a group whose members differ in technology (dissimilar redundancy).",
                        default=0.02,
                        minimum=0.0,
                        maximum=1.0,
                    ),
                    "beta_source": _text("Where the β values come from."),
                    "ccf_rate_rule": _text(
                        "The rate β multiplies when members fail at different rates.",
                        default="geometric-mean",
                        choices=("geometric-mean", "min", "max"),
                    ),
                    "exposure_time_h": Value(
                        N,
                        "After a first failure: the time until it is detected and repaired.",
                        default=24.0,
                        unit="h",
                        positive=True,
                        maximum=1e6,
                    ),
                    "exposure_source": _text("Where the exposure time comes from."),
                    "ccf": _text(
                        "Which parts of redundant channels share a common cause: `same-subsystem` — the sub-systems "
                        "of one id (`controller` of HSA and of EHA) form a β group, and so do the `ccf_groups`; "
                        "`declared` — only the `ccf_groups`; `none` — the channels share no common cause (stated, "
                        "not assumed). A redundant scheme whose channels end up in no group is a warning unless "
                        "`none` is declared. A vote's own units keep their `vote_beta` whatever this says.",
                        default="same-subsystem",
                        choices=CCF_RULES,
                    ),
                    "ccf_groups": ListOf(
                        "Common-cause groups pairing parts of redundant channels by name, e.g. a dissimilar "
                        "stand-by whose sub-systems are named differently. Each couples, at each level "
                        "(the channels of a scheme, the actuators at one position), the parts of at least two "
                        "channels that it names: β·λ fails them together, each keeps (1 − β)λ of its own.",
                        Table(
                            "",
                            {
                                "id": _text(
                                    "The group's id (names its common-cause event in the hazard tree).", default=...
                                ),
                                "members": Value(
                                    "texts",
                                    "The parts it pairs, `TECHNOLOGY/SUBSYSTEM` (at most one sub-system of a "
                                    "technology; a part is in one group).",
                                    default=...,
                                ),
                                "beta": Value(
                                    N,
                                    "Its β. Default: beta_identical where the parts it couples are of one technology, "
                                    "beta_dissimilar where they differ.",
                                    default=None,
                                    minimum=0.0,
                                    maximum=1.0,
                                ),
                                "label": _text("What the common cause is (e.g. 'Shared controller software')."),
                                "source": _text("Where the pairing and its β come from."),
                            },
                        ),
                    ),
                },
            ),
            "uncertainty": Table(
                "Failure-rate uncertainty for `fmea uncertainty` / `--samples`.",
                {
                    "error_factor": Value(
                        N,
                        "Error factor (95th percentile / median of a lognormal rate) of every rate that gives none.",
                        default=3.0,
                        minimum=1.0,
                        maximum=B.MAX_ERROR_FACTOR,
                    ),
                    "source": _text("Where the error factor comes from."),
                },
            ),
            "targets": IdMap(
                "Tolerable hazard rates: per failure case (its vehicle-level rate per hour) or "
                "`loss-of-function` (the hazard of every redundant scheme), a rate or a SIL of the "
                "EN 50129 / IEC 61508 high-demand bands.",
                Table(
                    "",
                    {
                        "tolerable_per_h": Value(
                            N, "The tolerable hazard rate.", default=None, unit="1/h", positive=True, maximum=1.0
                        ),
                        "sil": Value(
                            I,
                            "A safety integrity level 1-4: the tolerable rate is its band's upper bound "
                            "(SIL 4: 1e-8/h, SIL 3: 1e-7, SIL 2: 1e-6, SIL 1: 1e-5).",
                            default=None,
                            minimum=1,
                            maximum=4,
                        ),
                        "source": _text("Where the target comes from (the hazard log, a risk analysis)."),
                    },
                    check=_check_target,
                ),
                required=False,
                id_doc="hazard",
            ),
            "simulators": IdMap(
                "Options of simulator plugins, one table per plugin name; each plugin checks its "
                "own keys (see its documentation). Never read from a workbook.",
                FreeTable("the plugin's options"),
                required=False,
                id_doc="plugin",
            ),
        },
        check=_check_revisions,
    ),
    example="""
[study]
id = "tram-2a"
title = "Two-axle tram: wheel-pair steering"
revision = "A"
date = 2026-11-30
author = "J. Doe"
function = "Steer the wheels radially in curves"

[settings]
severity_source = "results.csv"
rpn_threshold = 80

[limits]
static_axle_load_kN = 100.0

[redundancy]
exposure_time_h = 8.0
ccf = "same-subsystem"

# the stand-by technology names its parts differently: pair them explicitly
[[redundancy.ccf_groups]]
id = "motor"
members = ["EMA/motor", "LIN/linear-motor"]
source = "The same motor supplier and drive software in both technologies"

[targets.loss-of-function]
sil = 2
source = "Hazard log H-07"

[[revisions]]
id = "A"
date = 2026-09-01
author = "J. Doe"
description = "First issue"

[[revisions]]
id = "B"
date = 2026-11-30
author = "J. Doe"
description = "Current limit added to the actuator drive"
""",
)

# --------------------------------------------------------------------------- architecture.toml

ARCHITECTURE = FileSchema(
    name="architecture.toml",
    doc="Where actuators can sit: the positions, the groups they belong to (wheelset, axle, bogie, side — "
    "whatever the system has), and the layouts schemes use (named sets of positions). Failure cases and "
    "schemes refer to positions, groups and layouts by name.",
    root=Table(
        "",
        {
            "vehicle": Table(
                "The vehicle.",
                {
                    "label": _text("What the vehicle is."),
                    "description": _text("More about it."),
                },
            ),
            "positions": IdMap(
                "The positions, in order (the leading one first); `all` is not an id (it selects "
                "every position), nor `none` (a workbook writes it for a layout without positions).",
                Table(
                    "",
                    {
                        "label": _text("What the position is (e.g. 'axle 1, left axle box')."),
                        "groups": FreeTable(
                            "The groups this position belongs to: group kind = group name, e.g. "
                            '`{ bogie = "b1", axle = "a1", side = "left" }`; kinds and names are ids '
                            "(letters, digits, '-', '_', '.').",
                            "text",
                        ),
                    },
                ),
                min_items=1,
                id_doc="position",
                max_items=B.MAX_POSITIONS,
            ),
            "layouts": IdMap(
                "Named sets of positions that carry actuators.",
                Table(
                    "",
                    {
                        "label": _text("What the layout is."),
                        "positions": _selection(
                            "The positions that carry an actuator; `[]` for none (the passive vehicle). An "
                            "empty group table `{}` is refused."
                        ),
                        "linkage": _text(
                            "A group kind whose positions a passive linkage couples (e.g. `wheelset`: the "
                            "actuated axle box moves the other one of its wheelset), or empty."
                        ),
                        "passive_element": _text(
                            "What sits at a position without an actuator (e.g. 'traction rod'); text for "
                            "the worksheet and report."
                        ),
                    },
                ),
                min_items=1,
                id_doc="layout",
                max_items=B.MAX_LAYOUTS,
            ),
            "drawing": Table(
                "How the report draws a scheme's plan view.",
                {
                    "columns": _text("Group kind along the vehicle (one column per group, in position order)."),
                    "rows": _text("Group kind across the vehicle (e.g. side)."),
                    "frames": _text("Group kind drawn as a frame around its columns (e.g. bogie)."),
                },
            ),
        },
    ),
    example="""
[vehicle]
label = "Two-axle tram, one actuator per wheel"

[positions]
a1-left = { label = "Axle 1, left wheel", groups = { axle = "a1", side = "left" } }
a1-right = { label = "Axle 1, right wheel", groups = { axle = "a1", side = "right" } }
a2-left = { label = "Axle 2, left wheel", groups = { axle = "a2", side = "left" } }
a2-right = { label = "Axle 2, right wheel", groups = { axle = "a2", side = "right" } }

[layouts.every-wheel]
label = "An actuator at every wheel"
positions = "all"

[layouts.left-only]
label = "Left wheels, linked across"
positions = { side = "left" }
linkage = "axle"

[drawing]
columns = "axle"
rows = "side"
""",
)

# --------------------------------------------------------------------------- technologies.toml

TECHNOLOGIES = FileSchema(
    name="technologies.toml",
    doc="Actuator technologies and their sub-systems with failure rates (per hour). A sub-system may be one unit "
    "or a vote of several units, and may declare the scope of its instances.",
    root=Table(
        "",
        {
            "technologies": IdMap(
                "The technologies.",
                Table(
                    "",
                    {
                        "label": _text("What the technology is."),
                        "description": _text("How it works."),
                        "force_max_kN": Value(
                            N, "Rated force.", default=..., unit="kN", positive=True, maximum=10000.0
                        ),
                        "subsystems": IdMap(
                            "Its sub-systems.",
                            Table(
                                "",
                                {
                                    "label": _text("What the sub-system is."),
                                    "rate_per_h": Value(
                                        N,
                                        "Failure rate of one unit.",
                                        default=...,
                                        unit="1/h",
                                        minimum=0.0,
                                        maximum=1.0,
                                    ),
                                    "source": _text(
                                        "Where the rate comes from (a handbook, a field record, or 'Assumption: …')."
                                    ),
                                    "error_factor": Value(
                                        N,
                                        "Error factor of the rate (95th percentile / median).",
                                        default=None,
                                        minimum=1.0,
                                        maximum=B.MAX_ERROR_FACTOR,
                                    ),
                                    "scope": _text(
                                        "Where its instances sit: one per actuator, one per channel, or one shared by the "
                                        "vehicle. Empty: as each failure case's scope says.",
                                        choices=("", *SCOPES),
                                    ),
                                    "vote": _text(
                                        "`MooN`: N identical units of which M must work (a 2-out-of-3 sensor vote is "
                                        "`2oo3`; it fails when 2 of its 3 units fail). Empty: one unit."
                                    ),
                                    "vote_beta": Value(
                                        N,
                                        "β of the common cause among the vote's units (default: "
                                        "redundancy.beta_identical).",
                                        default=None,
                                        minimum=0.0,
                                        maximum=1.0,
                                    ),
                                },
                            ),
                            min_items=1,
                            id_doc="sub-system",
                        ),
                    },
                ),
                min_items=1,
                id_doc="technology",
            ),
        },
    ),
    example="""
[technologies.EMA]
label = "Electro-mechanical actuator"
force_max_kN = 30.0

[technologies.EMA.subsystems]
motor = { label = "Motor", rate_per_h = 4e-6, source = "Assumption" }
position-sensor = { label = "Position sensor (2oo3)", rate_per_h = 2e-6, vote = "2oo3", vote_beta = 0.05 }
supply = { label = "Vehicle supply", rate_per_h = 1e-6, scope = "per-vehicle" }
""",
)

# --------------------------------------------------------------------------- failures.toml

FAILURES = FileSchema(
    name="failures.toml",
    doc="Failure cases: what fails, where it strikes in simulation, how its occurrence is counted, the "
    "conditions it is assessed in and the sub-systems whose failure causes it.",
    root=Table(
        "",
        {
            "failures": IdMap(
                "The failure cases.",
                Table(
                    "",
                    {
                        "type": _text(
                            "The failure mode a simulator injects (the bundled vehicle simulator knows "
                            "`inverse-control`, `max-force`, `zero-force`).",
                            default=...,
                        ),
                        "label": _text("The failure mode in words (worksheet)."),
                        "configuration": _text(
                            "How many actuators it hits: one, a group, all.", default=..., choices=CONFIGURATIONS
                        ),
                        "targets": _selection(
                            "The positions it hits in simulation (a representative one for a 'one' case); at "
                            "least one.",
                            default="all",
                        ),
                        "scope": _text(
                            "How occurrence counts it: each actuator carries its own instance of the causing "
                            "sub-systems, each channel one, or the vehicle one.",
                            default=...,
                            choices=SCOPES,
                        ),
                        "conditions": Value(
                            "texts", "The running conditions it is assessed in; at least one.", default=...
                        ),
                        "effect": _text("Its effect (worksheet and report)."),
                        "detection_delay_s": Value(
                            N,
                            "Time from this failure to the stand-by taking over, in every redundant "
                            "scheme (fault detection and switch-over; overrides the scheme's "
                            "`detection_delay_s`). Default: the scheme's.",
                            default=None,
                            unit="s",
                            minimum=0.0,
                            maximum=B.MAX_DETECTION_DELAY_S,
                        ),
                        "subsystems": IdMap(
                            "Per technology, the sub-systems whose failure causes it (the Table 9 marks).",
                            Value("texts", "sub-system ids"),
                            id_doc="technology",
                        ),
                    },
                ),
                min_items=1,
                id_doc="failure case",
                max_items=B.MAX_FAILURE_CASES,
            ),
        },
    ),
    example="""
[failures.runaway-one]
type = "max-force"
label = "Runaway of one actuator"
configuration = "one"
targets = ["a1-left"]
scope = "per-actuator"
conditions = ["tangent", "curve"]
effect = "The wheel is steered to the end stop"
subsystems.EMA = ["drive", "controller", "position-sensor"]
""",
)

# --------------------------------------------------------------------------- schemes.toml


def _check_channels(data: Mapping[str, Any], where: str, r: Reporter) -> None:
    channels = data["channels"]
    roles = [c["role"] for c in channels]
    if data["backup"] == "redundant":
        if len(channels) < 2:
            raise r.err(f"{where}.channels", "a 'redundant' scheme needs at least two channels")
        if not data["needed"] < len(channels):
            raise r.err(
                f"{where}.needed",
                f"expected fewer than the {len(channels)} channels (the channels that must "
                f"work at a position), got {data['needed']}",
            )
    else:
        if "standby" in roles or len(channels) > 1:
            raise r.err(f"{where}.backup", "only a 'redundant' scheme has more than one channel or a stand-by channel")
        if data["needed"] != 1:
            raise r.err(f"{where}.needed", "only a 'redundant' scheme votes")
    if channels and "active" not in roles:
        raise r.err(f"{where}.channels", "expected at least one active channel")
    if data["backup"] != "redundant" and data["detection_delay_s"] != 0:
        raise r.err(f"{where}.detection_delay_s", "only a 'redundant' scheme has a stand-by to take over")
    if data["backup"] == "parallel-spring" and not data["parallel_spring_N_per_m"] > 0:
        raise r.err(f"{where}.parallel_spring_N_per_m", "a 'parallel-spring' scheme needs a positive spring stiffness")


SCHEMES = FileSchema(
    name="schemes.toml",
    doc="Actuation schemes: a layout, a back-up, the channels at each position (role and technology), and "
    "for a redundant scheme how many channels must work. A scheme whose layout has no positions is the "
    "passive reference vehicle.",
    root=Table(
        "",
        {
            "schemes": IdMap(
                "The schemes.",
                Table(
                    "",
                    {
                        "label": _text("What the scheme is."),
                        "description": _text("More about it."),
                        "column": _text("Column of the scheme in the scheme matrix (e.g. the technology family)."),
                        "row": Value(
                            I,
                            "Row of the scheme in the scheme matrix (e.g. the back-up).",
                            default=0,
                            minimum=0,
                            maximum=99,
                        ),
                        "layout": _text("The layout (architecture.toml).", default=...),
                        "backup": _text(
                            "none, a parallel spring at each actuator, or redundant channels.",
                            default="none",
                            choices=BACKUPS,
                        ),
                        "channels": ListOf(
                            "The channels at each position.",
                            Table(
                                "",
                                {
                                    "id": _text("The channel's id (default: its role, numbered if repeated)."),
                                    "role": _text(
                                        "active, or standby (takes over when the active channel fails).",
                                        default=...,
                                        choices=ROLES,
                                    ),
                                    "technology": Choice(
                                        'a technology id, or a table `{ GROUP-KIND = { GROUP = "TECH", … } }` '
                                        "giving each group of one kind its technology, e.g. "
                                        '`{ bogie = { front = "EHA", rear = "HSA" } }`',
                                        (
                                            Value(T, "a technology id"),
                                            FreeTable("technology per position group", "any"),
                                        ),
                                        default=...,
                                        meaning="The technology (technologies.toml) of the channel's actuators. "
                                        "A table sets it per position group: every position of the layout must be "
                                        "in one of the groups it names; a per-channel sub-system of a technology "
                                        "is then shared by the channel's actuators of that technology only.",
                                    ),
                                    "force_max_kN": Value(
                                        N,
                                        "Rated force (default: the technology's; with a technology per group, "
                                        "the technologies' where they agree).",
                                        default=None,
                                        unit="kN",
                                        positive=True,
                                        maximum=10000.0,
                                    ),
                                },
                            ),
                        ),
                        "needed": Value(
                            I,
                            "Channels that must work at a position (M of an M-out-of-N vote; 1 for stand-by "
                            "redundancy).",
                            default=1,
                            minimum=1,
                            maximum=16,
                        ),
                        "parallel_spring_N_per_m": Value(
                            N, "Stiffness of the parallel spring.", default=0.0, unit="N/m", minimum=0.0
                        ),
                        "bushing_stiffness_N_per_m": Value(
                            N,
                            "Stiffness in series with each actuator (for simulators).",
                            default=0.0,
                            unit="N/m",
                            minimum=0.0,
                        ),
                        "passive_stiffness_N_per_m": Value(
                            N,
                            "Stiffness of the passive element at a position without an actuator (for simulators).",
                            default=0.0,
                            unit="N/m",
                            minimum=0.0,
                        ),
                        "detection_delay_s": Value(
                            N,
                            "For a redundant scheme: time from a channel's failure to the stand-by "
                            "taking over (fault detection and switch-over); 0 is the paper's "
                            "assumption of an instant take-over. A failure case may set its own. "
                            "`fmea sweep` varies it.",
                            default=0.0,
                            unit="s",
                            minimum=0.0,
                            maximum=B.MAX_DETECTION_DELAY_S,
                        ),
                    },
                    check=_check_channels,
                ),
                min_items=1,
                id_doc="scheme",
                max_items=B.MAX_SCHEMES,
            ),
        },
    ),
    example="""
[schemes.L3]
label = "EMA with identical stand-by"
column = "L"
row = 3
layout = "every-wheel"
backup = "redundant"
detection_delay_s = 0.05
channels = [
    { role = "active", technology = "EMA" },
    { role = "standby", technology = "EMA" },
]
""",
)

# --------------------------------------------------------------------------- conditions.toml

CONDITIONS = FileSchema(
    name="conditions.toml",
    doc="Running conditions the cases are assessed in.",
    root=Table(
        "",
        {
            "conditions": IdMap(
                "The conditions.",
                Table(
                    "",
                    {
                        "label": _text("The condition in words."),
                        "short": _text("One letter for matrix headers (default: the id's first letter)."),
                        "speed_kmh": Value(N, "Speed.", default=..., unit="km/h", minimum=1.0, maximum=600.0),
                        "radius_m": Value(
                            N,
                            "Curve radius; `inf` for straight track.",
                            default=math.inf,
                            unit="m",
                            positive=True,
                            allow_inf=True,
                        ),
                        "cant_deficiency_m_per_s2": Value(
                            N,
                            "Cant deficiency (uncompensated lateral acceleration).",
                            default=0.0,
                            unit="m/s²",
                            minimum=-3.0,
                            maximum=3.0,
                        ),
                        "transition_length_m": Value(
                            N, "Length of the transition curves.", default=0.0, unit="m", minimum=0.0, maximum=2000.0
                        ),
                        "hand": _text(
                            "Direction of the curve, seen in the direction of travel.",
                            default="left",
                            choices=("left", "right"),
                        ),
                        "irregularity": _text("Track irregularity (e.g. 'ORE B176 high level')."),
                    },
                ),
                min_items=1,
                id_doc="condition",
                max_items=B.MAX_CONDITIONS,
            ),
        },
    ),
    example="""
[conditions.curve]
label = "Curve R300 at 80 km/h"
speed_kmh = 80.0
radius_m = 300.0
cant_deficiency_m_per_s2 = 0.6
transition_length_m = 80.0
""",
)

# --------------------------------------------------------------------------- scales.toml

_RANK = Table(
    "",
    {
        "rank": Value(I, "The rank.", default=..., minimum=1, maximum=100),
        "impact": _text("Its name."),
        "description": _text("What it means."),
        "from": Value(N, "Lower bound (inclusive); absent for the first rank.", default=None, allow_inf=True),
        "below": Value(N, "Upper bound (exclusive); absent for the last rank.", default=None, allow_inf=True),
    },
)
_SCALE = Table(
    "",
    {
        "quantity": _text(
            "What is ranked: `probability_per_h`, `severity_factor`, or `qualitative` (no bounds).", default=...
        ),
        "unit": _text("Its unit.", default="-"),
        "source": _text("Where the scale comes from."),
        "correction": _text("How it corrects its source, if it does."),
        "ranks": ListOf("The ranks, lowest first; each starts where the previous one ends.", _RANK, required=True),
    },
    required=True,
)

SCALES = FileSchema(
    name="scales.toml",
    doc="Rating scales: occurrence (probability per hour), severity (severity factor s), detection "
    "(qualitative). Contiguous and increasing; gaps are refused.",
    root=Table("", {"occurrence": _SCALE, "severity": _SCALE, "detection": _SCALE}),
    fallback=True,
    example="""
[occurrence]
quantity = "probability_per_h"
unit = "1/h"
ranks = [
    { rank = 1, impact = "Low", below = 1e-7 },
    { rank = 2, impact = "Moderate", from = 1e-7, below = 1e-5 },
    { rank = 3, impact = "High", from = 1e-5 },
]

[severity]
quantity = "severity_factor"
ranks = [{ rank = 1, below = 0.5 }, { rank = 2, from = 0.5 }]

[detection]
quantity = "qualitative"
ranks = [{ rank = 1, impact = "Certain" }, { rank = 2, impact = "None" }]
""",
)

# --------------------------------------------------------------------------- action-priority.toml

ACTION_PRIORITY = FileSchema(
    name="action-priority.toml",
    doc="The Action Priority grid (S, O, D) → H/M/L: bands of S and O, and an AP per band of D. Every one of the "
    "1000 cells must be covered exactly once.",
    root=Table(
        "",
        {
            "source": _text("Where the grid comes from."),
            "d_bands": Value("texts", 'Detection bands, e.g. `["7-10", "5-6", "2-4", "1"]`.', default=...),
            "rules": ListOf(
                "One rule per (S band, O band).",
                Table(
                    "",
                    {
                        "s": _text("S band, e.g. `9-10`.", default=...),
                        "o": _text("O band, e.g. `4-5`.", default=...),
                        "ap": Value(
                            "texts", "H, M or L per detection band.", default=..., choices=AP_LEVELS, unique=False
                        ),
                    },
                ),
                required=True,
            ),
        },
    ),
    fallback=True,
    example="""
source = "AIAG & VDA FMEA Handbook (2019)"
d_bands = ["2-10", "1"]
rules = [
    { s = "6-10", o = "1-10", ap = ["H", "M"] },
    { s = "1-5", o = "1-10", ap = ["L", "L"] },
]
""",
)

# --------------------------------------------------------------------------- risk-matrix.toml

#: The risk classes of EN 50126-1's example risk matrix, worst first.
RISK_CLASSES = ("intolerable", "undesirable", "tolerable", "negligible")
#: The statuses of a hazard in the hazard log.
HAZARD_STATUSES = ("open", "mitigated", "closed", "transferred")


def _check_risk_matrix(data: Mapping[str, Any], where: str, r: Reporter) -> None:
    for name in ("frequency_categories", "severity_levels", "classes"):
        if len(data[name]) > B.MAX_RISK_ROWS:
            raise r.err(
                name,
                f"{len(data[name])} entries; a risk matrix has at most {B.MAX_RISK_ROWS} (a bound of the "
                "toolkit: docs/hostile-inputs.md)",
            )
        if not data[name]:
            raise r.err(name, "expected at least one entry")
    cats = data["frequency_categories"]
    for i, c in enumerate(cats):
        lo, hi = c["from_per_h"], c["below_per_h"]
        if i == 0 and lo is not None:
            raise r.err(
                f"frequency_categories[{i}].from_per_h", "the first (least frequent) category has no lower bound"
            )
        if i > 0 and lo is None:
            raise r.err(
                f"frequency_categories[{i}].from_per_h", "missing: every category but the first needs a lower bound"
            )
        if i == len(cats) - 1 and hi is not None:
            raise r.err(
                f"frequency_categories[{i}].below_per_h", "the last (most frequent) category has no upper bound"
            )
        if i < len(cats) - 1 and hi is None:
            raise r.err(
                f"frequency_categories[{i}].below_per_h", "missing: every category but the last needs an upper bound"
            )
        if lo is not None and hi is not None and not lo < hi:
            raise r.err(f"frequency_categories[{i}]", f"from_per_h {lo:g} must be below below_per_h {hi:g}")
        if i > 0 and lo != cats[i - 1]["below_per_h"]:
            raise r.err(
                f"frequency_categories[{i}].from_per_h",
                f"starts at {lo:g} but the category before ends at {cats[i - 1]['below_per_h']:g}: the "
                "categories must be contiguous, least frequent first",
            )
    ids = [c["id"] for c in cats]
    levels = [lv["id"] for lv in data["severity_levels"]]
    classes = [c["id"] for c in data["classes"]]
    for name, values in (("frequency_categories", ids), ("severity_levels", levels), ("classes", classes)):
        dup = next((v for v in values if values.count(v) > 1), None)
        if dup is not None:
            raise r.err(name, f"id {dup!r} is given twice")
    matrix = data["matrix"]
    for fid in ids:
        if fid not in matrix:
            raise r.err("matrix", f"missing the row of frequency category {fid!r}")
    for fid, row in matrix.items():
        if fid not in ids:
            raise r.err(f"matrix.{fid}", f"unknown frequency category (expected one of {', '.join(ids)})")
        if not isinstance(row, Mapping):
            raise r.err(f"matrix.{fid}", "expected a table: severity level = risk class")
        for lv in levels:
            if lv not in row:
                raise r.err(f"matrix.{fid}", f"missing severity level {lv!r}")
        for lv, cls in row.items():
            if lv not in levels:
                raise r.err(f"matrix.{fid}.{lv}", f"unknown severity level (expected one of {', '.join(levels)})")
            if cls not in classes:
                raise r.err(f"matrix.{fid}.{lv}", f"unknown risk class {cls!r} (expected one of {', '.join(classes)})")


RISK_MATRIX = FileSchema(
    name="risk-matrix.toml",
    doc="The risk matrix hazards are classified with (EN 50126-1): frequency categories with their bounds per "
    "hour, severity levels, the risk class of each (frequency, severity) and what each class requires. A "
    "rating convention: taken from the bundled study when a folder lacks it.",
    root=Table(
        "",
        {
            "source": _text("Where the matrix comes from (the standard, the duty holder's risk acceptance criteria)."),
            "frequency_categories": ListOf(
                "The frequency categories, least frequent first; each starts where the one before ends.",
                Table(
                    "",
                    {
                        "id": _text("Category id, e.g. `remote`.", default=...),
                        "label": _text("Its name, e.g. `Remote`."),
                        "description": _text("What it means (EN 50126-1's wording)."),
                        "from_per_h": Value(
                            N,
                            "Lower bound of the hazard frequency (none for the first category).",
                            default=None,
                            unit="1/h",
                            minimum=0.0,
                        ),
                        "below_per_h": Value(
                            N,
                            "Upper bound, exclusive (none for the last category).",
                            default=None,
                            unit="1/h",
                            positive=True,
                        ),
                    },
                ),
                required=True,
            ),
            "severity_levels": ListOf(
                "The severity levels, least severe first.",
                Table(
                    "",
                    {
                        "id": _text("Level id, e.g. `catastrophic`.", default=...),
                        "label": _text("Its name."),
                        "description": _text("Its consequences for people, the vehicle and the infrastructure."),
                    },
                ),
                required=True,
            ),
            "classes": ListOf(
                "The risk classes, worst first.",
                Table(
                    "",
                    {
                        "id": _text("Class id.", default=..., choices=RISK_CLASSES),
                        "label": _text("Its name."),
                        "requirement": _text(
                            "What a hazard of this class requires (EN 50126-1's wording or the duty holder's)."
                        ),
                        "colour": _text("Background colour in the report (#rrggbb)."),
                    },
                ),
                required=True,
            ),
            "matrix": FreeTable(
                "Per frequency category id, a table severity level id = risk class id.", "any", required=True
            ),
        },
        check=_check_risk_matrix,
    ),
    fallback=True,
    example="""
source = "EN 50126-1:1999 Table 6 (the example matrix); frequency bounds of the duty holder"
frequency_categories = [
    { id = "improbable", label = "Improbable", below_per_h = 1e-6 },
    { id = "occasional", label = "Occasional", from_per_h = 1e-6, below_per_h = 1e-4 },
    { id = "frequent", label = "Frequent", from_per_h = 1e-4 },
]
severity_levels = [{ id = "marginal", label = "Marginal" }, { id = "catastrophic", label = "Catastrophic" }]
classes = [
    { id = "intolerable", label = "Intolerable", requirement = "Shall be eliminated" },
    { id = "tolerable", label = "Tolerable", requirement = "Acceptable with adequate control" },
    { id = "negligible", label = "Negligible", requirement = "Acceptable" },
]
matrix.improbable = { marginal = "negligible", catastrophic = "tolerable" }
matrix.occasional = { marginal = "tolerable", catastrophic = "intolerable" }
matrix.frequent = { marginal = "intolerable", catastrophic = "intolerable" }
""",
)

# --------------------------------------------------------------------------- hazards.toml


def _check_hazard(data: Mapping[str, Any], where: str, r: Reporter) -> None:
    if data["tolerable_per_h"] is not None and data["sil"] is not None:
        raise r.err(where, "give a tolerable_per_h or a sil, not both")
    if not data["causes"]:
        raise r.err(f"{where}.causes", "expected at least one cause (a failure case id or loss-of-function)")
    if isinstance(data["schemes"], str) and data["schemes"] != "all":
        raise r.err(f"{where}.schemes", f'expected "all" or a list of scheme ids, got {data["schemes"]!r}')


HAZARDS = FileSchema(
    name="hazards.toml",
    doc="The hazard log: each hazard with its causes (failure cases, loss of function), its severity category "
    "and tolerable rate, its mitigations, owner, status and verification. The toolkit computes each hazard's "
    "frequency per scheme from its causes' fault trees (one tree, shared events once), its risk class and "
    "its verdict, and apportions the tolerable rate to the sub-systems.",
    root=Table(
        "",
        {
            "hazards": IdMap(
                "The hazards, by id (e.g. `H01`).",
                Table(
                    "",
                    {
                        "title": _text("What the hazard is, in a line.", default=...),
                        "description": _text("The hazard, its scenario and its consequence."),
                        "severity": _text(
                            "Its severity level (an id of risk-matrix.toml's severity_levels).", default=...
                        ),
                        "causes": Value(
                            "texts",
                            "What can cause it: failure case ids, and `loss-of-function` (the loss of "
                            "a redundant position's function).",
                            default=...,
                        ),
                        "schemes": Choice(
                            '`"all"` or a list of scheme ids',
                            (Value(T, "all", choices=("all",)), Value("texts", "scheme ids")),
                            default="all",
                            meaning="The schemes it is assessed for.",
                        ),
                        "tolerable_per_h": Value(
                            N, "The tolerable hazard rate (THR).", default=None, unit="1/h", positive=True, maximum=1.0
                        ),
                        "sil": Value(
                            I,
                            "Or a SIL 1-4: the tolerable rate is its band's upper bound (EN 50129 / IEC 61508).",
                            default=None,
                            minimum=1,
                            maximum=4,
                        ),
                        "target_source": _text(
                            "Where the tolerable rate comes from (a risk analysis, the duty holder)."
                        ),
                        "mitigations": Value("texts", "The mitigations, one text each.", default=[], unique=False),
                        "mitigation_rows": Value(
                            "texts", "The worksheet rows (row ids) whose actions mitigate it.", default=[]
                        ),
                        "owner": _text("Who owns the hazard."),
                        "status": _text("Its status.", default="open", choices=HAZARD_STATUSES),
                        "verification": _text("How the mitigation is verified, and the evidence."),
                        "assumption": _text("What of this entry is assumed rather than established (empty: nothing)."),
                    },
                    check=_check_hazard,
                ),
                min_items=1,
                id_doc="hazard",
                max_items=B.MAX_HAZARDS,
            ),
            "apportionment": Table(
                "How a tolerable rate is apportioned to the sub-systems of a hazard's tree (THR → TFFR).",
                {
                    "method": _text(
                        "`proportional` (every sub-system gets its rate times one factor: today's contributions "
                        "keep their shares, an equal margin) or `equal` (one TFFR for every sub-system).",
                        default="proportional",
                        choices=("proportional", "equal"),
                    ),
                },
            ),
        },
    ),
    optional=True,
    example="""
[hazards.H01]
title = "Derailment by flange climbing after the wheels are steered wrongly"
severity = "catastrophic"
causes = ["inverse-all", "runaway-one"]
sil = 2
target_source = "Risk analysis RA-12, table 4"
mitigations = ["Curvature plausibility check in the controller"]
owner = "Steering safety team"
status = "open"
verification = "Fault-injection test on the test rig"
""",
)

# --------------------------------------------------------------------------- actions.toml

#: The statuses of an action (AIAG-VDA FMEA handbook, step 6): nothing decided yet, decided
#: (implementation pending), implemented (effectiveness not yet shown), completed (implemented
#: and its effect verified), discarded (decided against).
ACTION_STATUSES = ("open", "decided", "implemented", "completed", "discarded")
#: Statuses after which an action is no longer open.
CLOSED_STATUSES = ("completed", "discarded")
#: Free-text statuses of earlier studies and workbooks read as a status of the list (the
#: words the report treated as closed became ``completed``); any other text is refused.
STATUS_WORDS = {
    "to do": "open",
    "todo": "open",
    "new": "open",
    "in progress": "decided",
    "ongoing": "decided",
    "planned": "decided",
    "accepted": "decided",
    "done": "completed",
    "closed": "completed",
    "complete": "completed",
    "verified": "completed",
    "rejected": "discarded",
    "cancelled": "discarded",
    "canceled": "discarded",
    "not implemented": "discarded",
}


def status_word(text: str) -> str | None:
    """The status of the list ``text`` means (case, spaces, ``-`` and ``_`` aside), or
    ``None`` when it means none; ``""`` for blank text."""
    key = " ".join(str(text).replace("_", " ").replace("-", " ").split()).lower()
    if not key:
        return ""
    if key in ACTION_STATUSES:
        return key
    return STATUS_WORDS.get(key)


def _check_action_row(data: Mapping[str, Any], where: str, r: Reporter) -> None:
    import datetime as _dt

    if data["status"] not in ("", *ACTION_STATUSES):
        raise r.err(
            f"{where}.status", f"expected one of {', '.join(ACTION_STATUSES)} (or empty), got {data['status']!r}"
        )
    day = data["completion_date"]
    if day:
        try:
            _dt.date.fromisoformat(day)
        except ValueError:
            raise r.err(f"{where}.completion_date", f"expected a date (2026-12-31), got {day!r}") from None


ACTIONS = FileSchema(
    name="actions.toml",
    doc="The engineer's entries per worksheet row: prevention and detection controls, detection rank, the "
    "recommended action and its follow-up (action taken, completion date, status, and S, O, D after the "
    "action: AIAG-VDA step 6, IEC 60812), and overrides of S or O — an override counts only with a "
    "justification, and so does an O after action below the row's O.",
    root=Table(
        "",
        {
            "rows": ListOf(
                "One table per row.",
                Table(
                    "",
                    {
                        "scheme": _text("Scheme id.", default=...),
                        "failure": _text("Failure case id.", default=...),
                        "condition": _text("Condition id.", default=...),
                        "prevention_control": _text("The control that prevents the cause or lowers its occurrence."),
                        "detection": Value(I, "Detection rank.", default=None, minimum=1, maximum=10),
                        "detection_control": _text("The control that detects the failure."),
                        "recommended_action": _text("Recommended action."),
                        "responsibility": _text("Who is responsible."),
                        "target_date": Value("date", "Target date (text or a TOML date).", default=""),
                        "status": _text(
                            "Status of the action: " + ", ".join(ACTION_STATUSES) + " (or empty: no action)."
                        ),
                        "action_taken": _text("What was done, with a reference to its evidence."),
                        "completion_date": Value(
                            "date", "When it was done (a TOML date or ISO text, 2026-12-31).", default=""
                        ),
                        "severity_after": Value(I, "S after the action.", default=None, minimum=1, maximum=10),
                        "occurrence_after": Value(I, "O after the action.", default=None, minimum=1, maximum=10),
                        "occurrence_after_justification": _text(
                            "The change that lowers O (a design change, a new failure "
                            "rate, redundancy): an O after action below the row's O "
                            "counts only with one."
                        ),
                        "detection_after": Value(I, "D after the action.", default=None, minimum=1, maximum=10),
                        "remarks": _text("Remarks."),
                        "severity_override": Value(
                            I, "Your S, replacing the computed one.", default=None, minimum=1, maximum=10
                        ),
                        "severity_justification": _text("Why (the override counts only with one)."),
                        "occurrence_override": Value(I, "Your O.", default=None, minimum=1, maximum=10),
                        "occurrence_justification": _text("Why."),
                        "extra": FreeTable("Your own columns (carried into the workbook)."),
                    },
                    check=_check_action_row,
                ),
            ),
        },
    ),
    optional=True,
    example="""
[[rows]]
scheme = "L1"
failure = "runaway-one"
condition = "curve"
detection = 3
detection_control = "Position-error monitor"
recommended_action = "Add a current limit"
status = "implemented"
action_taken = "Current limit in the drive firmware, test report TR-31"
completion_date = 2026-11-02
severity_after = 6
occurrence_after = 2
occurrence_after_justification = "Current limit: the runaway needs two faults now (fault tree FT-7)"
detection_after = 3
extra = { ticket = "FM-12" }
""",
)

# --------------------------------------------------------------------------- fault-trees.toml

FAULT_TREES = FileSchema(
    name="fault-trees.toml",
    doc="Your own fault trees. A tree may be the occurrence model of (scheme, failure case) cells or of a "
    "scheme's loss-of-function hazard (`model_of`); the rows then use it, say so, and the workbook and report "
    "show it.",
    root=Table(
        "",
        {
            "trees": IdMap(
                "The trees.",
                Table(
                    "",
                    {
                        "label": _text("What the top event is."),
                        "top": _text("The top gate or event.", default=...),
                        "events": IdMap(
                            "Basic events: a probability, a rate (per hour, over `exposure_h`), or a sub-system "
                            "whose rate it takes.",
                            Table(
                                "",
                                {
                                    "label": _text("What fails."),
                                    "probability": Value(N, "Probability.", default=None, minimum=0.0, maximum=1.0),
                                    "rate_per_h": Value(
                                        N, "Failure rate.", default=None, unit="1/h", minimum=0.0, maximum=1.0
                                    ),
                                    "exposure_h": Value(
                                        N,
                                        "Exposure time of the rate.",
                                        default=1.0,
                                        unit="h",
                                        positive=True,
                                        maximum=1e6,
                                    ),
                                    "subsystem": _text("`TECHNOLOGY/SUBSYSTEM` whose rate it takes, e.g. `EMA/motor`."),
                                },
                            ),
                            required=False,
                            id_doc="event",
                        ),
                        "gates": IdMap(
                            "Gates.",
                            Table(
                                "",
                                {
                                    "kind": _text("Gate kind.", default=..., choices=GATE_KINDS),
                                    "inputs": Value("texts", "Input events or gates.", default=...),
                                    "k": Value(I, "k of an atleast (k-out-of-n) gate.", default=None, minimum=1),
                                    "label": _text("What it means."),
                                },
                            ),
                            required=False,
                            id_doc="gate",
                        ),
                        "ccf": ListOf(
                            "Common-cause groups.",
                            Table(
                                "",
                                {
                                    "id": _text("Group id.", default=...),
                                    "members": Value("texts", "Member events.", default=...),
                                    "model": _text("CCF model.", default=..., choices=CCF_MODELS),
                                    "factors": Value(
                                        "numbers",
                                        "Model factors (β; MGL β, γ, …; α1, α2, …).",
                                        default=...,
                                        minimum=0.0,
                                        maximum=1.0,
                                        unique=False,
                                    ),
                                    "probability": Value(
                                        N,
                                        "Total failure probability of a member (default: the members').",
                                        default=None,
                                        minimum=0.0,
                                        maximum=1.0,
                                    ),
                                    "rate_per_h": Value(
                                        N, "Total rate of a member.", default=None, minimum=0.0, maximum=1.0
                                    ),
                                },
                            ),
                        ),
                        "model_of": ListOf(
                            "The cells or hazards this tree is the occurrence model of.",
                            Table(
                                "",
                                {
                                    "scheme": _text("Scheme id.", default=...),
                                    "failure": _text("Failure case id (a cell of the worksheet)."),
                                    "hazard": _text(
                                        "Or a hazard of the scheme: `loss-of-function`.",
                                        choices=("", "loss-of-function"),
                                    ),
                                },
                            ),
                        ),
                    },
                ),
                id_doc="tree",
            ),
        },
    ),
    optional=True,
    example="""
[trees.curvature-vote]
label = "Wrong curvature estimate: 2-out-of-3 vote of curvature sensors fails"
top = "vote"
model_of = [{ scheme = "L1", failure = "inverse-all" }]
events.gyro = { rate_per_h = 1e-5 }
events.accelerometer = { rate_per_h = 1e-5 }
events.track-map = { rate_per_h = 1e-5 }
gates.vote = { kind = "atleast", k = 2, inputs = ["gyro", "accelerometer", "track-map"] }
ccf = [{ id = "sensors", members = ["gyro", "accelerometer", "track-map"], model = "beta-factor", factors = [0.05] }]
""",
)

# --------------------------------------------------------------------------- reference-results.toml

REFERENCE = FileSchema(
    name="reference-results.toml",
    doc="Published results the report's validation section compares the toolkit's with (the paper's Tables 11 "
    "and 13 for the bundled paper study). A study without this file gets no validation section.",
    root=Table(
        "",
        {
            "source": _text("Where the reference results come from.", default=...),
            "label": _text("How the report names them (e.g. 'the paper')."),
            "relative_tolerance": Value(
                N,
                "Tolerance of a probability comparison (the printed digits).",
                default=0.005,
                minimum=0.0,
                maximum=1.0,
            ),
            "occurrence": ListOf(
                "Occurrence ranks (and probabilities) of cells.",
                Table(
                    "",
                    {
                        "scheme": _text("Scheme id.", default=...),
                        "failure": _text("Failure case id.", default=...),
                        "rank": Value(I, "Occurrence rank.", default=..., minimum=1, maximum=100),
                        "probability_per_h": Value(
                            N, "Probability per hour, where published.", default=None, minimum=0.0, maximum=1.0
                        ),
                    },
                ),
            ),
            "rpn": ListOf(
                "RPNs of rows.",
                Table(
                    "",
                    {
                        "scheme": _text("Scheme id.", default=...),
                        "failure": _text("Failure case id.", default=...),
                        "condition": _text("Condition id.", default=...),
                        "rpn": Value(I, "RPN.", default=..., minimum=1, maximum=1000),
                    },
                ),
            ),
            "severity": ListOf(
                "Severity ranks of rows (overall or per indicator).",
                Table(
                    "",
                    {
                        "scheme": _text("Scheme id.", default=...),
                        "failure": _text("Failure case id.", default=...),
                        "condition": _text("Condition id.", default=...),
                        "indicator": _text(
                            "`overall` or an indicator name (`y_over_q`, `track_shift_force_kN`).", default="overall"
                        ),
                        "rank": Value(I, "Severity rank.", default=..., minimum=1, maximum=100),
                    },
                ),
            ),
        },
    ),
    optional=True,
    example="""
source = "Doe (2025), Table 4"
label = "Doe (2025)"
occurrence = [{ scheme = "L1", failure = "runaway-one", rank = 6, probability_per_h = 1.8e-4 }]
rpn = [{ scheme = "L1", failure = "runaway-one", condition = "curve", rpn = 36 }]
""",
)

# --------------------------------------------------------------------------- design-space.toml

#: What a choice of a design space sets in a candidate scheme.
CHOICE_KINDS = (
    "layout",
    "technology",
    "backup",
    "beta",
    "force_max_kN",
    "parallel_spring_N_per_m",
    "bushing_stiffness_N_per_m",
    "detection_delay_s",
)
#: The kinds of back-up an option names (``backup`` options: ``none``, ``parallel-spring``,
#: ``standby[*K][:TECH]``, ``vote:MooN``).
BACKUP_KINDS = ("none", "parallel-spring", "standby", "vote")


def _check_choice(data: Mapping[str, Any], where: str, r: Reporter) -> None:
    if not isinstance(data["options"], list) or not data["options"]:
        raise r.err(f"{where}.options", "expected a list of at least one option")
    if len(data["options"]) > B.MAX_DESIGN_OPTIONS:
        raise r.err(
            f"{where}.options",
            f"{len(data['options'])} options; a choice has at most {B.MAX_DESIGN_OPTIONS} "
            "(a bound of the toolkit: docs/hostile-inputs.md)",
        )


DESIGN_SPACE = FileSchema(
    name="design-space.toml",
    doc="The design space `fmea explore` searches: choices (each a set of options: the layout, the technology, the "
    "back-up, β, a stiffness or force), what every candidate has that no choice sets, costs, the objectives "
    "(all minimised) and the constraints. A candidate is one option per choice and becomes a scheme of the "
    "study's system graph. Not an input of the FMEA itself: it does not enter the study's input hash "
    "([design-space.md](design-space.md)).",
    root=Table(
        "",
        {
            "space": Table(
                "What the space is.",
                {
                    "label": _text("What the space is, in a line."),
                    "description": _text("More about it."),
                },
            ),
            "choices": IdMap(
                "The choices, by id (the id names the choice in a candidate's id: `tech=EHA`).",
                Table(
                    "",
                    {
                        "kind": _text(
                            "What the choice sets: `layout` (layout ids), `technology` (of the active channels), "
                            "`backup` (`none`, `parallel-spring`, `standby`, `standby:TECH`, `standby*K`, "
                            "`standby*K:TECH`, `vote:MooN`), `beta` (the common-cause β between the channels), "
                            "`force_max_kN`, `parallel_spring_N_per_m`, `bushing_stiffness_N_per_m`, "
                            "`detection_delay_s`. Default: the choice's id, when it is one of these.",
                            choices=("", *CHOICE_KINDS),
                        ),
                        "label": _text("What the choice is."),
                        "options": Value(
                            "any",
                            "The options: ids or texts (layout, technology, backup) or numbers (the rest).",
                            default=...,
                        ),
                        "per_group": _text(
                            "For a technology choice: a group kind of the positions (e.g. `bogie`). The "
                            "technology is then chosen for each group of that kind, every combination of the "
                            "options one candidate (`tech=front:EHA+rear:HSA`; one technology for every group "
                            "is written `tech=EHA`)."
                        ),
                    },
                    check=_check_choice,
                ),
                min_items=1,
                id_doc="choice",
                max_items=B.MAX_DESIGN_CHOICES,
            ),
            "scheme": Table(
                "What every candidate has that no choice sets.",
                {
                    "layout": _text("The layout, when no choice sets it."),
                    "technology": _text("The technology of the active channels, when no choice sets it."),
                    "backup": _text("The back-up, when no choice sets it.", default="none"),
                    "force_max_kN": Value(
                        N,
                        "Rated force of every channel (default: each technology's).",
                        default=None,
                        unit="kN",
                        positive=True,
                        maximum=10000.0,
                    ),
                    "parallel_spring_N_per_m": Value(
                        N,
                        "Stiffness of the parallel spring of a parallel-spring candidate.",
                        default=0.0,
                        unit="N/m",
                        minimum=0.0,
                    ),
                    "bushing_stiffness_N_per_m": Value(
                        N,
                        "Stiffness in series with each actuator (for simulators).",
                        default=0.0,
                        unit="N/m",
                        minimum=0.0,
                    ),
                    "passive_stiffness_N_per_m": Value(
                        N,
                        "Stiffness of the passive element at a position without an actuator (for simulators).",
                        default=0.0,
                        unit="N/m",
                        minimum=0.0,
                    ),
                    "detection_delay_s": Value(
                        N,
                        "Time from a channel's failure to the stand-by taking over, in a redundant candidate.",
                        default=0.0,
                        unit="s",
                        minimum=0.0,
                        maximum=B.MAX_DETECTION_DELAY_S,
                    ),
                    "beta": Value(
                        N,
                        "The common-cause β between a redundant candidate's channels (default: the study's "
                        "beta_identical or beta_dissimilar).",
                        default=None,
                        minimum=0.0,
                        maximum=1.0,
                    ),
                    "layouts": IdMap(
                        "Values that differ by layout (a linkage layout's doubled force, say).",
                        Table(
                            "",
                            {
                                "force_max_kN": Value(
                                    N,
                                    "Rated force of every channel in this layout.",
                                    default=None,
                                    unit="kN",
                                    positive=True,
                                    maximum=10000.0,
                                ),
                                "bushing_stiffness_N_per_m": Value(
                                    N, "Series stiffness in this layout.", default=None, unit="N/m", minimum=0.0
                                ),
                                "passive_stiffness_N_per_m": Value(
                                    N,
                                    "Passive element stiffness in this layout.",
                                    default=None,
                                    unit="N/m",
                                    minimum=0.0,
                                ),
                            },
                        ),
                        required=False,
                        id_doc="layout",
                    ),
                },
            ),
            "costs": IdMap(
                "Named costs (price, mass, …), each an objective `cost:ID`: the sum over the candidate's "
                "parts of their unit cost.",
                Table(
                    "",
                    {
                        "label": _text("What the cost is."),
                        "unit": _text("Its unit (kEUR, kg)."),
                        "per_actuator": FreeTable("Cost of one actuator, by technology.", "number"),
                        "per_channel": FreeTable(
                            "Cost of one channel (what a channel's actuators share: a central pump, a "
                            "controller), by technology.",
                            "number",
                        ),
                        "per_spring": Value(N, "Cost of one parallel spring.", default=0.0, minimum=0.0),
                        "per_linkage": Value(N, "Cost of one passive linkage.", default=0.0, minimum=0.0),
                    },
                ),
                required=False,
                id_doc="cost",
                max_items=B.MAX_DESIGN_COSTS,
            ),
            "objectives": Table(
                "What is minimised.",
                {
                    "minimise": Value(
                        "texts",
                        "The objectives: `cost:ID`, `hazard:ID` (a hazard's frequency per hour), "
                        "`total_rpn`, `worst_rpn`, `actuators`. Default: every cost, every hazard "
                        "with a tolerable rate, total_rpn, worst_rpn and actuators.",
                        default=[],
                    ),
                },
            ),
            "constraints": Table(
                "What a feasible candidate meets.",
                {
                    "targets_met": Value("bool", "Every tolerable hazard rate met.", default=True),
                    "no_flagged_rows": Value(
                        "bool",
                        "No worksheet row flagged (RPN at or over the threshold, an AP flagged, "
                        "an indicator over its limit, an override).",
                        default=False,
                    ),
                    "max_severity": Value(
                        I, "The worst S of any row at most this.", default=None, minimum=1, maximum=100
                    ),
                    "maximum": FreeTable(
                        'Upper bounds of objectives, by objective name (`"cost:price" = 120`).', "number"
                    ),
                },
            ),
            "hazards": IdMap(
                "Which candidates a hazard the hazard log limits to some schemes applies to (default: "
                "a candidate equal to one of those schemes, and every other candidate whose back-up is of "
                "a kind one of them has).",
                Table(
                    "",
                    {
                        "backups": Value(
                            "texts", "The back-up kinds it applies to.", default=..., choices=BACKUP_KINDS
                        ),
                    },
                ),
                required=False,
                id_doc="hazard",
            ),
        },
    ),
    optional=True,
    example="""
[space]
label = "EMA steering: back-up and layout"

[choices.layout]
options = ["all-axle-boxes", "outer-axles"]

[choices.backup]
options = ["none", "parallel-spring", "standby:EMA", "standby:EHA", "vote:2oo3"]

[choices.beta]
options = [0.02, 0.05, 0.1]

[scheme]
technology = "EMA"
parallel_spring_N_per_m = 8e6

[costs.price]
unit = "kEUR"
per_actuator = { EMA = 6.0, EHA = 7.5 }
per_spring = 0.4

[objectives]
minimise = ["cost:price", "hazard:H-07", "actuators"]

[constraints]
targets_met = true
maximum = { "cost:price" = 200.0 }
""",
)

#: Every study file, in the order of the reference.
FILES = (
    STUDY,
    ARCHITECTURE,
    TECHNOLOGIES,
    FAILURES,
    SCHEMES,
    CONDITIONS,
    SCALES,
    ACTION_PRIORITY,
    RISK_MATRIX,
    HAZARDS,
    ACTIONS,
    FAULT_TREES,
    REFERENCE,
    DESIGN_SPACE,
)
BY_NAME = {f.name: f for f in FILES}

INTRO = """
A study is a folder of TOML files (or an FMEA workbook exported by the toolkit). This reference is generated
from the schemas the loader validates against (`python -m fmea.model.formats > docs/study-format.md`), so it
is what the toolkit reads: a key that is not listed here is an error naming the file and the field, with the
nearest valid key suggested. The bundled studies in `worksheets/` are complete examples. Paths in a study are
relative to its folder. A `.toml` file in a study folder that is not one of these is an error (a misspelt
name would otherwise be ignored); other files (tables, scripts, notes) are left alone. Only the rating
conventions (`scales.toml`, `action-priority.toml`) are taken from the bundled paper study when a folder lacks
them, and the command line says so.
"""


#: The distribution whose simulator plugins the reference documents (others vary by machine).
_OWN_DISTRIBUTION = "fmea-steering"


def plugin_option_files() -> tuple[FileSchema, ...]:
    """The ``[simulators.NAME]`` tables of this distribution's simulator plugins that declare
    an ``options_schema``, as sections of the reference. Found through the entry points, so
    the core imports no plugin by name."""
    from fmea.resources import SIMULATORS_GROUP

    out = []
    for ep in sorted(metadata.entry_points(group=SIMULATORS_GROUP), key=lambda e: e.name):
        if ep.dist is None or ep.dist.name != _OWN_DISTRIBUTION:
            continue
        schema = getattr(ep.load(), "options_schema", None)
        if schema is None:
            continue
        doc = (
            f"`study.toml` (or a `--simulators` file): the options of the `{ep.name}` simulator plugin "
            f"(`--severity {ep.name}`). {schema.doc} Never read from a workbook."
        )
        out.append(
            FileSchema(
                f"simulators.{ep.name}",
                doc,
                Table("", {"simulators": Table("", {ep.name: schema})}),
                getattr(ep.load(), "options_example", ""),
                optional=True,
            )
        )
    return tuple(out)


def reference_markdown() -> str:
    """The format reference (docs/study-format.md)."""
    return markdown(FILES + plugin_option_files(), "Study file formats", INTRO)


if __name__ == "__main__":  # pragma: no cover
    sys.stdout.write(reference_markdown())
