"""How accurately ``transient_cost`` knows a cost: first-order error of the Schur-form split.

The evaluator computes γ = ‖𝔉_s‖²₂ from the ordered real Schur form T = QᵀA_clQ =
[[S11, S12], [0, S22]], the decoupling ``S11 Z − Z S22 = −S12`` and the Gramians of the
stable part (S22, b2, c1Z + c2) (:mod:`.transient`). Its errors come from

* the backward error E of the Schur form (and the rounding of A_cl itself): T is the exact
  Schur form of A_cl + E. A perturbation E of T (all four blocks: E21 rotates the split of
  the pattern and transient subspaces by P, ``S22P − PS11 = −E21``) moves γ by
  ``⟨G_T, E⟩`` with a gradient computed here through four adjoint equations: the two
  Gramians (Lyapunov, with S22 already quasi-triangular) and two small Sylvester
  equations. What enters is the *separation* of the pattern block from the transient
  block (the Sylvester equations with S11 and S22), not eigenvector condition numbers,
  which are infinite for a Jordan block of Λ (SPEC-NOTES §9);
* the rounding of b = QᵀB_cl and c = C_clQ, weighted by ∂γ/∂B_s = 2 Obs B_s and
  ∂γ/∂C_s = 2 C_s W;
* the residuals of the decoupling and of the Lyapunov equation, whose first-order effect
  is computed (signed) from the computed residuals, and whose own rounding is noise.

A backward error of the QR algorithm has no preferred direction: for ‖E‖_F = ε the
expected size of ``⟨G_T, E⟩`` is ``‖G_T‖_F ε / N`` for an N×N form. The estimate states
``COVER`` standard deviations with ``ε = eps·‖A_cl‖_F·√N`` (the usual growth of a
Householder-based backward error) — an estimate that follows the error, calibrated in
tests/test_accuracy.py against costs known in extended precision, not a bound.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from ..linalg.lyapunov import Lyapunov
from ..linalg.rounding import EPS, rss, sum_noise

__all__ = ["COVER", "transient_error"]

#: The multiple of the standard deviation stated (as in the Theorem 2 estimate).
COVER = 4.0


def _trsyl(A, B, C, trana, tranb, isgn):
    """op(A) X + isgn X op(B) = C for quasi-triangular A, B (LAPACK dtrsyl)."""
    if C.size == 0:
        return np.zeros_like(C)
    X, scale, info = lapack.dtrsyl(A, B, C, trana=trana, tranb=tranb, isgn=isgn)
    if info < 0 or not scale > 0:
        raise np.linalg.LinAlgError(f"LAPACK dtrsyl returned info = {info}")
    return X / scale


def transient_error(tb, T, Q, Zs, b, c, cl, r: int) -> tuple[float, float, float]:
    """``(first_order, noise, realization)`` of the cost computed from the split (module
    docstring). ``realization`` is the standard deviation of the change of the cost if
    every entry of the controller's (A_K, B_K, C_K, D_K) moved by its rounding, eps
    relative: how well this controller's cost is defined in floating point at all (a
    controller with huge gains, or a pattern block barely separated from the transient
    ones, has a cost that the rounding of its own matrices moves).

    Parameters
    ----------
    tb : TimeBase
    T, Q : ndarray
        The ordered real Schur form of A_cl and its orthogonal factor.
    Zs : ndarray
        The decoupling ``S11 Z − Z S22 = −S12``.
    b, c : ndarray
        ``QᵀB_cl`` and ``C_clQ``.
    cl : ClosedLoop
    r : int
        The number of pattern modes.
    """
    N = T.shape[0]
    if N == r:
        return 0.0, 0.0, 0.0
    S11, S12, S22 = T[:r, :r], T[:r, r:], T[r:, r:]
    b1, b2, c1, c2 = b[:r], b[r:], c[:, :r], c[:, r:]
    Bs, Cs = b2, c1 @ Zs + c2
    lyap = Lyapunov(S22, discrete=tb.discrete, triangular=True)
    W = lyap.solve(-(Bs @ Bs.T))  # S22 W + W S22ᵀ + BBᵀ = 0 (or S22 W S22ᵀ − W + BBᵀ = 0)
    Obs = lyap.solve_transposed(-(Cs.T @ Cs))  # S22ᵀ Obs + Obs S22 + CᵀC = 0 (or its Stein form)
    Gamma = Obs @ S22 @ W if tb.discrete else Obs @ W  # ∂γ/∂A_s = 2Γ
    # δZ: S11 δZ − δZ S22 = −R_Z; adjoint H: S11ᵀH − HS22ᵀ = G_Z, G_Z = c1ᵀC_sW
    GZ = c1.T @ Cs @ W
    H = _trsyl(S11, S22, GZ, "T", "T", -1)
    G22 = 2 * (Gamma + Zs.T @ H)
    G12, G11 = -2 * H, -2 * H @ Zs.T
    Grot = (
        -2 * Gamma @ S12.T
        - 2 * Obs @ Bs @ b1.T
        + 2 * c2.T @ Cs @ W @ Zs.T
        - 2 * S12.T @ H @ Zs.T
        - 2 * Zs.T @ H @ S12.T
    )
    J = _trsyl(S22, S11, Grot, "T", "T", -1)  # S22ᵀJ − JS11ᵀ = G_rot
    GT = np.block([[G11, G12], [-J, G22]])
    # the backward error of the Schur form and the rounding of A_cl, in random directions
    E_form = float(np.linalg.norm(cl.A_noise)) if cl.A_noise is not None else 0.0
    E_schur = EPS * float(np.linalg.norm(cl.A)) * math.sqrt(N)
    sigma_T = float(np.linalg.norm(GT)) * math.hypot(E_schur, E_form) / N
    # b = QᵀB_cl, c = C_clQ
    nb2 = sum_noise(rss(Q.T, cl.B))[r:]
    nc = sum_noise(rss(cl.C, Q))
    sigma_bc = 2 * math.hypot(
        float(np.linalg.norm((Obs @ Bs) * nb2)),
        math.hypot(
            float(np.linalg.norm((Cs @ W @ Zs.T) * nc[:, :r])),
            float(np.linalg.norm((Cs @ W) * nc[:, r:])),
        ),
    )
    # the decoupling's residual: δγ = 2⟨G_Z, δZ⟩ = −2⟨H, R_Z⟩
    RZ = S11 @ Zs - Zs @ S22 + S12
    NZ = sum_noise(rss(S11, Zs), rss(Zs, S22), S12)
    # the Gramian's residual: δγ = ⟨Obs, R_W⟩ (R_W = A W Aᵀ − W + BBᵀ, or AW + WAᵀ + BBᵀ)
    if tb.discrete:
        SW = S22 @ W
        RW = SW @ S22.T - W + Bs @ Bs.T
        NW = sum_noise(rss(S22, W) @ np.abs(S22.T), rss(SW, S22.T), W, rss(Bs, Bs.T))
    else:
        SW = S22 @ W
        RW = SW + SW.T + Bs @ Bs.T
        NW = sum_noise(rss(S22, W), rss(W, S22.T), rss(Bs, Bs.T))
    first = -2 * float(np.sum(H * RZ)) + float(np.sum(Obs * RW))
    # second order: the noise of C_s and B_s adds E tr(n W nᵀ) > 0 even where C_s ≈ 0
    # (a cost that is zero to working accuracy is made of such squares)
    nCs = np.hypot(sum_noise(rss(c1, Zs), c2), nc[:, r:])
    first += float(np.sum(nCs**2 * np.diag(W)[None, :]) + np.sum(nb2**2 * np.diag(Obs)[:, None]))
    noise = math.sqrt(
        sigma_T**2
        + sigma_bc**2
        + (2 * float(np.linalg.norm(H * NZ))) ** 2
        + float(np.linalg.norm(Obs * NW)) ** 2
    )
    return first, noise, _realization(Q @ GT @ Q.T, cl)


def _realization(GA, cl) -> float:
    """Standard deviation of ⟨G_A, δA_cl⟩ for eps-relative rounding of the controller's
    entries, propagated through A_cl = [[A + B2D_KC2, B2C_K], [B_KC2, A_K]] exactly."""
    if cl.parts is None:
        return 0.0
    B2, C2, Ak, Bk, Ck, Dk = cl.parts
    n = cl.n
    G11, G12, G21, G22 = GA[:n, :n], GA[:n, n:], GA[n:, :n], GA[n:, n:]
    terms = [(B2.T @ G11 @ C2.T, EPS * np.abs(Dk))]
    if Ak.size:
        terms += [
            (B2.T @ G12, EPS * np.abs(Ck)),
            (G21 @ C2.T, EPS * np.abs(Bk)),
            (G22, EPS * np.abs(Ak)),
        ]
    return math.sqrt(sum(float(np.sum(np.square(g * s))) for g, s in terms))
