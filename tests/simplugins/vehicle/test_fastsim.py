"""FASTSIM's dimensionless form and its table (simplugins/vehicle/fastsim.py) against direct
FASTSIM evaluations, Kalker's linear theory and the array form of Shen–Hedrick–Elkins."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simplugins.vehicle import creep, kernel
from simplugins.vehicle import fastsim as F

#: The A1 leading wheelset's outer flange-root contact in steady curving (as in test_creep.py).
FLANGE_ROOT = dict(a=7.83e-3, b=1.20e-3, N=51.7e3, mu=0.4, G=8.0e10, C11=9.81, C22=10.71, C23=10.73)
#: A tread contact of about round ellipse (a/b = 0.8).
TREAD = dict(a=5.6e-3, b=7.0e-3, N=55.0e3, mu=0.4, G=8.0e10, C11=4.12, C22=3.67, C23=1.47)


def _linear(c: dict, xi: float, eta: float, phi: float) -> tuple[float, float, float]:
    """Kalker's linear forces over mu N (tx, ty) and the spin's share of ty, with its sign
    reversed (om): Fx = -G a b C11 ξ, Fy = -G a b (C22 η + √(ab) C23 φ)."""
    gab = c["G"] * c["a"] * c["b"]
    mu_n = c["mu"] * c["N"]
    spin = gab * math.sqrt(c["a"] * c["b"]) * c["C23"] * phi
    return -gab * c["C11"] * xi / mu_n, -(gab * c["C22"] * eta + spin) / mu_n, spin / mu_n


def _direct(c: dict, xi: float, eta: float, phi: float, n: int = 16) -> np.ndarray:
    fx, fy = kernel.fastsim_forces(
        xi, eta, phi, c["a"], c["b"], c["N"], c["mu"], c["G"], c["C11"], c["C22"], c["C23"], n
    )
    return np.array([fx, fy]) / (c["mu"] * c["N"])


CASES = [
    (FLANGE_ROOT, -2.18e-3, -5.29e-5, 0.748),  # the fully steered leading wheelset's flange root
    (FLANGE_ROOT, 1e-3, 2e-3, -0.3),
    (TREAD, 1.5e-3, -0.8e-3, 0.1),
    (TREAD, -4e-4, 6e-4, 0.02),
    (TREAD, 2e-2, 0.0, 0.0),  # full sliding
]


@pytest.mark.parametrize("c, xi, eta, phi", CASES)
def test_the_dimensionless_form_is_fastsim_of_the_physical_contact(c, xi, eta, phi) -> None:
    # the reduction to four numbers (module docstring): scaling x by a, y by b and the traction
    # by mu p0 leaves tx, ty, om and a/b; the two computations share only fastsim_forces
    tx, ty, om = _linear(c, xi, eta, phi)
    assert F.fastsim_normalised(tx, ty, om, c["a"] / c["b"], 16) == pytest.approx(_direct(c, xi, eta, phi), abs=1e-12)


def test_she_factor_is_the_array_form_of_shen_hedrick_elkins() -> None:
    for u in (0.0, 0.3, 1.0, 2.5, 2.999, 3.0, 4.0, 40.0):
        array_form = float(creep.shen_hedrick_elkins_factor(u * 1e3, 1e3 / 0.4, mu=0.4))
        assert kernel.she_factor(u) * u == pytest.approx(array_form * u, rel=1e-12, abs=1e-15)


@pytest.fixture(scope="module")
def table() -> np.ndarray:
    return F.fastsim_table(16)


def _tabulated(table: np.ndarray, c: dict, xi: float, eta: float, phi: float) -> np.ndarray:
    tx, ty, om = _linear(c, xi, eta, phi)
    eps = kernel.she_factor(math.hypot(tx, ty))
    dx, dy = kernel.tabulated_delta(table, tx, ty, om, c["a"] / c["b"])
    return np.array([tx * eps + dx, ty * eps + dy])


def test_the_table_is_fastsim_at_small_creepage_and_in_full_sliding(table) -> None:
    # small creepage: Kalker's linear theory (the table's difference is zero there); full
    # sliding: mu N against the slip (hand: FASTSIM's every element saturated)
    for c in (FLANGE_ROOT, TREAD):
        xi, eta, phi = 1e-7, 2e-7, 1e-5
        tx, ty, _ = _linear(c, xi, eta, phi)
        assert _tabulated(table, c, xi, eta, phi) == pytest.approx([tx, ty], rel=5e-3)
        assert _tabulated(table, c, 0.5, 0.0, 0.0) == pytest.approx([-1.0, 0.0], abs=5e-3)
        assert _tabulated(table, c, 0.0, -0.5, 0.0) == pytest.approx([0.0, 1.0], abs=5e-3)


@pytest.mark.parametrize("c, xi, eta, phi", CASES)
def test_the_table_is_odd_in_the_creepages(table, c, xi, eta, phi) -> None:
    # F(-ξ, -η, -φ) = -F(ξ, η, φ): the table holds om >= 0 and reflects the rest
    assert _tabulated(table, c, -xi, -eta, -phi) == pytest.approx(-_tabulated(table, c, xi, eta, phi), abs=1e-7)


def test_the_table_interpolates_fastsim_closer_than_its_own_grid_converges(table) -> None:
    # 3 000 random contacts over the table's range: the interpolation error (against direct
    # 16 x 16 evaluations) is below the 16 x 16 grid's own discretisation error against 64 x 64
    rng = np.random.default_rng(7)
    m = 3000
    tx = rng.standard_t(3, m) * 0.8
    ty = rng.standard_t(3, m) * 0.8
    om = rng.standard_t(3, m) * 0.6
    ab = np.exp(rng.uniform(math.log(0.2), math.log(24.0), m))
    err_table = np.empty(m)
    err_grid = np.empty(m)
    for i in range(m):
        d16 = np.array(F.fastsim_normalised(tx[i], ty[i], om[i], ab[i], 16))
        d64 = np.array(F.fastsim_normalised(tx[i], ty[i], om[i], ab[i], 64))
        eps = kernel.she_factor(math.hypot(tx[i], ty[i]))
        dx, dy = kernel.tabulated_delta(table, tx[i], ty[i], om[i], ab[i])
        err_table[i] = np.hypot(*(d16 - np.array([tx[i] * eps + dx, ty[i] * eps + dy])))
        err_grid[i] = np.hypot(*(d16 - d64))
    assert np.median(err_table) < 0.002 and np.quantile(err_table, 0.99) < 0.012
    assert np.median(err_table) < np.median(err_grid) / 3
    assert np.quantile(err_table, 0.99) < np.quantile(err_grid, 0.99) / 2


def test_the_table_moves_the_flange_root_force_as_fastsim_does(table) -> None:
    # the contact that moves Table 4 (test_creep.py): FASTSIM's lateral force ~25 % above SHE's
    xi, eta, phi = -2.18e-3, -5.29e-5, 0.748
    direct = _direct(FLANGE_ROOT, xi, eta, phi)
    assert _tabulated(table, FLANGE_ROOT, xi, eta, phi) == pytest.approx(direct, abs=0.01)


def test_the_table_is_cached_on_disk_after_it_is_built(table) -> None:
    assert F.fastsim_table_is_cached(16)
    assert table.shape == (kernel.TABLE_NZ, kernel.TABLE_NZ, kernel.TABLE_NZ // 2 + 1, kernel.TABLE_NL, 2)
    assert table.dtype == np.float32


def test_a_cached_table_of_another_shape_is_rebuilt(monkeypatch):
    # the compiled lookup reads the table without index checks: a cache entry whose shape is not
    # the layout's (a damaged or foreign file under the key) must not reach it
    from simplugins.vehicle import table_cache

    monkeypatch.setattr(table_cache, "cached_arrays", lambda *a, **k: {"table": np.zeros((2, 2, 2, 2, 2), np.float32)})
    monkeypatch.setattr(F, "build_table", lambda n: F.stand_in_table(int(n)) + np.float32(1.0))
    table = F.fastsim_table.__wrapped__(16)
    assert table.shape == F.stand_in_table(16).shape and float(table[0, 0, 0, 0, 0]) == 1.0
