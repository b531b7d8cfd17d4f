"""Diff: what changed between two revisions of a study (``fmea diff OLD.xlsx NEW.xlsx``).

The change record a certification review asks for: every input that changed (the architecture,
failure rates and their error factors, mapping ticks, cases, schemes, conditions, scale bounds,
the AP grid, settings, every field of the own fault trees), every result that changed as a
consequence (each cell's probability, each hazard's frequency, S, O, D, RPN and AP per row,
recomputed for both revisions, and the ratings after the actions), every revision entry, and every
action entry (prevention and detection control, recommended action, responsibility, target date,
status, action taken, completion date, S, O and D after the action, remarks, overrides — marked
when ignored for want of a justification — and the engineer's own columns). Either side
may be a workbook or a TOML study folder.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from fmea.model.study import Study

AREAS_ORDER = (
    "Study",
    "Revisions",
    "Architecture",
    "Technologies",
    "Failure rates",
    "Failure cases",
    "Mapping",
    "Schemes",
    "Conditions",
    "Occurrence scale",
    "Severity scale",
    "Detection scale",
    "Action priority",
    "Settings",
    "Targets",
    "Risk matrix",
    "Hazard log",
    "Fault trees",
    "Design space",
    "Actions",
    "Occurrence",
    "Hazards",
    "Hazard verdicts",
    "Ratings",
)
ABSENT = "(absent)"


@dataclass(frozen=True)
class Change:
    """One changed value: where (area, item, field) and its old and new values."""

    area: str
    item: str
    field: str
    old: Any
    new: Any

    @property
    def kind(self) -> str:
        """``added``, ``removed`` or ``changed``."""
        if self.old == ABSENT:
            return "added"
        if self.new == ABSENT:
            return "removed"
        return "changed"


Key = tuple[str, str, str]
#: The engineer's fields of a row the change record lists, in the form's order.
ACTION_FIELDS = (
    "prevention_control",
    "detection",
    "detection_control",
    "recommended_action",
    "responsibility",
    "target_date",
    "status",
    "action_taken",
    "completion_date",
    "severity_after",
    "occurrence_after",
    "occurrence_after_justification",
    "detection_after",
    "remarks",
    "severity_override",
    "severity_justification",
    "occurrence_override",
    "occurrence_justification",
)
#: The recomputed ratings of a row the change record lists: worksheet column -> name.
RATINGS = {
    "severity": "S",
    "occurrence": "O",
    "detection": "D",
    "rpn": "RPN",
    "ap": "AP",
    "severity_after": "S after",
    "occurrence_after": "O after",
    "detection_after": "D after",
    "rpn_after": "RPN after",
    "ap_after": "AP after",
}


def _technology_text(channel: dict[str, Any]) -> str:
    """A channel's technology as the study's plain data holds it: its id, or per group."""
    if channel.get("by_group"):
        kind, pairs = channel["by_group"]
        return f"{kind} " + ", ".join(f"{name}: {tech}" for name, tech in pairs)
    return str(channel["technology"])


def _fmt(value: Any) -> Any:
    if isinstance(value, float):
        if math.isinf(value):
            return "inf"
        return float(f"{value:.12g}")
    if isinstance(value, (list, tuple)):
        return " ".join(map(str, value))
    if value is None:
        return ""
    return value


def _flat(value: Any, path: str = "") -> Iterable[tuple[str, Any]]:
    """(dotted path, leaf) of nested plain data; lists of plain values stay one leaf."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _flat(v, f"{path}.{k}" if path else str(k))
    elif isinstance(value, list) and any(isinstance(v, (dict, list)) for v in value):
        for i, v in enumerate(value):
            yield from _flat(v, f"{path}[{i}]")
    else:
        yield path, value


def _input_values(study: Study) -> dict[Key, Any]:
    """Every input of a study as (area, item, field) -> value, in study order: the whole of
    :meth:`Study.to_data`, so nothing that determines a result can change unseen."""
    data = study.to_data()
    out: dict[Key, Any] = {}
    for k, v in data["meta"].items():
        out[("Study", k, "value")] = v
    for rev in study.revisions:
        for f in ("date", "author", "description", "changes"):
            out[("Revisions", rev.id, f)] = getattr(rev, f)
        out[("Revisions", rev.id, "id")] = rev.id
    for path, v in _flat(data["architecture"]):
        head, _, rest = path.partition(".")
        item, _, field = rest.partition(".")
        out[("Architecture", f"{head} {item}".strip() if rest else head, field or "value")] = v
    for tid, t in data["technologies"].items():
        for f in ("label", "description", "force_max_kN"):
            out[("Technologies", tid, f)] = t[f]
        for sid, sub in t["subsystems"].items():
            for f, v in sub.items():
                if f != "id":
                    out[("Failure rates", f"{tid}/{sid}", f)] = v
            out[("Failure rates", f"{tid}/{sid}", "error_factor")] = data["error_factors"].get(f"{tid}/{sid}")
    for fid, c in data["failures"].items():
        for f in ("type", "label", "configuration", "targets", "scope", "conditions", "effect", "detection_delay_s"):
            out[("Failure cases", fid, f)] = (
                c[f]
                if not isinstance(c[f], dict)
                else " ".join(f"{k}={','.join(v) if isinstance(v, list) else v}" for k, v in c[f].items())
            )
        for tid, names in c["subsystems"].items():
            for i, name in enumerate(names):
                out[("Mapping", fid, f"{tid}/{name}")] = "x" if len(names) < 2 else f"x ({i + 1} of {len(names)})"
    for sid, sch in data["schemes"].items():
        for f, v in sch.items():
            if f not in ("id", "channels"):
                out[("Schemes", sid, f)] = v
        out[("Schemes", sid, "channels")] = "; ".join(
            f"{c['id']}: {c['role']} {_technology_text(c)} {c['force_max_kN']:g} kN" for c in sch["channels"]
        )
    for cid, c in data["conditions"].items():
        for f, v in c.items():
            if f != "id":
                out[("Conditions", cid, f)] = v
    for name in ("occurrence", "severity", "detection"):
        scale = getattr(study.scales, name)
        area = f"{name.capitalize()} scale"
        for f in ("quantity", "unit", "source", "correction"):
            out[(area, "(scale)", f)] = getattr(scale, f)
        for r in scale.ranks:
            for f, attr in (
                ("impact", "impact"),
                ("description", "description"),
                ("from", "lower"),
                ("below", "upper"),
            ):
                value = getattr(r, attr)
                out[(area, f"rank {r.rank}", f)] = "" if isinstance(value, float) and math.isinf(value) else value
    out[("Action priority", "(table)", "source")] = study.action_priority.source
    for s in range(1, 11):
        for o in range(1, 11):
            for d in range(1, 11):
                out[("Action priority", f"S={s} O={o}", f"D={d}")] = study.action_priority.grid[s - 1][o - 1][d - 1]
    for section in ("settings", "limits", "redundancy"):
        for k, v in data[section].items():
            if k != "ccf_groups":
                out[("Settings", section, k)] = v
    for grp in data["redundancy"]["ccf_groups"]:
        for f in ("members", "beta", "label", "source"):
            v = grp[f]
            out[("Common cause", grp["id"], f)] = " ".join("/".join(m) for m in v) if f == "members" else v
    out[("Settings", "uncertainty", "error_factor")] = data["uncertainty_error_factor"]
    out[("Settings", "uncertainty", "source")] = data["uncertainty_source"]
    for hazard, t in data["targets"].items():
        for f in ("tolerable_per_h", "sil", "source"):
            out[("Targets", hazard, f)] = t[f]
    for h in data["hazards"]:
        for f, v in h.items():
            if f not in ("id", "origin"):
                out[("Hazard log", h["id"], f)] = "; ".join(map(str, v)) if isinstance(v, (list, tuple)) else v
    out[("Hazard log", "(apportionment)", "method")] = data["apportionment_method"]
    if data["risk_matrix"] is not None:
        for path, v in _flat(data["risk_matrix"]):
            out[("Risk matrix", path.split(".")[0].split("[")[0], path)] = v
    for name, options in data["simulators"].items():
        for path, v in _flat(options):
            out[("Settings", f"simulators.{name}", path)] = v
    for tid, tree in data["fault_trees"].get("trees", {}).items():
        for path, v in _flat(tree):
            out[("Fault trees", tid, path)] = v
    for path, v in _flat(dict(study.design_space or {})):  # not in to_data: no input of the analysis
        parts = path.split(".")
        out[("Design space", ".".join(parts[:2]), ".".join(parts[2:]) or "value")] = v
    for e in data["entries"]:
        item = f"{e['scheme']} / {e['failure']} / {e['condition']}"
        for f in ACTION_FIELDS:
            v = e[f]
            if f in ("severity_override", "occurrence_override") and v is not None:
                reason = e[f.replace("override", "justification")]
                v = f"{v}" if str(reason).strip() else f"{v} (ignored: no justification)"
            out[("Actions", item, f)] = v
        for k, v in e["extra"].items():
            out[("Actions", item, str(k))] = v
    return out


def _rating_values(
    study: Study, severity: Any = None, on_analysis: Callable[[Any], None] | None = None
) -> dict[Key, Any]:
    from fmea.analysis import analyse

    analysis = analyse(study, severity, time_histories=False)
    if on_analysis is not None:
        on_analysis(analysis)
    ws = analysis.worksheet
    out: dict[Key, Any] = {}
    for c in analysis.occurrence:
        out[("Occurrence", f"{c.scheme} / {c.failure}", "P /h")] = float(f"{c.probability_per_h:.4g}")
    for h in analysis.hazards:
        out[("Hazards", h.scheme, "frequency /h")] = float(f"{h.frequency_per_h:.4g}")
        out[("Hazards", h.scheme, "O")] = h.occurrence
        out[("Hazards", h.scheme, "common-cause groups")] = " ".join(h.ccf_groups) or "none"
    for v in analysis.targets:
        out[("Targets", f"{v.scheme} / {v.hazard}", "verdict")] = "met" if v.met else "not met"
    for a in analysis.hazard_log:
        item = f"{a.hazard.id} / {a.scheme}"
        out[("Hazard verdicts", item, "frequency /h")] = float(f"{a.frequency_per_h:.4g}")
        out[("Hazard verdicts", item, "risk class")] = a.risk_class.id if a.risk_class else None
        out[("Hazard verdicts", item, "verdict")] = a.verdict
    for row in ws[["scheme", "failure", "condition", *RATINGS]].itertuples(index=False):
        item = f"{row.scheme} / {row.failure} / {row.condition}"
        for f, name in RATINGS.items():
            v = getattr(row, f)
            out[("Ratings", item, name)] = (
                None if v is None or (not isinstance(v, str) and _isna(v)) else (v if isinstance(v, str) else int(v))
            )
    return out


def _isna(v: Any) -> bool:
    try:
        import pandas as pd

        return bool(pd.isna(v))
    except (TypeError, ValueError):
        return False


def _compare(old: dict[Key, Any], new: dict[Key, Any]) -> list[Change]:
    changes = []
    keys = list(old) + [k for k in new if k not in old]
    for key in keys:
        a, b = old.get(key, ABSENT), new.get(key, ABSENT)
        a_cmp = a if a is ABSENT else _fmt(a)
        b_cmp = b if b is ABSENT else _fmt(b)
        if a_cmp == b_cmp:
            continue
        if a is ABSENT and b_cmp in ("", None):
            continue  # an empty new field is no change
        if b is ABSENT and a_cmp in ("", None):
            continue
        changes.append(Change(*key, a_cmp, b_cmp))
    order = {a: i for i, a in enumerate(AREAS_ORDER)}
    return sorted(changes, key=lambda c: order.get(c.area, len(order)))  # stable: study order within an area


def diff_studies(
    old: Study,
    new: Study,
    ratings: bool = True,
    severity: Any = None,
    on_analysis: Callable[[str, Any], None] | None = None,
) -> list[Change]:
    """What changed from ``old`` to ``new``: inputs, actions and (``ratings``) the recomputed
    S, O, D, RPN and AP of every row; ``on_analysis("OLD" or "NEW", analysis)`` is told of each
    analysis (the command line says what its campaigns did)."""
    changes = _compare(_input_values(old), _input_values(new))
    if ratings:
        told = {
            name: (None if on_analysis is None else (lambda a, name=name: on_analysis(name, a)))
            for name in ("OLD", "NEW")
        }
        changes += _compare(_rating_values(old, severity, told["OLD"]), _rating_values(new, severity, told["NEW"]))
    return changes


def diff_paths(old: str | Path, new: str | Path, ratings: bool = True, severity: Any = None) -> list[Change]:
    """:func:`diff_studies` of two studies on disk (workbooks or TOML study folders)."""
    from fmea.load import load_study

    return diff_studies(load_study(old), load_study(new), ratings=ratings, severity=severity)


HEADERS = ("area", "item", "field", "old", "new", "change")


def change_rows(changes: Iterable[Change]) -> list[list[Any]]:
    """Rows for a table or CSV, in :data:`HEADERS` order."""
    return [[c.area, c.item, c.field, c.old, c.new, c.kind] for c in changes]


#: Changes the record lists one by one (the rest are counted): what a revision's entry can show.
RECORD_LINES = 40


def record_text(changes: Iterable[Change], old_revision: str, new_revision: str) -> str:
    """The change record as a revision entry's ``changes`` text (``fmea diff --record``): the
    count per area, then the changes one per line (at most :data:`RECORD_LINES`). Changes of
    the revision history itself are left out: the record is what the revision changed."""
    changes = [c for c in changes if c.area != "Revisions"]
    if not changes:
        return f"No change from revision {old_revision or '?'}: the inputs and ratings are the same."
    by_area: dict[str, int] = {}
    for c in changes:
        by_area[c.area] = by_area.get(c.area, 0) + 1
    lines = [
        f"{len(changes)} change{'s' if len(changes) != 1 else ''} from revision {old_revision or '?'} to {new_revision or '?'} "
        f"(fmea diff): " + ", ".join(f"{a} {n}" for a, n in by_area.items())
    ]
    for c in changes[:RECORD_LINES]:
        old, new = (" ".join(str(v).split())[:60] if v not in (None, "", ABSENT) else "—" for v in (c.old, c.new))
        lines.append(f"{c.area}: {c.item}: {c.field}: {old} → {new}")
    if len(changes) > RECORD_LINES:
        lines.append(f"… and {len(changes) - RECORD_LINES} more (fmea diff lists every one)")
    return "\n".join(lines)
