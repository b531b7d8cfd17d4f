"""The report's figures, drawn with matplotlib as inline SVG text.

matplotlib is a base dependency, imported only when a figure is drawn; every function here
returns ``None`` if it cannot be imported, and the report says where the figure would be. The figures only draw
numbers they are given (from the :class:`fmea.analysis.Analysis`); nothing is computed here.

The SVG is made fit to sit inside an HTML page: no XML declaration or DOCTYPE (which name an
external DTD), no metadata block, no namespace URLs, and every ``id`` prefixed so several
figures can share one page. Text stays text (``svg.fonttype = none``): small, selectable and
printed sharp.
"""

from __future__ import annotations

import io
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.typing import RcKeyType

    from fmea.model.scales import Scale
    from fmea.occurrence.cells import HazardResult, OccurrenceCell
    from fmea.severity.simulator import RunResult

#: Colours of the actuator technologies (colour-blind safe pair) and of the other elements.
TECH_COLOURS = ("#1f78b4", "#d95f02", "#7570b3", "#1b9e77")
INK = "#222222"
GREY = "#8c8c8c"
LIMIT_COLOUR = "#c0392b"
LINKAGE = "#4d4d4d"

#: One style for every figure of the report.
STYLE: dict[RcKeyType, Any] = {
    "svg.fonttype": "none",
    "svg.hashsalt": "fmea-report",
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans"],  # ships with matplotlib: the same metrics everywhere
    "font.size": 7.5,
    "axes.titlesize": 8.0,
    "axes.labelsize": 7.5,
    "axes.edgecolor": "#444444",
    "axes.linewidth": 0.6,
    "axes.grid": True,
    "grid.color": "#dddddd",
    "grid.linewidth": 0.5,
    "xtick.labelsize": 7.0,
    "ytick.labelsize": 7.0,
    "legend.fontsize": 7.0,
    "legend.frameon": False,
    "lines.linewidth": 1.1,
}

#: Time-series channels the report plots: name, axis label (symbol and unit), panel title and
#: the key of the EN 14363 limit drawn on them.
SERIES = (
    ("attack_angle_mrad", "α [mrad]", "angle of attack", None),
    ("y_over_q", "Y/Q [-]", "derailment coefficient", "y_over_q"),
    ("track_shift_force_kN", "ΣY [kN]", "track shift force", "track_shift_force_kN"),
)
ABSCISSAE = (("distance_m", "distance [m]"), ("t_s", "time [s]"))


def available() -> bool:
    """True if matplotlib (a base dependency) can be imported."""
    try:
        import matplotlib  # noqa: F401  (only whether it imports)
    except ImportError:
        return False
    return True


def _text(value: Any) -> str:
    """Plain text for matplotlib: a ``$`` would start mathtext, so it is escaped."""
    return str(value).replace("$", r"\$")


@contextmanager
def _style() -> Iterator[None]:
    import matplotlib

    with matplotlib.rc_context(STYLE):
        yield


_ID = re.compile(r'\bid="([^"]+)"')
#: An id where it is defined (``id="X"``) or referred to (``url(#X)``, ``href="#X"``).
_ID_REF = re.compile(r'(\bid="|#)([^"\s)]+)("|\))')


def clean_svg(svg: str, prefix: str) -> str:
    """An SVG document made fit to inline in HTML (see the module docstring)."""
    start = svg.find("<svg")
    svg = svg[start:] if start >= 0 else svg
    svg = re.sub(r"<metadata>.*?</metadata>\s*", "", svg, flags=re.S)
    svg = re.sub(r'\s+xmlns(:\w+)?="[^"]*"', "", svg)
    svg = svg.replace("xlink:href=", "href=")
    ids = set(_ID.findall(svg))

    def renamed(m: re.Match[str]) -> str:  # one pass over the text for every id at once
        return f"{m.group(1)}{prefix}-{m.group(2)}{m.group(3)}" if m.group(2) in ids else m.group(0)

    svg = _ID_REF.sub(renamed, svg)
    # Scale with the page: the viewBox keeps the aspect ratio, CSS sets the width.
    svg = re.sub(r'<svg([^>]*?)\swidth="[^"]*"\s+height="[^"]*"', r"<svg\1", svg, count=1)
    return svg.replace("<svg", f'<svg class="figure" role="img" aria-labelledby="{prefix}-title"', 1).strip()


def _render(fig: Any, prefix: str, title: str) -> str:
    buf = io.StringIO()
    fig.savefig(
        buf,
        format="svg",
        bbox_inches="tight",
        pad_inches=0.04,
        metadata={"Date": None, "Creator": None, "Format": None, "Type": None},
    )
    svg = clean_svg(buf.getvalue(), prefix)
    # An accessible name that is plain text (escaped like any XML text).
    safe = title.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return re.sub(r"(<svg[^>]*>)", rf'\1<title id="{prefix}-title">{safe}</title>', svg, count=1)


# --------------------------------------------------------------------------- scheme matrix


def _matrix_places(graph: Any) -> tuple[list[str], list[int], dict[str, tuple[int, int]]]:
    """Where each scheme with actuators sits in the matrix: its ``column`` and ``row`` when
    the study gives them, else four to a row in study order."""
    from fmea.model import system as S

    schemes = [s for s in S.schemes(graph)]
    data = {s: graph.nodes[S.scheme_id(s)] for s in schemes}
    if all(data[s]["column"] and data[s]["row"] for s in schemes):
        cols = list(dict.fromkeys(data[s]["column"] for s in schemes))
        rows = sorted({data[s]["row"] for s in schemes})
        return cols, rows, {s: (cols.index(data[s]["column"]), rows.index(data[s]["row"])) for s in schemes}
    per_row = min(4, max(1, len(schemes)))
    cols = [""] * per_row
    rows = list(range(1, -(-len(schemes) // per_row) + 1))
    return cols, rows, {s: (i % per_row, i // per_row) for i, s in enumerate(schemes)}


def _plan_grid(graph: Any) -> tuple[dict[str, tuple[int, int]], list[str], list[str], list[tuple[str, int, int]]]:
    """The plan view's grid, from the architecture's drawing settings: (column, row) of each
    position, the column and row labels, and each frame's (name, first column, last column)."""
    from fmea.model import system as S

    drawing = graph.graph.get("drawing") or {}
    positions = [graph.nodes[n] for n in S.nodes_of_kind(graph, "position")]
    ckind, rkind, fkind = drawing.get("columns"), drawing.get("rows"), drawing.get("frames")
    col_names = list(
        dict.fromkeys(p["groups"].get(ckind, p["position"]) if ckind else p["position"] for p in positions)
    )
    row_names = list(dict.fromkeys(p["groups"].get(rkind, "") for p in positions)) if rkind else [""]
    place = {}
    for p in positions:
        c = col_names.index(p["groups"].get(ckind, p["position"]) if ckind else p["position"])
        r = row_names.index(p["groups"].get(rkind, "")) if rkind else 0
        place[p["position"]] = (c, r)
    frames = []
    if fkind:
        for name in dict.fromkeys(p["groups"].get(fkind) for p in positions if p["groups"].get(fkind)):
            cs = [place[p["position"]][0] for p in positions if p["groups"].get(fkind) == name]
            frames.append((name, min(cs), max(cs)))
    return place, col_names, row_names, frames


#: Height of the band a scheme's box keeps for its name above the actuators (plot units): the
#: name of AB3-linkage ran over its stand-by actuators.
TITLE_BAND = 0.2
#: Height kept below the lowest row, so its outward stand-by and spring stay inside the box.
FOOT_BAND = 0.12


def scheme_matrix_svg(graph: Any) -> str | None:
    """The scheme matrix drawn from the system graph: a plan view of each scheme's positions
    (columns and rows as the architecture's drawing settings say, frames around groups) with
    its actuators (filled: active; hatched, offset outwards: stand-by), parallel springs
    (zig-zag) and passive linkages (a bar across the group they couple). The axes' limits are
    set, so patches go in with ``add_artist`` (``add_patch`` would update the data limits for
    every one of them: most of the figure's time for a study of hundreds of schemes)."""
    if not available():
        return None
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    from fmea.model import system as S

    cols, rows, places = _matrix_places(graph)
    place, col_names, row_names, frames = _plan_grid(graph)
    techs = [graph.nodes[n]["technology"] for n in S.nodes_of_kind(graph, "technology")]
    colour = {t: TECH_COLOURS[i % len(TECH_COLOURS)] for i, t in enumerate(techs)}
    pitch = 0.8
    box_w = max(3.7, pitch * len(col_names) + 0.5)
    box_h = max(2.95, 1.8 * max(len(row_names), 1) + 0.3) + TITLE_BAND + FOOT_BAND
    cell_w, cell_h = box_w + 0.3, box_h + 0.25
    with _style():
        fig = Figure(figsize=(0.42 * cell_w * len(cols) + 0.3, 0.42 * cell_h * len(rows) + 0.55))
        ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_axis_off()
        ax.set_xlim(-0.25, len(cols) * cell_w)
        ax.set_ylim(-len(rows) * cell_h - 0.9, 0.8)
        for ci, col in enumerate(cols):
            if col:
                ax.text(
                    ci * cell_w + cell_w / 2, 0.5, _text(col), ha="center", va="center", fontsize=8.5, fontweight="bold"
                )
                ax.text(
                    ci * cell_w + cell_w / 2,
                    0.12,
                    _text(_column_subtitle(graph, col)),
                    ha="center",
                    va="center",
                    fontsize=6,
                    color=GREY,
                )
        for ri, row in enumerate(rows):
            ax.text(
                -0.15, -ri * cell_h - box_h / 2, str(row), ha="center", va="center", fontsize=8.5, fontweight="bold"
            )
        for scheme, (ci, ri) in places.items():
            x0 = ci * cell_w + 0.15
            y0 = -ri * cell_h
            ax.add_artist(Rectangle((x0, y0 - box_h), box_w, box_h - 0.05, fill=False, lw=0.5, ec="#bbbbbb"))
            ax.text(x0 + 0.08, y0 - 0.22, _text(scheme), fontsize=7.5, fontweight="bold", va="center")
            _draw_scheme(ax, graph, scheme, x0, y0, box_w, box_h, colour, (place, col_names, row_names, frames))
        ly = -len(rows) * cell_h - 0.45
        lx = 0.2
        for t in techs:
            ax.add_artist(Rectangle((lx, ly - 0.12), 0.3, 0.24, fc=colour[t], ec=INK, lw=0.4))
            ax.text(lx + 0.4, ly, _text(f"{t} active"), va="center", fontsize=6.5)
            ax.add_artist(Rectangle((lx + 2.0, ly - 0.12), 0.3, 0.24, fc="white", ec=colour[t], lw=0.8, hatch="/////"))
            ax.text(lx + 2.4, ly, _text(f"{t} stand-by"), va="center", fontsize=6.5)
            lx += 4.6
        _zigzag(ax, lx, ly, 0.4)
        ax.text(lx + 0.55, ly, "parallel spring", va="center", fontsize=6.5)
        ax.plot([lx + 2.7, lx + 3.2], [ly - 0.1, ly + 0.1], color=LINKAGE, lw=1.4)
        ax.text(lx + 3.35, ly, "passive linkage", va="center", fontsize=6.5)
        if frames:
            ax.add_artist(Rectangle((lx + 5.6, ly - 0.12), 0.5, 0.24, fill=False, ec=GREY, lw=0.5, ls=(0, (2, 1.5))))
            ax.text(
                lx + 6.2,
                ly,
                _text(f"{(graph.graph.get('drawing') or {}).get('frames', 'frame')}"),
                va="center",
                fontsize=6.5,
            )
        return _render(fig, "fig-schemes", "Scheme matrix")


def _column_subtitle(graph: Any, column: str) -> str:
    """What a column of the matrix stands for: its technologies, and the linkage if any."""
    from fmea.model import system as S

    members = [s for s in S.schemes(graph) if graph.nodes[S.scheme_id(s)]["column"] == column]
    techs = list(dict.fromkeys(t for s in members for c in S.channels(graph, s) for t in c["technologies"]))
    linkage = any(graph.nodes[n].get("kind") == "linkage" for s in members for n in graph.successors(S.scheme_id(s)))
    text = " + ".join(techs) + (", linkage" if linkage else "")
    if any(graph.nodes[S.scheme_id(s)]["dissimilar"] for s in members):
        text += " (dissimilar)"
    return text


def _zigzag(ax: Any, x: float, y: float, length: float, vertical: bool = False) -> None:
    n = 6
    xs = [x + length * i / n for i in range(n + 1)]
    ys = [y + (0.08 if i % 2 else -0.08) * (0 < i < n) for i in range(n + 1)]
    if vertical:
        ax.plot([x + (b - y) for b in ys], [y - (a - x) for a in xs], color=INK, lw=0.6)
    else:
        ax.plot(xs, ys, color=INK, lw=0.6)


def _draw_scheme(
    ax: Any,
    graph: Any,
    scheme: str,
    x0: float,
    y0: float,
    box_w: float,
    box_h: float,
    colour: Mapping[str, str],
    grid: tuple,
) -> None:
    """Plan view of one scheme: the architecture's columns left to right (the leading one
    first), its rows top to bottom, frames dashed."""
    from matplotlib.patches import Rectangle

    place, col_names, row_names, frames = grid
    ncol, nrow = len(col_names), max(len(row_names), 1)
    pitch = (box_w - 0.5) / max(ncol, 1)
    xs = [x0 + 0.35 + pitch * (i + 0.3) for i in range(ncol)]
    # the scheme's name above its outermost stand-by, the lowest stand-by and spring inside the box
    top, bottom = y0 - 0.75 - TITLE_BAND, y0 - box_h + 0.4 + FOOT_BAND
    ys = [top - (top - bottom) * r / (nrow - 1) for r in range(nrow)] if nrow > 1 else [(top + bottom) / 2]
    for _, c0, c1 in frames:
        a, b = xs[c0] - pitch * 0.42, xs[c1] + pitch * 0.42
        ax.add_artist(
            Rectangle(
                (a, bottom + 0.25), b - a, max(top - bottom - 0.5, 0.3), fill=False, ec=GREY, lw=0.5, ls=(0, (2, 1.5))
            )
        )
    for i, x in enumerate(xs):
        if nrow > 1:
            ax.plot([x, x], [ys[-1], ys[0]], color=INK, lw=0.9)
        for y in ys:
            ax.add_artist(Rectangle((x - 0.11, y - 0.05), 0.22, 0.1, fc=INK, ec=INK, lw=0))
        ax.text(
            x - 0.06,
            (top + bottom) / 2 if nrow > 1 else ys[0] - 0.3,
            _text(col_names[i]),
            ha="right",
            va="center",
            fontsize=5.5,
            color=GREY,
        )

    def outward(r: int) -> float:
        return 1.0 if r == 0 else -1.0 if r == nrow - 1 else 1.0

    prefix = f"scheme:{scheme}/"
    for node, d in graph.nodes(data=True):
        if not node.startswith(prefix):
            continue
        kind = d.get("kind")
        if kind == "actuator":
            c, r = place[d["position"]]
            x, y = xs[c], ys[r]
            standby = d["role"] != "active"
            ya = y + outward(r) * (0.42 if standby else 0.2)
            col = colour.get(d["technology"], GREY)
            if standby:
                ax.add_artist(Rectangle((x + 0.06, ya - 0.07), 0.3, 0.14, fc="white", ec=col, lw=0.8, hatch="/////"))
            else:
                ax.add_artist(Rectangle((x + 0.06, ya - 0.07), 0.3, 0.14, fc=col, ec=INK, lw=0.4))
        elif kind == "spring":
            c, r = place[d["position"]]
            _zigzag(ax, xs[c] + 0.06, ys[r] + outward(r) * 0.42, 0.3)
        elif kind == "linkage":
            members = [place[p] for p in d["positions"]]
            x = xs[members[0][0]] + 0.2
            y_a, y_b = ys[min(r for _, r in members)], ys[max(r for _, r in members)]
            ax.plot([x, x, x - 0.16], [y_a - 0.1, y_b + 0.12, y_b + 0.02], color=LINKAGE, lw=1.4)


# --------------------------------------------------------------------------- occurrence


def occurrence_chart_svg(cells: Sequence[OccurrenceCell], scale: Scale, failures: Sequence[str]) -> str | None:
    """Vehicle-level probability per hour of each occurrence cell (log axis), one marker per
    failure case, on the background of the occurrence ranks' bins."""
    if not available():
        return None
    from matplotlib.figure import Figure

    schemes = list(dict.fromkeys(c.scheme for c in cells))
    markers = "os^vDPX*<>"
    with _style():
        fig = Figure(figsize=(6.6, 0.24 * len(schemes) + 0.6))
        ax = fig.add_axes((0.1, 0.1, 0.88, 0.85))
        ps = [c.probability_per_h for c in cells if c.probability_per_h > 0]
        lo, hi = (min(ps) / 2, max(ps) * 2) if ps else (1e-8, 1e-2)
        ax.set_xscale("log")
        ax.set_xlim(lo, hi)
        for i, r in enumerate(scale.ranks):
            a, b = max(r.lower, lo / 10), min(r.upper, hi * 10)
            if b <= lo or a >= hi:
                continue
            ax.axvspan(a, b, color="#f2f2f2" if i % 2 else "#ffffff", lw=0, zorder=0)
            mid = math.sqrt(max(a, lo) * min(b, hi))
            ax.text(mid, len(schemes) - 0.35, f"O={r.rank}", ha="center", va="bottom", fontsize=6, color=GREY)
        for k, f in enumerate(failures):
            dy = 0.11 * (k - (len(failures) - 1) / 2)  # keep equal probabilities apart
            pts = [
                (c.probability_per_h, schemes.index(c.scheme) + dy)
                for c in cells
                if c.failure == f and c.probability_per_h > 0
            ]
            if pts:
                ax.plot(
                    [p for p, _ in pts],
                    [y for _, y in pts],
                    ls="none",
                    marker=markers[k % len(markers)],
                    ms=4,
                    mfc="none",
                    mew=0.9,
                    label=_text(f),
                    color=f"C{k}",
                )
        ax.set_yticks(range(len(schemes)), [_text(s) for s in schemes])
        ax.set_ylim(len(schemes) - 0.3, -0.7)
        ax.grid(False, axis="y")
        ax.set_xlabel("vehicle-level probability per hour [1/h] (exact fault tree)")
        ax.set_ylabel("scheme [-]")
        ax.grid(True, axis="x", which="major")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=min(len(failures), 6), handletextpad=0.3)
        return _render(fig, "fig-occurrence", "Probability per hour of each occurrence cell")


def hazard_chart_svg(hazards: Sequence[HazardResult]) -> str | None:
    """Loss-of-function frequency per redundant scheme, split into the independent part
    and the common-cause contribution (stacked bars, per hour)."""
    if not available() or not hazards:
        return None
    from matplotlib.figure import Figure

    with _style():
        height = 0.22 * len(hazards) + 0.75  # inches: the bars, the axis below, the legend above
        fig = Figure(figsize=(6.6, height))
        ax = fig.add_axes((0.12, 0.4 / height, 0.85, (height - 0.7) / height))
        names = [_text(h.scheme) for h in hazards]
        y = range(len(hazards))
        top = max((h.frequency_per_h for h in hazards), default=0.0)
        exp = math.floor(math.log10(top)) if top > 0 else 0
        unit = 10.0**exp
        ind = [(h.frequency_per_h - h.ccf_per_h) / unit for h in hazards]
        ccf = [h.ccf_per_h / unit for h in hazards]
        ax.barh(list(y), ind, color=TECH_COLOURS[0], height=0.6, label="independent failures")
        ax.barh(list(y), ccf, left=ind, color=TECH_COLOURS[1], height=0.6, label="common cause (β)")
        ax.set_yticks(list(y), names)
        ax.invert_yaxis()
        sup = str(exp).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))
        ax.set_xlabel(f"frequency of losing the function at a position [10{sup} 1/h]")
        ax.set_ylabel("scheme [-]")
        # above the bars, never over them (the longest bar reaches the right edge)
        ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, frameon=False, borderaxespad=0.2)
        return _render(fig, "fig-hazard", "Loss of function: independent and common-cause parts")


# --------------------------------------------------------------------------- time histories


def _abscissa(series: Mapping[str, Sequence[float]]) -> tuple[str, str] | None:
    for key, label in ABSCISSAE:
        if key in series and series[key]:
            return key, label
    return None


def has_time_series(run: RunResult | None) -> bool:
    """True if the run carries a time history the report can plot."""
    if run is None or not run.time_series:
        return False
    return _abscissa(run.time_series) is not None and any(k in run.time_series for k, *_ in SERIES)


def time_series_svg(
    faulty: RunResult, reference: RunResult | None, limits: Mapping[str, float], title: str, prefix: str
) -> str | None:
    """Time histories of a faulty run against its fault-free reference (as in paper Figs. 7,
    9 and 10): angle of attack, Y/Q and ΣY over distance (or time), with the EN 14363 limit
    as a line on Y/Q and ΣY. ``limits`` maps ``y_over_q`` / ``track_shift_force_kN`` to the
    limit in the indicator's unit."""
    if not available() or not has_time_series(faulty):
        return None
    from matplotlib.figure import Figure

    ts = faulty.time_series or {}
    xkey, xlabel = _abscissa(ts)  # type: ignore[misc]  # has_time_series above found an abscissa
    channels = [c for c in SERIES if c[0] in ts]
    ref = reference.time_series if reference is not None and reference.time_series else None
    with _style():
        height = 0.95 * len(channels) + 0.55
        fig = Figure(figsize=(6.6, height))
        axes = fig.subplots(len(channels), 1, sharex=True, squeeze=False)[:, 0]
        fig.subplots_adjust(left=0.11, right=0.97, top=1 - 0.25 / height, bottom=0.4 / height, hspace=0.18)
        for ax, (key, label, name, lim_key) in zip(axes, channels):
            ax.plot(ts[xkey], ts[key], color=TECH_COLOURS[1], label="with the failure")
            if ref and key in ref and xkey in ref:
                ax.plot(ref[xkey], ref[key], color=TECH_COLOURS[0], ls="--", label="fault-free")
            if lim_key and lim_key in limits:
                ax.axhline(limits[lim_key], color=LIMIT_COLOUR, lw=0.9, ls=":", label="EN 14363 limit")
                lo, hi = ax.get_ylim()
                ax.set_ylim(lo, max(hi, lo + 1.25 * (limits[lim_key] - lo)))  # the limit below the panel title
            ax.set_ylabel(label)
            ax.text(
                0.005,
                0.93,
                name,
                transform=ax.transAxes,
                ha="left",
                va="top",
                fontsize=6.5,
                color=GREY,
                bbox={"fc": "white", "ec": "none", "pad": 0.5},
            )
        handles: dict[str, Any] = {}
        for ax in axes:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                handles.setdefault(lab, h)
        # above the plots, so it never hides a curve (the caption carries the title)
        axes[0].legend(
            list(handles.values()),
            list(handles.keys()),
            loc="lower right",
            bbox_to_anchor=(1.0, 1.0),
            ncol=3,
            borderaxespad=0.2,
        )
        axes[-1].set_xlabel(xlabel)
        return _render(fig, prefix, title)


# --------------------------------------------------------------------------- detection delay


def detection_delay_svg(panels: Sequence[Mapping[str, Any]], max_rank: int = 10) -> str | None:
    """Severity rank against the detection delay of the stand-by, one panel per failure case
    and condition, one line per redundant scheme; a hollow marker where the rank is higher
    than at the study's own delay. ``panels``: ``{"title": str, "lines": [{"scheme": str,
    "delays_s": [...], "ranks": [...], "raised": [bool, ...]}]}`` (ranks ``None`` where not
    assessed)."""
    if not available() or not panels:
        return None
    from matplotlib.figure import Figure

    ncol = 2 if len(panels) > 1 else 1
    nrow = -(-len(panels) // ncol)
    schemes = list(dict.fromkeys(line["scheme"] for p in panels for line in p["lines"]))
    colour = {s: (TECH_COLOURS + ("#e7298a", "#66a61e", "#a6761d", "#666666"))[i % 8] for i, s in enumerate(schemes)}
    markers = dict(zip(schemes, "os^vDPX*<>" * 4))
    with _style():
        height = 1.35 * nrow + 0.55
        fig = Figure(figsize=(6.6, height))
        axes = fig.subplots(nrow, ncol, sharex=True, sharey=True, squeeze=False)
        fig.subplots_adjust(
            left=0.09, right=0.98, top=1 - 0.45 / height, bottom=0.42 / height, hspace=0.42, wspace=0.08
        )
        for ax, panel in zip(axes.flat, panels):
            for k, line in enumerate(panel["lines"]):
                pts = [(d, r, up) for d, r, up in zip(line["delays_s"], line["ranks"], line["raised"]) if r is not None]
                if not pts:
                    continue
                dy = 0.09 * (k - (len(panel["lines"]) - 1) / 2)  # keep equal ranks apart
                xs, ys = [p[0] for p in pts], [p[1] + dy for p in pts]
                c = colour[line["scheme"]]
                ax.plot(xs, ys, color=c, lw=0.8, label=_text(line["scheme"]))
                ax.plot(
                    [x for x, (_, _, up) in zip(xs, pts) if not up],
                    [y for y, (_, _, up) in zip(ys, pts) if not up],
                    ls="none",
                    marker=markers[line["scheme"]],
                    ms=3.2,
                    color=c,
                )
                ax.plot(
                    [x for x, (_, _, up) in zip(xs, pts) if up],
                    [y for y, (_, _, up) in zip(ys, pts) if up],
                    ls="none",
                    marker=markers[line["scheme"]],
                    ms=3.6,
                    mfc="white",
                    mec=c,
                    mew=0.9,
                )
            ax.set_ylim(0.5, max_rank + 0.5)
            ax.set_yticks([1, 4, 7, 10] if max_rank >= 10 else list(range(1, max_rank + 1)))
            ax.set_title(_text(panel["title"]), loc="left", fontsize=7.0)
        for ax in axes[:, 0]:
            ax.set_ylabel("S [-]")
        for j in range(ncol):
            shown = [i for i in range(nrow) if i * ncol + j < len(panels)]
            bottom = axes[shown[-1], j]
            bottom.xaxis.set_tick_params(labelbottom=True)
            bottom.set_xlabel("detection delay [s]")
        for ax in axes.flat[len(panels) :]:
            ax.set_visible(False)
        handles: dict[str, Any] = {}
        for ax in axes.flat:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                handles.setdefault(lab, h)
        fig.legend(
            list(handles.values()),
            list(handles.keys()),
            loc="upper center",
            ncol=min(len(handles), 6),
            bbox_to_anchor=(0.5, 1.0),
        )
        return _render(fig, "fig-sweep", "Severity rank against the detection delay of the stand-by")
