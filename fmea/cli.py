"""The ``fmea`` console script (``python -m fmea.cli`` runs it too); the commands are in
:mod:`fmea.commands`."""

from __future__ import annotations

import gc
import sys

from fmea.commands import EXIT_USER_ERROR, build_parser, main

__all__ = ["EXIT_USER_ERROR", "build_parser", "console", "main"]


def console() -> int:
    """:func:`fmea.commands.main` as a process: its exit status, and the collector frozen
    once it has returned. Every output is written and closed by then; what is left is the
    interpreter's teardown, whose collector passes over the objects a large run leaves (a
    fault tree's diagram lists, numba's own) took 0.3-0.5 s and free nothing that the end
    of the process does not."""
    code = main()
    gc.freeze()
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(console())
