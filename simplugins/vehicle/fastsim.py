"""Kalker's FASTSIM for the vehicle's contacts: evaluated directly on a grid per contact, or
tabulated once over the contact's four dimensionless parameters and interpolated.

The tabulation. In the simplified theory with parabolic pressure, a contact's creep forces over
``mu N`` depend on four numbers only (scale x by ``a``, y by ``b`` and the traction by
``mu p0``): the linear theory's longitudinal and lateral forces over ``mu N`` (``tx``, ``ty``),
the spin's share of the lateral one (``om``, so that ``ty`` is the lateral creepage's part
minus ``om``), and the semi-axis ratio ``a/b``. :func:`build_table` evaluates
:func:`.kernel.fastsim_forces` on a grid of those four and stores the *difference* to the linear theory
saturated after Shen–Hedrick–Elkins (:func:`.kernel.she_factor`), which the kernel computes anyway:
that difference is zero at small creepage and at full sliding, and smoother than the forces.
It is stored divided by :func:`.kernel._difference_scale` (so that small creepage keeps the linear
theory's slope) and :func:`.kernel.tabulated_delta` interpolates it multilinearly. The creep axes are mapped by
``z = x / (1 + |x|)`` (uniform in ``z``, so the grid is dense where the contact saturates and
reaches full sliding at ``|x| = 49``, beyond which the edge value is held); ``a/b`` is uniform
in its logarithm over [0.15, 30] (the S1002/60E1 table's ellipses run 0.20–23.6), and the
odd symmetry ``F(-tx, -ty, -om) = -F(tx, ty, om)`` halves the table. Against direct 16 x 16
evaluations at 20 000 random contacts the interpolation error is 0.06 % of ``mu N`` at the
median and 0.7 % at the 99th percentile — below the 16 x 16 grid's own discretisation error
against 64 x 64 (0.35 % and 2.6 %) —, and at small creepage 0.08 % of the force (99th
percentile); ``tests/simplugins/vehicle/test_fastsim.py`` bounds it. Building the table is
about a million FASTSIM evaluations, 4 s once (then loaded from the disk cache in
milliseconds); it holds 8 MB (float32).
The spin moment is not tabulated: it stays the saturated linear one with either FASTSIM.
"""

from __future__ import annotations

import hashlib
import inspect
import math
from functools import lru_cache
from pathlib import Path

import numba
import numpy as np

from .kernel import (
    TABLE_LOG_AB,
    TABLE_NL,
    TABLE_NZ,
    TABLE_SPEC,
    TABLE_ZMAX,
    _difference_scale,
    fastsim_forces,
    she_factor,
)

#: Not cached on disk: these call the kernel's compiled functions, whose changes numba's cache
#: would not see here (they compile in about a second, when a table is built or tested).
_jit = numba.njit(cache=False, fastmath=False, error_model="numpy")


#: 16 / (3 π): the linear theory's longitudinal force over ``mu N`` per unit of FASTSIM's
#: dimensionless creepage ``gx a / (mu p0)`` (``L1 = 8a / (3 G C11)``, ``N = π a b p0 / 2``).
_LINEAR_GAIN = 16.0 / (3.0 * math.pi)


@_jit
def fastsim_normalised(tx, ty, om, a_over_b, n):
    """FASTSIM's forces over ``mu N`` for the linear theory's forces over ``mu N`` ``tx``, ``ty``
    (signed as the forces), the spin's share ``om`` (``ty`` = the lateral creepage's part − ``om``)
    and the semi-axis ratio ``a_over_b``, on an ``n`` x ``n`` grid: :func:`fastsim_forces` of a
    contact with ``a`` = 1 m, ``p0`` = 1 Pa, ``mu`` = ``G`` = ``C_ij`` = 1."""
    a = 1.0
    b = 1.0 / a_over_b
    N = math.pi * a * b / 2.0
    L1 = 8.0 * a / 3.0
    L3 = math.pi * a * math.sqrt(a / b) / 4.0
    gx = -tx / _LINEAR_GAIN
    gy = -(ty + om) / _LINEAR_GAIN
    gs = 2.0 * om
    fx, fy = fastsim_forces(gx * L1, gy * L1, gs * L3, a, b, N, 1.0, 1.0, 1.0, 1.0, 1.0, n)
    return fx / N, fy / N


@_jit
def she_normalised(tx, ty):
    """The linear forces over ``mu N`` saturated after Shen–Hedrick–Elkins."""
    eps = she_factor(math.hypot(tx, ty))
    return tx * eps, ty * eps


@_jit
def _axis(z_index):
    z = TABLE_ZMAX * (2.0 * z_index / (TABLE_NZ - 1) - 1.0)
    return z / (1.0 - abs(z))


@_jit
def build_table(n):
    """FASTSIM on an ``n`` x ``n`` grid minus the saturated linear theory, over ``mu N``, at every
    point of the table's grid: shape (TABLE_NZ, TABLE_NZ, TABLE_NZ // 2 + 1, TABLE_NL, 2), float32."""
    half = TABLE_NZ // 2
    table = np.empty((TABLE_NZ, TABLE_NZ, half + 1, TABLE_NL, 2), dtype=np.float32)
    lo, hi = TABLE_LOG_AB
    for i in range(TABLE_NZ):
        tx = _axis(i)
        for j in range(TABLE_NZ):
            ty = _axis(j)
            for k in range(half + 1):
                om = _axis(half + k)
                hx, hy = she_normalised(tx, ty)
                for m in range(TABLE_NL):
                    ab = math.exp(lo + (hi - lo) * m / (TABLE_NL - 1))
                    fx, fy = fastsim_normalised(tx, ty, om, ab, n)
                    scale = _difference_scale(tx, ty, om)
                    table[i, j, k, m, 0] = (fx - hx) / scale
                    table[i, j, k, m, 1] = (fy - hy) / scale
    return table


def _table_key(n: int) -> str:
    """What a table's values are computed from besides this module's source: the grid, the
    table's layout and the source of the kernel's functions it evaluates (not the whole kernel,
    whose other edits leave the table as it is)."""
    kernel_code = "".join(inspect.getsource(f.py_func) for f in (fastsim_forces, she_factor, _difference_scale))
    return f"{n}; {TABLE_SPEC}; {hashlib.sha256(kernel_code.encode()).hexdigest()}"


@lru_cache(maxsize=4)
def fastsim_table(n: int) -> np.ndarray:
    """:func:`build_table` of an ``n`` x ``n`` grid: built once (seconds) and then loaded from the
    disk cache of :mod:`.table_cache`, keyed on :func:`_table_key` and this module's source."""
    from .table_cache import cached_arrays

    arrays = cached_arrays(
        "fastsim-table", _table_key(n), [Path(__file__)], lambda: {"table": build_table(np.int64(n))}
    )
    table = arrays["table"]
    expected = stand_in_table(n)
    if table.shape != expected.shape or table.dtype != expected.dtype:
        # the compiled lookup does not check its indices: a cache file of another shape is rebuilt
        table = build_table(np.int64(n))
    return table


def fastsim_table_is_cached(n: int) -> bool:
    """Whether :func:`fastsim_table` of ``n`` will load from the disk cache."""
    from .table_cache import is_cached

    return is_cached("fastsim-table", _table_key(n), [Path(__file__)])


def stand_in_table(n: int) -> np.ndarray:
    """A table of :func:`fastsim_table`'s shape and type with no difference in it (zeros):
    enough for numba to compile the kernel for a run's argument types, at no cost."""
    return np.zeros((TABLE_NZ, TABLE_NZ, TABLE_NZ // 2 + 1, TABLE_NL, 2), dtype=np.float32)
