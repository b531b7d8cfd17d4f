"""The console script: main's exit status, and the collector frozen only once main has
returned (in a fresh interpreter: freezing the test process would keep its garbage)."""

from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import gc, sys
from fmea import cli
seen = []
real_main = cli.main
def main():
    seen.append(gc.get_freeze_count())  # nothing frozen while the command runs
    return real_main()
cli.main = main
sys.argv = ["fmea", *sys.argv[1:]]
code = cli.console()
print(code, seen[0], gc.get_freeze_count() > 0)
"""


def _console(*args: str) -> list[str]:
    done = subprocess.run([sys.executable, "-c", SCRIPT, *args], capture_output=True, text=True, timeout=120)
    return done.stdout.split()[-3:]


def test_console_returns_main_status_and_freezes_the_collector_after_it():
    assert _console("occurrence", "--format", "csv") == ["0", "0", "True"]


def test_console_returns_a_user_error_status(tmp_path):
    missing = tmp_path / "no-such-study"
    assert _console("occurrence", str(missing)) == ["2", "0", "True"]
