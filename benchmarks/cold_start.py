"""README command 1 on a first run against a warm one: what compiling costs (not a test).

    python benchmarks/cold_start.py [--repeats 1] [--against OLD_CHECKOUT]

A first run after an install compiles the vehicle's kernel (numba) and builds the contact
lookup table; later runs load both from their caches (the package's ``__pycache__``). Each
round clones this checkout's HEAD into a new folder — no ``__pycache__`` anywhere, so nothing
compiled or cached — and runs ``fmea run --out DIR`` there twice with the interpreter running
this script (put first on ``PYTHONPATH``), each time with a new empty ``XDG_CACHE_HOME`` so
that both runs simulate every run (no results store carried over), and with Python's bytecode
caches written (``PYTHONDONTWRITEBYTECODE`` unset): the first is the cold run, which compiles the
package's bytecode too, the second the warm one. It prints wall and CPU time of each and the difference, against
the target: the cold run within 10 s of the warm one. With ``--against`` each round does the
same for that checkout, alternately.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _clone(source: Path, dest: Path) -> Path:
    subprocess.run(["git", "clone", "-q", "--no-hardlinks", str(source), str(dest)], check=True)
    return dest


def _run(tree: Path, work: Path, tag: str) -> tuple[float, float]:
    """(wall s, CPU s of the process and its children) of README command 1 from ``tree``."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree)
    env["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="xdg-", dir=work)
    env.pop("NUMBA_CACHE_DIR", None)
    # Python's bytecode caches as a user's machine has them: the first run writes the package's,
    # the warm run loads them (a machine that sets this would compile every module in every run)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    out = work / f"out-{tag}"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "fmea.cli", "run", "--out", str(out), "--force"],
        env=env,
        cwd=work,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"fmea run from {tree} failed: {done.stderr[-500:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--against", default=None, metavar="OLD_CHECKOUT")
    args = ap.parse_args()
    trees = {"new": ROOT}
    if args.against:
        trees["old"] = Path(args.against).resolve()
    results: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for r in range(args.repeats):
        for name, source in trees.items():
            work = Path(tempfile.mkdtemp(prefix=f"fmea-cold-{name}-"))
            try:
                tree = _clone(source, work / "src")
                for kind in ("cold", "warm"):
                    results.setdefault((name, kind), []).append(_run(tree, work, f"{kind}{r}"))
            finally:
                shutil.rmtree(work, ignore_errors=True)
    print(f"README command 1 (fmea run), medians of {args.repeats} round(s); each run simulates every run")
    print(
        f"{'tree':5} {'cold wall':>10} {'warm wall':>10} {'cold-warm':>10} {'cold CPU':>9} {'warm CPU':>9} {'CPU diff':>9}"
    )
    for name in trees:
        cw = statistics.median(w for w, _ in results[(name, "cold")])
        ww = statistics.median(w for w, _ in results[(name, "warm")])
        cc = statistics.median(c for _, c in results[(name, "cold")])
        wc = statistics.median(c for _, c in results[(name, "warm")])
        print(f"{name:5} {cw:10.1f} {ww:10.1f} {cw - ww:10.1f} {cc:9.1f} {wc:9.1f} {cc - wc:9.1f}")
    cw = statistics.median(w for w, _ in results[("new", "cold")])
    ww = statistics.median(w for w, _ in results[("new", "warm")])
    print(f"target: the first run within 10 s of a warm one: {cw - ww:.1f} s -> {'met' if cw - ww <= 10 else 'missed'}")


if __name__ == "__main__":
    main()
