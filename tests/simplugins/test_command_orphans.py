"""SIGKILL of ``fmea rpn`` while the command plugin's program runs: nothing it started survives (within
seconds), and the temporary folder the killed process could not remove is removed by the next
run.

Before, the command plugin's program (in a session of its own) and anything it started kept
running after the toolkit was killed, and a hung FMU's worker stayed at 100 % CPU with init as
its parent; their ``fmea-command-*`` / ``fmea-fmu-*`` folders stayed in the temporary folder
for good. Modelled on vehicle/test_simulator_orphans.py; the FMU's worker is fmu/test_worker_orphans.py; each test uses a temporary folder of its own
(``TMPDIR``), so other processes' folders are never looked at.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from orphans import children, env, fmea, kill_and_check, rerun_cleans, small_study, wait_for

#: The program: with a file ``fast`` beside it, it answers at once; otherwise it starts a
#: grandchild that leaves the session (setsid, then a second fork), logs both pids, and hangs.
HANG_PY = """
import os, sys, time
log = sys.argv[1]
if os.path.exists(os.path.join(os.path.dirname(os.path.abspath(__file__)), "fast")):
    sys.stdin.read()
    print('{"indicators": {"y_over_q": [0.1], "track_shift_force_kN": [10.0]}}')
    sys.exit(0)
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        open(os.path.join(log, "grandchild-%d" % os.getpid()), "w").close()
        time.sleep(600)
    os._exit(0)
open(os.path.join(log, "program-%d" % os.getpid()), "w").close()
time.sleep(600)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the kill test reads /proc")
def test_a_killed_fmea_takes_the_command_program_and_its_escaped_grandchild_along(tmp_path):
    study = small_study(tmp_path / "study")
    logs = tmp_path / "logs"
    logs.mkdir()
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    (study / "hang.py").write_text(HANG_PY)
    with open(study / "study.toml", "a") as fh:
        fh.write(
            f'\n[simulators.command]\nprogram = {sys.executable!r}\nargs = ["hang.py", {str(logs)!r}]\n'
            "timeout_s = 600\n"
        )
    store = str(tmp_path / "store.sqlite")
    child = subprocess.Popen(
        fmea("rpn", str(study), "--severity", "command", "--store", store, "--quiet"),
        env=env(tmpdir),
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    pids: set[int] = set()
    try:
        wait_for(lambda: len(list(logs.iterdir())) == 2, "the program and its grandchild", child)
        program = int(next(logs.glob("program-*")).name.split("-")[1])
        grandchild = int(next(logs.glob("grandchild-*")).name.split("-")[1])
        guard = int(Path(f"/proc/{program}/stat").read_text().rsplit(")", 1)[1].split()[1])
        pids = {program, grandchild, guard}
        assert guard in children(child.pid)  # the program runs under the guard, fmea's child
        assert list(tmpdir.glob("fmea-command-*")), "the run's folder"
    finally:
        if child.poll() is None:
            kill_and_check(child, pids)
    left = list(tmpdir.glob("fmea-command-*"))
    assert left, "the killed fmea could not remove its run's folder"

    # the next run (the program answers at once now) removes the folder the killed one left
    (study / "fast").touch()
    rerun_cleans(study, "command", store, tmpdir, tmp_path, "fmea-command-*")
