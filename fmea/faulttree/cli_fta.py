"""``fmea fta``: analyse Open-PSA MEF fault trees from the command line.

``fmea/commands/__init__.py`` calls :func:`add_fta_parser` on its subparsers; the parsed
arguments carry ``func`` (= :func:`run_fta`, the convention of every ``fmea`` command), which prints the result and returns the
exit code (0 ok, 2 for an input error printed as one ``file:line: message`` line). This is
the one module of the package that prints.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from contextlib import ExitStack
from typing import Any, TextIO

from fmea.errors import FmeaInputError

#: listing more cut sets than this needs --limit-order or --cutoff
MAX_LISTED_CUT_SETS = 1_000_000
#: a drawing marks the most important gate when the tree has at most this many cut sets
#: (within --limit-order / --cutoff): the gates' shares are evaluated on all of them
MAX_DRAWN_CUT_SETS = 10_000


def add_fta_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``fta`` command on an ``argparse`` subparsers object."""
    p = subparsers.add_parser(
        "fta",
        help="exact fault-tree analysis of Open-PSA MEF models",
        description="Read one or more Open-PSA MEF files as one model and report the exact "
        "top-event probability (BDD), the rare-event and min-cut upper-bound "
        "approximations, minimal cut sets and importance measures.",
    )
    p.add_argument("models", nargs="+", metavar="MODEL.xml", help="MEF files, merged into one model")
    p.add_argument("--cut-sets", action="store_true", help="list the minimal cut sets")
    p.add_argument("--limit-order", type=int, metavar="N", default=None, help="keep cut sets of at most N events")
    p.add_argument("--cutoff", type=float, metavar="P", default=None, help="list only cut sets of probability >= P")
    p.add_argument(
        "--importance", action="store_true", help="Birnbaum, Fussell-Vesely, RAW and RRW of every basic event"
    )
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.add_argument(
        "--lenient", action="store_true", help="ignore unsupported MEF elements (and list them) instead of failing"
    )
    p.add_argument(
        "--mission-time",
        type=float,
        default=None,
        metavar="HOURS",
        help="value of <system-mission-time/> in hours (default 8760)",
    )
    p.add_argument("--top", default=None, metavar="GATE", help="analyse only this top event when the model has several")
    p.add_argument(
        "--write-mef",
        default=None,
        metavar="OUT.xml",
        help="also write the model read (merged, normalised, valid Open-PSA MEF; the "
        "--top tree only, if given) to OUT.xml",
    )
    p.add_argument(
        "--draw",
        default=None,
        metavar="OUT",
        help="also draw the trees as SVG: one tree of one page is the file OUT; more pages or trees "
        "make OUT a new folder with one SVG per page and an index.html",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="let --write-mef or --draw replace an earlier output of fmea (never an input)",
    )
    p.set_defaults(func=run_fta)
    return p


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def analyse_tree(
    ft, cut_sets: bool, limit_order: int | None, cutoff: float | None, with_importance: bool
) -> dict[str, Any]:
    """The result object for one fault tree (JSON-ready; infinities become None)."""
    from fmea.faulttree import cut_set_count, importance, mcub_probability, probability, rare_event_probability
    from fmea.faulttree.analysis import compiled, cut_set_rows

    p = probability(ft)
    n_cuts = cut_set_count(ft, limit_order)
    out: dict[str, Any] = {
        "fault_tree": ft.name,
        "top_event": ft.top,
        "gates": ft.count("gate"),
        "basic_events": ft.count("basic"),
        "coherent": ft.is_coherent,
        "bdd_nodes": compiled(ft).node_count,
        "top_event_probability": p,
        "rare_event_probability": rare_event_probability(ft, limit_order),
        "mcub_probability": mcub_probability(ft, limit_order) if n_cuts <= MAX_LISTED_CUT_SETS else None,
        "minimal_cut_sets": n_cuts,
        "limit_order": limit_order,
    }
    if cut_sets:
        if n_cuts > MAX_LISTED_CUT_SETS and cutoff is None:
            raise FmeaInputError(
                "--cut-sets", f"{n_cuts} minimal cut sets are too many to list; add --limit-order N or --cutoff P"
            )
        rows = cut_set_rows(ft, max_order=limit_order, cutoff=cutoff)
        out["cutoff"] = cutoff
        out["cut_sets"] = [{"events": list(s), "order": len(s), "probability": prob} for s, prob in rows]
    if with_importance:
        out["importance"] = {
            e: {
                "birnbaum": m.birnbaum,
                "fussell_vesely": m.fussell_vesely,
                "raw": _finite(m.raw),
                "rrw": _finite(m.rrw),
            }
            for e, m in sorted(importance(ft).items(), key=lambda kv: -kv[1].fussell_vesely)
        }
    return out


def _table(result: dict[str, Any], out: TextIO) -> None:
    w = out.write
    w(f"fault tree       {result['fault_tree']} (top event {result['top_event']})\n")
    w(
        f"size             {result['gates']} gates, {result['basic_events']} basic events, "
        f"{result['bdd_nodes']} BDD nodes{'' if result['coherent'] else ', non-coherent'}\n"
    )
    w(f"P(top) exact     {result['top_event_probability']:.6e}\n")
    w(f"rare-event sum   {result['rare_event_probability']:.6e}  (approximation)\n")
    mcub = result["mcub_probability"]
    w(f"MCUB             {'n/a' if mcub is None else format(mcub, '.6e')}  (approximation)\n")
    lim = "" if result["limit_order"] is None else f" (order <= {result['limit_order']})"
    w(f"minimal cut sets {result['minimal_cut_sets']}{lim}\n")
    if "cut_sets" in result:
        w("\n  #  order  probability   events\n")
        for i, c in enumerate(result["cut_sets"], 1):
            w(f"{i:>3}  {c['order']:>5}  {c['probability']:.4e}  {' '.join(c['events'])}\n")
    if "importance" in result:
        w("\n  event                              Birnbaum      F-V          RAW          RRW\n")
        for e, m in result["importance"].items():
            raw = "inf" if m["raw"] is None else f"{m['raw']:.4e}"
            rrw = "inf" if m["rrw"] is None else f"{m['rrw']:.4e}"
            w(f"  {e:<32} {m['birnbaum']:.4e}  {m['fussell_vesely']:.4e}  {raw:>10}  {rrw:>10}\n")


def _json_text(doc: dict[str, Any], results: list[dict[str, Any]]) -> str:
    """``doc`` as indented JSON, except that each cut set takes one line: the cut-set lists
    (up to a million rows) go through the C encoder, which ``indent`` would bypass."""
    import json

    rows: list[str] = []
    marks: list[str] = []
    for r in results if "fault_trees" in doc else [doc]:
        if isinstance(r.get("cut_sets"), list):
            mark = f"\x00cut sets {len(marks)}\x00"
            rows.append(",\n    ".join(json.dumps(c, allow_nan=False) for c in r["cut_sets"]))
            marks.append(mark)
            r["cut_sets"] = mark
    text = json.dumps(doc, indent=2, allow_nan=False)
    for mark, body in zip(marks, rows):
        text = text.replace(json.dumps(mark), f"[\n    {body}\n  ]" if body else "[]")
    return text


def run_fta(args: argparse.Namespace, out: TextIO | None = None, err: TextIO | None = None) -> int:
    """Run ``fmea fta`` for parsed ``args``; print the result; return the exit code."""
    from fmea.faulttree.mef import DEFAULT_MISSION_TIME_H

    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    try:
        if args.limit_order is not None and args.limit_order < 1:
            raise FmeaInputError("--limit-order", f"must be an integer >= 1, got {args.limit_order}")
        if args.cutoff is not None and not (0.0 <= args.cutoff <= 1.0):
            raise FmeaInputError("--cutoff", f"must be a probability in [0, 1], got {args.cutoff}")
        mission = DEFAULT_MISSION_TIME_H if args.mission_time is None else args.mission_time
        if not (mission >= 0.0) or math.isinf(mission):
            raise FmeaInputError("--mission-time", f"must be a finite number of hours >= 0, got {mission}")
        out_mef = getattr(args, "write_mef", None)
        out_draw = getattr(args, "draw", None)
        with ExitStack() as stack:
            claim = drawing = None
            force = getattr(args, "force", False)
            from pathlib import Path

            inputs = [Path(m) for m in args.models]
            if out_mef is not None:  # claimed before the model is read: a second writer fails at once
                from fmea.outputs import OutputFile

                claim = stack.enter_context(OutputFile(out_mef, force=force, inputs=inputs, what="--write-mef"))
            if out_draw is not None:
                from fmea.outputs import OutputFileOrFolder

                drawing = OutputFileOrFolder(out_draw, force=force, inputs=inputs, kind="drawings", what="--draw")
                if claim is not None and drawing.target == claim.target:
                    raise FmeaInputError("--draw", f"names the same path as --write-mef ({out_draw}); choose another")
                stack.enter_context(drawing)
            return _run_fta(args, out, err, mission, claim, drawing)
    except FmeaInputError as exc:
        err.write(f"fmea fta: {exc.one_line()}\n")
        return 2


def _run_fta(
    args: argparse.Namespace, out: TextIO, err: TextIO, mission: float, claim: Any, drawing: Any = None
) -> int:
    from fmea.faulttree.mef import read_mef

    try:
        model, ignored = read_mef(args.models, lenient=args.lenient, mission_time_h=mission)
        trees = model.trees
        if args.top is not None:
            trees = [t for t in trees if t.top == args.top]
            if not trees:
                raise FmeaInputError(
                    "--top",
                    f"{args.top!r} is not a top event of the model "
                    f"(tops: {', '.join(str(t.top) for t in model.trees)})",
                )
        if claim is not None:
            from fmea.faulttree.mef_write import mef_text

            claim.write_text(mef_text(trees))
        results = [analyse_tree(t, args.cut_sets, args.limit_order, args.cutoff, args.importance) for t in trees]
        if drawing is not None:
            _write_drawing(drawing, trees, results, args, err)
    except FmeaInputError as exc:
        err.write(f"fmea fta: {exc.one_line()}\n")
        return 2
    if args.format == "json":
        doc: dict[str, Any] = dict(results[0]) if len(results) == 1 else {"fault_trees": results}
        doc["model"] = model.name
        doc["ignored"] = ignored
        out.write(_json_text(doc, results) + "\n")
    else:
        for i, r in enumerate(results):
            if i:
                out.write("\n")
            _table(r, out)
        if ignored:
            out.write(f"\nignored ({len(ignored)}, --lenient):\n")
            for line in ignored:
                out.write(f"  {line}\n")
    return 0


def _gate_shares(ft: Any, limit_order: int | None, cutoff: float | None, err: TextIO) -> dict[str, float] | None:
    """The gates' Fussell–Vesely shares over the tree's minimal cut sets (within the limits
    asked for), or None with a note when there are too many to evaluate."""
    from fmea.faulttree import cut_set_count
    from fmea.faulttree.analysis import cut_set_rows
    from fmea.faulttree.gate_importance import gate_importance

    n = cut_set_count(ft, limit_order)
    if n > MAX_DRAWN_CUT_SETS and cutoff is None:
        err.write(
            f"fmea fta: note: {ft.top}: {n} minimal cut sets; the drawing marks no gate's importance "
            f"(at most {MAX_DRAWN_CUT_SETS}: narrow with --limit-order or --cutoff)\n"
        )
        return None
    rows = cut_set_rows(ft, max_order=limit_order, cutoff=cutoff)
    if len(rows) > MAX_DRAWN_CUT_SETS:
        err.write(
            f"fmea fta: note: {ft.top}: {len(rows)} minimal cut sets within --cutoff; the drawing marks no "
            f"gate's importance (at most {MAX_DRAWN_CUT_SETS})\n"
        )
        return None
    probs = {frozenset(s): p for s, p in rows}
    return gate_importance(ft, list(probs), probs)


def _write_drawing(
    drawing: Any, trees: list[Any], results: list[dict[str, Any]], args: argparse.Namespace, err: TextIO
) -> None:
    """Draw every tree and publish the drawing: one page of one tree as a file, else a folder of
    pages with an index.html and the toolkit's provenance.json."""
    import json

    from fmea.faulttree.draw import svg_document, tree_svg
    from fmea.faulttree.draw_files import TreePages, drawing_files
    from fmea.faulttree.draw_text import probability_text

    drawn = []
    for ft, r in zip(trees, results):
        shares = _gate_shares(ft, args.limit_order, args.cutoff, err)
        note = f"P(top) = {probability_text(r['top_event_probability'])}"
        pages = tree_svg(ft, importance=shares, title=str(ft.top), top_note=note)
        drawn.append(TreePages(str(ft.top), pages, note))
    if len(drawn) == 1 and len(drawn[0].pages) == 1:
        drawing.write_text(svg_document(drawn[0].pages[0]))
        err.write(f"fmea fta: wrote {args.draw}: the drawing of {drawn[0].id}, one page\n")
        return
    import fmea
    from fmea.outputs import PROVENANCE_FILE, atomic_write_text

    files = drawing_files(drawn, f"Fault trees of {', '.join(args.models)}")
    with drawing.staging() as staging:
        for name, text in files.items():
            atomic_write_text(staging / name, text)
        prov = {
            "tool": "fmea-steering",
            "output": "drawings",
            "tool_version": fmea.__version__,
            "models": list(args.models),
            "trees": [t.id for t in drawn],
            "files": sorted(files),
        }
        atomic_write_text(staging / PROVENANCE_FILE, json.dumps(prov, indent=2) + "\n")
    n_pages = sum(len(t.pages) for t in drawn)
    err.write(
        f"fmea fta: wrote {args.draw}/: {n_pages} SVG page{'s' if n_pages != 1 else ''} of {len(drawn)} "
        f"tree{'s' if len(drawn) != 1 else ''} and index.html\n"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Stand-alone entry point: ``python -m fmea.faulttree.cli_fta fta MODEL.xml ...``."""
    parser = argparse.ArgumentParser(prog="fmea")
    sub = parser.add_subparsers(dest="command", required=True)
    add_fta_parser(sub)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
