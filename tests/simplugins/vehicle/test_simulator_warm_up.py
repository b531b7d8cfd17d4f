"""The simulator's warm-up on a first run: the kernel compiled in a forked process on a stand-in
contact table while this process builds the real one (`VehicleSimulator.warm_up`)."""

from __future__ import annotations

import os

import numba
import numpy as np
import pytest
from short_vehicle import sim, study  # noqa: F401  (module fixtures)

from fmea.severity.plan import run_spec
from simplugins.vehicle import simulator as simulator_module
from simplugins.vehicle import vehicle as vehicle_module


def _kernel_argument_types(model: vehicle_module.VehicleModel) -> dict[str, object]:
    """numba's type of every array and number the model hands the kernel (what it compiles for)."""
    return {
        name: numba.typeof(value)
        for name, value in vars(model).items()
        if isinstance(value, np.ndarray | float | int) and not isinstance(value, bool)
    }


def test_the_stand_in_table_gives_the_kernel_the_real_tables_types(sim, study, monkeypatch) -> None:  # noqa: F811
    """Compiled for the stand-in's types, the kernel is found in the cache for the real table's:
    every argument's numba type is the same (a different one would compile the kernel again)."""
    spec = run_spec(study, "A1", "max-force-all", "tangent")
    cond = simulator_module._condition(spec)
    cfg, _, _ = sim._configure([spec], cond, n_steps=0)
    dt = sim.run_params.step_for(cond.speed)
    real = sim._model(cfg, dt)
    monkeypatch.setattr(vehicle_module, "contact_lookup", vehicle_module.stand_in_lookup)
    stand_in = sim._model(cfg, dt)
    assert stand_in.lk.values.shape[0] == real.lk.values.shape[0] == len(vehicle_module.ContactLookup.FIELDS)
    assert not stand_in.lk.values.any()  # nothing a run could use
    assert _kernel_argument_types(stand_in) == _kernel_argument_types(real)
    assert (stand_in.lk.r0, stand_in.lk.b0) == (real.lk.r0, real.lk.b0)


def _started(monkeypatch) -> list:
    """Make warm_up believe the table is not cached, on two CPUs; record the processes it starts."""
    started: list = []
    start = simulator_module._start_compiling

    def spy(*args):
        proc = start(*args)
        started.append(proc)
        return proc

    monkeypatch.setattr(simulator_module, "contact_lookup_is_cached", lambda geometry=None: False)
    monkeypatch.setattr(simulator_module, "usable_cpus", lambda: 2)
    monkeypatch.setattr(simulator_module, "_start_compiling", spy)
    return started


def test_a_first_run_compiles_the_kernel_aside_and_then_runs(sim, study, monkeypatch) -> None:  # noqa: F811
    started = _started(monkeypatch)
    spec = run_spec(study, "A1", "max-force-all", "tangent")
    sim.warm_up(spec)
    assert len(started) == 1 and started[0].exitcode == 0  # compiled (or loaded) and left cleanly
    assert np.isfinite(np.asarray(sim.run(spec).indicators["y_over_q"], dtype=float)).all()


def test_the_compile_aside_leaves_cleanly_where_this_process_has_run_the_kernel(sim, study, monkeypatch) -> None:  # noqa: F811
    """The kernel loaded here first (a run), then a compile aside: it compiles for the
    stand-ins' types without running on them (run, it read outside them: a segmentation fault)."""
    spec = run_spec(study, "A1", "max-force-all", "tangent")
    sim.run(spec)
    started = _started(monkeypatch)
    sim.warm_up(spec)
    assert len(started) == 1 and started[0].exitcode == 0


def test_a_compile_aside_that_fails_leaves_the_parent_to_compile(sim, study, monkeypatch) -> None:  # noqa: F811
    started = _started(monkeypatch)
    monkeypatch.setattr(simulator_module, "_compile_kernel", lambda *args: os._exit(3))
    spec = run_spec(study, "A1", "max-force-all", "tangent")
    sim.warm_up(spec)
    assert started[0].exitcode == 3
    assert np.isfinite(np.asarray(sim.run(spec).indicators["y_over_q"], dtype=float)).all()


def test_with_the_table_cached_nothing_is_forked(sim, study, monkeypatch) -> None:  # noqa: F811
    vehicle_module.contact_lookup()  # built or loaded: on disk from here on (where a cache folder is writable)
    if not vehicle_module.contact_lookup_is_cached():
        pytest.skip("no writable cache folder for the contact table")
    monkeypatch.setattr(simulator_module, "_start_compiling", lambda *args: pytest.fail("forked"))
    sim.warm_up(run_spec(study, "A1", None, "tangent"))


_COMPILE_ON_STAND_INS = """
import sys
from fmea.model.study import load_study
from fmea.severity.plan import run_spec
from simplugins.vehicle import fastsim, simulator, vehicle
from simplugins.vehicle.simulator import VehicleSimulator
from simplugins.vehicle.vehicle_params import RunParams

sim = VehicleSimulator(run_params=RunParams(tangent_length_m=60.0, settle_m=10.0, fault_position_m=5.0), workers=1)
spec = run_spec(load_study(), "A1", "max-force-all", "tangent")
cond = simulator._condition(spec)
cfg, _, _ = sim._configure([spec], cond, n_steps=0)
dt = sim.run_params.step_for(cond.speed)
if sys.argv[1] == "aside":
    vehicle.contact_lookup = vehicle.stand_in_lookup
    fastsim.fastsim_table = fastsim.stand_in_table
    vehicle.compile_integrator(sim._model(cfg, dt))
else:
    vehicle.integrate(sim._model(cfg, dt), 0, 1)
    stats = vehicle.kernel.integrate_run.stats
    print(sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))
"""


@pytest.mark.slow
def test_the_kernel_compiled_aside_is_the_one_a_real_run_loads(tmp_path) -> None:
    """Compiled on the stand-in tables without running (an empty numba cache), the kernel is
    loaded from that cache by a run on the real tables in another process: one cache hit, no
    miss (a miss would mean the stand-ins' types differ and the compile aside bought nothing)."""
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    for step in ("aside", "real"):
        done = subprocess.run(
            [sys.executable, "-c", _COMPILE_ON_STAND_INS, step], env=env, capture_output=True, text=True, timeout=600
        )
        assert done.returncode == 0, done.stderr[-2000:]
    hits, misses = map(int, done.stdout.split())
    assert (hits, misses) == (1, 0)
