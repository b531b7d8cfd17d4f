"""Helpers of the kill tests (SIGKILL of ``fmea`` while a simulator runs): a small study, a child
``fmea`` that imports this worktree, and its process tree read from ``/proc``."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

#: The checkout the child processes import (tests/simplugins/ is two levels down).
WORKTREE = Path(__file__).resolve().parents[2]


def alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie (an orphan whose reaper is slow)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        pass
    else:
        return state not in ("Z", "X")
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def small_study(dest: Path) -> Path:
    """The bundled study with the passive vehicle and scheme A1 only (12 runs, not 132)."""
    from fmea.resources import bundled_study_path

    shutil.copytree(bundled_study_path(), dest)
    text = (dest / "schemes.toml").read_text()
    blocks = text.split("\n[schemes.")
    keep = [blocks[0]] + [b for b in blocks[1:] if b.startswith(("passive]", "A1]"))]
    (dest / "schemes.toml").write_text("\n[schemes.".join(keep))
    (dest / "reference-results.toml").unlink()  # it names the other schemes
    return dest


def env(tmpdir: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(WORKTREE), env.get("PYTHONPATH", "")])
    env["TMPDIR"] = str(tmpdir)
    return env


def fmea(*args: str) -> list[str]:
    return [sys.executable, "-c", "import sys; from fmea.cli import main; sys.exit(main())", *args]


def children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(entry.name))
            except (OSError, IndexError, ValueError):
                continue
    return out


def wait_for(condition, what: str, child: subprocess.Popen, limit_s: float = 120.0) -> None:
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline and child.poll() is None:
        if condition():
            return
        time.sleep(0.02)
    raise AssertionError(
        f"{what} was not seen (fmea exit {child.poll()}): {child.stderr.read() if child.poll() is not None else ''}"
    )


def kill_and_check(child: subprocess.Popen, pids: set[int]) -> None:
    child.send_signal(signal.SIGKILL)
    child.wait(timeout=30)
    assert child.returncode == -signal.SIGKILL
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline and any(alive(p) for p in pids):
        time.sleep(0.05)
    survivors = sorted(p for p in pids if alive(p))
    for p in survivors:  # leave nothing behind even when the test fails
        os.kill(p, signal.SIGKILL)
    assert not survivors, f"processes outlived the killed fmea: {survivors}"


def rerun_cleans(study: Path, severity: str, store: str, tmpdir: Path, cwd: Path, leftovers: str) -> None:
    """``fmea rpn`` on ``study`` once more with ``severity``: it succeeds and removes the folders
    matching ``leftovers`` in ``tmpdir`` that a killed run left, and its own."""
    proc = subprocess.run(
        fmea("rpn", str(study), "--severity", severity, "--store", store, "--quiet"),
        env=env(tmpdir),
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert not list(tmpdir.glob(leftovers))
