"""``fmea simulate`` (simplugins.vehicle.cli_simulate): arguments, user errors, JSON and outputs."""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import re

import pytest

from fmea.errors import FmeaInputError
from simplugins.vehicle import cli_simulate


def _parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="fmea")
    sub = parser.add_subparsers(dest="command")
    cli_simulate.register(sub)
    return parser.parse_args(["simulate", *argv])


def test_register_and_defaults():
    args = _parse("--scheme", "A1", "--condition", "curve")
    assert args.func is cli_simulate.cmd_simulate
    assert args.failure is None and args.seed == 0 and not args.no_irregularity and args.format == "table"


@pytest.mark.parametrize(
    "argv, where",
    [
        (("--scheme", "Z9", "--condition", "curve"), "--scheme"),
        (("--scheme", "A1", "--condition", "moon"), "--condition"),
        (("--scheme", "A1", "--condition", "curve", "--failure", "jam"), "--failure"),
        (("--scheme", "passive", "--condition", "curve", "--failure", "inverse-all"), "--failure"),
    ],
)
def test_user_errors_name_the_option(argv, where):
    with pytest.raises(FmeaInputError) as exc:
        cli_simulate.build_spec(_parse(*argv))
    assert exc.value.location == where


@pytest.mark.parametrize("seed", ["-1", "4294967296", "1e3", "x"])
def test_a_seed_outside_numpys_range_is_a_one_line_error(seed):
    """numpy seeds are 0 to 2**32 - 1 (numpy.random.SeedSequence); -1 was a ValueError traceback."""
    with pytest.raises(FmeaInputError) as exc:
        _parse("--scheme", "A1", "--condition", "curve", "--seed", seed)
    assert exc.value.location == "--seed"


def test_spec_from_ids():
    spec = cli_simulate.build_spec(
        _parse(
            "--scheme", "B2", "--failure", "max-force-one", "--condition", "tangent", "--seed", "3", "--no-irregularity"
        )
    )
    assert (spec.scheme, spec.failure, spec.condition, spec.seed, spec.irregularity) == (
        "B2",
        "max-force-one",
        "tangent",
        3,
        False,
    )
    assert spec.failure_data["targets"] == ["w1-left"]


@pytest.mark.slow
def test_json_and_outputs(tmp_path):
    args = _parse(
        "--scheme",
        "A1",
        "--failure",
        "max-force-one",
        "--condition",
        "tangent",
        "--format",
        "json",
        "--out",
        str(tmp_path / "out"),
    )
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert cli_simulate.cmd_simulate(args) == 0
    doc = json.loads(buf.getvalue())
    assert set(doc["indicators"]) == {"attack_angle_mrad", "track_shift_force_kN", "y_over_q", "wear_number_N"}
    assert all(len(v) == 4 for v in doc["indicators"].values())
    with open(tmp_path / "out" / "time_history.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert "attack_angle_mrad_w1" in header and "y_over_q_w1_left" in header
    assert (tmp_path / "out" / "figures.png").stat().st_size > 10_000


def test_simulate_uses_the_studys_vehicle_configuration(study_copy):
    # fmea simulate builds the vehicle as fmea rpn does: from the study's [simulators.vehicle]
    # table (here FASTSIM on a 12 x 12 grid); without a table, the defaults
    from fmea.model.study import load_study

    assert cli_simulate.vehicle_simulator(load_study()).creep == "fastsim_table"
    path = study_copy / "study.toml"
    path.write_text(
        path.read_text(encoding="utf-8") + '\n[simulators.vehicle]\ncreep = "fastsim"\nfastsim_grid = 12\n',
        encoding="utf-8",
    )
    sim = cli_simulate.vehicle_simulator(load_study(str(study_copy)))
    assert (sim.creep, sim.fastsim_grid) == ("fastsim", 12)
    path.write_text(path.read_text(encoding="utf-8") + "tolerance = 0\n", encoding="utf-8")
    assert cli_simulate.vehicle_simulator(load_study(str(study_copy))).run_params.rtol == 0.0


@pytest.mark.slow
def test_the_table_says_how_the_run_was_integrated():
    args = _parse("--scheme", "A1", "--condition", "tangent")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert cli_simulate.cmd_simulate(args) == 0
    line = [x for x in buf.getvalue().splitlines() if x.startswith("bogie lateral r.m.s.")][0]
    assert re.search(
        r"10\.2 s simulated, \d+ steps of [\d.]+-[\d.]+ ms \(\d+ taken again\), RK4, adaptive step", line
    ), line


def test_simulate_with_a_bad_vehicle_table_is_one_located_line(study_copy):
    from conftest import run_cli

    path = study_copy / "study.toml"
    path.write_text(path.read_text(encoding="utf-8") + '\n[simulators.vehicle]\ncreep = "polach"\n', encoding="utf-8")
    code, out, err = run_cli("simulate", "--study", str(study_copy), "--scheme", "A1", "--condition", "curve")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert "study.toml: simulators.vehicle.creep:" in lines[0] and "expected one of 'she', 'fastsim'" in lines[0]
