"""Admissibility (Definition 1, eq. (3)): the closed loop's pattern modes, split by count and gap.

Nothing here trusts a design: it takes any LTI controller, forms the closed loop, and
separates its r pattern modes from the rest **by count and gap** (SPEC-NOTES §4), not by
the sign of the real part: a Jordan block of Λ appears as eigenvalues ±√eps apart. The
ordered real Schur form ``A_cl = Q [[S11, S12], [0, S22]] Qᵀ`` (S11 the r modes with the
largest real parts) is block-diagonalized by ``S11 Z − Z S22 = −S12`` (Lemma 2's
decoupling, as in the proof of Lemma 2 via Lemma 8 of [27]), which yields the
eigenstructure ``X_cl = Q1 M`` with ``S11 M = M Λ`` and ``Π = H X_cl`` (3), and the pieces
of the stable part that :mod:`.transient` measures. A discrete loop (``dt > 0``) is
analysed the same way with the unit circle in place of the imaginary axis; the rules live
in :mod:`patterngen.timebase`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack
from scipy.optimize import linear_sum_assignment

from .. import timebase
from .._display import OneLine
from ..problem.pattern import TargetPattern
from ..problem.plant import GeneralizedPlant
from ..timebase import require_same_timebase
from .closed_loop import ClosedLoop, closed_loop

__all__ = ["AdmissibilityReport", "analyze", "check_admissible"]

#: Relative residual below which ``S11 M = M Λ`` and ``Π = H X_cl`` count as satisfied.
EIGENSTRUCTURE_RTOL = 1e-7
#: Safety factor on the first-order error eps·‖A_cl‖_F·κ(λ) of a computed eigenvalue, in
#: the certificate that every transient mode is stable.
STABILITY_FACTOR = 10.0
#: Largest condition number of M for X_cl = Q1 M to count as full column rank.
RANK_COND_MAX = 1e9


@dataclass(frozen=True, repr=False)
class AdmissibilityReport(OneLine):
    """The outcome of the admissibility test (3) for one controller.

    Attributes
    ----------
    admissible : bool
    condition : str
        ``""`` when admissible, else the failing condition: ``"spectrum"`` (a transient
        mode is not in C₋), ``"uncertified"`` (no verdict in floating point: every computed
        transient mode is stable, but one is closer to the boundary than its computed value
        is accurate and no Lyapunov certificate covers the rounding, or the ordered Schur
        form cannot separate the r pattern modes from the rest), ``"pattern modes"`` (the
        r slowest modes are not eig(Λ)),
        ``"eigenstructure"`` (no X_cl with A_cl X_cl = X_cl Λ of full rank),
        ``"pattern output"`` (Π ≠ H X_cl) or ``"state pattern"`` (x-part of X_cl ≠ X).
    reason : str
        One-line explanation, empty when admissible.
    X_cl : (n + n_K, r) ndarray or None
        The closed-loop eigenvectors of (3), when found.
    Y_cl : (r, n + n_K) ndarray or None
        Left eigenvectors normalized by ``Y_cl X_cl = I``; ``ρ_o = Y_cl x_cl(0)``.
    pattern_eigenvalues, transient_eigenvalues : ndarray
        The closed-loop spectrum split by count and gap.
    rounding_bound : float
        ``10 eps ‖A_cl‖₁ / sep``, with LAPACK's estimate of the separation of the pattern
        and transient blocks of the Schur form (``dtrsen``): the relative accuracy to which
        X_cl, and the cost computed from it, can be known in floating point. Residual
        tests of (3) beyond the eigenvalue equation accept ``max(1e-7, rounding_bound)``.
    """

    admissible: bool
    condition: str
    reason: str
    X_cl: np.ndarray | None
    Y_cl: np.ndarray | None
    pattern_eigenvalues: np.ndarray
    transient_eigenvalues: np.ndarray
    rounding_bound: float = float("nan")

    def _headline(self) -> tuple[str, ...]:
        why = (f"condition={self.condition!r}", f"reason={self.reason!r}") if self.reason else ()
        return (f"admissible={self.admissible}", *why, f"rounding_bound={self.rounding_bound:.1e}")


def check_admissible(
    plant: GeneralizedPlant, pattern: TargetPattern, controller, *, X=None
) -> AdmissibilityReport:
    """Test the eigenstructure conditions (3) of Definition 1 for ``controller``.

    Parameters
    ----------
    plant : GeneralizedPlant
    pattern : TargetPattern
        When it has Π and the plant has Cp, ``Π = H_cl X_cl`` is required.
    controller : StateSpace, dict or tuple
        Any LTI controller from y to u (see :func:`controller_arrays`).
    X : (n, r) array_like, optional
        If given, the plant part of X_cl must equal X (the state pattern of (11)).

    Returns
    -------
    AdmissibilityReport

    Examples
    --------
    >>> from patterngen.examples import double_integrator
    >>> import patterngen as pg
    >>> plant, pattern, X, U = double_integrator()
    >>> ctrl = pg.design(plant, pattern, X=X, U=U).controller
    >>> check_admissible(plant, pattern, ctrl).admissible
    True
    """
    return analyze(plant, pattern, closed_loop(plant, controller), X)[0]


def analyze(plant, pattern, cl: ClosedLoop, X):
    """Split the spectrum by count and gap, then test (3). Returns ``(report, parts)`` with
    ``parts = (Z, T, Q, M)`` (None when not admissible): the decoupling Z, the ordered
    Schur form T = QᵀA_clQ and X_cl = Q[:, :r] M."""
    require_same_timebase(plant, pattern)
    split = timebase.of(plant.dt)
    A = cl.A
    N, r = A.shape[0], pattern.r
    # eigenvalues of the balanced A_bal = D⁻¹AD (D powers of 2: exactly similar), whose
    # error bound eps‖A_bal‖κ_bal is what LAPACK attains (and often far below eps‖A‖κ)
    A_bal, _ = sla.matrix_balance(A, permute=False)
    eigs, vl, vr = sla.eig(A_bal, left=True, right=True)
    order = np.argsort(-split.slowness(eigs), kind="stable")
    scale = max(1.0, float(np.linalg.norm(A, 1)))
    if N < r:
        return _fail(
            "spectrum", f"the closed loop has {N} states, fewer than r = {r}", eigs, np.zeros(0)
        ), None
    pat, tra = eigs[order[:r]], eigs[order[r:]]
    uncertain = 0.0  # > 0: the eigenvalue test cannot certify the slowest transient mode
    if tra.size:
        k = order[r]  # the slowest transient mode and the accuracy of its computed value
        stab_tol = _eigenvalue_error(A_bal, vl[:, k], vr[:, k])
        slowest = split.slowness(tra[:1])[0]
        if split.unstable(slowest, -stab_tol):  # unstable by more than its accuracy
            return _fail(
                "spectrum",
                f"besides the r = {r} pattern modes the closed loop has the mode "
                f"{_fmt(tra[0])}, which is not {split.region}",
                pat,
                tra,
            ), None
        if split.unstable(slowest, stab_tol):
            uncertain = stab_tol  # decided below by a Lyapunov certificate
    mismatch = _match(pat, pattern.eigenvalues(), scale, pattern.Lam)
    if mismatch:
        return _fail("pattern modes", mismatch, pat, tra), None
    slow_pat, slow_tra = split.slowness(pat[-1:])[0], split.slowness(tra[:1])
    cut = (slow_pat + slow_tra[0]) / 2 if tra.size else -np.inf
    try:
        T, Q, sdim = sla.schur(A, output="real", sort=split.selector(cut))
    except np.linalg.LinAlgError:  # reordering changed the eigenvalues across the cut
        sdim = -1
    if sdim != r:  # no verdict: the blocks cannot be separated in floating point
        return _fail(
            "uncertified",
            f"could not separate {r} pattern modes from the rest "
            f"(ordered Schur form selected {sdim})",
            pat,
            tra,
        ), None
    S11, S12, S22 = T[:r, :r], T[:r, r:], T[r:, r:]
    rounding = STABILITY_FACTOR * np.finfo(float).eps * float(np.linalg.norm(A))
    if uncertain and not split.certified_stable(S22, rounding):
        return _fail(
            "uncertified",
            f"besides the r = {r} pattern modes the closed loop has the mode "
            f"{_fmt(tra[0])}, which is not certified {split.region}: it is closer to the "
            f"boundary than the accuracy {uncertain:.2g} of its computed value "
            f"({STABILITY_FACTOR:g}·eps·‖A_cl‖_F·κ(λ), balanced), and no Lyapunov "
            "certificate covers the rounding of the loop",
            pat,
            tra,
        ), None
    Z = sla.solve_sylvester(S11, -S22, -S12) if N > r else np.zeros((r, 0))
    Q1 = Q[:, :r]
    bound = _rounding_bound(T, Q, r, scale)
    M, why, cond = _eigenstructure(S11, pattern, cl, Q1, X, plant, bound=bound)
    if M is None:
        return _fail(cond, why, pat, tra), None
    Xcl = Q1 @ M
    Ycl = np.linalg.solve(M, np.hstack([np.eye(r), -Z]) @ Q.T)
    report = AdmissibilityReport(True, "", "", Xcl, Ycl, pat, tra, bound)
    return report, (Z, T, Q, M)


def _eigenvalue_error(A, left, right) -> float:
    """``STABILITY_FACTOR · eps · ‖A‖_F · κ(λ)`` with κ(λ) = ‖ℓ‖‖x‖/|ℓᴴx|: how far the
    computed eigenvalue of (left, right) eigenvectors (ℓ, x) may be from the true one
    (first-order perturbation theory; κ = ∞ for a defective eigenvalue). A transient mode
    closer to the imaginary axis than this is not certified stable."""
    dot = abs(np.vdot(left, right))
    kappa = np.linalg.norm(left) * np.linalg.norm(right) / dot if dot > 0 else math.inf
    return STABILITY_FACTOR * np.finfo(float).eps * float(np.linalg.norm(A)) * kappa


def _rounding_bound(T, Q, r, scale):
    """``10 eps ‖A_cl‖₁ / sep(S11, S22)``: the attainable accuracy of X_cl (AdmissibilityReport)."""
    N = T.shape[0]
    if N == r:
        return 0.0
    select = np.zeros(N, dtype=np.int32)
    select[:r] = 1  # already leading: dtrsen only estimates the condition numbers
    m = r * (N - r)
    out = lapack.dtrsen(select, T, Q, job="V", lwork=2 * m + 1, liwork=m + 1)
    sep, info = float(out[6]), out[-1]
    if info != 0 or not sep > 0:
        return math.inf
    return 10 * np.finfo(float).eps * scale / sep


def _eigenstructure(S11, pattern, cl, Q1, X, plant, *, use_pi=True, bound=0.0):
    """Find M with S11 M = M Λ (and Π = H Q1 M, X = Q1[:n] M when required).

    Two stages. S11 M = M Λ is a hard constraint: its solution set is the numerical null
    space of the Sylvester operator, whose rank is decided relative to ‖A_cl‖ (the
    backward-error scale of S11). The other blocks, each scaled to unit size, are then
    solved by least squares within that null space. (One stacked least-squares solve is
    wrong when ‖A_cl‖ is large: the scaled Sylvester rows become so weak that the Π rows
    pull M off the eigenvectors — seen at n = 400 with ‖A_cl‖₁ ≈ 4e6.)
    """
    r = pattern.r
    Ir = np.eye(r)
    acl = max(1.0, float(np.linalg.norm(cl.A, 1)))
    # row-major vec: vec(S11 M − M Λ) = (S11 ⊗ I − I ⊗ Λᵀ) vec M
    blocks = [
        (
            np.kron(S11, Ir) - np.kron(Ir, pattern.Lam.T),
            np.zeros(r * r),
            acl,
            "eigenstructure",
            "A_cl X_cl = X_cl Λ",
        )
    ]
    if use_pi and pattern.Pi is not None and cl.H is not None:
        HQ = cl.H @ Q1
        s = max(1.0, float(np.linalg.norm(HQ)), float(np.linalg.norm(pattern.Pi)))
        blocks.append((np.kron(HQ, Ir), pattern.Pi.ravel(), s, "pattern output", "Π = H_cl X_cl"))
    if X is not None:
        X = np.asarray(X, dtype=float)
        s = max(1.0, float(np.linalg.norm(X)))
        blocks.append(
            (
                np.kron(Q1[: plant.n], Ir),
                X.ravel(),
                s,
                "state pattern",
                "the plant part of X_cl equals X",
            )
        )
    _, sv, Vt = sla.svd(blocks[0][0] / acl, full_matrices=True)
    kernel = Vt[int(np.sum(sv > EIGENSTRUCTURE_RTOL * max(sv[0], 1.0))) :].T  # S11 M = M Λ
    m = np.zeros(r * r)
    free = kernel
    if len(blocks) > 1 and kernel.shape[1]:
        G = np.vstack([b[0] / b[2] for b in blocks[1:]]) @ kernel
        g = np.concatenate([b[1] / b[2] for b in blocks[1:]])
        Uu, s, Wt = sla.svd(G, full_matrices=True)
        rank = int(np.sum(s > EIGENSTRUCTURE_RTOL * max(s[0] if s.size else 0.0, 1.0)))
        m = kernel @ (Wt[:rank].T @ ((Uu[:, :rank].T @ g) / s[:rank]))
        free = kernel @ Wt[rank:].T
    if free.shape[1]:  # a generic member of the solution set, reproducibly chosen
        m = m + free @ np.random.default_rng(20231023).standard_normal(free.shape[1])
    for k, (block, b, scale, cond, text) in enumerate(blocks):
        res = np.linalg.norm(block @ m - b) / (scale * max(np.linalg.norm(m), 1.0))
        if res > (EIGENSTRUCTURE_RTOL if k == 0 else max(EIGENSTRUCTURE_RTOL, bound)):
            return (
                None,
                (
                    f"no closed-loop eigenvector matrix X_cl satisfies {text} "
                    f"(relative residual {res:.1e})"
                ),
                cond,
            )
    M = m.reshape(r, r)
    if np.linalg.cond(M) > RANK_COND_MAX:
        if (
            len(blocks) > 1
            and _eigenstructure(S11, pattern, cl, Q1, None, plant, use_pi=False, bound=bound)[0]
            is not None
        ):
            cond, text = blocks[1][3], blocks[1][4]
            return (
                None,
                (
                    f"{text} holds only for a rank-deficient X_cl: the closed loop has "
                    "the modes of Λ but not the required pattern"
                ),
                cond,
            )
        return (
            None,
            (
                "the closed-loop Λ-eigenvectors X_cl are rank deficient: the pattern modes "
                "do not have the Jordan structure of Λ"
            ),
            "eigenstructure",
        )
    return M, "", ""


def _match(pat, lam, scale, Lam):
    """Match the r slowest closed-loop eigenvalues to eig(Λ); '' if they match."""
    mult = _max_cluster(lam, max(1.0, float(np.linalg.norm(Lam, 1))))
    eps = np.finfo(float).eps
    tol = 100 * (eps * scale) ** (1.0 / mult) * max(1.0, float(np.linalg.norm(Lam, 1)))
    tol = max(tol, 1e-8 * scale)
    D = np.abs(pat[:, None] - lam[None, :])
    i, j = linear_sum_assignment(D)
    worst = int(np.argmax(D[i, j]))
    if D[i[worst], j[worst]] > tol:
        return (
            f"the r = {lam.size} slowest closed-loop modes do not match eig(Λ): mode "
            f"{_fmt(pat[i[worst]])} is {D[i[worst], j[worst]]:.2e} from the nearest "
            f"eigenvalue {_fmt(lam[j[worst]])} of Λ"
        )
    return ""


def _max_cluster(lam, scale):
    best = 1
    for x in lam:
        best = max(best, int(np.sum(np.abs(lam - x) <= 1e-8 * scale)))
    return best


def _fail(cond, reason, pat, tra):
    return AdmissibilityReport(False, cond, reason, None, None, pat, tra)


def _fmt(z):
    z = complex(z)
    return f"{z.real:.6g}" if abs(z.imag) <= 1e-12 * max(1.0, abs(z)) else f"{z:.6g}"
