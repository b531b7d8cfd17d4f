"""The size bounds of what the toolkit reads, in one place.

Inputs are untrusted: a workbook comes by mail, a results table or an MEF file from another
tool. Every bound here is checked *before* the memory it protects is allocated, and exceeding
one is a one-line :class:`fmea.errors.FmeaInputError` that names the file, sheet!cell or field
and says the bound. ``docs/hostile-inputs.md`` lists them with their reasons.

The bounds are generous: each is far above any real study, so that a real study never meets
one, and low enough that the toolkit answers within a few seconds to a minute and a few
hundred MB of memory at the bound (measured on a 2-core machine; the figures are in the
comments). For scale: the paper's study has 8 positions, 12 schemes (11 with actuators), 6
failure cases, 2 conditions, 66 occurrence cells and 110 worksheet rows; the locomotive 12
positions.
"""

from __future__ import annotations

import os
import warnings

from fmea.errors import QUOTED_CHARS

# --------------------------------------------------------------------------- a study's size

#: Positions (places an actuator can sit) of one vehicle. A real vehicle has at most about 50
#: (a six-axle locomotive 12 axle boxes, an articulated four-car tram about 40). Memory grows
#: about 1.2 MB per position for the paper's schemes and failure cases (512: 0.65 GB, 6 s for
#: ``fmea rpn``; 10 000 exhausted 3.6 GB after 105 s).
MAX_POSITIONS = 512
#: Schemes of one study: the paper compares 12, a design study a few dozen (1000 schemes on the
#: paper's vehicle: 0.5 GB, 6 s for ``fmea occurrence``; 10 000 took 3.7 GB).
MAX_SCHEMES = 1000
#: Failure cases of one study: the paper has 8, a detailed FMEA of an actuator a few dozen
#: (1000 on the paper's vehicle: 0.6 GB, 9 s).
MAX_FAILURE_CASES = 1000
#: Running conditions of one study: the paper has 2, EN 14363 test zones a dozen.
MAX_CONDITIONS = 1000
#: Hazards of a hazard log, and the categories and levels of a risk matrix: a hazard log of a
#: vehicle sub-system has tens of entries, a risk matrix fewer than ten rows and columns.
MAX_HAZARDS = 1000
MAX_RISK_ROWS = 50
#: Revisions of a study's history: a study issued monthly for thirty years has 360.
MAX_REVISIONS = 1000
#: Layouts (named sets of positions) of one study: one per scheme at most.
MAX_LAYOUTS = MAX_SCHEMES
#: Occurrence cells, scheme x failure case: each is one fault tree built and analysed.
MAX_OCCURRENCE_CELLS = 20_000
#: Actuators over all occurrence cells (each cell's tree holds the sub-systems of every actuator
#: of its scheme): the paper has 6 x 104 = 624; memory is about 6 KB each (99 000: 0.6 GB and
#: 9 s for ``fmea occurrence``, 11 s for ``fmea rpn``).
MAX_TREE_ACTUATORS = 100_000
#: Worksheet rows, scheme x failure case x condition: the paper has 110, the 10 000-row
#: benchmark workbook 0.5 million cells; 30 000 rows keep the workbook the toolkit writes
#: within the 2 million cells its reader accepts (:mod:`fmea.excel.limits`).
MAX_WORKSHEET_ROWS = 30_000

# --------------------------------------------------------------------------- design spaces

#: Choices of a design space (``design-space.toml``) and options of one choice: a space is the
#: product of its choices, so these bound the genome of a search; a real space has a handful
#: of choices of a few options each (the bundled examples: 4 to 6 choices, 1 to 10 options).
MAX_DESIGN_CHOICES = 16
MAX_DESIGN_OPTIONS = 64
#: Names in a field path of the workbook's Design space sheet: the space's deepest field has 4
#: (``costs.price.per_actuator.EHA``); a longer path is refused before it is taken apart, so a
#: cell of dots cannot nest thousands of tables deep.
MAX_DESIGN_SPACE_DEPTH = 6
#: Named costs of a design space (price, mass, power, ...), each an objective.
MAX_DESIGN_COSTS = 16
#: Candidates ``fmea explore`` evaluates exhaustively: every candidate's occurrence and hazards
#: are exact, and its row is kept as numbers until the CSV is written (about 0.3 ms and 200
#: bytes a candidate once trees of the same shape share their evaluation; 100 000 on the paper
#: study: about a minute). A larger space is searched (``--search nsga2``), never enumerated.
MAX_EXHAUSTIVE_CANDIDATES = 100_000
#: Candidates a search may visit (population x generations).
MAX_SEARCH_EVALUATIONS = 100_000

# --------------------------------------------------------------------------- nesting

#: Nesting of tables and arrays in a TOML file, a JSON document (a workbook's fault-tree
#: sheet, a simulator's output, a results-store row) and plain data: no study format nests
#: deeper than 6; the readers and the checks that walk the data recurse once per level.
MAX_NESTING = 32

# --------------------------------------------------------------------------- Monte Carlo

#: Samples of the failure-rate Monte Carlo (``--samples``): 10 000 by default; 100 000 give
#: every probability to within 0.3 % (one standard error of a proportion: sqrt(0.25/1e5)).
MAX_SAMPLES = 100_000
#: Samples x occurrence cells: about 120 bytes each are held (the paper study at 100 000
#: samples: 66 cells, 0.84 GB), so this keeps the Monte Carlo near 1 GB.
MAX_SAMPLE_CELLS = 10_000_000
#: Error factor of a lognormal failure rate (95th percentile / median): handbooks give 3 to
#: 10; shared by the study files and ``--error-factor`` (1e308 sampled rates of 1 per hour).
MAX_ERROR_FACTOR = 100.0
#: Seeds of the Monte Carlo: numpy's classic seed range, 0 to 2**32 - 1.
MAX_SEED = 2**32 - 1

# --------------------------------------------------------------------------- simulation

#: Records (irregularity seeds) per case (``--records``): EN 14363's statistical treatment
#: needs at least 20; each record is one run per worksheet row and reference, and every run's
#: spec is planned before the first is simulated (1000 records of the paper: 132 000 runs).
MAX_RECORDS = 1000

# --------------------------------------------------------------------------- results from other tools

#: Bytes of a recorded-results table (CSV or workbook): one row per run of a study at the
#: worksheet bound is about 5 MB.
MAX_RECORDED_BYTES = 64 * 2**20
#: Data rows of a recorded-results table: one per run (every worksheet row and its
#: fault-free reference), with room for several records.
MAX_RECORDED_ROWS = 100_000
#: Wheelsets of one vehicle (an external simulator's wheelset index, values per indicator):
#: two positions per wheelset at the position bound.
MAX_WHEELSETS = MAX_POSITIONS // 2
#: Indicators one run of an external simulator may return (the toolkit ranks 3, reads 6).
MAX_INDICATORS = 64
#: Points of one time history an external simulator returns (20 s at 1 kHz is 20 000; the
#: report plots at most 2000).
MAX_SERIES_POINTS = 200_000

# --------------------------------------------------------------------------- time

#: The longest detection and switch-over delay of a stand-by [s]: shared by the study files
#: (``detection_delay_s``) and ``--detection-delay``; a switch-over slower than an hour is no
#: stand-by, and a simulated run lasts seconds.
MAX_DETECTION_DELAY_S = 3600.0

# --------------------------------------------------------------------------- messages

#: Characters of a quoted value (or of one unbroken word, such as an id) in an error line;
#: longer ones are cut with "…" (:meth:`fmea.errors.FmeaInputError.one_line`): a 30 000-character
#: id made a 30 KB line. Defined where errors are made (:mod:`fmea.errors`), listed here.
MAX_QUOTED_CHARS = QUOTED_CHARS


def check_count(count: int, bound: int, where: str, what: str) -> None:
    """Raise a located :class:`FmeaInputError` if ``count`` items of ``what`` (a plural noun:
    "positions") exceed ``bound``."""
    from fmea.errors import FmeaInputError

    if count > bound:
        raise FmeaInputError(
            where,
            f"{count} {what}; the toolkit reads at most {bound} "
            "(a bound far above any real study: docs/hostile-inputs.md)",
        )


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity where the platform tells it), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def worker_count(asked: int, where: str) -> int:
    """``asked`` worker processes capped at the CPU count: more processes than CPUs only share
    them, each with its own memory. A cap is noted (an :class:`FmeaNote`, which the command
    line prints on standard error) naming ``where`` the number came from."""
    from fmea.errors import FmeaNote

    cpus = usable_cpus()
    if asked > cpus:
        warnings.warn(
            f"{where}: {asked} worker processes asked for; using {cpus}, the CPU count", FmeaNote, stacklevel=2
        )
        return cpus
    return asked
