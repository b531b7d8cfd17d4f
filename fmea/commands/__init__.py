"""The ``fmea`` command line. It formats; the library computes.

Each command lives in a module of this package with ``register(subparsers)``. Commands of
plugins (the bundled vehicle simulator's ``simulate`` and ``bench-actuator``) come through the
entry-point group ``fmea.commands``, each entry point naming a ``register`` function — so the
core imports no plugin. A plugin command that fails to load is a warning, not a crash.

User errors (bad study files, bad options) print one line and exit with status 2; no
traceback. Warnings of the toolkit (:class:`fmea.errors.FmeaWarning`: text cut to fit a
workbook cell, a plugin that failed to load) print one line each, ``fmea: warning: ...``, on
standard error as they happen (notes, :class:`fmea.errors.FmeaNote`, ``fmea: note: ...``); other libraries' warnings keep Python's own format.
``fmea --help`` lists the commands.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from importlib import import_module
from typing import Any

from fmea.errors import FmeaInputError, FmeaNote, FmeaWarning, PluginWarning
from fmea.resources import COMMANDS_GROUP

EXIT_USER_ERROR = 2
#: The core's commands, in the order ``fmea --help`` lists them: name → (``module:function``
#: that registers it, its one-line help). Only the command a command line names is imported
#: (``fmea --help`` lists the others from here); ``tests/fmea/commands/test_commands_lazy.py``
#: checks that each help line is the one its module registers.
CORE_COMMANDS: dict[str, tuple[str, str]] = {
    "occurrence": (
        "fmea.commands.occurrence:register",
        "occurrence probabilities and ranks per scheme and failure case",
    ),
    "rpn": ("fmea.commands.rpn:register", "RPN and Action Priority per scheme, failure case and condition"),
    "hazards": (
        "fmea.commands.hazards:register",
        "the hazard log: each hazard's frequency, risk class and verdict per scheme, and its tolerable rate "
        "apportioned to the sub-systems",
    ),
    "run": ("fmea.commands.run:register", "the main job: compute everything and write the outputs into a new folder"),
    "sweep": (
        "fmea.commands.sweep:register",
        "severity of the redundant schemes' cases against the detection delay of the stand-by, and the longest "
        "delay that keeps each rank",
    ),
    "uncertainty": (
        "fmea.commands.uncertainty:register",
        "Monte Carlo over lognormal failure rates: how stable is each occurrence rank",
    ),
    "plugins": ("fmea.commands.plugins:register", "list the simulator plugins: name, version, description, where from"),
    "report": ("fmea.commands.report:register", "the HTML certification report (self-contained, printable) of a study"),
    "diff": (
        "fmea.commands.diff:register",
        "what changed between two revisions of a study (workbooks or study folders): inputs, ratings, actions",
    ),
    "fta": ("fmea.faulttree.cli_fta:add_fta_parser", "exact fault-tree analysis of Open-PSA MEF models"),
    "export-mef": (
        "fmea.commands.export_mef:register",
        "write every fault tree of a study as Open-PSA MEF files, with an index",
    ),
    "export-study": (
        "fmea.commands.export_study:register",
        "write a study (an edited workbook or a study folder) as a TOML study folder",
    ),
    "validate": (
        "fmea.commands.validate:register",
        "run the toolkit's reference checks on this installation (tool validation record)",
    ),
    "explore": (
        "fmea.commands.explore:register",
        "search a design space: the architectures that meet every target and are not beaten on cost, hazard and RPN",
    ),
    "upgrade": ("fmea.commands.upgrade:register", "write a workbook of an older version in this version's format"),
}


def _core_register(name: str) -> Any:
    module, _, function = CORE_COMMANDS[name][0].partition(":")
    return getattr(import_module(module), function)


def plugin_commands(entry_points: Iterable[Any] | None = None) -> list[tuple[str, Any]]:
    """(name, register function) of every command in the ``fmea.commands`` group; one that
    fails to load is skipped with a :class:`PluginWarning` (a RuntimeWarning) naming it."""
    if entry_points is None:
        from fmea.entrypoints import entry_points as group_entry_points

        eps: list[Any] = group_entry_points(COMMANDS_GROUP)
    else:
        eps = list(entry_points)
    out = []
    for ep in sorted(eps, key=lambda e: e.name):
        if ep.name in CORE_COMMANDS:
            warnings.warn(
                f"plugin command {ep.name!r} ({ep.value}) clashes with a core command; skipped",
                PluginWarning,
                stacklevel=2,
            )
            continue
        try:
            out.append((ep.name, ep.load()))
        except Exception as exc:  # a broken plugin must not take the command line down
            warnings.warn(f"plugin command {ep.name!r} ({ep.value}) failed to load: {exc}", PluginWarning, stacklevel=2)
    return out


def terminal_columns() -> int:
    """The width of the terminal in characters, found as :func:`shutil.get_terminal_size`
    finds it (the ``COLUMNS`` variable, else the terminal of standard output, else 80)."""
    import os

    try:
        columns = int(os.environ["COLUMNS"])
    except (KeyError, ValueError):
        columns = 0
    if columns <= 0:
        try:
            columns = os.get_terminal_size(sys.__stdout__.fileno()).columns  # type: ignore[union-attr]
        except (AttributeError, ValueError, OSError):
            columns = 0
    return columns if columns > 0 else 80


class _HelpFormatter(argparse.HelpFormatter):
    """argparse's help layout, with the terminal's width from :func:`terminal_columns`:
    argparse makes a formatter for every option it registers, and its own way to find the
    width imports :mod:`shutil` (with its compression modules, a few milliseconds of every
    command's start)."""

    def __init__(self, prog: str, indent_increment: int = 2, max_help_position: int = 24, width: int | None = None):
        super().__init__(prog, indent_increment, max_help_position, terminal_columns() - 2 if width is None else width)


class _Parser(argparse.ArgumentParser):
    """The top-level parser: an unknown command is a one-line error naming the nearest command
    (argparse would print its usage and every command); :func:`main` exits with status 2.
    Every command's parser is one too (argparse makes a sub-parser of its parent's class), so
    each formats its help with :class:`_HelpFormatter`."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)

    def _check_value(self, action: argparse.Action, value: Any) -> None:
        if (
            isinstance(action, argparse._SubParsersAction)
            and action.choices is not None
            and value not in action.choices
        ):
            from fmea.model.schema import suggestion

            hint = suggestion(str(value), list(action.choices))
            raise FmeaInputError("", f"unknown command {value!r}{hint}: 'fmea --help' lists the commands")
        super()._check_value(action, value)


#: :func:`build_parser`'s default: every command registered with all its options.
ALL = "*"


def command_named(argv: Sequence[str]) -> str | None:
    """The command an argument list names: its first argument unless that is an option (the
    top level has only ``--help`` and ``--version``); ``None`` for none."""
    return argv[0] if argv and not argv[0].startswith("-") else None


def build_parser(entry_points: Iterable[Any] | None = None, command: str | None = ALL) -> argparse.ArgumentParser:
    """The ``fmea`` parser. With ``command`` (a name, or ``None`` for a command line that names
    none) only that command is registered with its options and the core's others are listed by
    name and help: a command line imports only what its command uses. Plugin commands are looked
    up only when needed (``fmea --help``, a name that is not the core's, or :data:`ALL`)."""
    import fmea

    parser = _Parser(
        prog="fmea",
        description="Reliability and FMEA toolkit for active railway suspensions: occurrence from exact fault trees, "
        "severity from simulation against EN 14363, RPN and Action Priority.",
    )
    parser.add_argument("--version", action="version", version=f"fmea-steering {fmea.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, help_text) in CORE_COMMANDS.items():
        if command in (ALL, name):
            _core_register(name)(sub)
        else:
            sub.add_parser(name, help=help_text, add_help=False)
    if command not in CORE_COMMANDS:
        for _, register in plugin_commands(entry_points):
            register(sub)
    return parser


def warning_line(message: Warning | str, category: type[Warning] = FmeaWarning) -> str:
    """A toolkit warning as the command line prints it: ``fmea: warning: ...`` on one line
    (``fmea: note: ...`` for an :class:`~fmea.errors.FmeaNote`)."""
    kind = "note" if issubclass(category, FmeaNote) else "warning"
    return f"fmea: {kind}: " + " ".join(str(message).split())


@contextmanager
def toolkit_warnings() -> Iterator[None]:
    """Within the block, each :class:`FmeaWarning` is printed at once as one line on standard
    error (every time it is issued); other warnings are shown as Python would show them."""
    with warnings.catch_warnings():
        shown = warnings.showwarning

        def show(
            message: Warning | str,
            category: type[Warning],
            filename: str,
            lineno: int,
            file: Any = None,
            line: str | None = None,
        ) -> None:
            if issubclass(category, FmeaWarning):
                print(warning_line(message, category), file=sys.stderr)
            else:
                shown(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        warnings.simplefilter("always", FmeaWarning)
        yield


def main(argv: Sequence[str] | None = None) -> int:
    with toolkit_warnings():
        arguments = list(sys.argv[1:] if argv is None else argv)
        parser = build_parser(command=command_named(arguments))
        try:
            # inside: an option's type may raise a located one-line error (--seed, --samples)
            args = parser.parse_args(arguments)
            args.argv = arguments  # the command line, for records of the run
            if not getattr(args, "func", None):
                parser.print_help()
                return EXIT_USER_ERROR
            return int(args.func(args) or 0)
        except FmeaInputError as exc:
            print(f"fmea: error: {exc.one_line()}", file=sys.stderr)
            return EXIT_USER_ERROR
        except KeyboardInterrupt:
            print("fmea: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:
            return 0
