"""Equations of motion of the bogie vehicle, batched over many runs, and their integration.

Model
=====
One car body, two bogie frames, four wheelsets (paper Section 3.2, Table 3), written in
track-following coordinates (each body's coordinates are relative to the track frame at its
own position along the track; the track frame is banked by the cant):

* wheelset i (4): lateral ``y``, yaw ``psi`` (= the angle of attack), longitudinal ``u``
  (relative to its nominal place on the bogie); its roll and height follow the rigid
  wheel–rail contact (:mod:`.contact` table of the lateral displacement relative to the
  rails), its spin is quasi-static (free rolling: no net longitudinal creep force);
* bogie frame j (2): lateral, yaw, roll;
* car body: lateral, yaw, roll;
* per axle box the longitudinal primary element of the scheme: passive traction rod
  (10 MN/m), actuator in series with a 50 MN/m bushing, 5 MN/m parallel spring (row 2), the
  passive linkage of the C schemes (a stiff element on the symmetric motion of the two axle
  boxes of a wheelset), always in parallel with the coil spring;
* the yaw dampers as Maxwell elements (series mount stiffness) with blow-off, one internal
  state each;
* the reduced actuator of :mod:`.reduced` (three states: oil-column end, spool opening or motor
  speed, PI integrator) and the steering filter (two states).

Vertical load transfer: each wheelset's two wheel loads follow from its vertical and roll
equilibrium under the primary spring forces (which carry body and bogie roll), the lateral
contact forces acting at rail level and the cant-deficiency load — quasi-static, because the
wheelset's vertical and roll motions are slaved to the contact. The normal force at each
contact follows from the wheel load and the contact angle with the lateral creep force's
vertical component. Two-point contact: each wheel has a tread and a flange-side contact slot
from the table (first and second point, :class:`ContactLookup`); the wheel load splits between
them by the Hertz approach over the tabulated gap (:func:`.kernel.normal_loads`). Creep forces per
contact: Hertz ellipse (exact semi-axes, scaled from a per-newton table as ``N^(1/3)``),
Kalker linear coefficients, Shen–Hedrick–Elkins saturation (:mod:`.creep`). Cant deficiency enters as the lateral load ``−m a_nc`` on every body (track
frame), curvature rate as the yaw acceleration of the frame.

Relative kinematics between two bodies A and B on the track (B at ``l`` ahead of A): B's
lateral and yaw seen from A's frame get the versine ``l² (2κ_A + κ_B)/6`` and heading
``l (κ_A + κ_B)/2`` (exact for piecewise-linear curvature) and the cant twist.

Integrator
==========
Classical fixed-step RK4, compiled (:mod:`.kernel`, numba): each run's whole integration
loop and right-hand side run as machine code, one run after the other; this module packs a
batch's configuration for the kernel (:class:`VehicleModel`) and unpacks its records
(:func:`integrate`). Step 2 ms: the fastest modes are the creep-damped wheelset modes, ``2 f22 / (m V)`` ≈ 450 s⁻¹
at 20 m/s (f22 ≈ 7.5 MN per wheel), the wheelset yaw on 2 x 50 MN/m bushings (≈ 370 rad/s),
the flange-contact lateral stiffness (≈ 400 rad/s), the yaw-damper mounts (k/c = 50 s⁻¹) and
the servo-valve spool (333 s⁻¹), the HSA valve at a stalled force limit (≤ 470 s⁻¹ with
:data:`~simplugins.vehicle.actuator_params.EXPLICIT_LAMINAR_PRESSURE`) and a blown yaw damper
(500 s⁻¹) and, stiffest, flange contact (S1002's nearly conformal flange root: ω ≈ 1150
rad/s, damped by creep only as 1/V); RK4 is stable for |λ dt| < 2.78 (2.83 on undamped
oscillatory modes): 2 ms in curves, 1.5 ms at 176 km/h (see
:attr:`~simplugins.vehicle.vehicle_params.RunParams.dt_fast`). The actuators' stiff oil
column is in series with the bushing as one spring (the reduced model's force equation
written for the oil column's end), which is what makes an explicit step possible; the
steering filter and precedence delay line are updated once per step (zero-order hold).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import cast

import numpy as np
from numpy.typing import NDArray

from fmea.errors import SimulationError

from . import kernel
from .contact import contact_table
from .creep import STEEL, hertz_contact, kalker_coefficients
from .profiles import WheelRailGeometry
from .reduced import ServoArrays
from .vehicle_params import GRAVITY, ControlParams, RunParams, VehicleParams

FloatArray = NDArray[np.float64]

# ---- state layout ---------------------------------------------------------------------
N_DOF = 21
YW, PSIW, UW = slice(0, 4), slice(4, 8), slice(8, 12)
YB, PSIB, PHIB = slice(12, 14), slice(14, 16), slice(16, 18)
YC, PSIC, PHIC = 18, 19, 20
ACT = slice(42, 50)  # oil-column end of the 8 axle-box actuators: F = k_s (L - d) [m]
INNER = slice(50, 58)  # HSA spool opening [-] or EHA motor speed [rad/s]
INTEG = slice(58, 66)  # PI integrators [m s]
YD = slice(66, 70)  # yaw-damper internal displacement (bogie 0 L, 0 R, 1 L, 1 R) [m]
FILT = slice(70, 72)  # steering low-pass (value, rate)
N_STATES = 72

#: Axle boxes in order w1-left, w1-right, ..., w4-right; side sign +1 left, -1 right.
SIDE = np.array([1.0, -1.0] * 4)
BOX_WS = np.repeat(np.arange(4), 2)
#: +1 for the leading wheelset of its bogie (box "away" from the bogie centre = +x), -1 trailing.
LEAD = np.array([1.0, -1.0, 1.0, -1.0])
BOX_E = LEAD[BOX_WS]
WS_BOGIE = np.array([0, 0, 1, 1])

FAULT_NONE, FAULT_INVERSE, FAULT_MAX, FAULT_ZERO = (
    kernel.FAULT_NONE,
    kernel.FAULT_INVERSE,
    kernel.FAULT_MAX,
    kernel.FAULT_ZERO,
)


# ---- contact table with per-newton Hertz and Kalker coefficients -----------------------
#: Wheel-profile coordinate [m] (S1002, from the tape circle, flange side negative) that
#: separates the tread slot from the flange-side slot of a wheel when the contact table has
#: only one contact point: the S1002 tread/flange-root transition at -26 mm, where the
#: contact jumps (4.5-5.5 mm of lateral displacement) and never rests.
SLOT_SPLIT_S = -0.024


@dataclass(frozen=True)
class ContactLookup:
    """Two-point contact quantities on a uniform grid of ``y`` relative to the rails, for the
    left wheel (a right wheel at ``y`` is the mirror of a left wheel at ``-y``, so one lookup
    at ``side * y`` serves all 8 wheels).

    Each wheel has two contact slots: ``T`` (tread side, larger profile coordinate) and ``F``
    (flange side). Per slot: rolling radius ``r``, contact angle ``delta``, lateral position
    ``yc``, the vertical ``gap`` to the rail (0 for the point the rigid wheelset rests on, the
    table's second-point gap for the other, :data:`~.contact.GAP2_FAR` where there is none),
    Hertz semi-axes and approach at 1 N (``a1``, ``b1`` [m/N^(1/3)], ``pen1`` [m/N^(2/3)]) and
    Kalker's C11, C22, C23, C33 (they depend only on the ellipse shape). Slots keep their
    identity across the contact jumps, so linear interpolation never mixes a tread point
    with a flange point. The wheelset roll (``roll``, ``droll``) is the rigid table's.
    """

    y0: float
    dy: float
    n: int
    values: FloatArray  # (n_fields, n)
    y_max: float
    r0: float  # nominal rolling radius of the table's geometry [m]
    b0: float  # half distance of the tape circles [m]

    SLOT_FIELDS = ("r", "delta", "yc", "gap", "a1", "b1", "pen1", "C11", "C22", "C23", "C33")
    FIELDS = ("roll", "droll") + tuple(f"{k}_T" for k in SLOT_FIELDS) + tuple(f"{k}_F" for k in SLOT_FIELDS)

    def lookup(self, y: FloatArray) -> FloatArray:
        """All fields at ``y`` (any shape) by linear interpolation: ``(n_fields, *y.shape)``."""
        t = np.nan_to_num(np.clip((y - self.y0) / self.dy, 0.0, self.n - 1.0))  # NaN: diverged run
        i = np.minimum(t.astype(np.intp), self.n - 2)
        w = t - i
        v0 = self.values[:, i]
        return v0 + (self.values[:, i + 1] - v0) * w


@lru_cache(maxsize=4)
def contact_lookup(geometry: WheelRailGeometry | None = None) -> ContactLookup:
    """The two-slot contact lookup of the S1002/60E1 table for ``geometry``: built once (1–2 s)
    and then loaded from the disk cache of :mod:`.table_cache`, keyed on the geometry and the
    source of the modules that compute it (this one, :mod:`.contact`, :mod:`.profiles`,
    :mod:`.creep`)."""
    from .table_cache import cached_arrays

    geom = geometry or WheelRailGeometry()

    def compute() -> dict[str, np.ndarray]:
        lk = build_contact_lookup(geom)
        return {"values": lk.values, "scalars": np.array([lk.y0, lk.dy, lk.n, lk.y_max, lk.r0, lk.b0])}

    arrays = cached_arrays("contact-lookup", repr(geom), _contact_sources(), compute)
    y0, dy, n, y_max, r0, b0 = (float(v) for v in arrays["scalars"])
    return ContactLookup(y0, dy, int(n), arrays["values"], y_max, r0, b0)


def contact_lookup_is_cached(geometry: WheelRailGeometry | None = None) -> bool:
    """Whether :func:`contact_lookup` of ``geometry`` will load from the disk cache (milliseconds)
    rather than build the table (1–2 s)."""
    from .table_cache import is_cached

    return is_cached("contact-lookup", repr(geometry or WheelRailGeometry()), _contact_sources())


def stand_in_lookup(geometry: WheelRailGeometry | None = None) -> ContactLookup:
    """A contact lookup with the types of :func:`contact_lookup`'s (a C-ordered float array of
    every field, float scalars, the geometry's radius and tape-circle distance) and no contact
    in it: enough for numba to compile the kernel for a run's argument types, nothing a run
    could use (every field 0)."""
    geom = geometry or WheelRailGeometry()
    n = 3
    return ContactLookup(
        -1e-3, 1e-3, n, np.zeros((len(ContactLookup.FIELDS), n)), 1e-3, geom.r0, geom.tape_circle_half_distance
    )


def _contact_sources() -> list[Path]:
    """The modules the contact lookup is computed by, each read from its file (a module's
    ``__file__`` is None only for a namespace package)."""
    from . import contact as contact_module
    from . import creep, profiles

    return [Path(cast(str, m.__file__)) for m in (contact_module, creep, profiles)] + [Path(__file__)]


def build_contact_lookup(geometry: WheelRailGeometry) -> ContactLookup:
    """Compute the two-slot contact lookup (see :class:`ContactLookup`) from the rigid contact
    table of ``geometry`` (:func:`.contact.contact_table`)."""
    from .contact import GAP2_FAR

    tab = contact_table(geometry)
    col = tab.column
    geom = tab.geometry
    first = {k: col(f"{k}_L") for k in ("r", "delta", "yc", "s", "kwx", "kwy", "kry")}
    second = {k: col(f"{k}2_L") for k in ("r", "delta", "yc", "s", "kwx", "kwy", "kry")}
    gap2 = col("gap2_L")
    has2 = gap2 < GAP2_FAR
    # the first point is the tread slot when it lies on the field side of the second one,
    # or (without a second point) on the field side of the tread/flange-root transition
    first_is_T = np.where(has2, first["s"] >= second["s"], first["s"] >= SLOT_SPLIT_S)
    out: dict[str, FloatArray] = {"roll": col("roll"), "droll": np.gradient(col("roll"), tab.y)}
    for slot, mine in (("T", first_is_T), ("F", ~first_is_T)):
        pt = {k: np.where(mine, first[k], second[k]) for k in first}
        gap = np.where(mine, 0.0, np.where(has2, gap2, GAP2_FAR))
        A = 0.5 * pt["kwx"]  # the rail is straight along x
        B = np.maximum(0.5 * (pt["kwy"] + pt["kry"]), 1e-3)
        h = hertz_contact(np.ones_like(A), A, B)
        C = kalker_coefficients(h.a / h.b, STEEL.nu)
        vals = {
            "r": pt["r"],
            "delta": pt["delta"],
            "yc": pt["yc"],
            "gap": gap,
            "a1": h.a,
            "b1": h.b,
            "pen1": h.penetration,
            "C11": C.C11,
            "C22": C.C22,
            "C23": C.C23,
            "C33": C.C33,
        }
        for k in ContactLookup.SLOT_FIELDS:
            out[f"{k}_{slot}"] = vals[k]
    values = np.vstack([out[k] for k in ContactLookup.FIELDS])
    return ContactLookup(
        float(tab.y[0]),
        tab.dy,
        tab.y.size,
        values,
        float(tab.y[-1]),
        float(geom.r0),
        float(geom.tape_circle_half_distance),
    )


# ---- per-run configuration -------------------------------------------------------------
@dataclass
class TrackGrid:
    """Track quantities of every run on a common uniform distance grid (runs x fields x
    points): curvature [1/m], its rate [1/m²], cant angle [rad], alignment [m], its slope
    [-], cross level [rad]."""

    s0: float
    ds: float
    values: FloatArray  # (B, 6, G)

    FIELDS = ("kappa", "dkappa", "cant", "y_irr", "dy_irr", "cl_irr")

    def at(self, s: FloatArray) -> FloatArray:
        """Values at positions ``s`` (B, P) -> (6, B, P)."""
        G = self.values.shape[2]
        t = np.clip((s - self.s0) / self.ds, 0.0, G - 1.0)
        i = np.minimum(t.astype(np.intp), G - 2)
        w = t - i
        b = np.arange(s.shape[0])[:, None]
        v0 = self.values[b, :, i]  # (B, P, 6)
        v1 = self.values[b, :, i + 1]
        return np.moveaxis(v0 + (v1 - v0) * w[..., None], -1, 0)


@dataclass
class BatchConfig:
    """Everything that differs between the runs of one batch (arrays over runs ``B``)."""

    speed: FloatArray  # (B,) [m/s]
    track: TrackGrid
    s_start: FloatArray  # (B,) leading-wheelset position at t = 0 [m]
    k_rod: FloatArray  # (B, 8) traction rod [N/m]
    k_par: FloatArray  # (B, 8) parallel spring [N/m]
    has_act: NDArray[np.bool_]  # (B, 8)
    k_link: FloatArray  # (B, 4) linkage on the symmetric box motion [N/m]
    servo: ServoArrays  # (B, 8) reduced-servo parameters of every box (HSA or EHA)
    stroke: FloatArray  # (B, 8) [m]
    fault_mode: NDArray[np.int_]  # (B, 8)
    fault_from: FloatArray  # (B,) leading-wheelset position where the fault starts [m]
    fault_until: FloatArray  # (B,) position where a stand-by takes over [m] (inf: never)
    tangent_sign: FloatArray  # (B,)
    k_bushing: float = 50e6
    n_steps: int = 0

    @property
    def n_runs(self) -> int:
        return int(self.speed.shape[0])


@dataclass
class Record:
    """Recorded signals, each (B, n_records, k)."""

    t: FloatArray
    s: FloatArray  # (B, n) leading wheelset position
    Y: FloatArray  # wheel-on-rail lateral force per wheel [N] (8)
    Q: FloatArray  # vertical wheel force [N] (8)
    attack: FloatArray  # wheelset yaw relative to the track [rad] (4)
    wear: FloatArray  # wear number per wheelset, both wheels [N] (4)
    body_acc: FloatArray  # car-body lateral acceleration above each wheelset [m/s²] (4)
    bogie_acc: FloatArray  # bogie-frame lateral acceleration [m/s²] (2)
    act_force: FloatArray  # actuator force per box [N] (8)
    y_rel: FloatArray  # wheelset lateral displacement relative to the rails [m] (4)
    kappa_est: FloatArray  # filtered curvature estimate [1/m] (1)
    #: per run: accepted steps, rejected steps, right-hand sides evaluated, shortest and
    #: longest step [s] (:func:`.kernel.integrate_run`)
    steps: FloatArray | None = None


# ---- the model -------------------------------------------------------------------------
@dataclass
class VehicleModel:
    """The batched right-hand side; see the module docstring. The equations are compiled
    once, in :mod:`.kernel` (per run); this class packs a batch's configuration for it."""

    cfg: BatchConfig
    p: VehicleParams = field(default_factory=VehicleParams)
    ctrl: ControlParams = field(default_factory=ControlParams)
    dt: float = RunParams().dt
    #: the integrator: ``rtol`` 0 for fixed steps of ``dt``, else the local error tolerance of
    #: adaptive steps of at most ``h_max`` [s] (:func:`.kernel.integrate_run`; ``dt`` is then the
    #: first step and the grid of the precedence delay line)
    rtol: float = 0.0
    h_max: float = 0.0
    error_scales: tuple[float, float, float] | None = None
    #: the creep law: "she" (Kalker linear, Shen-Hedrick-Elkins saturation), "fastsim"
    #: (Kalker's FASTSIM on a ``fastsim_grid`` x ``fastsim_grid`` grid per contact) or
    #: "fastsim_table" (that FASTSIM tabulated, :mod:`.fastsim`)
    creep: str = "she"
    fastsim_grid: int = 0

    def __post_init__(self) -> None:
        p, cfg = self.p, self.cfg
        self.lk = contact_lookup(p.wheel_rail)
        self.ws_off = -np.array(p.wheelset_offsets)  # x of the wheelsets rel. leading [m]
        self.bg_off = -np.array(p.bogie_offsets)
        self.body_off = -p.body_offset
        self.omega_f = 2 * np.pi * self.ctrl.filter_cutoff_hz
        self.filter_delay = np.sqrt(2.0) / self.omega_f
        B = cfg.n_runs
        self.hist = np.zeros((B, cfg.n_steps + 2))  # filtered curvature per step
        self.step_index = 0
        V = cfg.speed
        # precedence: steps of delay for each wheelset (leading: 0)
        delay = np.maximum(-self.ws_off[None, :] / V[:, None] - self.filter_delay, 0.0)
        delay[:, 0] = 0.0
        self.delay_steps = np.rint(delay / self.dt).astype(np.int64)  # (B, 4)
        self.diverged = np.zeros(B, dtype=bool)
        self.diverged_reason = [""] * B
        self.k = kernel.pack_params(
            p, self.ctrl, self.lk.r0, self.lk.b0, STEEL.G, GRAVITY, self.relax_time, cfg.k_bushing
        )
        #: the kernel's ``fastsim`` argument: None for the law without FASTSIM (compiled without
        #: it), else the grid and the table (one row: evaluated at every contact)
        self.fastsim = None if self.creep == "she" else (np.int64(self.fastsim_grid), self._fastsim_table())
        self.run = np.ascontiguousarray(
            np.column_stack([V, cfg.s_start, cfg.fault_from, cfg.fault_until, cfg.tangent_sign, cfg.k_link]),
            dtype=float,
        )
        sv = cfg.servo
        rows = [cfg.k_rod, cfg.k_par, cfg.has_act.astype(float), cfg.stroke, cfg.fault_mode.astype(float)]
        rows += [np.broadcast_to(np.asarray(getattr(sv, name), dtype=float), (B, 8)) for name in kernel.SERVO_FIELDS]
        self.box = np.ascontiguousarray(np.stack(rows, axis=1))  # (B, fields, 8)
        self.track = np.ascontiguousarray(cfg.track.values)
        self.lk_rows = np.ascontiguousarray(self.lk.values.T)  # one row per table position: one lookup, few cache lines

    def _fastsim_table(self) -> np.ndarray:
        if self.creep == "fastsim_table":
            from .fastsim import fastsim_table

            return fastsim_table(int(self.fastsim_grid))
        return np.zeros((1, 1, 1, 1, 2), dtype=np.float32)

    @property
    def relax_time(self) -> float:
        """Time constant [s] at which a non-working actuator's oil-column end follows its box:
        one step ``dt`` with fixed steps; half the longest adaptive step, so that no step
        makes the relaxation (``λ h`` <= 2) unstable."""
        return max(self.dt, self.h_max / 2.0) if self.rtol > 0 else self.dt

    def error_scale(self) -> FloatArray:
        """Per state the scale [state units] of the adaptive integrator's error test, the same
        for every run of the batch (0: unchecked): :attr:`~.vehicle_params.RunParams.error_scales` for the bodies'
        positions and velocities, the yaw-damper states and the actuators' oil-column ends;
        the actuators' spool / motor states, PI integrators and the steering filter are
        checked through the force they produce (the oil-column end) and the motion it drives."""
        pos, vel, oil = RunParams().error_scales if self.error_scales is None else self.error_scales
        sc = np.zeros(N_STATES)
        sc[:N_DOF] = pos
        sc[N_DOF : 2 * N_DOF] = vel
        sc[YD] = pos
        sc[ACT] = oil
        return sc

    def rhs(self, t: float, x: FloatArray, want: bool | str = False) -> tuple[FloatArray, dict | None]:
        """d/dt of the state ``x`` (B, N_STATES) at time ``t``; with ``want`` also the
        recorded outputs, and with ``want="diag"`` also the contact forces per wheelset
        (``Fy_c``, ``Fx_c``, ``Mz_c`` [N, N m]) and the normal force of every wheel's two
        contact slots (``N``, (B, 8, 2)) under ``"diag"`` (for tests and diagnosis). The
        steering's delay line reads :attr:`hist` at :attr:`step_index`."""
        x = np.ascontiguousarray(x, dtype=float)
        B = x.shape[0]
        dx = np.empty_like(x)
        out = np.zeros((B, kernel.OUT_SIZE))
        kernel.rhs_batch(
            float(t),
            x,
            dx,
            out,
            bool(want),
            self.k,
            self.run,
            self.box,
            self.delay_steps,
            self.track,
            self.cfg.track.s0,
            self.cfg.track.ds,
            self.hist,
            int(self.step_index),
            self.lk_rows,
            self.lk.y0,
            self.lk.dy,
            self.fastsim,
        )
        if not want:
            return dx, None
        res: dict = {name: out[:, a:b] for name, (a, b) in kernel.OUT_SLICES.items() if b <= kernel.RECORDED}
        if want == "diag":
            res["diag"] = {name: out[:, a:b] for name, (a, b) in kernel.OUT_SLICES.items() if b > kernel.RECORDED}
            res["diag"]["N"] = res["diag"]["N"].reshape(B, 8, 2)
        return dx, res


def servo_rate(
    x: FloatArray,
    d: FloatArray,
    dd: FloatArray,
    x_ref: FloatArray,
    override: FloatArray,
    working: NDArray[np.bool_],
    k_bushing: float,
    sv: ServoArrays,
    stroke: FloatArray,
    dt: float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The reduced HSA/EHA servo of :mod:`.reduced` (:func:`~.reduced.servo_rates`, the same
    physics and part-1 parameters as ``fmea bench-actuator --model reduced``) on each axle box
    (:func:`.kernel.actuator_box`, what the vehicle's right-hand side calls).

    States per box: ``L`` = ``x[:, ACT]``, the box-side end of the oil column, so that the
    hydraulic force is ``F = k_s (L − d)`` with ``k_s`` the oil column at mid-stroke in series
    with the bushing (``Ḟ = k_s (v_oil − ḋ)`` of the reduced model, written for ``L``:
    ``L̇ = v_oil``); the spool or motor speed; the PI integrator. ``d`` / ``dd`` are the
    displacement and speed of the axle box ("away" from the bogie centre). The PI loop
    measures the piston, ``x_p = d + F / k_b``. The force limit is where the valve flow or the
    pump torque stops the piston (paper Eq. 1, 4, 5), not a clip; the piston stops at the
    stroke ends. A hard-over drives the command to ``override`` (±1). A non-working
    (isolated, zero-force) actuator carries no force: its open valve lets the piston follow
    the box within microseconds, here within one step (``L`` relaxes to ``d`` at ``1/dt``).
    Returns ``(dL/dt, d inner/dt, d integral/dt, force on the box [N])``.
    """
    shape = np.broadcast_shapes(
        x[:, ACT].shape,
        np.shape(d),
        np.shape(dd),
        np.shape(x_ref),
        np.shape(override),
        np.shape(working),
        np.shape(stroke),
        np.shape(sv.area),
    )
    n = int(np.prod(shape))

    def flat(a, dtype=float):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=dtype), shape)).reshape(n)

    svm = np.stack([flat(getattr(sv, name)) for name in kernel.SERVO_FIELDS])
    out = np.empty((4, n))
    kernel.servo_boxes(
        svm,
        flat(x[:, ACT]),
        flat(x[:, INNER]),
        flat(x[:, INTEG]),
        flat(d),
        flat(dd),
        flat(x_ref),
        flat(override),
        flat(working, bool),
        float(k_bushing),
        flat(stroke),
        float(dt),
        out,
    )
    return tuple(o.reshape(shape) for o in out)  # type: ignore[return-value]  # out has the kernel's 4 rows


#: Adaptive steps may average down to ``dt / MEAN_STEP_FLOOR`` before a run is stopped (the
#: bundled study's runs average 1.9–4 times ``dt``; a 10 km/h curve 0.4 times).
MEAN_STEP_FLOOR = 20


def _run_arguments(
    model: VehicleModel,
    b: int,
    n_steps: int,
    record_every: int,
    max_attempts: int,
    rec: np.ndarray,
    t_rec: np.ndarray,
    steps: np.ndarray,
    scale: np.ndarray,
) -> tuple:
    """The arguments of :func:`.kernel.integrate_run` for run ``b`` of ``model``, with the
    batch's error ``scale`` (:meth:`VehicleModel.error_scale`): the one place they are put
    together (:func:`integrate` runs it with them, :func:`compile_integrator` compiles it for
    their types)."""
    cfg = model.cfg
    return (
        n_steps,
        record_every,
        model.dt,
        model.rtol,
        model.h_max,
        max_attempts,
        scale,
        model.lk.y_max - 2e-4,
        rec[b],
        t_rec,
        steps[b],
        model.k,
        model.run[b],
        model.box[b],
        model.delay_steps[b],
        model.track[b],
        cfg.track.s0,
        cfg.track.ds,
        model.hist[b],
        model.lk_rows,
        model.lk.y0,
        model.lk.dy,
        model.fastsim,
    )


def compile_integrator(model: VehicleModel) -> None:
    """Compile :func:`.kernel.integrate_run` (and everything it calls) for the argument types of
    ``model``'s runs into numba's disk cache, without running it: a model built on stand-in
    tables (:func:`stand_in_lookup`) has the real one's types but nothing a run could use, and
    running the compiled code on it reads outside its tables."""
    import numba

    rec = np.empty((1, 1, kernel.RECORDED))
    args = _run_arguments(model, 0, 0, 1, 1000, rec, np.empty(1), np.zeros((1, 5)), model.error_scale())
    kernel.integrate_run.compile(tuple(numba.typeof(a) for a in args))


def integrate(model: VehicleModel, n_steps: int, record_every: int = 2, labels: list[str] | None = None) -> Record:
    """Integrate the batch from rest over ``n_steps * model.dt`` [s], recording every
    ``record_every * model.dt`` (:func:`.kernel.integrate_run`, run by run: fixed RK4 steps of
    ``model.dt``, or adaptive ones with ``model.rtol``); diverging runs (non-finite state, a
    wheelset beyond the contact table, i.e. flange climbing, or a step the error test cannot
    make short enough) stop there and are reported by :class:`~fmea.errors.SimulationError`
    naming them."""
    cfg = model.cfg
    B = cfg.n_runs
    n_rec = n_steps // record_every + 1
    rec = np.empty((B, n_rec, kernel.RECORDED))
    t_rec = np.empty(n_rec)
    steps = np.zeros((B, 5))
    rows = n_rec
    #: a bound on a run's cost: adaptive steps of on average at least dt / MEAN_STEP_FLOOR
    max_attempts = MEAN_STEP_FLOOR * max(n_steps, 1) + 1000
    scale = model.error_scale()
    for b in range(B):
        r, status, t = kernel.integrate_run(
            *_run_arguments(model, b, n_steps, record_every, max_attempts, rec, t_rec, steps, scale)
        )
        if status != kernel.OK:
            why = {
                kernel.NON_FINITE: "non-finite state",
                kernel.OFF_TABLE: "a wheelset left the contact table (|y| > 11.8 mm: flange climbing or divergence)",
                kernel.STEP_UNDERFLOW: f"the error test needed a step under {model.dt * 1e3:g} µs",
                kernel.STEP_LIMIT: f"the error test needed more than {max_attempts:,} steps (the run is "
                f"{n_steps:,} of {model.dt * 1e3:g} ms; a stiffer vehicle than this "
                "simulator is made for)",
            }[status]
            model.diverged[b] = True
            model.diverged_reason[b] = f"{why} at t = {t:.2f} s"
        rows = min(rows, r)
    if model.diverged.any():
        names = labels or [f"run {i}" for i in range(B)]
        bad = [f"{names[i]}: {model.diverged_reason[i]}" for i in np.flatnonzero(model.diverged)]
        raise SimulationError(bad[0].split(":")[0], "simulation diverged — " + "; ".join(bad))
    rec_t = t_rec[:rows]
    s = cfg.s_start[:, None] + cfg.speed[:, None] * rec_t[None, :]
    fields = {name: rec[:, :rows, a:b] for name, (a, b) in kernel.OUT_SLICES.items() if b <= kernel.RECORDED}
    return Record(t=rec_t, s=s, steps=steps, **fields)
