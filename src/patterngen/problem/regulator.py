"""The regulator equation (9) and its dual (25): whole solution sets, without Kronecker.

    X Λ = A X + B2 U,   Π = Cp X + Dp U                                     (9)
    Λ Y = Y A + V C2                                                        (25)

Both are singular as Sylvester equations in X (resp. Y) when spec(A) ∩ spec(Λ) ≠ ∅, which
is the case of the paper's own cart–pendulum (SPEC-NOTES §3). We parametrize them through
a stabilizing feedback instead:

* (9): with ``U = K X + Ũ`` and ``A + B2 K`` Hurwitz, ``(A + B2 K) X − X Λ = −B2 Ũ`` fixes X
  uniquely from Ũ ∈ R^{n_u×r}; the Π-condition is then a small linear system in Ũ.
* (25): with ``V = Y F − Ṽ`` and ``A + F C2`` Hurwitz, ``Y (A + F C2) − Λ Y = Ṽ C2`` fixes Y
  uniquely from Ṽ ∈ R^{r×n_y}; every Ṽ gives a solution and every solution a Ṽ.

The same two substitutions solve the discrete-time equations, which have the same form
(:mod:`patterngen.design.theorem2`): there ``A + B2 K`` and ``A + F C2`` are Schur stable
(eigenvalues inside the unit circle) and Λ has none inside it, so the spectra are again
disjoint; the auxiliary gains then come from a DARE instead of a CARE.

The maps Ũ ↦ X and Ṽ ↦ Y are evaluated by :class:`~patterngen.linalg.PatternSylvester`:
O(r n³) work, O(n²) memory. A dense Kronecker formulation is kept only as the fallback
when ``(A, B2)`` is not stabilizable and as an independent check in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.linalg as sla

from .._arrays import as_matrix, frozen, relative_residual
from ..errors import (
    DetectabilityError,
    DimensionError,
    RegulatorInfeasibleError,
    RiccatiError,
    StabilizabilityError,
)
from ..linalg.riccati import care, dare
from ..linalg.sylvester import PatternSylvester
from ..timebase import require_same_timebase
from .pattern import TargetPattern
from .plant import AssumptionCheck, GeneralizedPlant

__all__ = [
    "DualRegulatorSolutionSet",
    "RegulatorSolutionSet",
    "dual_regulator_basis",
    "dual_regulator_residual",
    "regulator_residual",
    "solve_dual_regulator",
    "solve_regulator",
]

#: Largest relative residual of (9) accepted as "solvable".
FEASIBILITY_RTOL = 1e-8
#: Largest (n + n_u)·r for the dense Kronecker fallback.
KRON_MAX = 3000


@dataclass(frozen=True, repr=False)
class RegulatorSolutionSet:
    """Every solution of the regulator equation (9): ``(X, U) + span(basis)``.

    Attributes
    ----------
    X, U : (n, r), (n_u, r) ndarray
        The solution of minimum ‖U‖_F (Section II-C's suggestion); ties are broken by
        minimum ‖X‖_F.
    X_basis, U_basis : (k, n, r), (k, n_u, r) ndarray
        A basis of the homogeneous solutions, orthonormal in the stacked ``(X, U)``
        Frobenius inner product; ``k`` is the dimension of the solution set.
    residual : float
        Relative residual of (9) at ``(X, U)``.
    method : str
        ``"feedback"`` or ``"kron"``.
    plant : GeneralizedPlant
        The plant of (9).
    """

    X: np.ndarray
    U: np.ndarray
    X_basis: np.ndarray
    U_basis: np.ndarray
    residual: float
    method: str
    plant: GeneralizedPlant = field(compare=False)

    @cached_property
    def assumption_2i(self) -> AssumptionCheck:
        """Stabilizability of ``(A, [B2, −X])`` at the returned X (a Schur form of A, on
        first access: a design does not need it, since it holds whenever (A, B2) is
        stabilizable, which the Riccati solution of the design certifies)."""
        return self.plant.assumptions(self.X, only=("2(i)",)).checks[0]

    @property
    def dimension(self) -> int:
        """Dimension of the (affine) solution set."""
        return self.X_basis.shape[0]

    def __repr__(self) -> str:
        n, r = self.X.shape
        return (
            f"RegulatorSolutionSet(n={n}, r={r}, dimension={self.dimension}, "
            f"residual={self.residual:.1e}, method={self.method!r})"
        )

    def point(self, coefficients) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(X, U) + Σ_k c_k (X_k, U_k)``."""
        c = np.asarray(coefficients, dtype=float).reshape(self.dimension)
        return (
            self.X + np.tensordot(c, self.X_basis, 1),
            self.U + np.tensordot(c, self.U_basis, 1),
        )


def regulator_residual(plant: GeneralizedPlant, pattern: TargetPattern, X, U) -> dict[str, float]:
    """Relative residuals of the two equations of (9) at ``(X, U)``.

    Returns ``{"regulator": ..., "regulator_pi": ...}``; the second only when Π and Cp are
    both given.

    Examples
    --------
    >>> from patterngen.examples import double_integrator
    >>> plant, pattern, X, U = double_integrator()
    >>> regulator_residual(plant, pattern, X, U)["regulator"]
    0.0
    """
    X = as_matrix(X, "X", (plant.n, pattern.r))
    U = as_matrix(U, "U", (plant.n_u, pattern.r))
    A, B2, Lam = plant.A, plant.B2, pattern.Lam
    out = {"regulator": relative_residual(X @ Lam - A @ X - B2 @ U, (Lam, A, B2), (X, U))}
    if pattern.Pi is not None and plant.Cp is not None:
        Cp, Dp, Pi = plant.Cp, plant.Dp, pattern.Pi
        out["regulator_pi"] = relative_residual(Cp @ X + Dp @ U - Pi, (Cp, Dp), (X, U), Pi)
    return out


def solve_regulator(
    plant: GeneralizedPlant,
    pattern: TargetPattern,
    *,
    K: np.ndarray | None = None,
    method: str = "auto",
) -> RegulatorSolutionSet:
    """Solve the regulator equation (9) for its whole solution set.

    Parameters
    ----------
    plant : GeneralizedPlant
        Must carry ``Cp`` (and ``Dp``) when the pattern has Π.
    pattern : TargetPattern
        Without Π, only ``X Λ = A X + B2 U`` is imposed.
    K : (n_u, n) array_like, optional
        A gain with ``A + B2 K`` Hurwitz (e.g. the LQR gain 𝒦) — Schur stable for a
        discrete plant. Computed when omitted.
    method : {"auto", "feedback", "kron"}
        ``"feedback"`` is the O(r n³) parametrization of the module docstring; ``"kron"``
        the dense (n + n_u)r-column formulation; ``"auto"`` uses the first and falls back
        to the second when ``(A, B2)`` is not stabilizable.

    Returns
    -------
    RegulatorSolutionSet

    Raises
    ------
    RegulatorInfeasibleError
        If (9) has no solution; the message and ``.residual`` give the least-squares
        residual.
    DimensionError
        If Π is given but the plant has no Cp, or their rows differ.

    Examples
    --------
    >>> from patterngen.examples import double_integrator
    >>> plant, pattern, _, _ = double_integrator()
    >>> sol = solve_regulator(plant, pattern)
    >>> sol.X.round(12).tolist(), sol.U.round(12).tolist(), sol.dimension
    ([[1.0], [0.0]], [[0.0]], 0)
    """
    require_same_timebase(plant, pattern)
    A, B2 = plant.A, plant.B2
    n, nu, r = plant.n, plant.n_u, pattern.r
    if pattern.Pi is not None:
        if plant.Cp is None:
            raise DimensionError(
                "the pattern has Π but the plant has no Cp; give Cp (and Dp) "
                "or pass (X, U) directly"
            )
        if pattern.Pi.shape[0] != plant.n_p:
            raise DimensionError(
                f"matrix Pi has {pattern.Pi.shape[0]} rows but Cp has {plant.n_p}; both are n_p"
            )
    if method not in ("auto", "feedback", "kron"):
        raise ValueError(f"unknown method {method!r}; choose 'auto', 'feedback' or 'kron'")
    if method != "kron" and K is None:
        try:
            K = _riccati(plant)(A, B2, np.eye(n), name="auxiliary LQR for (9)").K
        except RiccatiError:
            if method == "feedback":
                raise
            method = "kron"
    if method == "kron":
        Lx, Lu, G, g = _kron_system(plant, pattern)
        used = "kron"
    else:
        Lx, Lu, G, g = _feedback_system(plant, pattern, np.asarray(K, dtype=float))
        used = "feedback"
    theta0, N = _affine_solution(G, g, pattern)
    theta = _min_norm_u(theta0, N, Lx, Lu)
    X = frozen((Lx @ theta).reshape(n, r))
    U = frozen((Lu @ theta).reshape(nu, r))
    basis = _orthonormal(np.vstack([Lx @ N, Lu @ N]))
    k = basis.shape[1]
    Xb = frozen(basis[: n * r].T.reshape(k, n, r))
    Ub = frozen(basis[n * r :].T.reshape(k, nu, r))
    res = max(regulator_residual(plant, pattern, X, U).values())
    if not res <= FEASIBILITY_RTOL:
        raise RegulatorInfeasibleError(
            f"regulator equation (9) has no solution: relative residual {res:.2e} of the "
            f"least-squares (X, U) exceeds {FEASIBILITY_RTOL:.0e}",
            residual=res,
        )
    return RegulatorSolutionSet(X, U, Xb, Ub, res, used, plant)


def _riccati(plant):
    """The Riccati solver of the plant's time base (CARE, or DARE in discrete time)."""
    return dare if plant.discrete else care


def _feedback_system(plant, pattern, K):
    """θ = vec(Ũ); X = Lx θ, U = Lu θ; Π-constraint G θ = g."""
    A, B2 = plant.A, plant.B2
    n, nu, r = plant.n, plant.n_u, pattern.r
    m = nu * r
    R = np.zeros((n, r, m))
    for i in range(nu):
        for j in range(r):
            R[:, j, i * r + j] = -B2[:, i]  # (A + B2K)X − XΛ = −B2 Ũ, Ũ = E_ij
    Xb = _sylvester(A + B2 @ K, pattern.Lam, "A + B2𝒦", "(A, B2)").solve(R)  # (n, r, m)
    Ub = np.einsum("un,nrm->urm", K, Xb) + np.eye(m).reshape(nu, r, m)  # U = K X + Ũ
    Lx = Xb.reshape(n * r, m)
    Lu = Ub.reshape(nu * r, m)
    if pattern.Pi is None:
        return Lx, Lu, np.zeros((0, m)), np.zeros(0)
    G = np.einsum("pn,nrm->prm", plant.Cp, Xb) + np.einsum("pu,urm->prm", plant.Dp, Ub)
    return Lx, Lu, G.reshape(plant.n_p * r, m), pattern.Pi.ravel()


def _kron_system(plant, pattern):
    """θ = [vec X; vec U] (row-major vec: vec(M X N) = (M ⊗ Nᵀ) vec X)."""
    n, nu, r = plant.n, plant.n_u, pattern.r
    if (n + nu) * r > KRON_MAX:
        raise RegulatorInfeasibleError(
            f"(A, B2) is not stabilizable and (n + n_u)·r = {(n + nu) * r} exceeds the dense "
            f"fallback limit {KRON_MAX}; give (X, U) directly",
            residual=float("nan"),
        )
    Ir = np.eye(r)
    top = np.hstack(
        [np.kron(np.eye(n), pattern.Lam.T) - np.kron(plant.A, Ir), -np.kron(plant.B2, Ir)]
    )  # X Λ − A X − B2 U = 0
    Lx = np.hstack([np.eye(n * r), np.zeros((n * r, nu * r))])
    Lu = np.hstack([np.zeros((nu * r, n * r)), np.eye(nu * r)])
    if pattern.Pi is None:
        return Lx, Lu, top, np.zeros(n * r)
    bottom = np.hstack([np.kron(plant.Cp, Ir), np.kron(plant.Dp, Ir)])
    return Lx, Lu, np.vstack([top, bottom]), np.concatenate([np.zeros(n * r), pattern.Pi.ravel()])


def _sylvester(M, Lam, closed: str, pair: str) -> PatternSylvester:
    """PatternSylvester(M, Λ), its overlap error as the assumption it means.

    M is a closed loop that the Riccati checks called stable; a numerical overlap with
    eig(Λ) ⊂ closed right half-plane means it is stable only to rounding: the pair is
    nearly not stabilizable (detectable) at a mode of the pattern.
    """
    try:
        return PatternSylvester(M, Lam)
    except np.linalg.LinAlgError as e:
        control = pair == "(A, B2)"
        error = StabilizabilityError if control else DetectabilityError
        raise error(
            f"{pair} is numerically not {'stabilizable' if control else 'detectable'}"
            f" at a mode of the pattern: the stabilized {closed} keeps an eigenvalue within "
            f"rounding of an eigenvalue of Λ ({e}); make that mode better controllable "
            "(observable), or scale the plant",
            assumption="3(ii)",
            matrix=pair,
        ) from e


def _affine_solution(G, g, pattern):
    """Least-squares θ0 of G θ = g and an orthonormal basis N of null(G)."""
    d = G.shape[1]
    if G.shape[0] == 0:
        return np.zeros(d), np.eye(d)
    Uu, s, Vt = sla.svd(G, full_matrices=True)
    tol = max(G.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0) * 100
    rank = int(np.sum(s > tol))
    theta0 = Vt[:rank].T @ ((Uu[:, :rank].T @ g) / s[:rank])
    return theta0, Vt[rank:].T


def _min_norm_u(theta0, N, Lx, Lu):
    """Minimize ‖U‖_F over θ0 + N α, then ‖X‖_F over the minimizers."""
    if N.shape[1] == 0:
        return theta0
    Mu = Lu @ N
    alpha, *_ = sla.lstsq(Mu, -(Lu @ theta0))
    theta = theta0 + N @ alpha
    _, s, Vt = sla.svd(Mu, full_matrices=True)
    tol = max(Mu.shape) * np.finfo(float).eps * (s[0] if s.size else 1.0) * 100
    null = Vt[int(np.sum(s > tol)) :].T  # directions that leave U unchanged
    if null.shape[1]:
        beta, *_ = sla.lstsq(Lx @ N @ null, -(Lx @ theta))
        theta = theta + N @ null @ beta
    return theta


def _orthonormal(H):
    if H.shape[1] == 0:
        return H
    Q, s, _ = sla.svd(H, full_matrices=False)
    tol = max(H.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0) * 100
    return Q[:, : int(np.sum(s > tol))]


# ----------------------------------------------------------------------------- dual (25)
def dual_regulator_basis(A, C2, Lam, F, *, solver: bool = False):
    """The map Ṽ ↦ Y of SPEC-NOTES §3 on the unit basis of Ṽ ∈ R^{r×n_y}.

    Returns ``Yb`` of shape ``(r·n_y, r, n)`` with ``Yb[i·n_y + j]`` the unique solution of
    ``Y (A + F C2) − Λ Y = E_ij C2``; for any Ṽ, ``Y = Σ Ṽ_ij Yb[i·n_y + j]`` and
    ``V = Y F − Ṽ`` solve (25). With ``solver``, ``(Yb, S)`` where S is the
    :class:`~patterngen.linalg.PatternSylvester` of ``(A + F C2)ᵀ Yᵀ − Yᵀ Λᵀ = R``.
    """
    n, r, ny = A.shape[0], Lam.shape[0], C2.shape[0]
    R = np.zeros((n, r, r * ny))
    for i in range(r):
        for j in range(ny):
            R[:, i, i * ny + j] = C2[j, :]  # (A+FC2)ᵀ Yᵀ − Yᵀ Λᵀ = C2ᵀ Ṽᵀ, Ṽ = E_ij
    S = _sylvester((A + F @ C2).T, Lam.T, "A + 𝓕C2", "(C2, A)")
    Yb = np.transpose(S.solve(R), (2, 1, 0))  # (n, r, m) = Yᵀ
    return (Yb, S) if solver else Yb


def dual_regulator_residual(A, C2, Lam, Y, V) -> float:
    """Relative residual of (25), ``Λ Y − Y A − V C2``."""
    return relative_residual(Lam @ Y - Y @ A - V @ C2, (Lam, A, C2), (Y, V))


@dataclass(frozen=True)
class DualRegulatorSolutionSet:
    """Every solution of (25): ``span{(Y_k, V_k)}``, a subspace of dimension r·n_y.

    Attributes
    ----------
    Y_basis, V_basis : (r·n_y, r, n), (r·n_y, r, n_y) ndarray
        A basis, orthonormal in the stacked ``(Y, V)`` Frobenius inner product.
    F : (n, n_y) ndarray
        The output injection (``A + F C2`` Hurwitz) used for the parametrization.
    residual : float
        Largest relative residual of (25) over the basis.
    """

    Y_basis: np.ndarray
    V_basis: np.ndarray
    F: np.ndarray
    residual: float

    @property
    def dimension(self) -> int:
        """Dimension of the solution set (r·n_y)."""
        return self.Y_basis.shape[0]


def solve_dual_regulator(
    plant: GeneralizedPlant, pattern: TargetPattern, *, F=None
) -> DualRegulatorSolutionSet:
    """Solve the dual regulator equation (25), ``Λ Y = Y A + V C2``, for its solution set.

    Correct when spec(A) ∩ spec(Λ) ≠ ∅: Y is never obtained by inverting ``Y ↦ ΛY − YA``.

    Parameters
    ----------
    F : (n, n_y) array_like, optional
        An output injection with ``A + F C2`` Hurwitz (Schur stable for a discrete plant);
        the Kalman-type gain of ``care(Aᵀ, C2ᵀ, I)`` (``dare`` in discrete time) when
        omitted (needs ``(C2, A)`` detectable).

    Examples
    --------
    >>> from patterngen.examples import double_integrator
    >>> plant, pattern, _, _ = double_integrator()
    >>> sol = solve_dual_regulator(plant, pattern)
    >>> sol.dimension, sol.residual < 1e-12
    (1, True)
    """
    require_same_timebase(plant, pattern)
    A, C2, Lam = plant.A, plant.C2, pattern.Lam
    if F is None:
        F = _riccati(plant)(A.T, C2.T, np.eye(plant.n), name="auxiliary Kalman filter for (25)")
        F = F.K.T
    F = as_matrix(F, "F", (plant.n, plant.n_y))
    Yb = dual_regulator_basis(A, C2, Lam, F)
    m = Yb.shape[0]
    Vt = np.eye(m).reshape(m, pattern.r, plant.n_y)
    Vb = Yb @ F - Vt  # V = Y F − Ṽ
    basis = _orthonormal(np.vstack([Yb.reshape(m, -1).T, Vb.reshape(m, -1).T]))
    k = basis.shape[1]
    Yo = basis[: pattern.r * plant.n].T.reshape(k, pattern.r, plant.n)
    Vo = basis[pattern.r * plant.n :].T.reshape(k, pattern.r, plant.n_y)
    res = max((dual_regulator_residual(A, C2, Lam, Yo[i], Vo[i]) for i in range(k)), default=0.0)
    return DualRegulatorSolutionSet(frozen(Yo), frozen(Vo), frozen(F), res)
