"""pg.c2d, the convergence of the sampled design to the continuous optimum, the comparison.

The convergence order is measured, not assumed: the relative gap between the discrete
optimum of the sampled cart–pendulum and Table I's continuous optimum is fitted against T
on a log–log scale.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg as sla

import patterngen as pg
from patterngen.reproduce import sampled_data as sd
from patterngen.systems import cart_pendulum as cp

#: Periods of the convergence fit [s]: the asymptotic range. The fitted order of the
#: oscillating categories (iv)–(vi) grows towards 1 as the range moves down: 0.80 … 0.96 over
#: 20 … 2.5 ms, 0.91 … 0.98 over 10 … 1.25 ms, 0.958 / 0.976 / 0.989 over 5 … 0.625 ms;
#: (i)–(iii) give 2.000 throughout. (Above ~50 ms the gap of (iv)–(vi) changes sign.)
FIT_PERIODS = (0.005, 0.0025, 0.00125, 0.000625)


def test_c2d_is_the_zoh_of_the_plant_and_the_exact_sampled_pattern():
    plant, pattern = cp.linear_plant(), cp.pattern()
    T = 0.05
    pd, patd = pg.c2d(plant, pattern, T)
    ref = control.c2d(control.ss(plant.A, plant.B2, plant.C2, 0), T, method="zoh")
    assert np.allclose(pd.A, ref.A, rtol=1e-12, atol=1e-14)
    assert np.allclose(pd.B2, ref.B, rtol=1e-12, atol=1e-14)
    B1zoh = control.c2d(control.ss(plant.A, plant.B1, plant.C2, 0), T, method="zoh").B
    assert np.allclose(pd.B1, B1zoh / np.sqrt(T))  # noise: w_d = T^{-1/2}∫w
    assert np.allclose(pd.D2, plant.D2 / np.sqrt(T)) and np.array_equal(pd.C1, plant.C1)
    assert pd.dt == T and patd.dt == T and np.allclose(patd.Lam, sla.expm(pattern.Lam * T))
    omega = cp.CartPendulum().omega
    angles = np.angle(patd.eigenvalues())
    assert np.max(np.abs(angles)) / T == pytest.approx(omega, rel=1e-13)  # exact frequency
    raw, _ = pg.c2d(plant, pattern, T, scaling="none")
    assert np.allclose(raw.B1, B1zoh) and np.array_equal(raw.D2, plant.D2)


def test_c2d_refuses_bad_input():
    plant, pattern = cp.linear_plant(), cp.pattern()
    pd, patd = pg.c2d(plant, pattern, 0.1)
    for bad in (0.0, -1.0, float("nan"), "x"):
        with pytest.raises(pg.TimebaseError, match="sampling period"):
            pg.c2d(plant, pattern, bad)
    with pytest.raises(pg.TimebaseError, match="continuous problem"):
        pg.c2d(pd, patd, 0.1)
    with pytest.raises(ValueError, match="scaling"):
        pg.c2d(plant, pattern, 0.1, scaling="other")


@pytest.mark.parametrize("c", ["iv", "v", "vi"])
def test_the_continuous_X_does_not_solve_the_sampled_regulator_equation(c):
    T = 0.05
    pd, patd = pg.c2d(cp.linear_plant(), cp.pattern(), T)
    X, U = cp.regulator_solution(c)
    assert pg.regulator_residual(pd, patd, X, U)["regulator"] > 1e-4
    Xd, Ud = sd.sampled_regulator_solution(c, T)
    assert pg.regulator_residual(pd, patd, Xd, Ud)["regulator"] <= 1e-12
    assert np.allclose(Xd[0], X[0]) and np.allclose(Xd[:, 2:], X[:, 2:])  # θ row, rigid block
    assert np.linalg.norm(Xd - X) <= 0.05 * np.linalg.norm(X)  # → X as T → 0


def test_sampled_design_converges_to_table_I_and_the_order_is_measured():
    """The gap |γ*_d(T) − γ*| / γ* for the six categories of Table I, fitted over
    FIT_PERIODS: order 1 for the oscillating categories (iv)–(vi) (the held input lags the
    sampled oscillation by T/2), order 2 for (i)–(iii) (no persistent input)."""
    plant, pattern = cp.linear_plant(), cp.pattern()
    slopes = {}
    for c in ("i", "ii", "iii", "iv", "v", "vi"):
        X, U = cp.regulator_solution(c)
        gamma = pg.design(plant, pattern, X=X, U=U).cost
        gaps = []
        for T in FIT_PERIODS:
            pd, patd, Xd, Ud = sd.sampled_problem(c, T)
            gaps.append(abs(pg.design(pd, patd, X=Xd, U=Ud).cost - gamma) / gamma)
        slopes[c] = np.polyfit(np.log(FIT_PERIODS), np.log(gaps), 1)[0]
        assert gaps[-1] < 2e-3, (c, gaps)
    for c in ("iv", "v", "vi"):
        assert 0.93 <= slopes[c] <= 1.07, slopes
    for c in ("i", "ii", "iii"):
        assert 1.95 <= slopes[c] <= 2.05, slopes


def test_comparison_discrete_optimum_against_discretized_continuous_controllers():
    cmp = sd.comparison(periods=(0.005, 0.05))
    d, z, t = (cmp.loops[k] for k in sd.CONTROLLERS)
    for lp in d:  # admissible, exact frequency, optimal
        assert lp.admissible and lp.frequency_error < 1e-9 and lp.rate < 1e-8
    for i in range(2):
        for other in (z[i], t[i]):
            assert not other.admissible  # the pattern modes moved off e^{±iωT}
            assert other.frequency_error > 1e-3 and other.rate > 1e-2
            assert other.cost > d[i].cost
    assert abs(d[0].cost - cmp.continuous_cost) < 1e-2 * cmp.continuous_cost
    table = sd.markdown_table(cmp)
    assert table.count("\n") == 3 and "∞ (unstable)" in table
