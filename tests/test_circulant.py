"""Rings of identical agents through the block DFT: the transform, the data, the route.

References, all independent of the transform: the dense matrices (the DFT convention),
the dense Theorem 2 route ``pg.design(ring.dense(), wave)`` (cost, the minimum-norm
(X, U) with its tie-break, (Y, V), Ṽ, W, the controller's matrices), and
``pg.transient_cost`` of the dense plant with the returned controller.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings

import patterngen as pg
from circulant_problems import random_ring, ring_contract, ring_problem, rings
from conftest import design_contract
from patterngen.circulant import NotCirculantError, dft, mass_spring_ring
from patterngen.circulant.result import CONTROLLER_MAX_N

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
#: Agreement with the dense route required (the issue's 1e-9), on draws whose own
#: accuracy statements are well below it.
MATCH = 1e-9


def rel(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


# -- the transform ----------------------------------------------------------------------
@pytest.mark.parametrize("N", [1, 2, 3, 4, 7, 8])
def test_symbols_block_diagonalize_the_dense_matrix(N):
    """T M Tᴴ = blockdiag(M̂(k)), M̂(k) = Σ_o M_o ω^{ko}, T = F ⊗ I, F_ki = ω^{−ki}/√N."""
    rng = np.random.default_rng(N)
    offsets = [o for o in (0, 1, -1, 2, -3) if -N < o < N]
    blocks = {o: rng.standard_normal((2, 3)) for o in offsets}  # aliasing offsets add up
    M = dft.dense_block_circulant(blocks, N)
    Tl, Tr = dft.dft_matrix(N, 2), dft.dft_matrix(N, 3)
    D = Tl @ M @ Tr.conj().T
    hat = dft.symbol(blocks, N, np.arange(N))
    want = np.zeros_like(D)
    for k in range(N):
        want[2 * k : 2 * k + 2, 3 * k : 3 * k + 3] = hat[k]
    assert np.abs(D - want).max() <= 1e-13 * max(1.0, np.abs(M).max()) * N
    # representatives and their conjugates
    assert np.allclose(dft.expand(dft.symbol(blocks, N), N), hat, atol=1e-13)
    # the offsets back from the symbols (the aliasing offsets folded)
    folded = np.zeros((N, 2, 3))
    for o, B in blocks.items():
        folded[o % N] += B
    assert np.allclose(dft.offsets_of(dft.symbol(blocks, N), N), folded, atol=1e-13)


@pytest.mark.parametrize("N", [1, 2, 5, 6])
def test_column_and_row_transforms(N):
    """x̂ = T x (column type), ŷ = y Tᴴ (row type); Y X = Σ_k Ŷ_k X̂_k; inverses."""
    rng = np.random.default_rng(10 + N)
    X = rng.standard_normal((N, 3, 2))
    Y = rng.standard_normal((N, 2, 3))
    T = dft.dft_matrix(N, 3)
    Xh_full = T @ X.reshape(N * 3, 2)
    Yh_full = np.transpose(Y, (1, 0, 2)).reshape(2, N * 3) @ T.conj().T
    K = N // 2 + 1
    assert np.allclose(dft.forward(X).reshape(K * 3, 2), Xh_full[: 3 * K], atol=1e-13)
    assert np.allclose(
        np.transpose(dft.forward_rows(Y), (1, 0, 2)).reshape(2, 3 * K), Yh_full[:, : 3 * K]
    )
    assert np.allclose(dft.inverse(dft.forward(X), N), X, atol=1e-13)
    assert np.allclose(dft.inverse_rows(dft.forward_rows(Y), N), Y, atol=1e-13)
    w = dft.conjugate_weights(N)
    YX = np.einsum("k,kij,kjl->il", w, dft.forward_rows(Y), dft.forward(X)).real
    assert np.allclose(YX, np.einsum("nij,njl->il", Y, X), atol=1e-12)


def test_agent_domain_products_match_the_dense_ones():
    rng = np.random.default_rng(3)
    N, blocks = 5, {0: rng.standard_normal((2, 2)), -1: rng.standard_normal((2, 2))}
    M = dft.dense_block_circulant(blocks, N)
    X = rng.standard_normal((N, 2, 3))
    Y = rng.standard_normal((N, 3, 2))
    assert np.allclose(dft.apply_columns(blocks, X).reshape(-1, 3), M @ X.reshape(-1, 3))
    Yd = np.transpose(Y, (1, 0, 2)).reshape(3, -1)
    got = np.transpose(dft.apply_rows(Y, blocks), (1, 0, 2)).reshape(3, -1)
    assert np.allclose(got, Yd @ M)
    assert np.isclose(dft.frobenius(blocks, N), np.linalg.norm(M))


# -- the problem data ---------------------------------------------------------------------
def _scalar_blocks() -> dict:
    """One state per agent, Â = 0.5 unstable at every frequency."""
    return {
        "A": {0: [[0.5]]},
        "B1": {0: [[1.0, 0.0]]},
        "B2": {0: [[1.0]]},
        "C1": {0: [[1.0], [0.0]]},
        "D1": {0: [[0.0], [1.0]]},
        "C2": {0: [[1.0]]},
        "D2": {0: [[0.0, 1.0]]},
        "Cp": {0: [[1.0]]},
    }


def test_dense_plant_and_back():
    ring = random_ring(7, 6, 2, 2, 1, (0, 1, -1, 2))
    dense = ring.dense()
    assert dense.A.shape == (12, 12) and dense.B2.shape == (12, 12) and dense.Cp.shape == (6, 12)
    assert np.array_equal(dense.A[0:2, 2:4], ring.A[1]) and np.array_equal(
        dense.A[2:4, 0:2], ring.A[-1]
    )
    back = pg.CirculantPlant.from_dense(dense, 6)
    assert np.allclose(back.dense().A, dense.A) and np.allclose(back.dense().C1, dense.C1)
    A = dense.A.copy()
    A[4, 5] += 1e-3  # agent 2 differs
    hetero = pg.GeneralizedPlant(A=A, B1=dense.B1, B2=dense.B2, C1=dense.C1, D1=dense.D1,
                                 C2=dense.C2, D2=dense.D2)  # fmt: skip
    with pytest.raises(NotCirculantError, match=r"matrix A is not block-circulant.*dense route"):
        pg.CirculantPlant.from_dense(hetero, 6)
    with pytest.raises(NotCirculantError, match="multiples of N"):
        pg.CirculantPlant.from_dense(dense, 5)


def test_rings_and_their_designs_pickle():
    import pickle

    ring = mass_spring_ring(5)
    back = pickle.loads(pickle.dumps(ring))
    assert np.array_equal(back.dense().A, ring.dense().A)
    res = pg.design(ring, pg.travelling_wave(5, 1.0))
    again = pickle.loads(pickle.dumps(res))
    assert again.cost == res.cost and np.array_equal(again.controller.A, res.controller.A)


def test_travelling_wave_convention():
    """p_i(t) = a sin(ωt − 2πki/N + τ) in pg.oscillation's convention; Π̂ on ±k only."""
    N, omega, k, a = 9, 1.7, 2, 0.8
    wave = pg.travelling_wave(N, omega, wave_number=k, amplitude=a)
    assert np.array_equal(wave.Lam, [[0.0, omega], [-omega, 0.0]])
    t = np.linspace(0.0, 5.0, 11)
    p = wave.trajectory(t, [0.0, 1.0])  # ρ = (0, 1): τ = 0
    i = np.arange(N)
    assert np.allclose(p, a * np.sin(omega * t[:, None] - 2 * np.pi * k * i[None, :] / N))
    spectrum = np.linalg.norm(np.fft.fft(wave.Pi, axis=0), axis=1)
    assert set(np.flatnonzero(spectrum > 1e-12)) == {k, N - k}
    assert np.allclose(pg.travelling_wave(N, omega, wave_number=k + N, amplitude=a).Pi, wave.Pi)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"A": {0.5: [[1.0]]}}, pg.DimensionError, "offset 0.5 is not an integer"),
        ({"A": {True: [[1.0]]}}, pg.DimensionError, "is not an integer"),
        ({"A": {6: [[1.0]]}}, pg.DimensionError, "offset 6 is outside the ring of N = 6"),
        ({"A": {}}, pg.DimensionError, "matrix A has no blocks"),
        ({"A": {0: [[np.nan]]}}, pg.NonFiniteError, "matrix A has a non-finite entry"),
        ({"A": {0: [[1.0, 0.0]]}}, pg.DimensionError, "matrix A: the block at offset 0 has 2 col"),
        (
            {"B2": {0: [[1.0]], 1: [[1.0, 2.0]]}},
            pg.DimensionError,
            "matrix B2: the block at offset 1",
        ),
        ({"D1": {0: [[0.0]]}}, pg.DimensionError, "matrix D1: the block at offset 0 has 1 rows"),
        ({"Cp": None, "Dp": {0: [[0.0]]}}, pg.DimensionError, "Dp was given without Cp"),
        ({"C2": {0: [[]]}}, pg.DimensionError, "non-empty 2-D array"),
        (
            {"A": {0: [[1.0], [1.0, 2.0]]}},
            pg.DimensionError,
            "matrix A could not be read.*offset 0",
        ),
    ],
)
def test_bad_data_is_refused_naming_the_matrix(kwargs, error, match):
    base = _scalar_blocks()
    base.update(kwargs)
    with pytest.raises(error, match=match):
        pg.CirculantPlant(6, **base)


@pytest.mark.parametrize(
    "bad", [(0, 1.0, 1), (3.0, 1.0, 1), (4, 0.0, 1), (4, np.inf, 1), (4, 1.0, 0.5)]
)
def test_bad_wave_is_refused(bad):
    with pytest.raises(pg.DimensionError):
        pg.travelling_wave(bad[0], bad[1], wave_number=bad[2])


# -- the route against the dense one ------------------------------------------------------
def _dense_or_skip(ring, wave):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", pg.errors.ConditioningWarning)
            return pg.design(ring.dense(), wave)
    except (pg.PatterngenError, pg.errors.ConditioningWarning):
        assume(False)


@SETTINGS
@given(rings)
def test_the_ring_equals_the_dense_route(draw):
    """cost, (X, U) with its tie-break, Y, V, Ṽ, W, Z and the controller, to 1e-9."""
    ring, wave = ring_problem(draw)
    dense = _dense_or_skip(ring, wave)
    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.errors.ConditioningWarning)
        res = pg.design(ring, wave)
    assume(res.accuracy < 1e-11 and dense.accuracy < 1e-11)  # well-conditioned draws
    assert abs(res.cost - dense.cost) <= MATCH * dense.cost
    for name in ("X", "U", "Y", "V", "Vtilde", "W", "Z"):
        assert rel(getattr(res, name), getattr(dense, name)) <= MATCH, name
    assert rel(res.dense_P(), dense.P) <= MATCH and rel(res.dense_Q(), dense.Q) <= MATCH
    assert rel(res.dense_K(), dense.K) <= MATCH and rel(res.dense_F(), dense.F) <= MATCH
    for M in ("A", "B", "C", "D"):
        assert rel(getattr(res.controller, M), getattr(dense.controller, M)) <= MATCH, M
    assert res.controller.state_labels == dense.controller.state_labels
    tc = pg.transient_cost(ring.dense(), wave, res.controller, X=dense.X)
    assert tc.admissible
    bound = res.accuracy + tc.admissibility.rounding_bound
    assert abs(tc.cost - res.cost) <= max(bound, MATCH) * res.cost


@pytest.mark.parametrize(("N", "k"), [(6, 0), (6, 3), (2, 1), (1, 0), (7, 5), (9, -2)])
def test_synchronous_alternating_and_tiny_rings(N, k):
    """Wave number 0 (frequency 0), N/2 (self-conjugate), N = 1, 2, k > N/2 and k < 0."""
    ring = random_ring(N + 17 * k % 5, N, 2, 1, 1, (0, 1, -1))
    wave = pg.travelling_wave(N, 0.9, wave_number=k)
    res = pg.design(ring, wave, verify="full")
    dense = pg.design(ring.dense(), wave)
    assert res.support == (min(k % N, (-k) % N),)
    assert abs(res.cost - dense.cost) <= MATCH * dense.cost
    assert rel(res.X, dense.X) <= MATCH and rel(res.U, dense.U) <= MATCH


def test_mirror_wave_has_the_same_cost_on_a_symmetric_ring():
    ring = mass_spring_ring(10)
    a = pg.design(ring, pg.travelling_wave(10, 1.0, wave_number=2))
    b = pg.design(ring, pg.travelling_wave(10, 1.0, wave_number=-2))
    assert abs(a.cost - b.cost) <= 1e-12 * a.cost


def test_given_xu_and_the_lqg_special_case():
    ring = random_ring(5, 7, 2, 1, 1, (0, 1, -1))
    wave = pg.travelling_wave(7, 1.1, wave_number=2)
    dense = pg.design(ring.dense(), wave)
    res = pg.design(ring, wave, X=dense.X, U=dense.U)
    assert abs(res.cost - dense.cost) <= MATCH * dense.cost and res.support == (2,)
    Lam = pg.TargetPattern(wave.Lam)  # (X, U) = (0, 0): the LQG cost Σ_k ϱ_k(0, 0)
    zero = pg.design(ring, Lam, X=np.zeros_like(dense.X), U=np.zeros_like(dense.U))
    lqg = pg.design(ring.dense(), Lam, X=np.zeros_like(dense.X), U=np.zeros_like(dense.U))
    assert abs(zero.cost - lqg.cost) <= MATCH * lqg.cost
    assert abs(zero.cost - zero.details["cost_h2"]) <= 1e-12 * zero.cost
    with pytest.raises(pg.RegulatorEquationError, match="2\\(i\\)"):
        pg.design(ring, wave, X=dense.X + 0.1, U=dense.U)


# -- assumptions and refusals, per spatial frequency ---------------------------------------
def _scalar_ring(**kw):
    base = _scalar_blocks()
    base.update(kw)
    return pg.CirculantPlant(8, **base)


@pytest.mark.filterwarnings("ignore::patterngen.errors.RiccatiFallbackWarning")
def test_unstabilizable_frequency_is_named():
    """B̂2(k) = 1 + ω^k vanishes at k = 4, where Â = 0.5 is unstable."""
    ring = _scalar_ring(B2={0: [[1.0]], 1: [[1.0]]})
    with pytest.raises(pg.StabilizabilityError, match="stabilizable at spatial frequency 4") as e:
        pg.design(ring, pg.travelling_wave(8, 1.0))
    assert e.value.frequency == 4 and e.value.assumption == "3(ii)"
    assert e.value.matrix == "(A, B2)" and abs(e.value.mode - 0.5) < 1e-12
    with pytest.raises(pg.StabilizabilityError):  # the dense route agrees
        pg.design(ring.dense(), pg.travelling_wave(8, 1.0))


def test_undetectable_frequency_is_named():
    ring = _scalar_ring(C2={0: [[1.0]], -1: [[-1.0]]})  # Ĉ2(0) = 0
    with pytest.raises(
        pg.DetectabilityError, match=r"\(C2, A\) is not detectable at spatial frequency 0"
    ):
        pg.design(ring, pg.travelling_wave(8, 1.0))


def test_singular_frequency_and_infeasible_frequency_are_named():
    ring = _scalar_ring(D1={0: [[0.0], [1.0]], 1: [[0.0], [1.0]]})  # D̂1(4) = 0
    with pytest.raises(pg.errors.RankDeficiencyError, match="D1 has rank 0 at spatial frequency 4"):
        pg.design(ring, pg.travelling_wave(8, 1.0))
    blind = _scalar_ring(Cp={0: [[1.0]], 1: [[-1.0]]})  # Ĉp(0) = 0: no synchronous pattern
    with pytest.raises(pg.RegulatorInfeasibleError, match="spatial frequency 0"):
        pg.design(blind, pg.travelling_wave(8, 1.0, wave_number=0))


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"method": "lmi"}, ValueError, "not available for a CirculantPlant"),
        ({"xu": "optimal"}, ValueError, "Problem 1"),
        ({"riccati_backend": "scipy"}, ValueError, "do not apply to the circulant route"),
        ({"verify": "none"}, ValueError, "verify"),
    ],
)
def test_unsupported_options_are_refused(kwargs, error, match):
    with pytest.raises(error, match=match):
        pg.design(mass_spring_ring(4), pg.travelling_wave(4, 1.0), **kwargs)


def test_mismatched_pattern_is_refused_before_any_work():
    ring = mass_spring_ring(6)
    with pytest.raises(pg.DimensionError, match="Pi has 5 rows but the ring has n_p"):
        pg.design(ring, pg.travelling_wave(5, 1.0))
    with pytest.raises(pg.TimebaseError):
        pg.design(ring, pg.TargetPattern([[1.0]], [[1.0]] * 6, dt=0.1))
    with pytest.raises(pg.DimensionError, match="needs the pattern's Π"):
        pg.design(ring, pg.TargetPattern([[0.0]]))


@pytest.mark.filterwarnings("ignore:transient_cost:patterngen.errors.ConditioningWarning")
def test_an_ill_posed_pattern_is_never_silently_wrong():
    """Every agent has an undamped mode at ±jω (= eig Λ) outside the pattern output: (9)
    has solutions of minimum ‖U‖ ≈ 0 with ‖X‖ ~ 1e16, and the two routes pick different
    ones (their costs differ by 2 %: γ* depends on (X, U)). Each is refused with evidence
    or returned with a cost that extended precision confirms for its own (X, U) within its
    stated accuracy; the ring's also against the dense route at the ring's (X, U)
    (circulant_problems.ring_contract). The former block-wise bound of the ring, with
    ‖X‖ in it, refused this design for want of a bound below 1."""
    w, N = 1.3, 6
    A0 = np.array([[0, w, 0], [-w, 0, 0], [0, 0, -1.0]])
    A1 = np.zeros((3, 3))
    A1[2, 2] = 0.5
    ring = pg.CirculantPlant(
        N, A={0: A0, 1: A1, -1: A1}, B1={0: np.hstack([np.eye(3), np.zeros((3, 1))])},
        B2={0: [[1.0], [0.5], [1.0]]},
        C1={0: np.vstack([np.eye(3), np.zeros((1, 3))]), 1: np.vstack([0.2 * np.eye(3),
                                                                       np.zeros((1, 3))])},
        D1={0: [[0.0], [0.0], [0.0], [1.0]]}, C2={0: [[1.0, 0.0, 1.0]]},
        D2={0: [[0.0, 0.0, 0.0, 0.3]]}, Cp={0: [[0.0, 0.0, 1.0]]},
    )  # fmt: skip
    wave = pg.travelling_wave(N, w)
    res, outcome = ring_contract(ring, wave)
    if res is None:  # evidence only: a self-check or two evaluations that disagree
        assert "self-check" in str(outcome) or "disagrees" in str(outcome), outcome
    design_contract(ring.dense(), wave)


# -- scale ------------------------------------------------------------------------------
def test_a_ring_that_cannot_fit_is_refused_up_front():
    ring = mass_spring_ring(10**10)  # the blocks are O(1): the ring itself is cheap
    with pytest.raises(pg.DimensionError, match="GiB of memory"):
        pg.design(ring, pg.TargetPattern([[0.0, 1.0], [-1.0, 0.0]]))


def test_a_large_ring_is_verified_without_dense_matrices():
    N = 3000  # n + r = 6002 > CONTROLLER_MAX_N: nothing dense is formed
    ring = mass_spring_ring(N)
    res = pg.design(ring, pg.travelling_wave(N, 1.0, wave_number=3), verify="full")
    assert res.X.shape == (2 * N, 2) and res.Y.shape == (2, 2 * N) and res.support == (3,)
    assert res.accuracy < 1e-10 and res.residuals["cost_independent"] < 1e-10
    assert res.cost > 0 and abs(res.cost - res.details["cost_dual"]) <= 1e-10 * res.cost
    assert ring.n + 2 > CONTROLLER_MAX_N
    with pytest.raises(pg.DimensionError, match="6002 states"):
        res.controller  # noqa: B018
    with pytest.raises(pg.DimensionError, match="DENSE_MAX_N"):
        ring.dense()
    assert res.controller_symbols().K.shape == (N // 2 + 1, 1, 2)
