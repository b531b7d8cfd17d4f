"""The bundled vehicle simulator plugin: ``simplugins.vehicle.simulator:VehicleSimulator``.

Turns :class:`~fmea.severity.simulator.RunSpec` s (scheme, failure case, running condition, seed) into
EN 14363 indicators by simulating the vehicle of :mod:`.vehicle`. :meth:`VehicleSimulator.run_many`
spreads a batch over the simulator's worker processes, one run per task (the campaign
runner calls it when present); :meth:`VehicleSimulator.run` is ``run_many([spec])``. Each run
is one RK4 integration of the compiled kernel. The campaign simulates runs that
:meth:`VehicleSimulator.equivalence_key` calls equal once.

Indicators (lists per wheelset, leading first), all from the assessment section (the first
``RunParams.settle_m`` metres are dropped):

* ``y_over_q`` — maximum of |(Y/Q)2m| over the wheelset's two wheels, as EN 14363 defines it
  (20 Hz low pass, 2 m sliding mean every 0.5 m, magnitude, worst wheel);
  ``y_over_q_p99_85`` the worst wheel's EN 14363 estimate (the larger of its 99.85 % and
  negated 0.15 % percentiles); ``y_over_q_flange_climb`` the maximum of the signed value with
  Y positive when it pushes the rail outwards (the flange-climbing sense, for the plots);
* ``track_shift_force_kN`` — maximum of |(ΣY)2m| [kN], ``..._p99_85`` its EN 14363 estimate
  (the larger of the 99.85 % and the negated 0.15 % percentile);
* ``attack_angle_mrad`` — maximum |angle of attack| [mrad] (low-passed, 2 m mean);
* ``wear_number_N`` — maximum wear number of the wheelset (both wheels, paper Eq. 8), 2 m mean;
* ``lateral_acceleration_m_per_s2`` — maximum |car-body lateral acceleration| above the
  wheelset (20 Hz low pass; quasi-static part included);
* ``bogie_lateral_acceleration_rms_m_per_s2`` — EN 14363 running-stability criterion: the
  largest 100 m sliding r.m.s. of the band-passed (f0 ± 2 Hz) bogie-frame lateral
  acceleration of the wheelset's bogie, and ``bogie_lateral_acceleration_rms_limit_m_per_s2``
  its limit (12 − m_bogie/5)/2 (``metadata["hunting"]`` when exceeded).

Curves also give ``metadata["steady_state"]``: the means over the circular arc of the same
quantities (paper Table 4's "steady-state curving parameters").
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
import os
import time
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from fmea.bounds import usable_cpus, worker_count
from fmea.errors import SimulationError, StudyError
from fmea.severity.campaign.lifeline import worker_pool
from fmea.severity.simulator import RunResult, RunSpec, Simulator, channel_technology_at

from . import indicators as en
from . import kernel
from .faults import FaultSpec
from .reduced import ServoArrays
from .track import IrregularitySpec, cant_for_deficiency, curve_track, synthesise_irregularity, tangent_track
from .vehicle import (
    FAULT_INVERSE,
    FAULT_MAX,
    FAULT_NONE,
    FAULT_ZERO,
    BatchConfig,
    TrackGrid,
    VehicleModel,
    contact_lookup_is_cached,
    integrate,
)
from .vehicle_params import RunParams, VehicleParams, servo_params

if TYPE_CHECKING:
    from concurrent.futures import ProcessPoolExecutor

SUPPORTED_BACKUPS = ("none", "parallel-spring", "redundant")
_FAULT_CODES = {"inverse": FAULT_INVERSE, "max_force": FAULT_MAX, "zero_force": FAULT_ZERO}
_BOXES = [f"w{w}-{side}" for w in range(1, 5) for side in ("left", "right")]
GRID_DS = 0.05  # track grid step [m]
#: Creep laws of :class:`VehicleSimulator` (``creep``), and the FASTSIM grid: its default, 16 x 16
#: elements per contact, gives the small-creepage forces within 0.2 % of Kalker's linear theory
#: and full sliding within 0.3 % of mu N (tests/simplugins/vehicle/test_creep.py), and Table 4's steady
#: curving within 0.01 mrad and 1 % of the 32 x 32 grid (docs/vehicle-simulator.md); the cost grows as the square.
#: "fastsim_table" tabulates that FASTSIM once (:mod:`.fastsim`; the table's build grows as the
#: square of the grid too: a few seconds at 16, hence its smaller range).
CREEP_LAWS = ("she", "fastsim", "fastsim_table")
#: The creep law of a simulator that names none: tabulated FASTSIM, which treats the large spin
#: of a flange-root contact element by element, as the paper's Table 4 angle of attack of the
#: fully steered schemes needs (docs/vehicle-simulator.md), at 1.2x the cost of "she".
DEFAULT_CREEP = "fastsim_table"
DEFAULT_FASTSIM_GRID = 16
FASTSIM_GRID_RANGE = (4, 200)
FASTSIM_TABLE_GRID_RANGE = (4, 32)
#: Speeds the vehicle runs at [km/h]. The creep-damped wheelset modes stiffen as 1/V
#: (≈ 2 f22 / (m V) ≈ 9000 / V s⁻¹, V in m/s): fixed 2 ms RK4 steps leave their stability
#: bound below 23 km/h, and the adaptive steps follow them down — at 10 km/h 0.4–1.1 ms, the
#: indicators of an A1 curve run those of fixed 0.5 ms steps to 0.1 % (measured), a 220 m
#: curve 95 000 steps in 4 s. Below that a run's cost grows as 1/V² and creepages (slip over
#: V) lose their meaning; 10 km/h is the bound. Chosen.
SPEED_RANGE_KMH = (10.0, 400.0)
#: Most steps of ``dt`` in one run's length (checked before anything is allocated: the
#: records and the delay line are that long): 400 s at 2 ms. The longest condition a study can
#: state (2 km transitions) needs 127 000 at 30 km/h; at 10 km/h transitions up to 990 m fit.
MAX_STEPS = 200_000


@dataclass(frozen=True)
class _Condition:
    speed: float  # m/s
    radius: float | None
    deficiency: float
    transition: float
    hand: float = 1.0  # +1 left-hand curve (curving anticlockwise seen from above), -1 right-hand


@dataclass(frozen=True)
class _RunSetup:
    """One run's own configuration (:meth:`VehicleSimulator._run_setup`): per axle box the
    traction rod and parallel spring [N/m], whether an actuator sits there and its fault mode;
    per wheelset the linkage [N/m]; the servo (technology, force [kN]) of each axle box; the fault window
    [m of the leading wheelset] and the hard-over direction on tangent track."""

    k_rod: np.ndarray
    k_par: np.ndarray
    has_act: np.ndarray
    k_link: np.ndarray
    servo: tuple[tuple[str, float], ...]
    mode: np.ndarray
    f_from: float
    f_until: float
    tangent_sign: float

    def describe(self) -> tuple:
        """Everything as plain, comparable values."""
        return (
            self.k_rod.tolist(),
            self.k_par.tolist(),
            self.has_act.tolist(),
            self.k_link.tolist(),
            _servo_text(self.servo),
            self.mode.tolist(),
            self.f_from,
            self.f_until,
            self.tangent_sign,
        )


def _servo_text(servo: tuple[tuple[str, float], ...]) -> tuple:
    """The servos of the axle boxes as comparable values: one ``(technology, force)`` where
    every box has the same servo, else the eight."""
    boxes = tuple((tech.upper(), force) for tech, force in servo)
    return boxes[0] if len(set(boxes)) == 1 else boxes


def _creep_problem(creep: Any, grid: Any) -> tuple[str, str] | None:
    """``(field, message)`` for a creep law or FASTSIM grid the simulator does not take."""
    if creep not in CREEP_LAWS:
        return "creep", f"expected one of {', '.join(repr(c) for c in CREEP_LAWS)}, got {creep!r}"
    lo, hi = FASTSIM_TABLE_GRID_RANGE if creep == "fastsim_table" else FASTSIM_GRID_RANGE
    if isinstance(grid, bool) or not isinstance(grid, int) or not lo <= grid <= hi:
        return "fastsim_grid", (
            f"expected an integer {lo}-{hi} (strips and elements per contact"
            + (", tabulated" if creep == "fastsim_table" else "")
            + f"), got {grid!r}"
        )
    return None


def _number(spec: RunSpec, key: str, default: float | None = None) -> float:
    value = spec.condition_data.get(key, default)
    if value is None and default is None:
        raise SimulationError(f"condition {spec.condition}: {key}", "missing; expected a number")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise SimulationError(f"condition {spec.condition}: {key}", f"expected a number, got {value!r}") from None
    if isinstance(value, bool) or math.isnan(number):
        raise SimulationError(f"condition {spec.condition}: {key}", f"expected a number, got {value!r}")
    return number


def _condition(spec: RunSpec) -> _Condition:
    """The running condition of ``spec`` (raises a located :class:`SimulationError`); what
    the vehicle can integrate is checked by :func:`_run_size`."""
    c = spec.condition_data
    speed_kmh = _number(spec, "speed_kmh")
    if not 0 < speed_kmh < math.inf:
        raise SimulationError(f"condition {spec.condition}: speed_kmh", f"expected a speed > 0 km/h, got {speed_kmh:g}")
    radius = c.get("radius_m")
    radius = None if radius is None else _number(spec, "radius_m")
    if radius is not None and not math.isfinite(radius):
        radius = None
    if radius is not None and not radius > 0:
        raise SimulationError(
            f"condition {spec.condition}: radius_m", f"expected a radius > 0 m (or inf), got {radius:g}"
        )
    deficiency = _number(spec, "cant_deficiency_m_per_s2", 0.0)
    transition = _number(spec, "transition_length_m", 0.0) or 100.0
    for key, value in (("cant_deficiency_m_per_s2", deficiency), ("transition_length_m", transition)):
        if not math.isfinite(value) or value < 0:
            raise SimulationError(f"condition {spec.condition}: {key}", f"expected a finite number >= 0, got {value:g}")
    hand = str(c.get("hand") or "left").strip().lower()
    if hand not in ("left", "right"):
        raise SimulationError(f"condition {spec.condition}: hand", f"{hand!r}: expected left or right")
    return _Condition(speed_kmh / 3.6, radius, deficiency, transition, 1.0 if hand == "left" else -1.0)


def _run_size(cond: _Condition, rp: RunParams) -> tuple[float, int]:
    """Run length [m] and integration steps of a condition; a run over :data:`MAX_STEPS`
    steps, or at a speed outside :data:`SPEED_RANGE_KMH`, is refused before anything is
    allocated."""
    low, high = SPEED_RANGE_KMH
    if not low <= cond.speed * 3.6 <= high:
        raise SimulationError(
            "speed_kmh",
            f"{cond.speed * 3.6:g} km/h is outside the {low:g}-{high:g} km/h the bundled "
            "vehicle simulator runs (below 10 km/h its creep-damped modes make a run's steps too short)",
        )
    if cond.radius is None:
        length = rp.tangent_length_m
    else:
        length = rp.curve_lead_in_m + cond.transition + rp.curve_circular_m
    dt = rp.step_for(cond.speed)
    steps = length / cond.speed / dt
    if not steps <= MAX_STEPS:
        raise SimulationError(
            "run length",
            f"{length:g} m at {cond.speed * 3.6:g} km/h is {steps:,.0f} steps of "
            f"{dt * 1e3:g} ms; the bundled vehicle simulator runs at most {MAX_STEPS:,} "
            "steps per run (shorten the transitions or raise the speed)",
        )
    return length, int(math.ceil(steps))


def _integrator_label(rp: RunParams, dt: float) -> str:
    """How a result's metadata names its integration."""
    if rp.rtol > 0:
        pos, vel, oil = rp.error_scales
        return (
            f"RK4, adaptive step (embedded 3rd-order error <= {rp.rtol:g} x (scale + |x|), scales {pos:g} m | rad, "
            f"{vel:g} m/s | rad/s, oil column {oil:g} m; step <= {rp.h_max * 1e3:g} ms, first {dt * 1e3:g} ms)"
        )
    return f"RK4, fixed step {dt * 1e3:g} ms"


def _layout(cond: _Condition, rp: RunParams):
    """Track layout and run length [m] of the leading wheelset for a condition."""
    if cond.radius is None:
        return tangent_track(rp.tangent_length_m + 100.0), rp.tangent_length_m, None
    cant = cant_for_deficiency(cond.radius, cond.speed, cond.deficiency)
    lay = curve_track(
        cond.radius, cond.transition, cant, rp.curve_circular_m + 50.0, lead_in=rp.curve_lead_in_m, lead_out=10.0
    )
    arc_start = rp.curve_lead_in_m + cond.transition
    length = arc_start + rp.curve_circular_m
    return lay, length, (arc_start, length)


@lru_cache(maxsize=16)
def _irregularity(level: str, seed: int, length: float):
    return synthesise_irregularity(IrregularitySpec(level=level, seed=seed), length + 60.0, ds=GRID_DS, start=-40.0)


def _track_values(layout, irr, grid: np.ndarray, hand: float = 1.0) -> np.ndarray:
    """Track fields on ``grid``; ``hand`` -1 mirrors the layout into a right-hand curve
    (curvature, its rate and the cant change sign; the irregularity is the seed's)."""
    kap = layout.curvature(grid)
    vals = np.empty((6, grid.size))
    vals[0] = hand * kap
    vals[1] = hand * layout.curvature_rate(grid)
    vals[2] = hand * layout.cant_angle(grid)
    if irr is None:
        vals[3:] = 0.0
    else:
        a, _, c = irr.at(grid)
        vals[3] = a
        vals[4] = np.gradient(a, grid)
        vals[5] = c
    return vals


class VehicleSimulator(Simulator):
    """Bundled vehicle-dynamics simulator (numpy): severities from simulation."""

    name = "vehicle"
    version = "0.2.0"
    #: Time histories only when a spec asks (``options={"time_series": True}``): about 2.5 MB a run.
    time_series_on_request = True
    description = (
        "Bundled vehicle model (numpy, numba-compiled equations of motion): car body, 2 bogies, 4 wheelsets, S1002/60E1 contact, "
        "Kalker/SHE (or FASTSIM) creep, reduced HSA/EHA servos, radial steering, ORE B176 track, EN 14363 indicators"
    )

    def __init__(
        self,
        params: VehicleParams | None = None,
        run_params: RunParams | None = None,
        workers: int | None = None,
        creep: str = DEFAULT_CREEP,
        fastsim_grid: int = DEFAULT_FASTSIM_GRID,
    ) -> None:
        self.params = params or VehicleParams()
        self.run_params = run_params or RunParams()
        problem = _creep_problem(creep, fastsim_grid)
        if problem:
            raise SimulationError(f"vehicle.{problem[0]}", problem[1])
        #: the creep law of every contact: "she" (Kalker's linear theory saturated after
        #: Shen-Hedrick-Elkins), "fastsim" (Kalker's FASTSIM on a
        #: ``fastsim_grid`` x ``fastsim_grid`` grid: the simplified theory, which treats large
        #: spin and combined creepage element by element; about 10x the cost of a run at 16)
        #: or "fastsim_table" (that FASTSIM tabulated once and interpolated, :mod:`.fastsim`;
        #: the default)
        self.creep = creep
        self.fastsim_grid = fastsim_grid
        #: processes for :meth:`run_many` (default: the machine's cores, at most 2 batches
        #: per condition); 1 runs everything in this process. Never more than the CPUs
        #: (:func:`fmea.bounds.usable_cpus`; :meth:`from_config` notes a cap).
        self.workers = min(int(workers) if workers else 2, usable_cpus())
        self._pool: ProcessPoolExecutor | None = None

    #: Keys a study's ``[simulators.vehicle]`` table may set (:meth:`from_config`).
    CONFIG_KEYS = ("workers", "creep", "fastsim_grid", "tolerance")

    @classmethod
    def from_config(cls, table: Mapping[str, Any], *, location: str, base_dir: Any = None) -> VehicleSimulator:
        """Build from a study's ``[simulators.vehicle]`` table: ``workers`` (processes for a
        batch, a positive integer), ``creep`` ("she", "fastsim" or "fastsim_table", the default),
        ``fastsim_grid`` (FASTSIM's grid, 4-200; 4-32 tabulated) and ``tolerance`` (the adaptive integrator's, 0 < tolerance < 1, default
        :attr:`RunParams.rtol`; 0 for fixed RK4 steps); the vehicle's parameters are the
        plugin's own (they are part of every result's key). Any other key or a wrong type is
        one :class:`~fmea.errors.StudyError` naming ``location.key``."""
        from fmea.model.schema import suggestion

        for key in table:
            if key not in cls.CONFIG_KEYS:
                raise StudyError(
                    f"{location}.{key}",
                    f"unknown key{suggestion(str(key), cls.CONFIG_KEYS)} "
                    f"(expected one of {', '.join(cls.CONFIG_KEYS)})",
                )
        workers = table.get("workers")
        if workers is not None and (
            isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256
        ):
            raise StudyError(f"{location}.workers", f"expected an integer 1-256 (processes), got {workers!r}")
        if workers is not None:
            workers = worker_count(workers, f"{location}.workers")  # more processes than CPUs only share them
        creep = table.get("creep", DEFAULT_CREEP)
        grid = table.get("fastsim_grid", DEFAULT_FASTSIM_GRID)
        problem = _creep_problem(creep, grid)
        if problem:
            raise StudyError(f"{location}.{problem[0]}", problem[1])
        run_params = None
        if "tolerance" in table:
            tol = table["tolerance"]
            if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (tol == 0 or 0 < tol < 1):
                raise StudyError(
                    f"{location}.tolerance",
                    "expected 0 (fixed RK4 steps) or a number between 0 and 1 "
                    f"(the adaptive steps' error tolerance), got {tol!r}",
                )
            run_params = dataclasses.replace(RunParams(), rtol=float(tol))
        return cls(workers=workers, creep=creep, fastsim_grid=grid, run_params=run_params)

    @property
    def source_label(self) -> str:
        """How outputs name this source: with its creep law, the default's too (it decides every
        contact force, so the reader of a worksheet or report sees it), and an integrator other
        than the default."""
        notes = [self.creep_label]
        rtol = self.run_params.rtol
        if rtol != RunParams().rtol:
            notes.append("fixed RK4 steps" if rtol <= 0 else f"step tolerance {rtol:g}")
        base = f"simulator {self.name} {self.version}"
        return f"{base} ({'; '.join(notes)})" if notes else base

    @property
    def creep_label(self) -> str:
        """The creep law in words, with FASTSIM's grid and whether it is tabulated."""
        if self.creep == "she":
            return "Kalker linear, Shen-Hedrick-Elkins saturation"
        grid = f"Kalker FASTSIM, {self.fastsim_grid} x {self.fastsim_grid} elements per contact"
        return grid + (", tabulated" if self.creep == "fastsim_table" else "")

    @property
    def fingerprint(self) -> str:
        """What besides name and version determines the results: every vehicle and run
        parameter and the source code of this package (a results store keys runs on it, so
        changing a parameter or editing the model reruns)."""
        import hashlib
        import json

        from fmea.severity.campaign.keys import code_fingerprint

        from .actuator_params import EXPLICIT_LAMINAR_PRESSURE, EXPLICIT_RELIEF_GAIN, eha_params, hsa_params

        servos = {
            f"{t}{f}": dataclasses.asdict(fn(f))
            for t, fn in (("HSA", hsa_params), ("EHA", eha_params))
            for f in (20.0, 40.0)
        }
        blob = json.dumps(
            {
                "params": dataclasses.asdict(self.params),
                "run": dataclasses.asdict(self.run_params),
                "servos": servos,
                "explicit_laminar_pressure": EXPLICIT_LAMINAR_PRESSURE,
                "explicit_relief_gain": EXPLICIT_RELIEF_GAIN,
                "recording": kernel.RECORDING_SCHEME,
                "code": code_fingerprint(__package__),
                # the default creep law adds nothing: earlier stores stay valid
                **(
                    {}
                    if self.creep == "she"
                    else {
                        "creep": self.creep,
                        "fastsim_grid": self.fastsim_grid,
                        "fastsim_scheme": kernel.FASTSIM_SCHEME,
                        **({"fastsim_table": kernel.TABLE_SPEC} if self.creep == "fastsim_table" else {}),
                    }
                ),
            },
            sort_keys=True,
            default=repr,
        )
        return hashlib.sha256(blob.encode()).hexdigest()

    # -- protocol ----------------------------------------------------------------------
    def _architecture_problem(self, spec: RunSpec) -> str:
        """Why this vehicle cannot simulate the spec's scheme, or '' if it can: it is the
        paper's vehicle — four wheelsets, an actuator (or traction rod) at each of the axle
        boxes w1-left … w4-right, linkages within a wheelset, one active HSA or EHA channel
        with at most one stand-by channel."""
        sd = spec.scheme_data
        positions = list(sd.get("positions") or [])
        unknown = [p for p in [*positions, *(sd.get("vehicle_positions") or [])] if p not in _BOXES]
        if unknown:
            return (
                f"position {unknown[0]!r} is not an axle box of the bundled vehicle (4 wheelsets, positions "
                "w1-left … w4-right)"
            )
        if sd.get("backup", "none") not in SUPPORTED_BACKUPS:
            return f"back-up {sd.get('backup')!r} is not one of {', '.join(SUPPORTED_BACKUPS)}"
        channels = list(sd.get("channels") or [])
        for ch in channels:
            for tech in {channel_technology_at(ch, p) for p in positions}:
                if str(tech).upper() not in ("HSA", "EHA"):
                    return f"technology {tech!r} has no servo model here (HSA and EHA have)"
        roles = [ch.get("role") for ch in channels]
        if channels and (roles.count("active") != 1 or roles.count("standby") > 1 or int(sd.get("needed", 1)) != 1):
            return "the vehicle models one active channel with at most one stand-by channel (no votes)"
        for link in sd.get("linkages") or []:
            wheelsets = {p.split("-")[0] for p in link.get("positions", [])}
            if len(wheelsets) != 1:
                return f"linkage {link.get('group')!r} couples positions of different wheelsets"
        return ""

    def check_campaign(self, specs: Sequence[RunSpec]) -> None:
        """Refuse, in one line naming the scheme, an architecture this vehicle cannot simulate,
        and, naming the condition and field, a running condition it cannot run (speed range,
        run length)."""
        seen: set[str] = set()
        for spec in specs:
            if spec.condition not in seen:
                seen.add(spec.condition)
                try:
                    _run_size(_condition(spec), self.run_params)
                except SimulationError as exc:
                    where = (
                        exc.location
                        if exc.location.startswith("condition")
                        else f"condition {spec.condition}: {exc.location}"
                    )
                    # (a speed out of range is named as the condition's field)
                    raise SimulationError(f"severity source vehicle: {where}", exc.message) from None
            problem = self._architecture_problem(spec)
            if problem:
                raise SimulationError(
                    f"severity source vehicle: scheme {spec.scheme}",
                    f"the bundled vehicle simulator cannot simulate it: {problem}; rate this study with "
                    "recorded results (--severity FILE.csv), the command plugin or another simulator "
                    "(fmea plugins)",
                )

    def supports(self, spec: RunSpec) -> bool:
        """The paper vehicle's schemes (see :meth:`_architecture_problem`), its three failure
        types and any tangent or curve condition with a speed."""
        if self._architecture_problem(spec):
            return False
        if not spec.scheme_data.get("positions") and spec.failure is not None:
            return False
        if spec.failure is not None:
            try:
                FaultSpec.from_failure_data(spec.failure_data)
            except SimulationError:
                return False
        try:
            _condition(spec)
        except SimulationError:
            return False
        return True

    def run(self, spec: RunSpec) -> RunResult:
        """Simulate one run."""
        return self.run_many([spec])[0]

    def run_many(self, specs: Sequence[RunSpec]) -> list[RunResult]:
        """Simulate many runs: over the simulator's worker processes one run per task, longest
        first; in this process (``workers=1``) one task per running condition. Results in the
        order of ``specs``; the first failing spec's :class:`SimulationError` is raised."""
        specs = list(specs)
        groups: dict[tuple, list[int]] = {}
        for i, spec in enumerate(specs):
            _condition(spec)  # a condition out of range is named, not merely "not supported"
            if not self.supports(spec):
                raise SimulationError(
                    spec.label,
                    "not supported by the vehicle simulator (scheme layout, technology, failure type or condition)",
                )
            c = _condition(spec)
            groups.setdefault((c.speed, c.radius, c.deficiency, c.transition, c.hand), []).append(i)
        if self.workers > 1 and len(specs) > 1:
            # one run per task, longest first: the pool's workers take the next task as they
            # finish, so none waits for a slower worker's batch (runs are integrated one by
            # one in any case; a task costs a few milliseconds to send and set up)
            cost = [
                (-_run_size(_condition(specs[idx[0]]), self.run_params)[1], i) for idx in groups.values() for i in idx
            ]
            tasks = [[i] for _, i in sorted(cost)]
            pool = self._worker_pool(specs[tasks[0][0]])
            try:
                done = list(pool.map(self._run_group_safe, [[specs[i] for i in t] for t in tasks]))
            except BaseException:
                self.close()  # a broken or interrupted pool is not reused
                raise
        else:
            tasks = list(groups.values())  # one task per condition: its track is set up once
            done = [self._run_group_safe([specs[i] for i in t]) for t in tasks]
        results: list[RunResult | None] = [None] * len(specs)
        errors: dict[int, tuple[str, str]] = {}
        for idx, res in zip(tasks, done):
            if isinstance(res, tuple):  # (location, message) of a SimulationError
                errors[idx[0]] = res
                continue
            for i, r in zip(idx, res):
                results[i] = r
        if errors:
            raise SimulationError(*errors[min(errors)])
        return cast("list[RunResult]", results)  # no task failed: each one filled its runs' slots

    def _worker_pool(self, spec: RunSpec) -> ProcessPoolExecutor:
        """The simulator's process pool, started at the first parallel batch and kept for the
        next ones (a campaign's batches of 16 would otherwise fork and load the compiled
        kernel again every time). The compiled kernel and the contact table are loaded here
        first, so the forked workers inherit them; the workers die with this process
        (:func:`fmea.severity.campaign.lifeline.worker_pool`)."""
        if self._pool is None:
            self.warm_up(spec)
            self._pool = worker_pool(self.workers, fork=True, where="the vehicle simulator's workers")
            self._pool_finalizer = weakref.finalize(self, self._pool.shutdown, wait=True, cancel_futures=True)
        return self._pool

    def warm_up(self, spec: RunSpec) -> None:
        """Load (or compile, the first time after installing: ~10 s) the compiled kernel and
        build the contact table in this process: one right-hand side of ``spec``'s run.

        When the contact table (or, with ``creep = "fastsim_table"``, the FASTSIM table) has to
        be built (a first run), the kernel is compiled meanwhile in a forked process on another
        core (:func:`_compile_kernel`: the same argument types, stand-in tables) into numba's
        disk cache, which this process then loads: the one-core jobs overlap, saving the tables'
        1–2 s (and 4 s) of a first run's wall time. Should
        that process fail or take longer than :data:`COMPILE_WAIT_S`, this process compiles
        the kernel itself, as without it."""
        cond = _condition(spec)
        cfg, _, _ = self._configure([spec], cond, n_steps=0)
        dt = self.run_params.step_for(cond.speed)
        compiling = None
        if usable_cpus() > 1 and not self._tables_cached():
            compiling = _start_compiling(self, cfg, dt)
        model = self._model(cfg, dt)  # builds the contact table (and the FASTSIM table)
        if compiling is not None:
            compiling.join(COMPILE_WAIT_S)
            if compiling.is_alive():
                compiling.kill()
                compiling.join()
        integrate(model, 0, 1)

    def _tables_cached(self) -> bool:
        """Whether the tables this simulator's runs need load from the disk cache."""
        if not contact_lookup_is_cached(self.params.wheel_rail):
            return False
        if self.creep == "fastsim_table":
            from .fastsim import fastsim_table_is_cached

            return fastsim_table_is_cached(self.fastsim_grid)
        return True

    def close(self) -> None:
        """Stop the worker processes (a later batch starts new ones)."""
        pool, self._pool = self._pool, None
        if pool is not None:
            self._pool_finalizer.detach()
            pool.shutdown(wait=True, cancel_futures=True)

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_pool"] = None  # a pool is this process's own; a copy starts its own
        state.pop("_pool_finalizer", None)
        return state

    # -- internals -----------------------------------------------------------------------
    def _model(self, cfg: BatchConfig, dt: float) -> VehicleModel:
        """The batch model of ``cfg`` at step ``dt`` [s] with this simulator's creep law."""
        rp = self.run_params
        return VehicleModel(
            cfg,
            self.params,
            dt=dt,
            rtol=rp.rtol,
            h_max=rp.h_max,
            error_scales=rp.error_scales,
            creep=self.creep,
            fastsim_grid=self.fastsim_grid,
        )

    def _run_setup(self, spec: RunSpec, cond: _Condition) -> _RunSetup:
        """What of ``spec`` the integration uses besides its condition and track: stiffnesses,
        actuators, servo, fault modes and window (raises a located :class:`SimulationError`)."""
        p, rp = self.params, self.run_params
        k_rod = np.zeros(8)
        k_par = np.zeros(8)
        has = np.zeros(8, bool)
        k_link = np.zeros(4)
        mode = np.full(8, FAULT_NONE)
        f_from = math.inf
        f_until = math.inf
        tsign = 1.0
        servo: tuple[tuple[str, float], ...] = (("HSA", 20.0),) * 8
        sd = spec.scheme_data
        positions = list(sd.get("positions") or [])
        if not positions:
            k_rod[:] = float(sd.get("passive_stiffness_N_per_m") or p.k_traction_rod)
            return _RunSetup(k_rod, k_par, has, k_link, servo, mode, f_from, f_until, tsign)
        active = [ch for ch in sd.get("channels", []) if ch.get("role", "active") == "active"] or list(sd["channels"])
        ch = active[0]
        force = float(ch["force_max_kN"])
        # a box without an actuator takes the first one's servo: it is never used there
        servo = tuple(
            (channel_technology_at(ch, name if name in positions else positions[0]), force) for name in _BOXES
        )
        for name in positions:
            has[_BOXES.index(name)] = True
        for link in sd.get("linkages") or []:
            k_link[int(link["positions"][0].split("-")[0][1:]) - 1] = p.k_linkage
        if sd.get("backup") == "parallel-spring":
            k_par[:] = float(sd.get("parallel_spring_N_per_m") or p.k_parallel)
        if spec.failure is not None:
            fs = FaultSpec.from_failure_data(spec.failure_data, location=f"{spec.label}: failure_data")
            targets = list(spec.failure_data.get("targets") or [])
            if fs.target == "all" or not targets:
                if fs.target == "one":
                    targets = [fs.actuator]
                elif fs.target == "group":
                    targets = [f"w{fs.wheelset}-left", f"w{fs.wheelset}-right"]
                else:
                    targets = _BOXES
            for name in targets:
                if name not in _BOXES:
                    raise SimulationError(
                        f"{spec.label}: failure_data.targets",
                        f"unknown actuator position {name!r}; expected w1-left … w4-right",
                    )
                j = _BOXES.index(name)
                if has[j]:
                    mode[j] = _FAULT_CODES[fs.mode]
            start = float(spec.failure_data.get("start_position_m", rp.fault_position_m))
            f_from = start
            if sd.get("backup") == "redundant":
                f_until = start + cond.speed * fs.detection_delay_s
            tsign = fs.tangent_sign
        return _RunSetup(k_rod, k_par, has, k_link, servo, mode, f_from, f_until, tsign)

    def equivalence_key(self, spec: RunSpec) -> str | None:
        """The same text for two specs whose integrations are the same — same condition,
        track and seed, stiffnesses, actuators and servo, and the same fault over the same
        stretch — so that a campaign simulates them once (a stand-by that takes over at the
        fault's onset leaves the run fault-free; a scheme's id, its back-up label and the
        fault tree behind a failure case do not enter the physics); ``None`` for a spec this
        simulator cannot run."""
        try:
            cond = _condition(spec)
            setup = self._run_setup(spec, cond)
        except (SimulationError, KeyError, TypeError, ValueError):
            return None
        if not setup.f_from < setup.f_until:  # the fault never acts: exactly the fault-free run
            setup = dataclasses.replace(
                setup, mode=np.full(8, FAULT_NONE), f_from=math.inf, f_until=math.inf, tangent_sign=1.0
            )
        seed = spec.seed if spec.irregularity else None
        return repr((cond, spec.irregularity, seed, setup.describe(), sorted(spec.options.items())))

    def _configure(self, specs: list[RunSpec], cond: _Condition, n_steps: int | None = None):
        """The batch configuration of ``specs`` (one condition ``cond``), the steps of the run
        (or ``n_steps``: none are counted or bounded) and the arc of a curve."""
        p, rp = self.params, self.run_params
        B = len(specs)
        if n_steps is None:
            _, n_steps = _run_size(cond, rp)  # bounded before anything is allocated
        layout, length, arc = _layout(cond, rp)
        grid = np.arange(-40.0, length + 40.0, GRID_DS)
        tv = np.empty((B, 6, grid.size))
        cache: dict[tuple, np.ndarray] = {}
        setups = [self._run_setup(spec, cond) for spec in specs]
        for b, spec in enumerate(specs):
            key = (spec.irregularity, spec.seed)
            if key not in cache:
                irr = _irregularity(rp.irregularity_level, spec.seed, length + 40.0) if spec.irregularity else None
                cache[key] = _track_values(layout, irr, grid, cond.hand)
            tv[b] = cache[key]
        servo_par = [servo_params(*box) for u in setups for box in u.servo]
        cfg = BatchConfig(
            speed=np.full(B, cond.speed),
            track=TrackGrid(float(grid[0]), GRID_DS, tv),
            s_start=np.zeros(B),
            k_rod=np.array([u.k_rod for u in setups]),
            k_par=np.array([u.k_par for u in setups]),
            has_act=np.array([u.has_act for u in setups]),
            k_link=np.array([u.k_link for u in setups]),
            servo=ServoArrays.from_params(servo_par, explicit=True).reshape((B, 8)),
            stroke=np.full((B, 8), 0.010),
            fault_mode=np.array([u.mode for u in setups]),
            fault_from=np.array([u.f_from for u in setups]),
            fault_until=np.array([u.f_until for u in setups]),
            tangent_sign=np.array([u.tangent_sign for u in setups]),
            k_bushing=p.k_bushing,
            n_steps=n_steps,
        )
        return cfg, n_steps, arc

    def _run_group_safe(self, specs: list[RunSpec]) -> list[RunResult] | tuple[str, str]:
        """:meth:`_run_group`, with a :class:`SimulationError` returned as (location,
        message) so that it crosses process boundaries intact."""
        try:
            return self._run_group(specs)
        except SimulationError as exc:
            return (exc.location, exc.message)

    def _run_group(self, specs: list[RunSpec]) -> list[RunResult]:
        rp = self.run_params
        cond = _condition(specs[0])
        t0 = time.perf_counter()
        cfg, n_steps, arc = self._configure(specs, cond)
        dt = rp.step_for(cond.speed)
        model = self._model(cfg, dt)
        rec = integrate(model, n_steps, rp.record_every(dt), labels=[s.label for s in specs])
        wall = time.perf_counter() - t0
        out = []
        for b, spec in enumerate(specs):
            out.append(self._result(spec, rec, b, cond, arc, wall / len(specs), n_steps, dt))
        return out

    def _result(
        self, spec: RunSpec, rec, b: int, cond: _Condition, arc, wall: float, n_steps: int, dt: float
    ) -> RunResult:
        rp, p = self.run_params, self.params
        fs = 1.0 / (dt * rp.record_every(dt))
        s = rec.s[b]
        # filter the whole record, then assess from the settle distance on, without the
        # last 0.2 s (four periods of the 20 Hz corner: the zero-phase filter's end zone)
        keep = (s >= rp.settle_m) & (rec.t <= rec.t[-1] - 4.0 / 20.0)
        ss = s[keep]
        try:
            # the five recorded signals filtered in one call (per signal the same arithmetic;
            # one call instead of five halves the filtering's cost, most of it per call)
            signals = (rec.Y[b], rec.Q[b], rec.attack[b], rec.wear[b], rec.body_acc[b])
            filtered = en.lowpass_zero_phase(np.concatenate(signals, axis=1).T, fs)[:, keep]
            Yf, Qf, attack_f, wear_f, acc = np.split(filtered, np.cumsum([x.shape[1] for x in signals])[:-1])
            if np.any(Qf <= 0):
                raise SimulationError(
                    spec.label, "a wheel unloaded completely (filtered Q <= 0): Y/Q undefined, wheel lift"
                )
            outward = np.array([1.0, -1.0] * 4)[:, None]
            yq = en.sliding_mean(Yf / Qf, ss)
            sumy = en.sliding_mean((Yf[0::2] + Yf[1::2]) / 1e3, ss)
            aoa = en.sliding_mean(attack_f * 1e3, ss)
            wear = en.sliding_mean(wear_f, ss)
        except SimulationError as exc:
            raise SimulationError(spec.label, exc.message) from None
        ind: dict[str, Any] = {}
        yqv = yq.value.reshape(4, 2, -1)
        # EN 14363: the magnitude of (Y/Q)2m, worst wheel of each wheelset; the 99.85 % value
        # of each wheel is the larger of its 99.85 % and negated 0.15 % percentiles
        ind["y_over_q"] = np.abs(yqv).max(axis=(1, 2)).tolist()
        ind["y_over_q_p99_85"] = en.assessment_values(yqv.reshape(8, -1)).reshape(4, 2).max(axis=1).tolist()
        # the flange-climbing sense (Y pushing the rail outwards, positive) of the same windows
        yq_climb = outward.reshape(4, 2, 1) * yqv
        ind["y_over_q_flange_climb"] = yq_climb.max(axis=(1, 2)).tolist()
        ind["track_shift_force_kN"] = np.abs(sumy.value).max(axis=1).tolist()
        ind["track_shift_force_kN_p99_85"] = en.assessment_values(sumy.value).tolist()
        ind["attack_angle_mrad"] = np.abs(aoa.value).max(axis=1).tolist()
        ind["attack_angle_mrad_p99_85"] = en.assessment_values(aoa.value).tolist()
        ind["wear_number_N"] = wear.value.max(axis=1).tolist()
        ind["wear_number_N_p99_85"] = np.percentile(wear.value, 99.85, axis=1).tolist()
        ind["lateral_acceleration_m_per_s2"] = np.abs(acc).max(axis=1).tolist()
        ind["lateral_acceleration_m_per_s2_p99_85"] = en.assessment_values(acc).tolist()
        for k, v in ind.items():
            if not all(math.isfinite(x) for x in v):
                raise SimulationError(spec.label, f"indicator {k} is not finite")
        meta: dict[str, Any] = {
            "simulator": self.name,
            "version": self.version,
            "integrator": _integrator_label(rp, dt),
            "recording": f"every {1e3 * dt * rp.record_every(dt):g} ms, {kernel.RECORDING_SCHEME}",
            "creep_law": self.creep_label,
            "steps": int(rec.steps[b, 0]),
            "rejected_steps": int(rec.steps[b, 1]),
            "rhs_evaluations": int(rec.steps[b, 2]),
            "step_range_ms": [1e3 * rec.steps[b, 3], 1e3 * rec.steps[b, 4]],
            "simulated_time_s": float(rec.t[-1]),
            "distance_m": float(s[-1]),
            "wall_time_s_share": wall,
            "speed_m_per_s": cond.speed,
            "max_actuator_force_kN": (np.abs(rec.act_force[b]).max(axis=0) / 1e3).tolist(),
        }
        settled = s >= rp.settle_m
        bog = rec.bogie_acc[b][settled].T
        sb = s[settled]
        f0 = float(np.clip(cond.speed / 8.4, 2.0, 8.0))  # kinematic hunting frequency, γe ≈ 0.18
        span = float(sb[-1] - sb[0])
        edge = min(4.0 / max(f0 - 2.0, 0.1), 0.2 * span / cond.speed)  # the filter's edge zones [s]
        try:
            rms = en.bogie_lateral_acceleration_rms(
                bog, sb, fs, f0, window=min(100.0, 0.5 * span), step=min(10.0, 0.05 * span), edge_time=edge
            )
        except SimulationError as exc:
            raise SimulationError(spec.label, exc.message) from None
        limit = en.bogie_instability_limit(p.m_bogie / 1e3)
        per_bogie = rms.value.max(axis=1)  # (2,) leading bogie first
        # EN 14363 stability criterion as an indicator per wheelset (each wheelset reports its
        # bogie frame's value), with its limit, so the core can rank it like Y/Q and ΣY
        ind["bogie_lateral_acceleration_rms_m_per_s2"] = [float(per_bogie[w // 2]) for w in range(4)]
        ind["bogie_lateral_acceleration_rms_limit_m_per_s2"] = [float(limit)] * 4
        meta["bogie_lateral_rms_max_m_per_s2"] = float(per_bogie.max())
        meta["bogie_lateral_rms_limit_m_per_s2"] = limit
        # EN 14363 running stability: the bogie-frame r.m.s. above the limit means hunting
        meta["hunting"] = bool(meta["bogie_lateral_rms_max_m_per_s2"] > meta["bogie_lateral_rms_limit_m_per_s2"])
        if arc is not None:
            a0, a1 = arc
            names = ("attack_angle_mrad", "track_shift_force_kN", "y_over_q", "wear_number_N")
            steady: dict[str, list[float]] = {k: [] for k in names}
            spread: dict[str, list[float]] = {k: [] for k in names}
            for w, off in enumerate(p.wheelset_offsets):
                sw = s - off
                m = (sw >= a0 + 20.0) & (sw <= a1)
                if not m.any():
                    continue
                yqw = rec.Y[b][m, 2 * w : 2 * w + 2] / rec.Q[b][m, 2 * w : 2 * w + 2]
                worst = int(np.argmax(np.abs(yqw.mean(axis=0))))
                samples = (
                    rec.attack[b][m, w] * 1e3,
                    (rec.Y[b][m, 2 * w] + rec.Y[b][m, 2 * w + 1]) / 1e3,
                    np.abs(yqw[:, worst]),
                    rec.wear[b][m, w],
                )
                for name, x in zip(names, samples):
                    steady[name].append(float(np.mean(x)))
                    spread[name].append(float(np.std(x)))
                # Y/Q: the magnitude of the worst wheel's mean (its samples keep their sign)
                steady["y_over_q"][-1] = float(np.abs(yqw.mean(axis=0)).max())
            meta["steady_state"] = steady
            # the standard deviation of each over the same stretch: near zero when the run has
            # settled, large when the "steady" value is the mean of an oscillation
            meta["steady_state_spread"] = spread
        ts = None
        if spec.options.get("time_series"):
            ts = {"t_s": rec.t.tolist(), "s_m": s.tolist()}
            for w in range(4):
                ts[f"attack_angle_mrad_w{w + 1}"] = (rec.attack[b][:, w] * 1e3).tolist()
                ts[f"track_shift_force_kN_w{w + 1}"] = ((rec.Y[b][:, 2 * w] + rec.Y[b][:, 2 * w + 1]) / 1e3).tolist()
                ts[f"wear_number_N_w{w + 1}"] = rec.wear[b][:, w].tolist()
                for j, side in enumerate(("left", "right")):
                    sign = 1.0 if side == "left" else -1.0  # flange-climbing sense, as in the paper's plots
                    ts[f"y_over_q_w{w + 1}_{side}"] = (sign * rec.Y[b][:, 2 * w + j] / rec.Q[b][:, 2 * w + j]).tolist()
                    ts[f"Q_kN_w{w + 1}_{side}"] = (rec.Q[b][:, 2 * w + j] / 1e3).tolist()
                    ts[f"actuator_force_kN_w{w + 1}_{side}"] = (rec.act_force[b][:, 2 * w + j] / 1e3).tolist()
                ts[f"lateral_displacement_mm_w{w + 1}"] = (rec.y_rel[b][:, w] * 1e3).tolist()
                ts[f"body_lateral_acceleration_m_per_s2_w{w + 1}"] = rec.body_acc[b][:, w].tolist()
            ts["curvature_estimate_1_per_km"] = (rec.kappa_est[b][:, 0] * 1e3).tolist()
            # the EN 14363 quantities whose maxima are the indicators, per 2 m window (every
            # 0.5 m) of the assessed section, the largest magnitude over the wheels (wheelsets):
            # what the report plots against the limits (their own abscissa, distance_m)
            ts["distance_m"] = yq.centre.tolist()
            ts["y_over_q"] = np.abs(yq.value).max(axis=0).tolist()
            ts["track_shift_force_kN"] = np.abs(sumy.value).max(axis=0).tolist()
            ts["attack_angle_mrad"] = np.abs(aoa.value).max(axis=0).tolist()
        return RunResult(spec=spec, indicators=ind, time_series=ts, metadata=meta)


#: How long :meth:`VehicleSimulator.warm_up` waits for the kernel compiled aside [s]: ten
#: times its compile time on a 2-core machine.
COMPILE_WAIT_S = 120.0


def _start_compiling(sim: VehicleSimulator, cfg: BatchConfig, dt: float) -> multiprocessing.process.BaseProcess:
    """A forked process running :func:`_compile_kernel`, started (it dies with this one)."""
    proc = multiprocessing.get_context("fork").Process(
        target=_compile_kernel, args=(sim, cfg, dt, os.getpid()), name="fmea-kernel-compile", daemon=True
    )
    proc.start()
    return proc


def _compile_kernel(sim: VehicleSimulator, cfg: BatchConfig, dt: float, parent_pid: int) -> None:
    """In a forked process: compile the kernel for ``cfg``'s run into numba's disk cache, for the
    argument types of a model on a stand-in contact table of the real one's types
    (:func:`.vehicle.stand_in_lookup`) and a stand-in FASTSIM table
    (:func:`.fastsim.stand_in_table`), so that the parent, building the real tables meanwhile,
    finds the kernel compiled. Compiled, not run (:func:`.vehicle.compile_integrator`): the
    kernel run on the stand-ins reads outside them (a segmentation fault of this process where
    the parent has loaded the kernel already). A failure exits with status 1, quietly: the
    parent then compiles the kernel itself."""
    from fmea.severity.campaign.lifeline import die_with_parent

    from . import fastsim, vehicle

    die_with_parent(parent_pid)
    vehicle.contact_lookup = vehicle.stand_in_lookup  # type: ignore[assignment]  # this process only, and it ends here
    fastsim.fastsim_table = fastsim.stand_in_table  # type: ignore[assignment]  # likewise
    try:
        vehicle.compile_integrator(sim._model(cfg, dt))
    except BaseException:
        raise SystemExit(1) from None
