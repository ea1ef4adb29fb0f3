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
from .extended import ADJOINT_RTOL, COVER, EPS, EPS_X, extended, fro, rounding
from .riccati import lyap_batch

__all__ = [
    "LoopCosts",
    "RingCost",
    "loop_costs",
    "realify",
    "realify_columns",
    "realify_rows",
    "ring_cost",
]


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


@dataclass(frozen=True, eq=False)
class LoopCosts:
    """The LQG loops' squared H2 norms at a batch of frequencies, with their error model.

    Attributes
    ----------
    cost : (L,) ndarray
        ``tr(B_clᴴ W_o B_cl)`` (inf where the loop is not Hurwitz).
    stable : (L,) bool ndarray
    first : (L,) ndarray
        The signed first-order error of each cost: ``cost − tr(B_xᴴ W_o B_x) −
        Re⟨W_c, R_o⟩``, with the loop (A_x, B_x, C_x) formed in extended precision from the
        user's exact symbols and the given gains, ``R_o = A_xᴴW_o + W_oA_x + C_xᴴC_x`` the
        residual of the computed Gramian there and W_c the controllability Gramian (so the
        rounding of the double symbols, of forming the loop, of the Lyapunov solve and of
        the trace are all in it, :mod:`.extended`).
    bound : (L,) ndarray
        A bound on what the extended evaluation and the Gramian W_c leave unknown.
    realization : (L,) ndarray
        Standard deviation of the change of each cost if every entry of the gains K̂, F̂
        moved by its rounding (eps relative): gradients ``2W_oW_c``, ``2W_oB_cl``,
        ``2C_clW_c`` of the loop's matrices, propagated to K̂ and F̂.
    """

    cost: np.ndarray
    stable: np.ndarray
    first: np.ndarray
    bound: np.ndarray
    realization: np.ndarray


def _fro2(M):
    return np.sum(np.square(np.abs(M)), axis=(-2, -1))


def _at(M, idx):
    """Extended symbols at the frequencies ``idx`` (kept once if the same at all)."""
    return M if M.shape[0] == 1 else M[idx]


def _loop(A, B1, B2, C1, D1, C2, D2, K, F):
    """``(A_cl, B_cl, C_cl)`` of the LQG loop (batched, in the arithmetic of the data)."""
    BK, FC = B2 @ K, F @ C2
    A_cl = np.concatenate([np.concatenate([np.broadcast_to(A, BK.shape[:1] + A.shape[1:]), BK],
                                          axis=2),
                           np.concatenate([-FC, A + BK + FC], axis=2)], axis=1)  # fmt: skip
    FD = F @ D2
    B_cl = np.concatenate([np.broadcast_to(B1, FD.shape[:1] + B1.shape[1:]), -FD], axis=1)
    DK = D1 @ K
    C_cl = np.concatenate([np.broadcast_to(C1, DK.shape[:1] + C1.shape[1:]), DK], axis=2)
    return A_cl, B_cl, C_cl


def loop_costs(sym: dict, K: np.ndarray, F: np.ndarray, exact=None) -> LoopCosts:
    """The LQG loops at a batch of frequencies (user signals), :class:`LoopCosts`.

    ``sym`` holds ``A, B1, B2, C1, D1, C2, D2`` (L, ·, ·); K (L, n_u, m), F (L, m, n_y);
    ``exact`` the same symbols in extended precision (and ``"e"``: bounds on their
    rounding), by default ``sym`` itself (then only the solve's error is computed).
    """
    names = ("A", "B1", "B2", "C1", "D1", "C2", "D2")
    Acl, Bcl, Ccl = _loop(*(sym[n] for n in names), K, F)
    L, m2 = K.shape[0], Acl.shape[1]
    with np.errstate(all="ignore"):
        eigs = np.linalg.eigvals(Acl)
    stable = np.all(eigs.real < 0, axis=1)
    cost = np.full(L, np.inf)
    first, bound, real = (np.full(L, np.nan) for _ in range(3))
    if not np.any(stable):
        return LoopCosts(cost, stable, first, bound, real)
    a, b, c = Acl[stable], Bcl[stable], Ccl[stable]
    Wo = lyap_batch(a, _h(c) @ c, accurate=True)  # A_clᴴW_o + W_oA_cl + C_clᴴC_cl = 0
    Wo = (Wo + _h(Wo)) / 2  # the cost sees only its Hermitian part; the residual must too
    Wc = lyap_batch(_h(a), b @ _h(b))  # A_clW_c + W_cA_clᴴ + B_clB_clᴴ = 0
    Wc = (Wc + _h(Wc)) / 2
    WB = Wo @ b
    cost[stable] = np.real(np.sum(np.conj(b) * WB, axis=(1, 2)))
    x = exact or {**sym, "e": {}}
    on = lambda M: M if M.shape[0] == 1 else M[stable]  # noqa: E731
    ax, bx, cx = _loop(*(extended(on(x[n])) for n in names), extended(K[stable]),
                       extended(F[stable]))  # fmt: skip
    Wx = extended(Wo)
    AhW = _h(ax) @ Wx
    R = (AhW + _h(AhW) + _h(cx) @ cx).astype(complex)
    cost_x = np.real(np.sum(np.conj(bx) * (Wx @ bx), axis=(1, 2)))
    residual = -np.real(np.sum(np.conj(Wc) * R, axis=(1, 2)))
    first[stable] = (cost[stable] - cost_x).astype(float) + residual
    e = x["e"]
    nK, nF = fro(K[stable]), fro(F[stable])
    dA = 2 * e.get("A", 0.0) + e.get("B2", 0.0) * nK * 2 + e.get("C2", 0.0) * nF * 2  # ‖δA_cl‖
    dC = e.get("C1", 0.0) + e.get("D1", 0.0) * nK
    dB = e.get("B1", 0.0) + e.get("D2", 0.0) * nF
    nA, nB, nC, nW = fro(ax), fro(bx), fro(cx), fro(Wx)
    bound[stable] = (
        fro(Wc) * (rounding(m2, 2 * nA * nW, nC**2) + 2 * dA * nW + 2 * dC * nC)
        + rounding(m2, nB**2 * nW) + 2 * dB * nB * nW
        + ADJOINT_RTOL * np.abs(residual)
    )  # fmt: skip
    GA, GB, GC = 2 * Wo @ Wc, 2 * WB, 2 * c @ Wc
    m = sym["A"].shape[1]
    B2s, D1s, C2s, D2s = (on(sym[n]) for n in ("B2", "D1", "C2", "D2"))
    gK = _h(B2s) @ (GA[:, :m, m:] + GA[:, m:, m:]) + _h(D1s) @ GC[:, :, m:]
    gF = (GA[:, m:, m:] - GA[:, m:, :m]) @ _h(C2s) - GB[:, m:] @ _h(D2s)
    real[stable] = np.sqrt(
        _fro2(gK * EPS * np.abs(K[stable])) + _fro2(gF * EPS * np.abs(F[stable]))
    )
    return LoopCosts(cost, stable, first, bound, real)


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
    error : float
        The estimated absolute error of ``cost``: the pattern loop's own ``error``
        (:mod:`patterngen.analysis.accuracy`) plus, for the loops, ``|Σ_k w_k ε_k| +
        COVER·sqrt(Σ_k w_k² σ_k²)`` (:class:`LoopCosts`) and the rounding of their sum.
    realization : float
        ``COVER`` standard deviations of the change of the cost if every entry of the
        controller moved by its rounding: the pattern loop's ``realization`` and the
        loops' (:class:`LoopCosts`, ``Σ_k w_k² σ_k²`` in quadrature).
    """

    cost: float | None
    admissible: bool
    reason: str
    pattern_loop: object | None
    loops: float
    error: float = float("nan")
    realization: float = float("nan")

    @property
    def accuracy(self) -> float:
        """``error / |cost|``: the estimated relative accuracy of the cost (NaN if none)."""
        if self.cost is None or not np.isfinite(self.cost) or self.cost == 0:
            return float("nan")
        return self.error / abs(self.cost)


def ring_cost(sym, support, K, F, Vtilde, X, U, Lam, Pi) -> RingCost:
    """γ of the (48) with gains K̂, F̂ (all representatives), generator gain Ṽ̂ and (X̂, Û)
    on the support (user signals); module docstring.

    ``sym`` is a :class:`~.symbols.RingSymbols`; ``support`` indices of S into its
    representatives; ``Pi`` is Π̂ on S (or None).
    """
    weight = sym.weight
    off = np.setdiff1d(np.arange(len(sym.k)), support)
    d = sym.at(off)
    exact = {n: _at(sym.extended(n), off) for n in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    exact["e"] = {n: 2 * EPS_X * sum(float(np.linalg.norm(B)) for B in sym.blocks[n].values())
                  for n in sym.blocks}  # fmt: skip
    lc = loop_costs(d, K[off], F[off], exact)
    if not np.all(lc.stable):
        k = int(sym.k[off][np.flatnonzero(~lc.stable)[0]])
        why = f"the loop at spatial frequency {k} is not Hurwitz"
        return RingCost(None, False, why, None, np.inf)
    wo = weight[off]
    total_loops = float(np.sum(wo * lc.cost))
    # the sum's own rounding, signed: against the same sum in extended precision
    summed = float(np.longdouble(total_loops) - np.sum(wo * lc.cost.astype(np.longdouble)))
    loops_error = abs(summed + float(np.sum(wo * lc.first))) + float(np.sum(wo * lc.bound))
    loops_real = COVER * float(np.sqrt(np.sum(np.square(wo * lc.realization))))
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
    if tc.cost is None or not np.isfinite(tc.cost):
        return RingCost(None, False, f"the pattern loop: {tc.reason}", tc, total_loops)
    cost = float(tc.cost) + total_loops
    error = float(tc.error) + loops_error + EPS * abs(cost)  # the last addition
    return RingCost(cost, True, "", tc, total_loops, error, float(tc.realization) + loops_real)
