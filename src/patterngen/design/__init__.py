"""Design routes (Theorem 2, Theorem 1, Corollary 1) and the baselines of Sections IV-B, V-C.

Routes register in ``_ROUTES``; :func:`baseline` builds the non-optimal comparisons.
"""

from __future__ import annotations

from .baselines import baseline
from .lmi import design_lmi
from .result import DesignResult
from .riccati import design_riccati, varrho
from .state_feedback import design_state_feedback

__all__ = ["METHODS", "DesignResult", "baseline", "design", "varrho"]

#: method name → route ``f(plant, pattern, X, U, *, verify, **options) -> DesignResult``.
_ROUTES = {
    "riccati": design_riccati,
    "lmi": design_lmi,
    "state-feedback": design_state_feedback,
}
METHODS = tuple(_ROUTES)


def design(
    plant, pattern, X=None, U=None, *, method: str = "riccati", verify: str = "structure", **options
) -> DesignResult:
    """Design the optimal pattern-generation controller for ``plant`` and ``pattern``.

    Parameters
    ----------
    plant : GeneralizedPlant
        The generalized plant (1).
    pattern : TargetPattern
        The target pattern (Π, Λ); Assumption 1 was checked when it was built.
    X, U : (n, r), (n_u, r) array_like, optional
        A solution of the regulator equation (9). When omitted, (9) is solved from the
        pattern's Π and the plant's (Cp, Dp), and the minimum-‖U‖_F solution is used.
    method : {"riccati", "lmi", "state-feedback"}
        ``"riccati"``: Theorem 2 (needs Assumption 3). ``"lmi"``: Theorem 1, for plants
        without Assumption 3 (needs the ``lmi`` extra, cvxpy and clarabel); see
        :func:`patterngen.design.lmi.design_lmi` for its fields and accuracy.
        ``"state-feedback"``: Corollary 1, y = x (the plant's C2, D2 are ignored and the
        controller's input is x); see :mod:`patterngen.design.state_feedback`.
    verify : {"structure", "full"}
        ``"structure"`` checks every equation residual, the closed-loop spectrum
        eig(A + B2𝒦) ∪ eig(Λ) ∪ eig(A + 𝓕C2) and the cost through the Gramians of
        Appendix D (both forms of ϱ). ``"full"`` also evaluates the returned controller
        with the independent :func:`patterngen.transient_cost`.
    **options
        Route options: ``riccati_backend="auto" | "scipy" | "slicot" | "sign"`` (see
        :func:`patterngen.linalg.care`; routes ``"riccati"`` and ``"state-feedback"``);
        ``gap_rtol``, ``solver_options`` (``"lmi"``).

    Returns
    -------
    DesignResult
        The verified design; its ``controller`` is a python-control ``StateSpace`` from y
        to u. Sign convention: ``u = +𝒦x̂ + (U − 𝒦X)ξ`` with ``𝒦 = −B2ᵀ𝒫``.

    Raises
    ------
    AssumptionError
        (a subclass naming the assumption, matrix and mode) if Assumption 2 or 3 fails.
    RegulatorInfeasibleError
        If (9) has no solution for Π.
    RiccatiError, VerificationError
        If a Riccati equation has no verified stabilizing solution or a self-check fails.

    Examples
    --------
    >>> import patterngen as pg
    >>> from patterngen.examples import double_integrator
    >>> plant, pattern, X, U = double_integrator()
    >>> result = pg.design(plant, pattern, X=X, U=U)
    >>> round(result.cost, 6)  # 2√2: the block may come to rest anywhere
    2.828427
    >>> result.controller.nstates
    3
    """
    route = _ROUTES.get(method)
    if route is None:
        raise ValueError(f"unknown design method {method!r}; choose one of {METHODS}")
    return route(plant, pattern, X, U, verify=verify, **options)
