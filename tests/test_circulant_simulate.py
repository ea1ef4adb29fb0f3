"""The ring's closed loop simulated through the block DFT against the dense simulation.

Reference: :func:`patterngen.simulate_linear` of the dense plant with the dense controller
(one matrix exponential of the whole loop), the same impulses (on and off the grid).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import patterngen as pg
import patterngen.simulate
from circulant_problems import random_ring
from patterngen.circulant import mass_spring_ring
from patterngen.circulant.simulate import agent_impulse, expm_batch, simulate_ring


def rel(a, b):
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1), st.integers(3, 8), st.integers(1, 2), st.sampled_from((1, 2)))
def test_the_transform_simulation_equals_the_dense_one(seed, N, m, k):
    ring = random_ring(seed, N, m, 1, 1, (0, 1, -1))
    wave = pg.travelling_wave(N, 1.1, wave_number=k)
    try:
        res = pg.design(ring, wave)
    except pg.PatterngenError:
        assume(False)
    assume(res.accuracy < 1e-10)
    rng = np.random.default_rng(seed)
    nw = ring.agent_sizes["n_w"]
    imps = [
        (0.0, agent_impulse(ring, 0, rng.standard_normal(nw))),
        (2.37, agent_impulse(ring, N - 1, rng.standard_normal(nw))),  # off the grid
        (5.0, rng.standard_normal(ring.n_w)),
    ]
    t = np.linspace(0.0, 8.0, 161)
    a = simulate_ring(res, t, impulses=imps, states=True)
    b = pg.simulate.simulate_linear(ring.dense(), res.controller, t, impulses=imps,
                                    pattern=wave, X=res.X)  # fmt: skip
    # the loop is stable: e^{A t} is well conditioned, the two exact discretizations agree
    # to a few hundred eps relative to the signals' size
    tol = 1e-11
    assert rel(a.p, b.p) <= tol and rel(a.x, b.x) <= tol and rel(a.x_K, b.x_K) <= tol
    assert rel(a.u, b.u) <= tol
    assert len(a.targets) == len(b.targets) == 3
    for (tk, rho), target in zip(a.targets, b.targets, strict=True):
        assert tk == target.t_k
        assert np.abs(rho - target.rho_o).max() <= tol * max(1.0, np.abs(target.rho_o).max())


def test_a_push_on_one_agent_re_phases_the_whole_wave():
    N = 400
    ring = mass_spring_ring(N)
    res = pg.design(ring, pg.travelling_wave(N, 1.0))
    t = np.linspace(0.0, 80.0, 801)
    sim = simulate_ring(res, t, rho0=[0.0, 1.0],
                        impulses=[(20.0, agent_impulse(ring, N // 2, [30.0, 0.0]))])  # fmt: skip
    (t0, rho0), (t1, rho1) = sim.targets
    assert t0 == 0.0 and t1 == 20.0 and np.allclose(rho0, [0.0, 1.0], atol=1e-12)
    assert np.linalg.norm(rho1 - rho0) > 1e-4  # the push moved the wave
    ts, target = sim.target_p()
    late = ts > 70.0
    gap = np.abs(sim.p[t >= t1 - 1e-9][late] - target[late]).max()
    assert gap < 1e-3 * np.linalg.norm(rho1 - rho0)  # converged onto the re-phased wave
    before = sim.target_p(0)[1]
    assert np.abs(sim.p[t < 20.0] - before[: int(np.sum(t < 20.0))]).max() < 1e-10


def test_expm_batch_matches_scipy():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((60, 4, 4)) * np.exp(rng.uniform(-8, 4, 60))[:, None, None]
    A = A + 1j * rng.standard_normal((60, 4, 4))
    E = expm_batch(A)
    for j in range(60):
        R = sla.expm(A[j])
        assert np.linalg.norm(E[j] - R) <= 1e-12 * np.linalg.norm(R) * max(1.0, np.abs(A[j]).sum())
