"""Plants as a user would write them at scale, n = 20 … 200 (the soak at scale's draws).

One seed, one problem: A = randn/√n shifted by a random σ, n_u = n_y = n_w = 5–20 % of n,
a regular unnormalized plant with weights on z scaled by 10^U(−1, 2), every pattern kind,
a quarter of the draws sampled, and (X, U) from a random U through (9). Shared by
``benchmarks/soak_scale.py`` and the regression tests of the draws it found.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

import patterngen as pg
from conftest import PATTERN_KINDS, random_lam

SIZES = (20, 30, 50, 80, 120, 200)


def draw(seed: int):
    """One problem ``(plant, pattern, X, U, tag)``; sampled data in a quarter of draws."""
    rng = np.random.default_rng(seed)
    n = int(rng.choice(SIZES))
    m = max(1, round(rng.uniform(0.05, 0.2) * n))
    nw = max(1, round(rng.uniform(0.05, 0.2) * n))
    A = rng.standard_normal((n, n)) / np.sqrt(n) + rng.uniform(-0.6, 0.2) * np.eye(n)
    B1 = np.hstack([rng.standard_normal((n, nw)), np.zeros((n, m))])
    B2 = rng.standard_normal((n, m))
    scale_z = 10.0 ** rng.uniform(-1, 2)
    C1 = np.vstack([scale_z * rng.standard_normal((m, n)), np.zeros((m, n))])
    D1 = np.vstack([np.zeros((m, m)), np.eye(m) + 0.3 * rng.standard_normal((m, m))])
    C2 = rng.standard_normal((m, n))
    D2 = np.hstack([np.zeros((m, nw)), np.eye(m) + 0.3 * rng.standard_normal((m, m))])
    kind = PATTERN_KINDS[int(rng.integers(len(PATTERN_KINDS)))]
    Lam = random_lam(rng, kind)
    plant = pg.GeneralizedPlant(A=A, B1=B1, B2=B2, C1=C1, D1=D1, C2=C2, D2=D2)
    pattern = pg.TargetPattern(Lam)
    tag = f"n={n} m={m} {kind}"
    if rng.random() < 0.25:
        T = float(rng.uniform(0.02, 0.2))
        plant, pattern = pg.c2d(plant, pattern, T)
        tag += f" dt={T:.3g}"
    U = rng.standard_normal((m, pattern.r))
    X = sla.solve_sylvester(-plant.A, pattern.Lam, plant.B2 @ U)  # XΛ − AX = B2U (9), dt ≥ 0
    return plant, pattern, X, U, tag
