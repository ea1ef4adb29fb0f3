"""Every kind of bad input raises its specific exception, naming matrix, assumption and mode."""

from __future__ import annotations

import numpy as np
import pytest

import patterngen as pg
from patterngen.examples import double_integrator


def plant_kwargs(**changes):
    base = dict(
        A=[[0.0, 1.0], [0.0, 0.0]],
        B1=[[0.0, 0.0], [1.0, 0.0]],
        B2=[[0.0], [1.0]],
        C1=[[1.0, 0.0], [0.0, 0.0]],
        D1=[[0.0], [1.0]],
        C2=[[1.0, 0.0]],
        D2=[[0.0, 1.0]],
    )
    base.update(changes)
    return base


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        (dict(A=[[0.0, 1.0]]), r"matrix A should be square"),
        (dict(B1=[[0.0, 0.0]]), r"matrix B1 has 1 rows, expected 2"),
        (dict(B2=[[0.0], [1.0], [2.0]]), r"matrix B2 has 3 rows, expected 2"),
        (dict(C1=[[1.0, 0.0, 0.0]]), r"matrix C1 has 3 columns, expected 2"),
        (dict(D1=[[0.0, 1.0]]), r"matrix D1 has 1 rows, expected 2"),
        (dict(C2=[[1.0]]), r"matrix C2 has 1 columns, expected 2"),
        (dict(D2=[[0.0]]), r"matrix D2 has 1 columns, expected 2"),
        (dict(A=[0.0, 1.0]), r"matrix A should be 2-D"),
        (dict(B2=[["a"], [1.0]]), r"matrix B2 could not be read"),
        (dict(Dp=[[0.0]]), r"Dp was given without Cp"),
        (dict(Cp=[[1.0, 0.0]], Dp=[[0.0, 0.0]]), r"matrix Dp has 2 columns, expected 1"),
    ],
)
def test_shape_errors_name_the_matrix(changes, match):
    with pytest.raises(pg.DimensionError, match=match):
        pg.GeneralizedPlant(**plant_kwargs(**changes))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("name", ["A", "B1", "B2", "C1", "D1", "C2", "D2"])
def test_non_finite_entries_are_refused(name, bad):
    kw = plant_kwargs()
    M = np.array(kw[name], dtype=float)
    M[-1, -1] = bad
    kw[name] = M
    with pytest.raises(pg.NonFiniteError, match=rf"matrix {name} has a non-finite entry"):
        pg.GeneralizedPlant(**kw)


def test_assumption_1_names_the_stable_eigenvalue():
    with pytest.raises(pg.PatternAssumptionError, match=r"Assumption 1 fails.*-0\.5") as e:
        pg.TargetPattern([[0.0, 1.0], [0.0, -0.5]])
    assert e.value.assumption == "1" and e.value.mode == pytest.approx(-0.5)
    with pytest.raises(pg.NonFiniteError, match="Lam"):
        pg.TargetPattern([[np.nan]])
    with pytest.raises(pg.DimensionError, match="Pi has 1 columns, expected 2"):
        pg.TargetPattern(np.zeros((2, 2)), [[1.0]])


def test_unstabilizable_B2_names_the_mode():
    kw = plant_kwargs(
        A=[[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 2.0]],
        B1=[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]],
        B2=[[0.0], [1.0], [0.0]],
        C1=[[1.0, 0.0, 1.0], [0.0, 0.0, 0.0]],
        C2=[[1.0, 0.0, 1.0]],
    )
    plant = pg.GeneralizedPlant(**kw)
    with pytest.raises(pg.StabilizabilityError, match=r"3\(ii\).*\(A, B2\).*λ = 2") as e:
        pg.design(plant, pg.TargetPattern([[0.0]]), X=np.zeros((3, 1)), U=np.zeros((1, 1)))
    assert e.value.assumption == "3(ii)" and e.value.mode == pytest.approx(2.0)
    report = plant.assumptions()
    assert not report.holds("3(ii)") and report.holds("3(iii)")


def test_undetectable_C2_names_the_mode():
    kw = plant_kwargs(C2=[[0.0, 1.0]])  # velocity only: the position mode 0 is unobservable
    plant = pg.GeneralizedPlant(**kw)
    with pytest.raises(pg.DetectabilityError, match=r"2\(ii\).*\(C2, A\).*λ = 0") as e:
        pg.design(plant, pg.TargetPattern([[0.0]]), X=np.zeros((2, 1)), U=np.zeros((1, 1)))
    assert e.value.matrix == "(C2, A)"


def test_orthogonality_is_reported_but_not_required():
    """Assumption 3(iii)-(iv) fail here, but the plants are regular: Theorem 2 designs them."""
    for kw in (plant_kwargs(D1=[[0.5], [1.0]]), plant_kwargs(D2=[[0.0, 2.0]])):
        plant = pg.GeneralizedPlant(**kw)
        assert not plant.assumptions().holds("3(iii)", "3(iv)")
        res = pg.design(plant, pg.TargetPattern([[0.0]]), X=np.zeros((2, 1)), U=np.zeros((1, 1)))
        assert res.method == "riccati"


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(D1=[[0.0], [0.0]]), r"matrix D1 has rank 0, not full column rank 1"),
        (dict(D2=[[0.0, 0.0]]), r"matrix D2 has rank 0, not full row rank 1"),
    ],
)
def test_singular_plants_are_named_by_the_riccati_route(kw, match):
    plant = pg.GeneralizedPlant(**plant_kwargs(**kw))
    with pytest.raises(pg.errors.RankDeficiencyError, match=match) as e:
        pg.design(
            plant,
            pg.TargetPattern([[0.0]]),
            X=np.zeros((2, 1)),
            U=np.zeros((1, 1)),
            method="riccati",
        )
    assert e.value.matrix == kw.popitem()[0] and "method='lmi'" in str(e.value)


def test_assumption_2i_stabilizability_of_B2x():
    """(A, [B2, −X]) can fail only with (A, B2) unstabilizable; the report names 2(i)."""
    plant = pg.GeneralizedPlant(
        A=[[1.0]],
        B1=[[1.0, 0.0]],
        B2=[[0.0]],
        C1=[[1.0], [0.0]],
        D1=[[0.0], [1.0]],
        C2=[[1.0]],
        D2=[[0.0, 1.0]],
    )
    report = plant.assumptions(np.zeros((1, 1)))
    assert not report.holds("2(i)")
    with pytest.raises(pg.StabilizabilityError, match=r"2\(i\).*\[B2, −X\]"):
        report.require("2(i)")


def test_given_XU_violating_9_is_refused():
    plant, pattern, X, U = double_integrator()
    with pytest.raises(pg.RegulatorEquationError, match=r"2\(i\).*regulator equation \(9\)"):
        pg.design(plant, pattern, X=X + np.array([[0.0], [1.0]]), U=U)
    with pytest.raises(pg.DimensionError, match="matrix X has 1 rows, expected 2"):
        pg.design(plant, pattern, X=[[1.0]], U=U)


def test_infeasible_regulator_equation_has_its_own_error():
    """The integrator cannot hold its velocity at a nonzero constant with bounded u."""
    plant, _, _, _ = double_integrator()
    plant = pg.GeneralizedPlant(**plant_kwargs(Cp=[[0.0, 1.0]]))  # p = velocity
    pattern = pg.TargetPattern([[0.0]], [[1.0]])  # velocity → constant ≠ 0: needs u → ∞
    with pytest.raises(pg.RegulatorInfeasibleError, match=r"\(9\) has no solution") as e:
        pg.design(plant, pattern)
    assert e.value.residual > 1e-3


def test_missing_pi_or_cp_is_explained():
    plant, pattern, _, _ = double_integrator()
    with pytest.raises(pg.DimensionError, match="needs the pattern's Π and the plant's Cp"):
        pg.design(plant, pg.TargetPattern(pattern.Lam))
    with pytest.raises(pg.DimensionError, match="give both X and U"):
        pg.design(plant, pattern, X=np.ones((2, 1)))
    with pytest.raises(pg.DimensionError, match=r"plant should be a patterngen\.GeneralizedPlant"):
        pg.design("plant", pattern)
    with pytest.raises(ValueError, match="unknown design method"):
        pg.design(plant, pattern, method="magic")


def test_errors_are_builtin_subclasses():
    assert issubclass(pg.DimensionError, ValueError)
    assert issubclass(pg.AssumptionError, ValueError)
    assert issubclass(pg.RiccatiError, np.linalg.LinAlgError)
    assert issubclass(pg.VerificationError, np.linalg.LinAlgError)


def test_assumption_3i_is_checked_when_the_riccati_equations_fail():
    """An unobservable mode of (C1, A) on the imaginary axis: no stabilizing 𝒫, and the
    error names 3(i) and the mode; an unobservable *unstable* mode off the axis leaves the
    stabilizing solution intact, and the design (verified) goes through."""
    A = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]  # ±j: the oscillator
    kw = dict(
        A=A,
        B1=np.eye(3)[:, [2]] + np.eye(3)[:, [0]],
        B2=[[0.0], [1.0], [1.0]],
        C1=[[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]],  # z does not see the oscillator
        D1=[[0.0], [1.0]],
        C2=[[1.0, 0.0, 1.0]],
        D2=[[1.0]],
    )
    kw["B1"] = np.hstack([kw["B1"], np.zeros((3, 1))])
    kw["D2"] = [[0.0, 1.0]]
    plant = pg.GeneralizedPlant(**kw)
    with pytest.raises(pg.DetectabilityError, match=r"3\(i\)"):
        pg.design(plant, pg.TargetPattern([[0.0]]), X=np.zeros((3, 1)), U=np.zeros((1, 1)))
    kw["A"] = [[0.5, 1.0, 0.0], [-1.0, 0.5, 0.0], [0.0, 0.0, -1.0]]  # unstable, off the axis
    plant = pg.GeneralizedPlant(**kw)
    assert not plant.assumptions().holds("3(i)")
    res = pg.design(
        plant, pg.TargetPattern([[0.0]]), X=np.zeros((3, 1)), U=np.zeros((1, 1)), verify="full"
    )
    assert res.residuals["cost_independent"] <= 1e-9
