"""Robust pattern generation: pattern modes that stay in place when the plant is not the model.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866: Lemma 2's decoupling, Theorem 2
and its sampled-data counterpart (:mod:`patterngen.design.theorem2`). Issue 19.

The controller (48) converges to the pattern only for the exact plant: a perturbed plant
moves the closed loop's Λ modes and the pattern decays or grows. Here robustness is a
design input — the least transient cost subject to the pattern modes not moving, to first
order, along the uncertainty directions the user names (``pg.design(...,
robust_to=[...])``, a direction ``{"A": δA, "B2": δB2, "C2": δC2}`` per uncertain
parameter, e.g. from :func:`uncertainty_directions`).

**Theorem (first-order drift).** Let K̊ = (A_K, B_K, C_K, D_K) be any admissible controller
(Definition 1; D_K = 0 in continuous time, any D_K in discrete time, e.g. (48d)) with
regulator solution (X, U) of (9) and dual solution (Y, V) of (25) given by its
eigenvectors as below. For the plant A + εδA, B2 + εδB2, C2 + εδC2 (the controller fixed)
the r closed-loop eigenvalues near eig(Λ) are those of

    Λ(ε) = Λ + ε Δ + O(ε²),      Δ = Y δA X + Y δB2 U + V δC2 X,

up to a similarity. Perturbations of B1, C1, D1, D2 do not move them.

*Proof.* The closed-loop matrix is ``A_cl = [[A + B2 D_K C2, B2 C_K], [B_K C2, A_K]]``.
Admissibility (Lemma 2's decoupling) gives a right basis ``X_cl = col(X, X_κ)`` of the
pattern modes, ``A_cl X_cl = X_cl Λ``, and the dual left basis ``Y_cl = [Y, Y_κ]``,
``Y_cl A_cl = Λ Y_cl``, ``Y_cl X_cl = I`` (for (48) and (48d): X_κ = col(X, I),
Y_κ = [−Y, I]). The first block row of the right equation is
``AX + B2 (D_K C2 X + C_K X_κ) = XΛ``, i.e. (9) with ``U = D_K C2 X + C_K X_κ``; the first
block column of the left one is ``YA + (Y B2 D_K + Y_κ B_K) C2 = ΛY``, i.e. (25) with
``V = Y B2 D_K + Y_κ B_K`` (= Y_κ B_K when D_K = 0). The pattern modes are separated from
the others (those are stable, Λ's are not), so the invariant subspace is analytic in ε
(Stewart & Sun, *Matrix Perturbation Theory*, Thm. V.2.7): there is X_cl(ε) = X_cl + O(ε)
with ``A_cl(ε) X_cl(ε) = X_cl(ε) Λ(ε)``, normalized by ``Y_cl X_cl(ε) = I``, so that
``Λ(ε) = Y_cl A_cl(ε) X_cl(ε)``. Differentiating at 0 and using ``Y_cl A_cl = ΛY_cl``,
``Y_cl X_cl'(0) = 0``: ``Λ'(0) = Y_cl δA_cl X_cl`` with
``δA_cl = [[δA + δB2 D_K C2 + B2 D_K δC2, δB2 C_K], [B_K δC2, 0]]``, hence

    Y_cl δA_cl X_cl = YδAX + YδB2 (D_K C2 X + C_K X_κ) + (Y B2 D_K + Y_κ B_K) δC2 X
                    = Y δA X + Y δB2 U + V δC2 X.

(Another normalization changes Λ(ε) by a similarity I + O(ε), which leaves its
eigenvalues and characteristic polynomial unchanged.) Nothing used the time base: the
same holds for the discrete loop (eigenvalues of modulus ≥ 1 on Λ, < 1 elsewhere), with V
from (25) whatever the direct term. B1, C1, D1, D2 do not appear in A_cl. ∎

The formula was checked on random continuous and sampled-data designs (the direct term
of (48d) up to ‖D‖ ≈ 1.8): the measured eigenvalues of the perturbed loop minus those of
Λ + εΔ scale as ε² (10⁻² of the first-order drift at ε = 10⁻³, 10⁻⁴ at 10⁻⁵).

**Corollary (invariance, SPEC-NOTES §10).** Let Λ's spectral cluster at λ have
multiplicity m, bases Q, L (L Q = I) and ``LΛQ = λI + N``; its first-order block is
D = L Δ Q (:mod:`~patterngen.design.theorem2.robust.constraints`). If the cluster is semisimple
(N = 0), its eigenvalues are λ + ε eig(D) + O(ε²): **D = 0 makes them move at O(ε²)**
(the characteristic-polynomial equations would fix only tr D, which for m > 1 allows an
O(ε) splitting). If it is a Jordan block of size m, the first-order part of its local
characteristic polynomial is −ε Σ_j (s − λ)^{m−1−j} tr(N^j D): **tr(N^j D) = 0 for all j
makes every coefficient O(ε²)**, so the eigenvalues move at O(ε^{2/m}) instead of
O(ε^{1/m}) (the roots of a monic polynomial O(δ) from (s − λ)^m lie within O(δ^{1/m})).
These are the equations imposed; over all clusters they contain the global
characteristic-polynomial equations tr(B_k Δ) = 0 (Faddeev–LeVerrier).

**Corollary (the robust optimum is one least squares).** Theorem 2's proof bounds the
cost of every admissible controller below by ϱ(Y, V) of its own (Y, V) (for fixed (X, U);
discrete: min over D of ϱ_d), with equality for (48) at that (Y, V). By the theorem the
first-order drift depends on the controller only through (X, U, Y, V). So the least cost
over all admissible controllers whose modes are first-order invariant is the minimum of
the convex quadratic ϱ over the solution set of (25) — linear in θ (Ṽ, and D in discrete
time) — intersected with the linear equations above: one equality-constrained least
squares (:mod:`~patterngen.design.theorem2.robust.solve`), attained by (48) (or (48d)) at its
solution. Since (Y, V) = (0, 0) meets every equation (the classical regulator, whose
generator is an open-loop exosystem), the constrained set is never empty; a request whose
independent equations are at least as many as the r·n_y free parameters leaves nothing
else and is refused (:class:`~patterngen.errors.RobustnessError`). With
``robust_weight=μ`` the drift is penalized instead (a trade-off,
:func:`patterngen.parallel.tradeoff.robust_tradeoff`).

**Problem 1** (``xu="optimal"``). The equations are bilinear in (X, U) and (Y, V). For
fixed (X, U) the robust γ*(X, U) is the constrained least squares above; the search over
the solution set of (9) (:mod:`patterngen.design.problem1`) minimizes it with the
constrained envelope gradient ``∂ϱ/∂(X, U) + λᵀ ∂(C θ)/∂(X, U)``, λ the Lagrange
multipliers of the constrained least squares (:mod:`~patterngen.design.theorem2.robust.problem1`),
and every end point is a full, verified robust design.

Everything is verified as a nominal design is (residual of (25), primal = dual ϱ,
stationarity — here projected onto the constraints —, the independent transient_cost),
plus the report's recomputation of the drift from the returned (Y, V)
(:mod:`~patterngen.design.theorem2.robust.report`). ``tests/test_robust.py`` checks what the
derivation does not: the measured eigenvalues of the perturbed loops (second order), and
the cost against a constrained optimum found by minimizing the independent
transient_cost over an independent parametrization.
"""

from ....problem.uncertainty import Direction, uncertainty_directions, validate_directions
from .report import DirectionDrift, RobustnessReport
from .solve import RobustProblem, robust_problem

__all__ = [
    "Direction",
    "DirectionDrift",
    "RobustProblem",
    "RobustnessReport",
    "robust_problem",
    "uncertainty_directions",
    "validate_directions",
]
