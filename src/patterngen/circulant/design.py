"""Theorem 2 for identical agents on a ring, exactly, through the block DFT.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 2; spatially invariant
systems after Bamieh, Paganini & Dahleh, IEEE TAC 47(7), 2002, doi:10.1109/TAC.2002.800646.

Every matrix of a :class:`~.plant.CirculantPlant` is block-diagonalized by the unitary
block DFT T = F ⊗ I (:mod:`.dft`). The steps, each exact (no truncation, no approximation):

0. The symbols at the representatives k = 0 … ⌊N/2⌋ (k and N − k are conjugate), and
   the exact normalization of :mod:`patterngen.problem.normalize` per frequency (:mod:`.symbols`).
1. (47): 𝒫 and 𝒬 are block-circulant (the stabilizing solutions are unique and
   shift-invariant), so T𝒫Tᴴ = blockdiag(P̂(k)) with P̂(k) the stabilizing solution of the
   complex CARE of the symbols, likewise 𝒬; 𝒦̂(k) = −(B̂2ᴴP̂ + Ŝ_cᴴ),
   𝓕̂(k) = −(Q̂Ĉ2ᴴ + Ŝ_f) — all frequencies batched, each verified (:mod:`.riccati`). A
   frequency without a verified solution is explained by the per-frequency assumption
   checks (:mod:`.assumptions`), naming it.
2. (9): solved per frequency; its minimum-‖U‖ (then ‖X‖) solution lives on the support
   S of Π̂ — the frequencies ±k of a travelling wave (:mod:`.regulator`).
3. (25) and the Ṽ least squares: the optimal Ṽ is supported on S too (off S the cost is
   a PSD quadratic with no linear term) and is a small least squares per frequency of S
   (:mod:`.vtilde`). γ* = Σ_k ϱ_k(0, 0) + the pattern correction on S.
4. (48) in block-circulant form: 𝒦, 𝓕 by their symbols (their blocks at every offset by
   the inverse DFT), plus the r generator states coupled through S (:mod:`.result`).

Verification, like every route: each frequency's Riccati residual and closed-loop
stability (the worst reported), the residuals of (9) and (25) computed in the agent
domain (no transform), the stationarity of Ṽ, the two forms of ϱ (primal and dual, per
frequency and for the pattern part). ``verify="full"`` adds the independent evaluation of
the returned controller through the transform (:mod:`.evaluate`: every LQG loop by its own
Lyapunov equation, the pattern loop by :func:`patterngen.transient_cost`) at any N, and,
for n ≤ ``FULL_DENSE_MAX_N``, :func:`patterngen.transient_cost` of the dense plant with the
dense controller. ``accuracy`` is derived in :mod:`.accuracy`.

The work is O(N m³) (O(N m⁶) for the Kronecker form of the refinement's Lyapunov
equations), plus O(N log N) transforms; the memory O(N m²): nothing N × N is formed.
"""

from __future__ import annotations

import math

import numpy as np

from .._display import warn_if_inaccurate
from ..errors import (
    DimensionError,
    RiccatiError,
    TimebaseError,
    VerificationError,
)
from ..linalg.rounding import ZERO_RTOL
from ..problem.pattern import TargetPattern
from . import dft
from .accuracy import ring_errors
from .assumptions import ring_assumptions
from .evaluate import ring_cost
from .extended import COVER, EPS
from .plant import CirculantPlant
from .regulator import check_inputs, columns_on, dual_residual, pi_hat, resolve_xu
from .result import CirculantDesignResult, ControllerSymbols
from .riccati import care_batch
from .symbols import ring_symbols
from .vtilde import solve_vtilde

__all__ = ["FULL_DENSE_MAX_N", "WARN_ABOVE", "ZERO_RTOL", "design_circulant"]

#: Largest relative residual of (25) accepted; stationarity of Ṽ.
DUAL_RTOL, OPTIMALITY_RTOL = 1e-9, 1e-8
#: Above this accuracy the independent evaluation is run and a ConditioningWarning issued
#: (:mod:`patterngen.design.accuracy`'s WARN_ABOVE).
WARN_ABOVE = 1e-6
#: Largest n for which ``verify="full"`` also runs the dense transient_cost.
FULL_DENSE_MAX_N = 200
#: ‖Ṽ‖ / max(1, ‖𝓕‖) above which the design is checked independently and warned about.
FRAGILE_GAIN = 1e4


def _h(M):
    return np.conj(np.swapaxes(M, -1, -2))


def _tr(M):
    return np.real(np.einsum("...ii->...", M))


def _ro(a):
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


def _check_call(plant, pattern, method, verify, xu, options):
    if method not in ("auto", "riccati"):
        raise ValueError(
            f"method={method!r} is not available for a CirculantPlant: its route is Theorem 2 "
            "through the block DFT (method 'auto' or 'riccati'); for the other routes design "
            "the dense plant, pg.design(plant.dense(), pattern, method=...)"
        )
    if verify not in ("structure", "full"):
        raise ValueError(f"verify should be 'structure' or 'full', got {verify!r}")
    if xu != "min-norm":
        raise ValueError(
            "xu='optimal' (Problem 1) is not implemented for a CirculantPlant; use the "
            "minimum-norm (X, U) or the dense plant, plant.dense()"
        )
    if options:
        raise ValueError(
            f"option(s) {sorted(options)} do not apply to the circulant route (it solves its "
            "per-frequency Riccati equations itself, batched)"
        )
    if not isinstance(plant, CirculantPlant):
        raise DimensionError(f"plant should be a CirculantPlant, got {type(plant).__name__}")
    if not isinstance(pattern, TargetPattern):
        raise DimensionError(f"pattern should be a TargetPattern, got {type(pattern).__name__}")
    if pattern.discrete:
        raise TimebaseError("the circulant route is continuous-time only (pattern.dt = 0)")


def _check_memory(plant) -> None:
    """Refuse up front a ring whose design cannot fit: about 64·s² bytes per represented
    frequency, s the sum of the agent sizes (measured: 1.9 GB resident at N = 10⁶ with
    m = 2, s = 9, i.e. 3.8 kB per frequency; the estimate 5.2 kB)."""
    s = sum(plant.agent_sizes.values())
    need = 64 * s * s * (plant.N // 2 + 1)
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            have = next(
                int(line.split()[1]) * 1024 for line in f if line.startswith("MemAvailable:")
            )
    except (OSError, StopIteration, ValueError):
        return
    if need > have:
        raise DimensionError(
            f"the design of a ring of N = {plant.N} agents (agent sizes {plant.agent_sizes}) "
            f"would need about {need / 2**30:.1f} GiB of memory; this machine has "
            f"{have / 2**30:.1f} GiB available"
        )


def _named_failure(sym, sol, which: str):
    """Raise the assumption that explains a failed frequency, else a RiccatiError."""
    bad = np.flatnonzero(sol.failed)
    if not bad.size:
        return
    only = ("3(ii)",) if which == "𝒫" else ("3(ii)", "2(ii)")
    for check in ring_assumptions(sym, bad, only=only) + ring_assumptions(sym, bad, only=("3(i)",)):
        if not check.holds:
            raise check.error()
    k = int(sym.k[bad[0]])
    raise RiccatiError(
        f"Riccati equation (47) for {which} has no verified stabilizing solution at spatial "
        f"frequency {k} ({bad.size} frequencies fail; relative residual "
        f"{sol.residual[bad[0]]:.2e})"
    )


def design_circulant(
    plant: CirculantPlant,
    pattern: TargetPattern,
    X=None,
    U=None,
    *,
    method: str = "auto",
    verify: str = "structure",
    xu: str = "min-norm",
    **options,
) -> CirculantDesignResult:
    """Theorem 2 for a ring of identical agents (module docstring); ``pg.design`` calls it.

    Parameters
    ----------
    plant : CirculantPlant
    pattern : TargetPattern
        With Π (N·n_p rows) unless X, U are given; e.g. :func:`~.plant.travelling_wave`.
    X, U : (n, r), (n_u, r) array_like, optional
        A solution of (9); by default the minimum-‖U‖_F (then ‖X‖_F) one, as the dense
        route's. A given one is used on the frequencies where it is not zero.
    method : {"auto", "riccati"}
    verify : {"structure", "full"}
    xu : {"min-norm"}

    Returns
    -------
    CirculantDesignResult

    Raises
    ------
    StabilizabilityError, DetectabilityError
        An assumption fails at a spatial frequency (named, with the mode).
    RankDeficiencyError
        D1 or D2 loses rank at a spatial frequency.
    RegulatorInfeasibleError, RegulatorEquationError
        (9) has no solution at a frequency; a given (X, U) violates it.
    RiccatiError, VerificationError
        No verified Riccati solution at a frequency; a self-check failed.

    Examples
    --------
    >>> import patterngen as pg
    >>> from patterngen.circulant import mass_spring_ring
    >>> ring = mass_spring_ring(8)
    >>> res = pg.design(ring, pg.travelling_wave(8, 1.0, wave_number=1))
    >>> res.support, res.X.shape
    ((1,), (16, 2))
    """
    _check_call(plant, pattern, method, verify, xu, options)
    _check_memory(plant)  # before any work
    X, U = check_inputs(plant, pattern, X, U)
    N, r, Lam = plant.N, pattern.r, pattern.Lam
    sym = ring_symbols(plant)  # RankDeficiencyError for a singular ring, naming k
    w, K_ = sym.weight, len(sym.k)
    # 1. (47) at every frequency, batched and verified
    lqr = care_batch(sym.A, sym.B2n, _h(sym.C1) @ sym.C1, sym.S_c)
    _named_failure(sym, lqr, "𝒫")
    kal = care_batch(_h(sym.A), _h(sym.C2n), sym.B1 @ _h(sym.B1), sym.S_f)
    _named_failure(sym, kal, "𝒬")
    P, Kn, Q, Fn = lqr.P, lqr.K, kal.P, _h(kal.K)  # normalized gains 𝒦̂', 𝓕̂'
    h2p = _tr(_h(sym.B1) @ P @ sym.B1) + _tr(Kn @ Q @ _h(Kn))  # ϱ_k(0, 0), primal
    h2d = _tr(sym.C1 @ Q @ _h(sym.C1)) + _tr(_h(Fn) @ P @ Fn)  # ϱ_k(0, 0), dual
    # 2. (9) on the pattern's frequencies S
    S, Xh, Uh, reg = resolve_xu(plant, pattern, sym, X, U)
    Un = sym.S_u_inv[S] @ Uh  # Û' = Ŝ_u⁻¹ Û
    f = {name: getattr(sym, name)[S] for name in ("A", "B1", "C1", "D1n", "C2n", "D2n")}
    f.update(P=P[S], Q=Q[S], K=Kn[S], F=Fn[S])
    # 3. the Ṽ least squares on S
    corr = solve_vtilde(f, Xh, Un, w[S], Lam)
    h2 = float(np.sum(w * h2p))
    primal, objective = h2 + corr.primal, h2 + corr.objective
    dual = float(np.sum(w * h2d)) + corr.dual
    # user signals: 𝒦 = Ŝ_u𝒦', 𝓕 = 𝓕'Ŝ_y, Ṽ = Ṽ'Ŝ_y, V = V'Ŝ_y
    K_user, F_user = sym.S_u @ Kn, Fn @ sym.S_y
    Vt_hat, V_hat, Y_hat = corr.Vtilde @ sym.S_y[S], corr.V @ sym.S_y[S], corr.Y
    gains = ControllerSymbols(K_user, F_user, S, Uh - K_user[S] @ Xh, Vt_hat)  # N = U − 𝒦X
    dense = _dense_patterns(plant, r, S, K_, Xh, Uh, Y_hat, V_hat, Vt_hat)
    # 4. the self-checks ((9), (25) in the agent domain: no transform involved)
    residuals = {
        "riccati_P": float(np.max(lqr.residual)),
        "riccati_Q": float(np.max(kal.residual)),
        **reg,
        "dual_regulator": dual_residual(plant, Lam, dense["Yb"], dense["Vb"]),
        "optimality": corr.stationarity,
    }
    floor = ZERO_RTOL * h2  # matters only where γ* = 0 is possible
    for key, limit in (("dual_regulator", DUAL_RTOL), ("optimality", OPTIMALITY_RTOL)):
        if not residuals[key] <= limit:
            raise VerificationError(
                f"circulant Theorem 2 self-check '{key}' failed: {residuals[key]:.2e} > "
                f"{limit:.0e}; the design was not returned"
            )
    (e_primal, e_dual), size = ring_errors(sym, lqr, kal, S, Xh, Uh, Un, corr, Lam, (primal, dual))
    # the two forms, corrected by their computed first-order errors, and the least-squares
    # value against each other within their bounds (accuracy.py): a disagreement is
    # evidence of broken algebra or of rounding beyond the model, and calls the
    # independent evaluation
    sums = sum(abs(f) for f, _ in (*e_primal.parts.values(), *e_dual.parts.values()))
    gaps = {
        "cost_primal_dual": (
            (primal - e_primal.first_order) - (dual - e_dual.first_order),
            COVER * (e_primal.bound + e_dual.bound) + 2 * e_primal.second_order
            + 4 * EPS * sums,
        ),
        "cost_least_squares": (objective - primal, COVER * EPS * (corr.objective_scale + size)),
    }  # fmt: skip
    inconsistent = [k for k, (g, tol) in gaps.items() if not abs(g) <= tol + EPS * abs(primal)]
    for k, (g, _) in gaps.items():
        residuals[k] = _relative(g, primal, floor)
    error = e_primal.size
    accuracy = _relative(error, primal, floor) + 2 * EPS
    lqr_eigs, kal_eigs = dft.expand(lqr.eigenvalues, N), dft.expand(kal.eigenvalues, N)
    F_norm = math.sqrt(float(np.sum(w * np.sum(np.abs(F_user) ** 2, axis=(1, 2)))))
    gain = float(np.linalg.norm(dense["Vtilde"])) / max(1.0, F_norm)
    why = (
        f"; the optimum needs a generator gain ‖Ṽ‖ = {gain:.1e} ‖𝓕‖, which floating point "
        "cannot realize"
        if gain > FRAGILE_GAIN
        else ""
    )
    details = {
        "cost_dual": dual,
        "cost_h2": h2,
        "generator_gain_ratio": gain,
        "cost_first_order_error": e_primal.first_order,
        **{f"error_{k}": float(f) for k, (f, _) in e_primal.parts.items()},
        "error_bound": e_primal.bound,
        "error_second_order": e_primal.second_order,
        "riccati_fallbacks": float(lqr.fallbacks + kal.fallbacks),
    }
    if verify == "full" or why or inconsistent or accuracy > WARN_ABOVE:
        Pi_S = None if pattern.Pi is None else pi_hat(plant, pattern)[S]
        ev = ring_cost(sym, S, K_user, F_user, Vt_hat, Xh, Uh, Lam, Pi_S)
        broken = f" (self-checks {inconsistent} also disagree)" if inconsistent else ""
        accuracy, gap = _independent(ev, primal, error, floor, "ring", why + broken)
        residuals["cost_independent"] = gap
        details["cost_independent"] = float(ev.cost)
    res = CirculantDesignResult(
        plant=plant, pattern=pattern, method="circulant", cost=float(primal),
        accuracy=float(accuracy), X=dense["X"], U=dense["U"], Y=dense["Y"], V=dense["V"],
        Vtilde=dense["Vtilde"], W=dense["W"], Z=dense["Z"], frequencies=_ro(sym.k),
        support=tuple(int(sym.k[j]) for j in S), P_hat=_ro(P), Q_hat=_ro(Q),
        K_hat=_ro(K_user), F_hat=_ro(F_user),
        closed_loop_poles=_ro(np.concatenate([lqr_eigs.ravel(), pattern.eigenvalues(),
                                              kal_eigs.ravel()])),
        residuals=residuals, verification=verify, details=details, symbols=sym, gains=gains,
        hats={"index": S, "X": Xh, "U": Uh, "Y": Y_hat, "V": V_hat, "Vtilde": Vt_hat},
    )  # fmt: skip
    if verify == "full" and plant.n <= FULL_DENSE_MAX_N:
        from ..analysis import transient_cost

        tc = transient_cost(plant.dense(), pattern, res.controller, X=res.X)
        acc, gap = _independent(tc, primal, error, floor, "dense", why)
        residuals["cost_dense"] = gap
        details["cost_dense"] = float(tc.cost)
        object.__setattr__(res, "accuracy", float(max(accuracy, acc)))
    _warn(res.accuracy, primal, floor)
    return res


def _dense_patterns(plant, r, S, K_, Xh, Uh, Y_hat, V_hat, Vt_hat) -> dict[str, np.ndarray]:
    """X, U, Y, V, Ṽ, W, Z as dense O(N) matrices (agent-major, the dense route's layout)."""
    N = plant.N
    cols = lambda hat: dft.inverse(columns_on(S, hat, K_), N)  # noqa: E731  (N, ·, r)
    rows_ = lambda hat: dft.inverse_rows(columns_on(S, hat, K_), N)  # noqa: E731  (N, r, ·)
    flat = lambda B: np.transpose(B, (1, 0, 2)).reshape(r, -1)  # noqa: E731
    Xb, Ub, Yb, Vb = cols(Xh), cols(Uh), rows_(Y_hat), rows_(V_hat)
    W = dft.apply_rows(Yb, plant.B1) + dft.apply_rows(Vb, plant.D2)  # W = YB1 + VD2 (31)
    Z = dft.apply_columns(plant.C1, Xb) + dft.apply_columns(plant.D1, Ub)  # Z = C1X + D1U (12)
    out = {"X": Xb.reshape(-1, r), "U": Ub.reshape(-1, r), "Y": flat(Yb), "V": flat(Vb),
           "Vtilde": flat(rows_(Vt_hat)), "W": flat(W), "Z": Z.reshape(-1, r)}  # fmt: skip
    out = {k: _ro(v) for k, v in out.items()}
    out.update(Yb=Yb, Vb=Vb)
    return out


def _relative(error: float, cost: float, floor: float) -> float:
    """``|error| / max(|cost|, floor)`` (that of :mod:`patterngen.design.accuracy`)."""
    scale = max(abs(cost), floor)
    if scale > 0:
        return abs(error) / scale
    return 0.0 if error == 0 else math.inf


def _independent(ev, cost, error, floor, which: str, why: str = ""):
    """Compare with an independent evaluation (``ring_cost`` or ``transient_cost``), as
    :func:`patterngen.design.accuracy.independent_check` does: refuse a disagreement
    beyond both estimated errors (the route's ``error`` and the returned controller's
    ``realization``; the evaluation's ``error``), else return ``(accuracy, gap)``, the
    route's estimate with the realization, relative."""
    what = "its evaluation through the transform" if which == "ring" else "the dense transient_cost"
    if ev.cost is None or not np.isfinite(ev.cost):
        raise VerificationError(
            f"circulant Theorem 2 controller failed the independent check by {what}: "
            f"{ev.reason}{why}"
        )
    diff = abs(ev.cost - cost)
    gap = _relative(diff, cost, floor)
    error = error + float(ev.realization)
    rounding = 4 * EPS * max(abs(cost), floor / ZERO_RTOL)  # the LQG scale, as the dense
    if not diff <= error + float(ev.error) + rounding:
        raise VerificationError(
            f"circulant Theorem 2 cost {cost:.10g} disagrees with {what} {ev.cost:.10g} "
            f"(relative {gap:.1e}, beyond both error estimates "
            f"{_relative(error, cost, floor):.1e} and {_relative(ev.error, cost, floor):.1e})"
            f"{why}"
        )
    return _relative(error, cost, floor), gap


def _warn(accuracy: float, cost: float, floor: float) -> None:
    """The ConditioningWarning of :func:`patterngen.design.accuracy.warn_inaccurate`."""
    where, see = "circulant Theorem 2", "CirculantDesignResult.accuracy"
    warn_if_inaccurate(where, cost, accuracy, floor, above=WARN_ABOVE, see=see, stacklevel=4)
