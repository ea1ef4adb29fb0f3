"""Shared generators of random problems for the property tests.

Hypothesis draws the sizes and a seed; numpy builds the matrices from the seed, so every
failing example is reproducible from the seed that hypothesis prints.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import settings

import patterngen as pg

# `make test` (and CI, and a plain `pytest`) runs a fixed, derandomized set of draws and no
# example database, so it cannot flake and never replays an old draw: a submission lands
# or fails on its code. `make test-explore` (HYPOTHESIS_PROFILE=explore) draws new
# examples every run; a hard draw it finds becomes an explicit @example in the test, with
# the behaviour asserted. Every test module builds its settings on this profile.
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("explore", print_blob=True)
settings.register_profile("dev", parent=settings.get_profile("explore"))  # the old name
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# `make test-perturbed` (PATTERNGEN_PERTURB=<seed>): every random problem the tests draw is
# moved at the rounding level, so that the last bits differ as they do on another CPU, BLAS
# or thread count. All of them come from numpy's default_rng (the generators below, and
# the tests' own draws); in this mode it returns a generator whose continuous draws carry a
# seeded relative perturbation of PERTURB_RTOL·N(0, 1) on each entry (zeros stay zero, so
# structure — a Jordan block, a zero block of B1 — is kept). The jitter stream is seeded
# from the perturbation seed and the draw's own seed, so a run is reproducible and does
# not depend on the order of the tests.
PERTURB_RTOL = 1e-13
PERTURB = os.environ.get("PATTERNGEN_PERTURB", "").strip()


class _Jittered(np.random.Generator):
    """A numpy Generator whose float draws are perturbed by ``PERTURB_RTOL`` relative."""

    _FLOAT_DRAWS = ("standard_normal", "normal", "uniform", "random", "exponential")

    def __init__(self, bit_generator, jitter):
        super().__init__(bit_generator)
        self._jitter = jitter

    def _perturb(self, x):
        a = np.asarray(x, dtype=float)
        out = a * (1.0 + PERTURB_RTOL * self._jitter.standard_normal(a.shape))
        return float(out) if np.ndim(x) == 0 else out

    def __getattribute__(self, name):
        attr = super().__getattribute__(name)
        if name in _Jittered._FLOAT_DRAWS:
            return lambda *args, **kwargs: self._perturb(attr(*args, **kwargs))
        return attr


if PERTURB:
    _default_rng = np.random.default_rng

    def _perturbed_default_rng(seed=None):
        if isinstance(seed, np.random.Generator):
            return seed
        base = _default_rng(seed)
        try:
            own = [abs(int(k)) for k in np.atleast_1d(np.asarray(0 if seed is None else seed))]
        except (TypeError, ValueError):  # a SeedSequence or BitGenerator: its own entropy
            own = [abs(hash(repr(seed))) % 2**63]
        return _Jittered(base.bit_generator, _default_rng([int(PERTURB), *own]))

    np.random.default_rng = _perturbed_default_rng


def pytest_collection_modifyitems(config, items):
    """In the perturbed run, skip the ``fixed_input`` tests: their inputs are fixed, so the
    run would repeat the plain one bit for bit (the fixture below proves they draw nothing)."""
    if not PERTURB:
        return
    fixed = [item for item in items if item.get_closest_marker("fixed_input")]
    if fixed:
        config.hook.pytest_deselected(items=fixed)
        items[:] = [item for item in items if not item.get_closest_marker("fixed_input")]


@pytest.fixture(autouse=True)
def _fixed_input_draws_nothing(request, monkeypatch):
    """A ``fixed_input`` test (or the library code it calls) that asks numpy for a random
    generator fails, so the marker cannot hide a draw from the perturbed run."""
    if request.node.get_closest_marker("fixed_input"):

        def refuse(*args, **kwargs):
            raise AssertionError(
                f"{request.node.nodeid} is marked fixed_input but draws random numbers "
                "(numpy.random.default_rng): remove the marker"
            )

        monkeypatch.setattr(np.random, "default_rng", refuse)


PATTERN_KINDS = ("oscillation", "constant", "jordan", "mixture", "double-oscillation")


def random_orthogonal(rng, k):
    q, r = np.linalg.qr(rng.standard_normal((k, k)))
    return q * np.sign(np.diag(r))


def random_lam(rng, kind):
    """A random Λ of the requested kind (Assumption 1 holds by construction)."""
    w = float(rng.uniform(0.3, 3.0))
    osc = np.array([[0.0, w], [-w, 0.0]])
    if kind == "oscillation":
        return osc
    if kind == "constant":
        return np.zeros((1, 1))
    if kind == "jordan":
        return np.array([[0.0, 1.0], [0.0, 0.0]])
    if kind == "double-oscillation":
        w2 = w * float(rng.uniform(1.3, 2.5))
        return sla.block_diag(osc, [[0.0, w2], [-w2, 0.0]])
    return sla.block_diag(osc, [[0.0, 1.0], [0.0, 0.0]])  # the cart-pendulum's Λ


def random_plant(rng, n, nu, ny, nwp=None, nzp=None, *, share=None, Cp_rows=0):
    """A random plant that satisfies Assumption 3 (generically).

    ``share``: a Λ whose spectrum is planted into A (A = S diag(Λ, A₀) S⁻¹), so that
    spec(A) ∩ spec(Λ) ≠ ∅ as in the cart–pendulum (SPEC-NOTES §3).
    """
    nwp = nwp or max(1, n // 2)
    nzp = nzp or max(1, n // 2)
    A = rng.standard_normal((n, n))
    if share is not None and share.shape[0] <= n:
        k = share.shape[0]
        A0 = rng.standard_normal((n - k, n - k))
        S = rng.standard_normal((n, n)) + 2 * np.eye(n)
        A = S @ sla.block_diag(share, A0) @ np.linalg.inv(S)
    B2 = rng.standard_normal((n, nu))
    C2 = rng.standard_normal((ny, n))
    Ow = random_orthogonal(rng, nwp + ny)
    Oz = random_orthogonal(rng, nzp + nu)
    B1 = np.hstack([rng.standard_normal((n, nwp)), np.zeros((n, ny))]) @ Ow
    D2 = np.hstack([np.zeros((ny, nwp)), np.eye(ny)]) @ Ow
    C1 = Oz @ np.vstack([rng.standard_normal((nzp, n)), np.zeros((nu, n))])
    D1 = Oz @ np.vstack([np.zeros((nzp, nu)), np.eye(nu)])
    Cp = rng.standard_normal((Cp_rows, n)) if Cp_rows else None
    Dp = rng.standard_normal((Cp_rows, nu)) if Cp_rows else None
    return pg.GeneralizedPlant(A=A, B1=B1, B2=B2, C1=C1, D1=D1, C2=C2, D2=D2, Cp=Cp, Dp=Dp)


def random_regular_plant(rng, n, nu, ny, *, share=None, Cp_rows=0):
    """A random regular plant without Assumption 3: D1, D2 of full rank, both cross terms.

    D1ᵀD1 ≠ I, D1ᵀC1 ≠ 0, D2D2ᵀ ≠ I, B1D2ᵀ ≠ 0 (generically); ``share`` plants Λ's
    spectrum into A as in :func:`random_plant`.
    """
    b = random_plant(rng, n, nu, ny, nwp=n, nzp=n, share=share, Cp_rows=Cp_rows)
    Su = np.eye(nu) + 0.5 * rng.standard_normal((nu, nu))  # D1 → D1 Su
    Sy = np.eye(ny) + 0.5 * rng.standard_normal((ny, ny))  # D2 → Sy D2
    Kc = 0.5 * rng.standard_normal((nu, n))  # D1ᵀC1 = Suᵀ Kc
    Lc = 0.5 * rng.standard_normal((n, ny))  # B1D2ᵀ = Lc Syᵀ
    return weighted(b, Su, Sy, Kc, Lc)


def weighted(b, Su, Sy, Kc, Lc):
    """A normalized plant ``b`` with weights and cross terms: D1 → D1Su, C1 → C1 + D1Kc,
    D2 → SyD2, B1 → B1 + LcD2 (a regular plant: D1ᵀD1 ≠ I, D2D2ᵀ ≠ I, both cross terms)."""
    return pg.GeneralizedPlant(
        A=b.A,
        B1=b.B1 + Lc @ b.D2,
        B2=b.B2,
        C1=b.C1 + b.D1 @ Kc,
        D1=b.D1 @ Su,
        C2=b.C2,
        D2=Sy @ b.D2,
        Cp=b.Cp,
        Dp=b.Dp,
    )


def random_problem(seed, n, nu, ny, kind, share=False):
    """(plant, pattern, X, U) with (X, U) a random member of the regulator solution set."""
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    plant = random_plant(rng, n, nu, ny, share=Lam if share else None)
    pattern = pg.TargetPattern(Lam)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    return plant, pattern, X, U


def riccati_conditioned(plant, limit=1e6):
    """Skip-worthy draws: the Riccati solutions of (47) condition-numbered above ``limit``.

    With one input and one output and C1, B1 of rank n/2, about 4% of the draws of
    :func:`random_problem` have cond(𝒫) or cond(𝒬) above 1e6 (up to 1e13) and costs up
    to 1e11; there the design's own 1e-7..1e-9 checks fail by rounding (the route then
    raises, correctly) and the tests that use such draws were flaky (~20% of runs).
    """
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    try:  # cross terms and weights as they are (the identity and 0 under Assumption 3)
        Pc = sla.solve_continuous_are(A, B2, C1.T @ C1, D1.T @ D1, s=C1.T @ D1)
        Qk = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, D2 @ D2.T, s=B1 @ D2.T)
    except (np.linalg.LinAlgError, ValueError):
        return False
    return bool(np.linalg.cond(Pc) < limit and np.linalg.cond(Qk) < limit)


def design_or_reject(*args, **kwargs):
    """``pg.design``, with the draws the library itself flags as fragile rejected.

    A design whose optimal generator gain is huge (r ≥ n: Λ absorbs every plant mode) is
    checked by transient_cost inside the design; it then either raises VerificationError
    naming the gain or passes with a ConditioningWarning (tests/test_design_riccati.py
    tests that behaviour). Property tests that need 1e-7 agreement skip such draws.
    """
    from hypothesis import assume

    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.errors.ConditioningWarning)
        try:
            return pg.design(*args, **kwargs)
        except pg.errors.ConditioningWarning:
            assume(False)
        except pg.VerificationError as e:
            assume("generator gain" not in str(e))
            raise


def well_conditioned(result, margin=1e-2):
    """Skip-worthy draws: a transient pole within ``margin`` of the imaginary axis, or a
    design the library itself flags as fragile (huge optimal gains, ConditioningWarning),
    where an independent evaluation of the closed loop loses its 1e-7 accuracy."""
    poles = result.closed_loop_poles
    r = result.pattern.r
    transient = poles[np.argsort(-poles.real)][r:]
    fragile = result.details.get("generator_gain_ratio", 0.0) > 1e4
    return not fragile and (transient.size == 0 or transient[0].real < -margin)


@pytest.fixture
def double_integrator():
    from patterngen.examples import double_integrator as di

    return di()


# -- the contract "never silently wrong" ------------------------------------------------
# A numerically fragile draw may be refused (with a specific error) or returned with an
# accuracy that covers its error against independent evaluations: which of the two
# happens, and which warnings come in which order, is decided by the last bits of rounding
# and differs between CPUs, BLAS builds and thread counts (SPEC-NOTES §9). Tests assert
# the contract, never the outcome.
WARN_ABOVE = 1e-6


def design_contract(*args, refusals=(pg.VerificationError,), reference=True, **kwargs):
    """``pg.design`` (or ``pg.baseline`` with ``baseline=kind``) under the contract.

    Returns ``(result, warned)``, or ``(None, error)`` for a refusal of one of the
    ``refusals`` types. A returned design is checked by :func:`assert_covered` against the
    independent ``transient_cost`` of its controller and, for Theorem 2 on small plants
    where this platform has extended precision (tests/precise.py), against γ* itself; and
    its warning must follow its accuracy: warned iff the accuracy exceeds 1e-6 (a cost that
    is zero to working accuracy, and known to be, is a correct answer: no warning).
    """
    kind = kwargs.pop("baseline", None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if kind is None:
                res = pg.design(*args, **kwargs)
            else:
                res = pg.baseline(*args, kind=kind, **kwargs)
        except refusals as e:
            return None, e
    warned = [w for w in caught if issubclass(w.category, pg.errors.ConditioningWarning)]
    if reference:
        assert_covered(res)
    assert bool(warned) == (res.accuracy > WARN_ABOVE), (res.accuracy, warned)
    return res, bool(warned)


def assert_covered(res, *, precise_max_n=40):
    """The stated accuracy covers the error against the independent evaluations."""
    import precise

    eps = float(np.finfo(float).eps)
    h2 = abs(res.details.get("cost_h2") or 0.0)
    scale = max(abs(res.cost), 1e-12 * h2)
    slack = 4 * eps * max(abs(res.cost), h2)  # rounding on the LQG scale
    plant = res.plant
    if res.method == "state-feedback":
        from patterngen.design.state_feedback import state_feedback_plant

        plant = state_feedback_plant(plant)
    tc = pg.transient_cost(plant, res.pattern, res.controller, X=res.X)
    if tc.cost is None:  # only an evaluation that cannot certify the loop is no verdict
        assert tc.admissibility.condition == "uncertified", tc.reason
    else:
        err = abs(tc.cost - res.cost)
        assert err <= res.accuracy * scale + tc.error + slack, (
            res.cost,
            tc.cost,
            res.accuracy,
            tc.error,
        )
    if res.method == "riccati" and precise.AVAILABLE and res.plant.n <= precise_max_n:
        try:
            g, _ = precise.gamma_star(res.plant, res.pattern, res.X, res.U)
        except precise.ReferenceError:
            return
        err = abs(g - res.cost)
        assert err <= res.accuracy * scale + slack, (res.cost, g, res.accuracy)
