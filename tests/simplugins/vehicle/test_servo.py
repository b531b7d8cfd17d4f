"""The vehicle's servo (simplugins.vehicle.vehicle.servo_rate) is the bench's reduced
actuator: same physics, same part-1 parameters — it agrees with ``fmea bench-actuator`` on
each technology's speed and force limit, and A (HSA) and B (EHA) schemes differ in the vehicle
as their physics says."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fmea.model.study import load_study
from fmea.severity.plan import run_spec
from simplugins.vehicle import bench
from simplugins.vehicle.reduced import ServoArrays
from simplugins.vehicle.simulator import VehicleSimulator
from simplugins.vehicle.vehicle import ACT, INNER, INTEG, N_STATES, servo_rate
from simplugins.vehicle.vehicle_params import RunParams, servo_params


def _servo_on_spring(
    tech: str, t_end: float, reference, override: float = np.nan, dt: float = 2e-3, spring: float = bench.BENCH_SPRING
):
    """RK4 of the vehicle servo with the bench spring as its 'bushing' to ground (the box
    does not move), as the vehicle integrates it."""
    sv = ServoArrays.from_params([servo_params(tech, 20.0)], explicit=True)
    one = lambda v: np.full((1, 1), float(v))

    def f(t, x):
        dL, dinner, dinteg, F = servo_rate(
            x, one(0.0), one(0.0), one(reference(t)), one(override), np.ones((1, 1), bool), spring, sv, one(0.010), dt
        )
        dx = np.zeros_like(x)
        dx[:, ACT.start], dx[:, INNER.start], dx[:, INTEG.start] = dL[:, 0], dinner[:, 0], dinteg[:, 0]
        return dx, F[0, 0]

    n = int(round(t_end / dt))
    t = np.arange(n + 1) * dt
    xs, fs = np.empty(n + 1), np.empty(n + 1)
    x = np.zeros((1, N_STATES))
    for k in range(n + 1):
        d1, F = f(t[k], x)
        fs[k] = F
        # the piston: the oil column's end less its compression (F_hydraulic / k_oil)
        k_s = sv.oil_stiffness[0] * spring / (sv.oil_stiffness[0] + spring)
        xs[k] = x[0, ACT.start] - k_s * x[0, ACT.start] / sv.oil_stiffness[0]
        d2 = f(t[k] + dt / 2, x + dt / 2 * d1)[0]
        d3 = f(t[k] + dt / 2, x + dt / 2 * d2)[0]
        d4 = f(t[k] + dt, x + dt * d3)[0]
        x = x + dt / 6 * (d1 + 2 * d2 + 2 * d3 + d4)
    return t, xs, fs


@pytest.mark.slow
@pytest.mark.parametrize("tech", ["HSA", "EHA"])
def test_vehicle_servo_follows_the_bench_reduced_actuator(tech):
    ref = bench.run_bench(tech, "reduced")
    t, x, f = _servo_on_spring(tech, float(ref.t_s[-1]), bench.piecewise_linear(bench.FIG4_REFERENCE))
    mine = np.interp(ref.t_s, t, x)
    # the bench's stated tolerance of the reduced model: 0.05 mm and 1 % of 20 kN everywhere
    assert np.abs(mine - ref.displacement_m).max() < 0.05e-3
    assert np.abs(np.interp(ref.t_s, t, f) - ref.force_N).max() < 200.0
    # force limit from the pressures (paper Eq. 1): the 8 mm step saturates at 20 kN on 3 MN/m
    assert f.max() == pytest.approx(20e3, rel=0.01)


@pytest.mark.parametrize("tech, speed", [("HSA", 14.15e-3), ("EHA", 66.7e-3)])
def test_vehicle_and_bench_agree_on_the_no_load_speed(tech, speed):
    # Hand calculation. HSA: meter-in and meter-out lands in series share 40 bar, Eq. 2 at
    # 20 bar: q = 0.7 * 1.5e-6 * sqrt(2/880 * 20e5) = 7.08e-5 m³/s -> 14.15 mm/s on 5e-3 m².
    # EHA: omega0 = k_t V / R / (k_t k_v / R + lambda) = 4.8 / (0.017 + 2e-4) = 279 rad/s,
    # D omega0 / A = 1.2e-6 * 279 / 5e-3 = 66.9 mm/s (66.7 with the damping as in Eq. 4).
    bench_v = bench.no_load_speed(tech, model="reduced")
    assert bench_v == pytest.approx(speed, rel=0.01)
    # the vehicle servo at full command against a 1 kN/m spring (no load) reaches the same speed
    t, x, _ = _servo_on_spring(tech, 0.15, lambda t: 0.0, override=1.0, spring=1e3)  # 5 rotor time constants
    vehicle_v = (x[-1] - x[-11]) / (t[-1] - t[-11])
    assert vehicle_v == pytest.approx(bench_v, rel=0.01), vehicle_v
    sv = ServoArrays.from_params([servo_params(tech, 20.0)], explicit=True)
    assert float(sv.no_load_speed()[0]) == pytest.approx(bench_v, rel=0.005)


def test_hard_over_force_rises_slower_on_hsa_than_on_eha():
    # The HSA's valve flow falls with the load (sqrt of the land pressure drop) from 14.15 mm/s;
    # the EHA's pump runs at up to 66.7 mm/s until the motor stalls at 20 kN: the same
    # hard-over of w1-left builds its force at least 1.3x faster on B1 than on A1.
    study = load_study()
    rp = RunParams(tangent_length_m=30.0, settle_m=5.0, fault_position_m=5.0)
    sim = VehicleSimulator(run_params=rp, workers=1)
    specs = [
        dataclasses.replace(
            run_spec(study, s, "max-force-one", "tangent", irregularity=False), options={"time_series": True}
        )
        for s in ("A1", "B1")
    ]
    rise = {}
    for r in sim.run_many(specs):
        ts = r.time_series
        t, s = np.array(ts["t_s"]), np.array(ts["s_m"])
        f = np.abs(np.array(ts["actuator_force_kN_w1_left"]))
        t0 = t[np.searchsorted(s, rp.fault_position_m)]
        rise[r.spec.scheme] = t[np.argmax(f >= 10.0)] - t0  # time to 10 kN (half the design force)
        assert f.max() > 10.0
    assert rise["A1"] >= 1.3 * rise["B1"], rise


def test_eha_relief_valve_cracks_at_a_quarter_above_the_design_pressure():
    # actuator_params: the chamber relief opens at charge + 1.25 ΔP = 10 + 1.25 x 40 = 60 bar,
    # i.e. at 50 bar of load pressure, 25 kN on the 5e-3 m² piston (paper Table 2: 40 bar gives
    # the 20 kN design force), and then passes g (p - 50 bar) with g = 2e-10 m³/(s Pa). With the
    # motor at rest and no command the piston yields at -(leakage x p + relief flow) / A.
    from simplugins.vehicle import kernel
    from simplugins.vehicle.actuator_params import EXPLICIT_RELIEF_GAIN

    sv = ServoArrays.from_params([servo_params("EHA", 20.0)], explicit=True)
    assert float(sv.relief_dp[0]) == pytest.approx(50e5) and EXPLICIT_RELIEF_GAIN == 2e-10
    m = np.stack([np.broadcast_to(np.asarray(getattr(sv, n), dtype=float), (1,)) for n in kernel.SERVO_FIELDS])
    area = 5e-3
    for force in (24e3, 30e3):
        p = force / area
        v, _, _ = kernel.servo_one(m, 0, force, 0.0, 0.0, 0.0, 0.0, False, False, 1e3)
        want = -(float(sv.leakage[0]) * p + 2e-10 * max(p - 50e5, 0.0)) / area
        assert v == pytest.approx(want, rel=1e-9)
    # at 30 kN the relief passes 2e-10 x 10e5 = 2e-4 m³/s: the piston yields at 40 mm/s
    assert -v == pytest.approx(0.04, rel=0.05)


def test_eha_force_over_its_stall_force_is_bounded_by_the_relief_valve():
    # A hard-over in the curve: the stalled EHA of B1 and B2 carries more than its 20 kN stall
    # force (k_t V / (R D) A, paper Eq. 4-5) because the wheelset back-drives it. A back-driven
    # motor at full voltage draws (V + k_v |ω|) / R, more than the stall current (plug braking;
    # the paper's drive has no current limit), so the pressure rises over 40 bar until the
    # relief opens at 50 bar (25 kN, test above), and then by the relief's flow: back-driving at
    # up to 50 mm/s raises it 0.05 x 5e-3 / 2e-10 = 12.5 bar more, 6.25 kN. So 20 kN < F <= 31.25 kN.
    study = load_study()
    sim = VehicleSimulator(workers=1)
    for r in sim.run_many([run_spec(study, s, "max-force-all", "curve") for s in ("B1", "B2")]):
        force_kN = max(r.metadata["max_actuator_force_kN"])
        assert 20.0 < force_kN <= 25.0 + 6.25, (r.spec.label, force_kN)


@pytest.mark.parametrize("tech", ["HSA", "EHA"])
def test_the_compiled_anti_windup_reads_its_time_constant_from_the_servo_arrays(tech):
    """Saturated PI (error 10 mm, integral 0): raw = kp e, command 1, so the integrator rate
    is e + (1 - kp e) / (ki T) (back-calculation, servo.pi_command), by hand for the
    parameters' T and for T / 4: the kernel reads T from the arrays at run time (a value
    compiled in would stay in numba's disk cache after actuator_params.py changed)."""
    from simplugins.vehicle.actuator_params import ANTI_WINDUP_TIME
    from simplugins.vehicle.reduced import servo_rates

    sv = ServoArrays.from_params([servo_params(tech, 20.0)], explicit=True)
    assert sv.tracking_time[0] == ANTI_WINDUP_TIME
    e = 0.010
    kp, ki = float(sv.kp[0]), float(sv.ki[0])
    assert kp * e > 1.0  # saturated
    for tracking in (ANTI_WINDUP_TIME, ANTI_WINDUP_TIME / 4):
        arrays = dataclasses.replace(sv, tracking_time=np.array([tracking]))
        _, _, d_integ = servo_rates(arrays, 0.0, 0.0, 0.0, e)
        assert float(np.ravel(d_integ)[0]) == pytest.approx(e + (1.0 - kp * e) / (ki * tracking), rel=1e-12)
