"""The command line imports only what its command uses, and lists the others from one table."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

import pytest

from fmea.commands import ALL, CORE_COMMANDS, build_parser, command_named


def _sub(parser: argparse.ArgumentParser) -> argparse._SubParsersAction:
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))


def test_each_listed_help_line_is_the_one_its_command_registers() -> None:
    registered = {a.dest: a.help for a in _sub(build_parser(command=ALL))._choices_actions}
    for name, (_, help_text) in CORE_COMMANDS.items():
        assert registered[name] == help_text, name


def test_help_lists_every_command_in_order_with_the_plugins() -> None:
    listed = [a.dest for a in _sub(build_parser(command=None))._choices_actions]
    assert listed[: len(CORE_COMMANDS)] == list(CORE_COMMANDS)
    assert {"simulate", "bench-actuator"} <= set(listed)  # the bundled plugins' commands


def test_a_core_command_registers_itself_only() -> None:
    sub = _sub(build_parser(command="fta"))
    assert any(a.option_strings == ["--limit-order"] for a in sub.choices["fta"]._actions)
    assert [a.option_strings for a in sub.choices["rpn"]._actions] == []  # listed by name only
    assert "simulate" not in sub.choices  # plugins are not looked up for a core command


@pytest.mark.parametrize(
    "argv, name",
    [
        ([], None),
        (["--help"], None),
        (["--version"], None),
        (["fta", "x.xml"], "fta"),
        (["simulate", "--scheme", "A1"], "simulate"),
    ],
)
def test_the_command_is_the_first_argument_unless_an_option(argv, name) -> None:
    assert command_named(argv) == name


HEAVY = (
    "networkx",
    "numpy",
    "pandas",
    "scipy",
    "matplotlib",
    "openpyxl",
    "jinja2",
    "numba",
    "fmea.severity",
    "fmea.model",
    "fmea.analysis",
    "importlib.metadata",
)


def _imported(*argv: str) -> set[str]:
    code = (
        "import sys, runpy\nsys.argv = ['fmea', *sys.argv[1:]]\n"
        "try:\n    runpy.run_module('fmea.cli', run_name='__main__')\nexcept SystemExit:\n    pass\n"
        "print(' '.join(sys.modules), file=sys.stderr)"
    )
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True)
    return set(done.stderr.strip().splitlines()[-1].split())


def test_help_imports_nothing_heavy() -> None:
    loaded = _imported("--help")
    assert not {m for m in loaded for h in HEAVY if m == h or m.startswith(h + ".")}


def test_fta_imports_neither_the_campaign_nor_severity_nor_networkx(tmp_path) -> None:
    model = tmp_path / "t.xml"
    model.write_text("""<opsa-mef><define-fault-tree name="t">
      <define-gate name="top"><and><basic-event name="a"/><basic-event name="b"/></and></define-gate>
      <define-basic-event name="a"><float value="0.1"/></define-basic-event>
      <define-basic-event name="b"><float value="0.2"/></define-basic-event>
    </define-fault-tree></opsa-mef>""")
    loaded = _imported("fta", str(model), "--cut-sets", "--importance")
    assert "fmea.faulttree.cli_fta" in loaded
    assert not {m for m in loaded for h in HEAVY if m == h or m.startswith(h + ".")}
    # nor what only some of its outputs need or its records could do without: shutil
    # (argparse's terminal width), hashlib (the digest of a long MEF file name), json (the
    # JSON format), dataclasses and inspect
    assert not loaded & {"shutil", "hashlib", "json", "dataclasses", "inspect"}


@pytest.mark.parametrize(
    ("columns", "expected"),
    [("57", 57), ("0", 80), ("wide", 80), (None, 80)],  # not a terminal under pytest: 80
)
def test_help_width_is_the_terminal_width_or_80(monkeypatch, columns, expected) -> None:
    from fmea.commands import terminal_columns

    if columns is None:
        monkeypatch.delenv("COLUMNS", raising=False)
    else:
        monkeypatch.setenv("COLUMNS", columns)
    monkeypatch.setattr(sys, "__stdout__", None)  # no terminal to ask
    assert terminal_columns() == expected


def test_help_lines_fit_the_columns_asked_for() -> None:
    """``COLUMNS=50 fmea fta --help``: argparse wraps at COLUMNS - 2."""
    env = {**os.environ, "COLUMNS": "50"}
    done = subprocess.run(
        [sys.executable, "-m", "fmea.cli", "fta", "--help"], capture_output=True, text=True, env=env, check=True
    )
    lines = done.stdout.splitlines()
    assert len(lines) > 10
    assert max(len(line) for line in lines) <= 48
