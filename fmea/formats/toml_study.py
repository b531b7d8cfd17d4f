"""A :class:`fmea.model.study.Study` written as a study folder of TOML files, for people to
read, edit and review as text diffs (``fmea export-study``).

:func:`study_texts` gives the text of each file: ``study.toml``, ``architecture.toml``,
``technologies.toml``, ``failures.toml``, ``schemes.toml``, ``conditions.toml``,
``scales.toml``, ``action-priority.toml``, and ``actions.toml``, ``fault-trees.toml``,
``reference-results.toml`` when the study has entries, own trees or reference results. Each
file starts with a comment saying what it holds and what its fields mean (from the schemas of
:mod:`fmea.model.formats`, the text of docs/study-format.md), and each section with its own.
Positions, sub-systems, ranks, AP rules, channels, events and gates are inline tables, one per
line, as in the bundled studies; fields at their default are left out unless a reviewer
should see them (settings, limits, β and exposure, a condition's radius, a scheme's back-up).

Reading the folder back gives the same study: the same :meth:`Study.to_data` and
:meth:`Study.input_hash`, the same reference results and the same order of every id.
:func:`write_study_folder` writes the files through a staging folder with a
``provenance.json`` that lists every file it wrote with its SHA-256 — the marker by which
``--force`` recognises an earlier export that nobody has edited since.
"""

from __future__ import annotations

import datetime as _dt
import fnmatch
import hashlib
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from fmea.formats import toml_text as T
from fmea.model import formats as F
from fmea.model.schema import REQUIRED, Choice, FreeTable, IdMap, ListOf, Table, Value

#: What each written file's comment ends with.
FOOTER = (
    "Written by `fmea export-study` (fmea-steering). Edit it and run any fmea command on this folder; "
    "docs/study-format.md describes every field."
)
#: ``provenance.json`` ``output`` of an exported study (``fmea run``'s folders have none).
EXPORT_KIND = "study"


# --------------------------------------------------------------------------- plain data


def _date_or_text(text: str) -> Any:
    """A TOML date for an ISO date (``2026-12-31``, which reads back as the same text), else
    the text."""
    try:
        day = _dt.date.fromisoformat(text)
    except (TypeError, ValueError):
        return text
    return day if day.isoformat() == text else text


def _is_default(node: Any, v: Any) -> bool:
    """Whether ``v`` is what the loader fills in when the field is absent."""
    if isinstance(node, (Value, Choice)):
        if node.default is REQUIRED:
            return False
        d = node.default
        if d is None:
            return v is None
        if isinstance(d, (list, tuple)):
            return isinstance(v, (list, tuple)) and list(v) == list(d)
        if isinstance(v, float) and type(d) is float:  # -0.0 is not the default 0.0: the hash tells them apart
            return math.copysign(1.0, v) == math.copysign(1.0, d) and v == d
        return type(v) is type(d) and v == d
    if isinstance(node, (IdMap, ListOf, FreeTable)):
        return not node.required and not v
    if isinstance(node, Table):
        return (
            not node.required
            and isinstance(v, Mapping)
            and all(k in node.fields and _is_default(node.fields[k], x) for k, x in v.items())
        )
    return False


def _is_empty(v: Any) -> bool:
    return v is None or v == "" or (isinstance(v, (list, tuple, Mapping)) and not v)


def strip(node: Any, data: Any, keep: Sequence[str] = (), path: str = "") -> Any:
    """``data`` (in the shape of the schema ``node``) without the fields the loader would fill
    in anyway: empty ones always, other defaults unless the field's path matches a pattern of
    ``keep`` (``conditions.*.radius_m``). Required fields stay."""
    if isinstance(node, Table) and isinstance(data, Mapping):
        out = {}
        for k, v in data.items():
            sub = node.fields.get(k)
            here = f"{path}.{k}" if path else k
            if isinstance(sub, Table):  # a section: kept if anything in it is
                inner = strip(sub, v, keep, here)
                if inner or sub.required:
                    out[k] = inner
                continue
            if sub is not None and _is_default(sub, v):
                kept = any(fnmatch.fnmatchcase(here, p) for p in keep)
                if _is_empty(v) or not kept:
                    continue
            out[k] = strip(sub, v, keep, here) if sub is not None else v
        return out
    if isinstance(node, IdMap) and isinstance(data, Mapping):
        return {k: strip(node.item, v, keep, f"{path}.{k}") for k, v in data.items()}
    if isinstance(node, ListOf) and isinstance(data, (list, tuple)):
        return [strip(node.item, v, keep, f"{path}[]") for v in data]
    return data


class IncompleteExport(Exception):
    """A writer of a study file leaves out a field its schema has (a bug of the toolkit, found
    by the tests: the exported folder would read back as another study)."""


def complete(schema: F.FileSchema, data: Any, absent: Sequence[str] = ()) -> Any:
    """``data`` as given, after checking that every field of ``schema``'s tables is present
    in it (below id maps and lists too), except those whose path matches a pattern of
    ``absent`` — sections written apart (``simulators``) or free tables. So a field added to
    a schema cannot be dropped silently by ``fmea export-study``: the export fails (and the
    tests with it) until its writer carries the field."""

    def walk(node: Any, value: Any, path: str) -> None:
        if any(fnmatch.fnmatchcase(path, p) for p in absent):
            return
        if isinstance(node, Table) and isinstance(value, Mapping):
            for k, sub in node.fields.items():
                here = f"{path}.{k}" if path else k
                if any(fnmatch.fnmatchcase(here, p) for p in absent):
                    continue
                if k not in value:
                    raise IncompleteExport(f"{schema.name}: the export leaves out {here}")
                walk(sub, value[k], here)
        elif isinstance(node, IdMap) and isinstance(value, Mapping):
            for k, v in value.items():
                walk(node.item, v, f"{path}.{k}")
        elif isinstance(node, ListOf) and isinstance(value, (list, tuple)):
            for v in value:
                walk(node.item, v, f"{path}[]")

    walk(schema.root, data, "")
    return data


def _fields(schema: F.FileSchema, *names: str) -> Any:
    """The schema node at ``names`` below a file's root (through id maps and lists)."""
    node: Any = schema.root
    for name in names:
        while isinstance(node, (IdMap, ListOf)):
            node = node.item
        node = node.fields[name]
    while isinstance(node, (IdMap, ListOf)):
        node = node.item
    return node


# --------------------------------------------------------------------------- text pieces


def _lines(items: Mapping[str, Any], per_line: Iterable[str] = (), dotted: Iterable[str] = ()) -> list[str]:
    """``key = value`` lines of a table's entries: text with newlines as multi-line strings,
    lists named in ``per_line`` one element per line, tables named in ``dotted`` as one
    dotted key per entry (``subsystems.HSA = [...]``), other tables inline."""
    per_line, dotted = set(per_line), set(dotted)
    out = []
    for k, v in items.items():
        if k in dotted and isinstance(v, Mapping):
            out += [T.assignment([k, sub], x) for sub, x in v.items()]
        else:
            out.append(T.assignment(k, v, array_per_line=k in per_line))
    return out


def _doc(node: Any) -> str:
    return " ".join(str(getattr(node, "doc", "")).split())


def _legend(title: str, node: Table) -> str:
    """A comment paragraph that names a table's fields with their units and meaning."""
    lines = [f"{title}:"]
    for name, sub in node.fields.items():
        unit = f" [{sub.unit}]" if isinstance(sub, Value) and sub.unit else ""
        lines.append(f"  {name}{unit}: {_doc(sub)}")
    return "\n".join(lines)


def _header(schema: F.FileSchema, *legends: tuple[str, Table], note: str = "") -> str:
    parts = [f"{schema.name}: {' '.join(schema.doc.split())}"]
    if note:
        parts.append(note)
    parts += [_legend(title, node) for title, node in legends]
    parts.append(FOOTER)
    return T.comment("\n\n".join(parts))


class _Doc:
    """A file being written: blocks separated by blank lines."""

    def __init__(self, header: str) -> None:
        self.blocks = [header]

    def section(self, path: Sequence[str], lines: list[str], note: str = "", array: bool = False) -> None:
        head = ([T.comment(note)] if note else []) + [T.table_header(path, array=array)]
        self.blocks.append("\n".join(head + lines))

    def top(self, lines: list[str], note: str = "") -> None:
        if lines:
            self.blocks.append("\n".join(([T.comment(note)] if note else []) + lines))

    def text(self) -> str:
        return "\n\n".join(self.blocks) + "\n"


# --------------------------------------------------------------------------- the files


def _study_toml(study: Any) -> str:
    s, lim, red = study.settings, study.limits, study.redundancy
    order = list(_fields(F.STUDY, "study").fields)
    meta = {k: study.meta[k] for k in order if k in study.meta}
    meta.update({k: v for k, v in study.meta.items() if k not in meta})  # the loader names any unknown one
    data = {
        "study": {k: (_date_or_text(v) if k == "date" else v) for k, v in meta.items()},
        "settings": {
            "severity_source": s.severity_source,
            "severity_exponent": s.severity_exponent,
            "default_detection": s.default_detection,
            "rpn_threshold": s.rpn_threshold,
            "ap_flag": list(s.ap_flag),
        },
        "limits": {
            "y_over_q": lim.y_over_q,
            "track_shift_alpha": lim.track_shift_alpha,
            "static_axle_load_kN": lim.static_axle_load_kN,
            "source": lim.source,
        },
        "redundancy": {
            "beta_identical": red.beta_identical,
            "beta_dissimilar": red.beta_dissimilar,
            "beta_source": red.beta_source,
            "ccf_rate_rule": red.ccf_rate_rule,
            "exposure_time_h": red.exposure_time_h,
            "exposure_source": red.exposure_source,
            "ccf": red.ccf,
            "ccf_groups": [
                {
                    "id": grp.id,
                    "members": [f"{t}/{sub}" for t, sub in grp.members],
                    "beta": grp.beta,
                    "label": grp.label,
                    "source": grp.source,
                }
                for grp in red.ccf_groups
            ],
        },
        "uncertainty": {"error_factor": study.uncertainty_error_factor, "source": study.uncertainty_source},
        "targets": {
            h: {"tolerable_per_h": t.tolerable_per_h, "sil": t.sil, "source": t.source}
            for h, t in study.targets.items()
        },
        "revisions": [
            {
                "id": r.id,
                "date": _date_or_text(r.date),
                "author": r.author,
                "description": r.description,
                "changes": r.changes,
            }
            for r in study.revisions
        ],
    }
    data = strip(
        F.STUDY.root,
        complete(F.STUDY, data, absent=("simulators",)),
        keep=("settings.*", "limits.*", "redundancy.*", "uncertainty.*"),
    )
    doc = _Doc(_header(F.STUDY))
    groups = data.get("redundancy", {}).pop("ccf_groups", [])
    for name in ("study", "settings", "limits", "redundancy", "uncertainty"):
        if name in data:
            doc.section([name], _lines(data[name]), note=_doc(F.STUDY.root.fields[name]))
        if name == "redundancy":
            for i, grp in enumerate(groups):  # [[redundancy.ccf_groups]], each group a section
                note = _doc(F.STUDY.root.fields["redundancy"].fields["ccf_groups"]) if i == 0 else ""
                doc.section(["redundancy", "ccf_groups"], _lines(grp), note=note, array=True)
    if data.get("targets"):
        doc.section(
            ["targets"],
            [T.assignment(h, t) for h, t in data["targets"].items()],
            note=_doc(F.STUDY.root.fields["targets"]),
        )
    for i, (name, options) in enumerate(study.simulators.items()):
        note = (
            (_doc(F.STUDY.root.fields["simulators"]) + " Paths in them are relative to this folder.") if i == 0 else ""
        )
        doc.section(["simulators", name], _lines(dict(options)), note=note)
    for i, rev in enumerate(data.get("revisions", [])):
        doc.section(
            ["revisions"], _lines(rev), array=True, note=_doc(F.STUDY.root.fields["revisions"]) if i == 0 else ""
        )
    return doc.text()


def _selection(selection: Any) -> Any:
    if isinstance(selection, str):
        return selection
    if isinstance(selection, Mapping):
        return {k: (v if isinstance(v, str) else list(v)) for k, v in selection.items()}
    return list(selection)


def _architecture_toml(study: Any) -> str:
    arch = study.architecture
    data = strip(
        F.ARCHITECTURE.root,
        complete(
            F.ARCHITECTURE,
            {
                "vehicle": {"label": arch.label, "description": arch.description},
                "positions": {pid: {"label": p.label, "groups": dict(p.groups)} for pid, p in arch.positions.items()},
                "layouts": {
                    lid: {
                        "label": lay.label,
                        "positions": _selection(lay.positions),
                        "linkage": lay.linkage,
                        "passive_element": lay.passive_element,
                    }
                    for lid, lay in arch.layouts.items()
                },
                "drawing": dict(arch.drawing),
            },
            absent=("drawing.*",),
        ),
    )
    root = F.ARCHITECTURE.root.fields
    doc = _Doc(_header(F.ARCHITECTURE, ("A layout", _fields(F.ARCHITECTURE, "layouts"))))
    if "vehicle" in data:
        doc.section(["vehicle"], _lines(data["vehicle"]), note=_doc(root["vehicle"]))
    doc.section(
        ["positions"],
        [T.assignment(pid, p) for pid, p in data["positions"].items()],
        note=_doc(root["positions"]) + " Each: a label and its groups (group kind = group name).",
    )
    for i, (lid, lay) in enumerate(data["layouts"].items()):
        doc.section(["layouts", lid], _lines(lay), note=_doc(root["layouts"]) if i == 0 else "")
    if "drawing" in data:
        doc.section(["drawing"], _lines(data["drawing"]), note=_doc(root["drawing"]))
    return doc.text()


def _technologies_toml(study: Any) -> str:
    techs = {}
    for tid, tech in study.technologies.items():
        subs = {}
        for sid, sub in tech.subsystems.items():
            subs[sid] = {
                "label": sub.label,
                "rate_per_h": sub.rate_per_h,
                "source": sub.source,
                "error_factor": study.error_factors.get((tid, sid)),
                "scope": sub.scope,
                "vote": f"{sub.vote_m}oo{sub.vote_n}" if sub.vote_n > 1 else "",
                "vote_beta": sub.vote_beta,
            }
        techs[tid] = {
            "label": tech.label,
            "description": tech.description,
            "force_max_kN": tech.force_max_kN,
            "subsystems": subs,
        }
    data = strip(F.TECHNOLOGIES.root, complete(F.TECHNOLOGIES, {"technologies": techs}))
    doc = _Doc(
        _header(
            F.TECHNOLOGIES,
            ("A technology", _fields(F.TECHNOLOGIES, "technologies")),
            ("A sub-system", _fields(F.TECHNOLOGIES, "technologies", "subsystems")),
        )
    )
    for tid, tech in data["technologies"].items():
        subs = tech.pop("subsystems")
        doc.section(["technologies", tid], _lines(tech))
        doc.section(["technologies", tid, "subsystems"], [T.assignment(sid, s) for sid, s in subs.items()])
    return doc.text()


def _failures_toml(study: Any) -> str:
    cases = {
        fid: {
            "type": c.type,
            "label": c.label,
            "configuration": c.configuration,
            "targets": _selection(c.targets),
            "scope": c.scope,
            "conditions": list(c.conditions),
            "effect": c.effect,
            "detection_delay_s": c.detection_delay_s,
            "subsystems": {t: list(v) for t, v in c.subsystems.items()},
        }
        for fid, c in study.failures.items()
    }
    data = strip(F.FAILURES.root, complete(F.FAILURES, {"failures": cases}), keep=("failures.*.targets",))
    doc = _Doc(_header(F.FAILURES, ("A failure case", _fields(F.FAILURES, "failures"))))
    for fid, case in data["failures"].items():
        doc.section(["failures", fid], _lines(case, dotted=("subsystems",)))
    return doc.text()


def _channel_id(role: str, seen: dict[str, int]) -> str:
    """The id the loader gives a channel that names none (its role, numbered if repeated)."""
    seen[role] = seen.get(role, 0) + 1
    return role if seen[role] == 1 else f"{role}-{seen[role]}"


def _schemes_toml(study: Any) -> str:
    schemes = {}
    for sid, sc in study.schemes.items():
        channels = []
        for ch in sc.channels:
            channels.append(
                {
                    "id": ch.id,
                    "role": ch.role,
                    "technology": {ch.by_group[0]: dict(ch.by_group[1])} if ch.by_group else ch.technology,
                    "force_max_kN": ch.force_max_kN,
                }
            )
        schemes[sid] = {
            "label": sc.label,
            "description": sc.description,
            "column": sc.column,
            "row": sc.row,
            "layout": sc.layout,
            "backup": sc.backup,
            "channels": channels,
            "needed": sc.needed,
            "parallel_spring_N_per_m": sc.parallel_spring_N_per_m,
            "bushing_stiffness_N_per_m": sc.bushing_stiffness_N_per_m,
            "passive_stiffness_N_per_m": sc.passive_stiffness_N_per_m,
            "detection_delay_s": sc.detection_delay_s,
        }
    complete(F.SCHEMES, {"schemes": schemes})
    for sc in schemes.values():
        seen: dict[str, int] = {}
        for entry in sc["channels"]:
            if entry["id"] == _channel_id(entry["role"], seen):
                del entry["id"]  # the id the loader gives it anyway
    data = strip(F.SCHEMES.root, {"schemes": schemes}, keep=("schemes.*.backup",))
    doc = _Doc(
        _header(
            F.SCHEMES,
            ("A scheme", _fields(F.SCHEMES, "schemes")),
            ("A channel", _fields(F.SCHEMES, "schemes", "channels")),
        )
    )
    for sid, sc in data["schemes"].items():
        sc["channels"] = sc.get("channels", [])  # [] says "no channels" (the passive vehicle) in so many words
        doc.section(["schemes", sid], _lines(sc, per_line=("channels",)))
    return doc.text()


def _conditions_toml(study: Any) -> str:
    conds = {
        cid: {
            "label": c.label,
            "short": c.short,
            "speed_kmh": c.speed_kmh,
            "radius_m": c.radius_m,
            "cant_deficiency_m_per_s2": c.cant_deficiency_m_per_s2,
            "transition_length_m": c.transition_length_m,
            "hand": c.hand,
            "irregularity": c.irregularity,
        }
        for cid, c in study.conditions.items()
    }
    data = strip(F.CONDITIONS.root, complete(F.CONDITIONS, {"conditions": conds}), keep=("conditions.*.radius_m",))
    doc = _Doc(
        _header(
            F.CONDITIONS, ("A condition", _fields(F.CONDITIONS, "conditions")), note="A straight track's radius is inf."
        )
    )
    for cid, c in data["conditions"].items():
        doc.section(["conditions", cid], _lines(c))
    return doc.text()


def _scales_toml(study: Any) -> str:
    doc = _Doc(
        _header(
            F.SCALES,
            ("A rank", _fields(F.SCALES, "occurrence", "ranks")),
            note="Each rank covers [from, below); the first rank has no lower bound, the last no upper "
            "bound, and each rank starts where the previous one ends.",
        )
    )
    for name in ("occurrence", "severity", "detection"):
        raw = getattr(study.scales, name).to_dict()
        data = strip(F.SCALES.root.fields[name], raw)
        data["ranks"] = raw["ranks"]
        doc.section([name], _lines(data, per_line=("ranks",)))
    return doc.text()


def _bands(values: Sequence[int], same: Callable[[int, int], bool]) -> list[tuple[int, int]]:
    """Runs of consecutive values (1..10) that ``same`` says belong together, highest first."""
    runs: list[list[int]] = []
    for v in values:
        if runs and same(runs[-1][-1], v):
            runs[-1].append(v)
        else:
            runs.append([v])
    return sorted(((min(r), max(r)) for r in runs), reverse=True)


def _band_text(band: tuple[int, int]) -> str:
    return str(band[0]) if band[0] == band[1] else f"{band[0]}-{band[1]}"


def action_priority_rules(table: Any) -> dict[str, Any]:
    """The AP grid in the banded form of the handbook (and of the bundled file): detection
    bands where no (S, O) changes its AP, S bands of identical (O, D) tables, O bands where no
    S band changes its row — one rule per S band and O band, or one rule over O 1-10 for an S
    band whose rows are all the same; highest bands first."""
    grid = table.grid  # grid[s-1][o-1][d-1]
    r = range(1, 11)
    d_bands = _bands(r, lambda a, b: all(grid[s][o][a - 1] == grid[s][o][b - 1] for s in range(10) for o in range(10)))
    s_bands = _bands(r, lambda a, b: grid[a - 1] == grid[b - 1])
    o_bands = _bands(r, lambda a, b: all(grid[s][a - 1] == grid[s][b - 1] for s in range(10)))
    rules = []
    for s_lo, s_hi in s_bands:
        row = grid[s_lo - 1]
        bands = [(1, 10)] if all(row[o] == row[0] for o in range(10)) else o_bands
        for o_lo, o_hi in bands:
            rules.append(
                {
                    "s": _band_text((s_lo, s_hi)),
                    "o": _band_text((o_lo, o_hi)),
                    "ap": [row[o_lo - 1][d_lo - 1] for d_lo, _ in d_bands],
                }
            )
    return {"source": table.source, "d_bands": [_band_text(b) for b in d_bands], "rules": rules}


def _action_priority_toml(study: Any) -> str:
    data = strip(F.ACTION_PRIORITY.root, action_priority_rules(study.action_priority))
    doc = _Doc(
        _header(
            F.ACTION_PRIORITY,
            note="Each rule: the S band, the O band, then the AP for the detection bands in the order of d_bands.",
        )
    )
    doc.top(_lines(data, per_line=("rules",)))
    return doc.text()


def _risk_matrix_toml(study: Any) -> str:
    data = complete(F.RISK_MATRIX, json_copy(study.risk_matrix.to_dict()))
    data = strip(F.RISK_MATRIX.root, data)
    matrix = data.pop("matrix", {})
    doc = _Doc(
        _header(
            F.RISK_MATRIX,
            ("A frequency category", _fields(F.RISK_MATRIX, "frequency_categories")),
            ("A severity level", _fields(F.RISK_MATRIX, "severity_levels")),
            ("A risk class", _fields(F.RISK_MATRIX, "classes")),
            note="Frequency categories least frequent first, each starting where the one before ends; "
            "the matrix gives the class of every (category, level).",
        )
    )
    doc.top(_lines(data, per_line=("frequency_categories", "severity_levels", "classes")))
    doc.section(["matrix"], [T.assignment(fid, row) for fid, row in matrix.items()])
    return doc.text()


def _hazards_toml(study: Any) -> str:
    hazards = {}
    for hid, h in study.hazards.items():
        hazards[hid] = {
            "title": h.title,
            "description": h.description,
            "severity": h.severity,
            "causes": list(h.causes),
            "schemes": "all" if h.schemes is None else list(h.schemes),
            "tolerable_per_h": h.tolerable_per_h,
            "sil": h.sil,
            "target_source": h.target_source,
            "mitigations": list(h.mitigations),
            "mitigation_rows": list(h.mitigation_rows),
            "owner": h.owner,
            "status": h.status,
            "verification": h.verification,
            "assumption": h.assumption,
        }
    data = complete(F.HAZARDS, {"hazards": hazards, "apportionment": {"method": study.apportionment_method}})
    data = strip(F.HAZARDS.root, data, keep=("hazards.*.status",))
    doc = _Doc(_header(F.HAZARDS, ("A hazard", _fields(F.HAZARDS, "hazards"))))
    for hid, h in data["hazards"].items():
        doc.section(["hazards", hid], _lines(h, per_line=("mitigations", "mitigation_rows")))
    if "apportionment" in data:
        doc.section(["apportionment"], _lines(data["apportionment"]), note=_doc(F.HAZARDS.root.fields["apportionment"]))
    return doc.text()


def _actions_toml(study: Any) -> str:
    fields = list(_fields(F.ACTIONS, "rows").fields)
    rows = []
    for entry in study.entries.values():
        raw = {f: getattr(entry, f) for f in fields}
        raw["extra"] = dict(entry.extra)
        raw["target_date"] = _date_or_text(raw["target_date"])
        raw["completion_date"] = _date_or_text(raw["completion_date"])
        rows.append(raw)
    data = strip(F.ACTIONS.root, complete(F.ACTIONS, {"rows": rows}))
    doc = _Doc(_header(F.ACTIONS, ("A row", _fields(F.ACTIONS, "rows"))))
    for raw in data["rows"]:
        doc.section(["rows"], _lines(raw), array=True)
    return doc.text()


def _fault_trees_toml(study: Any) -> str:
    data = strip(F.FAULT_TREES.root, json_copy(study.fault_trees))
    doc = _Doc(
        _header(
            F.FAULT_TREES,
            ("An event", _fields(F.FAULT_TREES, "trees", "events")),
            ("A gate", _fields(F.FAULT_TREES, "trees", "gates")),
            ("A common-cause group (ccf)", _fields(F.FAULT_TREES, "trees", "ccf")),
            ("A cell or hazard it models (model_of)", _fields(F.FAULT_TREES, "trees", "model_of")),
        )
    )
    trees = data.get("trees", {})
    if not trees:
        doc.section(["trees"], [])
    for tid, tree in trees.items():
        events, gates = tree.pop("events", {}), tree.pop("gates", {})
        doc.section(["trees", tid], _lines(tree, per_line=("model_of", "ccf")))
        if events:
            doc.section(["trees", tid, "events"], [T.assignment(e, v) for e, v in events.items()])
        if gates:
            doc.section(["trees", tid, "gates"], [T.assignment(g, v) for g, v in gates.items()])
    return doc.text()


def _reference_toml(study: Any) -> str:
    data = strip(F.REFERENCE.root, json_copy(study.reference), keep=("relative_tolerance",))
    doc = _Doc(
        _header(
            F.REFERENCE,
            ("An occurrence row", _fields(F.REFERENCE, "occurrence")),
            ("An RPN row", _fields(F.REFERENCE, "rpn")),
            ("A severity row", _fields(F.REFERENCE, "severity")),
        )
    )
    doc.top(_lines(data, per_line=("occurrence", "rpn", "severity")))
    return doc.text()


def _design_space_toml(study: Any) -> str:
    data = strip(F.DESIGN_SPACE.root, complete(F.DESIGN_SPACE, json_copy(study.design_space)))
    doc = _Doc(
        _header(
            F.DESIGN_SPACE,
            ("A choice", _fields(F.DESIGN_SPACE, "choices")),
            ("A cost", _fields(F.DESIGN_SPACE, "costs")),
        )
    )
    for name in ("space", "choices", "scheme", "costs", "objectives", "constraints", "hazards"):
        value = data.get(name)
        if not value:
            continue
        if name in ("choices", "costs", "hazards"):
            for item, fields in value.items():
                doc.section([name, item], _lines(fields))
        elif name == "scheme":
            layouts = value.pop("layouts", {})
            if value:
                doc.section([name], _lines(value))
            for lid, fields in layouts.items():
                doc.section([name, "layouts", lid], _lines(fields))
        else:
            doc.section([name], _lines(value))
    return doc.text()


def json_copy(data: Any) -> Any:
    """A deep copy of plain data (dicts and lists), so that writing never changes the study."""
    if isinstance(data, Mapping):
        return {k: json_copy(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [json_copy(v) for v in data]
    return data


def study_texts(study: Any) -> dict[str, str]:
    """The study's files, by name, as TOML text (optional files only when the study has
    their data). Raises :class:`fmea.formats.toml_text.TomlValueError` for a value TOML
    cannot hold (only possible in a study built by a program, never in one that was loaded)."""
    out = {
        "study.toml": _study_toml(study),
        "architecture.toml": _architecture_toml(study),
        "technologies.toml": _technologies_toml(study),
        "failures.toml": _failures_toml(study),
        "schemes.toml": _schemes_toml(study),
        "conditions.toml": _conditions_toml(study),
        "scales.toml": _scales_toml(study),
        "action-priority.toml": _action_priority_toml(study),
    }
    if study.risk_matrix is not None:
        out["risk-matrix.toml"] = _risk_matrix_toml(study)
    if study.hazards:
        out["hazards.toml"] = _hazards_toml(study)
    if study.entries:
        out["actions.toml"] = _actions_toml(study)
    if study.fault_trees:
        out["fault-trees.toml"] = _fault_trees_toml(study)
    if study.reference is not None:
        out["reference-results.toml"] = _reference_toml(study)
    if getattr(study, "design_space", None) is not None:
        out["design-space.toml"] = _design_space_toml(study)
    return out


# --------------------------------------------------------------------------- the folder


def export_provenance(study: Any, files: Mapping[str, bytes], source: str) -> dict[str, Any]:
    """The ``provenance.json`` of an exported folder: where the study came from, its input
    hash, and every file written with its SHA-256 (no time stamp: the same study exports to
    the same bytes, so a re-export shows no spurious diff)."""
    import fmea

    return {
        "tool": "fmea-steering",
        "tool_version": fmea.__version__,
        "output": EXPORT_KIND,
        "study_id": study.meta.get("id", ""),
        "revision": study.meta.get("revision", ""),
        "input_hash": study.input_hash(),
        "exported_from": source,
        "files": {name: hashlib.sha256(data).hexdigest() for name, data in sorted(files.items())},
    }


def write_study_folder(
    study: Any,
    folder: Path,
    *,
    force: bool = False,
    inputs: Iterable[Path | None] = (),
    extra_files: Mapping[str, bytes] | None = None,
    source: str = "",
) -> dict[str, bytes]:
    """Write ``study`` as a TOML study folder ``folder`` (through a staging folder renamed
    into place; see :func:`fmea.outputs.output_folder`), with ``extra_files`` (name → bytes,
    e.g. the recorded-results table the study names) beside the TOML files and the
    ``provenance.json`` that lists them all. An existing ``folder`` is replaced only with
    ``force``, and only if it is an earlier export nobody has changed; never an input.
    Returns the files written (name → bytes), provenance.json included."""
    from fmea.outputs import PROVENANCE_FILE, atomic_write_bytes, output_folder

    files = {name: text.encode("utf-8") for name, text in study_texts(study).items()}
    files.update(extra_files or {})
    files[PROVENANCE_FILE] = (json.dumps(export_provenance(study, files, source), indent=2) + "\n").encode("utf-8")
    with output_folder(Path(folder), force=force, inputs=inputs, kind=EXPORT_KIND) as staging:
        for name, data in files.items():
            atomic_write_bytes(staging / name, data)
    return files
