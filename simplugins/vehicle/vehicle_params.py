"""Every parameter of the vehicle model in one place, with where each value comes from.

*paper* = paper Table 3 / Section 3.2 (or the notes' reading of it); everything else is
*chosen* here, with the reason. Nothing else in :mod:`simplugins.vehicle.vehicle` hard-codes a
vehicle number. SI units throughout (kg, m, N, s, rad); heights are above the rail top.

Geometry of the model (x forward, y left, z up; wheelset 1 leads):

* wheelsets at 0, −2.5, −16, −18.5 m behind the leading one (wheelbase 2.5 m, bogie pivots
  16 m apart, *paper*), bogie centres at −1.25 and −17.25 m, car-body centre at −9.25 m;
* longitudinal primary elements (traction rod / actuator + bushing / parallel spring /
  linkage rods) at ±a = ±1.05 m: the half actuator spacing that reproduces the paper's ΔL of
  6.6 mm at R200 (Eq. 6, shared with :class:`simplugins.vehicle.control.SteeringParams`);
* primary coil springs at ±1.0 m, secondary air springs at ±1.0 m.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .control import SteeringParams
from .profiles import WheelRailGeometry

GRAVITY: float = 9.81
_STEERING = SteeringParams()


@dataclass(frozen=True)
class VehicleParams:
    """Masses, inertias, suspension and geometry of the inter-city trailer (paper Table 3)."""

    # --- masses (paper Table 3) -------------------------------------------------------
    m_body: float = 30.0e3  # car body [kg], paper
    m_bogie: float = 3.0e3  # bogie frame [kg], paper
    m_wheelset: float = 1.8e3  # wheelset [kg], paper (axle load = (30 + 6 + 7.2)/4 = 10.8 t;
    #                             the paper rounds to 11 t)

    # --- inertias (not in the paper; chosen) ------------------------------------------
    # Car body 26 m x 2.9 m x ~3 m, uniform-box estimate with equipment mass low in the
    # body: I_x = m (w² + h²)/12 ≈ 30 t · (2.9² + 2.6²)/12 ≈ 38 t m²; I_z = m (L² + w²)/12
    # ≈ 30 t · (24² + 2.9²)/12 ≈ 1.46e6 kg m² (24 m effective length of the mass).
    I_body_x: float = 38.0e3
    I_body_z: float = 1.46e6
    # Bogie frame 3 t, frame ~3.2 m x 2.2 m: I_x ≈ 3 t · (2.2² + 0.5²)/12 ≈ 1.3 t m²,
    # I_z ≈ 3 t · (3.2² + 2.2²)/12 ≈ 3.8 t m²; typical published frames of this mass are
    # 1.5–2.5 t m² in roll, 2–4 t m² in yaw. Chosen 1.6 and 3.0 t m².
    I_bogie_x: float = 1.6e3
    I_bogie_z: float = 3.0e3
    # Wheelset 1.8 t: two wheels (~350 kg each at 0.75 m), axle, brake discs; the usual
    # value for a trailer wheelset of this mass is ~1000–1200 kg m² in yaw. Chosen 1100.
    I_wheelset_z: float = 1100.0

    # --- heights above the rail (not in the paper; chosen) ----------------------------
    h_body: float = 1.75  # car-body centre of gravity: typical for a single-deck coach
    h_bogie: float = 0.60  # bogie-frame centre of gravity: axle height + frame depth / 2
    h_secondary: float = 0.95  # air spring / lateral damper / yaw damper level, between
    #                            the frame top (~0.85 m) and the body underframe (~1.05 m)

    # --- longitudinal geometry (paper, and as above) -----------------------------------
    half_wheelbase: float = 1.25  # b [m], paper (2500 mm)
    half_pivot_distance: float = 8.0  # [m], paper (16 m)
    a_long: float = 1.05  # half spacing of traction rods / actuators [m] (module docstring)
    d_primary: float = 1.0  # half spacing of primary coil springs [m]; chosen (axle-box
    #                        centres of a standard-gauge bogie are ~2.0 m apart)
    d_secondary: float = 1.0  # half spacing of the air springs [m]; chosen (same as above)
    d_yaw_damper: float = 1.35  # half spacing of the anti-yaw dampers [m]; chosen (they sit
    #                            outside the frame side beams)

    # --- primary suspension (paper Table 3) --------------------------------------------
    k_primary_x: float = 1.2e6  # coil spring, x, per axle box [N/m], paper
    k_primary_y: float = 1.2e6  # coil spring, y, per axle box [N/m], paper
    k_primary_z: float = 1.2e6  # coil spring, z, per axle box [N/m], paper
    k_traction_rod: float = 10.0e6  # passive traction rod [N/m], paper
    k_bushing: float = 50.0e6  # actuator bushing in series [N/m], paper
    k_parallel: float = 5.0e6  # row-2 parallel spring [N/m], paper
    # Primary vertical damper per axle box: not in Table 3; 15 kN s/m gives the bogie roll
    # mode on the primary springs (~8 Hz) about 25 % damping — the usual level. Chosen.
    c_primary_z: float = 15.0e3
    # Longitudinal damping per axle box, in parallel with the longitudinal elements: the
    # hysteresis of the rod / actuator rubber bushings (loss factor ~0.1 at ~15 Hz on
    # ~10 MN/m is ~10 kN s/m). Not in Table 3; without it the wheelset's longitudinal
    # mode is undamped in the model, because free rolling (quasi-static spin) cancels the
    # net longitudinal creep force of a translating wheelset. Chosen.
    c_primary_x: float = 10.0e3
    # C schemes: the passive linkage (two short rods and a lateral rod pivoted on the
    # frame) resists the symmetric motion of the two axle boxes; its rods and rubber
    # bushings are taken as stiff as the actuator bushing (50 MN/m). Chosen.
    k_linkage: float = 50.0e6

    # --- secondary suspension (paper Table 3) ------------------------------------------
    k_air_xy: float = 0.15e6  # air spring x/y, per spring [N/m], paper
    k_air_z: float = 0.25e6  # air spring z, per spring [N/m], paper
    c_secondary_z: float = 30.0e3  # vertical damper, per damper (two per bogie) [N s/m], paper
    c_secondary_y: float = 60.0e3  # lateral damper, one per bogie [N s/m], paper
    c_yaw_damper: float = 200.0e3  # anti-hunting damper, two per bogie [N s/m], paper
    # Series stiffness of the yaw dampers' rubber end mounts: not in Table 3; 10 MN/m is
    # typical and gives a blow-off-free corner frequency k/c = 50 rad/s (8 Hz), so the
    # damper acts fully at hunting (~2–4 Hz) and the model is not stiffened above. Chosen.
    k_yaw_damper_series: float = 10.0e6
    # Blow-off of the yaw dampers: not in Table 3. Yaw dampers of 160-200 km/h passenger
    # bogies blow off at 6-12 kN and then rise at 5-15 % of their initial slope; chosen
    # 10 kN (reached at 50 mm/s, far above curve transitions' ~10 mm/s, so only hunting and
    # faults reach it) and 10 % (20 kN s/m, which also keeps the blown damper's Maxwell mode
    # k/c = 500 s⁻¹ inside RK4's stability region at steps up to 4 ms). Chosen.
    yaw_damper_blow_off_force: float = 10.0e3
    c_yaw_damper_blown: float = 20.0e3
    k_anti_roll: float = 1.5e6  # anti-roll bar, per bogie [N m/rad], paper
    # Lateral bump stop: 40 mm free play (typical air-spring bogie), then 2 MN/m. Chosen;
    # the curve here needs ~13 mm of secondary lateral deflection, so it only acts in faults.
    bump_stop_gap: float = 0.040
    k_bump_stop: float = 2.0e6

    # --- wheel–rail contact (the notes / standards) ------------------------------------
    friction: float = 0.4  # μ, dry rail (notes)
    # Wheel and track geometry: S1002 on 60E1 1:40, gauge 1435 mm, back-to-back 1360 mm,
    # tape-circle radius 0.43 m (paper Table 3, 860 mm wheels). The one source of the
    # rolling radius and the contact-point base: the contact table is built from it, and
    # the equations of motion take r0 and b0 from that table (:attr:`r0`, :attr:`b0`).
    wheel_rail: WheelRailGeometry = field(default_factory=WheelRailGeometry)

    @property
    def r0(self) -> float:
        """Nominal rolling radius [m] (the wheel–rail geometry's tape-circle radius)."""
        return self.wheel_rail.r0

    @property
    def b0(self) -> float:
        """Half distance between the tape circles [m] (0.75 m)."""
        return self.wheel_rail.tape_circle_half_distance

    @property
    def wheelset_offsets(self) -> tuple[float, float, float, float]:
        """Longitudinal positions of the wheelsets behind the leading one [m]."""
        b, p = self.half_wheelbase, self.half_pivot_distance
        return (0.0, 2 * b, 2 * p, 2 * p + 2 * b)

    @property
    def bogie_offsets(self) -> tuple[float, float]:
        """Positions of the bogie centres behind the leading wheelset [m]."""
        b, p = self.half_wheelbase, self.half_pivot_distance
        return (b, 2 * p + b)

    @property
    def body_offset(self) -> float:
        """Position of the car-body centre behind the leading wheelset [m]."""
        return self.half_wheelbase + self.half_pivot_distance

    @property
    def static_wheel_load(self) -> float:
        """Q0 = total weight / 8 [N]."""
        return (self.m_body + 2 * self.m_bogie + 4 * self.m_wheelset) * GRAVITY / 8.0

    @property
    def primary_preload(self) -> float:
        """Static force in one primary coil spring [N]: (half body + bogie) / 4."""
        return (0.5 * self.m_body + self.m_bogie) * GRAVITY / 4.0

    @property
    def secondary_preload(self) -> float:
        """Static force in one air spring [N]: body / 4."""
        return self.m_body * GRAVITY / 4.0


def servo_params(technology: str, force_max_kN: float):
    """The part-1 actuator parameters (:mod:`simplugins.vehicle.actuator_params`) of an ``HSA``
    or ``EHA`` channel of ``force_max_kN``: the vehicle's reduced servo and ``fmea
    bench-actuator`` use the same ones (one model, one set of parameters)."""
    from .actuator_params import eha_params, hsa_params

    tech = technology.upper()
    if tech == "HSA":
        return hsa_params(force_max_kN)
    if tech == "EHA":
        return eha_params(force_max_kN)
    raise ValueError(f"unknown actuator technology {technology!r}: expected HSA or EHA")


@dataclass(frozen=True)
class ControlParams:
    """Steering controller (paper Section 3.3): the values of part 1's
    :class:`simplugins.vehicle.control.SteeringParams` (chosen and justified there), so the
    vehicle and the bench use one set."""

    filter_cutoff_hz: float = _STEERING.filter_cutoff_hz  # 0.5 Hz 2nd-order Butterworth
    half_actuator_spacing: float = _STEERING.half_actuator_spacing  # a = 1.05 m
    half_wheelbase: float = _STEERING.half_wheelbase  # b = 1.25 m


@dataclass(frozen=True)
class RunParams:
    """Run length, step and track layout choices (not in the paper)."""

    # Fixed RK4 steps (``rtol`` = 0), and with adaptive steps the first step and the grid of
    # the steering's precedence delay line. The fastest modes are the creep-damped wheelset modes (≈ 2 f22 / (m V) ≈
    # 450 s⁻¹ at 20 m/s with f22 ≈ 7.5 MN) and the wheelset yaw on the actuator bushings
    # (≈ 370 rad/s); RK4 is stable for |λ dt| < 2.78, so 2 ms leaves a factor ~3. Chosen.
    dt: float = 0.002
    # Flange impacts need a shorter step at speed. S1002's flange root is nearly conformal
    # with the 60E1 gauge corner, so the rigid contact angle sweeps from 0.5 to 1.22 rad
    # within one or two 0.05 mm table steps of lateral displacement — a lateral stiffness of
    # ~Q (tan 1.22 − tan 0.5) / 0.05 mm ≈ 2.4e9 N/m on the 1.8 t wheelset, ω ≈ 1150 rad/s,
    # damped by lateral creep only as 1/V. RK4 is stable on an undamped oscillatory mode for
    # ω dt < 2.83. Measured on the harshest case (C1, hard-over of all 40 kN EHAs, tangent
    # 176 km/h, flange to flange): maximum (ΣY)2m 123 kN at 2 ms (a numerical spike of 1.2 MN
    # in one sample), 25.5 kN at 1.5 ms, 26.6 kN at 1 ms; 4 ms and 2.5 ms spiked too. In the
    # curve at 72.7 km/h, with 2.4 times the creep damping, 2 ms is converged (slow test
    # test_step_halving_converged). So dt above ``fast_speed``: 1.5 ms. Chosen.
    dt_fast: float = 0.0015
    fast_speed: float = 30.0  # [m/s]: between the curve's 20.2 m/s and the tangent's 48.9 m/s
    # Adaptive RK4 (kernel.integrate_run): each step's local error, the difference between RK4
    # and the third-order solution embedded in its stages (no extra right-hand side), must stay
    # within rtol x (scale + |x|) in every checked state, or the step is taken again shorter.
    # The step then follows the stiffness where it is: short through a flange impact (the
    # fixed 1.5 ms step could not resolve them, hence its spikes above and the 2 ms limit),
    # long where the wheelsets run on the tread (up to the stability limit of the bushing yaw,
    # ≈ 7 ms, and of the creep-damped modes). rtol 0.05, chosen by convergence, not by any
    # paper value: over the 20-record worksheet (benchmarks/vehicle_campaign.py
    # --rank-step-study 1/0.75,2/1.5,tol=0.05,tol=0.03 --records 20) it rates every row as the
    # fixed half steps (1 / 0.75 ms) do, and its ranked indicators are as near theirs as the
    # fixed steps' are — 90th percentiles of the deviation 0.8 % (Y/Q) and 1.4 % (ΣY) against
    # 1.1 % and 1.6 %, the largest 9.8 % and 4.3 % against 7.4 % and 5.1 %, all on runs with
    # chaotic flange impacts — on ×1.9 fewer right-hand sides (paper campaign). Per record,
    # flange to flange (records 0-9 of B1 and C1 max-force-all tangent against fixed 1 ms), its
    # (Y/Q) is nearer than the fixed 1.5 ms step's (r.m.s. 0.4-0.5 % against 1.1-2.1 %), its
    # (ΣY) about as near (5.0-8.4 % against 4.4-4.8 %); 0.03 costs ×1.1 the right-hand sides for
    # the same 20-record figures. 0: fixed steps.
    rtol: float = 0.05
    # Longest step [s]: 8 ms, six steps a period of EN 14363's 20 Hz corner; the stability
    # limits above keep the steps below it on this vehicle (with 6 or 12 ms the paper campaign
    # takes the same number of right-hand sides within 0.6 %).
    h_max: float = 0.008
    # The error test's scales: the bodies' positions and the yaw-damper states [m | rad], 1 mm /
    # 1 mrad (the wheelsets' lateral play is ±7 mm, their yaw a few mrad), their velocities
    # [m/s | rad/s], 10 mm/s, and the actuators' oil-column ends [m], 0.1 mm (4.7 kN on the
    # 47 MN/m oil column and bushing in series). The spool / motor states, PI integrators and
    # the steering filter are left to the force they produce and the motion it drives.
    error_scales: tuple[float, float, float] = (1e-3, 1e-2, 1e-4)
    record_seconds: float = 0.004  # record every 4 ms (250 Hz, > 2 x the EN 14363 20 Hz low-pass)
    curve_lead_in_m: float = 30.0  # tangent before the transition (10 m after the settle length)
    curve_circular_m: float = 90.0  # circular arc run: the last wheelset has ~50 m of steady arc
    tangent_length_m: float = 500.0  # 10.2 s at 176 km/h (> 80 hunting periods)
    settle_m: float = 20.0  # first metres dropped from the assessment (start transient)
    fault_position_m: float = 20.0  # where the fault is injected (leading wheelset)
    irregularity_level: str = "high"  # ORE B176 high level (paper Section 5.1)

    def step_for(self, speed: float) -> float:
        """RK4 step [s] at ``speed`` [m/s] (with adaptive steps the first one and the delay
        line's grid): ``dt``, or ``dt_fast`` above ``fast_speed``."""
        return self.dt_fast if speed > self.fast_speed else self.dt

    def record_every(self, dt: float) -> int:
        """Steps between recorded samples for step ``dt``."""
        return max(1, int(round(self.record_seconds / dt)))
