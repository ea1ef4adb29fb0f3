"""The steady state (11) that the theory predicts after each impulse, in both time bases.

After an impulse the closed loop converges to its Λ-eigenspace, ``x_cl(t) → X_cl ξ_o(t)``
with ``ξ_o = e^{Λ(t − t_k)} ρ_o`` (continuous) or ``ξ_o(k) = Λ^{k − k_j} ρ_o`` (discrete),
``ρ_o`` from the left eigenvectors Y_cl (7). The closed-loop eigenvectors come from
:func:`~patterngen.check_admissible` or are given (:func:`eigenvectors_48` for (48)) and
checked; the simulators (:mod:`.linear`, :mod:`.discrete`) call this module and nothing
here calls them.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .._arrays import as_matrix, frozen
from .._inputs import GRID_RTOL, time_grid
from ..analysis import check_admissible
from ..errors import AdmissibilityError, DimensionError
from .result import SteadyState

__all__ = [
    "EIGEN_RTOL",
    "closed_loop_eigenvectors",
    "eigenvectors_48",
    "predict_steady_state",
    "predict_steady_state_discrete",
]

#: Relative residual above which user-given closed-loop eigenvectors are rejected.
EIGEN_RTOL = 1e-8


def eigenvectors_48(X, Y) -> tuple[np.ndarray, np.ndarray]:
    """``(X_cl, Y_cl)`` of the closed loop with the controller (48), states ``col(x, x̂, ξ)``.

    ``X_cl = col(X, X, I)`` and ``Y_cl = [Y, −Y, I]`` (Section IV: right eigenvector
    col(X, I, 0) and left eigenvector row(0, I, Y) in the coordinates (x̂, ξ, e)), for any
    (48) whose generator gain Ṽ and Y satisfy ``Y(A + 𝓕C2) − ΛY = ṼC2``; in particular
    ``Y = 0`` for the classical regulator Ṽ = 0 of Section V-C. Then
    ``ρ_o = Y_cl x_cl(t_k⁺)`` is Theorem 2's ``(YB1 + VD2)w_o + Y(x − x̂) + ξ`` at ``t_k⁻``.

    Examples
    --------
    >>> Xcl, Ycl = eigenvectors_48(np.ones((2, 1)), np.zeros((1, 2)))
    >>> Xcl.ravel().tolist(), Ycl.ravel().tolist()
    ([1.0, 1.0, 1.0, 1.0, 1.0], [0.0, 0.0, -0.0, -0.0, 1.0])
    """
    X, Y = np.asarray(X, dtype=float), np.asarray(Y, dtype=float)
    r = X.shape[1]
    return np.vstack([X, X, np.eye(r)]), np.hstack([Y, -Y, np.eye(r)])


def closed_loop_eigenvectors(plant, pattern, controller, X, eigenvectors, Acl):
    """``(X_cl, Y_cl)``: given ``eigenvectors`` checked against ``Acl``, or those of
    :func:`~patterngen.check_admissible` (AdmissibilityError when there are none)."""
    if eigenvectors is None:
        report = check_admissible(plant, pattern, controller, X=X)
        if not report.admissible:
            raise AdmissibilityError(
                f"no steady state to predict: the controller is not admissible ({report.reason})"
            )
        return report.X_cl, report.Y_cl
    N, r, Lam = Acl.shape[0], pattern.r, pattern.Lam
    try:
        Xcl, Ycl = eigenvectors
    except (TypeError, ValueError) as e:
        raise DimensionError("eigenvectors should be a pair (X_cl, Y_cl)") from e
    Xcl = as_matrix(Xcl, "X_cl", (N, r), hint="X_cl is (n + n_K) × r")
    Ycl = as_matrix(Ycl, "Y_cl", (r, N), hint="Y_cl is r × (n + n_K)")
    scale = max(1.0, float(np.linalg.norm(Acl)) + float(np.linalg.norm(Lam)))
    checks = {
        "A_cl X_cl = X_cl Λ": np.linalg.norm(Acl @ Xcl - Xcl @ Lam) / (scale * np.linalg.norm(Xcl)),
        "Y_cl A_cl = Λ Y_cl": np.linalg.norm(Ycl @ Acl - Lam @ Ycl) / (scale * np.linalg.norm(Ycl)),
        "Y_cl X_cl = I": np.linalg.norm(Ycl @ Xcl - np.eye(r)) / np.sqrt(r),
    }
    for what, res in checks.items():
        if not res <= EIGEN_RTOL:
            raise AdmissibilityError(
                f"eigenvectors: {what} fails for this closed loop (relative residual {res:.1e})"
            )
    return Xcl, Ycl


def predict_steady_state(Lam, X, rho_o, t, *, t_k: float = 0.0) -> SteadyState:
    """The target (11) ``ξ_o = e^{Λ(t − t_k)} ρ_o``, ``x = X ξ_o`` on the samples ``t ≥ t_k``.

    ``t`` must be a uniform grid; one matrix exponential, then repeated multiplication.

    Examples
    --------
    >>> ss = predict_steady_state([[0.0, 1.0], [0.0, 0.0]], [[1.0, 0.0]], [2.0, 0.5],
    ...                           np.linspace(0, 4, 5), t_k=1.0)
    >>> ss.t.tolist(), ss.x[:, 0].tolist()  # 2 + 0.5 (t − 1)
    ([1.0, 2.0, 3.0, 4.0], [2.0, 2.5, 3.0, 3.5])
    """
    Lam = as_matrix(Lam, "Lam")
    X = as_matrix(X, "X", (None, Lam.shape[0]), hint="X is n × r with r = size of Λ")
    rho = np.asarray(rho_o, dtype=float).reshape(Lam.shape[0])
    t, dt = time_grid(t)
    ts = t[t >= t_k - GRID_RTOL * dt]
    first = sla.expm(Lam * (ts[0] - t_k)) @ rho if ts.size else rho
    return _steady_state(Lam, X, rho, ts, sla.expm(Lam * dt), first, t_k)  # e^{Λ(t − t_k)} ρ_o


def predict_steady_state_discrete(Lam, X, rho_o, t, *, t_k: float = 0.0) -> SteadyState:
    """The discrete target ``ξ_o(k) = Λ^{k − k_j} ρ_o``, ``x = X ξ_o`` on the samples ``t``.

    ``t`` are consecutive samples starting at ``t_k``.

    Examples
    --------
    >>> ss = predict_steady_state_discrete([[1.0, 1.0], [0.0, 1.0]], [[1.0, 0.0]], [2.0, 0.5],
    ...                                    [1.0, 2.0, 3.0], t_k=1.0)
    >>> ss.x[:, 0].tolist()
    [2.0, 2.5, 3.0]
    """
    Lam = as_matrix(Lam, "Lam")
    X = as_matrix(X, "X", (None, Lam.shape[0]), hint="X is n × r with r = size of Λ")
    rho = np.asarray(rho_o, dtype=float).reshape(Lam.shape[0])
    return _steady_state(Lam, X, rho, np.asarray(t, dtype=float), Lam, rho, t_k)  # Λ^k ρ_o


def _steady_state(Lam, X, rho, ts, step, first, t_k) -> SteadyState:
    """ξ_o on the samples ``ts``: ``first``, then repeated multiplication by ``step``."""
    xi = np.empty((ts.size, Lam.shape[0]))
    state = first
    for j in range(ts.size):
        xi[j] = state
        state = step @ state
    return SteadyState(
        t_k=float(t_k),
        rho_o=frozen(rho),
        Lam=Lam,
        X=X,
        t=frozen(ts),
        xi=frozen(xi),
        x=frozen(xi @ X.T),  # x → X ξ_o (11)
    )
