"""A scheme whose channel has a technology per position group: the vehicle gives each axle
box the servo of its own technology, and tells the scheme apart from the uniform ones."""

from __future__ import annotations

import pytest

from fmea.model import system as S
from fmea.model.study import load_study
from fmea.severity.plan import run_spec
from simplugins.vehicle.simulator import VehicleSimulator, _condition
from simplugins.vehicle.vehicle_params import servo_params

MIXED = """
[schemes.M1]
layout = "both-sides"
bushing_stiffness_N_per_m = 50e6
channels = [{ role = "active", technology = { bogie = { front = "EHA", rear = "HSA" } } }]
"""


@pytest.fixture
def study(study_copy):
    (study_copy / "schemes.toml").write_text((study_copy / "schemes.toml").read_text() + MIXED)
    return load_study(study_copy)


def test_each_axle_box_gets_its_technologys_servo(study):
    sim = VehicleSimulator(workers=1)
    spec = run_spec(study, "M1", "max-force-one", "curve")
    assert sim.supports(spec) is True
    setup = sim._run_setup(spec, _condition(spec))
    g = S.build_system_graph(study)
    boxes = ("w1-left", "w1-right", "w2-left", "w2-right", "w3-left", "w3-right", "w4-left", "w4-right")
    expected = [("EHA" if g.nodes[S.position_id(b)]["groups"]["bogie"] == "front" else "HSA", 20.0) for b in boxes]
    assert list(setup.servo) == expected
    # the two technologies' servos are different physics (the parameters the kernel gets)
    assert servo_params("EHA", 20.0) != servo_params("HSA", 20.0)


def test_the_mixed_scheme_is_no_uniform_schemes_run(study):
    sim = VehicleSimulator(workers=1)
    keys = {s: sim.equivalence_key(run_spec(study, s, "max-force-one", "curve")) for s in ("A1", "B1", "M1")}
    assert len(set(keys.values())) == 3
