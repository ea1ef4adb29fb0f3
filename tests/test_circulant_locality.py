"""The ring controller's locality: gain decay and truncated controllers priced exactly.

The truncated controllers' cost and admissibility come through the transform
(:func:`patterngen.circulant.evaluate.ring_cost`); the references are the dense
``pg.transient_cost`` and ``pg.check_admissible`` of the same controller, formed densely.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import patterngen as pg
from circulant_problems import random_ring
from patterngen.circulant import mass_spring_ring
from patterngen.circulant.locality import gain_decay, locality, truncate, truncated_controller


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1), st.integers(6, 14), st.integers(1, 2), st.sampled_from((0, 1, 2)))
def test_truncated_cost_and_admissibility_match_the_dense_evaluation(seed, N, m, keep):
    ring = random_ring(seed, N, m, 1, 1, (0, 1, -1))
    wave = pg.travelling_wave(N, 1.2)
    try:
        res = pg.design(ring, wave)
    except pg.PatterngenError:
        assume(False)
    assume(res.accuracy < 1e-10)
    row = locality(res, neighbours=(keep,)).rows[0]
    dense = ring.dense()
    K = truncated_controller(res, keep)
    report = pg.check_admissible(dense, wave, K, X=res.X)
    assert row["admissible"] == report.admissible
    if report.admissible:
        tc = pg.transient_cost(dense, wave, K, X=res.X)
        tol = max(1e-9, 10 * tc.admissibility.rounding_bound)
        assert abs(row["cost"] - tc.cost) <= tol * tc.cost
        assert row["cost"] >= res.cost * (1 - 1e-9)  # the optimum is optimal


def test_full_width_truncation_is_the_optimum_and_the_gains_decay():
    N = 24
    res = pg.design(mass_spring_ring(N), pg.travelling_wave(N, 1.0))
    rep = locality(res, neighbours=(0, 1, 3, N // 2))
    assert all(row["admissible"] for row in rep.rows)
    assert abs(rep.rows[-1]["cost"] - res.cost) <= 1e-10 * res.cost
    costs = [row["cost"] for row in rep.rows]
    assert costs[0] > costs[1] > costs[2] >= res.cost * (1 - 1e-12)
    decay = gain_decay(res)
    assert decay.K[0] == 1.0 and decay.rate_K > 0.5 and decay.rate_F > 0.5
    assert decay.K[6] < 1e-3 and decay.F[6] < 1e-3
    g = truncate(res, N // 2)
    assert np.allclose(g.K, res.K_hat, atol=1e-12 * np.abs(res.K_hat).max())
    assert "±m" in rep.table()


def test_a_destabilizing_truncation_is_reported_not_admissible():
    """Unstable agents with strong coupling: decentralized gains (m = 0) cannot stabilize."""
    N = 8
    ring = pg.CirculantPlant(
        N, A={0: [[0.2]], 1: [[2.0]], -1: [[2.0]]}, B1={0: [[1.0, 0.0]]}, B2={0: [[1.0]]},
        C1={0: [[1.0], [0.0]]}, D1={0: [[0.0], [1.0]]}, C2={0: [[1.0]]}, D2={0: [[0.0, 0.1]]},
        Cp={0: [[1.0]]},
    )  # fmt: skip
    wave = pg.travelling_wave(N, 1.0)
    res = pg.design(ring, wave)
    row = locality(res, neighbours=(0,)).rows[0]
    report = pg.check_admissible(ring.dense(), wave, truncated_controller(res, 0))
    assert not row["admissible"] and not report.admissible  # far from the boundary
    assert row["cost"] is None and "spatial frequency 0 is not Hurwitz" in row["reason"]


@pytest.mark.parametrize("N", [7, 8])
def test_truncate_keeps_exactly_the_near_offsets(N):
    res = pg.design(mass_spring_ring(N), pg.travelling_wave(N, 1.0))
    from patterngen.circulant import dft

    blocks = dft.offsets_of(truncate(res, 1).K, N)
    full = res.K_offsets()
    for o in range(N):
        near = o in (0, 1, N - 1)
        assert np.allclose(blocks[o], full[o] if near else 0.0, atol=1e-13)
