"""Corollary 1: the optimal state feedback (y = x), its full-information form, and (49).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Corollary 1, Appendix E and
Section IV-B.

The measurement is the state, ``y = x``: only ``(A, B1, B2, C1, D1)`` of the plant and
``(X, U)`` are used; the plant's ``C2`` and ``D2`` are ignored. The returned controller
is a ``StateSpace`` from x to u. It is verified on the plant with ``C2 = I``, ``D2 = 0``
(:func:`state_feedback_plant`). D1 must have full column rank (a regular plant's input
channel); with ``D1ᵀD1 ≠ I`` or ``D1ᵀC1 ≠ 0`` the LQR equation is solved with
``R_u = D1ᵀD1`` and the cross term ``C1ᵀD1``, so 𝒦 = −R_u⁻¹(B2ᵀ𝒫 + D1ᵀC1) and 𝒫 is still
the observability Gramian of (C1 + D1𝒦, A + B2𝒦), which is all the argument below uses.
(A, B2) must be stabilizable and Assumption 3(i)'s LQR pair detectable.

**The rank-deficient case.** Corollary 1 writes ``Y = (Xᵀ𝒫X)⁻¹Xᵀ𝒫``, which needs
``Xᵀ𝒫X`` invertible; it is singular for Table I's patterns with a zero column in X. From
Appendix E, for a controller (10) with y = x the cost is bounded below by
``tr((TB1)ᵀ𝒫(TB1))``, ``T = I − XY``, and, for y = x, (25) reads ``ΛY = YA + V``: it
defines V for every Y, so Y is free. Factor ``𝒫 = LLᵀ`` and put ``M = LᵀX``, ``b = LᵀB1``:

    tr((TB1)ᵀ𝒫(TB1)) = ‖b − M (Y B1)‖²_F,

a linear least-squares problem in ``Y B1`` whose normal equations
``Xᵀ𝒫X (YB1) = Xᵀ𝒫B1`` are consistent for every rank of ``Xᵀ𝒫X``. Its minimum is
``‖(I − MM⁺)b‖²_F = tr(B1ᵀ𝒫ₓB1)`` with

    𝒫ₓ = L (I − MM⁺) Lᵀ = 𝒫 − 𝒫X (Xᵀ𝒫X)⁺ Xᵀ𝒫     (M⁺ = (MᵀM)⁺Mᵀ),

attained, for every B1, by ``Y = M⁺Lᵀ = (Xᵀ𝒫X)⁺Xᵀ𝒫``: the paper's formula with the
pseudo-inverse, to which it reduces when ``Xᵀ𝒫X`` is invertible. Rows of Y along
``null(Xᵀ𝒫X)`` get the minimum-norm value 0: those components of ξ do not move the plant.
The bound is attained, not only approached: with ``ξ = Yx − η`` the controller below gives

    ξ̇ = Λξ + Y B1 w,   χ̇ = (A + B2𝒦)χ + T B1 w,   z = (C1 + D1𝒦)χ + Z ξ,   χ = x − Xξ,

(using ``AX + B2U = XΛ``, ``V = ΛY − YA``), so 𝔉_s = (C1 + D1𝒦)(sI − A − B2𝒦)⁻¹TB1 and
γ = tr((TB1)ᵀ𝒫(TB1)), 𝒫 being the observability Gramian of (C1 + D1𝒦, A + B2𝒦). No step
used the invertibility of Y X, T or Xᵀ𝒫X.

The controller of Corollary 1 (η-form) and its full-information form:

    η̇ = Λη + Y B2 u − V x,   u = (U − 𝒦X)(Yx − η) + 𝒦x,        (Corollary 1)
    ξ̇ = Λξ + Y B1 w,         u = Uξ + 𝒦(x − Xξ)                  (full information)

and the non-optimal (49), ``ξ̇ = Λξ, u = Uξ + 𝒦(x − Xξ)``, of cost ``tr(B1ᵀ𝒫B1)``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg as sla

from .._arrays import frozen
from ..analysis.transient import transient_cost
from ..errors import DetectabilityError
from ..linalg.riccati import care
from ..problem.normalize import require_regular
from ..problem.plant import GeneralizedPlant, state_feedback_plant
from ..problem.regulator import dual_regulator_residual
from ..timebase import require_continuous
from .accuracy import cost_floor, independent_check, warn_inaccurate
from .common import check_types, named_controller, resolve_xu
from .result import DesignResult, generator_fields
from .theorem2.accuracy import COVER, RiccatiEffect
from .theorem2.riccati import RESIDUAL_ACCEPT

__all__ = [
    "controller_49",
    "design_state_feedback",
    "full_information",
    "full_information_plant",
    "state_feedback_plant",
]


def full_information_plant(plant: GeneralizedPlant) -> GeneralizedPlant:
    """The plant with ``y = col(x, w)``, on which :func:`full_information` is evaluated."""
    n, nw = plant.n, plant.n_w
    C2 = np.vstack([np.eye(n), np.zeros((nw, n))])
    return dataclasses.replace(plant, C2=C2, D2=np.vstack([np.zeros((n, nw)), np.eye(nw)]))


def design_state_feedback(
    plant,
    pattern,
    X=None,
    U=None,
    *,
    verify: str = "structure",
    riccati_backend: str = "scipy",
) -> DesignResult:
    """Corollary 1: the optimal state feedback; see :func:`patterngen.design`.

    The result is always evaluated by :func:`~patterngen.transient_cost` on
    :func:`state_feedback_plant` (``verification == "full"``; ``"structure"`` when that
    evaluation could not certify the loop's stability on its own, see
    :func:`~patterngen.design.accuracy.independent_check`). Its controller is a
    ``StateSpace`` from x (inputs ``x[i]``) to u with states ``eta[j]``. ``P``, ``K`` are
    𝒫, 𝒦 of (47); ``Q`` and ``F`` are None (there is no filter); ``Vtilde`` is zero (no
    output injection: the generator is driven by ``−V x + Y B2 u``); ``W = Y B1``.
    ``details`` holds ``cost_49 = tr(B1ᵀ𝒫B1)``, the cost of (49), and ``cost_reduction``,
    ``cost_49 − γ*``.

    Examples
    --------
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> res = pg.design(plant, pattern, X=X, U=U, method="state-feedback")
    >>> round(res.cost, 9), round(res.details["cost_49"], 9)  # 1/√2, and √2 for (49)
    (0.707106781, 1.414213562)
    """
    check_types(plant, pattern)
    require_continuous(plant, "state-feedback route (Corollary 1)")
    if verify not in ("structure", "full"):
        raise ValueError(f"verify should be 'structure' or 'full', got {verify!r}")
    X, U, reg = resolve_xu(plant, pattern, X, U)
    sf = state_feedback_plant(plant)
    report = sf.assumptions(X)
    require_regular(plant, which=("D1",))
    for check in report.checks:  # what y = x needs; C2, D2 of the plant are not used
        lqr_3i = check.label == "3(i)" and check.error is DetectabilityError
        if lqr_3i or check.matrix in ("(A, B2)", "(A, [B2, −X])"):
            check.raise_if_failed()
    A, B1, B2, C1, D1, Lam = plant.A, plant.B1, plant.B2, sf.C1, sf.D1, pattern.Lam
    R, S = (None, None) if report.holds("3(iii)") else (D1.T @ D1, C1.T @ D1)
    name = "Riccati equation (47) for 𝒫"  # its residual enters the error model below
    lqr = care(A, B2, C1.T @ C1, R, S, backend=riccati_backend, rtol=RESIDUAL_ACCEPT, name=name)
    P, K = lqr.P, lqr.K  # 𝒦 = −R_u⁻¹(B2ᵀ𝒫 + D1ᵀC1), = −B2ᵀ𝒫 under Assumption 3(iii)
    Y, Px = optimal_Y(P, X)
    V = Lam @ Y - Y @ A  # Corollary 1: V := ΛY − YA, i.e. (25) with C2 = I
    cost = float(np.sum(B1 * (Px @ B1)))  # γ* = tr(B1ᵀ𝒫ₓB1) ≥ 0 (𝒫ₓ ⪰ 0 by construction)
    cost_49 = float(np.sum(B1 * (P @ B1)))  # (49): tr(B1ᵀ𝒫B1)
    controller = _eta_controller(plant, pattern, X, U, Y, V, K)
    # the formula's own error: 𝒫's through δ𝒫ₓ = Π δ𝒫 Πᵀ, Π = I − YᵀXᵀ (theorem2/accuracy.py)
    Pi = np.eye(plant.n) - Y.T @ X.T
    Rm = np.eye(plant.n_u) if R is None else R
    Sm = np.zeros((plant.n, plant.n_u)) if S is None else S
    first, noise = RiccatiEffect(A, B2, C1.T @ C1, Rm, Sm, P, A + B2 @ K, discrete=False).effect(
        Pi.T @ B1 @ B1.T @ Pi
    )
    error = abs(first) + COVER * noise
    # and the independent evaluation of the returned controller (always)
    tc = transient_cost(sf, pattern, controller, X=X)
    floor = cost_floor(cost_49)
    accuracy, gap = independent_check("Corollary 1", cost, error, tc, floor)
    warn_inaccurate(accuracy, cost, floor, "Corollary 1", stacklevel=3)
    residuals = {
        "riccati_P": lqr.residual,
        **reg,
        "dual_regulator": dual_regulator_residual(A, np.eye(plant.n), Lam, Y, V),
    }
    Lam_eigs = pattern.eigenvalues()
    if gap is not None:  # None: the evaluation could not certify the loop (inconclusive)
        residuals["cost_independent"] = gap
    return DesignResult(
        plant=plant,
        pattern=pattern,
        method="state-feedback",
        cost=cost,
        # no output injection; ρ_o = Y B1 w_o (Corollary 1)
        **generator_fields(plant, X, U, Y, V, np.zeros((pattern.r, plant.n)), Y @ B1),
        P=P,
        K=K,
        controller=controller,
        verification="full" if gap is not None else "structure",
        # ζ = Yx − η obeys ζ̇ = Λζ + Y B1 w, and ẋ = (A + B2𝒦)x + B2(U − 𝒦X)ζ: the
        # spectrum is eig(Λ) ∪ eig(A + B2𝒦), and ρ = ζ = [Y, −I] col(x, η)
        closed_loop_poles=frozen(np.concatenate([Lam_eigs, lqr.closed_loop_eigenvalues])),
        Y_cl=frozen(np.hstack([Y, -np.eye(pattern.r)])),
        residuals=residuals,
        details={"cost_49": cost_49, "cost_reduction": cost_49 - cost},
        accuracy=accuracy,
    )


def optimal_Y(P, X):
    """``Y = (Xᵀ𝒫X)⁺Xᵀ𝒫`` and ``𝒫ₓ = 𝒫 − 𝒫X(Xᵀ𝒫X)⁺Xᵀ𝒫``, rank-safe (module docstring).

    Computed as ``Y = M⁺Lᵀ`` with ``𝒫 = LLᵀ``, ``M = LᵀX``, never forming ``(Xᵀ𝒫X)⁻¹``.

    Examples
    --------
    A zero column of X gives a zero row of Y:

    >>> Y, Px = optimal_Y(np.diag([2.0, 1.0]), np.array([[1.0, 0.0], [0.0, 0.0]]))
    >>> Y.round(12).tolist(), Px.round(12).tolist()
    ([[1.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]])
    """
    w, E = np.linalg.eigh((P + P.T) / 2)
    w = np.clip(w, 0.0, None)
    L = E * np.sqrt(w)[None, :]  # 𝒫 = L Lᵀ (𝒫 ⪰ 0 may be singular)
    M = L.T @ X
    Mp = sla.pinv(M, rtol=1e-12)
    Y = Mp @ L.T
    R = (np.eye(M.shape[0]) - M @ Mp) @ L.T  # (I − MM⁺) is an orthogonal projector
    return Y, R.T @ R  # 𝒫ₓ = L(I − MM⁺)Lᵀ = Rᵀ R ⪰ 0


def _eta_controller(plant, pattern, X, U, Y, V, K):
    """Corollary 1's controller from x to u, states η (u substituted into η̇)."""
    N = U - K @ X  # U − 𝒦X
    Dk = N @ Y + K  # u = (U − 𝒦X)(Yx − η) + 𝒦x
    Ck = -N
    Ak = pattern.Lam - Y @ plant.B2 @ N  # η̇ = Λη + Y B2 u − V x
    Bk = Y @ plant.B2 @ Dk - V
    states = (("eta", pattern.r),)
    return named_controller(
        (Ak, Bk, Ck, Dk), plant, states, "state_feedback_corollary_1", measured="x"
    )


def full_information(result: DesignResult):
    """The full-information form of Corollary 1: ``ξ̇ = Λξ + Y B1 w``, ``u = Uξ + 𝒦(x − Xξ)``.

    A ``StateSpace`` from ``col(x, w)`` (inputs ``x[i]``, ``w[k]``) to u with states
    ``xi[j]``; evaluate it on :func:`full_information_plant`.

    Examples
    --------
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> res = pg.design(plant, pattern, X=X, U=U, method="state-feedback")
    >>> tc = pg.transient_cost(full_information_plant(plant), pattern, full_information(res))
    >>> bool(abs(tc.cost - res.cost) < 1e-9)
    True
    """
    import control

    if result.K is None or result.method != "state-feedback":
        raise ValueError("full_information() needs the result of method='state-feedback'")
    plant, pattern = result.plant, result.pattern
    n, nw = plant.n, plant.n_w
    K, X, U, Y = result.K, result.X, result.U, result.Y
    return control.ss(
        pattern.Lam,
        np.hstack([np.zeros((pattern.r, n)), Y @ plant.B1]),
        U - K @ X,
        np.hstack([K, np.zeros((plant.n_u, nw))]),
        inputs=[f"x[{i}]" for i in range(n)] + [f"w[{k}]" for k in range(nw)],
        outputs=[f"u[{k}]" for k in range(plant.n_u)],
        states=[f"xi[{j}]" for j in range(pattern.r)],
        name="full_information_corollary_1",
    )


def controller_49(plant, pattern, X, U, K):
    """The non-optimal state feedback (49), ``ξ̇ = Λξ``, ``u = Uξ + 𝒦(x − Xξ)``, from x to u.

    Its transient cost is ``tr(B1ᵀ𝒫B1)`` (Section IV-B): the Λ-modes are not excited.
    """
    import control

    return control.ss(
        pattern.Lam,
        np.zeros((pattern.r, plant.n)),
        U - K @ X,
        K,
        inputs=[f"x[{i}]" for i in range(plant.n)],
        outputs=[f"u[{k}]" for k in range(plant.n_u)],
        states=[f"xi[{j}]" for j in range(pattern.r)],
        name="state_feedback_49",
    )
