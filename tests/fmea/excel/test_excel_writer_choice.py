"""The workbook is written by the toolkit's fast serialiser even where lxml is installed (FMPy
brings it), unless the user chose openpyxl's lxml writer with OPENPYXL_LXML."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

PROBE = "import lxml.etree, fmea.excel.export, openpyxl; print(openpyxl.LXML)"


def _probe(**env: str) -> str:
    environ = {k: v for k, v in os.environ.items() if k != "OPENPYXL_LXML"} | env
    proc = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, env=environ, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def test_the_standard_library_writer_is_used_with_lxml_installed():
    pytest.importorskip("lxml")
    assert _probe() == "False"


def test_a_users_choice_of_the_lxml_writer_is_kept():
    pytest.importorskip("lxml")
    assert _probe(OPENPYXL_LXML="True") == "True"
