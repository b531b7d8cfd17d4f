"""``FmuSimulator``: each run of the campaign is a simulation of an FMI co-simulation FMU.

The run spec becomes start values (and one input switched at the fault's onset) by the
study's ``[simulators.fmu]`` table (:mod:`simplugins.fmu.options`); the FMU runs with FMPy in a
worker process (:mod:`simplugins.fmu.worker`) that is reused from run to run and killed at
``timeout_s`` — a hang or a crash in the vendor's binary fails that run, never the toolkit.
The worker dies with the toolkit, also when the toolkit is killed with SIGKILL while the FMU
hangs (:func:`fmea.severity.campaign.lifeline.die_with_parent`), and the folder the FMU is
unpacked in (``fmea-fmu-*``) is marked so that the next run removes one a killed toolkit left
(:mod:`fmea.severity.campaign.scratch`).
"""

from __future__ import annotations

import difflib
import json
import os
import selectors
import signal
import subprocess
import sys
import time
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import replace
from functools import cached_property
from pathlib import Path
from typing import IO, Any, cast

from fmea.errors import SimulationError
from fmea.severity import indicators as I
from fmea.severity.campaign.scratch import remove as remove_scratch
from fmea.severity.campaign.scratch import scratch_folder
from fmea.severity.simulator import RunResult, RunSpec, Simulator, channel_technology_at
from simplugins.fmu.archive import FmuArchiveError, FmuDescription, Variable, binary_member, read_fmu, sha256, unpack
from simplugins.fmu.options import EXAMPLE, INPUT_QUANTITIES, OPTIONS, POSITION_QUANTITIES, FmuOptions, parse_options

#: The most one answer of the worker may be (a run's maxima and time series).
MAX_ANSWER_BYTES = 64 * 2**20
STDERR_KEEP_BYTES = 64 * 1024
STDERR_TAIL_CHARS = 600
#: Points of each returned time history at most.
MAX_SERIES_POINTS = 2000


class FmuError(SimulationError):
    """An FMU that cannot be used (not an FMU, not co-simulation, a missing variable) or a run
    of it that failed (a failed step, a non-finite output, a timeout, a crash)."""


def _tail(data: bytes) -> str:
    text = " ".join(data.decode(errors="replace").split())
    return text if len(text) <= STDERR_TAIL_CHARS else "…" + text[-STDERR_TAIL_CHARS:]


def _fmpy_platform(fmi_major: int) -> tuple[str, str]:
    """FMPy's platform folder name for this FMI version, and the shared library's extension."""
    import fmpy

    return (fmpy.platform_tuple if fmi_major == 3 else fmpy.platform), fmpy.sharedLibraryExtension


class _Worker:
    """A running worker process and the folder the FMU is unpacked in (closed by a finalizer,
    which must not hold the simulator)."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen | None = None
        self.folder: str | None = None

    def stop(self) -> None:
        proc, self.proc = self.proc, None
        if proc is not None:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            proc.wait()
            for stream in (proc.stdin, proc.stdout, proc.stderr):
                if stream is not None:
                    try:
                        stream.close()
                    except OSError:
                        pass

    def close(self) -> None:
        self.stop()
        folder, self.folder = self.folder, None
        if folder is not None:
            remove_scratch(folder)


class FmuSimulator(Simulator):
    """Runs an FMI 2.0 / 3.0 co-simulation FMU once per run spec (see the module docstring)."""

    name = "fmu"
    version = "1.0"
    description = (
        "Runs an FMI 2.0/3.0 co-simulation FMU per run (FMPy, in a process of its own): the run spec "
        "mapped to its parameters and inputs, its outputs to the indicators per wheelset."
    )
    #: An FMU is native code: its configuration comes from a study folder or --simulators FILE.
    runs_programs = True
    options_schema = OPTIONS
    options_example = EXAMPLE

    def __init__(
        self,
        options: FmuOptions,
        description: FmuDescription,
        *,
        location: str = "simulators.fmu",
        parameter_files: Mapping[str, str] | None = None,
    ) -> None:
        self.options = options
        self.fmu_description = description
        self.location = location
        #: Text parameters that name a file, as the table wrote them (the options hold the
        #: absolute path the FMU is given): the fingerprint holds this text and the file's hash.
        self.parameter_files = dict(parameter_files or {})
        self._worker = _Worker()
        self._finalizer = weakref.finalize(self, self._worker.close)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for key in ("_worker", "_finalizer"):
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._worker = _Worker()
        self._finalizer = weakref.finalize(self, self._worker.close)

    def close(self) -> None:
        """Stop the worker process and remove the unpacked FMU (also done when the simulator is
        collected or the interpreter exits)."""
        self._worker.close()

    # -- configuration ------------------------------------------------------------------

    @classmethod
    def from_config(
        cls,
        table: Mapping[str, Any],
        *,
        location: str = "simulators.fmu",
        base_dir: str | os.PathLike[str] | None = None,
    ) -> FmuSimulator:
        """Build from a study's ``[simulators.fmu]`` table: the table checked field by field,
        the FMU read (never run) and every mapped variable looked up in it. Errors name
        ``location.field`` and the FMU.

        ``base_dir`` is the folder of the file the table came from; every relative path the
        table names is made absolute against it (however the study was named, wherever the
        command runs): the FMU, and each text parameter that names a file in that folder (a
        track or parameter file the model reads), which the FMU is given as its absolute path
        and whose content is part of the results' key."""
        opts = parse_options(table, location)
        base = os.path.abspath(base_dir) if base_dir is not None else None

        def here(text: str) -> str:
            return os.path.normpath(os.path.join(base, text)) if base is not None and not os.path.isabs(text) else text

        path = Path(here(opts.fmu))
        files = {
            name: value
            for name, value in opts.parameters.items()
            if isinstance(value, str) and value and Path(here(value)).is_file()
        }
        if files:
            opts = replace(opts, parameters={**opts.parameters, **{name: here(v) for name, v in files.items()}})
        try:
            desc = read_fmu(path, int(opts.max_unpacked_mb * 2**20))
        except FmuArchiveError as exc:
            raise FmuError(f"{location}.fmu", f"{path}: {exc}") from None
        try:
            platform, ext = _fmpy_platform(desc.major)
        except ImportError:
            raise FmuError(
                location,
                "the fmu severity source runs FMUs with FMPy, which is not installed: pip install 'fmea-steering[fmu]'",
            ) from None
        member = binary_member(desc, platform, ext)
        if member not in desc.members:
            have = sorted({m.split("/")[1] for m in desc.members if m.startswith("binaries/") and m.count("/") >= 2})
            raise FmuError(
                f"{location}.fmu",
                f"{path}: no co-simulation binary for this platform ({member}); "
                f"it has binaries for: {', '.join(have) or 'none'}",
            )
        sim = cls(replace(opts, fmu=str(path)), desc, location=location, parameter_files=files)
        sim._check_variables()
        return sim

    def _variable(self, field_path: str, name: Any) -> Variable:
        if not isinstance(name, str) or not name:
            raise FmuError(f"{self.location}.{field_path}", f"expected a variable name, got {name!r}")
        var = self.fmu_description.variables.get(name)
        if var is None:
            close = difflib.get_close_matches(name, list(self.fmu_description.variables), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise FmuError(f"{self.location}.{field_path}", f"{self.fmu_path}: no variable {name!r}{hint}")
        return var

    def _settable(self, field_path: str, name: Any, kind: str | None) -> Variable:
        var = self._variable(field_path, name)
        if not var.settable:
            raise FmuError(
                f"{self.location}.{field_path}",
                f"{self.fmu_path}: {name!r} is a {var.causality} variable; expected a parameter or an input",
            )
        if kind is not None and var.kind != kind:
            raise FmuError(
                f"{self.location}.{field_path}",
                f"{self.fmu_path}: {name!r} is a {var.kind} variable; expected a {kind} one",
            )
        return var

    def _check_variables(self) -> None:
        """Every mapped variable exists in the FMU, can be set (inputs, targets, parameters) or
        read (outputs), has the kind of value it gets, and is set by one entry only."""
        o = self.options
        set_by: dict[str, str] = {}

        def once(name: str, field_path: str) -> None:
            if name in set_by and not (field_path.startswith("targets.") and set_by[name].startswith("targets.")):
                raise FmuError(f"{self.location}.{field_path}", f"{name!r} is already set by {set_by[name]}")
            set_by.setdefault(name, field_path)

        for quantity, name in o.inputs.items():
            self._settable(f"inputs.{quantity}", name, INPUT_QUANTITIES[quantity][0])
            once(name, f"inputs.{quantity}")
        for position, name in o.targets.items():
            self._settable(f"targets.{position}", name, "boolean")
            once(name, f"targets.{position}")
        for position, quantities in o.position_inputs.items():
            for quantity, name in quantities.items():
                where = f"position_inputs.{position}.{quantity}"
                self._settable(where, name, POSITION_QUANTITIES[quantity][0])
                shared = set_by.get(name, "")
                if not (shared.startswith("position_inputs.") and shared.endswith(f".{quantity}")):
                    once(name, where)  # positions may share a variable for the same quantity
        for name, value in o.parameters.items():
            self._value_for(f"parameters.{name}", name, value)
            once(name, f"parameters.{name}")
        for scheme, values in o.scheme_parameters.items():
            for name, value in values.items():
                where = f"scheme_parameters.{scheme}.{name}"
                self._value_for(where, name, value)
                if not set_by.get(name, "parameters.").startswith(("parameters.", "scheme_parameters.")):
                    once(name, where)  # over parameters, never over an input, target or position input
                set_by.setdefault(name, where)
        for indicator, out in o.outputs.items():
            for i, name in enumerate(out.variables):
                var = self._variable(f"outputs.{indicator}.variables[{i}]", name)
                if not var.readable_output or var.kind not in ("real", "integer"):
                    raise FmuError(
                        f"{self.location}.outputs.{indicator}.variables[{i}]",
                        f"{self.fmu_path}: {name!r} is a {var.causality} {var.kind} variable; expected a "
                        "numeric output",
                    )

    def _value_for(self, field_path: str, name: Any, value: Any) -> Variable:
        """The settable variable ``name``, which takes ``value`` (its kind checked)."""
        var = self._settable(field_path, name, None)
        ok = {
            "boolean": isinstance(value, bool),
            "integer": isinstance(value, int) and not isinstance(value, bool),
            "real": isinstance(value, (int, float)) and not isinstance(value, bool),
            "other": isinstance(value, str),
        }[var.kind]
        if not ok:
            raise FmuError(
                f"{self.location}.{field_path}", f"{self.fmu_path}: {name!r} is a {var.kind} variable, got {value!r}"
            )
        return var

    @property
    def fmu_path(self) -> str:
        """The FMU file, as resolved from the study."""
        return self.options.fmu

    @cached_property
    def _kinds(self) -> dict[str, str]:
        """Each variable's kind of value, by name (once: a campaign's check asks for every run's job)."""
        return {v.name: v.kind for v in self.fmu_description.variables.values()}

    @cached_property
    def fmu_sha256(self) -> str:
        """SHA-256 of the FMU file."""
        return sha256(Path(self.fmu_path))

    @property
    def source_label(self) -> str:
        return (
            f"simulator {self.name} {self.version} ({Path(self.fmu_path).name}, FMI {self.fmu_description.fmi_version})"
        )

    @property
    def fingerprint(self) -> str:
        """The FMU's SHA-256, FMPy's version, every option but the FMU's path (a moved study
        keeps its results; a changed FMU or mapping re-simulates) and the hash of this
        package's code (:func:`~fmea.severity.campaign.keys.code_fingerprint`: a change in how
        the FMU is driven or read re-simulates)."""
        from importlib import metadata

        from fmea.severity.campaign.keys import code_fingerprint

        try:
            fmpy_version = metadata.version("fmpy")
        except metadata.PackageNotFoundError:
            fmpy_version = "?"
        data = {k: v for k, v in self.options.to_data().items() if k != "fmu"}
        files = {}
        for name, written in self.parameter_files.items():
            data["parameters"] = {**data["parameters"], name: written}  # as written: a moved study keeps its key
            files[name] = sha256(Path(self.options.parameters[name]))
        return json.dumps(
            {
                "fmu_sha256": self.fmu_sha256,
                "fmpy": fmpy_version,
                "options": data,
                "adapter_code": code_fingerprint(__package__),
                **({"parameter_files": files} if files else {}),
            },
            sort_keys=True,
            separators=(",", ":"),
        )

    # -- the campaign -------------------------------------------------------------------

    def _hit_positions(self, spec: RunSpec) -> list[str]:
        targets = list(spec.failure_data.get("targets") or [])
        return targets or list(spec.scheme_data.get("positions") or [])

    def check_campaign(self, specs: Sequence[RunSpec]) -> None:
        """Every failure type of the campaign has a code in ``fault_modes`` and every position a
        failure hits has a variable in ``targets`` (otherwise the FMU could not be told what
        fails: one located error naming the failure case and scheme); every position of
        ``position_inputs`` is one of the vehicle's, and every technology and back-up it passes
        has a code; and no two schemes of different structure get the same settings
        (:func:`fmea.severity.structure.check_schemes_told_apart`: without ``scheme_parameters``
        or ``position_inputs`` every scheme would get the same severity)."""
        from fmea.severity.structure import check_schemes_told_apart

        o = self.options
        for spec in specs:
            if spec.failure is None:
                continue
            kind = str(spec.failure_data.get("type", ""))
            if kind not in o.fault_modes:
                raise FmuError(
                    f"{self.location}.fault_modes",
                    f"no code for failure type {kind!r} (failure case {spec.failure}, scheme {spec.scheme}); "
                    f"give one, e.g. {kind} = {max(o.fault_modes.values(), default=0) + 1}",
                )
            for position in self._hit_positions(spec):
                if position not in o.targets:
                    raise FmuError(
                        f"{self.location}.targets",
                        f"no variable for position {position!r}, which failure case {spec.failure} of "
                        f"scheme {spec.scheme} hits (targets has: {', '.join(o.targets) or 'none'})",
                    )
        vehicle = {p for spec in specs[:1] for p in spec.scheme_data.get("vehicle_positions") or []}
        for position in o.position_inputs:
            if vehicle and position not in vehicle:
                close = difflib.get_close_matches(position, sorted(vehicle), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise FmuError(
                    f"{self.location}.position_inputs.{position}", f"not a position of the study's vehicle{hint}"
                )
        schemes: dict[str, RunSpec] = {}
        for spec in specs:
            if schemes.setdefault(spec.scheme, spec) is spec:
                self._position_values(spec)  # a missing code, or a shared variable given two values
        check_schemes_told_apart(
            specs,
            self.job,
            location=self.location,
            mapping="the [simulators.fmu] mapping",
            remedy="tell the FMU the scheme through [simulators.fmu.scheme_parameters] (variables per scheme) or "
            "[simulators.fmu.position_inputs] (actuated, technology, back-up per position) and "
            "inputs.detection_delay_s (docs/plugins.md)",
        )

    def _position_values(self, spec: RunSpec) -> dict[str, Any]:
        """The values ``position_inputs`` give for ``spec``'s scheme, by FMU variable: at each
        mapped position whether it is actuated, the codes of the (first) active and stand-by
        channels' technologies there, the number of channels and the back-up's code — 0 (false)
        where the scheme has no actuator. A missing code, or two values for a variable
        positions share, is one located :class:`FmuError`."""
        o = self.options
        if not o.position_inputs:
            return {}
        sd = spec.scheme_data
        actuated = set(sd.get("positions") or [])
        channels = list(sd.get("channels") or [])
        active = next((c for c in channels if c.get("role", "active") == "active"), None)
        standby = next((c for c in channels if c.get("role") == "standby"), None)
        backup = str(sd.get("backup", "none"))
        if backup == "redundant" and int(sd.get("needed", 1) or 1) > 1:
            backup = "vote"

        def code(table: str, codes: Mapping[str, int], key: str) -> int:
            if key not in codes:
                example = max(codes.values(), default=0) + 1
                raise FmuError(
                    f"{self.location}.{table}",
                    f"no code for {key!r} (scheme {spec.scheme}); give one, e.g. {key} = {example}",
                )
            return codes[key]

        out: dict[str, Any] = {}
        owner: dict[str, str] = {}
        for position, quantities in o.position_inputs.items():
            on = position in actuated
            for quantity, var in quantities.items():
                if quantity == "actuated":
                    value: Any = on
                elif not on:
                    value = 0
                elif quantity == "technology":
                    value = (
                        code("technology_codes", o.technology_codes, channel_technology_at(active, position))
                        if active
                        else 0
                    )
                elif quantity == "standby_technology":
                    value = (
                        code("technology_codes", o.technology_codes, channel_technology_at(standby, position))
                        if standby
                        else 0
                    )
                elif quantity == "channels":
                    value = len(channels)
                else:
                    value = code("backup_codes", o.backup_codes, backup)
                if var in out and out[var] != value:
                    raise FmuError(
                        f"{self.location}.position_inputs.{position}.{quantity}",
                        f"{var!r} is shared with position {owner[var]}, but scheme {spec.scheme} gives "
                        f"them {out[var]!r} and {value!r}; give each position its own variable",
                    )
                out[var] = value
                owner.setdefault(var, position)
        return out

    def job(self, spec: RunSpec) -> dict[str, Any]:
        """What the worker runs for ``spec``: start values (``parameters``, then the scheme's
        ``scheme_parameters``, the mapped run-spec quantities, the targets and the
        ``position_inputs``), the switched input, the outputs."""
        o = self.options
        inputs = o.inputs
        cd = spec.condition_data
        radius = cd.get("radius_m")
        values: dict[str, Any] = {
            "speed_kmh": cd.get("speed_kmh"),
            "speed_m_per_s": None if cd.get("speed_kmh") is None else float(cd["speed_kmh"]) / 3.6,
            "radius_m": o.tangent_radius_m if radius is None else float(radius),
            "curvature_per_m": 0.0 if radius is None else 1.0 / float(radius),
            "cant_deficiency_m_per_s2": cd.get("cant_deficiency_m_per_s2"),
            "seed": int(spec.seed),
            "irregularity": bool(spec.irregularity),
            "fault_onset_s": o.fault_onset_s,
            "detection_delay_s": float((spec.failure_data.get("detection_delay_s") if spec.failure else None) or 0.0),
        }
        start: dict[str, Any] = {**o.parameters, **o.scheme_parameters.get(spec.scheme, {})}
        for quantity, var in inputs.items():
            if quantity == "fault_mode":
                continue
            if values.get(quantity) is None:
                raise self._run_error(spec, f"the run spec has no {quantity} for inputs.{quantity}")
            start[var] = values[quantity]
        start.update(self._position_values(spec))
        for var in set(o.targets.values()):
            start[var] = False
        switch: dict[str, Any] | None = None
        if spec.failure is not None:
            for position in self._hit_positions(spec):
                start[o.targets[position]] = True
        if "fault_mode" in inputs:
            var = inputs["fault_mode"]
            code = 0 if spec.failure is None else o.fault_modes[str(spec.failure_data.get("type"))]
            if code and self.fmu_description.variables[var].causality == "input":
                start[var] = 0
                switch = {"name": var, "time": o.fault_onset_s, "value": code, "off": 0}
            else:
                start[var] = code
        kinds = self._kinds
        outputs = list(dict.fromkeys(v for out in o.outputs.values() for v in out.variables))
        return {
            "start_time": o.start_time_s,
            "stop_time": o.stop_time_s,
            "step": o.step_s,
            "from_time": o.evaluate_from_s,
            "start_values": start,
            "switch": switch,
            "kinds": {k: kinds[k] for k in {*start, *([switch["name"]] if switch else [])}},
            "outputs": outputs,
            "series": o.time_series,
            "max_points": MAX_SERIES_POINTS,
        }

    def supports(self, spec: RunSpec) -> bool:
        """Every spec (what the FMU cannot be told is refused by :meth:`check_campaign`)."""
        return True

    def run(self, spec: RunSpec) -> RunResult:
        """Simulate ``spec`` with the FMU and reduce its outputs to the indicators."""
        started = time.perf_counter()
        job = self.job(spec)
        answer = self._ask(job, spec)
        maxima = answer.get("maxima") or {}
        indicators: dict[str, Any] = {}
        for name, out in self.options.outputs.items():
            indicators[name] = [float(maxima[v]) * out.scale for v in out.variables]
        stability = indicators.get(I.STABILITY.name)
        if stability is not None and self.options.bogie_mass_t is not None:
            # EN 14363: the limit depends on the bogie, not on the run (parse_options checked
            # that the FMU does not give it as well)
            limit = I.bogie_stability_limit(self.options.bogie_mass_t)
            indicators[I.STABILITY.limit_indicator] = [limit] * len(stability)
        series = None
        raw = answer.get("series")
        if raw:
            series = {"t_s": raw["t_s"]}
            for name, out in self.options.outputs.items():
                columns = [raw[v] for v in out.variables]
                series[name] = [max(vals) * out.scale for vals in zip(*columns)]
        meta = {
            "plugin": self.name,
            "plugin_version": self.version,
            "fmu": Path(self.fmu_path).name,
            "fmu_sha256": self.fmu_sha256,
            "fmi_version": self.fmu_description.fmi_version,
            "wall_time_s": round(time.perf_counter() - started, 6),
        }
        return RunResult(spec=spec, indicators=indicators, time_series=series, metadata=meta)

    # -- the worker process -------------------------------------------------------------

    @property
    def _where(self) -> str:
        return f"simulator {self.name!r} (FMU {self.fmu_path})"

    def _run_error(self, spec: RunSpec, what: str, stderr: bytes = b"", log: str = "") -> FmuError:
        """A failed run, on one line: what failed, then what the FMU logged through the FMI
        logger callback (its end, :data:`simplugins.fmu.worker.LOG_TAIL_CHARS` characters at
        most) and the tail of its worker's standard error."""
        tail = _tail(stderr)
        what = what.rstrip(".")
        return FmuError(
            self._where,
            f"run {spec.label}: {what}" + (f"; FMU log: {log}" if log else "") + (f"; stderr: {tail}" if tail else ""),
        )

    def _start(self, spec: RunSpec) -> subprocess.Popen:
        w = self._worker
        if w.proc is not None and w.proc.poll() is None:
            return w.proc
        w.stop()
        if w.folder is None:
            if sha256(Path(self.fmu_path)) != self.fmu_sha256:
                raise self._run_error(spec, "the FMU file changed since the campaign started; rerun")
            folder = str(scratch_folder("fmea-fmu-"))  # marked: a killed toolkit's is removed by the next run
            try:
                unpack(Path(self.fmu_path), Path(folder))
            except (OSError, ValueError, RuntimeError) as exc:
                remove_scratch(folder)
                raise self._run_error(spec, f"cannot unpack the FMU ({exc})") from None
            w.folder = folder
        root = str(Path(__file__).resolve().parents[2])
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)}
        try:
            # the worker dies with this process (its death signal and watchdog: the parent's pid)
            w.proc = subprocess.Popen(
                [sys.executable, "-m", "simplugins.fmu.worker", w.folder, str(os.getpid())],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                cwd=w.folder,
                env=env,
                start_new_session=True,
            )
        except OSError as exc:
            raise self._run_error(spec, f"cannot start the FMU's worker process ({exc.strerror or exc})") from None
        return w.proc

    def _ask(self, job: Mapping[str, Any], spec: RunSpec) -> dict[str, Any]:
        """Send ``job`` to the worker and wait, at most ``timeout_s``, for its answer line."""
        proc = self._start(spec)
        # _start opens the worker with all three pipes
        stdin, stdout, stderr = cast("tuple[IO[bytes], IO[bytes], IO[bytes]]", (proc.stdin, proc.stdout, proc.stderr))
        deadline = time.monotonic() + self.options.timeout_s
        err = bytearray()
        try:
            stdin.write((json.dumps(job, separators=(",", ":")) + "\n").encode())
            stdin.flush()
        except (BrokenPipeError, OSError):
            pass  # it died; reading says how
        out = bytearray()
        sel = selectors.DefaultSelector()
        sel.register(stdout, selectors.EVENT_READ)
        sel.register(stderr, selectors.EVENT_READ)
        try:
            while b"\n" not in out:
                left = deadline - time.monotonic()
                if left <= 0:
                    self._worker.stop()
                    raise self._run_error(
                        spec,
                        f"timed out after {self.options.timeout_s:g} s (timeout_s; the FMU's process was killed)",
                        bytes(err),
                    )
                events = sel.select(timeout=min(left, 0.5))
                for key, _ in events:
                    chunk = os.read(key.fd, 65536)
                    if key.fileobj is stderr:
                        if not chunk:
                            sel.unregister(stderr)
                        err += chunk
                        if len(err) > 2 * STDERR_KEEP_BYTES:
                            del err[:-STDERR_KEEP_BYTES]
                        continue
                    if not chunk:
                        status = proc.wait()
                        self._worker.stop()
                        what = f"killed by signal {-status}" if status < 0 else f"exit status {status}"
                        raise self._run_error(spec, f"the FMU's process ended during the run ({what})", bytes(err))
                    out += chunk
                    if len(out) > MAX_ANSWER_BYTES:
                        self._worker.stop()
                        raise self._run_error(spec, f"the worker's answer is over {MAX_ANSWER_BYTES // 2**20} MiB")
        finally:
            sel.close()
        line, _, rest = bytes(out).partition(b"\n")
        try:
            answer = json.loads(line)
        except ValueError:
            self._worker.stop()
            raise self._run_error(spec, "the worker's answer is not JSON", bytes(err)) from None
        if rest.strip():
            self._worker.stop()  # out of step: start afresh next time
        if not answer.get("ok"):
            raise self._run_error(
                spec, str(answer.get("error") or "the run failed"), bytes(err), str(answer.get("log") or "")
            )
        return answer
