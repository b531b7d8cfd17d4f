"""Fault injection at the actuator and controller level, with dynamic (stand-by) redundancy.

Failure modes (paper Section 4.2, Table 6):

* ``inverse`` — inverse control: the controller commands the opposite displacement
  (``x_ref → −x_ref``), so the actuator pushes the wheelset the wrong way;
* ``max_force`` — hard-over: the valve or PWM command is forced to ±1, so the actuator pushes
  with its full force. In curves the direction is against the correct one (the paper's worst
  case): ``−sign(x_ref)`` while |x_ref| exceeds ``reference_threshold_m``; on tangent track
  (no steering command) it is ``tangent_sign``;
* ``zero_force`` — no force: the stand-by valve (HSA) or bypass valve (EHA) opens
  (``standby``), the supply is lost (``pressure_loss``: HSA supply falls to return pressure;
  EHA power lost, which also opens its normally-open bypass valve), or the piston seal fails
  so the chambers are joined (``free_piston``).

Targets: one actuator (by name, the paper's front left ``w1-left``), one group (the
actuators of one wheelset) or all active actuators. A fault switches on at a time or at a
travelled distance.

Dynamic redundancy (schemes A3, B3, C3): each active actuator may have a stand-by partner,
isolated (stand-by/bypass valve open) in normal service. When a targeted actuator fails, its
partner takes over ``detection_delay_s`` after the onset (zero by default, as the paper
assumes a suitable detection system): the failed actuator is isolated and the partner's valve
closes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from fmea.errors import SimulationError

from .actuators import ActuatorInputs

FAULT_MODES = ("inverse", "max_force", "zero_force")
ZERO_FORCE_MECHANISMS = ("standby", "pressure_loss", "free_piston")
TARGETS = ("one", "group", "all")

_MODE_ALIASES = {
    "inverse": "inverse",
    "inverse_control": "inverse",
    "max_force": "max_force",
    "maximum_force": "max_force",
    "hard_over": "max_force",
    "hardover": "max_force",
    "zero_force": "zero_force",
    "free": "zero_force",
}


@dataclass(frozen=True)
class ActuatorLayout:
    """The actuators of one vehicle, in the order of the actuator state arrays.

    ``names[i]`` is ``w<k>-<side>`` for active actuators and ``w<k>-<side>/standby`` for
    stand-by ones; ``partner[i]`` is the index of the stand-by actuator of active actuator
    ``i`` (−1 if none, and −1 for stand-by actuators themselves).
    """

    names: tuple[str, ...]
    wheelset: tuple[int, ...]
    side: tuple[str, ...]
    standby: tuple[bool, ...]
    partner: tuple[int, ...]
    technology: tuple[str, ...] = ()
    force_kN: tuple[float, ...] = ()

    @classmethod
    def build(
        cls,
        n_wheelsets: int = 4,
        sides: Sequence[str] = ("left", "right"),
        redundant: bool = False,
        active: tuple[str, float] = ("HSA", 20.0),
        standby: tuple[str, float] | None = None,
    ) -> ActuatorLayout:
        """Active actuators wheelset by wheelset (``sides`` each; C schemes have one side),
        then, if ``redundant``, one stand-by partner per active actuator in the same order.
        ``active`` and ``standby`` are the channels' (technology, force_kN); the stand-by
        channel defaults to the active one's (dissimilar redundancy: give it)."""
        names, ws, sd, sb, tech, force = [], [], [], [], [], []
        for w in range(1, n_wheelsets + 1):
            for side in sides:
                names.append(f"w{w}-{side}")
                ws.append(w)
                sd.append(side)
                sb.append(False)
                tech.append(active[0])
                force.append(float(active[1]))
        n_active = len(names)
        partner = [n_active + i if redundant else -1 for i in range(n_active)]
        if redundant:
            sb_tech, sb_force = standby if standby is not None else active
            for i in range(n_active):
                names.append(f"{names[i]}/standby")
                ws.append(ws[i])
                sd.append(sd[i])
                sb.append(True)
                partner.append(-1)
                tech.append(sb_tech)
                force.append(float(sb_force))
        return cls(tuple(names), tuple(ws), tuple(sd), tuple(sb), tuple(partner), tuple(tech), tuple(force))

    @classmethod
    def from_scheme_data(
        cls, data: Mapping[str, Any], location: str = "scheme_data", n_wheelsets: int = 4
    ) -> ActuatorLayout:
        """The layout of a :class:`~fmea.severity.simulator.RunSpec`'s ``scheme_data``: ``layout``
        both-sides (8 actuators) | one-side-linkage (left only, 4) | passive (none);
        ``backup`` redundant adds the stand-by channel; ``channels`` give each role's
        technology and force_max_kN. Raises :class:`~fmea.errors.SimulationError` naming the
        field on values it cannot use."""
        layout = data.get("layout")
        sides_by_layout = {"both-sides": ("left", "right"), "one-side-linkage": ("left",), "passive": ()}
        if layout not in sides_by_layout:
            raise SimulationError(f"{location}.layout", f"{layout!r}: expected one of {', '.join(sides_by_layout)}")
        channels = data.get("channels") or []
        roles: dict[str, tuple[str, float]] = {}
        for i, ch in enumerate(channels):
            try:
                role, tech, force = str(ch["role"]), str(ch["technology"]), float(ch["force_max_kN"])
            except (KeyError, TypeError, ValueError):
                raise SimulationError(
                    f"{location}.channels[{i}]", "expected role, technology and force_max_kN"
                ) from None
            if role not in ("active", "standby"):
                raise SimulationError(f"{location}.channels[{i}].role", f"{role!r}: expected active or standby")
            if ch["technology"] is None:
                raise SimulationError(
                    f"{location}.channels[{i}].technology",
                    "a technology per position group: this layout takes one technology per channel",
                )
            if tech not in ("HSA", "EHA"):
                raise SimulationError(
                    f"{location}.channels[{i}].technology", f"{tech!r}: this simulator models HSA and EHA"
                )
            roles[role] = (tech, force)
        sides = sides_by_layout[layout]
        if not sides:
            return cls((), (), (), (), (), (), ())
        if "active" not in roles:
            raise SimulationError(f"{location}.channels", "no active channel")
        redundant = data.get("backup") == "redundant"
        if redundant and "standby" not in roles:
            raise SimulationError(f"{location}.channels", "backup is redundant but there is no standby channel")
        return cls.build(n_wheelsets, sides, redundant, roles["active"], roles.get("standby"))

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Position of the actuator called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no actuator {name!r} (have {', '.join(self.names)})") from None


@dataclass(frozen=True)
class FaultSpec:
    """One failure case: mode, targets, when it starts, and mode details."""

    mode: str
    target: str = "one"
    actuator: str = "w1-left"
    wheelset: int = 1
    actuators: tuple[str, ...] = ()
    start_time_s: float | None = 0.0
    start_position_m: float | None = None
    mechanism: str = "standby"
    tangent_sign: float = 1.0
    reference_threshold_m: float = 1e-4
    detection_delay_s: float = 0.0

    def __post_init__(self) -> None:
        if self.mode not in FAULT_MODES:
            raise ValueError(f"fault mode must be one of {FAULT_MODES}, got {self.mode!r}")
        if self.target not in TARGETS and not self.actuators:
            raise ValueError(f"fault target must be one of {TARGETS}, got {self.target!r}")
        if self.mechanism not in ZERO_FORCE_MECHANISMS:
            raise ValueError(f"zero-force mechanism must be one of {ZERO_FORCE_MECHANISMS}, got {self.mechanism!r}")
        if (self.start_time_s is None) == (self.start_position_m is None):
            raise ValueError("give exactly one of start_time_s and start_position_m")
        if self.tangent_sign not in (1.0, -1.0):
            raise ValueError(f"tangent_sign must be +1 or -1, got {self.tangent_sign}")
        if self.detection_delay_s < 0:
            raise ValueError(f"detection_delay_s must be ≥ 0, got {self.detection_delay_s}")

    @classmethod
    def from_failure_data(cls, data: Mapping[str, Any], location: str = "failure_data") -> FaultSpec:
        """Build from a :class:`~fmea.severity.simulator.RunSpec`'s ``failure_data``.

        Keys: ``type`` (or ``mode``): inverse-control | max-force | zero-force (``-``/``_`` and
        case are ignored); ``configuration`` (or ``target``): one | group | all; optional
        ``actuator`` (name, for one), ``wheelset`` (1-based, for group), ``targets`` or
        ``actuators`` (a non-empty list of names overrides the configuration; the study's
        failure cases give ``targets``, empty for "all"), ``start_time_s`` or
        ``start_position_m``, ``mechanism`` (standby | pressure_loss | free_piston),
        ``tangent_sign``, ``detection_delay_s``. Raises
        :class:`~fmea.errors.SimulationError` naming the field on bad values.
        """
        raw = data.get("type", data.get("mode"))
        if raw is None:
            raise SimulationError(f"{location}.type", "missing: expected inverse-control, max-force or zero-force")
        mode = _MODE_ALIASES.get(str(raw).strip().lower().replace("-", "_").replace(" ", "_"))
        if mode is None:
            raise SimulationError(
                f"{location}.type", f"unknown failure type {raw!r}: expected inverse-control, max-force or zero-force"
            )
        target = str(data.get("configuration", data.get("target", "one"))).strip().lower()
        if target not in TARGETS:
            raise SimulationError(f"{location}.configuration", f"{target!r}: expected one of {', '.join(TARGETS)}")
        kwargs: dict[str, Any] = {"mode": mode, "target": target}
        for key, conv in (
            ("actuator", str),
            ("wheelset", int),
            ("start_position_m", float),
            ("mechanism", str),
            ("tangent_sign", float),
            ("detection_delay_s", float),
            ("reference_threshold_m", float),
        ):
            if key in data:
                try:
                    kwargs[key] = conv(data[key])
                except (TypeError, ValueError):
                    raise SimulationError(
                        f"{location}.{key}", f"{data[key]!r} is not a valid {conv.__name__}"
                    ) from None
        if "start_time_s" in data:
            try:
                kwargs["start_time_s"] = float(data["start_time_s"])
            except (TypeError, ValueError):
                raise SimulationError(f"{location}.start_time_s", f"{data['start_time_s']!r} is not a number") from None
        elif "start_position_m" in kwargs:
            kwargs["start_time_s"] = None
        for key in ("actuators", "targets"):  # the study's failure cases call them targets
            if key in data:
                acts = data[key]
                if not isinstance(acts, (list, tuple)) or not all(isinstance(a, str) for a in acts):
                    raise SimulationError(f"{location}.{key}", "expected a list of actuator names")
                if acts:
                    kwargs["actuators"] = tuple(acts)
        try:
            return cls(**kwargs)
        except ValueError as exc:
            raise SimulationError(location, str(exc)) from None


@dataclass
class FaultInjector:
    """Turns the nominal actuator inputs into the faulty ones for a layout and a fault.

    ``fault=None`` is the fault-free run (stand-by actuators stay isolated throughout).
    """

    layout: ActuatorLayout
    fault: FaultSpec | None = None
    targets: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.targets = self.target_mask()

    def target_mask(self) -> np.ndarray:
        """Boolean mask over the layout: the actuators the fault hits (active ones only)."""
        lay = self.layout
        mask = np.zeros(len(lay), dtype=bool)
        f = self.fault
        if f is None:
            return mask
        active = ~np.array(lay.standby, dtype=bool)
        if f.actuators:
            for name in f.actuators:
                mask[lay.index(name)] = True
        elif f.target == "one":
            mask[lay.index(f.actuator)] = True
        elif f.target == "group":
            mask = (np.array(lay.wheelset) == f.wheelset) & active
            if not mask.any():
                raise KeyError(f"no actuators on wheelset {f.wheelset}")
        else:
            mask = active.copy()
        return mask

    def is_on(self, t: float, s: float = 0.0) -> bool:
        """Whether the fault is present at time ``t`` [s] / travelled distance ``s`` [m]."""
        f = self.fault
        if f is None:
            return False
        if f.start_time_s is not None:
            return t >= f.start_time_s
        return s >= f.start_position_m  # type: ignore[operator]  # no start time: a start position (FaultSpec)

    def taken_over(self, t: float, s: float = 0.0, speed: float = 0.0) -> bool:
        """Whether the stand-by partners have taken over (onset + detection delay)."""
        f = self.fault
        if f is None:
            return False
        if f.start_time_s is not None:
            return t >= f.start_time_s + f.detection_delay_s
        return s >= f.start_position_m + speed * f.detection_delay_s  # type: ignore[operator]  # as in is_on

    def switch_times(self) -> list[float]:
        """Times [s] where the inputs jump (for integrators to restart at); empty for
        position-triggered faults."""
        f = self.fault
        if f is None or f.start_time_s is None:
            return []
        return sorted({f.start_time_s, f.start_time_s + f.detection_delay_s})

    def apply(self, t: float, inputs: ActuatorInputs, s: float = 0.0, speed: float = 0.0) -> ActuatorInputs:
        """The inputs every actuator sees at ``t``/``s``, from the nominal ``inputs`` (one
        entry per actuator in layout order; ``x_ref`` is the fault-free command)."""
        lay = self.layout
        n = len(lay)
        x_ref = np.broadcast_to(np.asarray(inputs.x_ref, dtype=float), (n,)).copy()
        override = (
            np.full(n, np.nan) if inputs.override is None else np.broadcast_to(inputs.override, (n,)).astype(float)
        )
        isolate = inputs.flag("isolate", n).copy()
        power_loss = inputs.flag("power_loss", n).copy()
        standby = np.array(lay.standby, dtype=bool)
        isolate |= standby  # stand-by channels wait with their valve open

        f = self.fault
        if f is not None and self.is_on(t, s):
            hit = self.targets
            if f.mode == "inverse":
                x_ref = np.where(hit, -x_ref, x_ref)
            elif f.mode == "max_force":
                curve = np.abs(x_ref) > f.reference_threshold_m
                direction = np.where(curve, -np.sign(x_ref), f.tangent_sign)
                override = np.where(hit, direction, override)
            else:
                if f.mechanism == "pressure_loss":
                    power_loss |= hit
                else:
                    isolate |= hit
            if self.taken_over(t, s, speed):
                partners = np.array(lay.partner)
                has = hit & (partners >= 0)
                isolate |= has  # the failed channel is isolated ...
                isolate[partners[has]] = False  # ... and its stand-by takes over
        return replace(inputs, x_ref=x_ref, override=override, isolate=isolate, power_loss=power_loss)
