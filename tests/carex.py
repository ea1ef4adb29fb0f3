"""CAREX-style hard Riccati cases (Benner, Laub & Mehrmann, 'A collection of benchmark
examples for the numerical solution of algebraic Riccati equations I: continuous-time
case', TU Chemnitz SPC 95_22, 1995), as used by scipy's test_solvers, plus two of ours.

Each case: (name, A, B, Q, R, note).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from patterngen.systems.chain import oscillator_chain


def cases():
    out = [
        (
            "carex7_weak_input",
            np.array([[1.0, 0.0], [0.0, -2.0]]),
            np.array([[1e-6], [0.0]]),
            np.ones((2, 2)),
            np.eye(1),
            "B ~ 1e-6: P ~ 1e12",
        ),
        (
            "carex8",
            sla.block_diag(-0.1, -0.02),
            np.array([[0.1, 0.0], [0.001, 0.01]]),
            np.array([[100.0, 1000.0], [1000.0, 10000.0]]),
            np.ones((2, 2)) + sla.block_diag(1e-6, 0),
            "nearly singular R",
        ),
        (
            "carex9_ill_scaled",
            np.array([[0.0, 1e6], [0.0, 0.0]]),
            np.array([[0.0], [1.0]]),
            np.eye(2),
            np.eye(1),
            "A entry 1e6",
        ),
        (
            "carex10_near_unstabilizable",
            np.array([[1.0000001, 1.0], [1.0, 1.0000001]]),
            np.eye(2),
            np.eye(2),
            np.eye(2),
            "close eigenvalues",
        ),
        (
            "carex13_stiff",
            np.array(
                [
                    [0, 0.4, 0, 0],
                    [0, 0, 0.345, 0],
                    [0, -0.524e6, -0.465e6, 0.262e6],
                    [0, 0, 0, -1e6],
                ]
            ),
            np.array([[0, 0, 0, 1e6]]).T,
            np.diag([1.0, 0, 1, 0]),
            np.eye(1),
            "stiff, 1e6 scales",
        ),
        (
            "carex14_lightly_damped",
            np.array([[-1e-6, 1, 0, 0], [-1, -1e-6, 0, 0], [0, 0, 1e-6, 1], [0, 0, -1, 1e-6]]),
            np.ones((4, 1)),
            np.ones((4, 4)),
            np.eye(1),
            "modes at ±i with 1e-6 damping",
        ),
        (
            "carex16_ring64",
            np.eye(64, k=-1)
            - 2 * np.eye(64)
            + np.eye(64, k=1)
            + np.rot90(sla.block_diag(1, np.zeros((62, 62)), 1)),
            np.eye(64),
            np.eye(64),
            np.eye(64),
            "n = 64",
        ),
        (
            "carex17_chain21",
            np.diag(np.ones(20), 1),
            np.flipud(np.eye(21, 1)),
            np.eye(21, 1) @ np.eye(21, 1).T,
            np.eye(1),
            "nilpotent chain: very ill-conditioned",
        ),
    ]
    plant, _ = oscillator_chain(40, c=1e-4)
    out.append(
        (
            "chain_lightly_damped_n80",
            plant.A,
            plant.B2,
            plant.C1.T @ plant.C1,
            np.eye(plant.n_u),
            "chain damping 1e-4",
        )
    )
    rng = np.random.default_rng(5)
    n = 30
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, 2))
    C = rng.standard_normal((3, n))
    T = np.diag(10.0 ** np.linspace(-3, 3, n))
    Ti = np.diag(1 / np.diag(T))
    out.append(
        (
            "random_diag_scaled_1e6",
            T @ A @ Ti,
            T @ B,
            Ti @ C.T @ C @ Ti,
            np.eye(2),
            "similarity diag(1e-3 … 1e3)",
        )
    )
    return out
