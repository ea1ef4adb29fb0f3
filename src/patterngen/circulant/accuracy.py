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
  ``10 eps ‖A_cl‖ κ_Λ / gap`` (:mod:`patterngen.design.accuracy`). With every block of the
  loop (x, x̂, ξ) rounded on its own, ``‖δA_ij‖ ≤ eps ‖A_ij‖``, the pattern block moves by
  ``δΛ = Y_cl δA_cl X_cl`` (X_cl = col(X, X, I), Y_cl = [Y, −Y, I]) and the spectral
  projector X_clY_cl by ``δX_cl Y_cl + X_cl δY_cl`` with ``‖δX_cl‖ ≲ ‖δA_cl X_cl‖/gap``,
  ``‖δY_cl‖ ≲ ‖Y_cl δA_cl‖/gap``; so the term is ``10 eps (e + s) / gap`` with
  ``e = Σ_ij ‖Y_i‖‖A_ij‖‖X_j‖`` and
  ``s = ‖Y_cl‖ ‖(Σ_j ‖A_ij‖‖X_j‖)_i‖ + ‖X_cl‖ ‖(Σ_i ‖Y_i‖‖A_ij‖)_j‖``, gap the
  distance of eig(Λ) from the transient spectrum; block-circulant blocks by
  ``max_k ‖M̂(k)‖_F`` (their 2-norm bound), the others by Parseval. The norm-wise product
  ‖A_cl‖‖X_cl‖‖Y_cl‖ grows like N on a ring (‖X‖ ~ √N, ‖B2(U − 𝒦X)‖ ~ √N,
  ‖Y‖ ~ 1/√N); the block-wise one like √N (benchmarks/bench_circulant.py reports it at
  every N). A regulator solution of huge norm (a pattern the plant can follow only with
  an ill-conditioned X) makes the term large and the design is refused, as the dense
  route refuses it.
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
    mx = lambda M: float(np.max(fro(M), initial=0.0))  # noqa: E731  (block-circulant: ≥ ‖·‖₂)
    BK, FC = B2 @ gains.K, gains.F @ C2
    a, bk, fc, ak = mx(A), mx(BK), mx(FC), mx(A + BK + FC)
    BN = math.sqrt(float(np.sum(w[s] * fro(B2[s] @ gains.N_hat) ** 2)))  # B2(U − 𝒦X)
    VC = math.sqrt(float(np.sum(w[s] * fro(gains.Vtilde_hat @ C2[s]) ** 2)))  # ṼC2
    L, r = float(np.linalg.norm(Lam)), Lam.shape[0]
    nX, nY, nI = float(np.linalg.norm(X)), float(np.linalg.norm(Y)), math.sqrt(r)
    # the loop's blocks (x, x̂, ξ): [[A, B2𝒦, B2N], [−𝓕C2, A + B2𝒦 + 𝓕C2, B2N], [−ṼC2, ṼC2, Λ]]
    # with X_cl = col(X, X, I) and Y_cl = [Y, −Y, I] block by block
    AX = np.array([(a + bk) * nX + BN * nI, (fc + ak) * nX + BN * nI, 2 * VC * nX + L * nI])
    YA = np.array([(a + fc) * nY + VC * nI, (bk + ak) * nY + VC * nI, 2 * BN * nY + L * nI])
    eigen = float(np.dot([nY, nY, nI], AX))  # ‖Y_cl δA X_cl‖: the pattern block δΛ
    Xcl, Ycl = math.sqrt(2 * nX**2 + r), math.sqrt(2 * nY**2 + r)
    subspace = Ycl * float(np.linalg.norm(AX)) + Xcl * float(np.linalg.norm(YA))  # δ(X_cl Y_cl)
    if gap == math.inf:
        realization = 0.0
    else:
        realization = math.inf if gap == 0 else 10 * _EPS * (eigen + subspace) / gap
    parts = {
        "riccati": riccati / scale,
        "pattern": pattern / scale,
        "realization": realization + _EPS * math.log2(max(sym.N, 2)),
    }
    parts["total"] = sum(parts.values())
    return parts
