"""``fmea explore``: the architectures a design space generates, evaluated exactly, simulated
only where the severity can still change the front; ``candidates.csv``, ``pareto.csv``,
``explore.html`` and a summary in a new folder, and with ``--write-schemes`` a copy of the
study with the front candidates as declared schemes."""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from fmea.commands.common import load_study_arg, run_inputs, severity_arg, simulators_arg, study_arg
from fmea.errors import FmeaInputError

#: ``provenance.json`` ``output`` of an exploration folder (``--force`` replaces only one of these).
EXPLORE_KIND = "explore"


def _space(args: argparse.Namespace, study: Any) -> tuple[Any, Path | None]:
    """The design space the command line names: ``--span-declared`` (with the study's or
    ``--space`` file's costs, objectives and constraints), ``--space FILE``, or the study's
    design-space.toml; and the file it came from."""
    from fmea.model.designspace import FILE, design_space_of, parse_design_space, span_declared
    from fmea.model.study import _read_toml  # the study files' bounded TOML reader

    path: Path | None = None
    data = None
    if args.space is not None:
        path = Path(args.space)
        data = parse_design_space(path, _read_toml(path))
    elif study.design_space is not None:
        from fmea.model.study import WORKBOOK_SUFFIXES

        folder = Path(study.path or ".")
        path = folder if folder.suffix.lower() in WORKBOOK_SUFFIXES else folder / FILE  # a workbook: its sheet
        data = study.design_space
    space = design_space_of(study, data, str(path)) if data is not None else None
    if args.span_declared:
        return span_declared(study, space), path
    if space is None:
        where = study.path or "the study"
        raise FmeaInputError(
            f"{where}",
            f"no design space: add a {FILE} to the study folder (docs/design-space.md), "
            "name one with --space FILE, or explore the space of the declared schemes "
            "with --span-declared",
        )
    return space, path


class _Bar:
    """Progress on standard error when it is a terminal: candidates evaluated exactly, then
    candidates rated (with the runs simulated)."""

    def __init__(self, quiet: bool) -> None:
        self.on = not quiet and sys.stderr.isatty()
        self.bars: dict[str, Any] = {}

    def __call__(self, stage: str, done: int, total: int, runs: int) -> None:
        if not self.on:
            return
        from tqdm import tqdm

        bar = self.bars.get(stage)
        if bar is None:
            bar = self.bars[stage] = tqdm(
                total=total, desc=stage, unit="candidate", file=sys.stderr, dynamic_ncols=True, mininterval=0.5
            )
        bar.total = max(total, 1)
        if stage == "simulations":
            bar.set_postfix(runs=runs, refresh=False)
        bar.update(done - bar.n)

    def close(self) -> None:
        for bar in self.bars.values():
            bar.close()


def _provenance(study: Any, ex: Any, space_file: Path | None, args: argparse.Namespace) -> dict[str, Any]:
    import datetime as _dt
    import platform

    import fmea

    space_hash = hashlib.sha256(space_file.read_bytes()).hexdigest() if space_file and space_file.is_file() else ""
    return {
        "tool": "fmea-steering",
        "output": EXPLORE_KIND,
        "tool_version": fmea.__version__,
        "python": platform.python_version(),
        "study_id": study.meta.get("id", ""),
        "study_title": study.name,
        "revision": study.meta.get("revision", ""),
        "input_hash": study.input_hash(),
        "design_space": ex.space.origin,
        "design_space_sha256": space_hash,
        "search": ex.mode,
        "severity_source": ex.source,
        "max_simulations": args.max_simulations,
        "candidates": {
            "in_space": ex.candidates,
            "evaluated": len(ex.status),
            **{s: ex.count(s) for s in ("full", "bounded", "unrated", "unevaluated", "duplicate")},
            "front": len(ex.front),
            "rated": ex.simulated_candidates,
            "rated_without_bound": ex.to_rate_without_bound,
        },
        "runs": {"simulated": ex.runs_simulated, "cached": ex.runs_cached, "equivalent": ex.runs_equivalent},
        "generated": _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
    }


def front_study(ex: Any) -> tuple[Any, list[str]]:
    """The study with the front's candidates added as declared schemes (``explore-1``, …,
    labelled with their candidate ids; one equal to a declared scheme is that scheme already),
    and notes for candidates whose β is not the study's (β is study-wide in ``study.toml``)."""
    from fmea.model.designspace import with_candidates
    from fmea.model.system import pair_beta

    study = ex.study
    schemes = {}
    notes = []
    n = 0
    taken = {*study.schemes, *study.technologies, *study.failures, *study.conditions}
    for i in ex.front:
        if i in ex.equals:
            continue
        n += 1
        while f"explore-{n}" in taken:
            n += 1
        sid = f"explore-{n}"
        sch = ex.scheme(i)
        cid = ex.candidate_id(i)
        schemes[sid] = replace(sch, id=sid, label=cid, description=f"fmea explore candidate {cid}")
        beta = ex.space.base.beta
        chosen = next((c for c in ex.space.choices if c.kind == "beta"), None)
        if chosen is not None and ex.picks[i][ex.space.choices.index(chosen)] >= 0:
            beta = chosen.options[ex.picks[i][ex.space.choices.index(chosen)]]
        if sch.backup == "redundant" and beta is not None and beta != pair_beta(study, sch):
            notes.append(
                f"{sid} ({cid}) has β = {beta:g}; the written study keeps its own β "
                f"({pair_beta(study, sch):g}, study.toml [redundancy]), so its loss of function differs"
            )
    return with_candidates(study, ex.space, schemes), notes


def cmd_explore(args: argparse.Namespace) -> int:
    from fmea.commands.common import checked_campaign_options
    from fmea.explore import explore
    from fmea.explore.rating import Runner
    from fmea.formats.explore_tables import candidate_columns, candidate_rows, summary_text, write_csv
    from fmea.outputs import OutputFolder, atomic_write_text, check_not_input
    from fmea.report.explore import write_explore_html
    from fmea.severity.assess import resolve_source

    if args.max_simulations is not None and args.max_simulations < 0:
        raise FmeaInputError("--max-simulations", f"expected a number >= 0, got {args.max_simulations}")
    study = load_study_arg(args.study, args.simulators)
    space, space_file = _space(args, study)
    inputs = run_inputs(args, study) + ([space_file] if space_file is not None else [])
    source = runner = None
    store = []
    if space.need_severity:
        source = resolve_source(study, args.severity)
        if source.simulator.simulates:
            campaign = checked_campaign_options(args, inputs)
            campaign["progress"] = False  # the explore bar shows the runs
            store = [Path(campaign["store"])]
        else:
            campaign = {"executor": "serial", "store": None, "progress": False}
        runner = Runner(source, campaign)
    if args.write_schemes is not None:
        check_not_input(Path(args.write_schemes).resolve(), inputs)
    bar = _Bar(getattr(args, "quiet", False))
    options = {"population": args.population, "generations": args.generations, "seed": args.seed}
    with OutputFolder(args.out, force=args.force, inputs=[*inputs, *store], kind=EXPLORE_KIND) as out:
        try:
            ex = explore(
                study,
                space,
                source,
                runner=runner,
                max_simulations=args.max_simulations,
                mode=args.search,
                progress=bar,
                search_options=options,
            )
        finally:
            bar.close()
        summary = summary_text(ex)
        with out.staging() as staging:
            columns = candidate_columns(ex)
            write_csv(staging / "candidates.csv", columns, candidate_rows(ex))
            write_csv(staging / "pareto.csv", columns, candidate_rows(ex, ex.front))
            write_explore_html(ex, staging / "explore.html")
            atomic_write_text(staging / "summary.txt", summary + "\n")
            atomic_write_text(
                staging / "provenance.json", json.dumps(_provenance(study, ex, space_file, args), indent=2) + "\n"
            )
    print(summary)
    print(f"\nWrote {args.out}/: candidates.csv, explore.html, pareto.csv, provenance.json, summary.txt")
    if args.write_schemes is not None:
        _write_schemes(args, ex, inputs)
    return 0


def _write_schemes(args: argparse.Namespace, ex: Any, inputs: list[Path]) -> None:
    from fmea.commands.export_study import read_table, recorded_table
    from fmea.formats.toml_study import write_study_folder

    study, notes = front_study(ex)
    extra = {}
    table = recorded_table(study)
    if table is not None:
        extra[table[0]] = read_table(table[1])
    for note in notes:
        print(f"fmea: note: {note}", file=sys.stderr)
    written = write_study_folder(
        study,
        Path(args.write_schemes),
        force=args.force,
        inputs=inputs,
        extra_files=extra,
        source=f"fmea explore of {study.path or 'the bundled study'}",
    )
    added = len(study.schemes) - len(ex.study.schemes)
    print(
        f"Wrote {args.write_schemes}/: the study with {added} front candidate(s) as declared schemes "
        f"({', '.join(sorted(written))}); run it with fmea run {args.write_schemes}"
    )


def _nonnegative(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {value}")
    return value


def _positive(text: str) -> int:
    value = _nonnegative(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number >= 1, got {value}")
    return value


def register(sub: Any) -> None:
    from fmea.severity.campaign.cliargs import add_campaign_arguments

    p = sub.add_parser(
        "explore",
        help="search a design space: the architectures that meet every target and are "
        "not beaten on cost, hazard and RPN",
        description="Generate the candidates of a design space (design-space.toml, docs/design-space.md), "
        "evaluate each one's occurrence, hazards and costs exactly on the study's system "
        "graph, simulate only those that can still reach the Pareto front, and write "
        "candidates.csv, pareto.csv and explore.html into a new folder.",
    )
    study_arg(p)
    p.add_argument(
        "--out",
        default="explore-results",
        metavar="DIR",
        help="output folder (default: explore-results); must not exist unless --force",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace DIR (and the --write-schemes folder) if it is an earlier output of fmea explore "
        "(an unchanged export for --write-schemes; never an input)",
    )
    p.add_argument(
        "--space",
        metavar="FILE",
        default=None,
        help="the design space to explore (default: the study folder's design-space.toml)",
    )
    p.add_argument(
        "--span-declared",
        action="store_true",
        help="explore the space the declared schemes span: their layouts, technologies and back-ups as "
        "choices (costs, objectives and constraints from the design space if there is one)",
    )
    severity_arg(p)
    simulators_arg(p)
    p.add_argument(
        "--max-simulations",
        type=_nonnegative,
        default=None,
        metavar="N",
        help="rate at most N candidates with the severity source; the rest stay unevaluated",
    )
    p.add_argument(
        "--search",
        choices=("auto", "exhaustive", "nsga2"),
        default="auto",
        help="exhaustive (every candidate, with the bound), nsga2 (a genetic search, for spaces too large "
        "to enumerate; needs pip install 'fmea-steering[explore]'), or auto (the default: exhaustive "
        "up to the bound of docs/hostile-inputs.md, nsga2 beyond)",
    )
    p.add_argument("--population", type=_positive, default=40, metavar="N", help="nsga2: population size (default 40)")
    p.add_argument("--generations", type=_positive, default=25, metavar="N", help="nsga2: generations (default 25)")
    p.add_argument("--seed", type=_nonnegative, default=1, metavar="S", help="nsga2: random seed (default 1)")
    p.add_argument(
        "--write-schemes",
        metavar="FOLDER",
        default=None,
        help="also write a copy of the study with the front candidates as declared schemes, ready for "
        "fmea run (a new folder)",
    )
    add_campaign_arguments(p)
    p.set_defaults(func=cmd_explore)
