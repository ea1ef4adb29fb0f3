"""From a feasible point of the LMIs (45) to the controller (10): eqs. (46), (40), (10).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 1, Lemma 4, Appendix C.

Arrays in, arrays out; the same formulas hold in any coordinates, so the LMI route applies
them in its scaled coordinates (:mod:`~patterngen.design.lmi.scaling`).

**A correction to the printed (46).** Appendix C obtains (46) from the bijection
Φ ↔ (M, G, H, L) with M replaced by (56). Redoing that algebra gives

    J = 𝒫̄A_K + A_Kᵀ𝒫̄ + C_KᵀC_K + C_φᵀ(B2ᵀ𝒫̄ + D1ᵀC_K),

whose last factor ``B2ᵀ𝒫̄ + D1ᵀC1 + D1ᵀD1 K`` the paper prints as ``K + B2ᵀ𝒫̄ + D1ᵀC1``.
The two agree when ``D1ᵀD1 = I`` (Assumption 3(iii)), but Theorem 1 is stated for general
plants, and with ``D1ᵀD1 ≠ I`` the printed J gives a controller whose cost is not the LMI's
(``tests/test_lmi.py`` checks both statements). We use the derived form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Reconstruction", "controller_10", "phi_46", "theta_40"]


@dataclass(frozen=True)
class Reconstruction:
    """The controller Φ (46) and the conditioning of the inverses it took.

    Attributes
    ----------
    A_phi, B_phi, C_phi, D_phi : ndarray
        The realization (39) of Φ.
    K : (n_u, n) ndarray
        ``K = H Q⁻¹`` (46).
    Pbar : (n, n) ndarray
        ``𝒫̄ = Q⁻¹``.
    cond_T, cond_R, cond_Q : float
        Condition numbers of T = I − XY, R = P̂ − 𝒫̄ and Q.
    """

    A_phi: np.ndarray
    B_phi: np.ndarray
    C_phi: np.ndarray
    D_phi: np.ndarray
    K: np.ndarray
    Pbar: np.ndarray
    cond_T: float
    cond_R: float
    cond_Q: float


def phi_46(A, B2, C1, D1, C2, X, U, Q, P, Y, V, G, H, L) -> Reconstruction:
    """The controller Φ of (46) from a strictly feasible point of (45).

    Raises ``numpy.linalg.LinAlgError`` if T, Q or R is singular.

    Examples
    --------
    The standard H2 problem of a scalar plant, at the LMI point built from its Riccati
    solutions (𝒫 = 𝒬 = 1 + √2 for ẋ = x + w₁ + u, z = (x, u), y = x + w₂):

    >>> p = 1 + np.sqrt(2); I = np.eye(1); Z = np.zeros((1, 1))
    >>> S = p**2 / (2 * np.sqrt(2))  # observability Gramian of the estimation error
    >>> r = phi_46(I, I, np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]), I, Z, Z,
    ...            Q=I / p, P=I * (p + S), Y=Z, V=Z, G=-I * S * p, H=-I, L=Z)
    >>> round(float(r.K[0, 0]), 12)  # the LQR gain 𝒦 = −𝒫
    -2.414213562373
    """
    n = A.shape[0]
    T = np.eye(n) - X @ Y  # (38)
    N = B2 @ L - X @ V  # (45)
    E = L @ C2 - U @ Y  # (45)
    Ti = np.linalg.inv(T)
    Pbar = np.linalg.inv(Q)  # 𝒫̄ := Q⁻¹
    Pbar = (Pbar + Pbar.T) / 2
    K = H @ Pbar  # K := H Q⁻¹
    Phat = Ti.T @ P @ Ti  # P̂ := T⁻ᵀ P T⁻¹
    R = Phat - Pbar  # R := P̂ − 𝒫̄
    AK = A + B2 @ K  # A_K
    CK = C1 + D1 @ K  # C_K
    C_phi = E @ Ti - K  # (46)
    D_phi = L  # (46)
    B_phi = np.linalg.solve(T.T @ R, G) - np.linalg.solve(R, Phat @ N)  # (46)
    J = Pbar @ AK + AK.T @ Pbar + CK.T @ CK + C_phi.T @ (B2.T @ Pbar + D1.T @ CK)  # see above
    A_phi = AK + B_phi @ C2 @ Ti + np.linalg.solve(R, J)  # (46)
    return Reconstruction(
        A_phi,
        B_phi,
        C_phi,
        D_phi,
        K,
        Pbar,
        float(np.linalg.cond(T)),
        float(np.linalg.cond(R)),
        float(np.linalg.cond(Q)),
    )


def theta_40(phi: Reconstruction, B2, C2, Lam, X, U, Y, V, Ytilde):
    """Θ = col(Ψ, Γ) of (14) from Φ by (40), for a free matrix ``Ytilde`` (r × n).

    Returns ``(A_θ, B_θ, C_θ1, D_θ1, C_θ2, D_θ2)``. With ``Ytilde = Y`` and the optimal
    Φ of Theorem 2, this is Appendix D's realization of (48).
    """
    r = Lam.shape[0]
    S = np.linalg.inv(np.eye(r) - Y @ X)  # S := (I − YX)⁻¹ (26)
    A_phi, B_phi, C_phi, D_phi = phi.A_phi, phi.B_phi, phi.C_phi, phi.D_phi
    A_th = A_phi - B_phi @ C2 @ X @ S @ Ytilde  # (40)
    B_th = B_phi  # (40)
    C_th1 = C_phi - (D_phi @ C2 @ X - U) @ S @ Ytilde  # (40)
    D_th1 = D_phi  # (40)
    C_th2 = S @ (Lam @ Ytilde - Ytilde @ A_th - Y @ B2 @ C_th1)  # (40)
    D_th2 = S @ (V - Ytilde @ B_th - Y @ B2 @ D_th1)  # (40)
    return A_th, B_th, C_th1, D_th1, C_th2, D_th2


def controller_10(theta, C2, Lam, X, U):
    """The controller (10), ``[u; ξ̇] = [U; Λ]ξ + Θ̊(y − C2Xξ)``, from y to u.

    Returns ``(A_K, B_K, C_K, D_K)`` with states ``col(q, ξ)``, q the state of Θ.

    Examples
    --------
    A static Θ (no q) with ``Θ = [[−2], [0]]`` on a scalar plant and Λ = 0:

    >>> th = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), -2 * np.eye(1),
    ...       np.zeros((1, 0)), np.zeros((1, 1)))
    >>> [M.tolist() for M in controller_10(th, np.eye(1), np.zeros((1, 1)), np.eye(1),
    ...                                    np.eye(1))]
    [[[0.0]], [[0.0]], [[3.0]], [[-2.0]]]
    """
    A_th, B_th, C_th1, D_th1, C_th2, D_th2 = theta
    CX = C2 @ X  # the reference output C2 X ξ of (10)
    Ak = np.block([[A_th, -B_th @ CX], [C_th2, Lam - D_th2 @ CX]])
    Bk = np.vstack([B_th, D_th2])
    Ck = np.hstack([C_th1, U - D_th1 @ CX])
    Dk = D_th1
    return Ak, Bk, Ck, Dk
