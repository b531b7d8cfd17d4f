"""The report's context: one plain dict built from an :class:`fmea.analysis.Analysis`.

Every number in the report comes from the analysis — the occurrence cells, hazards and own
trees carry their cut sets and importance measures, computed once — and every text about the
system comes from the study; this module only selects, orders and formats them as text, so
the templates need no logic beyond loops and ifs. Figures arrive as SVG text marked safe (matplotlib escapes the
text it draws); everything else is plain text that the templates escape.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from importlib import metadata
from typing import TYPE_CHECKING, Any, cast

from markupsafe import Markup

from fmea.formats.text import digits_apart
from fmea.formats.text import plain_value as _clean  # one definition for both edges
from fmea.model import system as S
from fmea.model.formats import CLOSED_STATUSES
from fmea.model.system import sil_text
from fmea.report import figures

if TYPE_CHECKING:
    import pandas as pd

    from fmea.analysis import Analysis
    from fmea.occurrence.cells import TreeAnalysis
    from fmea.validation.citation import Citation

#: Cut sets listed per hazard or own tree (the rest are counted).
MAX_CUT_SETS = 10
#: Basic events listed per importance table.
MAX_IMPORTANCE = 10
#: Statuses that close an action.
CLOSED = frozenset(CLOSED_STATUSES)

#: Columns of the FMEA form in the appendix, in the order of IEC 60812:2018 and the AIAG-VDA
#: FMEA handbook (2019): (class, heading, width in % of the landscape page). The worksheet's
#: other columns stay in worksheet.csv and the workbook.
FORM_COLUMNS = (
    ("number", "No.", 3.2),
    ("item", "Item and function", 11),
    ("failure_mode", "Failure mode", 10.5),
    ("effect", "Effect", 11.5),
    ("severity", "S", 2.4),
    ("cause", "Cause", 11.9),
    ("occurrence", "O", 2.4),
    ("detection_control", "Current controls", 9),
    ("detection", "D", 2.4),
    ("rpn", "RPN", 3.4),
    ("ap", "AP", 2.8),
    ("recommended_action", "Action and action taken", 10.5),
    ("responsibility", "Respon\u00adsible", 7),
    ("status", "Status", 6),
    ("after", "After action: S·O·D, RPN, AP", 6),
)

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


# --------------------------------------------------------------------------- formatting


def fmt_p(value: float | None, digits: int = 3) -> str:
    """A probability or rate as ``2.08 × 10⁻⁴`` (plain text; ``0`` and ``—`` for none)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    if value == 0:
        return "0"
    if not math.isfinite(value):
        return "∞"
    # mantissa and exponent from the decimal text, so subnormal numbers (5e-324) format too
    mant_text, _, exp_text = f"{value:.{digits - 1}e}".partition("e")
    exp = int(exp_text)
    if exp in (0, 1, 2):
        return f"{value:.{digits}g}"
    return f"{mant_text} × 10{str(exp).translate(_SUPERSCRIPT)}"


def fmt_num(value: Any, digits: int = 3) -> str:
    """A number to ``digits`` significant figures, integers as integers, missing as ``—``."""
    if value is None:
        return "—"
    try:
        import pandas as pd

        if value is pd.NA:
            return "—"
    except ImportError:  # pragma: no cover
        pass
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int) or (
        hasattr(value, "is_integer") and isinstance(value, float) and value.is_integer() and abs(value) < 1e6
    ):
        return str(int(value))
    if isinstance(value, float):
        if math.isnan(value):
            return "—"
        if not math.isfinite(value):
            return "∞"
        return f"{value:.{digits}g}"
    if hasattr(value, "item"):
        return fmt_num(value.item(), digits)
    return str(value)


def fmt_pct(value: float, digits: int = 1) -> str:
    return f"{100.0 * value:.{digits}f} %"


def text(value: Any) -> str:
    """Any worksheet value as display text."""
    value = _clean(value)
    if value is None:
        return ""
    if isinstance(value, float):
        return fmt_num(value, 4)
    if isinstance(value, bool):
        return "yes" if value else "no"
    return str(value)


def heat_colour(rpn: int | None, threshold: int) -> tuple[str, str]:
    """Background and text colour of an RPN cell: white at RPN 1 to red at the threshold, on a
    logarithmic scale (RPN is a product of ranks), deep red at or over the threshold."""
    if rpn is None:
        return "#ffffff", "#777777"
    t = 1.0 if rpn >= threshold else max(0.0, math.log(max(rpn, 1)) / math.log(max(threshold, 2)))
    return ramp_colour(t)


#: P(rank differs) at which the rank-stability colour reaches full red: a rank that is as
#: likely wrong as right.
P_DIFFERS_RED = 0.5


def probability_colour(p: float | None) -> tuple[str, str]:
    """Background and text colour of a P(rank differs) cell: white at 0, linear to red at
    :data:`P_DIFFERS_RED` and above."""
    if p is None:
        return "#ffffff", "#777777"
    return ramp_colour(min(1.0, max(0.0, p / P_DIFFERS_RED)))


def ramp_colour(t: float) -> tuple[str, str]:
    """The report's heat ramp at t in [0, 1]: white, yellow, orange, red; white ink on the reds."""
    stops = ((0.0, (255, 255, 255)), (0.45, (254, 232, 160)), (0.75, (253, 174, 97)), (1.0, (215, 48, 39)))
    for (t0, c0), (t1, c1) in zip(stops, stops[1:]):
        if t <= t1:
            f = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
            rgb = tuple(round(a + (b - a) * f) for a, b in zip(c0, c1))
            break
    else:  # pragma: no cover
        rgb = stops[-1][1]
    ink = "#ffffff" if t >= 0.9 else "#111111"
    return "#{:02x}{:02x}{:02x}".format(*rgb), ink


def _figure(svg: str | None, what: str) -> dict[str, Any]:
    """A figure slot: the SVG, or the note that says where it would be."""
    if svg is None:
        return {
            "svg": None,
            "note": f"Figure not drawn: {what} needs matplotlib, which this installation lacks (pip install matplotlib).",
        }
    return {"svg": Markup(svg), "note": ""}


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return ""


# --------------------------------------------------------------------------- sections


def css_text(value: str, limit: int = 60) -> str:
    """Text safe inside a CSS string of the print footer: letters, digits and a few marks only
    (HTML escaping does not apply inside ``<style>``, and a backslash or quote would end the
    string)."""
    return "".join(ch for ch in str(value) if ch.isalnum() or ch in " ._-:/()")[:limit]


def _condition_shorts(analysis: Analysis) -> dict[str, str]:
    """Each running condition's short name, by id (from the system graph)."""

    return {c["condition"]: c["short"] for c in S.conditions(analysis.graph)}


def _tool_validation(citation: Citation | None) -> dict[str, Any] | None:
    """The cover's citation of a tool validation record (``--validation DIR``): its date,
    toolkit version, combined file hash and checks passed, and whether it was made with the
    toolkit that wrote this report (same version, same installed files)."""
    if citation is None:
        return None
    differences = []
    if not citation.same_version:
        differences.append(f"its toolkit version {citation.version} is not this report's {citation.running_version}")
    if not citation.same_files:
        differences.append(f"its installed-files hash is not this installation's ({citation.running_sha256})")
    return {
        "path": citation.path,
        "date": citation.date,
        "version": citation.version,
        "sha256": citation.combined_sha256,
        "passed": f"{citation.passed}/{citation.total}",
        "all_passed": citation.all_passed,
        "failed": ", ".join(citation.failed_ids),
        "this_installation": citation.this_installation,
        "differences": "; ".join(differences),
    }


def _cover(analysis: Analysis, tool_validation: Citation | None = None) -> dict[str, Any]:
    p = analysis.provenance
    meta = analysis.study.meta
    versions = [
        ("fmea-steering", p.get("tool_version", "")),
        ("Python", p.get("python", "")),
        ("severity plugin", p.get("severity_plugin", "")),
    ]
    for dist in ("jinja2", "matplotlib", "pandas", "networkx"):
        v = _version(dist)
        versions.append((dist, v or "not installed"))
    current = analysis.study.current_revision
    return {
        "title": analysis.study.name,
        "study_id": p.get("study_id", ""),
        "document_id": meta.get("document_id", ""),
        "revision": p.get("revision", ""),
        "revision_date": (current.date if current is not None else "") or meta.get("date", ""),
        "revisions": [
            {"id": r.id, "date": r.date, "author": r.author, "description": r.description, "changes": r.changes}
            for r in analysis.study.revisions
        ],
        "date": meta.get("date", ""),
        "author": meta.get("author", ""),
        "approver": meta.get("approver", ""),
        "system": meta.get("system", ""),
        "source": meta.get("source", ""),
        "generated": p.get("generated", ""),
        "input_hash": p.get("input_hash", ""),
        "severity_source": p.get("severity_source", ""),
        "versions": [{"name": n, "version": v} for n, v in versions],
        "footer": css_text(
            f"{meta.get('document_id') or p.get('study_id', '')} rev. {p.get('revision', '')} - input "
            f"{str(p.get('input_hash', ''))[:12]}"
        ),
        "defaults_from": list(p.get("defaults_from_bundled_study", [])),
        "not_assessed": list(analysis.not_assessed),
        "tool_validation": _tool_validation(tool_validation),
        "signatures": [
            {"role": "Prepared by", "name": (current.author if current is not None else "") or meta.get("author", "")},
            {"role": "Checked by", "name": meta.get("checker", "")},
            {"role": "Approved by", "name": meta.get("approver", "")},
        ],
    }


def _system(analysis: Analysis) -> dict[str, Any]:

    study, g = analysis.study, analysis.graph
    schemes = []
    for sid in S.schemes(g, with_actuators=False):
        d = g.nodes[S.scheme_id(sid)]
        chans = S.channels(g, sid)
        schemes.append(
            {
                "id": sid,
                "label": d["label"],
                "column": d["column"] or "—",
                "row": str(d["row"]) if d["row"] else "—",
                "layout": g.nodes[f"layout:{d['layout']}"]["label"],
                "backup": d["backup"]
                + (f", {d['needed']} of {len(chans)} needed" if d["backup"] == "redundant" and d["needed"] > 1 else ""),
                "n_actuators": str(d["n_actuators"]),
                "channels": [f"{c['technology_text']} {fmt_num(c['force_max_kN'])} kN {c['role']}" for c in chans]
                or ["none"],
                "spring": f"{fmt_num(d['parallel_spring_N_per_m'] / 1e6)} MN/m"
                if d["parallel_spring_N_per_m"]
                else "—",
                "dissimilar": "yes" if d["dissimilar"] else "no",
            }
        )
    techs = [
        {
            "id": t["technology"],
            "label": t["label"],
            "description": t["description"],
            "force": f"{fmt_num(t['force_max_kN'])} kN",
        }
        for t in S.technologies(g)
    ]
    kinds = S.group_kinds(g)
    positions = [
        {"id": p["position"], "label": p["label"], "groups": [p["groups"].get(k, "") for k in kinds]}
        for p in S.positions(g)
    ]
    layouts = [
        {
            "id": n.removeprefix("layout:"),
            "label": g.nodes[n]["label"],
            "positions": ", ".join(g.nodes[p]["position"] for p in g.successors(n)) or "none",
            "linkage": g.nodes[n]["linkage"] or "—",
        }
        for n in S.nodes_of_kind(g, "layout")
    ]
    caption = study.meta.get("scheme_caption") or "The schemes"
    return {
        "matrix": _figure(figures.scheme_matrix_svg(g), "the scheme matrix"),
        "caption": f"{caption}: plan view of each scheme's positions, drawn from the system graph.",
        "description": study.meta.get("description", "") or study.meta.get("system", ""),
        "vehicle": g.graph.get("vehicle", ""),
        "vehicle_description": g.graph.get("vehicle_description", ""),
        "schemes": schemes,
        "technologies": techs,
        "group_kinds": list(kinds),
        "positions": positions,
        "layouts": layouts,
    }


def _assumptions(analysis: Analysis) -> dict[str, Any]:

    study, g = analysis.study, analysis.graph
    techs = [t["technology"] for t in S.technologies(g)]
    subs_of = {t: {sub["subsystem"]: sub for sub in S.subsystems(g, t)} for t in techs}
    sub_ids = list(dict.fromkeys(sid for t in techs for sid in subs_of[t]))
    rates = []
    for sid in sub_ids:
        cells = []
        label = ""
        for t in techs:
            sub = subs_of[t].get(sid)
            label = label or (sub["label"] if sub else "")
            cells.append({"rate": fmt_p(sub["rate_per_h"], 2) if sub else "—", "source": sub["source"] if sub else ""})
        rates.append({"id": sid, "label": label, "cells": cells})

    mapping = []
    for fd in S.failure_cases(g):
        mapping.append(
            {
                "id": fd["failure"],
                "label": fd["label"],
                "type": fd["type"],
                "configuration": fd["configuration"],
                "targets": "all actuators" if fd["targets_all"] else ", ".join(fd["targets"]),
                "scope": fd["scope"],
                "conditions": ", ".join(fd["conditions"]),
                "effect": fd["effect"],
                "subsystems": [{"tech": t, "subs": ", ".join(subs)} for t, subs in fd["subsystems"].items()],
            }
        )

    def scale_rows(scale: Any, prob: bool) -> list[dict[str, str]]:
        out = []
        for r in scale.ranks:
            lo = "" if r.lower == -math.inf else (fmt_p(r.lower, 2) if prob else fmt_num(r.lower))
            hi = "" if r.upper == math.inf else (fmt_p(r.upper, 2) if prob else fmt_num(r.upper))
            out.append(
                {
                    "rank": str(r.rank),
                    "from": lo or "—",
                    "below": hi or "—",
                    "impact": r.impact,
                    "description": r.description,
                }
            )
        return out

    sc = study.scales
    scales = [
        {
            "name": "Occurrence",
            "quantity": sc.occurrence.quantity,
            "unit": sc.occurrence.unit,
            "source": sc.occurrence.source,
            "correction": sc.occurrence.correction,
            "rows": scale_rows(sc.occurrence, True),
            "qualitative": False,
        },
        {
            "name": "Severity",
            "quantity": sc.severity.quantity,
            "unit": sc.severity.unit,
            "source": sc.severity.source,
            "correction": sc.severity.correction,
            "rows": scale_rows(sc.severity, False),
            "qualitative": False,
        },
        {
            "name": "Detection",
            "quantity": sc.detection.quantity,
            "unit": sc.detection.unit,
            "source": sc.detection.source,
            "correction": sc.detection.correction,
            "rows": scale_rows(sc.detection, False),
            "qualitative": True,
        },
    ]
    conditions = [
        {
            "id": c["condition"],
            "short": c["short"],
            "label": c["label"],
            "speed": fmt_num(c["speed_kmh"]),
            "radius": fmt_num(c["radius_m"]) if math.isfinite(c["radius_m"]) else "tangent",
            "cant": fmt_num(c["cant_deficiency_m_per_s2"]) if math.isfinite(c["radius_m"]) else "—",
            "transition": fmt_num(c["transition_length_m"]) if c["transition_length_m"] else "—",
            "irregularity": c["irregularity"] or "—",
        }
        for c in S.conditions(g)
    ]
    lim = study.limits
    limits = {
        "y_over_q": fmt_num(lim.y_over_q),
        "alpha": fmt_num(lim.track_shift_alpha),
        "axle_load": fmt_num(lim.static_axle_load_kN),
        "track_shift": f"{lim.track_shift_kN:.1f}",
        "source": lim.source,
    }
    red = study.redundancy
    redundancy = {
        "beta_identical": fmt_num(red.beta_identical),
        "beta_dissimilar": fmt_num(red.beta_dissimilar),
        "beta_source": red.beta_source,
        "rule": red.ccf_rate_rule,
        "exposure": fmt_num(red.exposure_time_h),
        "exposure_source": red.exposure_source,
        "ccf": S.common_cause_text(g),
    }
    st = study.settings
    settings = {
        "exponent": fmt_num(st.severity_exponent),
        "detection": str(st.default_detection),
        "threshold": str(st.rpn_threshold),
        "ap_flag": ", ".join(st.ap_flag),
        "ap_source": study.action_priority.source,
    }
    unc = {"error_factor": fmt_num(study.uncertainty_error_factor), "source": study.uncertainty_source}
    return {
        "technologies": techs,
        "rates": rates,
        "mapping": mapping,
        "scales": scales,
        "conditions": conditions,
        "limits": limits,
        "redundancy": redundancy,
        "settings": settings,
        "uncertainty": unc,
    }


def _subsystem_share(a: Any) -> list[tuple[str, float]]:
    """Fussell–Vesely importance summed per sub-system (the share of the top event each kind
    of part accounts for), largest first."""
    by: dict[str, float] = defaultdict(float)
    g = a.expanded_nodes
    for eid, m in a.importance.items():
        sub = g[eid].get("subsystem", eid) if eid in g else eid
        by[str(sub)] += m.fussell_vesely
    return sorted(by.items(), key=lambda kv: -kv[1])


def _event_label(a: Any, eid: str) -> str:
    g = a.expanded_nodes
    return str(g[eid].get("label") or eid) if eid in g else eid


def short_id(node_id: str) -> str:
    """A node id without its leading ``scheme:X/`` (the table already names the scheme)."""
    head, sep, rest = node_id.partition("/")
    return rest if sep and head.startswith("scheme:") else node_id


def _tree_detail(a: Any, title: str, top: str) -> dict[str, Any]:
    """The most probable cut sets and the most important events of an analysed tree."""
    g = a.expanded_nodes
    cs_rows = []
    for cs in a.cut_sets[:MAX_CUT_SETS]:
        cs_rows.append(
            {
                "events": [{"label": _event_label(a, e), "id": short_id(e)} for e in sorted(cs)],
                "ids": " · ".join(sorted(cs)),
                "p": fmt_p(a.cut_set_probability(cs)),
                "order": str(len(cs)),
                "ccf": any(("ccf" in e) or g[e].get("ccf_group") for e in cs if e in g) or any(" [" in e for e in cs),
            }
        )
    top_imp = sorted(a.importance.items(), key=lambda kv: -kv[1].fussell_vesely)[:MAX_IMPORTANCE]
    return {
        "title": title,
        "top_event": top,
        "n_cut_sets": str(a.cut_set_count),
        "cut_sets": cs_rows,
        "more_cut_sets": str(max(a.cut_set_count - len(cs_rows), 0)),
        "importance": [
            {
                "label": _event_label(a, e),
                "id": short_id(e),
                "birnbaum": fmt_p(m.birnbaum),
                "fv": fmt_pct(m.fussell_vesely),
                "raw": fmt_num(m.raw),
                "rrw": fmt_num(m.rrw),
                "ccf": bool(g[e].get("ccf_group")) if e in g else " [" in e,
            }
            for e, m in top_imp
        ],
    }


def _occurrence(analysis: Analysis) -> dict[str, Any]:

    study = analysis.study
    cases = S.failure_cases(analysis.graph)
    failures = [f["failure"] for f in cases]
    by = {(c.scheme, c.failure): c for c in analysis.occurrence}
    schemes = list(dict.fromkeys(c.scheme for c in analysis.occurrence))
    table = []
    for s in schemes:
        table.append(
            {
                "scheme": s,
                "cells": [
                    {"rank": str(by[(s, f)].occurrence), "p": fmt_p(by[(s, f)].probability_per_h)}
                    if (s, f) in by
                    else {"rank": "—", "p": ""}
                    for f in failures
                ],
            }
        )
    trees = []
    for c in analysis.occurrence:
        # the cells of an analysis carry their analysed tree (fmea.occurrence.cells.occurrence_results)
        a = cast("TreeAnalysis", c.analysis)
        shares = _subsystem_share(a)
        orders = sorted({len(cs) for cs in a.cut_sets})
        trees.append(
            {
                "scheme": c.scheme,
                "failure": c.failure,
                "top_event": c.top_event,
                "events": str(len(a.tree.basic_events)),
                "cut_sets": str(c.cut_sets),
                "orders": ", ".join(str(o) for o in orders) + ("" if a.cut_sets_complete else " …"),
                "p": fmt_p(c.probability_per_h),
                "rare": fmt_p(c.rare_event_per_h),
                "rank": str(c.occurrence),
                "n_counted": str(c.n_counted) if c.model == "generated" else "—",
                "model": "system graph" if c.model == "generated" else f"own tree {c.model}",
                "shares": ", ".join(f"{sub} {fmt_pct(v, 0)}" for sub, v in shares[:3]),
            }
        )
    hazards = []
    for h in analysis.hazards:
        what = S.loss_of_function_text(h.needed, h.channels)
        detail = _tree_detail(h.analysis, f"{h.scheme}: {what}", h.top_event)
        hazards.append(
            {
                **detail,
                "scheme": h.scheme,
                "channels": "dissimilar" if h.dissimilar else "identical",
                "what": what,
                "beta": fmt_num(h.beta),
                "exposure": fmt_num(h.exposure_time_h),
                "frequency": fmt_p(h.frequency_per_h),
                "without_ccf": fmt_p(h.without_ccf_per_h),
                "ccf": fmt_p(h.ccf_per_h),
                "ccf_share": fmt_pct(h.ccf_share),
                "rank": str(h.occurrence),
                "model": "system graph" if h.model == "generated" else f"own tree {h.model}",
            }
        )
    own = []
    for t in analysis.trees:
        detail = _tree_detail(t.analysis, f"{t.id}: {t.label}", str(t.tree.top))
        own.append(
            {
                **detail,
                "id": t.id,
                "label": t.label,
                "p": fmt_p(t.probability),
                "rare": fmt_p(t.rare_event),
                "frequency": fmt_p(t.frequency_per_h),
                "rank": str(t.occurrence),
                "models": ", ".join(
                    short_id(m).replace("failure:", "").replace("/", " / ") if m.startswith("scheme:") else m
                    for m in t.models
                )
                or "— (evaluated beside the generated trees)",
            }
        )
    return {
        "failures": failures,
        "failure_labels": [f["label"] for f in cases],
        "table": table,
        "chart": _figure(
            figures.occurrence_chart_svg(analysis.occurrence, study.scales.occurrence, failures),
            "the probability chart",
        ),
        "trees": trees,
        "hazards": hazards,
        "own_trees": own,
        "hazard_chart": _figure(figures.hazard_chart_svg(analysis.hazards), "the loss-of-function chart")
        if analysis.hazards
        else {"svg": None, "note": ""},
        "stability": _rank_stability(analysis),
        "targets": _targets(analysis),
    }


def _targets(analysis: Analysis) -> list[dict[str, Any]]:
    """Each scheme against each tolerable hazard rate: rate, target, margin, verdict, and the
    probability that it is met under the failure-rate uncertainty when a Monte Carlo ran."""
    return [
        {
            "scheme": v.scheme,
            "hazard": v.hazard,
            "label": v.label,
            "rate": fmt_p(v.rate_per_h, digits_apart(v.rate_per_h, v.tolerable_per_h)),
            "tolerable": fmt_p(v.tolerable_per_h, digits_apart(v.rate_per_h, v.tolerable_per_h)),
            "target": sil_text(v.sil),
            "achieved": sil_text(v.achieved_sil, "below SIL 1"),
            "margin": f"{v.margin:.3g}×",
            "met": v.met,
            "p_met": "—" if v.p_met is None else fmt_pct(v.p_met),
            "source": v.source,
        }
        for v in analysis.targets
    ]


#: How to get the rank-stability table when the analysis ran without samples.
STABILITY_HINT = (
    "Rank stability was not computed: run the Monte Carlo over the failure rates with "
    "`fmea run --samples 10000` (add `--seed N` to repeat a draw) to get, for every occurrence cell, "
    "the probability that its rank differs from the nominal one."
)


def _rank_stability(analysis: Analysis) -> dict[str, Any]:
    """The rank-stability table of the Monte Carlo over failure rates (when it ran): per
    scheme × failure case the nominal O, P(O differs / higher / lower), the 5/50/95 %
    probability per hour, and the RPN 5–95 % range of each assessed row."""
    unc = analysis.uncertainty
    if unc is None:
        return {"available": False, "hint": STABILITY_HINT, "rows": []}
    ws = analysis.worksheet
    short = _condition_shorts(analysis)
    assessed = ws[ws["assessed"]]
    rows = []
    for (scheme, failure), cell in unc.cells.items():
        ranges = []
        sel = assessed[(assessed["scheme"] == scheme) & (assessed["failure"] == failure)]
        for r in sel.itertuples(index=False):
            spread = analysis.rpn_spread[(r.scheme, r.failure, r.condition)]
            ranges.append(
                {
                    "condition": short.get(r.condition, r.condition),
                    "row_id": r.row_id,
                    "nominal": fmt_num(spread["nominal"]),
                    "range": f"{fmt_num(spread['p05'])}–{fmt_num(spread['p95'])}",
                }
            )
        bg, fg = probability_colour(cell.p_rank_differs)
        rows.append(
            {
                "scheme": scheme,
                "failure": failure,
                "nominal": str(cell.nominal_rank),
                "p_differs": fmt_pct(cell.p_rank_differs),
                "p_higher": fmt_pct(cell.p_rank_higher),
                "p_lower": fmt_pct(cell.p_rank_lower),
                "p05": fmt_p(cell.p05),
                "p50": fmt_p(cell.p50),
                "p95": fmt_p(cell.p95),
                "nominal_p": fmt_p(cell.nominal_probability_per_h),
                "ranks": ", ".join(
                    f"{rank}: {fmt_pct(n / cell.samples)}" for rank, n in sorted(cell.rank_counts.items())
                ),
                "rpn": ranges,
                "bg": bg,
                "fg": fg,
            }
        )
    own = sorted({f"{t}/{sub} {fmt_num(ef)}" for (t, sub), ef in analysis.study.error_factors.items()})
    return {
        "available": True,
        "hint": "",
        "rows": rows,
        "samples": str(unc.samples),
        "seed": str(unc.seed),
        "error_factor": fmt_num(unc.default_error_factor),
        "own_error_factors": ", ".join(own),
        "error_factor_source": analysis.study.uncertainty_source,
        "legend": [
            {"p": fmt_pct(p, 0), "bg": probability_colour(p)[0], "fg": probability_colour(p)[1]}
            for p in (0.0, 0.05, 0.1, 0.2, 0.3, P_DIFFERS_RED)
        ],
    }


def _severity_spread(analysis: Analysis) -> dict[str, Any]:
    """The EN 14363 spread of each assessed case over its records (estimate = mean + k·s),
    or, with one record per case, the statement that the paper's single-run practice holds."""
    from fmea.severity import indicators as I
    from fmea.severity.en14363 import MIN_RECORDS

    records = int(analysis.provenance.get("records", 1) or 1)
    rows = []
    for (scheme, failure, condition), sev in analysis.severity.items():
        if sev is None:
            continue
        for name, est in sev.spread.items():
            rows.append(
                {
                    "scheme": scheme,
                    "failure": failure,
                    "condition": condition,
                    "indicator": I.label_of(name, analysis.indicators),
                    "estimate": fmt_num(est.estimate, 4),
                    "mean": fmt_num(est.mean, 4),
                    "k": fmt_num(est.k, 4),
                    "s": fmt_num(est.std, 4),
                    "min": fmt_num(est.minimum, 4),
                    "max": fmt_num(est.maximum, 4),
                    "records": str(est.records),
                    "decisive": name == sev.decisive,
                }
            )
    few = 1 < records < MIN_RECORDS
    return {
        "records": str(records),
        "last_seed": str(records - 1),
        "single": records <= 1,
        "rows": rows,
        "min_records": str(MIN_RECORDS),
        "few": few,
    }


def _columns(ws: pd.DataFrame) -> list[tuple[str, str]]:
    """(failure, condition) pairs of the worksheet, in worksheet order."""
    return list(dict.fromkeys(zip(ws["failure"], ws["condition"])))


def _column_heads(analysis: Analysis, cols: Sequence[tuple[str, str]]) -> dict[str, list[dict[str, Any]]]:
    """Two header rows for a (failure, condition) matrix: failure cases spanning their conditions."""
    short = _condition_shorts(analysis)
    groups: list[dict[str, Any]] = []
    for f, _ in cols:
        if groups and groups[-1]["failure"] == f:
            groups[-1]["span"] += 1
        else:
            groups.append({"failure": f, "span": 1})
    return {"groups": groups, "conds": [{"condition": short.get(c, c), "title": f"{f} / {c}"} for f, c in cols]}


def _matrix(analysis: Analysis, column: str) -> list[dict[str, Any]]:
    """Schemes × (failure, condition) of one worksheet column, each cell with its row id."""
    ws = analysis.worksheet
    cols = _columns(ws)
    threshold = analysis.study.settings.rpn_threshold
    index = {(r.scheme, r.failure, r.condition): r for r in ws.itertuples(index=False)}
    rows = []
    for s in dict.fromkeys(ws["scheme"]):
        cells = []
        for f, c in cols:
            r = index.get((s, f, c))
            value = _clean(getattr(r, column)) if r is not None else None
            cell = {
                "value": fmt_num(value) if value not in (None, "") else "—",
                "row_id": r.row_id if r is not None else "",
                "ap": (r.ap or "") if r is not None else "",
                "flagged": bool(r.flagged) if r is not None else False,
            }
            if column == "rpn":
                cell["bg"], cell["fg"] = heat_colour(value, threshold)
                cell["over"] = value is not None and value >= threshold
            cells.append(cell)
        rows.append({"scheme": s, "cells": cells})
    return rows


def _eq13(analysis: Analysis) -> list[dict[str, Any]]:
    """The severity matrices of the method's Eq. 13 (schemes laid out as in the scheme matrix) for
    every failure case and condition with per-indicator ranks."""
    from fmea.severity import indicators as I
    from fmea.worksheet import severity_matrix

    ws = analysis.worksheet
    ranked = I.ranked(analysis.indicators)
    out = []
    for f, c in _columns(ws):
        sel = ws[(ws["failure"] == f) & (ws["condition"] == c)]
        if all(sel[i.rank_column].isna().all() for i in ranked):
            continue
        mats = []
        # the study-limited indicators always (their matrices are the method's), the others
        # where the source ranked them
        per = [
            (i.rank_column, i.rank_title)
            for i in ranked
            if i.limit_from == "study" or not sel[i.rank_column].isna().all()
        ]
        count = {2: "two", 3: "three", 4: "four"}.get(len(per), str(len(per)))
        for column, title in (*per, ("severity", f"S overall (higher of the {count})")):
            m = severity_matrix(ws, f, c, analysis.graph, column)
            if m.empty:
                continue
            mats.append(
                {
                    "title": title,
                    "columns": [str(x) for x in m.columns],
                    "rows": [{"row": str(i), "cells": [fmt_num(_clean(v)) for v in m.loc[i]]} for i in m.index],
                }
            )
        if mats:
            out.append({"failure": f, "condition": c, "matrices": mats})
    return out


def _severity(analysis: Analysis) -> dict[str, Any]:
    from fmea.severity import indicators as I

    ws = analysis.worksheet
    cols = _columns(ws)
    basis = []
    recorded = 0
    for key, sev in analysis.severity.items():
        if sev is None:
            continue
        if sev.recorded:
            recorded += 1
        for ind in sev.indicators:
            if ind.factor is None:
                continue
            basis.append(
                {
                    "scheme": key[0],
                    "failure": key[1],
                    "condition": key[2],
                    "indicator": I.label_of(ind.indicator, analysis.indicators),
                    "x": fmt_num(ind.value),
                    "fn": fmt_num(ind.reference),
                    "fl": fmt_num(ind.limit),
                    "s": f"{ind.factor:.3f}",
                    "rank": str(ind.rank),
                    "decisive": ind.indicator == sev.decisive,
                }
            )
    limits = I.study_limits(analysis.study.limits, analysis.indicators)
    # the decisive runs are the analysis's choice (fmea.analysis.decisive_runs): this only draws them
    by_key = {(r.scheme, r.failure, r.condition): r for r in ws.itertuples(index=False)}
    run_figures = []
    for i, d in enumerate(analysis.time_histories):
        r, faulty, reference = by_key[d.key], d.faulty, d.reference
        title = f"{r.scheme} — {r.failure_mode} — {r.condition_label} (S = {r.severity})"
        svg = figures.time_series_svg(faulty, reference, limits, title, f"fig-run-{i}")
        run_figures.append(
            {"title": title, "row_id": r.row_id, "basis": r.severity_basis, "figure": _figure(svg, "this time history")}
        )
    return {
        "source": analysis.source.label,
        "stability": _stability(analysis),
        "sweep": _sweep(analysis),
        "heads": _column_heads(analysis, cols),
        "matrix": _matrix(analysis, "severity"),
        "basis": basis,
        "recorded": recorded,
        "assessed": sum(1 for v in analysis.severity.values() if v is not None),
        "eq13": _eq13(analysis),
        "spread": _severity_spread(analysis),
        "runs": run_figures,
        "limits": {"y_over_q": fmt_num(limits["y_over_q"]), "track_shift": f"{limits['track_shift_force_kN']:.1f}"},
    }


def _stability(analysis: Analysis) -> dict[str, Any]:
    """Running stability (EN 14363) as the severity ranked it: whether the source reports it,
    the limits the runs gave, and the rows over the limit with their flag."""
    from fmea.severity.factor import STABILITY_INDICATOR

    limits = sorted(
        {
            ind.limit
            for sev in analysis.severity.values()
            if sev
            for ind in sev.indicators
            if ind.indicator == STABILITY_INDICATOR and ind.limit is not None
        }
    )
    unstable = []
    for (scheme, failure, condition), sev in analysis.severity.items():
        for flag in sev.flags if sev else ():
            if flag.startswith("unstable") or flag.startswith("fault-free reference over"):
                unstable.append(
                    {
                        "scheme": scheme,
                        "failure": failure,
                        "condition": condition,
                        "flag": flag,
                        "row_id": f"scheme:{scheme}/failure:{failure}/condition:{condition}",
                    }
                )
    return {"ranked": bool(limits), "limits": ", ".join(fmt_num(v) for v in limits), "unstable": unstable}


#: How to get the detection-delay sweep when the analysis ran without one.
SWEEP_HINT = (
    "The stand-by takes over at once here, as the method assumes. To see how the redundant schemes' "
    "severities grow while the failure is being detected, run `fmea run --detection-delay "
    "0,0.05,0.1,0.2,0.5,1` (or `fmea sweep`)."
)


def _sweep(analysis: Analysis) -> dict[str, Any]:
    """The detection-delay sweep (when it ran): S per case at each delay, the longest delay that
    keeps each case's rank, and the figure (one panel per failure case and condition)."""
    sweep = analysis.sweep
    has_redundant = (
        any(
            analysis.graph.nodes[n].get("backup") == "redundant"
            for n in analysis.graph
            if analysis.graph.nodes[n].get("kind") == "scheme"
        )
        if analysis.graph is not None
        else False
    )
    if sweep is None:
        return {"available": False, "hint": SWEEP_HINT if has_redundant else "", "rows": []}
    short = _condition_shorts(analysis)
    delays = sorted({p.delay_s for c in sweep.cases for p in c.points})
    rows: list[dict[str, Any]] = []
    panels: dict[tuple[str, str], dict[str, Any]] = {}
    for c in sweep.cases:
        at = {p.delay_s: p for p in c.points}
        base = c.baseline_rank
        cells = []
        for d in delays:
            p = at.get(d)
            cells.append(
                {
                    "value": "" if p is None else fmt_num(p.rank) if p.rank is not None else "—",
                    "baseline": d == c.baseline_delay_s,
                    "raised": p is not None and p.rank is not None and base is not None and p.rank > base,
                }
            )
        longest = c.longest_delay_keeping_rank_s
        first = c.first_rank_change
        rows.append(
            {
                "scheme": c.scheme,
                "failure": c.failure,
                "condition": short.get(c.condition, c.condition),
                "cells": cells,
                "baseline": fmt_num(c.baseline_delay_s),
                "longest": "—" if longest is None else (f"≥ {longest:g}" if c.kept_throughout else f"{longest:g}"),
                "first": "" if first is None else f"S = {first.rank} at {first.delay_s:g} s",
            }
        )
        panel = panels.setdefault(
            (c.failure, c.condition), {"title": f"{c.failure}, {short.get(c.condition, c.condition)}", "lines": []}
        )
        panel["lines"].append(
            {
                "scheme": c.scheme,
                "delays_s": [p.delay_s for p in c.points],
                "ranks": [p.rank for p in c.points],
                "raised": [p.rank is not None and base is not None and p.rank > base for p in c.points],
            }
        )
    max_rank = max((r.rank for r in analysis.study.scales.severity.ranks), default=10)
    svg = figures.detection_delay_svg(list(panels.values()), max_rank)
    return {
        "available": True,
        "hint": "",
        "delays": [f"{d:g}" for d in delays],
        "rows": rows,
        "records": str(sweep.records),
        "figure": _figure(svg, "the detection-delay figure"),
        "kept": str(sum(1 for c in sweep.cases if c.kept_throughout)),
        "cases": str(len(sweep.cases)),
        "longest": f"{max(sweep.delays_s):g}",
    }


def _risk(analysis: Analysis) -> dict[str, Any]:
    ws = analysis.worksheet
    st = analysis.study.settings
    cols = _columns(ws)
    ap_rows = _matrix(analysis, "ap")
    over = ws[ws["assessed"] & ((ws["rpn"].fillna(0) >= st.rpn_threshold) | ws["ap"].isin(list(st.ap_flag)))]
    ranking = []
    for _, r in analysis.ranking.iterrows():
        ranking.append(
            {
                "rank": fmt_num(_clean(r["rank"])),
                "scheme": r["scheme"],
                "item": r["item"],
                "total": fmt_num(_clean(r["total_rpn"])),
                "max": fmt_num(_clean(r["max_rpn"])),
                "assessed": f"{r['assessed_rows']}/{r['rows']}",
                "flagged": str(r["flagged"]),
                "targets": r["targets_met"],
            }
        )
    actions = []
    for r in ws.itertuples(index=False):
        has_action = bool(str(r.recommended_action).strip())
        closed = str(r.status).strip().lower() in CLOSED
        if (has_action and not closed) or (r.flagged and not has_action):
            rated = _clean(r.rpn_after) is not None
            actions.append(
                {
                    "row_id": r.row_id,
                    "scheme": r.scheme,
                    "failure": r.failure,
                    "condition": r.condition,
                    "rpn": fmt_num(_clean(r.rpn)),
                    "ap": r.ap or "—",
                    "rpn_after": fmt_num(_clean(r.rpn_after)) if rated else "—",
                    "ap_after": r.ap_after or "—",
                    "rated": rated,
                    "action": r.recommended_action if has_action else "none recorded — action required",
                    "taken": text(r.action_taken),
                    "done": text(r.completion_date),
                    "missing": not has_action,
                    "responsibility": r.responsibility or "—",
                    "target": text(r.target_date) or "—",
                    "status": r.status or "open",
                    "flags": r.flags,
                }
            )
    counts = analysis.ap_counts
    return {
        "threshold": str(st.rpn_threshold),
        "ap_flag": ", ".join(st.ap_flag),
        "heads": _column_heads(analysis, cols),
        "rpn": _matrix(analysis, "rpn"),
        "ap": ap_rows,
        "ap_counts": [{"level": k, "count": str(before), "after": str(after)} for k, (before, after) in counts.items()],
        "rated_after": str(int(ws["rpn_after"].notna().sum())),
        "over": [
            {
                "row_id": r.row_id,
                "scheme": r.scheme,
                "failure": r.failure,
                "condition": r.condition,
                "s": fmt_num(_clean(r.severity)),
                "o": fmt_num(_clean(r.occurrence)),
                "d": fmt_num(_clean(r.detection)),
                "rpn": fmt_num(_clean(r.rpn)),
                "ap": r.ap,
                "flags": r.flags,
            }
            for r in over.itertuples(index=False)
        ],
        "ranking": ranking,
        "actions": actions,
        "legend": [
            {"rpn": str(v), "bg": heat_colour(v, st.rpn_threshold)[0], "fg": heat_colour(v, st.rpn_threshold)[1]}
            for v in sorted({1, 2, 4, 8, 16, 32, 64, st.rpn_threshold})
        ],
        "assessed": str(int(ws["assessed"].sum())),
        "rows": str(len(ws)),
    }


def _validation(analysis: Analysis) -> dict[str, Any] | None:
    """The toolkit's results against the reference results the study ships
    (``reference-results.toml``): occurrence ranks and probabilities, RPNs and severity ranks,
    cell by cell. ``None`` for a study without reference results."""
    ref = analysis.study.reference
    if not ref:
        return None
    ws = analysis.worksheet
    occ = {(c.scheme, c.failure): c for c in analysis.occurrence}
    rows = {(r.scheme, r.failure, r.condition): r for r in ws.itertuples(index=False)}
    label = ref.get("label") or "the reference"

    def item(where: str, ours: Any, theirs: Any) -> dict[str, Any]:
        return {
            "where": where,
            "ours": fmt_num(ours) if ours is not None else "—",
            "paper": fmt_num(theirs),
            "ok": ours is not None and ours == theirs,
        }

    groups: list[dict[str, Any]] = []
    occ_items = []
    prob_items: list[dict[str, Any]] = []
    for r in ref.get("occurrence", []):
        c = occ.get((r["scheme"], r["failure"]))
        occ_items.append(item(f"{r['scheme']} / {r['failure']}", c.occurrence if c else None, r["rank"]))
        if r.get("probability_per_h") is not None:
            p = c.probability_per_h if c else None
            rel = (
                abs(p - r["probability_per_h"]) / r["probability_per_h"]
                if p is not None and r["probability_per_h"]
                else None
            )
            prob_items.append(
                {
                    "where": f"{r['scheme']} / {r['failure']}",
                    "ours": fmt_p(p),
                    "paper": fmt_p(r["probability_per_h"]),
                    "rel": fmt_pct(rel, 2) if rel is not None else "—",
                    "ok": rel is not None and rel <= ref["relative_tolerance"],
                }
            )
    if occ_items:
        groups.append({"title": "Occurrence ranks", "items": occ_items})
    rpn_items = []
    for r in ref.get("rpn", []):
        row = rows.get((r["scheme"], r["failure"], r["condition"]))
        rpn_items.append(
            item(f"{r['scheme']} / {r['failure']} / {r['condition']}", _clean(row.rpn) if row else None, r["rpn"])
        )
    if rpn_items:
        groups.append({"title": "RPN", "items": rpn_items})
    sev_items = []
    for r in ref.get("severity", []):
        row = rows.get((r["scheme"], r["failure"], r["condition"]))
        column = "severity" if r["indicator"] == "overall" else f"severity_{r['indicator']}"
        ours = _clean(getattr(row, column, None)) if row is not None and hasattr(row, column) else None
        sev_items.append(item(f"{r['scheme']} / {r['failure']} / {r['condition']} / {r['indicator']}", ours, r["rank"]))
    if sev_items:
        groups.append({"title": "Severity ranks", "items": sev_items})

    # beside a trivial baseline (S = 1 in every cell, so RPN = O x D), over all cells and over
    # the cells of the schemes without stand-by (a stand-by that takes over at once makes the
    # faulty run the fault-free one, so those cells are S = 1 by construction)
    def standby(scheme: str) -> bool:
        return analysis.graph.nodes.get(f"scheme:{scheme}", {}).get("backup") == "redundant"

    sev_baseline = []
    for title, items, refs, trivial in (
        (
            "RPN",
            rpn_items,
            ref.get("rpn", []),
            lambda r, row: row is not None and _clean(row.occurrence) * _clean(row.detection) == r["rpn"],
        ),
        ("Severity ranks", sev_items, ref.get("severity", []), lambda r, row: r["rank"] == 1),
    ):
        for cells, keep in (("all", lambda r: True), ("without stand-by", lambda r: not standby(r["scheme"]))):
            pairs = [(i, r) for i, r in zip(items, refs) if keep(r)]
            if pairs:
                sev_baseline.append(
                    {
                        "title": title,
                        "cells": cells,
                        "total": str(len(pairs)),
                        "match": str(sum(i["ok"] for i, _ in pairs)),
                        "baseline": str(
                            sum(
                                bool(trivial(r, rows.get((r["scheme"], r["failure"], r["condition"]))))
                                for _, r in pairs
                            )
                        ),
                    }
                )
    for grp in groups:
        grp["match"] = str(sum(i["ok"] for i in grp["items"]))
        grp["total"] = str(len(grp["items"]))
        grp["all"] = grp["match"] == grp["total"]
        grp["differs"] = [i for i in grp["items"] if not i["ok"]]
    recorded = sum(1 for v in analysis.severity.values() if v is not None and v.recorded)
    return {
        "source": ref["source"],
        "label": label,
        "groups": groups,
        "probabilities": {
            "rows": prob_items,
            "tolerance": fmt_pct(ref["relative_tolerance"], 1),
            "match": str(sum(p["ok"] for p in prob_items)),
            "total": str(len(prob_items)),
        },
        "severity_label": analysis.source.label,
        "severity_baseline": sev_baseline,
        "severity_recorded": recorded > 0,
    }


def _worksheet(analysis: Analysis) -> dict[str, Any]:
    """The FMEA form: one line per worksheet row in the standard column order. The item's
    function is written on the first line of each item; the condition by its short name (a
    legend gives the labels); flags below the status of a flagged row."""

    ws = analysis.worksheet
    study = analysis.study
    threshold = study.settings.rpn_threshold
    conditions = {c["condition"]: (c["short"] or c["condition"]) for c in S.conditions(analysis.graph)}
    rows, last_scheme = [], None
    for number, rec in enumerate(ws.to_dict(orient="records"), start=1):
        rpn = _clean(rec["rpn"])
        bg, fg = heat_colour(None if rpn is None else int(rpn), threshold)
        target = text(rec["target_date"])
        rpn_after = _clean(rec["rpn_after"])
        after_bg, after_fg = heat_colour(None if rpn_after is None else int(rpn_after), threshold)
        ranks_after = [text(rec[c]) or "–" for c in ("severity_after", "occurrence_after", "detection_after")]
        rows.append(
            {
                "number": str(number),
                "row_id": rec["row_id"],
                "flagged": bool(rec["flagged"]),
                "scheme": rec["scheme"],
                "item": text(rec["item"]),
                "function": text(rec["function"]) if rec["scheme"] != last_scheme else "",
                "failure_mode": text(rec["failure_mode"]) or rec["failure"],
                "condition": conditions.get(rec["condition"], rec["condition"]),
                "effect": text(rec["effect"]),
                "cause": text(rec["cause"]),
                "severity": text(rec["severity"]) or "—",
                "occurrence": text(rec["occurrence"]) or "—",
                "detection_control": text(rec["detection_control"]),
                "detection": text(rec["detection"]) or "—",
                "prevention_control": text(rec["prevention_control"]),
                "action_taken": text(rec["action_taken"]),
                "completion_date": text(rec["completion_date"]),
                "after": "·".join(ranks_after) if any(x != "–" for x in ranks_after) else "",
                "rpn_after": text(rpn_after),
                "ap_after": text(rec["ap_after"]),
                "after_bg": after_bg,
                "after_fg": after_fg,
                "rpn": text(rpn) or "—",
                "rpn_bg": bg,
                "rpn_fg": fg,
                "ap": text(rec["ap"]) or "—",
                "recommended_action": text(rec["recommended_action"]),
                "responsibility": text(rec["responsibility"]),
                "target_date": target,
                "status": text(rec["status"]),
                "flags": text(rec["flags"]),
            }
        )
        last_scheme = rec["scheme"]
    return {
        "columns": [{"name": n, "head": h, "width": f"{w}%"} for n, h, w in FORM_COLUMNS],
        "rows": rows,
        "conditions": [
            {"short": conditions[c["condition"]], "label": c["label"]} for c in S.conditions(analysis.graph)
        ],
        "all_columns": list(analysis.columns),
        "threshold": str(threshold),
    }


def _hazard_log(analysis: Analysis) -> dict[str, Any] | None:
    """The hazard log: each hazard's entry, its verdict per scheme, the risk matrix with every
    hazard × scheme placed in its cell, and the apportionment of the tolerable rates."""
    study = analysis.study
    if not analysis.hazard_log:
        return None
    rm = study.risk_matrix
    entries = []
    for h in study.hazard_log.values():
        entries.append(
            {
                "id": h.id,
                "title": h.title,
                "description": h.description,
                "severity": rm.level(h.severity).label if rm is not None and h.severity else "—",
                "causes": ", ".join(h.causes),
                "schemes": "all" if h.schemes is None else ", ".join(h.schemes),
                "target": (f"{fmt_p(h.tolerable_per_h)}/h" if h.tolerable_per_h is not None else sil_text(h.sil, "—")),
                "target_source": h.target_source,
                "mitigations": list(h.mitigations),
                "rows": list(h.mitigation_rows),
                "owner": h.owner or "—",
                "status": h.status,
                "verification": h.verification,
                "assumption": h.assumption,
                "from_targets": h.origin == "targets",
            }
        )
    colours = {c.id: c.colour for c in rm.classes} if rm is not None else {}
    rows = []
    not_applicable: dict[str, list[str]] = {}
    for a in analysis.hazard_log:
        if not a.causes:
            not_applicable.setdefault(a.hazard.id, []).append(a.scheme)
            continue
        cls = a.risk_class
        by_case: dict[str, list[str]] = {}
        for rid in a.cause_rows:  # scheme:S/failure:F/condition:C -> F: C, C
            _, failure, condition = (part.split(":", 1)[-1] for part in rid.split("/"))
            by_case.setdefault(failure, []).append(condition)
        n = digits_apart(a.frequency_per_h, a.tolerable_per_h)  # within 1 % of its target: digits to tell them apart
        rows.append(
            {
                "hazard": a.hazard.id,
                "scheme": a.scheme,
                "frequency": fmt_p(a.frequency_per_h, n),
                "category": a.category.label if a.category else "—",
                "class": cls.label if cls else "—",
                "bg": colours.get(cls.id, "") if cls else "",
                "target": fmt_p(a.tolerable_per_h, n) if a.tolerable_per_h is not None else "—",
                "verdict": a.verdict,
                "margin": f"{a.margin:.3g}×" if a.margin is not None and math.isfinite(a.margin) else "—",
                "p_met": "—" if a.p_met is None else fmt_pct(a.p_met),
                "rows": [f"{f}: {', '.join(c)}" for f, c in by_case.items()],
                "evidence": [short_id(t) for t in a.trees],
                "files": list(a.mef_files),
                "runs": list(a.runs),
                "basis": a.frequency_basis,
            }
        )
    matrix: dict[str, Any] | None = None
    if rm is not None:
        placed: dict[tuple[str, str], dict[str, list[str]]] = {}
        for a in analysis.hazard_log:
            if a.category is None or a.hazard.severity is None or not a.causes:
                continue
            placed.setdefault((a.category.id, a.hazard.severity), {}).setdefault(a.hazard.id, []).append(a.scheme)
        matrix = {
            "levels": [{"id": lv.id, "label": lv.label, "description": lv.description} for lv in rm.levels],
            "rows": [],
            "source": rm.source,
            "classes": [{"label": c.label, "requirement": c.requirement, "bg": c.colour} for c in rm.classes],
        }
        for cat in reversed(rm.categories):
            bounds = (
                f"≥ {fmt_p(cat.lower_per_h)}"
                if math.isinf(cat.upper_per_h)
                else f"< {fmt_p(cat.upper_per_h)}"
                if cat.lower_per_h == 0
                else f"{fmt_p(cat.lower_per_h)} – {fmt_p(cat.upper_per_h)}"
            )
            cells = []
            for lv in rm.levels:
                cls = rm.risk_class(cat.id, lv.id)
                here = placed.get((cat.id, lv.id), {})
                cells.append(
                    {
                        "class": cls.label,
                        "bg": cls.colour,
                        "hazards": [f"{hid}: {', '.join(schemes)}" for hid, schemes in here.items()],
                    }
                )
            matrix["rows"].append({"label": cat.label, "bounds": f"{bounds} /h", "cells": cells})
    apportionment = []
    for ap in analysis.apportionment:
        apportionment.append(
            {
                "hazard": ap.hazard,
                "scheme": ap.scheme,
                "target": fmt_p(ap.tolerable_per_h),
                "check": fmt_p(ap.frequency_at_tffr_per_h) if ap.frequency_at_tffr_per_h is not None else "—",
                "note": ap.note,
                "allocations": [
                    {
                        "subsystem": x.subsystem,
                        "rate": fmt_p(x.rate_per_h),
                        "tffr": fmt_p(x.tffr_per_h),
                        "sil": x.sil_required,
                        "margin": f"{x.margin:.3g}×",
                    }
                    for x in ap.allocations
                ],
            }
        )
    method = analysis.apportionment[0].method if analysis.apportionment else study.apportionment_method
    return {
        "entries": entries,
        "rows": rows,
        "matrix": matrix,
        "apportionment": apportionment,
        "method": method,
        "exposure": fmt_num(study.redundancy.exposure_time_h),
        "not_applicable": [{"hazard": h, "schemes": ", ".join(v)} for h, v in not_applicable.items()],
        "sampled": any(a.p_met is not None for a in analysis.hazard_log),
    }


def build_context(
    analysis: Analysis, tool_validation: Citation | None = None, draw_trees: str = "hazards"
) -> dict[str, Any]:
    """The report's whole context (plain data; figures as safe SVG markup); the cover cites
    ``tool_validation``, the validation record given with ``--validation DIR``; ``draw_trees``:
    which fault trees are drawn (:data:`fmea.report.drawings.DRAW_TREES`)."""
    from fmea.report.drawings import tree_drawings

    return {
        "cover": _cover(analysis, tool_validation),
        "system": _system(analysis),
        "assumptions": _assumptions(analysis),
        "occurrence": _occurrence(analysis),
        "severity": _severity(analysis),
        "risk": _risk(analysis),
        "validation": _validation(analysis),
        "hazards": _hazard_log(analysis),
        "worksheet": _worksheet(analysis),
        "drawings": tree_drawings(analysis, draw_trees),
        "figures_available": figures.available(),
    }
