"""Careless input to the bundled vehicle simulator: a wrong `[simulators.vehicle]` key or type
is one located line; a running condition it cannot run stops, naming the condition and field,
before anything is simulated or allocated."""

from __future__ import annotations

import re
import time
from dataclasses import replace

import pytest
from conftest import run_cli, run_cli_subprocess

from fmea.errors import SimulationError, StudyError
from fmea.model.study import load_study
from fmea.severity.plan import run_spec
from simplugins.vehicle.simulator import MAX_STEPS, VehicleSimulator, _condition, _run_size
from simplugins.vehicle.vehicle_params import RunParams


def _set_table(study, text: str) -> None:
    path = study / "study.toml"
    path.write_text(path.read_text(encoding="utf-8") + "\n[simulators.vehicle]\n" + text + "\n", encoding="utf-8")


def _set_condition(study, key: str, value: str) -> None:
    path = study / "conditions.toml"
    text = path.read_text(encoding="utf-8")
    head, curve = text.split("[conditions.curve]")
    if re.search(rf"^{key} = ", curve, flags=re.M):
        curve = re.sub(rf"^{key} = .*$", f"{key} = {value}", curve, flags=re.M)
    else:
        curve = curve.rstrip("\n") + f"\n{key} = {value}\n"
    path.write_text(head + "[conditions.curve]" + curve, encoding="utf-8")


@pytest.mark.parametrize(
    "line, field, expected",
    [
        (
            "run_params = 3",
            "simulators.vehicle.run_params",
            "unknown key (expected one of workers, creep, fastsim_grid, tolerance)",
        ),
        ("worker = 2", "simulators.vehicle.worker", "did you mean 'workers'?"),
        ("tolerance = 2", "simulators.vehicle.tolerance", "expected 0 (fixed RK4 steps) or a number between 0 and 1"),
        ('workers = "2"', "simulators.vehicle.workers", "expected an integer 1-256"),
        ("workers = 0", "simulators.vehicle.workers", "expected an integer 1-256"),
        ("workers = true", "simulators.vehicle.workers", "expected an integer 1-256"),
        (
            'creep = "polach"',
            "simulators.vehicle.creep",
            "expected one of 'she', 'fastsim', 'fastsim_table', got 'polach'",
        ),
        ("creep = 1", "simulators.vehicle.creep", "expected one of 'she', 'fastsim', 'fastsim_table', got 1"),
        ('creep = "fastsim"\nfastsim_grid = 1000', "simulators.vehicle.fastsim_grid", "expected an integer 4-200"),
        ("fastsim_grid = 16.5", "simulators.vehicle.fastsim_grid", "expected an integer 4-32"),
        (
            "fastsim_grid = 64",
            "simulators.vehicle.fastsim_grid",
            "expected an integer 4-32 (strips and elements per contact, tabulated)",
        ),
    ],
)
def test_a_bad_simulator_table_is_one_located_line(study_copy, tmp_path, line, field, expected):
    _set_table(study_copy, line)
    code, out, err = run_cli("rpn", str(study_copy), "--severity", "vehicle", "--store", str(tmp_path / "s.sqlite"))
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert f"study.toml: {field}:" in lines[0] and expected in lines[0], lines[0]
    assert not (tmp_path / "s.sqlite").exists()  # nothing was simulated


def test_from_config_accepts_workers_and_the_creep_law_only():
    assert VehicleSimulator.from_config({"workers": 1}, location="t").workers == 1
    with pytest.raises(StudyError) as err:
        VehicleSimulator.from_config({"dt": 0.001}, location="study.toml: simulators.vehicle")
    assert err.value.location == "study.toml: simulators.vehicle.dt"
    sim = VehicleSimulator.from_config({"creep": "fastsim", "fastsim_grid": 12}, location="t")
    assert (sim.creep, sim.fastsim_grid) == ("fastsim", 12)
    assert VehicleSimulator.from_config({}, location="t").creep == "fastsim_table"


@pytest.mark.parametrize("value", [True, "0.05", -0.1, 1.0, float("nan"), float("inf")])
def test_the_integrator_tolerance_is_checked(value):
    with pytest.raises(StudyError) as err:
        VehicleSimulator.from_config({"tolerance": value}, location="study.toml: simulators.vehicle")
    assert err.value.location == "study.toml: simulators.vehicle.tolerance"


def test_a_study_chooses_fixed_steps_or_another_tolerance_and_outputs_say_so():
    default = VehicleSimulator.from_config({}, location="t")
    fixed = VehicleSimulator.from_config({"tolerance": 0}, location="t")
    tight = VehicleSimulator.from_config({"tolerance": 0.01}, location="t")
    assert (fixed.run_params.rtol, tight.run_params.rtol) == (0.0, 0.01)
    assert len({default.fingerprint, fixed.fingerprint, tight.fingerprint}) == 3
    law = "Kalker FASTSIM, 16 x 16 elements per contact, tabulated"
    assert fixed.source_label == f"simulator vehicle {default.version} ({law}; fixed RK4 steps)"
    assert tight.source_label == f"simulator vehicle {default.version} ({law}; step tolerance 0.01)"


def test_the_creep_law_is_part_of_the_results_key_and_outputs_name_it():
    default = VehicleSimulator()
    she = VehicleSimulator(creep="she")
    # the law without FASTSIM has no grid: its grid is not part of the key
    assert VehicleSimulator(creep="she", fastsim_grid=32).fingerprint == she.fingerprint
    fastsim = VehicleSimulator(creep="fastsim")
    assert len({default.fingerprint, she.fingerprint, fastsim.fingerprint}) == 3
    assert VehicleSimulator(creep="fastsim", fastsim_grid=32).fingerprint != fastsim.fingerprint
    assert VehicleSimulator(creep="fastsim_table", fastsim_grid=12).fingerprint != default.fingerprint
    with pytest.raises(SimulationError):
        VehicleSimulator(creep="polach")
    # outputs name the creep law, the default's too: it decides every contact force
    assert default.source_label == (
        f"simulator vehicle {default.version} (Kalker FASTSIM, 16 x 16 elements per contact, tabulated)"
    )
    assert fastsim.source_label == (
        f"simulator vehicle {default.version} (Kalker FASTSIM, 16 x 16 elements per contact)"
    )
    assert she.source_label == f"simulator vehicle {default.version} (Kalker linear, Shen-Hedrick-Elkins saturation)"


@pytest.mark.parametrize(
    "key, value, expected",
    [
        # the study's own bounds refuse these in the loader ...
        ("speed_kmh", "1e-3", "conditions.curve.speed_kmh: expected a number >= 1"),
        ("speed_kmh", "inf", "conditions.curve.speed_kmh: expected a finite number"),
        ("transition_length_m", "1e9", "conditions.curve.transition_length_m: expected a number <= 2000"),
        # ... and the vehicle refuses what the study allows but it cannot run
        ("speed_kmh", "1", "condition curve: speed_kmh: 1 km/h is outside the 10-400 km/h"),
        ("speed_kmh", "600", "condition curve: speed_kmh: 600 km/h is outside the 10-400 km/h"),
    ],
)
def test_a_condition_the_vehicle_cannot_run_stops_within_seconds(study_copy, tmp_path, key, value, expected):
    _set_condition(study_copy, key, value)
    start = time.monotonic()
    proc = run_cli_subprocess(
        "rpn",
        str(study_copy),
        "--severity",
        "vehicle",
        "--store",
        str(tmp_path / "s.sqlite"),
        "--quiet",
        cwd=tmp_path,
        timeout=60,
    )
    took = time.monotonic() - start
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert expected in lines[0], lines[0]
    assert took < 30  # start-up and study loading only: nothing is integrated (a run takes minutes at 1 km/h)


def test_the_step_count_is_bounded_before_allocating():
    """Through the API (no study bounds): a 1e9 m transition or a tiny step is refused by its
    step count, not by a MemoryError after allocating the track grid."""
    study = load_study()
    spec = run_spec(study, "A1", None, "curve")
    long = replace(spec, condition_data={**spec.condition_data, "transition_length_m": 1e9})
    with pytest.raises(SimulationError, match=r"run length: 1e\+09 m at 72\.7 km/h is .* steps .*at most 200,000"):
        VehicleSimulator().run(long)
    with pytest.raises(SimulationError) as err:
        VehicleSimulator().check_campaign([long])
    assert err.value.location == "severity source vehicle: condition curve: run length"
    # the longest curve a study can state (2 km transitions at 30 km/h) is within the bound
    slow = {**spec.condition_data, "transition_length_m": 2000.0, "speed_kmh": 30.0}
    slow_spec = replace(spec, condition_data=slow)
    assert _run_size(_condition(slow_spec), RunParams())[1] <= MAX_STEPS
    fine = RunParams(dt=1e-6)
    with pytest.raises(SimulationError, match="at most 200,000 steps"):
        _run_size(_condition(spec), fine)
