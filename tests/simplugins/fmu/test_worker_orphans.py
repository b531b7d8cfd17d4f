"""SIGKILL of ``fmea rpn`` while a hung FMU's worker runs: nothing it started survives, and the
unpacked FMU's folder the killed process could not remove is left for the next run to remove
(the command plugin's case: ../test_command_orphans.py)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmu_study import fmus  # noqa: F401 - the fixture
from orphans import children, env, fmea, kill_and_check, rerun_cleans, small_study, wait_for


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the kill test reads /proc")
def test_a_killed_fmea_takes_a_hung_fmus_worker_along(tmp_path, fmus):
    from fmu_study import configure

    study = small_study(tmp_path / "study")
    shutil.copy(fmus["2.0"], study / "bogie.fmu")
    configure(study, "bogie.fmu", extra="timeout_s = 600.0")
    with open(study / "study.toml", "a") as fh:
        fh.write("\n[simulators.fmu.parameters]\nhang = 1\n")  # the FMU loops for ever in its first step
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    store = str(tmp_path / "store.sqlite")
    child = subprocess.Popen(
        fmea("rpn", str(study), "--severity", "fmu", "--store", store, "--quiet"),
        env=env(tmpdir),
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    ticks = os.sysconf("SC_CLK_TCK")

    def spinning_worker() -> int | None:
        for pid in children(child.pid):
            try:
                cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
                fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            # in the FMU's endless loop: it has used a second of CPU time (utime + stime)
            if b"simplugins.fmu.worker" in cmdline and int(fields[11]) + int(fields[12]) >= ticks:
                return pid
        return None

    worker = None
    try:
        wait_for(lambda: spinning_worker() is not None, "the FMU's worker in its endless loop", child)
        worker = spinning_worker()
        assert list(tmpdir.glob("fmea-fmu-*")), "the unpacked FMU's folder"
    finally:
        if child.poll() is None:
            kill_and_check(child, {worker} if worker else set())
    assert list(tmpdir.glob("fmea-fmu-*")), "the killed fmea could not remove the unpacked FMU"

    # the next run (an FMU that does not hang) removes the folder the killed one left, and its own
    (study / "study.toml").write_text((study / "study.toml").read_text().replace("hang = 1", "hang = 0"))
    rerun_cleans(study, "fmu", store, tmpdir, tmp_path, "fmea-fmu-*")
