"""Benchmark of the fault-tree engine on public Open-PSA MEF models (not a test).

    python benchmarks/fault_trees.py FOLDER_OF_OPEN_PSA_MODELS [--aralia]

For each model (``NAME.xml`` + ``NAME-basic-events.xml`` read as one model) it times the
exact top-event probability (BDD) and the minimal cut sets, cross-checks the exact value
by an independent method (inclusion–exclusion over the cut sets when there are few,
exhaustive state enumeration when there are few events, Monte Carlo with its confidence
interval otherwise), and compares side by side with

* ``dd.autoref`` (the pure-Python BDD of the ``dd`` package) building the same BDD under
  the same variable order, and
* the PyPI package ``faultree`` (BDD by ``dd.autoref``; its cut sets are limited to trees of
  at most 32 basic events), when it is importable — install it in a separate venv:
  ``python -m venv /tmp/ft-venv && /tmp/ft-venv/bin/pip install faultree defusedxml
  networkx numpy`` and run this script with that interpreter and ``PYTHONPATH=.``.

Each outside run is in a child process with a time limit (``--timeout``). The models are
another project's files: they are read from the folder given, never copied.

What each step of the engine buys is printed per model (``steps:``): the exact analysis
(BDD, probability, cut-set count and rare-event sum, from scratch in a child process) with
one diagram for the whole tree in plain depth-first order (the engine before modules), then
with modules, then with modules and the height-first variable order, then with each gate's
event children fixed below it as well (``fmea.faulttree.sibling_events``; the default), each
with its total diagram nodes, the nodes made on the way, seconds and the speed-up over the
first. At the end the ``fmea fta``
command is timed as a user runs it (a child process each) on baobab1 and CEA9601, against
the targets: ``--cut-sets`` (table and JSON) within 3x of the plain command on baobab1,
and CEA9601 within 10x of baobab1.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import subprocess
import sys
import time
from pathlib import Path

from fmea.faulttree import (
    cut_set_count,
    expand_ccf,
    mcub_probability,
    minimal_cut_sets,
    probability,
    rare_event_probability,
    variable_order,
)
from fmea.faulttree.analysis import compile_tree, compiled, families_of
from fmea.faulttree.mef import read_mef
from fmea.faulttree.montecarlo import (
    _evaluate,
    monte_carlo_probability,
    union_monte_carlo_probability,
)


def models(folder: Path, aralia: bool) -> list[tuple[str, list[Path]]]:
    out = []
    for path in sorted(folder.glob("*.xml")):
        if path.stem.endswith("-basic-events"):
            continue
        extra = folder / f"{path.stem}-basic-events.xml"
        out.append((path.stem, [path, extra] if extra.exists() else [path]))
    if aralia and (folder / "aralia").is_dir():
        out += [(f"aralia/{p.stem}", [p]) for p in sorted((folder / "aralia").glob("*.xml"))]
    return out


def fresh(ft):
    return ft.copy()


def timed(fn, *args, **kw):
    t = time.perf_counter()
    r = fn(*args, **kw)
    return r, time.perf_counter() - t


# ----------------------------------------------------------------- independent checks
def inclusion_exclusion(ft, cuts) -> float:
    """P(∪ C_i) by Sylvester–Poincaré over all subsets of cut sets (exact, 2^m terms)."""
    tree = expand_ccf(ft)
    p = {e: tree.graph.nodes[e]["probability"] for e in tree.basic_events}
    terms = []

    def rec(i, union, sign):
        for j in range(i, len(cuts)):
            u = union | cuts[j]
            terms.append(sign * math.prod(p[e] for e in u))
            rec(j + 1, u, -sign)

    rec(0, frozenset(), 1)
    return math.fsum(terms)


def exhaustive(ft, chunk_bits: int = 18) -> float:
    """Σ over all 2^n states of P(state)·top(state), vectorised with numpy (exact)."""
    import numpy as np

    tree = expand_ccf(ft)
    reach = tree.reachable()
    events = [e for e in tree.basic_events if e in reach]
    n = len(events)
    p = np.array([tree.graph.nodes[e]["probability"] for e in events])
    total = []
    size = 1 << n
    step = 1 << min(chunk_bits, n)
    for start in range(0, size, step):
        idx = np.arange(start, min(size, start + step), dtype=np.int64)
        bits = ((idx[None, :] >> np.arange(n)[:, None]) & 1).astype(bool)
        top = _evaluate(tree, {e: bits[i] for i, e in enumerate(events)}, idx.size)
        w = np.where(bits, p[:, None], 1.0 - p[:, None]).prod(axis=0)
        total.append(float(w[top].sum()))
    return math.fsum(total)


# ----------------------------------------------------------------- outside engines
def _dd_build(tree_and_order, queue):
    tree, order = tree_and_order
    from dd.autoref import BDD

    sys.setrecursionlimit(100_000)  # dd.autoref and prob() below recurse over the diagram
    t = time.perf_counter()
    bdd = BDD()
    bdd.configure(reordering=False)
    bdd.declare(*order)
    g = tree.graph
    val = {}
    stack = [(tree.top, False)]
    while stack:
        n, done = stack.pop()
        if n in val:
            continue
        d = g.nodes[n]
        if d["kind"] == "basic":
            val[n] = bdd.var(n)
            continue
        if d["kind"] == "house":
            val[n] = bdd.true if d["state"] else bdd.false
            continue
        if not done:
            stack.append((n, True))
            stack.extend((c, False) for c in d["children"] if c not in val)
            continue
        fs = [val[c] for c in d["children"]]
        t_ = d["type"]
        if t_ in ("and", "nand"):
            r = bdd.true
            for f in fs:
                r = r & f
        elif t_ in ("or", "nor"):
            r = bdd.false
            for f in fs:
                r = r | f
        elif t_ == "not":
            r = ~fs[0]
        elif t_ == "xor":
            r = bdd.false
            for f in fs:
                r = bdd.apply("xor", r, f)
        else:
            k = d["k"]
            row = [bdd.true] + [bdd.false] * k
            for i in range(len(fs) - 1, -1, -1):
                new = [bdd.true] * (k + 1)
                for j in range(1, k + 1):
                    new[j] = bdd.false if len(fs) - i < j else (fs[i] & row[j - 1]) | row[j]
                row = new
            r = row[k]
        val[n] = ~r if t_ in ("nand", "nor") else r
    root = val[tree.top]
    p = {e: tree.graph.nodes[e]["probability"] for e in order}
    memo = {}

    def prob(u):
        if u == bdd.true:
            return 1.0
        if u == bdd.false:
            return 0.0
        key = int(u)
        if key not in memo:
            hi, lo = u.high, u.low
            if u.negated:
                hi, lo = ~hi, ~lo
            pv = p[u.var]
            memo[key] = pv * prob(hi) + (1 - pv) * prob(lo)
        return memo[key]

    value = prob(root)
    queue.put((time.perf_counter() - t, value, len(bdd)))


def _flat_json(tree):
    """The tree in faultree's flat JSON format (reachable nodes only)."""
    reach = tree.reachable()
    g = tree.graph
    ft_nodes, be_nodes = [], []
    for n in reach:
        d = g.nodes[n]
        if d["kind"] == "basic":
            be_nodes.append({"label": n, "prob": d["probability"]})
        elif d["kind"] == "house":
            be_nodes.append({"label": n, "prob": 1.0 if d["state"] else 0.0})
        else:
            kind = {"and": "AND", "or": "OR", "atleast": "K_OF_N"}[d["type"]]
            node = {"label": n, "gate": kind, "branches": list(d["children"])}
            if kind == "K_OF_N":
                node["k"] = d["k"]
            ft_nodes.append(node)
    return {"ft_nodes": ft_nodes, "be_nodes": be_nodes}


def _faultree_run(args, queue):
    tree_json, order, want_cuts = args
    import faultree

    order = order + [n["label"] for n in tree_json["be_nodes"] if n["label"] not in set(order)]
    t = time.perf_counter()
    compiled_tree = faultree.compile_tree(tree_json, order, include_expressions=False)
    q = faultree.quantify_compiled(compiled_tree)
    p = float(q[compiled_tree.tree["id"]])
    t_prob = time.perf_counter() - t
    cuts = None
    t_cuts = None
    if want_cuts:
        t = time.perf_counter()
        res = faultree.minimal_cut_sets(tree_json, max_order=32, max_candidates=10**7, max_sets=10**6)
        t_cuts = time.perf_counter() - t
        cuts = (len(res.get("cut_sets", res.get("minimal_cut_sets", []))), res.get("complete"))
    queue.put((t_prob, p, t_cuts, cuts))


def in_child(fn, arg, timeout):
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    proc = ctx.Process(target=fn, args=(arg, q))
    proc.start()
    proc.join(timeout)
    if proc.is_alive():
        proc.terminate()
        proc.join()
        return "timeout"
    if proc.exitcode != 0 or q.empty():
        return f"failed (exit {proc.exitcode})"
    return q.get()


# ----------------------------------------------------------------- engine steps
def exact_analysis(ft, modules: bool, heuristic: str, fix_siblings: bool):
    """Compile, probability, cut-set count and rare-event sum from scratch: (P, count,
    total BDD nodes, nodes made on the way, seconds)."""
    t = time.perf_counter()
    c = compile_tree(ft, modules=modules, heuristic=heuristic, fix_siblings=fix_siblings)
    made = len(c.bdd)
    p = c.probability()
    fam = families_of(c)
    n = fam.count()
    fam.rare_event()
    return p, n, c.node_count, made, time.perf_counter() - t


def steps_line(ft, timeout: float) -> str:
    cells = []
    base = None
    for label, modules, heuristic, fix in (
        ("one diagram, depth-first", False, "dfs", False),
        ("+ modules", True, "dfs", False),
        ("+ height order", True, "height", False),
        ("+ sibling events", True, "height", True),
    ):
        r = in_child(_steps_child, (ft, modules, heuristic, fix), timeout)
        if not isinstance(r, tuple):
            cells.append(f"{label} {r}")
            continue
        p, n, nodes, made, secs = r
        base = secs if base is None else base
        cells.append(f"{label} {nodes} nodes ({made} made) {secs:.2f}s (x{base / secs:.1f}) P {p:.6e} MCS {n}")
    return "   steps: " + " | ".join(cells)


def _steps_child(arg, queue):
    queue.put(exact_analysis(*arg))


def cli_seconds(files, *extra) -> float:
    t = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "fmea.cli", "fta", *map(str, files), *extra], check=True, stdout=subprocess.DEVNULL
    )
    return time.perf_counter() - t


def cli_targets(folder: Path) -> None:
    bao = [folder / "baobab1.xml", folder / "baobab1-basic-events.xml"]
    cea = [folder / "CEA9601.xml", folder / "CEA9601-basic-events.xml"]
    if not all(f.exists() for f in bao + cea):
        return
    plain = cli_seconds(bao)
    table = cli_seconds(bao, "--cut-sets")
    js = cli_seconds(bao, "--cut-sets", "--format", "json")
    big = cli_seconds(cea)
    print("\n# fmea fta as run by a user (child processes, back to back)")
    print(f"baobab1                          {plain:7.2f}s")
    print(f"baobab1 --cut-sets               {table:7.2f}s  {table / plain:5.1f}x plain  (target <= 3x)")
    print(f"baobab1 --cut-sets --format json {js:7.2f}s  {js / plain:5.1f}x plain  (target <= 3x)")
    print(f"CEA9601                          {big:7.2f}s  {big / plain:5.1f}x baobab1 (target <= 10x)")


# ----------------------------------------------------------------- main
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--aralia", action="store_true", help="also the models in FOLDER/aralia")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per outside-engine run")
    ap.add_argument("--mc-samples", type=int, default=20_000)
    ap.add_argument(
        "--list-limit",
        type=int,
        default=200_000,
        help="list the cut sets when there are at most this many, else list order <= 4",
    )
    ap.add_argument("--only", nargs="*", default=None, help="model names to run")
    ap.add_argument("--no-steps", action="store_true", help="skip the per-step comparison")
    ap.add_argument("--no-cli", action="store_true", help="skip timing the fmea fta command")
    a = ap.parse_args(argv)
    try:
        import faultree  # noqa: F401  (only whether it imports)

        have_faultree = True
    except ImportError:
        have_faultree = False
    try:
        import dd.autoref  # noqa: F401  (only whether it imports)

        have_dd = True
    except ImportError:
        have_dd = False
    print(f"# outside engines: dd.autoref {'yes' if have_dd else 'no'}, faultree {'yes' if have_faultree else 'no'}")
    rows = []
    for name, files in models(a.folder, a.aralia):
        if a.only and name not in a.only:
            continue
        (model, _ignored), t_read = timed(read_mef, files)
        for ft in model.trees:
            ft = fresh(ft)
            p, t_prob = timed(probability, ft)
            c = compiled(ft)
            bdd_nodes = c.node_count
            n_cuts, t_count = timed(cut_set_count, ft)
            order_lim = None if n_cuts <= a.list_limit else 4
            cuts, t_list = timed(minimal_cut_sets, ft, max_order=order_lim)
            rare = rare_event_probability(ft)
            mcub = mcub_probability(ft) if n_cuts <= a.list_limit else float("nan")
            # independent check
            n_ev = len([e for e in c.events])
            if ft.is_coherent and n_cuts <= 16:
                ref, t_ref = timed(inclusion_exclusion, ft, cuts)
                check = f"incl-excl {ref:.6e} rel.diff {abs(ref - p) / max(p, 1e-300):.1e} ({t_ref:.2f}s)"
            elif n_ev <= 22:
                ref, t_ref = timed(exhaustive, ft)
                check = f"exhaustive 2^{n_ev} {ref:.6e} rel.diff {abs(ref - p) / max(p, 1e-300):.1e} ({t_ref:.1f}s)"
            else:
                if p > 1e-2:
                    mc, t_mc = timed(monte_carlo_probability, ft, 20 * a.mc_samples, bias=1.0)
                    kind = "MC"
                else:
                    mc, t_mc = timed(union_monte_carlo_probability, ft, a.mc_samples)
                    kind = "KLM-MC"
                z = (mc.estimate - p) / mc.std_error if mc.std_error > 0 else float("nan")
                check = (
                    f"{kind} {mc.estimate:.6e} ± {mc.std_error:.1e} (n={mc.samples}), "
                    f"z={z:+.2f} {'inside' if abs(z) <= 3 else 'OUTSIDE'} 3σ ({t_mc:.1f}s)"
                )
            print(
                f"\n== {name}: top {ft.top}, {len(ft.gates)} gates, {len(ft.basic_events)} basic events "
                f"({n_ev} after CCF expansion), {'coherent' if ft.is_coherent else 'non-coherent'}"
            )
            print(
                f"   read {t_read:.3f}s | exact P {p:.6e} by BDD ({bdd_nodes} nodes, "
                f"{c.module_count} modules) in {t_prob:.3f}s"
            )
            print(
                f"   minimal cut sets {n_cuts} counted in {t_count:.3f}s; listed "
                f"{len(cuts)}{'' if order_lim is None else f' (order <= {order_lim})'} in {t_list:.3f}s"
            )
            print(f"   rare-event {rare:.6e}  MCUB {mcub:.6e}")
            print(f"   check: {check}")
            if not a.no_steps:
                print(steps_line(ft, a.timeout))
            order = variable_order(c.tree)
            row = {"model": name, "ours_prob_s": t_prob, "ours_cuts_s": t_count + t_list}
            if have_dd:
                r = in_child(_dd_build, (c.tree, order), a.timeout)
                if isinstance(r, tuple):
                    t_dd, p_dd, size_dd = r
                    print(
                        f"   dd.autoref same order: P {p_dd:.6e} in {t_dd:.3f}s "
                        f"(ratio dd/ours {t_dd / t_prob:.1f}x), {size_dd} nodes in its manager"
                    )
                    row["dd_prob_s"] = t_dd
                else:
                    print(
                        f"   dd.autoref same order: {r} (> {a.timeout:.0f}s)"
                        if r == "timeout"
                        else f"   dd.autoref: {r}"
                    )
                    row["dd_prob_s"] = r
            if have_faultree:
                coherent_simple = all(
                    c.tree.graph.nodes[g].get("type") in ("and", "or", "atleast")
                    for g in c.tree.reachable()
                    if c.tree.kind(g) == "gate"
                )
                if not coherent_simple:
                    print("   faultree: skipped (no NOT/NAND/NOR gates in faultree)")
                else:
                    want_cuts = n_ev <= 32
                    r = in_child(_faultree_run, (_flat_json(c.tree), order, want_cuts), a.timeout)
                    if isinstance(r, tuple):
                        t_ft, p_ft, t_fc, fc = r
                        line = f"   faultree: P {p_ft:.6e} in {t_ft:.3f}s (ratio faultree/ours {t_ft / t_prob:.1f}x)"
                        if fc is not None:
                            line += (
                                f"; cut sets {fc[0]} (complete={fc[1]}) in {t_fc:.2f}s (ratio "
                                f"{t_fc / max(t_count + t_list, 1e-6):.0f}x)"
                            )
                        else:
                            line += "; cut sets: not available (> 32 basic events)"
                        print(line)
                        row["faultree_prob_s"] = t_ft
                    else:
                        print(f"   faultree: {r}" + (f" (> {a.timeout:.0f}s)" if r == "timeout" else ""))
                        row["faultree_prob_s"] = r
            rows.append(row)
            sys.stdout.flush()
    print("\n# summary: seconds for the exact probability (ratios vs this engine)")
    print(f"{'model':<22}{'ours':>10}{'dd.autoref':>14}{'ratio':>9}{'faultree':>12}{'ratio':>9}")
    for r in rows:

        def cell(key, r=r):
            v = r.get(key)
            if isinstance(v, float):
                return f"{v:>12.3f}", f"{v / r['ours_prob_s']:>8.1f}x"
            return f"{str(v or '-'):>12}", f"{'':>9}"

        d, dr = cell("dd_prob_s")
        f, fr = cell("faultree_prob_s")
        print(f"{r['model']:<22}{r['ours_prob_s']:>10.3f}  {d}{dr}{f}{fr}")
    if not a.no_cli:
        cli_targets(a.folder)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
