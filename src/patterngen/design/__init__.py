"""Design routes (Theorem 2, Theorem 1, Corollary 1) and the baselines of Sections IV-B, V-C.

One folder or module per route: :mod:`.theorem2` (Theorem 2 for both time bases: a
discrete plant, ``plant.dt > 0``, takes its sampled-data counterpart under ``"auto"`` and
``"riccati"``), :mod:`.lmi` (Theorem 1), :mod:`.state_feedback` (Corollary 1),
:mod:`.problem1` (``xu="optimal"``) and :mod:`.baselines`; the shared result type and the
accuracy policy beside them. Routes register in ``_ROUTES``; the routes other than
Theorem 2 are continuous-time only.
"""

from __future__ import annotations

from ..errors import RankDeficiencyError
from ..problem.normalize import is_regular, require_regular
from ..problem.uncertainty import uncertainty_directions, validate_directions
from ..timebase import require_continuous
from .baselines import baseline
from .common import check_types
from .lmi import AUTO_MAX_N, design_lmi
from .memory import check_memory
from .problem1 import design_problem1
from .result import DesignResult
from .state_feedback import design_state_feedback
from .theorem2.pipeline import design_theorem2, varrho

__all__ = [
    "METHODS",
    "DesignResult",
    "baseline",
    "choose_method",
    "design",
    "uncertainty_directions",
    "varrho",
]

#: method name → route ``f(plant, pattern, X, U, *, verify, **options) -> DesignResult``.
_ROUTES = {
    "riccati": design_theorem2,
    "lmi": design_lmi,
    "state-feedback": design_state_feedback,
}
METHODS = ("auto", *_ROUTES)
#: Largest n for which ``method="auto"`` sends a singular plant to the LMI route (measured
#: in :mod:`patterngen.design.lmi`: n = 12 finishes within ~25 s, n = 16 can take minutes).
AUTO_LMI_MAX_N = AUTO_MAX_N
#: What each route implements, for messages.
_THEOREM = {"riccati": "Theorem 2", "lmi": "Theorem 1's LMI", "state-feedback": "Corollary 1"}
#: The options each route takes.
_OPTIONS = {
    "riccati": {"riccati_backend"},
    "lmi": {"gap_rtol", "solver_options"},
    "state-feedback": {"riccati_backend"},
}


def choose_method(plant) -> str:
    """The route ``method="auto"`` takes for ``plant``.

    ``"riccati"`` (Theorem 2, two Riccati solves) for every regular plant — D1 of full
    column rank and D2 of full row rank —, whatever its weights and cross terms; for a
    discrete plant, the discrete Theorem 2 (a singular discrete plant raises the
    RankDeficiencyError of that route: there is no discrete LMI route). A singular
    plant goes to ``"lmi"`` (Theorem 1) when cvxpy and clarabel are installed and
    ``n ≤ AUTO_LMI_MAX_N``; otherwise the RankDeficiencyError of the Riccati route is
    raised, naming the singular matrix, with the reason the LMI route was not taken.
    """
    if is_regular(plant) or plant.discrete:
        return "riccati"
    try:
        import clarabel  # noqa: F401
        import cvxpy  # noqa: F401
    except ImportError:
        why = "the LMI route needs cvxpy and clarabel: pip install 'patterngen[lmi]'"
    else:
        if plant.n <= AUTO_LMI_MAX_N:
            return "lmi"
        why = f"n = {plant.n} exceeds the LMI route's limit n ≤ {AUTO_LMI_MAX_N} for 'auto'"
    try:
        require_regular(plant)
    except RankDeficiencyError as e:
        raise RankDeficiencyError(
            f"{e} ({why})", assumption=e.assumption, matrix=e.matrix
        ) from None
    raise AssertionError("unreachable: the plant is singular")  # pragma: no cover


def design(
    plant,
    pattern,
    X=None,
    U=None,
    *,
    method: str = "auto",
    verify: str = "structure",
    xu: str = "min-norm",
    robust_to=None,
    robust_weight=None,
    **options,
) -> DesignResult:
    """Design the optimal pattern-generation controller for ``plant`` and ``pattern``.

    Parameters
    ----------
    plant : GeneralizedPlant or CirculantPlant
        The generalized plant (1). A :class:`~patterngen.CirculantPlant` (identical
        agents on a ring) takes the circulant route,
        :func:`patterngen.circulant.design_circulant` (method ``"auto"`` or
        ``"riccati"``), and returns a :class:`~patterngen.CirculantDesignResult`.
    pattern : TargetPattern
        The target pattern (Π, Λ); Assumption 1 was checked when it was built.
    X, U : (n, r), (n_u, r) array_like, optional
        A solution of the regulator equation (9). When omitted, (9) is solved from the
        pattern's Π and the plant's (Cp, Dp), and the minimum-‖U‖_F solution is used.
    method : {"auto", "riccati", "lmi", "state-feedback"}
        ``"auto"`` (default): :func:`choose_method` — Theorem 2 for every regular plant,
        Theorem 1 for a small singular one; ``result.method`` says which ran. For a
        discrete plant (``plant.dt > 0``), ``"auto"`` and ``"riccati"`` run the discrete
        Theorem 2 (:mod:`patterngen.design.theorem2`: two DAREs and a controller (48d)
        with a direct term, returned as a discrete ``StateSpace``);
        ``"lmi"`` and ``"state-feedback"`` raise TimebaseError (continuous time only).
        ``"riccati"``: Theorem 2 for a regular plant (D1 of full column rank, D2 of full
        row rank; Assumption 3(iii)–(iv) is not needed, see
        :mod:`patterngen.design.theorem2.pipeline`), strict: a singular plant raises
        RankDeficiencyError. ``"lmi"``: Theorem 1 for any plant, singular ones included
        (needs the ``lmi`` extra, cvxpy and clarabel; its time grows like n⁶); at the
        boundary of (45) it backs off to a verified strictly feasible point instead of
        refusing; see :func:`patterngen.design.lmi.design_lmi` for its fields
        (``lmi_gap``, ``lmi_backoff``, ``lmi_bound_ok``) and accuracy.
        ``"state-feedback"``: Corollary 1, y = x (the plant's C2, D2 are ignored and the
        controller's input is x); see :mod:`patterngen.design.state_feedback`.
    xu : {"min-norm", "optimal"}
        How (X, U) is chosen when it is not given (a given X, U always wins).
        ``"min-norm"`` (default): the solution of (9) of minimum ‖U‖_F. ``"optimal"``:
        Problem 1, the (X, U) of least Theorem 2 cost over the whole solution set of (9)
        with Π (:mod:`patterngen.design.problem1`; Riccati route only; options
        ``starts``, ``seed``); the result's ``xu`` reports the search, and it is always
        verified in full.
    robust_to : sequence of mapping, optional
        Uncertainty directions, each ``{"A": δA, "B2": δB2, "C2": δC2}`` (any subset of
        the keys; e.g. from :func:`patterngen.uncertainty_directions`): the design is the
        least-cost one whose pattern modes do not move to first order along each
        (:mod:`patterngen.design.theorem2.robust`: semisimple modes then move at O(ε²), a Jordan
        block of size m at O(ε^{2/m})); ``result.robustness`` reports the drifts, robust
        and nominal, and the price. Theorem 2 routes only (continuous, sampled-data,
        ``xu="optimal"``). Empty or None: the nominal design, bit for bit.
    robust_weight : float, optional
        Instead of imposing the equations, minimize ``γ + μ Σ(drift)²`` with μ this
        weight (a trade-off; :func:`patterngen.robust_tradeoff` sweeps it).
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
    RobustnessError
        ``robust_to`` leaves no free parameter of (25), or a direction is malformed.

    Examples
    --------
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> result = pg.design(plant, pattern, X=X, U=U)
    >>> round(result.cost, 6)  # 2√2: the block may come to rest anywhere
    2.828427
    >>> result.controller.nstates
    3
    """
    from ..circulant.plant import CirculantPlant  # a ring of identical agents: its own route

    if isinstance(plant, CirculantPlant):
        from ..circulant.design import design_circulant

        return design_circulant(
            plant, pattern, X, U, method=method, verify=verify, xu=xu, **options
        )
    if method not in METHODS:
        raise ValueError(f"unknown design method {method!r}; choose one of {METHODS}")
    check_types(plant, pattern)
    check_memory(plant, pattern)  # refuse up front what cannot fit
    if xu not in ("min-norm", "optimal"):
        raise ValueError(f"xu should be 'min-norm' or 'optimal', got {xu!r}")
    robust = _robust_options(plant, robust_to, robust_weight)  # {} without: bit for bit
    if getattr(plant, "discrete", False):
        if method not in ("auto", "riccati"):
            require_continuous(plant, f"{method!r} route ({_THEOREM[method]})")
        if xu == "optimal" and X is None and U is None:
            raise ValueError(
                "xu='optimal' (Problem 1) is implemented for continuous-time plants only; "
                "give X, U or use xu='min-norm' for a discrete plant"
            )
        stray = sorted(set(options) - {"riccati_backend"})
        if stray:
            raise ValueError(f"option(s) {stray} do not apply to the discrete Theorem 2 route")
        return design_theorem2(plant, pattern, X, U, verify=verify, **options, **robust)
    if xu == "optimal" and X is None and U is None:
        chosen = choose_method(plant) if method == "auto" else method
        if chosen != "riccati":
            raise ValueError(
                f"xu='optimal' (Problem 1) needs the Riccati route (a regular plant), not "
                f"method={chosen!r}"
            )
        stray = sorted(set(options) - {"riccati_backend", "starts", "max_starts", "seed"})
        if stray:
            raise ValueError(f"option(s) {stray} do not apply to xu='optimal'")
        return design_problem1(plant, pattern, **options, **robust)
    if method == "auto":
        check_types(plant, pattern)
        method = choose_method(plant)
        stray = sorted(set(options) - _OPTIONS[method])
        if stray:
            raise ValueError(
                f"option(s) {stray} do not apply to the {method!r} route, which "
                "method='auto' chose for this plant; pass method= explicitly"
            )
    if robust and method != "riccati":
        raise ValueError(
            f"the {method!r} route ({_THEOREM[method]}) does not take robust_to; robust "
            "designs are Theorem 2's (method='riccati', continuous or sampled-data, or "
            "xu='optimal')"
        )
    return _ROUTES[method](plant, pattern, X, U, verify=verify, **options, **robust)


def _robust_options(plant, robust_to, robust_weight) -> dict:
    """``{"robust_to": ..., "robust_weight": ...}`` validated up front, or ``{}`` when no
    direction and no weight is given (then every route runs exactly as without them)."""
    if robust_weight is None and (robust_to is None or _no_entries(robust_to)):
        return {}
    if robust_to is not None and not _no_entries(robust_to):
        robust_to = validate_directions(plant, robust_to)  # one-line errors, before any work
    return {"robust_to": robust_to, "robust_weight": robust_weight}


def _no_entries(robust_to) -> bool:
    try:
        return not isinstance(robust_to, dict) and len(robust_to) == 0
    except TypeError:
        return False
