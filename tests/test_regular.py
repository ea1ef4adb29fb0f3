"""Theorem 2 for regular plants: non-normalized weights, cross terms, the LQG form, auto.

Independent references: scipy's CAREs with the weights and cross terms as given (no
normalization) and the best controller (48) over the whole solution set of (25) evaluated
by transient_cost (tests/references.py); Theorem 1's LMI (tests marked lmi); random
admissible controllers; python-control's lqr/lqe for the LQG form; and, for normalized
plants, the pre-regular implementation of commit 44a9eda bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import (
    PATTERN_KINDS,
    design_or_reject,
    random_lam,
    random_plant,
    random_regular_plant,
    riccati_conditioned,
    well_conditioned,
)
from patterngen.systems import cart_pendulum as cp
from reference_theorem2_v0 import design_riccati as design_v0
from references import best_48, cost_48, scipy_gains

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
problems = st.tuples(
    st.integers(0, 2**31 - 1),
    st.integers(2, 5),
    st.integers(1, 2),
    st.integers(1, 2),
    st.sampled_from(PATTERN_KINDS),
    st.booleans(),
)


def floor(res):
    """Absolute tolerance floor: only where γ* = 0 is possible (r ≥ n, Λ absorbs all modes)."""
    return 1e-7 * res.details["cost_h2"] if res.pattern.r >= res.plant.n else 0.0


def regular_problem(seed, n, nu, ny, kind, share):
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    plant = random_regular_plant(rng, n, nu, ny, share=Lam if share else None)
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return plant, pattern, X, U


def test_the_generator_breaks_assumption_3():
    plant, *_ = regular_problem(1, 4, 2, 2, "oscillation", True)
    assert not plant.assumptions().holds("3(iii)") and not plant.assumptions().holds("3(iv)")
    assert np.linalg.norm(plant.D1.T @ plant.D1 - np.eye(2)) > 0.1
    assert np.linalg.norm(plant.D2 @ plant.D2.T - np.eye(2)) > 0.1
    assert np.linalg.norm(plant.D1.T @ plant.C1) > 0.1
    assert np.linalg.norm(plant.B1 @ plant.D2.T) > 0.1


@SETTINGS
@given(problems)
@example((75439, 4, 2, 2, "mixture", True))
def test_regular_design_is_the_best_controller_48_and_verified(params):
    plant, pattern, X, U = regular_problem(*params)
    assume(riccati_conditioned(plant))
    res = design_or_reject(plant, pattern, X=X, U=U)
    assume(well_conditioned(res))
    assert res.method == "riccati"
    for key in ("riccati_P", "riccati_Q", "regulator", "dual_regulator"):
        assert res.residuals[key] <= 1e-9, (key, res.residuals[key])
    # the gains are scipy's cross-term gains in the user's signals (no normalization there)
    K, F = scipy_gains(plant)
    assert np.allclose(res.K, K, rtol=1e-7, atol=1e-7 * np.abs(K).max())
    assert np.allclose(res.F, F, rtol=1e-7, atol=1e-7 * np.abs(F).max())
    # the returned controller, evaluated independently
    tc = pg.transient_cost(plant, pattern, res.controller, X=X)
    assert tc.admissible, tc.reason
    assert tc.cost == pytest.approx(res.cost, rel=1e-7, abs=floor(res))
    # both expressions of ϱ, in the user's signals
    primal, dual = pg.varrho(plant, res.X, res.U, res.Y, res.V, res.P, res.Q)
    assert primal == pytest.approx(res.cost, rel=1e-8, abs=floor(res))
    assert dual == pytest.approx(primal, rel=1e-7, abs=floor(res))
    # the best (48) over the whole solution set of (25), found without the library's algebra
    ref, _, _ = best_48(plant, pattern, X, U)
    assert ref == pytest.approx(res.cost, rel=1e-6, abs=floor(res))
    # ρ_o = W w_o (31) agrees with the evaluator's steady-state map
    assert np.allclose(tc.W, res.W, atol=1e-7 * (1 + np.abs(res.W).max()))


@SETTINGS
@given(problems, st.integers(0, 2**31 - 1))
def test_feasible_perturbations_never_lower_the_cost(params, pseed):
    plant, pattern, X, U = regular_problem(*params)
    assume(riccati_conditioned(plant))
    res = design_or_reject(plant, pattern, X=X, U=U)
    assume(well_conditioned(res))
    dual_set = pg.solve_dual_regulator(plant, pattern)
    rng = np.random.default_rng(pseed)
    K, F = scipy_gains(plant)
    for scale in (1e-3, 1e-1, 1.0):
        c = rng.standard_normal(dual_set.dimension) * scale * (1 + np.abs(res.Y).max())
        Yp = res.Y + np.tensordot(c, dual_set.Y_basis, 1)
        Vp = res.V + np.tensordot(c, dual_set.V_basis, 1)
        primal, dual = pg.varrho(plant, res.X, res.U, Yp, Vp, res.P, res.Q)
        assert primal >= res.cost * (1 - 1e-9) - floor(res)
        assert dual == pytest.approx(primal, rel=1e-7, abs=floor(res))
        # and the controller (48) at the perturbed point costs what ϱ says (Appendix D)
        tc = cost_48(plant, pattern, X, U, K, F, Yp, Vp, report=True)
        rb = tc.admissibility.rounding_bound  # what the evaluator itself can resolve
        assert tc.cost == pytest.approx(primal, rel=max(1e-6, 10 * rb), abs=floor(res))


@pytest.mark.parametrize("axis", ["u", "y"])
def test_rescaling_the_signals_does_not_change_the_design(axis):
    """u = M v or y' = N y is the same problem: same cost, the controller maps exactly."""
    plant, pattern, X, U = regular_problem(7, 4, 2, 2, "mixture", True)
    res = pg.design(plant, pattern, X=X, U=U)
    rng = np.random.default_rng(3)
    M = np.eye(2) + 0.7 * rng.standard_normal((2, 2))
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    if axis == "u":  # u = M v
        kw.update(B2=plant.B2 @ M, D1=plant.D1 @ M)
        other = pg.design(pg.GeneralizedPlant(**kw), pattern, X=X, U=np.linalg.solve(M, U))
        assert np.allclose(M @ other.K, res.K, rtol=1e-8, atol=1e-8 * np.abs(res.K).max())
    else:  # y' = M y
        kw.update(C2=M @ plant.C2, D2=M @ plant.D2)
        other = pg.design(pg.GeneralizedPlant(**kw), pattern, X=X, U=U)
        assert np.allclose(other.F @ M, res.F, rtol=1e-8, atol=1e-8 * np.abs(res.F).max())
    assert other.cost == pytest.approx(res.cost, rel=1e-9)
    assert np.allclose(other.W, res.W, atol=1e-8 * (1 + np.abs(res.W).max()))


@pytest.mark.parametrize("seed", range(6))
def test_normalized_plants_give_what_they_gave(seed):
    """Assumption 3 holds: the route is the pre-regular one (commit 44a9eda) — the Riccati
    solutions and gains to the bit, the rest to the stated accuracy (the least squares is
    now reduced by QR instead of Gram matrices, theorem2/leastsq.py)."""
    rng = np.random.default_rng(seed)
    kind = PATTERN_KINDS[seed % len(PATTERN_KINDS)]
    Lam = random_lam(rng, kind)
    plant = random_plant(rng, 4, 2, 1, share=Lam if seed % 2 else None)
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    _same_design(plant, pattern, X, U)


@pytest.mark.parametrize("name", list(cp.TABLE_I))
def test_section_v_gives_what_it_gave(name):
    _same_design(cp.linear_plant(), cp.pattern(), *cp.regulator_solution(name))


def _same_design(plant, pattern, X, U):
    new = pg.design(plant, pattern, X=X, U=U)
    old = design_v0(plant, pattern, X=X, U=U)
    for key in ("K", "F", "P", "Q"):  # the same Riccati solves, to the bit
        assert np.array_equal(getattr(new, key), getattr(old, key)), key
    for key in ("riccati_P", "riccati_Q", "regulator"):
        assert new.residuals[key] == old.residuals[key], key
    tol = max(new.accuracy, 1e-10)  # v0's Gram-based least squares: ~1e-10 on these draws
    assert abs(new.cost - old.cost) <= tol * new.cost
    for key in ("W", "Vtilde"):  # the optimal generator gain, where it is unique
        a, b = getattr(new, key), getattr(old, key)
        assert np.allclose(a, b, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(b).max())), key


# ----------------------------------------------------------------------------- LQG form
def lqg_data(seed, n=4, nu=2, ny=2):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, nu))
    C = rng.standard_normal((ny, n))
    G = rng.standard_normal((n, 2))
    Mq = rng.standard_normal((n + nu, n + nu))
    H = (Mq @ Mq.T + (Mq @ Mq.T).T) / 2  # [[Q, N], [Nᵀ, R]] ≻ 0, exactly symmetric
    Mw = rng.standard_normal((2 + ny, 2 + ny))
    W = (Mw @ Mw.T + (Mw @ Mw.T).T) / 2  # [[QN, NN], [NNᵀ, RN]] ≻ 0
    return dict(
        A=A,
        B=B,
        C=C,
        Q=H[:n, :n],
        N=H[:n, n:],
        R=H[n:, n:],
        G=G,
        QN=W[:2, :2],
        NN=W[:2, 2:],
        RN=W[2:, 2:],
    )


@pytest.mark.parametrize("seed", range(4))
def test_lqg_form_matches_python_control_and_another_factorization(seed):
    import control

    d = lqg_data(seed)
    plant = pg.GeneralizedPlant.from_lqg(**d)
    n = plant.n
    # the weights are what was asked for
    C1D1 = np.hstack([plant.C1, plant.D1])
    H = np.block([[d["Q"], d["N"]], [d["N"].T, d["R"]]])
    assert np.allclose(C1D1.T @ C1D1, H, atol=1e-12 * np.abs(H).max())
    # another exact factor of the same weights (rotated, with an extra zero row)
    rng = np.random.default_rng(100 + seed)
    O1, _ = np.linalg.qr(rng.standard_normal((C1D1.shape[0] + 1, C1D1.shape[0] + 1)))
    L = O1 @ np.vstack([C1D1, np.zeros((1, C1D1.shape[1]))])
    B1D2 = np.vstack([plant.B1, plant.D2])
    O2, _ = np.linalg.qr(rng.standard_normal((B1D2.shape[1], B1D2.shape[1])))
    M = B1D2 @ O2
    other = pg.GeneralizedPlant(
        A=d["A"], B1=M[:n], B2=d["B"], C1=L[:, :n], D1=L[:, n:], C2=d["C"], D2=M[n:]
    )
    Lam = np.array([[0.0, 1.3], [-1.3, 0.0]])
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(np.random.default_rng(seed).standard_normal(sol.dimension))
    a = pg.design(plant, pattern, X=X, U=U)
    b = pg.design(other, pattern, X=X, U=U)
    assert a.cost == pytest.approx(b.cost, rel=1e-9)
    # python-control's lqr (u = −Kx) gives 𝒦 = −K; its lqe (x̂' = … + L(y − Cx̂)) gives
    # 𝓕 = −L, but it does not implement NN: there the standard L = (𝒬Cᵀ + G NN)RN⁻¹
    K, _, _ = control.lqr(d["A"], d["B"], d["Q"], d["R"], d["N"])
    assert np.allclose(a.K, -K, rtol=1e-7, atol=1e-9 * np.abs(K).max())
    GQG = d["G"] @ d["QN"] @ d["G"].T  # (lqe forms G QN Gᵀ itself and then finds it
    GQG = (GQG + GQG.T) / 2  # not exactly symmetric, so we hand it over symmetrized)
    Lk, _, _ = control.lqe(d["A"], np.eye(n), d["C"], GQG, d["RN"])
    no_nn = pg.design(pg.GeneralizedPlant.from_lqg(**{**d, "NN": None}), pattern, X=X, U=U)
    assert np.allclose(no_nn.F, -Lk, rtol=1e-7, atol=1e-9 * np.abs(Lk).max())
    Lnn = (a.Q @ d["C"].T + d["G"] @ d["NN"]) @ np.linalg.inv(d["RN"])
    assert np.allclose(a.F, -Lnn, rtol=1e-7, atol=1e-9 * np.abs(Lnn).max())
    assert pg.transient_cost(plant, pattern, a.controller, X=X).cost == pytest.approx(
        a.cost, rel=1e-7
    )


def test_lqg_form_errors_name_the_weight():
    d = lqg_data(0)
    with pytest.raises(pg.AssumptionError, match=r"weight Q should be symmetric"):
        pg.GeneralizedPlant.from_lqg(**{**d, "Q": d["Q"] + np.triu(np.ones((4, 4)), 1), "N": None})
    with pytest.raises(pg.AssumptionError, match=r"positive semidefinite"):
        pg.GeneralizedPlant.from_lqg(**{**d, "RN": -np.eye(2), "NN": None})
    with pytest.raises(pg.DimensionError, match=r"matrix R has 1 rows, expected 2"):
        pg.GeneralizedPlant.from_lqg(**{**d, "R": [[1.0]]})
    plant = pg.GeneralizedPlant.from_lqg(**{**d, "R": np.zeros((2, 2)), "N": None})
    with pytest.raises(pg.errors.RankDeficiencyError, match=r"D1 has rank 0"):
        pg.design(
            plant,
            pg.TargetPattern([[0.0]]),
            X=np.zeros((4, 1)),
            U=np.zeros((2, 1)),
            method="riccati",
        )


# ---------------------------------------------------------------------------- auto route
def test_auto_picks_riccati_for_regular_and_names_singular_plants(monkeypatch):
    plant, pattern, X, U = regular_problem(3, 3, 1, 1, "oscillation", False)
    assert pg.design(plant, pattern, X=X, U=U).method == "riccati"
    kw = {k: getattr(plant, k) for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    singular = pg.GeneralizedPlant(**{**kw, "D2": np.zeros_like(plant.D2)})
    import importlib

    routes = importlib.import_module("patterngen.design")  # the package, not pg.design
    monkeypatch.setattr(routes, "AUTO_LMI_MAX_N", 2)  # n = 3 is then too large
    with pytest.raises(pg.errors.RankDeficiencyError, match=r"D2 has rank 0.*exceeds"):
        pg.design(singular, pattern, X=X, U=U)
    with pytest.raises(ValueError, match=r"do not apply to the 'riccati' route"):
        pg.design(plant, pattern, X=X, U=U, gap_rtol=1e-3)


@pytest.mark.lmi
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1), st.integers(2, 4), st.sampled_from(PATTERN_KINDS))
def test_regular_riccati_equals_the_lmi(seed, n, kind):
    """Theorem 1 (no (48) structure assumed) reaches the same optimum, to 1e-6."""
    pytest.importorskip("cvxpy")
    plant, pattern, X, U = regular_problem(seed, n, 1, 1, kind, False)
    assume(pattern.r < n and riccati_conditioned(plant, 1e5))
    ric = design_or_reject(plant, pattern, X=X, U=U)
    assume(well_conditioned(ric, 0.05))
    try:
        lmi = pg.design(plant, pattern, X=X, U=U, method="lmi")
    except (pg.VerificationError, pg.errors.SolverError):
        assume(False)  # the LMI route's own boundary failures are its tests' business
    assert lmi.cost == pytest.approx(ric.cost, rel=1e-6)


# ------------------------------------------------------------------------------- the CLI
def _spec_file(tmp_path, obj, name="spec.json"):
    import json

    path = tmp_path / name
    path.write_text(json.dumps(obj))
    return str(path)


def test_cli_lqg_spec_and_the_generalized_spec_agree(tmp_path, capsys):
    import json

    from patterngen.cli import main

    d = {k: (None if v is None else np.asarray(v).tolist()) for k, v in lqg_data(2).items()}
    lqg = {**d, "Lam": [[0.0]], "Cp": [[1.0, 0.0, 0.0, 0.0]], "Pi": [[1.0]]}
    assert main(["design", _spec_file(tmp_path, lqg), "--json"]) == 0
    a = json.loads(capsys.readouterr().out)
    plant = pg.GeneralizedPlant.from_lqg(**lqg_data(2))
    gen = {k: getattr(plant, k).tolist() for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    gen.update(Lam=[[0.0]], Cp=lqg["Cp"], Pi=[[1.0]])
    assert main(["design", _spec_file(tmp_path, gen, "g.json"), "--json"]) == 0
    b = json.loads(capsys.readouterr().out)
    assert a["method"] == b["method"] == "riccati"
    assert a["cost"] == pytest.approx(b["cost"], rel=1e-12)
    ctrl = {k: a["controller"][k] for k in "ABCD"}
    pattern = pg.TargetPattern([[0.0]], [[1.0]])
    assert pg.transient_cost(plant, pattern, ctrl).cost == pytest.approx(a["cost"], rel=1e-7)


@pytest.mark.parametrize(
    ("change", "args", "match"),
    [
        ({"B1": [[1.0]]}, [], r"mixes generalized-plant keys \['B1'\] with LQG keys"),
        ({"RN": [[0.0, 0.0], [0.0, 0.0]], "NN": None}, ["--method", "riccati"], r"D2 has rank 0"),
        ({"Q": [[1.0]]}, [], r"matrix Q has 1 rows, expected 4"),
        ({"R": "x"}, [], r"matrix R could not be read"),
    ],
)
def test_cli_lqg_spec_errors_are_one_line(tmp_path, capsys, change, args, match):
    import re

    from patterngen.cli import main

    d = {k: (None if v is None else np.asarray(v).tolist()) for k, v in lqg_data(2).items()}
    spec = {**d, "Lam": [[0.0]], "X": [[0.0]] * 4, "U": [[0.0]] * 2, **change}
    spec = {k: v for k, v in spec.items() if v is not None}
    code = main(["design", _spec_file(tmp_path, spec), *args])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1 and err.startswith("error: ")
    assert re.search(match, err), err


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1), st.integers(2, 6), st.integers(1, 3), st.integers(1, 3))
def test_zero_xu_equals_slicot_sb10hd_with_cross_terms(seed, n, nu, ny):
    """(X, U) = (0, 0) is the standard H2 problem: SLICOT SB10HD (which takes general D12,
    D21 of full rank and the cross terms itself) is an independent reference."""
    ctrlsys = pytest.importorskip("ctrlsys")
    import scipy.linalg as sla

    rng = np.random.default_rng(seed)
    plant = random_regular_plant(rng, n, nu, ny)
    assume(riccati_conditioned(plant, 1e6))
    P = plant.to_statespace()
    f = np.asfortranarray
    ak, bk, ck, dk, _, info = ctrlsys.sb10hd(
        n, P.B.shape[1], P.C.shape[0], nu, ny, f(P.A), f(P.B), f(P.C), f(P.D), 0.0
    )
    assume(info == 0)
    cl = pg.closed_loop(plant, (ak, bk, ck, dk))
    assert np.max(np.linalg.eigvals(cl.A).real) < 0  # SB10HD's controller stabilizes
    W = sla.solve_continuous_lyapunov(cl.A, -cl.B @ cl.B.T)
    reference = float(np.trace(cl.C @ W @ cl.C.T))
    pattern = pg.TargetPattern([[0.0]])
    res = pg.design(plant, pattern, X=np.zeros((n, 1)), U=np.zeros((nu, 1)))
    assert res.cost == pytest.approx(reference, rel=1e-7)
