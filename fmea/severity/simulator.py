"""The simulator plugin interface: ``Simulator``, ``RunSpec``, ``RunResult`` and the registry.

A simulator turns one run description (scheme, failure case, running condition, seed) into
physical indicators — Y/Q per wheel, track shift force per axle, angle of attack, wear number.
Ranks are the core's job (:mod:`fmea.severity.factor`); a simulator never ranks, except a recorded
source that only has ranks (the paper publishes ranks, not indicator values).

Everything that crosses the interface is plain data (str, int, float, bool, lists and dicts
of them), so specs and results pickle, travel to worker processes and dask clusters, and
serialise to JSON for external programs.

Plugins are found through the entry-point group ``fmea.simulators``. Each entry point names a
class (or a factory) that is called with keyword options and returns a ``Simulator``. Listing
the plugins loads them lazily; one that fails to import is reported as a warning and the
others keep working.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from dataclasses import fields as dataclass_fields
from importlib import metadata
from pathlib import Path
from typing import Any

from fmea.errors import PluginWarning, StudyError
from fmea.plain import plain
from fmea.resources import SIMULATORS_GROUP

ENTRY_POINT_GROUP = SIMULATORS_GROUP

#: Entry-point group of severity sources named by text that is not a plugin name (a results
#: table's path, a dataset name): each entry is a :class:`Simulator` class whose
#: :meth:`Simulator.claim_source` builds the simulator for such a name.
SOURCES_GROUP = "fmea.severity_sources"


def _copy(value: Any) -> Any:
    """A deep copy of plain data (dicts, lists, scalars), as :func:`dataclasses.asdict` would
    make it but without its per-value dispatch (most of a campaign's bookkeeping)."""
    if isinstance(value, dict):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy(v) for v in value]
    return value


def _plain(value: Any, where: str) -> Any:
    """Check that ``value`` is plain JSON-able data and return a canonical copy."""
    return plain(value, where)


def channel_technology_at(channel: Mapping[str, Any], position: str) -> str:
    """The technology of a ``scheme_data`` channel's actuator at ``position``: its
    ``technology_by_position`` entry (a channel's technology may differ by position group),
    else its one ``technology``."""
    by_position = channel.get("technology_by_position") or {}
    return str(by_position.get(position) or channel.get("technology"))


@dataclass(frozen=True, eq=True)
class RunSpec:
    """One simulation run, as plain data.

    ``scheme``, ``condition`` and ``failure`` are the study's ids (``failure`` is ``None`` for
    the fault-free reference run). The ``*_data`` mappings carry what a simulator needs to know
    about them without importing the core: the scheme's channels and back-up, the condition's
    speed and curve, the failure's type, configuration and target actuators.
    """

    scheme: str
    condition: str
    failure: str | None = None
    seed: int = 0
    irregularity: bool = True
    scheme_data: Mapping[str, Any] = field(default_factory=dict, compare=True, hash=False)
    condition_data: Mapping[str, Any] = field(default_factory=dict, compare=True, hash=False)
    failure_data: Mapping[str, Any] = field(default_factory=dict, compare=True, hash=False)
    options: Mapping[str, Any] = field(default_factory=dict, compare=True, hash=False)

    def __post_init__(self) -> None:
        for name in ("scheme_data", "condition_data", "failure_data", "options"):
            object.__setattr__(self, name, _plain(getattr(self, name), f"RunSpec.{name}"))

    @property
    def label(self) -> str:
        """A short human name: ``A1 / max-force-one / curve / seed 0``."""
        return f"{self.scheme} / {self.failure or 'fault-free'} / {self.condition} / seed {self.seed}"

    def to_dict(self) -> dict[str, Any]:
        """The spec as a JSON-able dict (a copy: the fields are plain data, ``__post_init__``)."""
        return {f.name: _copy(getattr(self, f.name)) for f in dataclass_fields(self)}

    def to_json(self) -> str:
        """The spec as canonical JSON (sorted keys), the form external programs read."""
        # the fields as they are: already plain data (``__post_init__``), and json.dumps only
        # reads them, so the deep copy of to_dict is not needed (it was most of a key's cost)
        fields = {f.name: getattr(self, f.name) for f in dataclass_fields(self)}
        return json.dumps(fields, sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunSpec:
        """Rebuild a spec from :meth:`to_dict` output."""
        return cls(**dict(data))

    def key(self, *extra: str) -> str:
        """Content hash of everything that determines the run (plus ``extra`` strings such as
        the plugin name and version)."""
        h = hashlib.sha256(self.to_json().encode())
        for item in extra:
            h.update(b"\0" + item.encode())
        return h.hexdigest()


#: The abscissae of a run's time histories, in the order plots prefer them: the distance of
#: the leading wheelset along the track [m], the time [s].
TIME_HISTORY_ABSCISSAE = ("distance_m", "t_s")


@dataclass
class RunResult:
    """What a simulator found for one ``RunSpec``.

    ``indicators`` maps an indicator name (``y_over_q``, ``track_shift_force_kN``,
    ``attack_angle_mrad``, ``wear_number_N``, …) to its maximum per wheelset, leading wheelset
    first (a list of floats), or to a single float. ``ranks`` is for sources that only know
    severity ranks (1–10) — the paper's published results. ``time_series`` optionally holds
    ``{"t_s": [...], name: [...]}`` for plots (an indicator's history under the indicator's
    name, as long as the first abscissa of :data:`TIME_HISTORY_ABSCISSAE` the series has:
    ``distance_m`` when given, else ``t_s``);
    ``metadata`` holds provenance (plugin name and version, wall time, solver notes).
    """

    spec: RunSpec
    indicators: dict[str, Any] = field(default_factory=dict)
    ranks: dict[str, int] = field(default_factory=dict)
    time_series: dict[str, list[float]] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.indicators = _plain(self.indicators, "RunResult.indicators")
        self.ranks = {str(k): int(v) for k, v in self.ranks.items()}
        if self.time_series is not None:
            self.time_series = _plain(self.time_series, "RunResult.time_series")
        self.metadata = _plain(self.metadata, "RunResult.metadata")

    def has_time_history(self, names: Iterable[str]) -> bool:
        """Whether :attr:`time_series` holds an abscissa (``distance_m`` [m] or ``t_s`` [s], see
        :data:`TIME_HISTORY_ABSCISSAE`) and the history of at least one of the indicators
        ``names`` under its own name (what the report plots)."""
        ts = self.time_series
        if not ts or not any(ts.get(x) for x in TIME_HISTORY_ABSCISSAE):
            return False
        return any(ts.get(name) for name in names)

    def maximum(self, name: str) -> float | None:
        """The run's maximum of an indicator over all wheelsets, or ``None`` if absent."""
        value = self.indicators.get(name)
        if value is None:
            return None
        if isinstance(value, list):
            return max(abs(float(v)) for v in value) if value else None
        return abs(float(value))

    def to_dict(self) -> dict[str, Any]:
        """The result as a JSON-able dict."""
        return {
            "spec": self.spec.to_dict(),
            "indicators": self.indicators,
            "ranks": self.ranks,
            "time_series": self.time_series,
            "metadata": self.metadata,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunResult:
        """Rebuild a result from :meth:`to_dict` output. Data nested deeper than
        :data:`fmea.bounds.MAX_NESTING` (a damaged results-store row) raises
        :class:`ValueError` before anything walks it by recursion."""
        from fmea.bounds import MAX_NESTING
        from fmea.plain import nesting_problem

        where = nesting_problem(data, MAX_NESTING)
        if where:
            raise ValueError(f"a run result nested deeper than {MAX_NESTING} levels (at {where})")
        return cls(
            spec=RunSpec.from_dict(data["spec"]),
            indicators=dict(data.get("indicators") or {}),
            ranks=dict(data.get("ranks") or {}),
            time_series=data.get("time_series"),
            metadata=dict(data.get("metadata") or {}),
        )


class Simulator:
    """The base class of every simulator plugin: subclass it, set ``name``, ``version`` and
    ``description``, implement :meth:`run`, and override the optional hooks you need — each
    has a default here, so the core calls them without probing (the way xarray's
    ``BackendEntrypoint`` declares its optional methods).
    """

    #: The name the plugin is registered under (``fmea plugins`` lists it).
    name: str = ""
    #: The plugin's version; part of every result's store key.
    version: str = "0"
    #: One line for ``fmea plugins``.
    description: str = ""
    #: Whether running it executes code from outside the toolkit (a program, an FMU). Its
    #: configuration then has to come from a study folder or a file on the command line.
    runs_programs: bool = False
    #: The schema (a :class:`fmea.model.schema.Table`) of its ``[simulators.NAME]`` table, or
    #: ``None``; with ``options_example`` (TOML text) it is documented in docs/study-format.md.
    options_schema: Any = None
    options_example: str = ""
    #: Severity indicators of its own (:class:`fmea.severity.indicators.Indicator`) beside the
    #: core's: an analysis with this simulator ranks and shows them (worksheet, workbook,
    #: report) without any change to the core.
    indicators: tuple[Any, ...] = ()
    #: False for a source of recorded results: one result per case, so no irregularity seeds
    #: (``--records``), no detection-delay sweep and no campaign to run.
    simulates: bool = True
    #: Names it answers to through :meth:`claim_source` (a recorded source's datasets), for
    #: the list of sources an unknown name is answered with.
    source_names: tuple[str, ...] = ()
    #: True if it records time histories only when a spec asks for them
    #: (``RunSpec.options == {"time_series": True}``; recording costs memory and store space):
    #: the analysis then simulates the report's decisive runs once more that way, through the
    #: same campaign runner and results store (:func:`fmea.analysis.decisive_runs`).
    time_series_on_request: bool = False

    @classmethod
    def claim_source(cls, name: str, *, base_dir: Path | None, where: str) -> Simulator | None:
        """For a class registered in :data:`SOURCES_GROUP`: the simulator for a severity-source
        ``name`` that is not a plugin name — a table's path (relative to ``base_dir``, the
        study's folder, or to the current folder when ``base_dir`` is None) or a dataset name —
        or ``None`` if the name is not one of its. ``where`` names the setting for errors
        (``--severity``, ``settings.severity_source``)."""
        return None

    def input_files(self) -> list[Path]:
        """The files this simulator reads (a results table, a program, an FMU): outputs,
        stores and caches are kept out of them, and ``fmea export-study`` copies one that lies
        in the study's folder."""
        return []

    @classmethod
    def from_config(cls, table: Mapping[str, Any], *, location: str, base_dir: Path | None = None) -> Simulator:
        """Build the simulator from a study's ``[simulators.NAME]`` table. ``location`` names
        the table for errors (``study.toml: simulators.NAME``); ``base_dir`` is the folder that
        relative paths in it are relative to. The default passes the table's keys to the
        constructor; override to validate each field with a located error."""
        try:
            return cls(**dict(table))
        except TypeError as exc:
            raise StudyError(location, f"cannot configure simulator {cls.name!r}: {exc}") from None

    @property
    def source_label(self) -> str:
        """How outputs name this severity source."""
        return f"simulator {self.name} {self.version}"

    @property
    def fingerprint(self) -> str | None:
        """What, besides name and version, determines this simulator's results (parameters,
        a program's hash, a table's content), as text; ``None`` if nothing does. The results
        store keys runs on it, so a change re-simulates."""
        return None

    def equivalence_key(self, spec: RunSpec) -> str | None:
        """Text that two specs share when this simulator computes the same result for both
        (apart from the spec the result carries) — a campaign then simulates one of them and
        gives its result to the other; ``None`` (the default) when the spec equals only
        itself. It need not look at what the results store key already covers (plugin,
        version, fingerprint)."""
        return None

    def check_campaign(self, specs: Sequence[RunSpec]) -> None:
        """Refuse, with one located :class:`~fmea.errors.FmeaInputError`, a campaign this
        simulator cannot do at all (an architecture it cannot simulate, a table with no row of
        the study), saying which sources can. Runs it merely lacks are ``supports() == False``
        (listed as not assessed); the default accepts every campaign."""

    def supports(self, spec: RunSpec) -> bool:
        """Whether this simulator has or can compute a result for ``spec``."""
        return True

    def run(self, spec: RunSpec) -> RunResult:
        """Simulate one run and return its indicators."""
        raise NotImplementedError(f"simulator {self.name!r} does not implement run()")

    def run_many(self, specs: Sequence[RunSpec]) -> list[RunResult]:
        """Simulate several runs (a simulator that vectorises a batch overrides this)."""
        return [self.run(spec) for spec in specs]


@dataclass(frozen=True)
class PluginInfo:
    """One registered simulator as ``fmea plugins`` lists it."""

    name: str
    version: str
    description: str
    origin: str
    error: str | None = None


class PluginError(Exception):
    """A simulator that cannot be found or constructed."""


def _entry_points(entry_points: Iterable[metadata.EntryPoint] | None) -> list[metadata.EntryPoint]:
    if entry_points is not None:
        return list(entry_points)
    return list(metadata.entry_points(group=ENTRY_POINT_GROUP))


def _origin(ep: metadata.EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    where = f"{dist.name} {dist.version}" if dist is not None else "not installed"
    return f"{ep.value} ({where})"


def list_plugins(entry_points: Iterable[metadata.EntryPoint] | None = None) -> list[PluginInfo]:
    """Every simulator registered in ``fmea.simulators``, loaded to read its name and version.

    A plugin that fails to import is listed with its error and a ``RuntimeWarning`` is issued;
    the others are unaffected. ``entry_points`` replaces the installed ones (for tests).
    """
    infos: list[PluginInfo] = []
    for ep in sorted(_entry_points(entry_points), key=lambda e: e.name):
        try:
            factory = ep.load()
            infos.append(
                PluginInfo(
                    name=ep.name,
                    version=str(getattr(factory, "version", "?")),
                    description=str(getattr(factory, "description", "")).strip(),
                    origin=_origin(ep),
                )
            )
        except Exception as exc:  # a broken plugin must not take the others down
            warnings.warn(
                f"simulator plugin {ep.name!r} ({ep.value}) failed to load: {exc}", PluginWarning, stacklevel=2
            )
            infos.append(PluginInfo(ep.name, "?", "", _origin(ep), error=f"{type(exc).__name__}: {exc}"))
    return infos


def plugin_names(entry_points: Iterable[metadata.EntryPoint] | None = None) -> list[str]:
    """The registered simulator names, without loading any of them."""
    return sorted({ep.name for ep in _entry_points(entry_points)})


def load_factory(name: str, entry_points: Iterable[metadata.EntryPoint] | None = None) -> Any:
    """The class (or factory) registered under ``name``, loaded but not called."""
    matches = [ep for ep in _entry_points(entry_points) if ep.name == name]
    if not matches:
        known = ", ".join(plugin_names(entry_points)) or "none"
        raise PluginError(f"no simulator named {name!r} (registered: {known})")
    try:
        return matches[0].load()
    except Exception as exc:
        raise PluginError(f"simulator {name!r} ({matches[0].value}) failed to load: {exc}") from exc


def get_simulator(
    choice: str | Simulator | type,
    entry_points: Iterable[metadata.EntryPoint] | None = None,
    **options: Any,
) -> Simulator:
    """A simulator chosen by registered name, given as an object, or given as a class.

    ``options`` are passed to the plugin's constructor (a recorded file's path, a program's
    command line, vehicle parameters).
    """
    if isinstance(choice, str):
        simulator = load_factory(choice, entry_points)(**options)
    elif isinstance(choice, type):
        simulator = choice(**options)
    else:
        if options:
            raise PluginError("options can only be given with a simulator name or class, not an instance")
        simulator = choice
    if not isinstance(simulator, Simulator):
        raise PluginError(
            f"{simulator!r} is not a fmea.severity.simulator.Simulator (subclass it: name, version, "
            "description, run, and the optional hooks)"
        )
    return simulator
