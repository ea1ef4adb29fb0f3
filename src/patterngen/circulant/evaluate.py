"""The transient cost (5) of a block-circulant controller (48), evaluated through the transform.

A controller of the form (48) whose 𝒦 and 𝓕 are block-circulant (the optimal one, or any
truncation of it) and whose generator is coupled only through the pattern's frequencies S
(``B2(U − 𝒦X)`` and ``ṼC2`` supported on S) makes the closed loop block-diagonal in the
frequency basis:

* every frequency k ∉ S is an independent LQG loop of the states (x̂_k, x̂̂_k):
  ``A_k = [[Â, B̂2K̂], [−F̂Ĉ2, Â + B̂2K̂ + F̂Ĉ2]]``, from ŵ_k by ``[B̂1; −F̂D̂2]`` to ẑ_k by
  ``[Ĉ1, D̂1K̂]``; its H2 norm comes from one Lyapunov equation (batched, :mod:`.riccati`);
* the frequencies of S and the r generator states form one small loop that holds the
  pattern modes. Written in real coordinates — the pair {l, N − l} by
  ``a = √2 Re x̂_l``, ``b = −√2 Im x̂_l`` (an orthogonal change of basis of the real ring),
  under which a symbol becomes ``[[Re M̂, Im M̂], [−Im M̂, Re M̂]]``, a column-type block
  ``[√2 Re X̂; −√2 Im X̂]`` and a row-type one ``√2 [Re Ŷ, Im Ŷ]`` — it is an ordinary
  real plant and controller of size ``m·|S|``, evaluated by the independent
  :func:`patterngen.transient_cost`, which knows nothing of the design.

The squared H2 norm of a block-diagonal system is the sum over its blocks, and the stable
part (4) is that of the S-loop plus every other loop; so γ = γ_S + Σ_{k∉S} w_k ‖loop_k‖²₂,
exactly. The controller is admissible iff every loop k ∉ S is Hurwitz and the S-loop is
admissible (Definition 1). This is how the route verifies itself at any N, and how
:mod:`.locality` prices the truncated controllers exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..analysis import transient_cost
from ..problem.pattern import TargetPattern
from ..problem.plant import GeneralizedPlant
from .riccati import lyap_batch

__all__ = ["RingCost", "loop_costs", "realify", "realify_columns", "realify_rows", "ring_cost"]


def _h(M):
    return np.conj(np.swapaxes(M, -1, -2))


def realify(M: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Block-diagonal real form of symbols ``M[l]`` on the representatives of S."""
    blocks = []
    for Ml, w in zip(M, weight, strict=True):
        if w == 1:
            blocks.append(Ml.real)
        else:
            blocks.append(np.block([[Ml.real, Ml.imag], [-Ml.imag, Ml.real]]))
    return sla.block_diag(*blocks)


def realify_columns(X: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Column-type X̂_l (on S) in the real coordinates: ``[√2 Re X̂; −√2 Im X̂]`` per pair."""
    parts = []
    for Xl, w in zip(X, weight, strict=True):
        parts += [Xl.real] if w == 1 else [np.sqrt(2) * Xl.real, -np.sqrt(2) * Xl.imag]
    return np.vstack(parts)


def realify_rows(Y: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Row-type Ŷ_l (on S) in the real coordinates: ``√2 [Re Ŷ, Im Ŷ]`` per pair."""
    parts = []
    for Yl, w in zip(Y, weight, strict=True):
        parts += [Yl.real] if w == 1 else [np.sqrt(2) * Yl.real, np.sqrt(2) * Yl.imag]
    return np.hstack(parts)


def loop_costs(sym: dict, K: np.ndarray, F: np.ndarray):
    """``(cost, stable, error)`` of the LQG loops at a batch of frequencies (user signals).

    ``sym`` holds ``A, B1, B2, C1, D1, C2, D2`` (L, ·, ·); K (L, n_u, m), F (L, m, n_y).
    Returns the squared H2 norms (L,) (inf where the loop is not Hurwitz), the mask, and a
    bound on each cost's relative error, ``10 eps κ(L)`` with κ(L) the condition number
    of the Lyapunov operator (the worst case of the solve; Bartels–Stewart, used where
    κ(L) is large, usually does far better).
    """
    A, B1, B2, C1, D1, C2, D2 = (sym[k] for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2"))
    Acl = np.block([[A, B2 @ K], [-F @ C2, A + B2 @ K + F @ C2]])
    Bcl = np.concatenate([B1, -F @ D2], axis=1)
    Ccl = np.concatenate([C1, D1 @ K], axis=2)
    with np.errstate(all="ignore"):
        eigs = np.linalg.eigvals(Acl)
    stable = np.all(eigs.real < 0, axis=1)
    cost = np.full(A.shape[0], np.inf)
    error = np.full(A.shape[0], np.inf)
    if np.any(stable):
        kappa: list = []
        Wo = lyap_batch(Acl[stable], _h(Ccl[stable]) @ Ccl[stable], accurate=True,
                        conditions=kappa)  # fmt: skip
        cost[stable] = np.real(np.einsum("lia,lij,lja->l", np.conj(Bcl[stable]), Wo, Bcl[stable]))
        kappa = np.array(kappa)
        error[stable] = 10 * np.finfo(float).eps * np.where(np.isfinite(kappa), kappa, 1e8)
    return cost, stable, error


@dataclass(frozen=True, eq=False)
class RingCost:
    """The transient cost of a block-circulant (48), evaluated through the transform.

    Attributes
    ----------
    cost : float or None
        γ, or None if the controller is not admissible (``reason`` says why).
    admissible : bool
    reason : str
    pattern_loop : TransientCost or None
        :func:`patterngen.transient_cost` of the S-loop (real coordinates).
    loops : float
        Σ_{k∉S} w_k ‖loop_k‖²₂.
    rounding_bound : float
        A bound on the evaluation's own relative error: the pattern loop's
        ``rounding_bound`` and the loops' ``10 eps κ(L)`` (:func:`loop_costs`), weighted
        by their costs.
    """

    cost: float | None
    admissible: bool
    reason: str
    pattern_loop: object | None
    loops: float
    rounding_bound: float


def ring_cost(sym, support, K, F, Vtilde, X, U, Lam, Pi) -> RingCost:
    """γ of the (48) with gains K̂, F̂ (all representatives), generator gain Ṽ̂ and (X̂, Û)
    on the support (user signals); module docstring.

    ``sym`` is a :class:`~.symbols.RingSymbols`; ``support`` indices of S into its
    representatives; ``Pi`` is Π̂ on S (or None).
    """
    weight = sym.weight
    off = np.setdiff1d(np.arange(len(sym.k)), support)
    d = sym.at(off)
    loops, stable, loop_error = loop_costs(d, K[off], F[off])
    if not np.all(stable):
        k = int(sym.k[off][np.flatnonzero(~stable)[0]])
        why = f"the loop at spatial frequency {k} is not Hurwitz"
        return RingCost(None, False, why, None, np.inf, np.nan)
    total_loops = float(np.sum(weight[off] * loops))
    loops_error = float(np.sum(weight[off] * loops * loop_error))
    w = weight[support]
    s = sym.at(support)
    R = lambda M: None if M is None else realify(M, w)  # noqa: E731
    plant = GeneralizedPlant(
        A=R(s["A"]), B1=R(s["B1"]), B2=R(s["B2"]), C1=R(s["C1"]), D1=R(s["D1"]),
        C2=R(s["C2"]), D2=R(s["D2"]), Cp=R(s["Cp"]), Dp=R(s["Dp"]),
    )  # fmt: skip
    Ks, Fs = K[support], F[support]
    Nu = U - Ks @ X  # Û − K̂X̂: the feed-forward gain U − 𝒦X of (48) on S
    Ak11 = R(s["A"] + s["B2"] @ Ks + Fs @ s["C2"])
    BN = realify_columns(s["B2"] @ Nu, w)
    VC = realify_rows(Vtilde @ s["C2"], w)
    Ak = np.block([[Ak11, BN], [VC, Lam]])
    Bk = np.vstack([-R(Fs), -realify_rows(Vtilde, w)])
    Ck = np.hstack([R(Ks), realify_columns(Nu, w)])
    Dk = np.zeros((Ck.shape[0], Bk.shape[1]))
    pattern = TargetPattern(Lam, None if Pi is None else realify_columns(Pi, w))
    tc = transient_cost(plant, pattern, (Ak, Bk, Ck, Dk), X=realify_columns(X, w))
    rb = float(tc.admissibility.rounding_bound)
    if tc.cost is None or not np.isfinite(tc.cost):
        return RingCost(None, False, f"the pattern loop: {tc.reason}", tc, total_loops, rb)
    cost = float(tc.cost) + total_loops
    rb = (rb * abs(float(tc.cost)) + loops_error) / max(abs(cost), np.finfo(float).tiny)
    return RingCost(cost, True, "", tc, total_loops, rb)
