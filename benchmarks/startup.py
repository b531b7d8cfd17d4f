"""Start-up and small-tree cost of the command line, against SCRAM (not a test).

    python benchmarks/startup.py [--models FOLDER] [--repeats 7] [--against OLD_CHECKOUT]

Every figure is a whole process (what a user waits for), the median of ``--repeats`` runs, each
command run in turn with the others so that load on the machine falls on all of them alike, with
Python's bytecode caches in place as an installed package has them:

* ``python -c pass`` (the interpreter alone), ``fmea --help``, ``fmea fta --help`` and
  ``fmea occurrence`` (the bundled study), with the start-up over the interpreter;
* ``fmea fta MODEL`` (exact probability, cut-set count, rare-event and MCUB values) against
  ``scram MODEL --probability true`` (its products and probability, written as its XML report)
  on the small public Open-PSA models of ``--models`` (``NAME.xml`` with ``NAME-basic-events.xml``
  when present), and ``fmea fta --limit-order 4`` against ``scram --limit-order 4`` on CEA9601,
  both with the probability (``fmea fta`` always gives the exact one: the like-for-like run) and
  SCRAM's products alone.
  SCRAM is the Debian package ``scram``; without it those rows are left out.

With ``--against OLD_CHECKOUT`` each ``fmea`` command also runs from that checkout (first on
``PYTHONPATH``), alternately with this one, and the ratio old/new is printed. The targets are
printed with their verdicts: ``fmea --help`` at most 80 ms over the interpreter, ``fmea fta``
within 1.5x SCRAM on the small models and at most SCRAM's time on CEA9601 with order 4.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SMALL = (
    "baobab1",
    "baobab2",
    "chinese",
    "200_event",
    "BSCU",
    "HIPPS",
    "lift",
    "three_motor",
    "two_train",
    "beta_factor_ccf",
    "alpha_factor_ccf",
    "mgl_ccf",
)


def _model_files(folder: Path, name: str) -> list[str] | None:
    main = folder / f"{name}.xml"
    if not main.is_file():
        return None
    extra = folder / f"{name}-basic-events.xml"
    return [str(main), *([str(extra)] if extra.is_file() else [])]


def _wall(cmd: list[str], env: dict[str, str], cwd: str) -> float:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    elapsed = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({done.returncode}): {done.stderr.decode(errors='replace')[-400:]}")
    return elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--models", default=None, help="folder of public Open-PSA MEF models (baobab1.xml …)")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--against", default=None, metavar="OLD_CHECKOUT")
    args = ap.parse_args()

    work = tempfile.mkdtemp(prefix="fmea-startup-")
    py = sys.executable
    fmea = [py, "-m", "fmea.cli"]
    # Python's bytecode caches, as an installed package has them (pip compiles them at install;
    # an editable checkout writes them at first import): the untimed first run writes them. A
    # machine that sets PYTHONDONTWRITEBYTECODE would otherwise compile every module from
    # source in every timed run.
    base_env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    new_env = dict(base_env)
    new_env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])
    trees = {"new": new_env}
    if args.against:
        old_env = dict(base_env)
        old_env["PYTHONPATH"] = os.pathsep.join(
            [str(Path(args.against).resolve()), *filter(None, [os.environ.get("PYTHONPATH")])]
        )
        trees["old"] = old_env
    scram = shutil.which("scram")

    # (row label, kind, argv): kind "fmea" runs in each tree, "plain" once
    jobs: list[tuple[str, str, list[str]]] = [
        ("python -c pass", "plain", [py, "-c", "pass"]),
        ("fmea --help", "fmea", [*fmea, "--help"]),
        ("fmea fta --help", "fmea", [*fmea, "fta", "--help"]),
        ("fmea occurrence", "fmea", [*fmea, "occurrence", "--format", "csv"]),
    ]
    pairs: list[tuple[str, str]] = []  # (fmea row, scram row) compared
    if args.models:
        folder = Path(args.models)
        for name in SMALL:
            files = _model_files(folder, name)
            if not files:
                continue
            jobs.append((f"fmea fta {name}", "fmea", [*fmea, "fta", *files]))
            if scram:
                jobs.append(
                    (
                        f"scram {name}",
                        "plain",
                        [scram, *files, "--probability", "true", "-o", os.path.join(work, f"{name}.xml")],
                    )
                )
                pairs.append((f"fmea fta {name}", f"scram {name}"))
        files = _model_files(folder, "CEA9601")
        if files:
            jobs.append(("fmea fta CEA9601 --limit-order 4", "fmea", [*fmea, "fta", *files, "--limit-order", "4"]))
            if scram:  # fmea fta always gives the exact probability: SCRAM's like-for-like run computes it too
                jobs.append(
                    (
                        "scram CEA9601 -l 4 --probability",
                        "plain",
                        [
                            scram,
                            *files,
                            "--limit-order",
                            "4",
                            "--probability",
                            "true",
                            "-o",
                            os.path.join(work, "cea-p.xml"),
                        ],
                    )
                )
                jobs.append(
                    (
                        "scram CEA9601 -l 4 (products only)",
                        "plain",
                        [scram, *files, "--limit-order", "4", "-o", os.path.join(work, "cea.xml")],
                    )
                )
                pairs.append(("fmea fta CEA9601 --limit-order 4", "scram CEA9601 -l 4 --probability"))
                pairs.append(("fmea fta CEA9601 --limit-order 4", "scram CEA9601 -l 4 (products only)"))

    times: dict[tuple[str, str], list[float]] = {}
    for _label, kind, cmd in jobs:  # one untimed run each: page cache, compiled kernels
        for _tree, env in trees.items() if kind == "fmea" else [("-", new_env)]:
            _wall(cmd, env, work)
    for _ in range(args.repeats):
        for label, kind, cmd in jobs:
            for tree, env in trees.items() if kind == "fmea" else [("-", new_env)]:
                times.setdefault((label, tree), []).append(_wall(cmd, env, work))
    med = {key: statistics.median(v) for key, v in times.items()}
    base = med[("python -c pass", "-")]

    print(f"whole-process medians of {args.repeats} alternating runs, ms (start-up = over python -c pass)")
    print("bytecode caches written by the untimed first run and used (PYTHONDONTWRITEBYTECODE unset)")
    print(f"{'command':36} {'new':>9} {'start-up':>9}" + (f" {'old':>9} {'old/new':>8}" if args.against else ""))
    for label, kind, _ in jobs:
        if kind == "plain":
            print(f"{label:36} {med[(label, '-')] * 1e3:9.1f}")
            continue
        new = med[(label, "new")]
        line = f"{label:36} {new * 1e3:9.1f} {(new - base) * 1e3:9.1f}"
        if args.against:
            old = med[(label, "old")]
            line += f" {old * 1e3:9.1f} {old / new:8.2f}"
        print(line)
    help_over = (med[("fmea --help", "new")] - base) * 1e3
    print(
        f"target fmea --help <= 80 ms over the interpreter: {help_over:.0f} ms -> {'met' if help_over <= 80 else 'missed'}"
    )
    for fm, sc in pairs:
        ratio = med[(fm, "new")] / med[(sc, "-")]
        limit = 1.0 if "CEA9601" in fm else 1.5
        print(f"target {fm} <= {limit}x {sc}: {ratio:.2f}x -> {'met' if ratio <= limit else 'missed'}")
    if pairs:
        worst = max((med[(fm, "new")] / med[(sc, "-")], fm) for fm, sc in pairs if "CEA9601" not in fm)
        print(f"worst small model: {worst[1]} at {worst[0]:.2f}x SCRAM")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
