"""The vehicle's right-hand side and RK4 integration, compiled (numba): one run at a time.

This is the only implementation of the equations of motion of :mod:`.vehicle` (whose module
docstring describes the model) and of the reduced servo of :mod:`.reduced`: the batched
:meth:`~.vehicle.VehicleModel.rhs`, :func:`~.vehicle.integrate`, :func:`~.vehicle.servo_rate`
and :func:`~.reduced.servo_rates` (the bench's reduced actuator) all call these functions.

Every compiled function the kernel calls is in this file, FASTSIM's included: numba's disk
cache sees only the source file of the function it compiled, so a compiled function called from
another module would stay in the cache unchanged after that module changed.

Why compiled and per run: the earlier numpy version evaluated every right-hand side as some
300 array operations over the runs of a batch, so its cost was the interpreter's per
operation (≈ 0.5 ms a call whatever the batch) until batches of hundreds of runs; a 4-wheel
model with 16 contacts is ~3 000 floating-point operations, ~1–2 µs compiled. Runs are
independent, so they are integrated one after the other (the simulator spreads them over
processes), each with its whole RK4 loop in compiled code.

Arrays: ``x`` the state (72, the layout of :mod:`.vehicle`); ``k`` the scalar parameters
(:func:`pack_params`, a tuple of floats in :data:`PARAM_NAMES` order); per run ``run``
(:data:`RUN_FIELDS`), ``box`` ((:data:`BOX_FIELDS`, 8): stiffnesses, fault mode, stroke and
the servo parameters of each axle box), ``delay`` (4 precedence delays in steps), ``track``
((6, G) track fields on a grid of step ``ds`` from ``s0``), ``hist`` (the filtered curvature
per step, written by the integrator), and the contact lookup table ``lk`` ((n, 24): a row per lateral position, from
``lk_y0`` by ``lk_dy``). Outputs: ``dx`` per :func:`rhs` call, and from it :func:`outputs`
(:data:`OUT_SIZE`: the recorded signals, then the diagnostic contact forces of :data:`OUT_SLICES`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

_jit = numba.njit(cache=True, fastmath=False, error_model="numpy")

FAULT_NONE, FAULT_INVERSE, FAULT_MAX, FAULT_ZERO = 0, 1, 2, 3
#: cbrt(1e-3), the Hertz scale of a contact slot without load (most flange-side slots)
_CBRT_FLOOR = float(np.cbrt(1e-3))

#: Scalar parameters, in this order (:func:`pack_params`).
PARAM_NAMES = (
    "m_w",
    "I_wz",
    "m_b",
    "I_bz",
    "I_bx",
    "m_c",
    "I_cz",
    "I_cx",
    "k_py",
    "k_px",
    "k_pz",
    "c_px",
    "c_pz",
    "a_long",
    "d_p",
    "h_bogie",
    "preload_p",
    "mu",
    "h_sec",
    "h_body",
    "k_air",
    "c_sy",
    "bump_gap",
    "k_bump",
    "d_yd",
    "k_yds",
    "f_blow",
    "c_yd",
    "c_yd_blown",
    "d_sec",
    "preload_s",
    "k_az",
    "c_sz",
    "k_arb",
    "r0",
    "b0",
    "G",
    "g",
    "omega_f",
    "ab",
    "t_relax",
    "k_bushing",
    "ws_off0",
    "ws_off1",
    "ws_off2",
    "ws_off3",
    "bg_off0",
    "bg_off1",
    "body_off",
)
#: Per-run scalars: speed [m/s], leading-wheelset start [m], fault window [m], tangent sign,
#: linkage stiffness per wheelset [N/m].
RUN_FIELDS = ("V", "s_start", "fault_from", "fault_until", "tangent_sign", "k_link0", "k_link1", "k_link2", "k_link3")
#: Servo fields of :class:`~.reduced.ServoArrays`, in this order.
SERVO_FIELDS = (
    "is_hsa",
    "area",
    "kp",
    "ki",
    "leakage",
    "friction",
    "oil_stiffness",
    "design_force",
    "relief_dp",
    "relief_gain",
    "a_max",
    "supply_dp",
    "p_cr",
    "orifice_gain",
    "spool_tau",
    "voltage",
    "resistance",
    "k_t",
    "k_v",
    "inertia",
    "damping",
    "displacement",
    "tracking_time",
)
#: Per-box rows: traction rod, parallel spring [N/m], actuator present, stroke [m], fault mode, servo.
BOX_FIELDS = ("k_rod", "k_par", "has_act", "stroke", "fault_mode") + SERVO_FIELDS
_SV = 5  # first servo row of ``box``

#: Slices of ``out``: the recorded signals, then diagnostics.
OUT_SLICES = {
    "Y": (0, 8),
    "Q": (8, 16),
    "attack": (16, 20),
    "wear": (20, 24),
    "body_acc": (24, 28),
    "bogie_acc": (28, 30),
    "act_force": (30, 38),
    "y_rel": (38, 42),
    "kappa_est": (42, 43),
    "Fy_c": (43, 47),
    "Fx_c": (47, 51),
    "Mz_c": (51, 55),
    "N": (55, 71),
}
RECORDED = 43
OUT_SIZE = 71
N_STATES = 72
#: How :func:`integrate_run` records, part of every result's key: change it with the scheme, so
#: that a results store does not hand back signals recorded the earlier way (point samples).
RECORDING_SCHEME = "interval means, RK4 stage weights, a step across a record boundary split by its stages' quadratic"
#: Divergence codes returned by :func:`integrate_run`.
OK, NON_FINITE, OFF_TABLE, STEP_UNDERFLOW, STEP_LIMIT = 0, 1, 2, 3, 4


def pack_params(
    p, ctrl, r0: float, b0: float, shear_modulus: float, gravity: float, t_relax: float, k_bushing: float
) -> tuple:
    """The scalar parameter tuple of :data:`PARAM_NAMES` from :class:`~.vehicle_params.VehicleParams`
    ``p`` and :class:`~.vehicle_params.ControlParams` ``ctrl``; ``t_relax`` [s] the time
    constant at which a non-working actuator's oil-column end follows its box (a numerical
    device: it carries no force)."""
    ws, bg = p.wheelset_offsets, p.bogie_offsets
    vals = dict(
        m_w=p.m_wheelset,
        I_wz=p.I_wheelset_z,
        m_b=p.m_bogie,
        I_bz=p.I_bogie_z,
        I_bx=p.I_bogie_x,
        m_c=p.m_body,
        I_cz=p.I_body_z,
        I_cx=p.I_body_x,
        k_py=p.k_primary_y,
        k_px=p.k_primary_x,
        k_pz=p.k_primary_z,
        c_px=p.c_primary_x,
        c_pz=p.c_primary_z,
        a_long=p.a_long,
        d_p=p.d_primary,
        h_bogie=p.h_bogie,
        preload_p=p.primary_preload,
        mu=p.friction,
        h_sec=p.h_secondary,
        h_body=p.h_body,
        k_air=p.k_air_xy,
        c_sy=p.c_secondary_y,
        bump_gap=p.bump_stop_gap,
        k_bump=p.k_bump_stop,
        d_yd=p.d_yaw_damper,
        k_yds=p.k_yaw_damper_series,
        f_blow=p.yaw_damper_blow_off_force,
        c_yd=p.c_yaw_damper,
        c_yd_blown=p.c_yaw_damper_blown,
        d_sec=p.d_secondary,
        preload_s=p.secondary_preload,
        k_az=p.k_air_z,
        c_sz=p.c_secondary_z,
        k_arb=p.k_anti_roll,
        r0=r0,
        b0=b0,
        G=shear_modulus,
        g=gravity,
        omega_f=2 * math.pi * ctrl.filter_cutoff_hz,
        ab=ctrl.half_actuator_spacing * ctrl.half_wheelbase,
        t_relax=t_relax,
        k_bushing=k_bushing,
        ws_off0=-ws[0],
        ws_off1=-ws[1],
        ws_off2=-ws[2],
        ws_off3=-ws[3],
        bg_off0=-bg[0],
        bg_off1=-bg[1],
        body_off=-p.body_offset,
    )
    return tuple(float(vals[n]) for n in PARAM_NAMES)


# ---- the reduced servo (paper Eq. 1-5; see reduced.servo_rates for the physics) -------------
@_jit
def _sign(v):
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


@_jit
def servo_one(sv, j, force, inner, integral, error, override, isolate, power_loss, c_open):
    """``(v_oil, d inner/dt, d integral/dt)`` of the servo in column ``j`` of ``sv`` (rows in
    :data:`SERVO_FIELDS` order); ``override`` NaN for none."""
    is_hsa = sv[0, j] != 0.0
    area, kp, ki = sv[1, j], sv[2, j], sv[3, j]
    raw = kp * error + ki * integral
    command = min(max(raw, -1.0), 1.0)
    d_integ = error + (command - raw) / (ki * sv[22, j])  # anti-windup tracking
    if not math.isnan(override) and not math.isinf(override):
        command = min(max(override, -1.0), 1.0)
        d_integ = 0.0
    p_load = force / area
    q_leak = sv[4, j] * p_load
    if isolate or (power_loss and not is_hsa):
        q_leak += area * area / c_open * p_load
    q_leak += sv[9, j] * _sign(p_load) * max(abs(p_load) - sv[8, j], 0.0)
    if is_hsa:
        sgn = _sign(inner)
        dps = 0.0 if power_loss else sv[11, j]
        dp_land = 0.5 * (dps - sgn * p_load)
        a = abs(inner) * sv[10, j]
        p_cr = sv[12, j]
        q = sgn * sv[13, j] * a * dp_land / math.sqrt(math.sqrt(dp_land * dp_land + p_cr * p_cr))
        if isolate:
            q = 0.0
        d_inner = (command - inner) / sv[14, j]
    else:
        current = 0.0 if power_loss else (command * sv[15, j] - sv[18, j] * inner) / sv[16, j]
        d_inner = (sv[17, j] * current - sv[20, j] * inner - sv[21, j] * p_load) / sv[19, j]
        q = sv[21, j] * inner
    return (q - q_leak) / area, d_inner, d_integ


@_jit
def servo_many(sv, force, inner, integral, error, override, isolate, power_loss, c_open, v_oil, d_inner, d_integ):
    """:func:`servo_one` over columns (all arrays 1-D of one length, ``sv`` (fields, n))."""
    for j in range(force.shape[0]):
        v_oil[j], d_inner[j], d_integ[j] = servo_one(
            sv, j, force[j], inner[j], integral[j], error[j], override[j], isolate[j], power_loss[j], c_open[j]
        )


@_jit
def actuator_box(sv, j, L, inner, integ, d, dd, x_ref, override, working, k_bushing, stroke, dt):
    """The axle-box servo of :func:`~.vehicle.servo_rate`: ``(dL, d inner, d integral, force on
    the box)`` for oil-column end ``L``, box displacement ``d`` and speed ``dd``."""
    oil = sv[6, j]
    k_s = oil * k_bushing / (oil + k_bushing)
    F = k_s * (L - d)
    x_p = d + F / k_bushing
    v_oil, dinner, dinteg = servo_one(sv, j, F, inner, integ, x_ref - x_p, override, False, not working, 1e3)
    if abs(x_p) >= stroke and _sign(v_oil) == _sign(x_p):
        v_oil = 0.0
    if working:
        return v_oil, dinner, dinteg, F - sv[5, j] * v_oil
    return dd - (L - d) / dt, -inner / (4.0 * dt), 0.0, 0.0


@_jit
def servo_boxes(sv, L, inner, integ, d, dd, x_ref, override, working, k_bushing, stroke, dt, out):
    """:func:`actuator_box` over columns; ``out`` (4, n)."""
    for j in range(L.shape[0]):
        a, b, c, f = actuator_box(
            sv, j, L[j], inner[j], integ[j], d[j], dd[j], x_ref[j], override[j], working[j], k_bushing, stroke[j], dt
        )
        out[0, j], out[1, j], out[2, j], out[3, j] = a, b, c, f


# ---- contact --------------------------------------------------------------------------------
@_jit
def normal_loads(Q, cos0, cos1, gap0, gap1, pen0, pen1, iterations):
    """Normal forces [N] of a wheel's two contact slots carrying vertical load ``Q`` [N]
    (elastic two-point contact).

    The wheel approaches the rail by ``h`` (vertically) from the rigid pose; slot ``k`` with
    vertical gap ``g_k`` is compressed along its normal by ``(h − g_k) cos δ_k`` and carries
    the Hertz load ``N_k = ((h − g_k)⁺ cos δ_k / p_k)^(3/2)`` (``p_k`` the approach at 1 N).
    ``h`` solves ``Σ N_k cos δ_k = Q`` by Newton's method from ``h₀ = min_k h_k`` (the
    approach at which slot k alone would carry Q), which lies above the root of this convex,
    increasing function, so the iterates decrease monotonically onto it. The last step
    leaves a residual of ~1e-6 Q, shared out so that ``Σ N cos δ = Q`` exactly. When one slot's
    ``h_k`` does not reach the other's gap (one-point contact, most wheels most of the time),
    that ``h_k`` is the root: the slot carries ``Q / cos δ_k`` and the other nothing, without
    iterating (the same values to round-off as the iteration, which started and stayed there).
    """
    Qp = max(Q, 0.0)
    s0, s1 = cos0 / pen0, cos1 / pen1
    q0 = np.cbrt(Qp / cos0)
    h = gap0 + q0 * q0 * pen0 / cos0
    if gap1 >= h:  # slot 1 never touches (the root is h₀ ≤ g₁): slot 0 alone carries Q, exactly
        return Qp / cos0, 0.0
    q1 = np.cbrt(Qp / cos1)
    h1 = gap1 + q1 * q1 * pen1 / cos1
    if gap0 >= h1:  # slot 0 never touches
        return 0.0, Qp / cos1
    h = min(h, h1)
    for _ in range(iterations):
        c0 = max(h - gap0, 0.0) * s0
        r0 = math.sqrt(c0)
        f = c0 * r0 * cos0
        df = r0 * s0 * cos0
        if h > gap1:
            c1 = (h - gap1) * s1
            r1 = math.sqrt(c1)
            f += c1 * r1 * cos1
            df += r1 * s1 * cos1
        f -= Qp
        h = h - f / max(1.5 * df, 1e-30)
    c0 = max(h - gap0, 0.0) * s0
    c1 = max(h - gap1, 0.0) * s1
    N0 = c0 * math.sqrt(c0)
    N1 = c1 * math.sqrt(c1)
    tot = N0 * cos0 + N1 * cos1
    scale = Qp / tot if tot > 0 else 0.0
    return N0 * scale, N1 * scale


# ---- creep: FASTSIM, direct and tabulated (the table itself: :mod:`.fastsim`) -------------
#: The discretisation of :func:`fastsim_forces`, part of a FASTSIM result's key: change it with
#: the scheme, so that a results store does not hand back forces of the earlier one.
FASTSIM_SCHEME = "element centres, midpoint sums, 1"


@_jit
def fastsim_forces(xi, eta, phi, a, b, N, mu, G, C11, C22, C23, n):
    """Longitudinal and lateral creep forces ``(Fx, Fy)`` [N] of one elliptic contact by Kalker's
    FASTSIM (simplified theory; J.J. Kalker, "A fast algorithm for the simplified theory of rolling
    contact", Vehicle System Dynamics 11, 1982), with the three flexibilities that give Kalker's
    linear creep coefficients for small creepage, ``L1 = 8a / (3 G C11)``, ``L2 = 8a / (3 G C22)``,
    ``L3 = π a √(a/b) / (4 G C23)``, and the parabolic pressure ``p = 2N/(π a b) (1 − x²/a² −
    y²/b²)``. ``xi``, ``eta`` longitudinal and lateral creepage [-], ``phi`` spin [1/m], ``a``
    (rolling direction) and ``b`` semi-axes [m], ``N`` normal force [N], ``mu`` friction,
    ``G`` shear modulus [Pa], ``C11``, ``C22``, ``C23`` Kalker's coefficients; ``n`` strips
    across and elements along each strip; the traction is marched from the leading edge to each
    element's centre (the first step half an element, so that the force sums are the midpoint
    rule: Kalker's marching to the elements' trailing ends overestimates every force by a factor
    (n + 1)/n, 6 % at n = 16, which is what made the angle of attack converge only as 1/n) and
    bounded by ``mu p`` there (it saturates where it would exceed it). Signs as the linear
    theory of :func:`rhs`: ``Fx = −G a b C11 ξ``, ``Fy = −G a b (C22 η + √(ab) C23 φ)`` for
    small creepage (tested)."""
    if N <= 0.0 or n < 1:
        return 0.0, 0.0
    L1 = 8.0 * a / (3.0 * G * C11)
    L2 = 8.0 * a / (3.0 * G * C22)
    L3 = math.pi * a * math.sqrt(a / b) / (4.0 * G * C23)
    gx = xi / L1
    gy = eta / L2
    gs = phi / L3
    p0 = 2.0 * N / (math.pi * a * b)
    dy = 2.0 * b / n
    fx = 0.0
    fy = 0.0
    mu_p0 = mu * p0
    for jy in range(n):
        y = -b + (jy + 0.5) * dy
        ry = 1.0 - (y / b) ** 2
        ay = a * math.sqrt(ry)
        dx = 2.0 * ay / n
        ux = (gx - gs * y) * dx  # the longitudinal slip increment of a whole element
        px = 0.0
        py = 0.0
        sx = 0.0
        sy = 0.0
        x_prev = ay
        for ix in range(n):
            xm = ay - (ix + 0.5) * dx  # the element's centre: the first step is half an element
            px -= ux if ix > 0 else 0.5 * ux
            py -= gy * (x_prev - xm) + gs * 0.5 * (x_prev * x_prev - xm * xm)  # the spin term integrated exactly
            x_prev = xm
            bound = mu_p0 * (ry - (xm / a) ** 2)
            if bound < 0.0:
                bound = 0.0
            mag2 = px * px + py * py
            if mag2 > bound * bound:  # saturated: the traction is bounded by mu p
                scale = bound / math.sqrt(mag2)
                px *= scale
                py *= scale
            sx += px
            sy += py
        fx += sx * dx * dy
        fy += sy * dx * dy
    return fx, fy


@_jit
def she_factor(u):
    """Shen–Hedrick–Elkins (1983) saturation of a linear creep force: the factor ``eps`` by which
    the linear force whose magnitude is ``u`` times ``mu N`` is multiplied, ``1 − u/3 + u²/27``
    below ``u = 3``, ``1/u`` above (the saturated force ``mu N (u − u²/3 + u³/27)`` reaches
    ``mu N`` at ``u = 3``; :func:`.creep.shen_hedrick_elkins_factor` is the array form)."""
    return 1.0 - u / 3.0 + u * u / 27.0 if u < 3.0 else 1.0 / max(u, 3.0)


#: The table's grid: creep axes ``tx``, ``ty`` on :data:`TABLE_NZ` points of ``z`` in
#: [−:data:`TABLE_ZMAX`, :data:`TABLE_ZMAX`], ``om`` ≥ 0 on the upper half of them, ``a/b`` on
#: :data:`TABLE_NL` points of its logarithm in [:data:`TABLE_LOG_AB`]. Part of the table's key.
TABLE_NZ = 49
TABLE_ZMAX = 0.98
TABLE_NL = 17
TABLE_LOG_AB = (math.log(0.15), math.log(30.0))
TABLE_SPEC = f"z = x/(1+|x|), {TABLE_NZ} x {TABLE_NZ} x {TABLE_NZ // 2 + 1} to z = {TABLE_ZMAX}, {TABLE_NL} ln(a/b) in [0.15, 30]; difference to SHE, 1"


@_jit
def _difference_scale(tx, ty, om):
    """What the table's differences are divided by: ``q / (1 + q)`` with ``q`` the length of
    ``(tx, ty, om)``. Near zero creepage the difference to the saturated linear theory is of
    order ``q²`` (SHE's ``−u/3``) plus the grid's own ``0.2 % q``, so divided by ``q`` it is
    smooth and the interpolated forces keep the linear theory's slope (the creep coefficients
    that set a vehicle's critical speed); towards full sliding the divisor tends to 1."""
    q = math.sqrt(tx * tx + ty * ty + om * om)
    return q / (1.0 + q) if q > 0.0 else 1.0


@_jit
def _grid_position(z, points):
    """Where ``z`` (in units of :data:`TABLE_ZMAX`, from 0) falls on ``points`` intervals: index, weight."""
    g = min(max(z, 0.0), 1.0) * (points - 1)
    i = min(int(g), points - 2)
    return i, g - i


@_jit
def tabulated_delta(table, tx, ty, om, a_over_b):
    """FASTSIM's forces minus the saturated linear theory's, over ``mu N``, interpolated in
    :func:`.fastsim.build_table`'s ``table`` at ``tx``, ``ty``, ``om``, ``a_over_b`` (as
    :func:`.fastsim.fastsim_normalised`): multilinear over the 16 surrounding grid points, the edge
    value held outside the grid."""
    sign = 1.0
    if om < 0.0:
        sign, tx, ty, om = -1.0, -tx, -ty, -om
    half = TABLE_NZ // 2
    i, wi = _grid_position(0.5 * (tx / (1.0 + abs(tx)) / TABLE_ZMAX + 1.0), TABLE_NZ)
    j, wj = _grid_position(0.5 * (ty / (1.0 + abs(ty)) / TABLE_ZMAX + 1.0), TABLE_NZ)
    k, wk = _grid_position(om / (1.0 + om) / TABLE_ZMAX, half + 1)
    lo, hi = TABLE_LOG_AB
    m, wm = _grid_position((math.log(a_over_b) - lo) / (hi - lo), TABLE_NL)
    dx = 0.0
    dy = 0.0
    for di in range(2):
        w_i = wi if di else 1.0 - wi
        for dj in range(2):
            w_j = w_i * (wj if dj else 1.0 - wj)
            for dk in range(2):
                w_k = w_j * (wk if dk else 1.0 - wk)
                for dm in range(2):
                    w = w_k * (wm if dm else 1.0 - wm)
                    dx += w * table[i + di, j + dj, k + dk, m + dm, 0]
                    dy += w * table[i + di, j + dj, k + dk, m + dm, 1]
    scale = sign * _difference_scale(tx, ty, om)
    return scale * dx, scale * dy


# ---- the right-hand side --------------------------------------------------------------------
@_jit
def scratch():
    """The scratch arrays one :func:`rhs` call works in, allocated once per integration: separate
    arrays rather than views of one buffer, since every view costs the compiled code a
    reference count and a reshape per call (about 10 % of a right-hand side)."""
    return (
        np.empty((7,)),  # kap
        np.empty((7,)),  # dkap
        np.empty((7,)),  # cant
        np.empty((7,)),  # yirr
        np.empty((7,)),  # dyirr
        np.empty((7,)),  # clirr
        np.empty((7,)),  # a_nc
        np.empty((4,)),  # yrel
        np.empty((4,)),  # vyrel
        np.empty((4,)),  # phiw
        np.empty((4,)),  # vphiw
        np.empty((8, 2, 11)),  # geo
        np.empty((4,)),  # Fy_prim
        np.empty((4,)),  # dpsi
        np.empty((4,)),  # dpsid
        np.empty((4,)),  # phi_wb
        np.empty((4,)),  # kap_est
        np.empty((8,)),  # d
        np.empty((8,)),  # F_act
        np.empty((8,)),  # Fx_box
        np.empty((3, 8)),  # dxs_act
        np.empty((4,)),  # Fx_prim
        np.empty((4,)),  # Mz_prim
        np.empty((4, 2)),  # Fz
        np.empty((8,)),  # Q8
        np.empty((4,)),  # Fy_c
        np.empty((4,)),  # Fx_c
        np.empty((4,)),  # Mz_c
        np.empty((4,)),  # wear
        np.empty((8,)),  # Fy8
        np.empty((8, 2)),  # N0
        np.empty((8, 2)),  # f11
        np.empty((8, 2)),  # base
        np.empty((8, 2)),  # arm
        np.empty((8, 2)),  # a_
        np.empty((8, 2)),  # b_
        np.empty((2,)),  # Tx
        np.empty((2,)),  # Ty
        np.empty((2,)),  # Mz
        np.empty((2,)),  # xix
        np.empty((2,)),  # xiy
        np.empty((2,)),  # sp
        np.empty((8, 2, 2)),  # cs
        np.empty((8, 2)),  # N: the slots' normal forces [N], read by :func:`outputs`
        np.full((1,), np.nan),  # the time [s] kap … a_nc are the track fields of (NaN: none yet)
    )


@_jit
def rhs(t, x, dx, k, run, box, delay, track, s0, ds, hist, step, lk, lk_y0, lk_dy, ws, fastsim=None):
    """d/dt of ``x`` at ``t`` into ``dx``, leaving in ``ws`` what :func:`outputs` reads. ``step`` is
    the integrator's step index (the steering's precedence delay line reads ``hist``); ``ws``
    is the scratch arrays of :func:`scratch` (no allocation per call). ``fastsim``: ``None``
    for Kalker's linear theory saturated after Shen, Hedrick and Elkins, or ``(grid, table)``:
    FASTSIM on a ``grid`` x ``grid`` grid, evaluated by :func:`fastsim_forces` at
    every contact when ``table`` has one row, else interpolated in ``table``
    (:func:`.fastsim.build_table`) — a ``None`` is a type of its own, so the law without
    FASTSIM is compiled without its branch, as fast as before it existed."""
    (
        kap,
        dkap,
        cant,
        yirr,
        dyirr,
        clirr,
        a_nc,
        yrel,
        vyrel,
        phiw,
        vphiw,
        geo,
        Fy_prim,
        dpsi,
        dpsid,
        phi_wb,
        kap_est,
        d,
        F_act,
        Fx_box,
        dxs_act,
        Fx_prim,
        Mz_prim,
        Fz,
        Q8,
        Fy_c,
        Fx_c,
        Mz_c,
        wear,
        Fy8,
        N0,
        f11,
        base,
        arm,
        a_,
        b_,
        Tx,
        Ty,
        Mz,
        xix,
        xiy,
        sp,
        cs,
        N_sl,
        t_track,
    ) = ws
    Fx_prim[:] = 0.0
    Mz_prim[:] = 0.0
    Fy_c[:] = 0.0
    Fx_c[:] = 0.0
    Mz_c[:] = 0.0
    wear[:] = 0.0
    Fy8[:] = 0.0
    (
        m_w,
        I_wz,
        m_b,
        I_bz,
        I_bx,
        m_c,
        I_cz,
        I_cx,
        k_py,
        k_px,
        k_pz,
        c_px,
        c_pz,
        a_long,
        d_p,
        h_bogie,
        preload_p,
        mu,
        h_sec,
        h_body,
        k_air,
        c_sy,
        bump_gap,
        k_bump,
        d_yd,
        k_yds,
        f_blow,
        c_yd,
        c_yd_blown,
        d_sec,
        preload_s,
        k_az,
        c_sz,
        k_arb,
        r0,
        b0,
        G,
        g,
        omega_f,
        ab,
        t_relax,
        k_bushing,
        wo0,
        wo1,
        wo2,
        wo3,
        bo0,
        bo1,
        body_off,
    ) = k
    V = run[0]
    s_lead = run[1] + V * t
    ws_off = (wo0, wo1, wo2, wo3)
    l_ws = (wo0 - bo0, wo1 - bo0, wo2 - bo1, wo3 - bo1)
    l_bg = (bo0 - body_off, bo1 - body_off)
    # track fields at the 7 bodies (4 wheelsets, 2 bogies, body); they depend on the time only,
    # so RK4's second and third stages (both at t + h/2) share them
    G_n = track.shape[1]
    same_time = t == t_track[0]
    t_track[0] = t
    for i in range(0 if same_time else 7):
        off = ws_off[i] if i < 4 else ((bo0, bo1)[i - 4] if i < 6 else body_off)
        tt = min(max((s_lead + off - s0) / ds, 0.0), G_n - 1.0)
        ii = min(int(tt), G_n - 2)
        w = tt - ii
        kap[i] = track[0, ii] + (track[0, ii + 1] - track[0, ii]) * w
        dkap[i] = track[1, ii] + (track[1, ii + 1] - track[1, ii]) * w
        cant[i] = track[2, ii] + (track[2, ii + 1] - track[2, ii]) * w
        yirr[i] = track[3, ii] + (track[3, ii + 1] - track[3, ii]) * w
        dyirr[i] = track[4, ii] + (track[4, ii + 1] - track[4, ii]) * w
        clirr[i] = track[5, ii] + (track[5, ii + 1] - track[5, ii]) * w
        a_nc[i] = V * V * kap[i] - g * math.sin(cant[i])

    # contact geometry per box j and slot s: r, delta, yc (side-signed), gap, a1, b1, pen1, C11..C33
    n_lk = lk.shape[0]
    for j in range(8):
        wsi = j // 2
        side = 1.0 if j % 2 == 0 else -1.0
        if side > 0:
            yrel[wsi] = x[wsi] - yirr[wsi]
            vyrel[wsi] = x[21 + wsi] - V * dyirr[wsi]
        tt = (side * yrel[wsi] - lk_y0) / lk_dy
        tt = 0.0 if math.isnan(tt) else min(max(tt, 0.0), n_lk - 1.0)
        ii = min(int(tt), n_lk - 2)
        w = tt - ii
        if side > 0:
            roll = lk[ii, 0] + (lk[ii + 1, 0] - lk[ii, 0]) * w
            droll = lk[ii, 1] + (lk[ii + 1, 1] - lk[ii, 1]) * w
            phiw[wsi] = roll + clirr[wsi]
            vphiw[wsi] = droll * vyrel[wsi]
        for s in range(2):
            for f in range(11):
                row = 2 + 11 * s + f
                geo[j, s, f] = lk[ii, row] + (lk[ii + 1, row] - lk[ii, row]) * w
            geo[j, s, 2] *= side
            cs[j, s, 0] = math.cos(geo[j, s, 1])
            cs[j, s, 1] = math.sin(geo[j, s, 1])

    # ---------------- primary suspension ----------------
    z_pb = r0 - h_bogie
    for wsi in range(4):
        bi = wsi // 2
        l = l_ws[wsi]
        kA, kB, dkA, dkB = kap[4 + bi], kap[wsi], dkap[4 + bi], dkap[wsi]
        vers = l * l * (2 * kA + kB) / 6.0
        dth = l * (kA + kB) / 2.0
        dthd = l * (dkA + dkB) / 2.0 * V
        y_wb = x[wsi] + vers
        psi_wb = x[4 + wsi] + dth
        phi_wb[wsi] = phiw[wsi] + (cant[wsi] - cant[4 + bi])
        vpsi_wb = x[21 + 4 + wsi] + dthd
        dy_p = y_wb - (x[12 + bi] + l * x[14 + bi] - z_pb * x[16 + bi])
        Fy_prim[wsi] = -2 * k_py * dy_p
        dpsi[wsi] = psi_wb - x[14 + bi]
        dpsid[wsi] = vpsi_wb - x[21 + 14 + bi]

    fault_on = s_lead >= run[2] and s_lead < run[3]
    # steering references (paper Eq. 6) from the filtered curvature, trailing wheelsets delayed
    kap_est[0] = x[70]
    for wsi in range(1, 4):
        kap_est[wsi] = hist[max(step - delay[wsi], 0)]
    for j in range(8):
        wsi = j // 2
        side = 1.0 if j % 2 == 0 else -1.0
        e = 1.0 if wsi % 2 == 0 else -1.0
        d[j] = e * (x[8 + wsi] - side * a_long * dpsi[wsi])
    for j in range(8):
        wsi = j // 2
        side = 1.0 if j % 2 == 0 else -1.0
        e = 1.0 if wsi % 2 == 0 else -1.0
        dd = e * (x[21 + 8 + wsi] - side * a_long * dpsid[wsi])
        mode = int(box[4, j]) if fault_on else FAULT_NONE
        working = box[2, j] != 0.0 and mode != FAULT_ZERO
        xref = -side * ab * kap_est[wsi]
        xref_eff = -xref if mode == FAULT_INVERSE else xref
        override = np.nan
        if mode == FAULT_MAX:
            if abs(xref) > 1e-4:
                override = -_sign(xref)
            else:
                override = -side * run[4]
        dL, dinn, dint, Fa = actuator_box(
            box[_SV:],
            j,
            x[42 + j],
            x[50 + j],
            x[58 + j],
            d[j],
            dd,
            xref_eff,
            override,
            working,
            k_bushing,
            box[3, j],
            t_relax,
        )
        dxs_act[0, j], dxs_act[1, j], dxs_act[2, j] = dL, dinn, dint
        F_act[j] = Fa
        F_away = Fa - (box[0, j] + box[1, j]) * d[j] - c_px * dd
        F_away -= run[5 + wsi] * (d[2 * wsi] + d[2 * wsi + 1])
        Fx_box[j] = e * F_away
    for j in range(8):
        wsi = j // 2
        side = 1.0 if j % 2 == 0 else -1.0
        Fx_coil = -k_px * (x[8 + wsi] - side * d_p * dpsi[wsi])
        Fx_prim[wsi] += Fx_box[j] + Fx_coil
        Mz_prim[wsi] += -(side * a_long) * Fx_box[j] - (side * d_p) * Fx_coil
    for wsi in range(4):
        bi = wsi // 2
        for s in range(2):
            sd = d_p if s == 0 else -d_p
            dz = sd * (x[16 + bi] - phi_wb[wsi])
            dzd = sd * (x[21 + 16 + bi] - vphiw[wsi])
            Fz[wsi, s] = preload_p - k_pz * dz - c_pz * dzd

    # ---------------- wheel loads, creep forces (8 wheels x 2 slots) ----------------
    for wsi in range(4):
        Ysum_qs = m_w * a_nc[wsi] - Fy_prim[wsi]
        Qsum = Fz[wsi, 0] + Fz[wsi, 1] + m_w * g
        dQ = (d_p * (Fz[wsi, 0] - Fz[wsi, 1]) - r0 * Ysum_qs) / b0
        Q8[2 * wsi] = 0.5 * (Qsum + dQ)
        Q8[2 * wsi + 1] = 0.5 * (Qsum - dQ)
    for wsi in range(4):
        psi_rate = x[21 + 4 + wsi] + V * kap[wsi]
        num = 0.0
        den = 0.0
        for j in (2 * wsi, 2 * wsi + 1):
            N0[j, 0], N0[j, 1] = normal_loads(
                Q8[j], cs[j, 0, 0], cs[j, 1, 0], geo[j, 0, 3], geo[j, 1, 3], geo[j, 0, 6], geo[j, 1, 6], 4
            )
            for s in range(2):
                c13 = np.cbrt(N0[j, s]) if N0[j, s] > 1e-3 else _CBRT_FLOOR  # the floor of max(N, 1e-3)
                a_[j, s] = geo[j, s, 4] * c13
                b_[j, s] = geo[j, s, 5] * c13
                f11[j, s] = G * a_[j, s] * b_[j, s] * geo[j, s, 7]
                arm[j, s] = geo[j, s, 2] - yrel[wsi]
                base[j, s] = (x[21 + 8 + wsi] - arm[j, s] * psi_rate) / V + 1.0
                rr = geo[j, s, 0] / r0
                num += f11[j, s] * (base[j, s] - rr)
                den += f11[j, s] * rr
        Om = num / den
        lat = (vyrel[wsi] + r0 * vphiw[wsi] - V * x[4 + wsi]) / V
        om = (1.0 + Om) / r0
        for j in (2 * wsi, 2 * wsi + 1):
            side = 1.0 if j % 2 == 0 else -1.0
            vert = 0.0
            for s in range(2):
                cosd, sind = cs[j, s, 0], cs[j, s, 1]
                rr = geo[j, s, 0] / r0
                xix[s] = base[j, s] - rr * (1.0 + Om)
                xiy[s] = lat / cosd
                sp[s] = -side * om * sind + psi_rate * cosd / V
                a, b = a_[j, s], b_[j, s]
                gab = G * a * b
                c = math.sqrt(a * b)
                Tx[s] = -f11[j, s] * xix[s]
                Ty[s] = -gab * (geo[j, s, 8] * xiy[s] + c * geo[j, s, 9] * sp[s])
                Mz[s] = -gab * (-c * geo[j, s, 9] * xiy[s] + a * b * geo[j, s, 10] * sp[s])
                muN = mu * max(N0[j, s], 1e-9)
                u = math.hypot(Tx[s], Ty[s]) / muN
                eps = she_factor(u)
                tau = Ty[s] * eps / max(N0[j, s], 1e-9)
                vert += N0[j, s] * (cosd + side * tau * sind)
                tx_lin, ty_lin = Tx[s], Ty[s]
                Tx[s] *= eps
                Ty[s] *= eps
                Mz[s] *= eps
                if fastsim is not None:  # FASTSIM's forces; the spin moment stays the saturated linear one
                    grid, table = fastsim
                    if N0[j, s] <= 0.0:
                        tx_f, fy = 0.0, 0.0
                    elif table.shape[0] > 1:  # tabulated: the difference to the saturated linear theory
                        spin_share = gab * c * geo[j, s, 9] * sp[s] / muN
                        d_x, d_y = tabulated_delta(table, tx_lin / muN, ty_lin / muN, spin_share, a / b)
                        tx_f, fy = Tx[s] + muN * d_x, Ty[s] + muN * d_y
                    else:
                        tx_f, fy = fastsim_forces(
                            xix[s], xiy[s], sp[s], a, b, N0[j, s], mu, G, geo[j, s, 7], geo[j, s, 8], geo[j, s, 9], grid
                        )
                    Tx[s] = tx_f
                    vert += side * (fy - Ty[s]) * sind
                    Ty[s] = fy
            sc_n = max(Q8[j], 0.0) / vert if vert > 0 else 0.0
            sc_n = min(sc_n, 5.0)
            for s in range(2):
                cosd, sind = cs[j, s, 0], cs[j, s, 1]
                N = N0[j, s] * sc_n
                tx, ty, mz = Tx[s] * sc_n, Ty[s] * sc_n, Mz[s] * sc_n
                Fy8[j] += -side * N * sind + ty * cosd
                Fx_c[wsi] += tx
                Mz_c[wsi] += -arm[j, s] * tx + mz * cosd
                wear[wsi] += abs(tx * xix[s] + ty * xiy[s] + mz * sp[s])
                N_sl[j, s] = N
        Fy_c[wsi] = Fy8[2 * wsi] + Fy8[2 * wsi + 1]

    # ---------------- wheelsets ----------------
    for wsi in range(4):
        dx[21 + wsi] = (Fy_c[wsi] + Fy_prim[wsi]) / m_w - a_nc[wsi]
        dx[21 + 4 + wsi] = (Mz_c[wsi] + Mz_prim[wsi]) / I_wz - V * V * dkap[wsi]
        dx[21 + 8 + wsi] = (Fx_c[wsi] + Fx_prim[wsi]) / m_w

    # ---------------- bogies and the secondary suspension ----------------
    phic, vyc, vpsic, vphic = x[20], x[21 + 18], x[21 + 19], x[21 + 20]
    zs_b = h_sec - h_bogie
    zs_c = h_sec - h_body
    Fy_cbody = 0.0
    Mz_cbody = 0.0
    Mx_cbody = 0.0
    for bi in range(2):
        Fy_b = 0.0
        Mz_b = 0.0
        Mx_b = 0.0
        for wsi in (2 * bi, 2 * bi + 1):
            Fy_on_b = -Fy_prim[wsi]
            Fy_b += Fy_on_b
            Mz_b += -Mz_prim[wsi] + l_ws[wsi] * Fy_on_b
            Mx_b += (
                d_p * Fz[wsi, 0] - d_p * Fz[wsi, 1] - z_pb * Fy_on_b + (-z_pb) * x[16 + bi] * (Fz[wsi, 0] + Fz[wsi, 1])
            )
        lb = l_bg[bi]
        kA, kB, dkA, dkB = kap[6], kap[4 + bi], dkap[6], dkap[4 + bi]
        versb = lb * lb * (2 * kA + kB) / 6.0
        dthb = lb * (kA + kB) / 2.0
        versbd = lb * lb * (2 * dkA + dkB) / 6.0 * V
        y_bc = x[12 + bi] + versb
        psi_bc = x[14 + bi] + dthb
        phi_bc = x[16 + bi] + (cant[4 + bi] - cant[6])
        vyb, vphib = x[21 + 12 + bi], x[21 + 16 + bi]
        dys = (y_bc - zs_b * phi_bc) - (x[18] + lb * x[19] - zs_c * phic)
        dysd = (vyb + versbd - zs_b * vphib) - (vyc + lb * vpsic - zs_c * vphic)
        over = abs(dys) - bump_gap
        F_bump = -(k_bump * over * _sign(dys)) if over > 0 else 0.0
        Fy_s = -2 * k_air * dys - c_sy * dysd + F_bump
        dpsis = psi_bc - x[19]
        Mz_yd = 0.0
        for s in range(2):
            sdy = d_yd if s == 0 else -d_yd
            F_yd = k_yds * (-(sdy * dpsis) - x[66 + 2 * bi + s])
            mag = abs(F_yd)
            v = mag / c_yd if mag <= f_blow else f_blow / c_yd + (mag - f_blow) / c_yd_blown
            dx[66 + 2 * bi + s] = _sign(F_yd) * v
            Mz_yd += sdy * F_yd
        Mz_s = -2 * k_air * d_sec**2 * dpsis + Mz_yd
        sum_sds_Fzs = 0.0
        sum_Fzs = 0.0
        for s in range(2):
            sds = d_sec if s == 0 else -d_sec
            Fzs = preload_s + k_az * sds * (phi_bc - phic) + c_sz * sds * (vphib - vphic)
            sum_sds_Fzs += sds * Fzs
            sum_Fzs += Fzs
        M_arb = -k_arb * (phi_bc - phic)
        Mx_s_b = -sum_sds_Fzs - zs_b * Fy_s + zs_b * x[16 + bi] * sum_Fzs + M_arb
        dx[21 + 12 + bi] = (Fy_b + Fy_s) / m_b - a_nc[4 + bi]
        dx[21 + 14 + bi] = (Mz_b + Mz_s) / I_bz - V * V * dkap[4 + bi]
        dx[21 + 16 + bi] = (Mx_b + Mx_s_b) / I_bx
        Fy_on_c = -Fy_s
        Fy_cbody += Fy_on_c
        Mz_cbody += -Mz_s + lb * Fy_on_c
        Mx_cbody += sum_sds_Fzs - zs_c * Fy_on_c - zs_c * phic * sum_Fzs - M_arb
    dx[21 + 18] = Fy_cbody / m_c - a_nc[6]
    dx[21 + 19] = Mz_cbody / I_cz - V * V * dkap[6]
    dx[21 + 20] = Mx_cbody / I_cx

    # ---------------- steering filter (front bogie yaw rate, paper Eq. 7) ----------------
    u_est = (x[21 + 14] + V * kap[4]) / V
    dx[70] = x[71]
    dx[71] = omega_f * omega_f * (u_est - x[70]) - math.sqrt(2.0) * omega_f * x[71]
    for i in range(21):
        dx[i] = x[21 + i]
    for j in range(8):
        dx[42 + j] = dxs_act[0, j]
        dx[50 + j] = dxs_act[1, j]
        dx[58 + j] = dxs_act[2, j]


@_jit
def outputs(x, dx, k, ws, out):
    """The recorded signals and diagnostics (:data:`OUT_SLICES`) into ``out``, from the state
    ``x``, its derivative ``dx`` and the scratch ``ws`` of the :func:`rhs` call that gave
    ``dx`` (a separate function, so that one compiled right-hand side serves every RK4 stage)."""
    (
        kap,
        dkap,
        cant,
        yirr,
        dyirr,
        clirr,
        a_nc,
        yrel,
        vyrel,
        phiw,
        vphiw,
        geo,
        Fy_prim,
        dpsi,
        dpsid,
        phi_wb,
        kap_est,
        d,
        F_act,
        Fx_box,
        dxs_act,
        Fx_prim,
        Mz_prim,
        Fz,
        Q8,
        Fy_c,
        Fx_c,
        Mz_c,
        wear,
        Fy8,
        N0,
        f11,
        base,
        arm,
        a_,
        b_,
        Tx,
        Ty,
        Mz,
        xix,
        xiy,
        sp,
        cs,
        N_sl,
        t_track,
    ) = ws
    g, wo0, wo1, wo2, wo3, body_off = k[37], k[42], k[43], k[44], k[45], k[48]
    ws_off = (wo0, wo1, wo2, wo3)
    phic = x[20]
    for j in range(8):
        out[j] = -Fy8[j]
        out[8 + j] = Q8[j]
        out[30 + j] = F_act[j]
        for s in range(2):
            out[55 + 2 * j + s] = N_sl[j, s]
    for wsi in range(4):
        out[16 + wsi] = x[4 + wsi]
        out[20 + wsi] = wear[wsi]
        out[24 + wsi] = dx[21 + 18] + (ws_off[wsi] - body_off) * dx[21 + 19] + a_nc[wsi] - g * phic
        out[38 + wsi] = yrel[wsi]
        out[43 + wsi] = Fy_c[wsi]
        out[47 + wsi] = Fx_c[wsi]
        out[51 + wsi] = Mz_c[wsi]
    out[28] = dx[21 + 12] + a_nc[4]
    out[29] = dx[21 + 13] + a_nc[5]
    out[42] = x[70]


@_jit
def rhs_batch(t, x, dx, out, want, k, run, box, delay, track, s0, ds, hist, step, lk, lk_y0, lk_dy, fastsim=None):
    """:func:`rhs` for every run (first axis of ``x``, ``dx``, ``out``, ``run``, ``box``,
    ``delay``, ``track``, ``hist``); with ``want`` also its :func:`outputs` into ``out``."""
    w = scratch()
    for b in range(x.shape[0]):
        w[-1][0] = np.nan  # another run's track: its fields are its own
        rhs(t, x[b], dx[b], k, run[b], box[b], delay[b], track[b], s0, ds, hist[b], step, lk, lk_y0, lk_dy, w, fastsim)
        if want:
            outputs(x[b], dx[b], k, w, out[b])


@_jit
def _accumulate(mean, out, weight):
    """``mean += weight * out`` over the recorded outputs."""
    for i in range(RECORDED):
        mean[i] += weight * out[i]


@_jit
def _record_integral(acc, h, T, o1, o2, o3, o4, theta0, theta1):
    """``acc += h / T * ∫ o dθ`` (a step of ``h`` [s] in a record interval of ``T`` [s]) over ``[theta0, theta1]`` of one RK4 step (θ in step units):
    a step wholly inside a record interval by RK4's own weights (1, 2, 2, 1)/6 on the four
    stage outputs; a piece of a step (a record boundary inside it) by the quadratic through the
    outputs at the step's start, middle ((o2 + o3) / 2) and end stage, whose integral over the
    whole step is the same weights (Simpson's rule) — so each step's impulse is split between
    the two records, never lost or counted twice."""
    if theta0 == 0.0 and theta1 == 1.0:
        w = h / 6.0 / T
        _accumulate(acc, o1, w)
        _accumulate(acc, o2, 2.0 * w)
        _accumulate(acc, o3, 2.0 * w)
        _accumulate(acc, o4, w)
        return
    a2 = theta1 * theta1 - theta0 * theta0
    a3 = theta1 * a2 + theta0 * theta0 * (theta1 - theta0)  # θ1³ - θ0³
    d1 = theta1 - theta0
    scale = h / T
    for i in range(RECORDED):
        om = 0.5 * (o2[i] + o3[i])
        b = -3.0 * o1[i] + 4.0 * om - o4[i]
        c = 2.0 * o1[i] - 4.0 * om + 2.0 * o4[i]
        acc[i] += scale * (o1[i] * d1 + b * a2 / 2.0 + c * a3 / 3.0)


@_jit
def _put_stats(stats, accepted, rejected, evaluations, h_lo, h_hi):
    """:func:`integrate_run`'s step statistics into ``stats`` (5)."""
    stats[0], stats[1], stats[2], stats[3], stats[4] = accepted, rejected, evaluations, h_lo, h_hi


@_jit
def integrate_run(
    n_steps,
    record_every,
    dt,
    rtol,
    h_max,
    max_attempts,
    scale,
    y_lim,
    rec,
    t_rec,
    stats,
    k,
    run,
    box,
    delay,
    track,
    s0,
    ds,
    hist,
    lk,
    lk_y0,
    lk_dy,
    fastsim=None,
):
    """Classical RK4 from rest over ``n_steps * dt`` [s], recording the outputs every
    ``record_every * dt`` into ``rec`` (n_rec, :data:`RECORDED`) and ``t_rec``; ``fastsim`` as
    :func:`rhs`. ``dt`` [s] is also the grid of the steering's precedence delay line ``hist``
    (``delay`` in its steps).

    ``rtol`` <= 0: fixed steps of ``dt``. ``rtol`` > 0: adaptive steps. The local error
    estimate is the difference between RK4 and the third-order solution embedded in the same
    stages and the next step's first one, ``h/6 (k4 - f(t+h, x_new))`` (weights 1/6, 1/3,
    1/3, 0, 1/6: third order; no extra evaluation). Per state over ``rtol * (scale + |x|)``
    (``scale`` [state units]; 0 leaves a state unchecked) it must be <= 1 in every checked
    state, or the step is taken again, ``h * max(0.2, 0.9 err^-1/4)``. After an accepted step
    the next is ``h * 0.9 err^-0.175 err_prev^0.1`` (Gustafsson's PI control, which steadies
    a step held at a stability limit), at most twice the last (once after a rejection) and
    ``h_max`` [s]. A flange impact or a fault's onset shortens the steps around it; quiet
    track lengthens them to the stability limit of the stiffest mode.

    Sample ``r`` > 0 is the mean of each output over the record interval that ends at
    ``t_rec[r]`` (sample 0 the value at rest), integrated with the stages' outputs
    (:func:`_record_integral`). A point sample every few steps aliases a flange impact — a
    Hertzian contact force of some hundred kN for about a millisecond — into the recorded
    band; the interval mean keeps each impact's impulse, as a measuring chain's anti-aliasing
    filter does, and attenuates a 20 Hz component (EN 14363's low-pass corner) by
    (π 20 Hz T)² / 6 = 1.1 % at T = 4 ms (the mean's sinc response).

    Stops at the first step with a non-finite state or a wheelset beyond ``y_lim`` (off the
    contact table: flange climbing), at a step shorter than ``dt`` / 1000, or after
    ``max_attempts`` steps (accepted and rejected: a bound on the run's cost). Returns
    ``(samples recorded, status, time [s])`` with status :data:`OK`, :data:`NON_FINITE`,
    :data:`OFF_TABLE`, :data:`STEP_UNDERFLOW` or :data:`STEP_LIMIT`; ``stats`` gets (accepted steps, rejected
    steps, right-hand sides evaluated, shortest and longest accepted step [s])."""
    adaptive = rtol > 0.0
    n_rec = n_steps // record_every + 1
    T = record_every * dt
    x = np.zeros(N_STATES)
    xs = np.empty(N_STATES)
    xn = np.empty(N_STATES)
    k1 = np.empty(N_STATES)
    k2 = np.empty(N_STATES)
    k3 = np.empty(N_STATES)
    k4 = np.empty(N_STATES)
    k5 = np.empty(N_STATES)
    o1 = np.empty(OUT_SIZE)
    o2 = np.empty(OUT_SIZE)
    o3 = np.empty(OUT_SIZE)
    o4 = np.empty(OUT_SIZE)
    o5 = np.empty(OUT_SIZE)
    mean = np.zeros(RECORDED)  # the outputs integrated over the current record interval / T
    w = scratch()
    n_hist = hist.shape[0]
    hist[0] = 0.0
    # step as a typed zero: a literal 0 made numba compile a second copy of rhs for Literal[int](0)
    rhs(0.0, x, k1, k, run, box, delay, track, s0, ds, hist, np.int64(0), lk, lk_y0, lk_dy, w, fastsim)
    outputs(x, k1, k, w, o1)
    for i in range(RECORDED):
        rec[0, i] = o1[i]
    t_rec[0] = 0.0
    n_eval = 1
    n_acc = 0
    n_rej = 0
    h_lo = math.inf
    h_hi = 0.0
    p = 0.0  # time in steps of dt
    n = 0  # fixed steps taken
    r = 1  # the record being integrated
    h = dt
    err_prev = 1.0
    rejected = False
    while r < n_rec:
        if n_acc + n_rej >= max_attempts:
            _put_stats(stats, n_acc, n_rej, n_eval, h_lo, h_hi)
            return r, STEP_LIMIT, p * dt
        if not adaptive:
            h = dt
        step = int(p)  # the delay line's index at the step's start
        t = p * dt
        for i in range(N_STATES):
            xs[i] = x[i] + h / 2 * k1[i]
        rhs(t + h / 2, xs, k2, k, run, box, delay, track, s0, ds, hist, step, lk, lk_y0, lk_dy, w, fastsim)
        outputs(xs, k2, k, w, o2)
        for i in range(N_STATES):
            xs[i] = x[i] + h / 2 * k2[i]
        rhs(t + h / 2, xs, k3, k, run, box, delay, track, s0, ds, hist, step, lk, lk_y0, lk_dy, w, fastsim)
        outputs(xs, k3, k, w, o3)
        for i in range(N_STATES):
            xs[i] = x[i] + h * k3[i]
        rhs(t + h, xs, k4, k, run, box, delay, track, s0, ds, hist, step, lk, lk_y0, lk_dy, w, fastsim)
        outputs(xs, k4, k, w, o4)
        for i in range(N_STATES):
            xn[i] = x[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i])
        p_new = float(n + 1) if not adaptive else p + h / dt
        # the delay line at its grid points within the step (linear in time)
        lo = int(p) + 1
        hi = min(int(p_new), n_hist - 1)
        for g in range(lo, hi + 1):
            hist[g] = xn[70] if g == p_new else x[70] + (xn[70] - x[70]) * ((g - p) / (p_new - p))
        rhs(p_new * dt, xn, k5, k, run, box, delay, track, s0, ds, hist, int(p_new), lk, lk_y0, lk_dy, w, fastsim)
        outputs(xn, k5, k, w, o5)
        n_eval += 4
        err = 0.0
        if adaptive:
            for i in range(N_STATES):
                if scale[i] > 0.0:
                    e = abs(h / 6.0 * (k4[i] - k5[i])) / (rtol * (scale[i] + abs(xn[i])))
                    if e > err:
                        err = e
            if not err <= 1.0:  # (a NaN is rejected too)
                n_rej += 1
                rejected = True
                if not math.isfinite(err):
                    h *= 0.2
                else:
                    h *= max(0.2, 0.9 * err**-0.25)
                if h < dt * 1e-3:
                    _put_stats(stats, n_acc, n_rej, n_eval, h_lo, h_hi)
                    return r, STEP_UNDERFLOW, t
                continue
        # accepted: the step's outputs into the record(s) it spans
        n_acc += 1
        h_lo = min(h_lo, h)
        h_hi = max(h_hi, h)
        theta0 = 0.0
        while r < n_rec:
            p_b = float(r * record_every)
            if p_b > p_new:
                break
            theta = 1.0 if p_b == p_new else (p_b - p) / (p_new - p)
            _record_integral(mean, h, T, o1, o2, o3, o4, theta0, theta)
            for i in range(RECORDED):
                rec[r, i] = mean[i]
                mean[i] = 0.0
            t_rec[r] = p_b * dt
            theta0 = theta
            r += 1
        if theta0 < 1.0:
            _record_integral(mean, h, T, o1, o2, o3, o4, theta0, 1.0)
        x, xn = xn, x
        k1, k5 = k5, k1
        o1, o5 = o5, o1
        p = p_new
        n += 1
        finite = True
        for i in range(N_STATES):
            if not math.isfinite(x[i]):
                finite = False
        if not finite:
            _put_stats(stats, n_acc, n_rej, n_eval, h_lo, h_hi)
            return r, NON_FINITE, p * dt
        for i in range(4):
            if abs(o1[38 + i]) > y_lim:
                _put_stats(stats, n_acc, n_rej, n_eval, h_lo, h_hi)
                return r, OFF_TABLE, p * dt
        if adaptive:
            # PI control (Gustafsson): the previous accepted step's error damps the growth
            grow = 2.0 if err <= 0.0 else 0.9 * err**-0.175 * err_prev**0.1
            h = min(h * min(grow, 1.0 if rejected else 2.0), h_max)
            err_prev = max(err, 1e-4)
            rejected = False
    _put_stats(stats, n_acc, n_rej, n_eval, h_lo, h_hi)
    return r, OK, p * dt
