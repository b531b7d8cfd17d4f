"""Fast checks of the bundled vehicle simulator: statics, configuration, faults, errors, stability."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from short_vehicle import SHORT, sim, study  # noqa: F401 - the fixtures

from fmea.errors import FmeaInputError, SimulationError
from fmea.severity.plan import run_spec
from fmea.severity.simulator import RunResult, get_simulator
from simplugins.vehicle import stability
from simplugins.vehicle.simulator import VehicleSimulator, _condition
from simplugins.vehicle.vehicle import (
    FAULT_MAX,
    FAULT_NONE,
    FAULT_ZERO,
    N_STATES,
    VehicleModel,
    integrate,
)
from simplugins.vehicle.vehicle_params import GRAVITY, VehicleParams, servo_params


def test_plugin_protocol(sim):
    s = get_simulator(VehicleSimulator)
    assert s.name == "vehicle" and s.version and s.description


@pytest.mark.slow
def test_static_wheel_loads_on_ideal_tangent(study, sim):
    # Hand calculation: Q0 = (30 + 2*3 + 4*1.8) t * 9.81 / 8 wheels = 52.97 kN (paper Table 3 masses).
    spec = run_spec(study, "passive", None, "tangent", irregularity=False)
    cfg, _, _ = sim._configure([spec], _condition(spec))
    model = VehicleModel(cfg, sim.params, dt=0.004)
    rec = integrate(model, 50, 1)
    q0 = 43.2e3 * GRAVITY / 8
    assert VehicleParams().static_wheel_load == pytest.approx(q0)
    np.testing.assert_allclose(rec.Q[0, -1], q0, rtol=1e-6)
    # centred equilibrium: no net lateral force per axle [N]; each wheel's Y is at most the
    # normal force's tilt, Q tan(δ0) with the tread contact angle δ0 ≈ 1/40 rad (rail cant)
    Y = rec.Y[0, -1]
    assert np.abs(Y[0::2] + Y[1::2]).max() < 1.0
    assert np.abs(Y).max() < q0 * math.tan(1 / 40)
    assert np.abs(rec.attack[0]).max() < 1e-9


def test_servo_parameters_are_the_part1_ones():
    # one model, one set of parameters: the vehicle's servo takes the bench's HSA / EHA
    # parameters (paper Tables 1 and 2; 40 kN for the C schemes)
    from simplugins.vehicle.actuator_params import eha_params, hsa_params

    assert servo_params("HSA", 20.0) == hsa_params(20.0)
    assert servo_params("EHA", 40.0) == eha_params(40.0)
    assert servo_params("EHA", 40.0).design_force == pytest.approx(40e3)
    with pytest.raises(ValueError):
        servo_params("EMA", 20.0)


def test_fault_targets_and_layouts(study, sim):
    spec = run_spec(study, "A1", "max-force-one", "tangent")
    cfg, _, _ = sim._configure([spec], _condition(spec))
    assert cfg.fault_mode[0, 0] == FAULT_MAX and (cfg.fault_mode[0, 1:] == FAULT_NONE).all()
    assert cfg.has_act[0].all() and (cfg.k_link == 0).all()
    # C schemes: actuators on the left only, linkage on every wheelset; "group" hits w1-left only
    spec = run_spec(study, "C1", "inverse-one", "curve")
    cfg, _, _ = sim._configure([spec], _condition(spec))
    assert cfg.has_act[0].tolist() == [True, False] * 4 and (cfg.k_link > 0).all()
    assert cfg.fault_mode[0].tolist() == [1, 0, 0, 0, 0, 0, 0, 0]
    # zero force on all actuators; row-2 parallel springs on every box (also the C linkage side)
    spec = run_spec(study, "C2", "zero-force-all", "tangent")
    cfg, _, _ = sim._configure([spec], _condition(spec))
    assert cfg.fault_mode[0].tolist() == [FAULT_ZERO, 0] * 4 and (cfg.k_par == 5e6).all()
    # redundant scheme: the stand-by takes over at once (paper Section 5.1)
    spec = run_spec(study, "A3", "zero-force-all", "tangent")
    cfg, _, _ = sim._configure([spec], _condition(spec))
    assert cfg.fault_until[0] == cfg.fault_from[0]


def test_redundant_fault_equals_fault_free(study, sim):
    # Paper Section 5.1: with the back-up already active a redundant scheme behaves as fault-free.
    specs = [run_spec(study, "A3", f, "tangent") for f in (None, "max-force-all")]
    a, b = sim.run_many(specs)
    assert isinstance(a, RunResult)
    for k in ("y_over_q", "track_shift_force_kN", "attack_angle_mrad"):
        np.testing.assert_allclose(a.indicators[k], b.indicators[k], rtol=1e-12)


def test_max_force_one_yaws_the_leading_wheelset(study, sim):
    # A hard-over of w1-left must raise the leading wheelset's angle of attack above the
    # fault-free run's, and more than on the rear bogie (an independent, qualitative check).
    ok, bad = sim.run_many([run_spec(study, "A1", f, "tangent") for f in (None, "max-force-one")])
    # (the HSA's flow falls as its force nears the 20 kN stall, so within this 1.2 s run the
    # attack angle reaches ~2.9x the fault-free one; 2x is the qualitative bar)
    assert bad.indicators["attack_angle_mrad"][0] > 2 * ok.indicators["attack_angle_mrad"][0]
    assert bad.indicators["attack_angle_mrad"][0] > bad.indicators["attack_angle_mrad"][2]
    assert len(bad.indicators["y_over_q"]) == 4
    assert all(math.isfinite(v) for v in bad.indicators["y_over_q_p99_85"])


def test_diverging_run_names_the_run(study):
    broken = VehicleSimulator(
        params=dataclasses.replace(VehicleParams(), friction=float("nan")), run_params=SHORT, workers=1
    )
    spec = run_spec(study, "B1", "zero-force-one", "tangent")
    with pytest.raises(SimulationError) as exc:
        broken.run(spec)
    assert spec.label in str(exc.value) and "diverged" in str(exc.value)
    assert isinstance(exc.value, FmeaInputError)


def test_supports(study, sim):
    assert sim.supports(run_spec(study, "passive", None, "curve"))
    assert sim.supports(run_spec(study, "C3", "inverse-all", "curve"))
    spec = run_spec(study, "A1", "inverse-all", "curve")
    assert not sim.supports(dataclasses.replace(spec, failure_data={"type": "jamming", "configuration": "all"}))
    # the vehicle reads where actuators sit, not the layout's name: an actuator at a place the
    # vehicle has no axle box for is refused
    elsewhere = dataclasses.replace(
        spec, scheme_data={**spec.scheme_data, "layout": "bogie-yaw", "positions": ["bogie-front-yaw"]}
    )
    assert not sim.supports(elsewhere)
    with pytest.raises(SimulationError):
        sim.run(elsewhere)


@pytest.mark.parametrize("scheme", ["passive", "A1", "B1", "C1", "A2", "B2", "C2", "A3", "B3", "C3"])
def test_linearly_stable_at_176_kmh(study, sim, scheme):
    # Done criterion: passive and fault-free active vehicles stable at 176 km/h on tangent track.
    e = stability.eigen(sim, run_spec(study, scheme, None, "tangent", irregularity=False), 176.0)
    assert e.eigenvalues.shape == (N_STATES,)
    assert e.max_real < 0.0


def test_critical_speed_above_service_speed(study, sim):
    vc = stability.critical_speed(sim, run_spec(study, "passive", None, "tangent", irregularity=False), hi_kmh=400.0)
    assert vc > 176.0


def test_wheel_radius_has_one_source():
    # Paper Table 3: 860 mm wheels. The vehicle's r0 is the contact table's geometry, not a copy.
    from simplugins.vehicle.profiles import WheelRailGeometry
    from simplugins.vehicle.vehicle import contact_lookup

    p = VehicleParams()
    assert p.r0 == 0.430
    assert p.wheel_rail == WheelRailGeometry()
    lk = contact_lookup(p.wheel_rail)
    assert lk.r0 == p.r0 and lk.b0 == pytest.approx(0.75)
    # the tread radius at the centred position is the nominal one within the profile's
    # 0.1 mm rise between the tape circle and the contact point
    r_T = lk.lookup(np.array(0.0))[ContactFieldIndex.r_T]
    assert float(r_T) == pytest.approx(0.430, abs=1e-4)
    # a 5 % larger wheel is a different vehicle: another table, another r0
    big = dataclasses.replace(p, wheel_rail=dataclasses.replace(p.wheel_rail, r0=0.4515))
    assert contact_lookup(big.wheel_rail).r0 == pytest.approx(0.4515)
    assert big.r0 == pytest.approx(0.4515)


class ContactFieldIndex:
    from simplugins.vehicle.vehicle import ContactLookup as _L

    r_T = _L.FIELDS.index("r_T")


def _one_wheelset_rhs(study, sim_params, y=1e-3, vy=0.0):
    """Right-hand side outputs with the leading wheelset at lateral position ``y`` [m] and
    lateral speed ``vy`` [m/s] on ideal tangent track (passive vehicle), all else at rest."""
    from simplugins.vehicle.vehicle import N_DOF, YW

    s = VehicleSimulator(params=sim_params, run_params=SHORT, workers=1)
    spec = run_spec(study, "passive", None, "tangent", irregularity=False)
    cfg, _, _ = s._configure([spec], _condition(spec))
    model = VehicleModel(cfg, sim_params, dt=0.004)
    x = np.zeros((1, N_STATES))
    x[0, YW.start] = y
    x[0, N_DOF + YW.start] = vy
    _, out = model.rhs(0.0, x, "diag")
    return out, float(cfg.speed[0])


def test_vehicle_lateral_creep_force_is_kalker_on_hertz(study):
    # Independent of the equations of motion: with friction so high that nothing saturates,
    # the leading wheelset's lateral creep force per lateral speed is the sum over its wheels
    # of -G a b C22 / V (Kalker's linear theory, Hertz ellipse at the wheel's normal load;
    # both pinned to their published tables in test_creep). A 5 % change of the creep
    # coefficients, or of the wheel radius (it sets the ellipse), moves it by more than 1 %.
    from simplugins.vehicle.contact import contact_table
    from simplugins.vehicle.creep import STEEL, hertz_contact, kalker_coefficients

    params = dataclasses.replace(VehicleParams(), friction=1e6)
    y, dv = 1e-3, 1e-4  # 1 mm: single-point tread contact on both wheels
    base, V = _one_wheelset_rhs(study, params, y, 0.0)
    moved, _ = _one_wheelset_rhs(study, params, y, dv)
    dFy = float(moved["diag"]["Fy_c"][0, 0] - base["diag"]["Fy_c"][0, 0])
    tab = contact_table(params.wheel_rail)
    # the wheelset rolls as it moves (rigid contact): the contact points' lateral speed is
    # dv (1 + r0 dphi/dy), dphi/dy the table's roll slope
    h_y = 1e-5
    droll = float(tab.lookup(np.array(y + h_y)).roll - tab.lookup(np.array(y - h_y)).roll) / (2 * h_y)
    slip = dv * (1.0 + params.r0 * droll) / V
    expected = 0.0
    for side in (1.0, -1.0):  # a right wheel at y is the table's left wheel at -y
        g = tab.lookup(np.array(side * y))
        Q = float(base["Q"][0, 0 if side > 0 else 1])
        N = Q / np.cos(float(g.delta_L))
        h = hertz_contact(N, 0.5 * float(g.kwx_L), 0.5 * (float(g.kwy_L) + float(g.kry_L)))
        C = kalker_coefficients(float(h.a / h.b), STEEL.nu)
        # creepage slip / cos d in the contact plane, force resolved back by cos d
        expected += -STEEL.G * float(h.a * h.b) * float(C.C22) * slip
    assert dFy == pytest.approx(expected, rel=0.01)


@pytest.mark.slow  # its first run compiles the kernel a second time, with FASTSIM (~15 s from scratch)
def test_fastsim_creep_on_tangent_track_is_close_to_the_saturated_linear_theory(study):
    # On tangent track the contacts sit on the tread with small spin, where FASTSIM gives
    # Kalker's linear theory (test_creep): Y/Q, ΣY and the angle of attack of a hard-over run
    # within 5 % of the saturated linear theory's, with FASTSIM at every contact and tabulated
    # (the default); the results name the law.
    spec = run_spec(study, "A1", "max-force-one", "tangent")
    she = VehicleSimulator(run_params=SHORT, workers=1, creep="she").run(spec)
    fastsim = VehicleSimulator(run_params=SHORT, workers=1, creep="fastsim").run(spec)
    tabulated = VehicleSimulator(run_params=SHORT, workers=1).run(spec)
    for k in ("y_over_q", "track_shift_force_kN", "attack_angle_mrad"):
        assert fastsim.maximum(k) == pytest.approx(she.maximum(k), rel=0.05), k
        assert tabulated.maximum(k) == pytest.approx(she.maximum(k), rel=0.05), k
    assert fastsim.metadata["creep_law"] == "Kalker FASTSIM, 16 x 16 elements per contact"
    assert tabulated.metadata["creep_law"] == "Kalker FASTSIM, 16 x 16 elements per contact, tabulated"
    assert she.metadata["creep_law"] == "Kalker linear, Shen-Hedrick-Elkins saturation"
