"""How accurately a Theorem 2 design knows its cost: a first-order error model of ϱ.

The reported cost is the primal ϱ(Y, V) (cost.py) evaluated at the computed 𝒫, 𝒬 and
(Y, V). Its error against the exact optimum γ* has three sources, each of which this
module computes rather than bounds:

1. **The Riccati solutions.** A computed 𝒫 with residual ``R = Ric(𝒫)`` (the user's
   equation, cross terms and weights as they are, so the rounding of the normalization is
   included) is ``𝒫* + δ`` with ``L(δ) = R`` to first order, L the linearization at the
   solution: ``L(δ) = Āᵀδ + δĀ`` (continuous) or ``ĀᵀδĀ − δ`` (discrete), ``Ā = A + B2𝒦``.
   Since (Y, V) is optimal and the feasible set (25) does not depend on 𝒫, the envelope
   theorem gives ``δϱ = ⟨G, δ⟩ = ⟨Z, R⟩`` with ``G = ∂ϱ/∂𝒫`` (through 𝒦 and R̃ too) and Z
   the solution of the adjoint equation ``L*(Z) = G`` — one Lyapunov equation with the
   Schur form of Ā (:class:`~patterngen.linalg.lyapunov.Lyapunov`). Likewise for 𝒬 with
   ``A_f = A + 𝓕C2``. This is the *signed* first-order error, computed: on a random
   n = 50 plant it gave −1.19e-11 where the extended-precision reference measured
   −1.19e-11. What is not known is the rounding of R itself; its noise level N
   (:mod:`patterngen.linalg.rounding`) makes ``⟨Z, N∘ξ⟩`` (ξ of unit variance) an
   uncertainty of standard deviation ``‖Z∘N‖_F``.
2. **The dual regulator equation (25).** ``Y(A + 𝓕C2) − ΛY = ṼC2`` is solved with a
   residual R_Y; ``δY = −S⁻¹(R_Y)`` moves ϱ by ``⟨∂ϱ/∂Y, δY⟩ = −⟨H, R_Y⟩`` with H from the
   adjoint Sylvester equation (the same LU factorizations, ``solve_transposed``).
3. **The evaluation** of B_o, K_o, C_o, F_o (38) and of the traces: the noise of each
   computed factor, weighted by the exact derivative of the trace.

The least squares for Ṽ (leastsq.py) is stationary at its minimizer, so its own error
enters at second order; it is estimated from LAPACK's perturbation theory and is
negligible unless J is extremely ill-conditioned.

The estimate of one cost is ``|first order| + COVER·(noise)``; the same model for the dual
form gives a consistency test whose tolerance is not a threshold but these estimates:
``|(primal − ε_p) − (dual − ε_d)| ≤ COVER·(σ_p + σ_d) + (second-order terms)``. The
structural bound it replaces (eigenvector condition numbers of the pattern block) was
infinite for a Jordan block and 10³–10⁸ times the error on random plants with n = 20 …
200; measured against tests/precise.py the estimate here follows the error: over 119
plants with n = 20 … 200 the stated accuracy is 1.15 … 1.9e5 times the true error, median
7.2 (benchmarks/RESULTS.md, "Soak at scale"; benchmarks/soak_scale.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...linalg.lyapunov import Lyapunov
from ...linalg.rounding import EPS, rss, solve_noise, sum_noise

__all__ = ["COVER", "CostError", "RiccatiEffect", "theorem2_errors"]

#: The multiple of the rounding-noise standard deviation stated in the estimate (and
#: allowed in consistency tests): a deviation beyond 4 σ of a sum of many roughly
#: independent roundings is not rounding.
COVER = 4.0


@dataclass(frozen=True)
class CostError:
    """The first-order error model of one computed cost (absolute units of the cost).

    Attributes
    ----------
    first_order : float
        The signed error computed from the residuals: the computed cost is about
        ``γ* + first_order``.
    noise : float
        Standard deviation of what the rounding of the residuals and of the evaluation
        leaves unknown.
    second_order : float
        The least-squares term (nonnegative).
    parts : dict
        ``{source: (first_order, noise)}`` for 𝒫, 𝒬, (25) and the evaluation.
    """

    first_order: float
    noise: float
    second_order: float
    parts: dict

    @property
    def size(self) -> float:
        """``|first_order| + COVER·noise + second_order``: the stated error."""
        return abs(self.first_order) + COVER * self.noise + self.second_order


def _sym(M):
    return (M + M.T) / 2


def _noise(*pairs) -> float:
    """``sqrt(Σ ‖g∘σ‖²_F)``: the standard deviation of ``Σ ⟨g, e⟩`` for independent
    rounding errors e of entrywise standard deviations σ (each ``g`` the derivative of the
    quantity with respect to that intermediate: rounding propagated with its structure,
    not through absolute values)."""
    return float(np.sqrt(sum(float(np.sum(np.square(g * s))) for g, s in pairs)))


def _residual_care(A, B, Q, R, S, P):
    """The user-signal CARE residual and ``noise(Z)``: the standard deviation of ⟨Z, R̂ − R⟩
    (the rounding of evaluating it, propagated through its intermediates)."""
    AtP = A.T @ P
    PBS = P @ B + S
    T = np.linalg.solve(R, PBS.T)  # R⁻¹(BᵀP + Sᵀ)
    term = PBS @ T
    res = AtP + AtP.T - term + Q
    s_AtP, s_PBS, s_term = EPS * rss(A.T, P), sum_noise(rss(P, B), S), EPS * rss(PBS, T)
    s_R = solve_noise(R)  # T = R⁻¹(·) solved backward stably: a perturbation of R
    s_add = sum_noise(AtP, AtP.T, term, Q)

    def noise(Z):  # ∂⟨Z, PBS R⁻¹ PBSᵀ⟩/∂R = −T Z Tᵀ
        return _noise(
            (2 * Z, s_AtP), (Z, s_term), (T @ Z @ T.T, s_R), (2 * Z @ T.T, s_PBS), (Z, s_add)
        )

    return res, noise


def _residual_dare(A, B, Q, R, S, P):
    """The user-signal DARE residual and ``noise(Z)`` (see :func:`_residual_care`)."""
    PA, PB = P @ A, P @ B
    AtPA = A.T @ PA
    G = A.T @ PB + S
    Rt = R + B.T @ PB
    K = np.linalg.solve(Rt, G.T)  # R̃⁻¹(BᵀPA + Sᵀ)
    term = G @ K
    res = AtPA - P - term + Q
    s_AtPA, s_PA = EPS * rss(A.T, PA), EPS * rss(P, A)
    s_PB, s_G = EPS * rss(P, B), sum_noise(rss(A.T, PB), S)
    s_term = EPS * rss(G, K)
    # R̃ = R + BᵀPB formed, then solved with backward stably: both perturb R̃
    s_Rt = np.hypot(sum_noise(rss(B.T, PB), R), solve_noise(Rt))
    s_add = sum_noise(AtPA, P, term, Q)

    def noise(Z):
        ZKt = Z @ K.T
        return _noise(
            (Z, s_AtPA), (A @ Z, s_PA), (Z, s_term), (2 * ZKt, s_G),
            (2 * A @ ZKt - B @ K @ ZKt, s_PB), (K @ ZKt, s_Rt), (Z, s_add),
        )  # fmt: skip

    return res, noise


def theorem2_errors(plant, pair, Lam, X, Un, Y, Vn, Vt, D, sylvester, ls, *, forms):
    """The first-order error models of the primal and dual cost: ``(primal, dual)``.

    Parameters
    ----------
    plant : GeneralizedPlant
        The user's plant (its residuals include the rounding of the normalization).
    pair : RiccatiPair
    Lam : ndarray
    X, Un, Y, Vn, Vt, D : ndarray
        The design in normalized signals (U' = S_u⁻¹U, V', Ṽ', D' or None).
    sylvester : PatternSylvester
        The factorization of (25)'s map (``(A + 𝓕'C2')ᵀ``, Λᵀ).
    ls : LeastSquaresSolution
        For the second-order term.
    forms : callable
        ``forms(Y, V, D) -> (primal, dual)`` in normalized signals (for the scale only).
    """
    p, discrete = pair.form.plant, pair.discrete
    A, B1, B2, C1, D1, C2, D2 = p.matrices
    P, Q, K, F, Rt = pair.P, pair.Q, pair.K_n, pair.F_n, pair.R_tilde
    St = pair.kal.R_tilde if discrete else np.eye(C2.shape[0])
    n = A.shape[0]
    T = np.eye(n) - X @ Y
    Bd = T @ B1 - X @ Vn @ D2
    Kd = K @ T + Un @ Y
    Cd = C1 @ T - D1 @ Un @ Y
    Fd = X @ Vn + T @ F
    if D is not None:
        Bd, Kd = Bd + B2 @ D @ D2, Kd - D @ C2
        Cd, Fd = Cd + D1 @ D @ C2, Fd - B2 @ D
    Ac, Af = A + B2 @ K, A + F @ C2
    Phi = Ac if discrete else np.eye(n)  # δ𝒦 = −R̃⁻¹B2ᵀδ𝒫Φ
    Psi = Af if discrete else np.eye(n)  # δ𝓕 = −Ψδ𝒬C2ᵀS̃⁻¹
    KdQ = Kd @ Q
    G_P = {
        "primal": Bd @ Bd.T - 2 * _sym(Phi @ T @ KdQ.T @ B2.T),
        "dual": Fd @ St @ Fd.T,
    }
    G_Q = {
        "primal": Kd.T @ Rt @ Kd,
        "dual": Cd.T @ Cd - 2 * _sym(C2.T @ Fd.T @ P @ T @ Psi),
    }
    if discrete:
        G_P["primal"] = G_P["primal"] + B2 @ (KdQ @ Kd.T) @ B2.T
        G_Q["dual"] = G_Q["dual"] + C2.T @ (Fd.T @ P @ Fd) @ C2
    riccati = _riccati_parts(plant, pair, Ac, Af, G_P, G_Q)
    # (25): Y Af − ΛY = Ṽ C2 with residual R_Y; at fixed Ṽ, V = Y𝓕 − Ṽ
    YAf, LY, VC = Y @ Af, Lam @ Y, Vt @ C2
    RY = VC - (YAf - LY)
    s25 = {
        "YAf": EPS * rss(Y, Af),
        "Af": sum_noise(rss(F, C2), A),
        "LY": EPS * rss(Lam, Y),
        "VC": EPS * rss(Vt, C2),
        "add": sum_noise(VC, YAf, LY),
    }
    BF = B1 + F @ D2
    N = Un - K @ X
    Z = C1 @ X + D1 @ Un
    G_Y = {
        "primal": -2 * X.T @ P @ Bd @ BF.T + 2 * N.T @ Rt @ KdQ,
        "dual": -2 * Z.T @ Cd @ Q,  # F_D = 𝓕 − XṼ − B2D does not depend on Y
    }
    evaluation = _evaluation_noise(P, Q, Rt, St, T, X, Y, Un, Vn, K, F, B1, B2, C1, D1, C2, D2)
    second = _least_squares_term(ls)
    out = []
    for which in ("primal", "dual"):
        H = sylvester.solve_transposed(G_Y[which].T, Lam).T  # H A_fᵀ − ΛᵀH = G_Y
        parts = dict(riccati[which])
        noise25 = _noise(
            (H, s25["YAf"]), (Y.T @ H, s25["Af"]), (H, s25["LY"]), (H, s25["VC"]), (H, s25["add"])
        )
        parts["(25)"] = (-float(np.sum(H * RY)), noise25)
        parts["evaluation"] = (0.0, evaluation[which])
        first = sum(f for f, _ in parts.values())
        noise = float(np.sqrt(sum(s * s for _, s in parts.values())))
        out.append(CostError(first, noise, second, parts))
    return tuple(out)


class RiccatiEffect:
    """The first-order effect of a computed Riccati solution's error on a cost.

    For the control-type equation with data (A, B, Q, R, S) in the user's signals and the
    computed solution P with closed loop ``Ā = A + BK``: the residual R̂ and its rounding
    noise N once, then for each gradient G = ∂cost/∂P the adjoint solution Z of
    ``ĀZ + ZĀᵀ = G`` (or ``ĀZĀᵀ − Z = G``) and ``(⟨Z, R̂⟩, ‖Z∘N‖_F)``.
    """

    def __init__(self, A, B, Q, R, S, P, Abar, *, discrete: bool) -> None:
        residual = _residual_dare if discrete else _residual_care
        self.R, self._noise = residual(A, B, Q, R, S, P)
        self.lyapunov = Lyapunov(Abar, discrete=discrete)

    def effect(self, G) -> tuple[float, float]:
        """``(first_order, noise)`` of the cost whose gradient with respect to P is G."""
        Z = self.lyapunov.solve(_sym(G))
        return float(np.sum(Z * self.R)), self._noise(Z)


def _riccati_parts(plant, pair, Ac, Af, G_P, G_Q):
    """``{form: {"𝒫": (ε, σ), "𝒬": (ε, σ)}}`` from the user-signal residuals."""
    A, B1, B2, C1, D1, C2, D2 = plant.matrices
    disc = pair.discrete
    lqr = RiccatiEffect(A, B2, C1.T @ C1, D1.T @ D1, C1.T @ D1, pair.P, Ac, discrete=disc)
    kal = RiccatiEffect(A.T, C2.T, B1 @ B1.T, D2 @ D2.T, B1 @ D2.T, pair.Q, Af.T, discrete=disc)
    return {w: {"𝒫": lqr.effect(G_P[w]), "𝒬": kal.effect(G_Q[w])} for w in ("primal", "dual")}


def _evaluation_noise(P, Q, Rt, St, T, X, Y, U, V, K, F, B1, B2, C1, D1, C2, D2) -> dict:
    """Standard deviation of the rounding of the primal and dual evaluations (cost.py),
    each intermediate's rounding weighted by the derivative of the form with respect to it
    (the direct term of (48d) is left out: a further sum of the same size)."""
    TB1, VD2, UY, KT = T @ B1, V @ D2, U @ Y, K @ T
    XVD2 = X @ VD2
    Bo, Ko = TB1 - XVD2, KT + UY
    C1T, D1UY, XV, TF = C1 @ T, D1 @ UY, X @ V, T @ F
    Co, Fo = C1T - D1UY, XV + TF
    gB, gK = 2 * P @ Bo, 2 * Rt @ Ko @ Q  # ∂primal/∂B_o, ∂primal/∂K_o
    gC, gF = 2 * Co @ Q, 2 * P @ Fo @ St  # ∂dual/∂C_o, ∂dual/∂F_o
    s_T = sum_noise(rss(X, Y), np.eye(len(T)))  # T = I − XY
    primal = _noise(
        (gB, EPS * rss(T, B1)), (-X.T @ gB, EPS * rss(V, D2)), (gB, EPS * rss(X, VD2)),
        (gB @ B1.T + K.T @ gK, s_T), (gK, EPS * rss(K, T)), (gK, EPS * rss(U, Y)),
        (gK @ T.T, EPS * rss(B2.T, P)),  # 𝒦 = −(B2ᵀ𝒫 + D1ᵀC1) as computed
        (gB, sum_noise(TB1, XVD2)), (gK, sum_noise(KT, UY)),
    )  # fmt: skip
    dual = _noise(
        (gC, EPS * rss(C1, T)), (-D1.T @ gC, EPS * rss(U, Y)), (gC, EPS * rss(D1, UY)),
        (C1.T @ gC + gF @ F.T, s_T), (gF, EPS * rss(X, V)), (gF, EPS * rss(T, F)),
        (gC, sum_noise(C1T, D1UY)), (gF, sum_noise(XV, TF)),
    )  # fmt: skip
    return {"primal": primal, "dual": dual}


def _least_squares_term(ls) -> float:
    """``‖J δθ‖²`` of a backward-stable least-squares solve (second order)."""
    s = ls.singular_values
    if s.size == 0 or not s[0] > 0:
        return 0.0
    kept = s[s > 1e-12 * s[0]]
    kappa = s[0] / kept[-1]
    r = float(np.linalg.norm(ls.residual))
    theta = np.linalg.norm(ls.Vtilde) + (0.0 if ls.D is None else np.linalg.norm(ls.D))
    return float((EPS * (s[0] * theta + r + kappa * r)) ** 2)
