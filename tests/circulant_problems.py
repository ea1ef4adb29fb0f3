"""Random rings of identical agents for the circulant tests (tests/test_circulant*.py).

Hypothesis draws the sizes and a seed; numpy builds the blocks from the seed. Every ring
is regular without Assumption 3 (D1ᵀD1 ≠ I, D2D2ᵀ ≠ I, both cross terms), with coupling
at the drawn offsets — symmetric {0, ±1} or asymmetric ones — in A and, asymmetric, in C1
(offsets {0, 1}: complex Hermitian per-frequency data).
"""

from __future__ import annotations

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
