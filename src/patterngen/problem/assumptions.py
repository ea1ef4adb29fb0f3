"""Assumptions 2 and 3 of the paper, checked on demand and reported with the offending modes.

    2(i)   (A, [B2, −X]) stabilizable (with a solution (X, U) of (9))
    2(ii)  (C2, A) detectable
    3(i)   (A, B1) stabilizable, (C1, A) detectable (for a regular plant: the pairs its
           Riccati equations see, with the cross terms removed)
    3(ii)  (A, B2) stabilizable, (C2, A) detectable
    3(iii) D1ᵀ[C1 D1] = [0 I],   3(iv) D2[B1ᵀ D2ᵀ] = [0 I]

"Stable" means the open left half-plane, or the open unit disc for a discrete plant.
:meth:`GeneralizedPlant.assumptions <patterngen.problem.plant.GeneralizedPlant.assumptions>`
is the entry point; each failing check names the pair and the mode
(:class:`AssumptionCheck.raise_if_failed` raises the specific error).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Section II-C and IV-A.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import (
    AssumptionError,
    DetectabilityError,
    OrthogonalityError,
    StabilizabilityError,
)
from ..linalg.structure import Mode, UnstableSubspaces

__all__ = [
    "ORTHOGONALITY_RTOL",
    "REGULAR_RTOL",
    "AssumptionCheck",
    "AssumptionReport",
    "assumption_report",
    "checks_3i",
    "orthogonality_checks",
    "structural_checks",
]

ORTHOGONALITY_RTOL = 1e-9
#: A singular value of D1 (D2) below this fraction of the largest makes the plant singular
#: (not regular): the Riccati route then does not apply.
REGULAR_RTOL = 1e-10


def assumption_report(plant, X, only) -> AssumptionReport:
    """The checks of :meth:`GeneralizedPlant.assumptions` (X validated by the caller)."""

    def wanted(label: str) -> bool:
        return only is None or any(label.startswith(x) for x in only)

    checks = []
    if X is not None and wanted("2(i)"):
        pair = np.hstack([plant.B2, -X])
        checks.append(_stabilizable("2(i)", "(A, [B2, −X])", plant._subspaces, pair))
    if wanted("2(ii)") or wanted("3(ii)"):
        checks += [c for c in plant._structural_checks if wanted(c.label)]
    if wanted("3(i)"):
        checks += plant._checks_3i
    if wanted("3(iii)") or wanted("3(iv)"):
        checks += [c for c in plant._orthogonality if wanted(c.label)]
    order = {"2(i)": 0, "2(ii)": 1, "3(i)": 2, "3(ii)": 3, "3(iii)": 4, "3(iv)": 5}
    return AssumptionReport(tuple(sorted(checks, key=lambda c: order[c.label])))


def structural_checks(plant):
    """2(ii) and 3(ii): one Schur form of A serves them all."""
    A = plant._subspaces
    return (
        _detectable("2(ii)", "(C2, A)", plant.C2, A),
        _stabilizable("3(ii)", "(A, B2)", A, plant.B2),
        _detectable("3(ii)", "(C2, A)", plant.C2, A),
    )


def orthogonality_checks(plant):
    n, nu, ny = plant.n, plant.n_u, plant.n_y
    C1D1 = np.hstack([plant.C1, plant.D1])
    B1D2 = np.hstack([plant.B1.T, plant.D2.T])
    return (
        _orthogonal(
            "3(iii)",
            "D1ᵀ[C1 D1] = [0 I]",
            "D1",
            plant.D1.T @ C1D1,
            np.hstack([np.zeros((nu, n)), np.eye(nu)]),
            np.linalg.norm(plant.D1) * np.linalg.norm(C1D1),
        ),
        _orthogonal(
            "3(iv)",
            "D2[B1ᵀ D2ᵀ] = [0 I]",
            "D2",
            plant.D2 @ B1D2,
            np.hstack([np.zeros((ny, n)), np.eye(ny)]),
            np.linalg.norm(plant.D2) * np.linalg.norm(B1D2),
        ),
    )


def checks_3i(plant):
    """Assumption 3(i), for a regular plant on the pairs that its Riccati equations see.

    With cross terms, the LQR equation is that of ``(Ã_c, B2, C̃1)`` with
    ``Ã_c = A − B2R_u⁻¹D1ᵀC1``, ``C̃1 = (I − D1R_u⁻¹D1ᵀ)C1``, ``R_u = D1ᵀD1``, and the
    Kalman equation that of ``(Ã_f, B̃1, C2)`` with ``Ã_f = A − B1D2ᵀR_y⁻¹C2``,
    ``B̃1 = B1(I − D2ᵀR_y⁻¹D2)``, ``R_y = D2D2ᵀ``. Under Assumption 3(iii)–(iv) these
    are (A, B1) and (C1, A), the paper's 3(i), and are checked as such; a singular
    plant's 3(i) is also reported as the paper states it.
    """
    A, D1, D2 = plant._subspaces, plant.D1, plant.D2
    ortho_u, ortho_y = (c.holds for c in plant._orthogonality)
    if ortho_y or not _full_rank(D2, plant.n_y):
        kal = _stabilizable("3(i)", "(A, B1)", A, plant.B1)
    else:
        G = np.linalg.solve(D2 @ D2.T, np.hstack([plant.C2, D2]))  # R_y⁻¹[C2 D2]
        Af = plant.A - plant.B1 @ D2.T @ G[:, : plant.n]
        Bf = plant.B1 - plant.B1 @ D2.T @ G[:, plant.n :]
        pair = "(A − B1D2ᵀR_y⁻¹C2, B1(I − D2ᵀR_y⁻¹D2))"
        kal = _stabilizable("3(i)", pair, UnstableSubspaces(Af, discrete=plant.discrete), Bf)
    if ortho_u or not _full_rank(D1, plant.n_u):
        lqr = _detectable("3(i)", "(C1, A)", plant.C1, A)
    else:
        H = np.linalg.solve(D1.T @ D1, D1.T @ plant.C1)  # R_u⁻¹D1ᵀC1
        Ac = plant.A - plant.B2 @ H
        Cc = plant.C1 - D1 @ H
        pair = "((I − D1R_u⁻¹D1ᵀ)C1, A − B2R_u⁻¹D1ᵀC1)"
        lqr = _detectable("3(i)", pair, Cc, UnstableSubspaces(Ac, discrete=plant.discrete))
    return kal, lqr


def _full_rank(M: np.ndarray, want: int) -> bool:
    s = np.linalg.svd(M, compute_uv=False)
    return s.size == want and bool(s[-1] > REGULAR_RTOL * s[0])


@dataclass(frozen=True)
class AssumptionCheck:
    """One assumption (or one half of it) and whether it holds.

    Attributes
    ----------
    label : str
        The paper's label, ``"2(i)"``, ``"3(iii)"``...
    statement : str
        What it says, e.g. ``"(A, B2) stabilizable"``.
    holds : bool
    detail : str
        Empty when it holds; otherwise the one-line error message.
    modes : tuple of Mode
        The offending modes (uncontrollable/unobservable and not stable: closed right
        half-plane, or on/outside the unit circle for a discrete plant).
    """

    label: str
    statement: str
    holds: bool
    detail: str
    modes: tuple[Mode, ...]
    error: type[AssumptionError]
    matrix: str

    def raise_if_failed(self) -> None:
        """Raise the specific :class:`AssumptionError` subclass if the check failed."""
        if not self.holds:
            mode = self.modes[0].value if self.modes else None
            raise self.error(self.detail, assumption=self.label, matrix=self.matrix, mode=mode)


@dataclass(frozen=True)
class AssumptionReport:
    """The outcome of every assumption check; see :meth:`GeneralizedPlant.assumptions`."""

    checks: tuple[AssumptionCheck, ...]

    def holds(self, *labels: str) -> bool:
        """Whether every check whose label starts with one of ``labels`` holds."""
        return all(c.holds for c in self._select(labels))

    def require(self, *labels: str) -> None:
        """Raise the first failing check among ``labels`` (all checks when none is given)."""
        for c in self._select(labels):
            c.raise_if_failed()

    def failures(self) -> tuple[AssumptionCheck, ...]:
        """The checks that fail."""
        return tuple(c for c in self.checks if not c.holds)

    def _select(self, labels: tuple[str, ...]) -> list[AssumptionCheck]:
        return [c for c in self.checks if not labels or any(c.label.startswith(x) for x in labels)]

    def __str__(self) -> str:
        rows = [
            f"Assumption {c.label:7s} {c.statement:32s} "
            f"{'holds' if c.holds else 'FAILS: ' + c.detail}"
            for c in self.checks
        ]
        return "\n".join(rows)


def _format_mode(m: Mode) -> str:
    v = m.value
    val = f"{v.real:.6g}" if abs(v.imag) <= 1e-12 * max(1.0, abs(v)) else f"{v:.6g}"
    k = int(np.argmax(np.abs(m.vector)))
    return f"λ = {val} (eigenvector largest in state {k})"


def _not_stable(sub: UnstableSubspaces) -> str:
    """Why a mode counts as not stable, in the time base of ``sub``."""
    if sub.discrete:
        return "is not inside the unit circle (|λ| ≥ 1 − 1e-6·max(1, ‖A‖₁))"
    return "is not stable (Re λ ≥ −1e-6·max(1, ‖A‖₁))"


def _modes_check(label, pair, sub: UnstableSubspaces, bad, kind: str) -> AssumptionCheck:
    """Assumption ``label`` on ``pair``: stabilizable or detectable (``kind``) unless ``bad``."""
    stab = kind == "stabilizable"
    detail = (
        f"Assumption {label} fails: {pair} is not {kind}: "
        f"{'uncontrollable' if stab else 'unobservable'} mode {_format_mode(bad[0])} "
        f"{_not_stable(sub)}" + (f" (and {len(bad) - 1} more)" if len(bad) > 1 else "")
        if bad
        else ""
    )
    error = StabilizabilityError if stab else DetectabilityError
    return AssumptionCheck(label, f"{pair} {kind}", not bad, detail, tuple(bad), error, pair)


def _stabilizable(label, pair, sub: UnstableSubspaces, B) -> AssumptionCheck:
    return _modes_check(label, pair, sub, sub.uncontrollable(B), "stabilizable")


def _detectable(label, pair, C, sub: UnstableSubspaces) -> AssumptionCheck:
    return _modes_check(label, pair, sub, sub.unobservable(C), "detectable")


def _orthogonal(label, statement, matrix, got, want, scale) -> AssumptionCheck:
    err = float(np.linalg.norm(got - want))
    tol = ORTHOGONALITY_RTOL * max(1.0, float(scale))
    holds = err <= tol
    detail = (
        ""
        if holds
        else (
            f"Assumption {label} fails: {statement} is violated by {err:.3g} (Frobenius); "
            "Theorem 2 needs it; use method='lmi' (Theorem 1) for such plants"
        )
    )
    return AssumptionCheck(label, statement, holds, detail, (), OrthogonalityError, matrix)
