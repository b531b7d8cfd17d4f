"""Benchmark and paper comparison for the bundled vehicle simulator (a script, not a test).

    python benchmarks/vehicle_campaign.py                 # 30 s run + full campaign timings
    python benchmarks/vehicle_campaign.py --compare-paper # + severity matrices vs the paper
    python benchmarks/vehicle_campaign.py --steady        # Table 4 steady curving figures
    python benchmarks/vehicle_campaign.py --no-bench --records 20  # EN 14363 20-record campaign
    python benchmarks/vehicle_campaign.py --targets [--against OLD_TREE] [--repeats N] [--with-records]
    python benchmarks/vehicle_campaign.py --no-bench --step-study 1,1.5,2,tol=0.05  # indicators against the integrator
    python benchmarks/vehicle_campaign.py --no-bench --rank-step-study 1/0.75,2/1.5,tol=0.05 --records 20

``--targets`` times the commands a user runs, each in a fresh interpreter with a fresh results
store — ``fmea rpn --severity vehicle`` on the paper study (target ≤ 8 s wall) and, with
``--with-records``, ``fmea rpn --severity vehicle --records 20`` (target ≤ 60 s) — and prints
each figure beside its target with the load average. ``--against OLD_TREE`` (a checkout of an
earlier revision, e.g. ``git worktree add /tmp/old COMMIT``) runs the same command on it
alternately with this tree, N times each, prints the before/after ratios of wall and CPU
time (user + sys of the child) measured in the same run, and checks that both print the same
worksheet to the last digit.

An integrator setting is ``MS`` (fixed RK4 steps of MS ms), ``CURVE/TANGENT`` (fixed steps, ``dt``
below ``fast_speed`` — the curve runs — / ``dt_fast``, the tangent runs) or ``tol=R`` (adaptive steps
with tolerance R; ``tol=0.05`` is the default integrator).

``--step-study SETTING,...`` simulates a few of the paper's runs (curve and tangent, two seeds) with
each setting and prints each run's largest indicators and their deviation from the first
setting's: how far the results depend on the integrator.

``--rank-step-study SETTING,...`` rates the whole worksheet (``--records N`` records, default 1) once
per setting and prints, against the first, every row whose severity rank differs and the count
— whether the integrator changes what the FMEA concludes — and for each ranked indicator the
median, 90th percentile and largest relative deviation of its rated value over the rows.

The full campaign is the paper's: every scheme x failure case x condition of Table 6 plus
the fault-free reference run of each scheme and condition (and the passive vehicle), ORE B176
high-level irregularity, seed 0 — what ``fmea run --severity vehicle`` simulates.

``--records N`` runs instead the EN 14363 campaign of ``fmea run --severity vehicle --records N``:
every row's faulty run and its fault-free reference over seeds 0..N-1, through the campaign
runner with a temporary results store, then once more on that store (nothing to simulate).
By default the campaign runs as ``fmea run`` runs it: batches of 16 in this process, which the
simulator spreads over its own 2 worker processes (kept for the whole campaign), each run
integrated by the compiled kernel. ``--workers N`` instead uses a campaign pool of N processes
with one simulator process each.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fmea.model.study import load_study
from fmea.model.system import build_system_graph
from fmea.severity.assess import SeveritySource, assess_rows
from fmea.severity.factor import indicator_limits
from fmea.severity.plan import plan_runs, row_keys, run_spec
from simplugins.vehicle.simulator import DEFAULT_CREEP, VehicleSimulator
from simplugins.vehicle.vehicle_params import RunParams

PAPER_CSV = ROOT / "simplugins" / "data" / "paper-simpack-severity.csv"


def paper_ranks() -> dict[tuple[str, str, str], int]:
    """The paper's SIMPACK severity ranks (S = RPN / O), from the bundled CSV."""
    out = {}
    with open(PAPER_CSV, newline="") as fh:
        rows = [line for line in fh if not line.startswith("#")]
    for row in csv.DictReader(rows):
        out[(row["scheme"], row["failure"], row["condition"])] = int(row["severity"])
    return out


def bench_single(seconds: float = 30.0) -> None:
    """One run of ``seconds`` simulated time (A1, max force one, tangent 176 km/h, irregular)."""
    study = load_study()
    speed = study.conditions["tangent"].speed_kmh / 3.6
    sim = VehicleSimulator(run_params=RunParams(tangent_length_m=seconds * speed), workers=1)
    spec = run_spec(study, "A1", "max-force-one", "tangent")
    sim.run(spec)  # warm-up: contact table and irregularity synthesis
    t0 = time.perf_counter()
    res = sim.run(spec)
    wall = time.perf_counter() - t0
    sim_t = res.metadata["simulated_time_s"]
    print(
        f"single run  : {spec.label}, {sim_t:.1f} s simulated in {wall:.1f} s wall "
        f"-> real-time factor {wall / sim_t:.2f} (wall / simulated), {res.metadata['steps']} steps, {res.metadata['integrator']}"
    )


def _simulator(creep: str, **options) -> VehicleSimulator:
    """The vehicle simulator with creep law ``creep`` (``she``, ``fastsim[:GRID]`` or ``fastsim_table[:GRID]``)."""
    law, _, grid = creep.partition(":")
    return VehicleSimulator(creep=law, **({"fastsim_grid": int(grid)} if grid else {}), **options)


def campaign(workers: int | None = None, creep: str = DEFAULT_CREEP):
    """Run the full paper campaign as ``fmea run`` does (in-process batches of 16 through the
    campaign runner, no store; runs the simulator calls equal simulated once); returns (study,
    simulator, results by spec key, wall)."""
    from fmea.severity.assess import in_process_batch_size
    from fmea.severity.campaign import run_campaign

    study = load_study()
    sim = _simulator(creep, workers=workers)
    specs = plan_runs(build_system_graph(study))
    specs += [run_spec(study, "passive", None, c) for c in study.conditions]
    t0 = time.perf_counter()
    cpu0 = time.process_time() + _children_cpu()
    report = run_campaign(specs, sim, executor="serial", batch_size=in_process_batch_size(len(specs)))
    report.raise_for_failures()
    results = report.results
    wall = time.perf_counter() - t0
    sim.close()  # the workers' CPU time is counted once they have ended
    cpu = time.process_time() + _children_cpu() - cpu0
    sim_time = sum(r.metadata["simulated_time_s"] for r in results)
    print(
        f"campaign    : {len(specs)} runs ({len(row_keys(build_system_graph(study)))} worksheet rows + fault-free references + passive), "
        f"{report.simulated} simulated ({report.equivalent} equal to one of them), {sim_time:.0f} s simulated in "
        f"{wall:.1f} s wall on {sim.workers} process(es), {cpu:.1f} s CPU (this process and its workers) -> "
        f"{report.simulated / wall:.2f} runs/s ({1e3 * wall / report.simulated:.0f} ms wall per simulated run)"
    )
    return study, sim, {s.key(): r for s, r in zip(specs, results)}, wall


def _children_cpu() -> float:
    """CPU seconds (user + sys) of this process's finished children (the simulator's workers
    once closed)."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def records_campaign(records: int, workers: int | None = None) -> None:
    """The EN 14363 campaign: every row's faulty run and its fault-free reference over
    ``records`` irregularity seeds (0..N-1), as ``fmea run --severity vehicle --records N``
    simulates, through :func:`fmea.severity.campaign.run_campaign` with a temporary results store;
    then the same campaign again on that store, which must simulate nothing."""
    import tempfile

    from fmea.severity.campaign import ResultStore, run_campaign

    study = load_study()
    specs = plan_runs(build_system_graph(study), seeds=range(records))
    if workers:
        # a campaign pool of N processes, one simulator process each
        where = {"workers": workers, "simulator_options": {"workers": 1}}
    else:
        # what fmea run does by default: in-process batches that the simulator spreads over
        # the cores itself
        from fmea.severity.assess import in_process_batch_size

        where = {"executor": "serial", "batch_size": in_process_batch_size(len(specs))}
    with tempfile.TemporaryDirectory(prefix="fmea-records-") as tmp:
        store = ResultStore(Path(tmp) / "results.sqlite")
        report = run_campaign(specs, VehicleSimulator, store=store, **where)
        if not report.ok:
            print(f"records     : {report.failed} run(s) failed, first: {report.failures[0]}")
        sim_time = sum(r.metadata["simulated_time_s"] for r in report.results if r is not None)
        wall = report.wall_time_s
        print(
            f"records     : {records} record(s) x {len(row_keys(build_system_graph(study)))} rows -> {len(specs)} runs "
            f"(faulty + fault-free references), {report.simulated} simulated, {report.equivalent} equal to "
            f"a simulated one, {report.from_store} from the store, "
            f"{sim_time:.0f} s simulated in {wall:.1f} s wall ({report.executor}) -> "
            f"{report.simulated / wall:.2f} runs/s, real-time factor {wall / sim_time:.3f}"
        )
        again = run_campaign(specs, VehicleSimulator, store=store, **where)
        print(
            f"rerun       : same store: {again.simulated} simulated, {again.from_store} from the store, "
            f"{again.wall_time_s:.2f} s wall"
        )
        store.close()


def _values(a) -> str:
    """(Y/Q)max, (ΣY)max and the bogie lateral r.m.s. of an assessment, compactly."""
    if a is None:
        return ""
    v = {i.indicator: i.value for i in a.indicators}
    return (
        f"Y/Q {v.get('y_over_q', float('nan')):.2f} ΣY {v.get('track_shift_force_kN', float('nan')):4.1f} "
        f"rms {v.get('bogie_lateral_acceleration_rms_m_per_s2', float('nan')):.2f}"
    )


def compare_paper(study, sim, by_key) -> int:
    """Print the severity matrices of the vehicle simulator next to the paper's, the ordering
    check (redundant <= spring <= no back-up) and the indicator maxima vs the EN 14363 limits.
    Returns the number of ordering violations."""
    source = SeveritySource(sim, f"simulator {sim.name} {sim.version}", sim.name)
    cache = lambda specs: [by_key[s.key()] if s.key() in by_key else sim.run(s) for s in specs]  # noqa: E731 - a one-line stand-in
    assessed = assess_rows(study, source, run=cache, graph=build_system_graph(study))
    paper = paper_ranks()
    cols, rows = "ABC", "123"
    cases = sorted({(f, c) for (_, f, c) in assessed}, key=lambda fc: (list(study.failures).index(fc[0]), fc[1]))
    violations = 0
    print("\nSeverity ranks, rows 1..3 (no back-up, parallel spring, redundant), columns A B C: vehicle | paper")
    for f, c in cases:
        print(f"\n{f} / {c}")
        for r in rows:
            mine = [assessed[(col + r, f, c)] for col in cols]
            ours = " ".join(f"{a.rank:2d}" if a else " -" for a in mine)
            theirs = " ".join(f"{paper.get((col + r, f, c), 0):2d}" for col in cols)
            detail = "  ".join(_values(a) for a in mine)
            print(f"  {r}: {ours}   | {theirs}    {detail}")
        for col in cols:
            ranks = [assessed[(col + r, f, c)].rank for r in rows]
            ref = [paper.get((col + r, f, c)) for r in rows]
            if not (ranks[2] <= ranks[1] <= ranks[0]):
                # contradicting the paper = a strict order of the paper reversed here
                against = any(
                    ref[i] is not None and ref[j] is not None and ref[i] < ref[j] and ranks[i] > ranks[j]
                    for i in range(3)
                    for j in range(3)
                )
                print(
                    f"  not redundant <= spring <= none in column {col}: rows 1, 2, 3 = {ranks} "
                    f"(paper {ref}: {'CONTRADICTS the paper' if against else 'as the paper'})"
                )
                violations += int(against)
    lim = indicator_limits(study.limits)
    worst_yq = max(r.maximum("y_over_q") for r in by_key.values())
    worst_sy = max(r.maximum("track_shift_force_kN") for r in by_key.values())
    print(f"\nrow orderings contradicting the paper's: {violations} of {3 * len(cases)} columns")
    print(
        f"largest (Y/Q)max {worst_yq:.2f} (limit {lim['y_over_q']}), largest (ΣY)max {worst_sy:.1f} kN "
        f"(limit {lim['track_shift_force_kN']:.1f} kN): {'below' if worst_yq < lim['y_over_q'] and worst_sy < lim['track_shift_force_kN'] else 'NOT below'} the EN 14363 limits"
    )
    hunt = sorted(r.spec.label for r in by_key.values() if r.metadata.get("hunting"))
    print(f"runs hunting (bogie-frame r.m.s. above the EN 14363 limit): {', '.join(hunt) or 'none'}")
    flagged = [f"{' / '.join(k)} (S {a.rank}): {'; '.join(a.flags)}" for k, a in assessed.items() if a and a.flags]
    print("rows flagged by their severity: " + ("\n  " + "\n  ".join(flagged) if flagged else "none"))
    stab = "bogie_lateral_acceleration_rms_m_per_s2"
    raised = [
        " / ".join(k)
        for k, a in assessed.items()
        if a
        and a.rank_of(stab) is not None
        and a.rank_of(stab) > max(i.rank for i in a.indicators if i.indicator != stab)
    ]
    print(f"rows that running stability ranks above Y/Q and ΣY: {len(raised)} ({', '.join(raised) or 'none'})")
    # the denominator is the paper's cells (Table 13); the Fig. 12 variants have no paper value
    with_paper = [k for k, a in assessed.items() if a and k in paper]
    same = sum(1 for k in with_paper if paper[k] == assessed[k].rank)
    close = sum(1 for k in with_paper if abs(paper[k] - assessed[k].rank) <= 1)
    print(
        f"cells equal to the paper: {same}/{len(with_paper)}, within one rank: {close}/{len(with_paper)} "
        f"({len(assessed) - len(with_paper)} further cells without a paper value)"
    )
    return violations


def figures(out: Path, study, sim, by_key) -> list[Path]:
    """Fig. 9 (inverse control on all actuators, R250: angle of attack and Y/Q of the leading
    wheelset for A1, A2, A3) and Fig. 10 (Y/Q and ΣY of every scheme in that case) as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out.mkdir(parents=True, exist_ok=True)
    specs = [run_spec(study, s, "inverse-all", "curve", options={"time_series": True}) for s in ("A1", "A2", "A3")]
    specs.insert(0, run_spec(study, "passive", None, "curve", options={"time_series": True}))
    res = sim.run_many(specs)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for r in res:
        ts = r.time_series
        yq = np.maximum(ts["y_over_q_w1_left"], ts["y_over_q_w1_right"])
        label = r.spec.scheme if r.spec.failure else "passive, fault-free"
        ax[0].plot(ts["s_m"], ts["attack_angle_mrad_w1"], lw=0.8, label=label)
        ax[1].plot(ts["s_m"], yq, lw=0.8, label=label)
    ax[0].set_ylabel("angle of attack, leading wheelset [mrad]")
    ax[1].set_ylabel("Y/Q, leading wheelset (flanging wheel)")
    for a in ax:
        a.set_xlabel("distance [m]")
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle("Inverse control on all actuators, R250 at 72.7 km/h (cf. paper Fig. 9)")
    fig.tight_layout()
    p9 = out / "fig9_inverse_all.png"
    fig.savefig(p9, dpi=110)
    plt.close(fig)
    schemes = [s for s in ("A1", "B1", "C1", "A2", "B2", "C2", "A3", "B3", "C3")]
    vals = {s: by_key[run_spec(study, s, "inverse-all", "curve").key()] for s in schemes}
    lim = indicator_limits(study.limits)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].bar(schemes, [vals[s].maximum("y_over_q") for s in schemes])
    ax[0].axhline(lim["y_over_q"], color="r", ls="--", label="EN 14363 limit")
    ax[0].set_ylabel("(Y/Q)max")
    ax[1].bar(schemes, [vals[s].maximum("track_shift_force_kN") for s in schemes])
    ax[1].axhline(lim["track_shift_force_kN"], color="r", ls="--", label="EN 14363 limit")
    ax[1].set_ylabel("(ΣY)max [kN]")
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3, axis="y")
    fig.suptitle("Inverse control on all actuators, R250, ORE B176 high level (cf. paper Fig. 10)")
    fig.tight_layout()
    p10 = out / "fig10_inverse_all.png"
    fig.savefig(p10, dpi=110)
    plt.close(fig)
    return [p9, p10]


def steady(creep: str = DEFAULT_CREEP) -> None:
    """Table 4: steady curving on R250 at 72.7 km/h without irregularity, on the reading fixed
    from the sources (:mod:`simplugins.vehicle.table4`: ΣY the largest wheelset, Y/Q the worst
    wheel, the angle of attack and the wear number the leading wheelset; the 28 distinct values;
    the "all wheelsets" spread apart); ``creep`` the simulator's creep law, ``she``,
    ``fastsim[:GRID]`` or ``fastsim_table[:GRID]``."""
    from simplugins.vehicle import table4

    study = load_study()
    sim = _simulator(creep)
    print(f"creep law: {sim.creep}" + (f", grid {sim.fastsim_grid} x {sim.fastsim_grid}" if sim.creep != "she" else ""))
    t0 = time.perf_counter()
    res = sim.run_many([run_spec(study, s, None, "curve", irregularity=False) for s in table4.DISTINCT])
    wall = time.perf_counter() - t0
    st = {s: r.metadata["steady_state"] for s, r in zip(table4.DISTINCT, res)}
    sp = {s: r.metadata.get("steady_state_spread") or {} for s, r in zip(table4.DISTINCT, res)}
    cells, spread = table4.compare(st, sp), table4.spread(st)
    print(f"{len(res)} steady runs in {wall:.1f} s wall")
    print("reading: " + "; ".join(f"{q} {r} ({why})" for q, (r, why) in table4.READING.items()))
    md = ["| scheme | angle of attack mrad | ΣY kN | Y/Q | wear number N |", "|---|---|---|---|---|"]
    for s in table4.DISTINCT:
        row = [c for c in cells if c.scheme == s]
        print(
            f"{s:8s} "
            + "   ".join(
                f"{c.value:7.3g}@w{c.wheelset + 1}{' ' if c.settled else '~'}| {c.paper:<6g}"
                f" {100 * c.deviation:+4.0f} %"
                for c in row
            )
        )
        md.append(
            f"| {s} | "
            + " | ".join(
                f"{c.value:.3g} (w{c.wheelset + 1}{'' if c.settled else ', ±' + format(c.spread, '.2g')})"
                f" / {c.paper:g} ({100 * c.deviation:+.0f} %)"
                for c in row
            )
            + " |"
        )
    print(f"within ±10 %: {table4.within(cells, 0.10)} of 28, within ±30 %: {table4.within(cells, 0.30)} of 28")
    print(
        f"'all wheelsets' spread (every wheelset of {', '.join(table4.SPREAD_SCHEMES)}, "
        f"{' and '.join(table4.SPREAD_QUANTITIES)}): {table4.within(spread, 0.30)} of {len(spread)} within ±30 %"
    )
    print(
        "\nas a Markdown table (~ or ±: the mean of an oscillation, its standard deviation over the arc):\n"
        + "\n".join(md)
    )


def creep_cost(laws: list[str], repeats: int = 3) -> None:
    """The cost of each creep law (``she``, ``fastsim[:GRID]``, ``fastsim_table[:GRID]``) on the same runs — the paper's
    steady curve runs of A2 and B1 and a hard-over of A1 on tangent track with irregularity —
    on one process, the laws alternately ``repeats`` times (after a warm-up that compiles
    them); prints each law's median wall time and its ratio to the first law's."""
    import statistics

    study = load_study()
    specs = [
        run_spec(study, "A2", None, "curve", irregularity=False),
        run_spec(study, "B1", None, "curve", irregularity=False),
        run_spec(study, "A1", "max-force-one", "tangent"),
    ]
    sims = {law: _simulator(law, workers=1) for law in laws}
    for sim in sims.values():
        sim.run(specs[0])
    walls: dict[str, list[float]] = {law: [] for law in laws}
    for _ in range(repeats):
        for law, sim in sims.items():
            t0 = time.perf_counter()
            for spec in specs:
                sim.run(spec)
            walls[law].append(time.perf_counter() - t0)
    base = statistics.median(walls[laws[0]])
    for law in laws:
        w = statistics.median(walls[law])
        print(
            f"creep {law:12s}: {w:6.2f} s wall for {len(specs)} runs (median of {repeats}), x{w / base:.1f} the {laws[0]} law"
        )
    for sim in sims.values():
        sim.close()


#: The runs of --step-study: the harshest tangent cases (a hard-over of all 40 kN EHAs, a
#: hunting B1), an ordinary hard-over, and three curve cases.
STEP_CASES = (
    ("C1", "max-force-all", "tangent"),
    ("B1", "zero-force-all", "tangent"),
    ("A1", "max-force-one", "tangent"),
    ("A2", "max-force-one", "curve"),
    ("C2", "zero-force-all", "curve"),
    ("A1", "inverse-one", "curve"),
)


def step_study(items: list[str], seeds: tuple[int, ...] = (0, 1)) -> None:
    """Each run of :data:`STEP_CASES` with every integrator setting of ``items`` (see
    :func:`_integrator`): its largest (Y/Q)max, (ΣY)max, angle of attack, wear number and bogie
    r.m.s. over the wheelsets, and their deviation from the first setting's."""
    from fmea.errors import SimulationError

    study = load_study()
    keys = (
        "y_over_q",
        "track_shift_force_kN",
        "attack_angle_mrad",
        "wear_number_N",
        "bogie_lateral_acceleration_rms_m_per_s2",
    )
    print(
        "run / integrator: Y/Q | ΣY kN | AoA mrad | wear N | bogie r.m.s. m/s² (largest over the wheelsets; % from "
        "the first setting)"
    )
    for case in STEP_CASES:
        for seed in seeds:
            spec = run_spec(study, *case, seed=seed)
            base = None
            for item in items:
                label, rp = _integrator(item)
                try:
                    res = VehicleSimulator(run_params=rp, workers=1).run(spec)
                except SimulationError as exc:
                    print(f"{spec.label:45s} {label}: {exc.message[:80]}")
                    continue
                vals = [max(res.indicators[k]) for k in keys]
                base = base or vals
                print(
                    f"{spec.label:45s} {label}: "
                    + " | ".join(f"{v:8.4g} ({100 * (v / b - 1):+6.1f} %)" for v, b in zip(vals, base))
                )


def _integrator(item: str) -> tuple[str, RunParams]:
    """A label and the run parameters of one integrator setting: ``CURVE/TANGENT`` fixed RK4
    steps [ms] (``dt`` below ``fast_speed``, the curve runs / ``dt_fast``, the tangent runs), ``MS``
    fixed steps of MS in both, or ``tol=R`` adaptive steps with tolerance R (the default
    ``RunParams().rtol`` is the default integrator)."""
    from dataclasses import replace as dc_replace

    item = item.strip()
    if item.startswith("tol="):
        rtol = float(item[4:])
        if not 0 < rtol < 1:
            raise ValueError(item)
        return f"adaptive, tol {rtol:g}", dc_replace(RunParams(), rtol=rtol)
    steps = [float(x) for x in item.split("/")]
    if len(steps) == 1:
        steps *= 2
    if len(steps) != 2 or not all(0 < x < 10 for x in steps):
        raise ValueError(item)
    return (
        f"fixed, curve {steps[0]:g} ms / tangent {steps[1]:g} ms",
        dc_replace(RunParams(), dt=steps[0] * 1e-3, dt_fast=steps[1] * 1e-3, rtol=0.0),
    )


def rank_step_study(items: list[str], records: int) -> None:
    """The worksheet's severity ranks for each integrator setting of ``items`` (see
    :func:`_integrator`) over ``records`` records, each against the first setting's: the rows
    whose rank differs, and how far the ranked indicators' values move (median, 90th
    percentile and largest relative deviation over the rows)."""
    import numpy as np

    from fmea.severity.assess import campaign_runner

    study = load_study()
    first: dict | None = None
    for item in items:
        label, rp = _integrator(item)
        sim = VehicleSimulator(run_params=rp)
        source = SeveritySource(sim, f"simulator {sim.name} {sim.version}", sim.name)
        t0 = time.perf_counter()
        assessed = assess_rows(
            study,
            source,
            run=campaign_runner(source, executor="serial"),
            records=records,
            graph=build_system_graph(study),
        )
        wall = time.perf_counter() - t0
        sim.close()
        rated = {k: a for k, a in assessed.items() if a is not None}
        if first is None:
            first = rated
            print(f"{label}: {len(rated)} rows rated over {records} record(s) in {wall:.0f} s wall (the reference)")
            continue
        differ = sorted(k for k in rated if k in first and rated[k].rank != first[k].rank)
        print(
            f"{label}: {len(differ)} of {len(rated)} severity ranks differ from the reference ({wall:.0f} s wall)"
            + "".join(f"\n  {' / '.join(k)}: {first[k].rank} -> {rated[k].rank}" for k in differ)
        )
        for j, ref_ind in enumerate(next(iter(first.values())).indicators):
            dev = []
            for k, a in rated.items():
                if k in first and j < len(a.indicators):
                    x, y = first[k].indicators[j].value, a.indicators[j].value
                    dev.append((abs(y - x) / max(abs(x), 1e-12), k, x, y))
            if not dev:
                continue
            dev.sort(key=lambda d: -d[0])
            rel = np.array([d[0] for d in dev]) * 100
            worst = dev[0]
            print(
                f"  {ref_ind.indicator}: deviation median {np.median(rel):.2f} %, 90th percentile "
                f"{np.percentile(rel, 90):.2f} %, largest {rel[0]:.1f} % ({' / '.join(worst[1])}: "
                f"{worst[2]:.4g} -> {worst[3]:.4g})"
            )


TARGETS_S = {"paper campaign": 8.0, "records 20": 60.0}


def _timed_rpn(tree: Path, extra: list[str]) -> tuple[float, float, str]:
    """Run ``fmea rpn --severity vehicle EXTRA`` from ``tree`` in a fresh interpreter with a
    fresh store: (wall s, CPU s of the child, its CSV output)."""
    import resource
    import subprocess
    import tempfile

    code = f"import sys; sys.path.insert(0, {str(tree)!r}); from fmea.cli import main; sys.exit(main())"
    with tempfile.TemporaryDirectory(prefix="fmea-bench-") as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-c",
                code,
                "rpn",
                "--severity",
                "vehicle",
                *extra,
                "--store",
                str(Path(tmp) / "store.sqlite"),
                "--quiet",
                "--format",
                "csv",
            ],
            capture_output=True,
            text=True,
            cwd=tmp,
        )
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{tree}: fmea rpn failed: {proc.stderr.strip()[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.stdout


def targets(against: Path | None, repeats: int, with_records: bool) -> None:
    """The campaign figures beside their targets (see the module docstring)."""
    import os
    import statistics

    cases = [("paper campaign", [])] + ([("records 20", ["--records", "20"])] if with_records else [])
    trees = ([("before", against)] if against else []) + [("after", ROOT)]
    for name, extra in cases:
        walls: dict[str, list[float]] = {label: [] for label, _ in trees}
        cpus: dict[str, list[float]] = {label: [] for label, _ in trees}
        outputs: dict[str, str] = {}
        loads = []
        for _ in range(repeats):
            for label, tree in trees:  # alternately, so both see the same load
                loads.append(os.getloadavg()[0])
                wall, cpu, out = _timed_rpn(tree, extra)
                walls[label].append(wall)
                cpus[label].append(cpu)
                outputs[label] = out
        for label, _ in trees:
            w, c = statistics.median(walls[label]), statistics.median(cpus[label])
            print(
                f"{name:15s}: {label:6s} wall {w:7.1f} s (target <= {TARGETS_S[name]:g} s), CPU {c:7.1f} s "
                f"[{', '.join(f'{x:.1f}' for x in walls[label])}]"
            )
        if against:
            bw, aw = statistics.median(walls["before"]), statistics.median(walls["after"])
            bc, ac = statistics.median(cpus["before"]), statistics.median(cpus["after"])
            same = "the same worksheet" if outputs["before"] == outputs["after"] else "DIFFERENT worksheets"
            print(
                f"{name:15s}: before / after: wall x{bw / aw:.2f}, CPU x{bc / ac:.2f}; {same}; "
                f"load average {min(loads):.1f}-{max(loads):.1f} on {os.cpu_count()} cores"
            )
            print(
                f"{name:15s}: wall on an idle machine at this ratio from the 24-26 s (paper) / 145-260 s "
                f"(records 20) baseline: {'%.1f' % (25.0 / (bw / aw)) if name == 'paper campaign' else '%.0f' % (145.0 / (bw / aw))} s"
            )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--compare-paper", action="store_true", help="print severity matrices vs the paper's")
    ap.add_argument("--steady", action="store_true", help="print the Table 4 steady curving comparison")
    ap.add_argument(
        "--creep",
        default=DEFAULT_CREEP,
        help=f"the creep law of --steady and the campaign, she, fastsim[:GRID] or fastsim_table[:GRID] (default {DEFAULT_CREEP})",
    )
    ap.add_argument("--no-bench", action="store_true", help="skip the 30 s single-run benchmark")
    ap.add_argument(
        "--creep-cost",
        default=None,
        metavar="LAW,...",
        help="time the same runs with each creep law (e.g. she,fastsim,fastsim:8) and print the ratios",
    )
    ap.add_argument("--figures", metavar="DIR", default=None, help="write paper-style Figs. 9 and 10 (PNG) into DIR")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: cores, max 2)")
    ap.add_argument(
        "--records",
        type=int,
        default=0,
        metavar="N",
        help="run the N-record EN 14363 campaign (all rows x N seeds, references included) through "
        "the campaign runner with a temporary store, then rerun it on that store (default: off)",
    )
    ap.add_argument("--targets", action="store_true", help="time fmea rpn --severity vehicle against the targets")
    ap.add_argument(
        "--against",
        type=Path,
        default=None,
        metavar="OLD_TREE",
        help="with --targets: also time an earlier checkout, alternately, and print the ratios",
    )
    ap.add_argument("--repeats", type=int, default=1, metavar="N", help="with --targets: runs of each tree")
    ap.add_argument("--with-records", action="store_true", help="with --targets: also the 20-record campaign")
    ap.add_argument(
        "--step-study",
        default=None,
        metavar="SETTING,...",
        help="simulate a few runs with each integrator setting (fixed steps MS or CURVE_MS/TANGENT_MS, "
        "or tol=R adaptive) and print how the indicators move",
    )
    ap.add_argument(
        "--rank-step-study",
        default=None,
        metavar="SETTING,...",
        help="rate the worksheet (over --records N records) with each integrator setting (fixed steps "
        "CURVE_MS/TANGENT_MS, or tol=R adaptive) and print the rows whose severity rank differs "
        "from the first setting's and how far the ranked indicators move",
    )
    args = ap.parse_args()
    for option, value in (("--rank-step-study", args.rank_step_study), ("--step-study", args.step_study)):
        if value is None:
            continue
        items = value.split(",")
        try:
            for item in items:
                _integrator(item)
        except ValueError as exc:
            ap.error(
                f"{option}: {exc}: expected fixed steps CURVE_MS/TANGENT_MS or MS (between 0 and 10 ms) or "
                "tol=R (adaptive, 0 < R < 1), e.g. 1/0.75,2/1.5,tol=0.05"
            )
        if option == "--rank-step-study":
            rank_step_study(items, max(args.records, 1))
        else:
            step_study(items)
        return 0
    if args.targets:
        targets(args.against, args.repeats, args.with_records)
        return 0
    if args.creep_cost:
        creep_cost(args.creep_cost.split(","), max(args.repeats, 3))
        return 0
    if not args.no_bench:
        bench_single()
    if args.records:
        records_campaign(args.records, args.workers)
        return 0
    if args.steady and not (args.compare_paper or args.figures):
        steady(args.creep)
        return 0
    study, sim, by_key, _ = campaign(args.workers, args.creep)
    if args.compare_paper:
        compare_paper(study, sim, by_key)
    if args.figures:
        for path in figures(Path(args.figures), study, sim, by_key):
            print(f"wrote {path}")
    if args.steady:
        steady(args.creep)
    return 0


if __name__ == "__main__":
    sys.exit(main())
