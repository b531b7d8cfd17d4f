"""Long validation runs of the vehicle simulator against the paper (marked slow; run in CI).

* Table 4: steady curving on R250 at 72.7 km/h, no irregularity, on the reading fixed from the
  sources (simplugins/vehicle/table4.py): ΣY the largest wheelset (paper Sec. 3.4), Y/Q the worst
  wheel (EN 14363), the angle of attack and the wear number the leading wheelset; the 28
  distinct values (A3/B3/C3 repeat A1/B1/C1); the paper's "all wheelsets" statements as a
  spread over every wheelset of A1, B1 and C1.
* The fault campaign with irregularity: severity ordering by back-up and the EN 14363 limits.
"""

from __future__ import annotations

import numpy as np
import pytest

from fmea.model.study import load_study
from fmea.model.system import build_system_graph
from fmea.severity.assess import SeveritySource, assess_rows
from fmea.severity.factor import STABILITY_INDICATOR
from fmea.severity.plan import run_spec
from simplugins.vehicle import table4
from simplugins.vehicle.simulator import VehicleSimulator

TABLE4 = table4.TABLE4
SCHEMES = list(TABLE4)
#: What the model reaches on the fixed reading (docs/vehicle-simulator.md, "Validation: the
#: paper's Table 4"), as floors that see a change for the worse: (within ±10 %, within ±30 %) of
#: the 28 distinct values, and within ±30 % of the 24 values of the "all wheelsets" spread. The
#: issue's target, 28 within ±30 % and 17 within ±10 %, is not reached by any creep law.
REACHED = {"fastsim_table": (15, 27, 19), "fastsim": (15, 27, 19), "she": (13, 24, 13)}
NAMES = table4.QUANTITIES


def _steady(sim: VehicleSimulator) -> dict:
    study = load_study()
    res = sim.run_many([run_spec(study, s, None, "curve", irregularity=False) for s in SCHEMES])
    return {
        s: {**r.metadata["steady_state"], "spread": r.metadata["steady_state_spread"]} for s, r in zip(SCHEMES, res)
    }


@pytest.fixture(scope="module")
def steady():
    """The default creep law's (tabulated FASTSIM, the bundled study's)."""
    return _steady(VehicleSimulator())


@pytest.fixture(scope="module")
def steady_fastsim():
    return _steady(VehicleSimulator(creep="fastsim"))


@pytest.fixture(scope="module")
def steady_she():
    return _steady(VehicleSimulator(creep="she"))


def _worst(st) -> tuple[list[float], list[int]]:
    """Each Table 4 quantity's largest steady magnitude over the wheelsets, and which wheelset
    (0 = leading) it is."""
    where = [int(np.argmax(np.abs(st[n]))) for n in NAMES]
    return [abs(st[n][w]) for n, w in zip(NAMES, where)], where


def _cells(steady) -> tuple[list[table4.Cell], list[table4.Cell]]:
    return (table4.compare(steady, {s: steady[s]["spread"] for s in steady}), table4.spread(steady))


def _print_table4(cells, spread, title: str) -> None:
    print(
        f"\nTable 4, {title}: vehicle (@ which wheelset) / paper, deviation; ~ marks a mean whose standard "
        "deviation over the arc is above 5 % of it"
    )
    for s in table4.DISTINCT:
        row = [c for c in cells if c.scheme == s]
        print(
            f"  {s:8s}"
            + " | ".join(
                f"{c.value:7.3g}@w{c.wheelset + 1}{' ' if c.settled else '~'}/ {c.paper:<6g} "
                f"{100 * c.deviation:+4.0f} %"
                for c in row
            )
        )
    print(
        f"  within ±10 %: {table4.within(cells, 0.10)}/28, within ±30 %: {table4.within(cells, 0.30)}/28; "
        f"'all wheelsets' spread (A1, B1, C1, angle and ΣY): {table4.within(spread, 0.30)}/{len(spread)} within ±30 %"
    )


def _assert_floors(steady, law: str, title: str, capsys) -> list[table4.Cell]:
    """Print the fixed reading's cells of ``steady`` and assert ``REACHED[law]`` as floors, with
    the passive vehicle (no steering law, no actuator) within ±30 % on all four values."""
    cells, spread = _cells(steady)
    with capsys.disabled():
        _print_table4(cells, spread, title)
    n10, n30, n_spread = REACHED[law]
    assert all(abs(c.deviation) <= 0.30 for c in cells if c.scheme == "passive")
    assert table4.within(cells, 0.10) >= n10 and table4.within(cells, 0.30) >= n30
    assert table4.within(spread, 0.30) >= n_spread
    return cells


@pytest.mark.slow
def test_table4_comparison_with_direct_fastsim_is_the_tabulated_one(steady_fastsim, steady, capsys):
    # the table against the law it tabulates, evaluated at every contact (an independent
    # computation of the same forces): every one of the 28 values within 3 %
    cells = _assert_floors(steady_fastsim, "fastsim", "FASTSIM creep (16 x 16) at every contact", capsys)
    for direct, tabulated in zip(cells, _cells(steady)[0]):
        assert tabulated.value == pytest.approx(direct.value, rel=0.03), (direct.scheme, direct.quantity)


@pytest.mark.slow
def test_table4_comparison_with_she(steady_she, steady, capsys):
    _assert_floors(steady_she, "she", "Kalker linear, Shen-Hedrick-Elkins saturation", capsys)
    # large spin at the flange root: FASTSIM leaves the fully steered leading wheelset an angle of
    # attack several times the saturated linear theory's (docs/vehicle-simulator.md)
    for s in ("A1", "B1", "C1"):
        assert abs(steady[s]["attack_angle_mrad"][0]) > 4 * abs(steady_she[s]["attack_angle_mrad"][0])


@pytest.mark.slow
def test_table4_comparison(steady, capsys):
    """The bundled study's creep law (the default, tabulated FASTSIM): floors of what it reaches
    on the fixed reading (measured 15 within ±10 %, 27 within ±30 %; the spread 19 of 24)."""
    _assert_floors(steady, "fastsim_table", "default creep law (tabulated FASTSIM, the bundled study's)", capsys)


@pytest.mark.slow
def test_right_hand_curve_mirrors_the_left_hand_one():
    # Symmetry (independent of the paper): the vehicle is symmetric, so a right-hand curve
    # gives the left-hand curve's steady-state magnitudes.
    import dataclasses

    from simplugins.vehicle.vehicle_params import RunParams

    study = load_study()
    sim = VehicleSimulator(run_params=RunParams(curve_circular_m=50.0))
    specs = []
    for scheme in ("passive", "A1"):
        left = run_spec(study, scheme, None, "curve", irregularity=False)
        right = dataclasses.replace(left, condition_data={**left.condition_data, "hand": "right"})
        specs += [left, right]
    res = sim.run_many(specs)
    for left, right in zip(res[0::2], res[1::2]):
        a, b = left.metadata["steady_state"], right.metadata["steady_state"]
        for k in ("attack_angle_mrad", "track_shift_force_kN", "y_over_q", "wear_number_N"):
            np.testing.assert_allclose(np.abs(b[k]), np.abs(a[k]), rtol=0.01, atol=1e-3, err_msg=k)
        assert np.sign(b["attack_angle_mrad"][0]) == -np.sign(a["attack_angle_mrad"][0])


@pytest.mark.slow
def test_quasi_static_lateral_balance(steady):
    # Newton, independent of the paper: on the circular arc the rails carry the whole vehicle's
    # uncompensated centrifugal load, sum of ΣY = 43.2 t x 0.65 m/s² = 28.1 kN.
    total = sum(abs(v) for v in steady["passive"]["track_shift_force_kN"])
    assert total == pytest.approx(43.2 * 0.65, rel=0.03)


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["A1", "B1", "C1", "A3", "B3", "C3"])
def test_full_steering_schemes(steady, scheme):
    aoa, _, _, wear = _worst(steady[scheme])[0]
    base = _worst(steady["passive"])[0][3]
    assert aoa < 1.0
    assert 1 - wear / base >= 0.80


@pytest.mark.slow
def test_parallel_spring_schemes_between_passive_and_a1(steady):
    a1 = _worst(steady["A1"])[0]
    base = _worst(steady["passive"])[0]
    reductions = {}
    for s in ("A2", "B2", "C2"):
        aoa, _, _, wear = _worst(steady[s])[0]
        assert a1[0] < aoa < base[0]
        assert a1[3] < wear < base[3]
        reductions[s] = 1 - wear / base[3]
        assert 0.55 <= reductions[s] <= 0.85
    assert min(reductions, key=reductions.get) == "C2"  # the weakest, as in Table 4


@pytest.mark.slow
def test_campaign_ordering_and_limits():
    study = load_study()
    sim = VehicleSimulator()
    source = SeveritySource(sim, "vehicle", "vehicle")
    rows = assess_rows(study, source, run=sim.run_many, graph=build_system_graph(study))
    cases = {(f, c) for (_, f, c) in rows}
    for f, c in cases:
        for col in "ABC":
            r1, r2, r3 = (rows[(col + r, f, c)].rank for r in "123")
            # redundancy (stand-by already active) is never worse than either other back-up
            assert r3 <= min(r1, r2), (col, f, c)
            if f != "zero-force-all" or c != "curve":
                # the paper's order; in the zero-force-all curve case the paper itself ranks
                # the parallel springs above no back-up (their restoring force fights the
                # self-steering of free wheelsets), and so does this model
                assert r2 <= r1, (col, f, c)
    # The paper's conclusion, that the EN 14363 limits are not reached, holds in this model for
    # every run that does not hunt. Zero force on all actuators of a scheme without back-up
    # leaves the wheelsets only the 1.2 MN/m coil springs in yaw: on tangent track at 176 km/h
    # they run flange to flange (bogie r.m.s. above the EN 14363 instability limit), and there
    # the maxima are chaotic (Y/Q 0.4-0.85 between nearly equal runs). Those are the only runs
    # allowed to reach a limit; their rows rank on running stability and are flagged unstable.
    hunting = {k for k in rows if k[1] == "zero-force-all" and k[2] == "tangent" and k[0][1:] == "1"}
    assert len(hunting) == 3
    for key, a in rows.items():
        over = [ind.indicator for ind in a.indicators if ind.value >= ind.limit]
        if key not in hunting:
            assert not over and not a.flags, (key, over, a.flags)
        else:
            assert STABILITY_INDICATOR in over, key
            assert a.rank == a.rank_of(STABILITY_INDICATOR) and a.rank >= 7, key  # s >= 1 at the limit
            assert any(f.startswith("unstable: bogie lateral r.m.s.") for f in a.flags), key
    sims = sim.run_many([run_spec(study, s, "zero-force-all", "tangent") for s in ("A1", "B1", "C1")])
    for r in sims:
        assert r.metadata["hunting"], r.spec.label
    for r in sim.run_many([run_spec(study, s, None, "tangent") for s in ("passive", "A1", "C1")]):
        assert not r.metadata["hunting"], r.spec.label


@pytest.mark.slow
def test_step_halving_converged():
    # Independent check of the integrator: the default (adaptive steps) and fixed steps of
    # 2 ms both give the indicators of fixed 1 ms steps within 1 % on a faulty run with
    # irregularity.
    from simplugins.vehicle.vehicle_params import RunParams

    study = load_study()
    spec = run_spec(study, "A1", "inverse-all", "curve")
    fine = VehicleSimulator(run_params=RunParams(dt=0.001, dt_fast=0.00075, rtol=0.0), workers=1).run(spec)
    for rp in (RunParams(), RunParams(rtol=0.0)):
        coarse = VehicleSimulator(run_params=rp, workers=1).run(spec)
        for k in ("y_over_q", "track_shift_force_kN", "attack_angle_mrad", "wear_number_N"):
            assert fine.indicators[k] == pytest.approx(coarse.indicators[k], rel=0.01), k


def test_radial_wheelset_on_r250_runs_at_the_flange_root():
    # Why the fully steered schemes' angle of attack is small in this model (docs/vehicle-simulator.md, Table 4),
    # from the contact geometry alone, independent of the paper. A radial wheelset rolls without
    # longitudinal creep when the rolling-radius difference is 2 b0 r0 / R; on R250 that is
    # 2 x 0.75 x 0.43 / 250 = 2.58 mm. S1002/60E1 reaches 1.52 mm on the tread (5.0 mm lateral
    # shift) and then jumps to the flange root (3.7 mm at 5.05 mm), so the rolling line lies in
    # the tread/flange-root jump. There the normal forces' lateral components alone, even on the
    # tread side of the jump (outer contact angle 7.25 deg, inner 0.49 deg, static wheel load
    # Q0 = 53 kN), are Q0 (sin 7.25 - sin 0.49 deg) = 6.2 kN: 89 % of the curving force per
    # wheelset, 43.2 t x 0.65 m/s² / 4 = 7.0 kN, before any lateral creep. The angle of attack
    # then carries only what the spin creep force leaves of the normal components.
    from simplugins.vehicle.contact import contact_table
    from simplugins.vehicle.vehicle_params import GRAVITY, VehicleParams

    tab = contact_table()
    p = VehicleParams()
    needed = 2 * p.b0 * p.r0 / 250.0
    assert needed == pytest.approx(2.58e-3, abs=0.01e-3)
    y = tab.y[tab.y >= 0]
    dr = np.interp(y, tab.y, tab.column("r_L") - tab.column("r_R"))
    delta_o = np.interp(y, tab.y, tab.column("delta_L"))
    delta_i = np.interp(y, tab.y, tab.column("delta_R"))
    reach = int(np.argmax(dr >= needed))  # first lateral shift whose radius difference suffices
    assert 5.0e-3 <= y[reach] <= 5.3e-3
    assert dr[reach - 1] < 0.65 * needed and dr[reach] > 1.4 * needed  # a jump, not a slope
    tread = reach - 1
    q0 = p.static_wheel_load
    normal = q0 * (np.sin(delta_o[tread]) - np.sin(delta_i[tread]))
    share = (p.m_body + 2 * p.m_bogie + 4 * p.m_wheelset) * 0.65 / 4
    assert q0 * 8 / GRAVITY == pytest.approx(43.2e3, rel=1e-3)
    assert normal / share == pytest.approx(0.89, abs=0.03)


def test_steady_state_spread_is_the_standard_deviation_over_the_averaging_stretch():
    # The spread beside each steady value (its standard deviation over the same stretch of the
    # arc), recomputed here from the run's time series: for the leading wheelset the stretch is
    # from 20 m after the arc's start (lead-in 30 m + transition 100 m) to the run's end.
    import dataclasses

    from simplugins.vehicle.vehicle_params import RunParams

    rp = RunParams(curve_circular_m=50.0)
    spec = dataclasses.replace(
        run_spec(load_study(), "A2", None, "curve", irregularity=False), options={"time_series": True}
    )
    res = VehicleSimulator(run_params=rp, workers=1).run(spec)
    ts = res.time_series
    s = np.array(ts["s_m"])
    arc_start = rp.curve_lead_in_m + 100.0
    m = (s >= arc_start + 20.0) & (s <= arc_start + rp.curve_circular_m)
    steady, spread = res.metadata["steady_state"], res.metadata["steady_state_spread"]
    for name, key in (
        ("attack_angle_mrad", "attack_angle_mrad_w1"),
        ("track_shift_force_kN", "track_shift_force_kN_w1"),
        ("wear_number_N", "wear_number_N_w1"),
    ):
        x = np.array(ts[key])[m]
        assert steady[name][0] == pytest.approx(x.mean(), rel=1e-9, abs=1e-12), name
        assert spread[name][0] == pytest.approx(x.std(), rel=1e-9, abs=1e-12), name
    assert set(spread) == set(steady) and all(len(spread[k]) == len(steady[k]) == 4 for k in steady)
    # A2 settles on the arc: its leading wheelset's values vary by under 5 % of their mean there
    for name in steady:
        assert spread[name][0] < 0.05 * abs(steady[name][0]), name
