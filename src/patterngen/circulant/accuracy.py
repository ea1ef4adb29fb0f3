"""How accurately a ring design knows its own cost: ``CirculantDesignResult.accuracy``.

``accuracy`` bounds ``|γ_reported − γ_true| / γ`` for the returned controller, relative to γ
itself. γ* is a sum of PSD traces, so errors do not cancel catastrophically and every
frequency contributes its own (SPEC-NOTES §9). The bound adds, relative to γ:

* **Riccati solutions.** ``Σ_k w_k |ϱ_k^primal − ϱ_k^dual|``: the two forms of the LQG cost
  at frequency k, tr(B̂1ᴴP̂B̂1) + tr(K̂Q̂K̂ᴴ) and tr(Ĉ1Q̂Ĉ1ᴴ) + tr(F̂ᴴP̂F̂), share P̂, Q̂ but use
  them differently, so first-order errors of the solutions show as their difference
  (summed in absolute value: per-frequency errors cannot cancel); and
  Σ_k w_k (ε_P(k) + ε_Q(k)) ϱ_k(0, 0), the relative residuals ε of (47 at k) taken as a
  relative perturbation of each frequency's cost.
* **The pattern part.** ``|pattern primal − pattern dual|`` and the disagreement of the
  least-squares objective with the primal form (:mod:`.vtilde`).
* **The realized loop.** The block-wise analogue of the dense route's
  ``10 eps ‖A_cl‖ κ_Λ / gap`` (:mod:`patterngen.design.accuracy`): the pattern block moves
  by ``δΛ = Y_cl δA_cl X_cl`` (X_cl = col(X, X, I), Y_cl = [Y, −Y, I]), and with every
  block of the loop (x, x̂, ξ) rounded on its own, ‖δA_ij‖ ≤ eps ‖A_ij‖, so
  ``10 eps Σ_ij ‖Y_cl,i‖ ‖A_cl,ij‖ ‖X_cl,j‖ / gap``, gap the distance of eig(Λ) from the
  transient spectrum; block-circulant blocks by max_k ‖M̂(k)‖_F (their 2-norm bound), the
  others by Parseval. The norm-wise product ‖A_cl‖‖X_cl‖‖Y_cl‖ would grow like N on a ring
  (‖X‖ ~ √N, ‖B2(U − 𝒦X)‖ ~ √N, ‖Y‖ ~ 1/√N) while every product of the block-wise sum
  stays O(1), as the measured errors do (benchmarks/bench_circulant.py, tests).
* ``eps log₂N`` for the pairwise sums over frequencies.

The design may tighten it with an independent evaluation (``verify="full"``): the
smaller of this bound and ``|γ − γ_eval|/γ + rounding_bound``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["accuracy_bound"]

_EPS = float(np.finfo(float).eps)


def accuracy_bound(sym, lqr, kal, h2p, h2d, corr, primal, objective, scale, gains, Lam, X, Y,
                   transient) -> dict[str, float]:  # fmt: skip
    """The parts of the bound (module docstring), each relative to ``scale`` (≈ γ).

    Returns ``{"riccati", "pattern", "realization", "total"}``.
    """
    w = sym.weight
    riccati = float(np.sum(w * (np.abs(h2p - h2d) + (lqr.residual + kal.residual) * np.abs(h2p))))
    pattern = abs(corr.primal - corr.dual) + abs(objective - primal)
    lam = np.linalg.eigvals(Lam)
    gap = float(np.min(np.abs(lam[:, None] - transient[None, :]))) if transient.size else math.inf
    A, B2, C2, s = sym.A, sym.B2, sym.C2, gains.support
    fro = lambda M: np.sqrt(np.sum(np.abs(M) ** 2, axis=(-2, -1)))  # noqa: E731
    BK, FC = B2 @ gains.K, gains.F @ C2
    circ = float(np.max(fro(A) + fro(BK) + fro(FC) + fro(A + BK + FC)))  # x, x̂ blocks
    BN = math.sqrt(float(np.sum(w[s] * fro(B2[s] @ gains.N_hat) ** 2)))  # B2(U − 𝒦X)
    VC = math.sqrt(float(np.sum(w[s] * fro(gains.Vtilde_hat @ C2[s]) ** 2)))  # ṼC2
    nX, nY = float(np.linalg.norm(X)), float(np.linalg.norm(Y))
    blocks = nY * circ * nX + 2 * nY * BN + 2 * VC * nX + float(np.linalg.norm(Lam))
    if gap == math.inf:
        realization = 0.0
    else:
        realization = math.inf if gap == 0 else 10 * _EPS * blocks / gap
    parts = {
        "riccati": riccati / scale,
        "pattern": pattern / scale,
        "realization": realization + _EPS * math.log2(max(sym.N, 2)),
    }
    parts["total"] = sum(parts.values())
    return parts
