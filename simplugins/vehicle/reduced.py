"""Reduced actuator model for vehicle runs: a force- and rate-limited PI position servo.

The detailed models (:mod:`simplugins.vehicle.actuators`) carry both chamber pressures, the
valve's eight land flows or the armature current, the charge circuit and relief valves. The
reduced model keeps what sets the steering response and the limits, from the same
parameters and the same PI controller:

* one load-pressure state, as the hydraulic force ``F = A (p_A − p_B)``:
  ``Ḟ = k (v_oil − ẋ_p)`` with the oil-column stiffness ``k = β A² (1/V_A + 1/V_B)`` at the
  current stroke;
* HSA: the spool (first order, as in the detailed model) and the valve's load-flow law —
  meter-in and meter-out lands in series, each paper Eq. 2, share ``P_h − P_l − sgn(s) P_L``
  equally — so the rate limit falls with load and the force limit ``A ΔP`` (paper Eq. 1) is
  where the flow stops, not a clip;
* EHA: the motor speed, with the current quasi-static (``L/R`` = 1.2 ms dropped):
  ``J ω̇ = k_t (u − k_v ω)/R − λ ω − D P_L`` (paper Eq. 4, 5); the force limit is the stall
  ``k_t V / (R D) · A`` and the rate limit the back-emf speed, again not clips;
* the PI controller of :mod:`simplugins.vehicle.servo` with the same gains;
* the same fault inputs: override (hard-over), isolate (stand-by / bypass valve), power loss.

The open stand-by / bypass valve is the same laminar restrictor as in the detailed models.

Dropped: the null leakage of the spool, the asymmetry of the two chambers, the make-up valves
(the reduced model does not cavitate), the EHA's charge circuit and inductance. The chamber
relief valves are kept as one relief on the load pressure (setting less the low-side
pressure: 50 bar, 25 kN at 20 kN design), since in a vehicle a hard-over actuator is
back-driven by the wheelset.

Series bushing: ``bushing_stiffness`` (paper: 50 MN/m) puts the rod-end bushing inside the
model. Then ``x`` is the stroke of actuator plus bushing, the piston displacement the PI
controller measures is ``x_p = x + F / k_b`` and the stiffness in ``Ḟ`` is the series value,
so the vehicle needs no massless node between actuator and bushing.

State layout ``(N, 3)``: HSA ``force`` [N], ``spool`` [-1..1], ``integral`` [m s];
EHA ``force`` [N], ``omega`` [rad/s], ``integral`` [m s]. Inputs and output as the detailed
models (:class:`~simplugins.vehicle.actuators.ActuatorInputs`, force [N] along +x).

Integrator choice — IMEX
-------------------------
The reduced model's own modes are slow (the spool at 333 s⁻¹, the EHA rotor at 34 s⁻¹), but
its force equation is stiff where the valve law is: away from the limits ``k ∂v/∂F`` is
~250 s⁻¹, yet at a stalled force limit the orifice works inside its laminar region
(|Δp| < p_cr = 69 Pa, paper Eq. 3) and ``k ∂v/∂F`` reaches ~1e5 s⁻¹; against a 50 MN/m bushing
the series stiffness still gives ~1e4 s⁻¹; an open stand-by valve adds ``k / c_sb ≈ 8e5
s⁻¹``. A vehicle step limited by the contact (creep
forces ~400 s⁻¹) would be unstable there with an explicit method. :func:`implicit_step`
therefore advances the actuator states by backward Euler (vectorised Newton, one small
Jacobian per actuator) with the vehicle's coordinates held over the step, while the vehicle
integrates its own states explicitly: an IMEX split, L-stable for the stiff actuator part.
The reduced model's ``derivatives`` also plug straight into scipy's BDF/Radau for a fully
implicit vehicle run.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike

from .actuator_params import ANTI_WINDUP_TIME, EXPLICIT_LAMINAR_PRESSURE, EXPLICIT_RELIEF_GAIN, EHAParams, HSAParams
from .actuators import ActuatorInputs, ActuatorModel, _rows
from .hydraulics import critical_pressure, hydraulic_stiffness


@dataclass(frozen=True)
class ServoArrays:
    """The reduced servo's parameters as arrays over actuators (any shape), so that one
    vectorised evaluation serves actuators of both technologies and several force ratings
    (the vehicle's boxes over all runs of a batch). Built from the part-1 parameters by
    :meth:`from_params` — the bench's :class:`ReducedActuator` and the vehicle use the same
    arrays and the same :func:`servo_rates`."""

    is_hsa: np.ndarray  # bool
    area: np.ndarray  # piston area A [m²]
    kp: np.ndarray  # PI gains [1/m], [1/(m s)]
    ki: np.ndarray
    leakage: np.ndarray  # cross-piston leakage [m³/(s Pa)]
    friction: np.ndarray  # seal friction [N s/m]
    oil_stiffness: np.ndarray  # locked oil column at mid-stroke [N/m]
    design_force: np.ndarray  # [N]
    relief_dp: np.ndarray  # load pressure where a chamber relief valve cracks [Pa]
    relief_gain: np.ndarray  # relief valve flow gain [m³/(s Pa)]
    # HSA
    a_max: np.ndarray  # [m²]
    supply_dp: np.ndarray  # P_h − P_l [Pa]
    p_cr: np.ndarray  # laminar–turbulent transition of the orifice law [Pa]
    orifice_gain: np.ndarray  # C_d √(2/ρ) [m^1.5/kg^0.5]
    spool_tau: np.ndarray  # [s]
    # EHA
    voltage: np.ndarray  # [V]
    resistance: np.ndarray  # [Ω]
    k_t: np.ndarray  # [N m/A]
    k_v: np.ndarray  # [V s/rad]
    inertia: np.ndarray  # [kg m²]
    damping: np.ndarray  # [N m s/rad]
    displacement: np.ndarray  # pump D [m³/rad]
    # both: the PI's back-calculation anti-windup time constant [s]; an array, not a constant
    # compiled into the kernel, whose disk cache would keep an old value when only
    # actuator_params.py changed
    tracking_time: np.ndarray

    @classmethod
    def from_params(cls, params: Sequence[HSAParams | EHAParams], explicit: bool = False) -> ServoArrays:
        """Arrays (one entry per element of ``params``). ``explicit``: widen the orifice
        law's laminar band to :data:`~simplugins.vehicle.actuator_params.EXPLICIT_LAMINAR_PRESSURE`
        and soften the relief valves to :data:`~simplugins.vehicle.actuator_params.EXPLICIT_RELIEF_GAIN`
        for an explicit integrator (see there)."""
        rows: dict[str, list[float]] = {f.name: [] for f in fields(cls)}
        for p in params:
            hsa = isinstance(p, HSAParams)
            cyl = p.cylinder
            row = dict(
                is_hsa=hsa,
                area=cyl.area,
                kp=p.kp,
                ki=p.ki,
                leakage=cyl.leakage,
                friction=cyl.friction,
                oil_stiffness=float(hydraulic_stiffness(0.0, cyl)),
                design_force=p.design_force,
                relief_dp=p.relief_pressure - (p.return_pressure if isinstance(p, HSAParams) else p.charge_pressure),
                relief_gain=min(cyl.valve_gain, EXPLICIT_RELIEF_GAIN) if explicit else cyl.valve_gain,
                orifice_gain=p.fluid.discharge_coefficient * np.sqrt(2.0 / p.fluid.density),
                a_max=1.0,
                supply_dp=0.0,
                p_cr=1.0,
                spool_tau=1.0,
                voltage=0.0,
                resistance=1.0,
                k_t=0.0,
                k_v=0.0,
                inertia=1.0,
                damping=0.0,
                displacement=0.0,
                tracking_time=ANTI_WINDUP_TIME,
            )
            if isinstance(p, HSAParams):
                p_cr = float(critical_pressure(p.fluid, p.max_orifice_area))
                row.update(
                    a_max=p.max_orifice_area,
                    supply_dp=p.supply_pressure - p.return_pressure,
                    p_cr=max(p_cr, EXPLICIT_LAMINAR_PRESSURE) if explicit else p_cr,
                    spool_tau=p.spool_time_constant,
                )
            else:
                row.update(
                    voltage=p.voltage,
                    resistance=p.resistance,
                    k_t=p.torque_constant,
                    k_v=p.back_emf_constant,
                    inertia=p.rotor_inertia,
                    damping=p.rotor_damping,
                    displacement=p.displacement,
                )
            for k, v in row.items():
                rows[k].append(v)
        return cls(**{k: np.asarray(v, dtype=bool if k == "is_hsa" else float) for k, v in rows.items()})

    def reshape(self, shape: tuple[int, ...]) -> ServoArrays:
        """The same arrays reshaped (e.g. runs x boxes)."""
        return ServoArrays(**{f.name: getattr(self, f.name).reshape(shape) for f in fields(self)})

    def no_load_speed(self) -> np.ndarray:
        """Piston speed [m/s] at full command and no load: HSA meter-in and meter-out lands in
        series, Eq. 2 with ΔP/2 each; EHA the motor's back-emf speed (Eq. 4 at T = 0) times
        D / A."""
        q_hsa = (
            self.orifice_gain
            * self.a_max
            * (0.5 * self.supply_dp)
            / ((0.5 * self.supply_dp) ** 2 + self.p_cr**2) ** 0.25
        )
        den = self.k_t * self.k_v / self.resistance + self.damping
        omega0 = self.k_t * self.voltage / self.resistance / np.where(den > 0, den, 1.0)
        return np.where(self.is_hsa, q_hsa, self.displacement * omega0) / self.area


def servo_rates(
    sv: ServoArrays,
    force: ArrayLike,
    inner: ArrayLike,
    integral: ArrayLike,
    error: ArrayLike,
    override: ArrayLike | None = None,
    isolate: ArrayLike | bool = False,
    power_loss: ArrayLike | bool = False,
    c_open: ArrayLike = 1e3,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The reduced servo's physics, vectorised over actuators of either technology.

    ``force`` the hydraulic force A (p_A − p_B) [N], ``inner`` the spool opening (HSA, −1..1)
    or the motor speed (EHA, rad/s), ``integral`` the PI integrator [m s], ``error`` the
    position error x_ref − x_p [m]; ``override`` a hard-over command (±1, NaN for none),
    ``isolate`` the stand-by / bypass valve open (a laminar restrictor of damping ``c_open``
    [N s/m] joins the chambers), ``power_loss`` HSA supply at return pressure / EHA drive off.
    Returns ``(v_oil, d inner/dt, d integral/dt)``: the piston speed the valve or pump flow and
    the chamber relief valves (cracking at ``relief_dp`` of load pressure) allow [m/s] (HSA: meter-in and meter-out lands in series, each paper Eq. 2, sharing
    ``P_h − P_l − sgn(s) P_L``; EHA: pump flow D ω, Eq. 5), the spool's first-order lag or
    the rotor's J ω̇ = k_t (u V − k_v ω)/R − λ ω − D P_L (Eq. 4 with the current
    quasi-static), and the PI integrator with back-calculation anti-windup
    (:func:`~.servo.pi_command`, :func:`~.servo.apply_override`). Computed by the compiled
    :func:`.kernel.servo_one` that the vehicle's right-hand side calls too.
    """
    from . import kernel

    shape = np.broadcast_shapes(
        np.shape(force),
        np.shape(inner),
        np.shape(integral),
        np.shape(error),
        np.shape(sv.area),
        np.shape(isolate),
        np.shape(power_loss),
        np.shape(c_open),
        np.shape(override) if override is not None else (),
    )
    n = int(np.prod(shape))

    def flat(a: ArrayLike, dtype: type = float) -> np.ndarray:
        return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=dtype), shape)).reshape(n)

    svm = np.stack([flat(getattr(sv, name)) for name in kernel.SERVO_FIELDS])
    v_oil, d_inner, d_integ = np.empty(n), np.empty(n), np.empty(n)
    kernel.servo_many(
        svm,
        flat(force),
        flat(inner),
        flat(integral),
        flat(error),
        flat(np.nan if override is None else override),
        flat(isolate, bool),
        flat(power_loss, bool),
        flat(c_open),
        v_oil,
        d_inner,
        d_integ,
    )
    return v_oil.reshape(shape), d_inner.reshape(shape), d_integ.reshape(shape)


class ReducedActuator:
    """Reduced HSA or EHA (chosen by the type of ``params``) for N actuators; see module docstring."""

    def __init__(self, params: HSAParams | EHAParams, bushing_stiffness: float = np.inf) -> None:
        if not isinstance(params, (HSAParams, EHAParams)):
            raise TypeError(f"params must be HSAParams or EHAParams, got {type(params).__name__}")
        if not bushing_stiffness > 0:
            raise ValueError(f"bushing_stiffness must be positive, got {bushing_stiffness}")
        self.params = params
        self.bushing_stiffness = float(bushing_stiffness)
        self.is_hsa = isinstance(params, HSAParams)
        self.name = "HSA" if self.is_hsa else "EHA"
        self.state_names = ("force", "spool", "integral") if self.is_hsa else ("force", "omega", "integral")
        self.state_scales = (1e4, 1.0, 1e-3) if self.is_hsa else (1e4, 100.0, 1e-3)
        if isinstance(params, HSAParams):
            self.p_cr = float(critical_pressure(params.fluid, params.max_orifice_area))
        self.arrays = ServoArrays.from_params([params])

    @property
    def design_force(self) -> float:
        """The force limit [N] of the underlying parameters."""
        return self.params.design_force

    def initial_state(self, n: int) -> np.ndarray:
        """No load, centred spool (or motor at rest), empty integrator."""
        return np.zeros((n, 3))

    def piston_displacement(self, state: np.ndarray, inputs: ActuatorInputs) -> np.ndarray:
        """x_p = x + F / k_b [m], the displacement the PI controller measures."""
        s = _rows(state, 3)
        return np.asarray(inputs.x, dtype=float) + s[:, 0] / self.bushing_stiffness

    def derivatives(self, state: np.ndarray, inputs: ActuatorInputs) -> np.ndarray:
        """d/dt of (force, spool or omega, integral) for N actuators (:func:`servo_rates`)."""
        p = self.params
        s = _rows(state, 3)
        n = s.shape[0]
        x_p = self.piston_displacement(s, inputs)
        xdot = np.broadcast_to(np.asarray(inputs.xdot, dtype=float), (n,))
        c_open = p.standby_damping if isinstance(p, HSAParams) else p.bypass_damping
        v_oil, d_inner, d_integ = servo_rates(
            self.arrays,
            s[:, 0],
            s[:, 1],
            s[:, 2],
            np.asarray(inputs.x_ref, dtype=float) - x_p,
            inputs.override,
            inputs.flag("isolate", n),
            inputs.flag("power_loss", n),
            c_open,
        )
        k_h = hydraulic_stiffness(x_p, p.cylinder)
        k = (
            k_h * self.bushing_stiffness / (k_h + self.bushing_stiffness)
            if np.isfinite(self.bushing_stiffness)
            else k_h
        )
        out = np.empty_like(s)
        out[:, 0] = k * (v_oil - xdot)
        out[:, 1] = d_inner
        out[:, 2] = d_integ
        return out

    def force(self, state: np.ndarray, inputs: ActuatorInputs) -> np.ndarray:
        """Force [N] on the vehicle along +x: ``F − c ẋ_p`` (seal friction on the piston speed)."""
        s = _rows(state, 3)
        n = s.shape[0]
        xdot = np.broadcast_to(np.asarray(inputs.xdot, dtype=float), (n,))
        if np.isfinite(self.bushing_stiffness):
            xdot = xdot + self.derivatives(s, inputs)[:, 0] / self.bushing_stiffness
        return s[:, 0] - self.params.cylinder.friction * xdot


def implicit_step(
    model: ActuatorModel,
    state: np.ndarray,
    inputs: ActuatorInputs,
    dt: float,
    max_iter: int = 40,
    tol: float = 1e-9,
) -> np.ndarray:
    """Advance N actuators by one backward-Euler step of ``dt`` [s] with ``inputs`` held.

    Solves ``y₁ = y₀ + dt f(y₁)`` by Newton's method, vectorised over the actuators: each
    actuator's Jacobian (``n_states × n_states``) comes from finite differences over its own
    states — actuators are independent given the inputs, so one perturbed evaluation per
    state column serves all N. Each Newton update is halved until the actuator's scaled
    residual at least halves (backtracking), which keeps the iteration safe where the
    force equation is far from linear: the √Δp orifice law, and an opening stand-by valve
    that dumps 20 kN in microseconds.
    Converged when every update is below ``tol`` times the state's scale. Works for the
    detailed and the reduced models. Returns the new state, shape ``(N, n_states)``; raises
    ``RuntimeError`` if Newton does not converge.
    """
    y0 = np.asarray(state, dtype=float)
    n, ns = y0.shape
    scale = np.asarray(model.state_scales, dtype=float)

    def residual(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f = model.derivatives(y, inputs)
        return f, (y - y0 - dt * f) / scale

    # Start from y₀, not from an explicit predictor: one explicit step overshoots the stiff
    # force equation far past the force limit.
    y = y0.copy()
    f, r = residual(y)
    norm = np.max(np.abs(r), axis=1)
    eye = np.eye(ns)
    for _ in range(max_iter):
        jac = np.empty((n, ns, ns))
        for j in range(ns):
            # Relative step, floored at 1e-10 of the scale, so the Jacobian resolves the
            # orifice law's laminar band (|Δp| < p_cr = 69 Pa, i.e. |F| < 0.35 N) near zero.
            h = 1e-7 * (np.abs(y[:, j]) + 1e-3 * scale[j])
            yp = y.copy()
            yp[:, j] += h
            jac[:, :, j] = (model.derivatives(yp, inputs) - f) / h[:, None]
        delta = np.linalg.solve(eye[None, :, :] - dt * jac, -(r * scale)[:, :, None])[:, :, 0]
        alpha = np.ones(n)
        for _ls in range(40):
            y_try = y + alpha[:, None] * delta
            f_try, r_try = residual(y_try)
            norm_try = np.max(np.abs(r_try), axis=1)
            worse = (norm_try > (1.0 - 0.5 * alpha) * norm) & (norm > 1e-13)
            if not worse.any():
                break
            alpha = np.where(worse, 0.5 * alpha, alpha)
        step = alpha[:, None] * delta
        y, f, r, norm = y_try, f_try, r_try, norm_try
        if np.all(np.abs(step) <= tol * scale):
            return y
    raise RuntimeError(f"implicit actuator step did not converge in {max_iter} Newton iterations (dt = {dt:g} s)")
