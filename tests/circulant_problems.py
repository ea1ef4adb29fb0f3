"""Random rings of identical agents for the circulant tests (tests/test_circulant*.py).

Hypothesis draws the sizes and a seed; numpy builds the blocks from the seed. Every ring
is regular without Assumption 3 (D1ᵀD1 ≠ I, D2D2ᵀ ≠ I, both cross terms), with coupling
at the drawn offsets — symmetric {0, ±1} or asymmetric ones — in A and, asymmetric, in C1
(offsets {0, 1}: complex Hermitian per-frequency data).

:func:`ring_contract` is conftest.design_contract for ring designs: a design is refused
with a specific error, or returned with an accuracy that covers its error against every
independent reference (:func:`assert_ring_covered`) and a warning exactly when that
accuracy is above 1e-6.
"""

from __future__ import annotations

import contextlib
import warnings

import numpy as np
from hypothesis import strategies as st

import patterngen as pg

OFFSETS = ((0, 1, -1), (0, 1), (0, -1, 2), (0, 2, -2, 1))


def random_ring(seed: int, N: int, m: int, nu: int = 1, ny: int = 1, offsets=(0, 1, -1)):
    """A random regular ring (module docstring)."""
    rng = np.random.default_rng(seed)
    offs = [o for o in offsets if -N < o < N] or [0]
    A = {o: rng.standard_normal((m, m)) * (1.0 if o == 0 else 0.4) for o in offs}
    Bw = rng.standard_normal((m, m))
    B1 = {0: np.hstack([Bw, 0.3 * rng.standard_normal((m, ny))])}  # B1D2ᵀ ≠ 0
    B2 = {0: rng.standard_normal((m, nu))}
    Su = np.eye(nu) + 0.3 * rng.standard_normal((nu, nu))
    C1 = {0: np.vstack([rng.standard_normal((m, m)), 0.3 * rng.standard_normal((nu, m))])}
    if N > 1:
        C1[1] = np.vstack([0.3 * rng.standard_normal((m, m)), np.zeros((nu, m))])
    D1 = {0: np.vstack([np.zeros((m, nu)), Su])}  # D1ᵀC1 ≠ 0 through the last rows of C1
    C2 = {0: rng.standard_normal((ny, m))}
    D2 = {0: np.hstack([0.2 * rng.standard_normal((ny, m)), 0.5 * np.eye(ny)
                        + 0.1 * rng.standard_normal((ny, ny))])}  # fmt: skip
    Cp = {0: rng.standard_normal((1, m))}
    return pg.CirculantPlant(N, A=A, B1=B1, B2=B2, C1=C1, D1=D1, C2=C2, D2=D2, Cp=Cp)


#: (seed, N, m, n_u, n_y, offsets, wave number) of a small ring problem.
rings = st.tuples(
    st.integers(0, 2**31 - 1),
    st.integers(3, 12),
    st.integers(1, 3),
    st.integers(1, 2),
    st.integers(1, 2),
    st.sampled_from(OFFSETS),
    st.sampled_from((1, 2)),
)


def ring_problem(draw):
    """``(ring, wave)`` of a drawn tuple of :data:`rings`."""
    seed, N, m, nu, ny, offsets, k = draw
    ring = random_ring(seed, N, m, nu, ny, offsets)
    omega = 0.5 + (seed % 7) / 4
    return ring, pg.travelling_wave(N, omega, wave_number=k)


# -- the contract "never silently wrong", for ring designs (conftest.design_contract's) ---
WARN_ABOVE = 1e-6
#: Rings up to this many states are checked against the extended-precision γ*.
PRECISE_MAX_N = 40


@contextlib.contextmanager
def extended_reference():
    """tests/precise.py with its inputs kept in extended precision.

    ``precise.care_ld`` (and ``dare_ld``) pass their arguments through ``_ld``, which
    rounds them to double first; ``gamma_star`` forms R_u = D1ᵀD1, Q = C1ᵀC1 and the cross
    terms in longdouble and hands them over, so they are rounded to double there: with
    cond(D1ᵀD1) ≈ 2e3 (a random ring: ``random_ring(1076096639, 3, 2, 2, 2, (0, 1))``-like
    draws with n_u = 2) the "reference" γ* was off by 3e-14 relative, while every
    double-precision route agreed with a per-frequency Newton iteration in extended
    precision to 4e-15. Within this context ``_ld`` keeps longdouble arrays as they are.
    """
    import precise

    original = precise._ld

    def keep(M):
        M = np.asarray(M)
        return M if M.dtype == np.longdouble else np.asarray(M, dtype=float).astype(np.longdouble)

    precise._ld = keep
    try:
        yield precise
    finally:
        precise._ld = original


def ring_contract(ring, pattern, *, refusals=(pg.VerificationError,), **kwargs):
    """``pg.design(ring, pattern)`` under the contract (conftest.design_contract, for rings).

    Returns ``(result, warned)``, or ``(None, error)`` for a refusal of one of the
    ``refusals`` types. A returned design is checked by :func:`assert_ring_covered`, and
    its warning must follow its accuracy: warned iff the accuracy exceeds 1e-6.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = pg.design(ring, pattern, **kwargs)
        except refusals as e:
            return None, e
    warned = [w for w in caught if issubclass(w.category, pg.errors.ConditioningWarning)]
    assert_ring_covered(res)
    assert bool(warned) == (res.accuracy > WARN_ABOVE), (res.accuracy, warned)
    return res, bool(warned)


def true_error(res):
    """``|cost − γ*| / γ*`` against extended precision at the ring's own (X, U), or None
    where the reference is unavailable (platform, size) or does not converge."""
    with extended_reference() as precise:
        if not precise.AVAILABLE or res.plant.n > PRECISE_MAX_N:
            return None
        try:
            g, _ = precise.gamma_star(res.plant.dense(), res.pattern, res.X, res.U)
        except precise.ReferenceError:
            return None
    return abs(res.cost - g) / max(abs(g), 1e-12 * res.details["cost_h2"])


def assert_ring_covered(res):
    """The stated accuracy covers the error against the independent references: γ* in
    extended precision; the dense route at the ring's (X, U) (within both accuracies);
    the dense ``transient_cost`` of the returned controller and the evaluation through
    the transform (``ring_cost``), each within its own error and the realization."""
    from patterngen.circulant import ring_cost
    from patterngen.circulant.regulator import pi_hat

    eps = float(np.finfo(float).eps)
    h2 = abs(res.details["cost_h2"])
    scale = max(abs(res.cost), 1e-12 * h2)
    slack = 4 * eps * max(abs(res.cost), h2)  # rounding on the LQG scale (conftest's)
    stated = res.accuracy * scale
    err = true_error(res)
    if err is not None:
        assert err * scale <= stated + slack, (res.cost, err, res.accuracy)
    g = res.gains
    Pi = pi_hat(res.plant, res.pattern)[g.support]
    ev = ring_cost(res.symbols, g.support, g.K, g.F, g.Vtilde_hat, res.hats["X"],
                   res.hats["U"], res.pattern.Lam, Pi)  # fmt: skip
    assert ev.cost is not None, ev.reason
    assert abs(ev.cost - res.cost) <= stated + ev.error + ev.realization + slack, (
        res.cost, ev.cost, res.accuracy, ev.error)  # fmt: skip
    if res.plant.n > 200:
        return
    dense = res.plant.dense()
    tc = pg.transient_cost(dense, res.pattern, res.controller, X=res.X)
    assert tc.cost is not None, tc.reason
    assert abs(tc.cost - res.cost) <= stated + tc.error + tc.realization + slack, (
        res.cost, tc.cost, res.accuracy, tc.error)  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.errors.ConditioningWarning)
        try:
            d = pg.design(dense, res.pattern, X=res.X, U=res.U)
        except pg.PatterngenError:
            return  # the dense route's own contract is tested elsewhere
    assert abs(d.cost - res.cost) <= stated + d.accuracy * scale + slack, (
        res.cost, d.cost, res.accuracy, d.accuracy)  # fmt: skip
