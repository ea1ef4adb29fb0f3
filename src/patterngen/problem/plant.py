"""The generalized plant (1) and the standing assumptions 2 and 3 of the paper.

    ẋ = A x + B1 w + B2 u,   p = Cp x + Dp u,   z = C1 x + D1 u,   y = C2 x + D2 w.   (1)

With ``dt > 0`` (python-control's meaning) the plant is the discrete-time
``x⁺ = A x + B1 w + B2 u`` with the same outputs, and every "stable" below means "inside the
unit circle" (:mod:`patterngen.design.theorem2`).

Ludeke & Iwasaki, "Linear Optimal Control for Autonomous Pattern Generation", IEEE TAC,
doi:10.1109/TAC.2023.3326866.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .._arrays import as_matrix
from ..errors import (
    AssumptionError,
    DetectabilityError,
    DimensionError,
    OrthogonalityError,
    StabilizabilityError,
)
from ..linalg.structure import Mode, UnstableSubspaces
from ..timebase import is_discrete, validate_dt

__all__ = ["AssumptionCheck", "AssumptionReport", "GeneralizedPlant"]

ORTHOGONALITY_RTOL = 1e-9
#: A singular value of D1 (D2) below this fraction of the largest makes the plant singular
#: (not regular): the Riccati route then does not apply.
REGULAR_RTOL = 1e-10


@dataclass(frozen=True, eq=False)
class GeneralizedPlant:
    """The generalized plant (1), validated and immutable.

    Parameters
    ----------
    A : (n, n) array_like
    B1 : (n, n_w) array_like
        Disturbance input matrix.
    B2 : (n, n_u) array_like
        Control input matrix.
    C1 : (n_z, n) array_like
        Performance output ``z = C1 x + D1 u``.
    D1 : (n_z, n_u) array_like
    C2 : (n_y, n) array_like
        Measured output ``y = C2 x + D2 w``.
    D2 : (n_y, n_w) array_like
    Cp : (n_p, n) array_like, optional
        Pattern output ``p = Cp x + Dp u``; needed only when the pattern's Π is given
        and (X, U) is to be computed from the regulator equation (9).
    Dp : (n_p, n_u) array_like, optional
        Defaults to zero when ``Cp`` is given.
    dt : float or True, optional
        The time base, as python-control's ``dt``: ``0`` (default) for the continuous
        plant (1), a sampling period ``dt > 0`` (or ``True``, period unspecified) for the
        discrete plant ``x⁺ = A x + B1 w + B2 u``.

    Raises
    ------
    DimensionError
        If a matrix does not have the shape implied by ``A``, ``B1``, ``B2``, ``C1``, ``C2``.
    NonFiniteError
        If a matrix holds NaN or Inf.
    TimebaseError
        If ``dt`` is negative, not finite or not a number.

    Examples
    --------
    >>> P = GeneralizedPlant(A=[[0.0, 1.0], [0.0, 0.0]], B1=[[0.0, 0.0], [1.0, 0.0]],
    ...                      B2=[[0.0], [1.0]], C1=[[1.0, 0.0], [0.0, 0.0]],
    ...                      D1=[[0.0], [1.0]], C2=[[1.0, 0.0]], D2=[[0.0, 1.0]])
    >>> P.n, P.n_u, P.n_w, P.n_y, P.n_z
    (2, 1, 2, 1, 2)
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    D1: np.ndarray
    C2: np.ndarray
    D2: np.ndarray
    Cp: np.ndarray | None = None
    Dp: np.ndarray | None = None
    dt: float | bool = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt", validate_dt(self.dt))
        A = as_matrix(self.A, "A")
        n = A.shape[0]
        if A.shape != (n, n):
            raise DimensionError(f"matrix A should be square, got shape {A.shape}")
        B1 = as_matrix(self.B1, "B1", (n, None), hint="rows of B1 = n = rows of A")
        B2 = as_matrix(self.B2, "B2", (n, None), hint="rows of B2 = n = rows of A")
        C1 = as_matrix(self.C1, "C1", (None, n), hint="columns of C1 = n = rows of A")
        C2 = as_matrix(self.C2, "C2", (None, n), hint="columns of C2 = n = rows of A")
        nw, nu, nz, ny = B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]
        D1 = as_matrix(self.D1, "D1", (nz, nu), hint="D1 is (rows of C1) × (columns of B2)")
        D2 = as_matrix(self.D2, "D2", (ny, nw), hint="D2 is (rows of C2) × (columns of B1)")
        for name, dim in (("n", n), ("n_w", nw), ("n_u", nu), ("n_z", nz), ("n_y", ny)):
            if dim == 0:
                raise DimensionError(f"the plant has {name} = 0; every signal needs a size ≥ 1")
        Cp, Dp = self.Cp, self.Dp
        if Cp is None and Dp is not None:
            raise DimensionError("matrix Dp was given without Cp; give both or neither")
        if Cp is not None:
            Cp = as_matrix(Cp, "Cp", (None, n), hint="columns of Cp = n = rows of A")
            Dp = np.zeros((Cp.shape[0], nu)) if Dp is None else Dp
            Dp = as_matrix(Dp, "Dp", (Cp.shape[0], nu), hint="Dp is (rows of Cp) × n_u")
        for name, value in zip(
            ("A", "B1", "B2", "C1", "D1", "C2", "D2", "Cp", "Dp"),
            (A, B1, B2, C1, D1, C2, D2, Cp, Dp),
            strict=True,
        ):
            object.__setattr__(self, name, value)

    @property
    def discrete(self) -> bool:
        """Whether the plant is discrete-time (``dt > 0`` or ``dt = True``)."""
        return is_discrete(self.dt)

    @property
    def matrices(self) -> tuple[np.ndarray, ...]:
        """``(A, B1, B2, C1, D1, C2, D2)``, the data of (1) in the paper's order."""
        return self.A, self.B1, self.B2, self.C1, self.D1, self.C2, self.D2

    # -- sizes ---------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def n_w(self) -> int:
        """Disturbance dimension."""
        return self.B1.shape[1]

    @property
    def n_u(self) -> int:
        """Control input dimension."""
        return self.B2.shape[1]

    @property
    def n_z(self) -> int:
        """Performance output dimension."""
        return self.C1.shape[0]

    @property
    def n_y(self) -> int:
        """Measured output dimension."""
        return self.C2.shape[0]

    @property
    def n_p(self) -> int:
        """Pattern output dimension (0 when Cp is not given)."""
        return 0 if self.Cp is None else self.Cp.shape[0]

    # -- python-control interoperability -------------------------------------------------
    @classmethod
    def from_statespace(cls, P, nmeas: int, ncon: int, *, Cp=None, Dp=None) -> GeneralizedPlant:
        """Build from a python-control ``StateSpace`` with inputs ``[w; u]``, outputs ``[z; y]``.

        The partition follows python-control's ``h2syn(P, nmeas, ncon)``: the last
        ``ncon`` inputs are ``u`` and the last ``nmeas`` outputs are ``y``. The blocks
        ``D11`` (z from w) and ``D22`` (y from u) must be zero, as in (1). The plant takes
        the time base ``P.dt``.

        Examples
        --------
        >>> import control
        >>> G = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
        >>> GeneralizedPlant.from_statespace(G, nmeas=1, ncon=1).n
        1
        """
        A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
        nw, nz = B.shape[1] - ncon, C.shape[0] - nmeas
        if nw < 1 or nz < 1:
            raise DimensionError(
                f"StateSpace with {B.shape[1]} inputs and {C.shape[0]} outputs "
                f"cannot hold ncon={ncon} controls and nmeas={nmeas} outputs"
            )
        if np.any(D[:nz, :nw]) or np.any(D[nz:, nw:]):
            raise DimensionError(
                "the StateSpace has a nonzero D11 (z from w) or D22 (y from u) "
                "block; plant (1) has neither"
            )
        return cls(
            A=A,
            B1=B[:, :nw],
            B2=B[:, nw:],
            C1=C[:nz],
            D1=D[:nz, nw:],
            C2=C[nz:],
            D2=D[nz:, :nw],
            Cp=Cp,
            Dp=Dp,
            dt=getattr(P, "dt", 0) or 0,
        )

    @classmethod
    def from_lqg(
        cls, A, B, C, *, Q, R, N=None, G=None, QN, RN, NN=None, Cp=None, Dp=None, dt=0.0
    ) -> GeneralizedPlant:
        """Build the plant from LQG weights, in python-control's conventions.

        The plant is ``ẋ = A x + B u + G w_p``, ``y = C x + v`` with process noise w_p of
        covariance QN, measurement noise v of covariance RN and ``E{w_p vᵀ} = NN``, and
        the cost ``x'Qx + 2x'Nu + u'Ru`` (as for ``control.lqr(A, B, Q, R, N)`` and
        ``control.lqe(A, G, C, QN, RN, NN)``). Returned is the generalized plant (1) with

            [C1 D1]ᵀ[C1 D1] = [[Q, N], [Nᵀ, R]],
            [B1; D2][B1; D2]ᵀ = [[G QN Gᵀ, G NN], [NNᵀGᵀ, RN]],

        whose transient cost is the same for every controller (SPEC-NOTES §7; tested).
        Its w and z are normalized (unit-intensity) signals: ``n_w`` and ``n_z`` are the
        ranks of the two weight matrices.

        Parameters
        ----------
        A : (n, n) array_like
        B : (n, n_u) array_like
        C : (n_y, n) array_like
        Q : (n, n) array_like
            State weight, symmetric PSD.
        R : (n_u, n_u) array_like
            Input weight; positive definite for the Riccati route (regular plant).
        N : (n, n_u) array_like, optional
            Cross weight.
        G : (n, n_g) array_like, optional
            Process-noise input matrix; the identity when omitted.
        QN : (n_g, n_g) array_like
            Process-noise covariance.
        RN : (n_y, n_y) array_like
            Measurement-noise covariance; positive definite for the Riccati route.
        NN : (n_g, n_y) array_like, optional
            Cross-covariance of process and measurement noise.
        Cp, Dp : array_like, optional
            The pattern output, as in the constructor.
        dt : float or True, optional
            The time base, as in the constructor (the weights and covariances are then
            those of the discrete problem, per sample).

        Raises
        ------
        AssumptionError
            If a weight is not symmetric positive semidefinite (the message names it).
        DimensionError, NonFiniteError
            For malformed matrices.

        Examples
        --------
        >>> P = GeneralizedPlant.from_lqg([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]],
        ...     [[1.0, 0.0]], Q=np.eye(2), R=[[0.1]], QN=np.eye(2), RN=[[1e-4]])
        >>> P.n_w, P.n_z, bool(np.allclose(P.D2 @ P.D2.T, 1e-4))
        (3, 3, True)
        """
        from .weights import noise_factor, performance_factor

        A = as_matrix(A, "A")
        n = A.shape[0]
        B = as_matrix(B, "B", (n, None), hint="rows of B = n = rows of A")
        C = as_matrix(C, "C", (None, n), hint="columns of C = n = rows of A")
        C1, D1 = performance_factor(Q, R, N, n=n, nu=B.shape[1])
        B1, D2 = noise_factor(G, QN, RN, NN, n=n, ny=C.shape[0])
        return cls(A=A, B1=B1, B2=B, C1=C1, D1=D1, C2=C, D2=D2, Cp=Cp, Dp=Dp, dt=dt)

    def to_statespace(self):
        """Return the plant as a python-control ``StateSpace`` from ``[w; u]`` to ``[z; y]``.

        Its ``dt`` is the plant's.
        """
        import control

        B = np.hstack([self.B1, self.B2])
        C = np.vstack([self.C1, self.C2])
        D = np.block(
            [[np.zeros((self.n_z, self.n_w)), self.D1], [self.D2, np.zeros((self.n_y, self.n_u))]]
        )
        return control.ss(
            self.A,
            B,
            C,
            D,
            inputs=[f"w[{i}]" for i in range(self.n_w)] + [f"u[{i}]" for i in range(self.n_u)],
            outputs=[f"z[{i}]" for i in range(self.n_z)] + [f"y[{i}]" for i in range(self.n_y)],
            states=[f"x[{i}]" for i in range(self.n)],
            name="plant",
            dt=self.dt,
        )

    # -- assumptions ---------------------------------------------------------------------
    def assumptions(
        self, X: np.ndarray | None = None, *, only: tuple[str, ...] | None = None
    ) -> AssumptionReport:
        """Report which of Assumptions 2 and 3 hold, and the offending modes of those that fail.

        Parameters
        ----------
        X : (n, r) array_like, optional
            The regulator solution; when given, Assumption 2(i)'s stabilizability of
            ``(A, [B2, −X])`` is included. (Its regulator-equation part is checked by
            :func:`patterngen.regulator_residual`.)
        only : tuple of str, optional
            Evaluate only the checks whose labels start with one of these (e.g.
            ``("3(ii)", "2(ii)")``); a design asks only for what it needs, because a
            regular plant's 3(i) costs two more Schur forms.

        Examples
        --------
        >>> P = GeneralizedPlant(A=[[1.0]], B1=[[1.0, 0.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
        ...                      D1=[[0.0], [1.0]], C2=[[1.0]], D2=[[0.0, 1.0]])
        >>> P.assumptions().holds("3")
        True
        """

        def wanted(label: str) -> bool:
            return only is None or any(label.startswith(x) for x in only)

        checks = []
        if X is not None and wanted("2(i)"):
            X = as_matrix(X, "X", (self.n, None))
            pair = np.hstack([self.B2, -X])
            checks.append(_stabilizable("2(i)", "(A, [B2, −X])", self._subspaces, pair))
        if wanted("2(ii)") or wanted("3(ii)"):
            checks += [c for c in self._structural_checks if wanted(c.label)]
        if wanted("3(i)"):
            checks += self._checks_3i
        if wanted("3(iii)") or wanted("3(iv)"):
            checks += [c for c in self._orthogonality if wanted(c.label)]
        order = {"2(i)": 0, "2(ii)": 1, "3(i)": 2, "3(ii)": 3, "3(iii)": 4, "3(iv)": 5}
        return AssumptionReport(tuple(sorted(checks, key=lambda c: order[c.label])))

    @cached_property
    def _subspaces(self) -> UnstableSubspaces:
        return self._unstable(self.A)

    def _unstable(self, A) -> UnstableSubspaces:
        """The not-stable subspaces of ``A`` in this plant's time base."""
        return UnstableSubspaces(A, discrete=self.discrete)

    @cached_property
    def _structural_checks(self) -> tuple[AssumptionCheck, ...]:
        """2(ii) and 3(ii): one Schur form of A serves them all."""
        A = self._subspaces
        return (
            _detectable("2(ii)", "(C2, A)", self.C2, A),
            _stabilizable("3(ii)", "(A, B2)", A, self.B2),
            _detectable("3(ii)", "(C2, A)", self.C2, A),
        )

    @cached_property
    def _orthogonality(self) -> tuple[AssumptionCheck, AssumptionCheck]:
        n, nu, ny = self.n, self.n_u, self.n_y
        C1D1 = np.hstack([self.C1, self.D1])
        B1D2 = np.hstack([self.B1.T, self.D2.T])
        return (
            _orthogonal(
                "3(iii)",
                "D1ᵀ[C1 D1] = [0 I]",
                "D1",
                self.D1.T @ C1D1,
                np.hstack([np.zeros((nu, n)), np.eye(nu)]),
                np.linalg.norm(self.D1) * np.linalg.norm(C1D1),
            ),
            _orthogonal(
                "3(iv)",
                "D2[B1ᵀ D2ᵀ] = [0 I]",
                "D2",
                self.D2 @ B1D2,
                np.hstack([np.zeros((ny, n)), np.eye(ny)]),
                np.linalg.norm(self.D2) * np.linalg.norm(B1D2),
            ),
        )

    @cached_property
    def _checks_3i(self) -> tuple[AssumptionCheck, AssumptionCheck]:
        """Assumption 3(i), for a regular plant on the pairs that its Riccati equations see.

        With cross terms, the LQR equation is that of ``(Ã_c, B2, C̃1)`` with
        ``Ã_c = A − B2R_u⁻¹D1ᵀC1``, ``C̃1 = (I − D1R_u⁻¹D1ᵀ)C1``, ``R_u = D1ᵀD1``, and the
        Kalman equation that of ``(Ã_f, B̃1, C2)`` with ``Ã_f = A − B1D2ᵀR_y⁻¹C2``,
        ``B̃1 = B1(I − D2ᵀR_y⁻¹D2)``, ``R_y = D2D2ᵀ``. Under Assumption 3(iii)–(iv) these
        are (A, B1) and (C1, A), the paper's 3(i), and are checked as such; a singular
        plant's 3(i) is also reported as the paper states it.
        """
        A, D1, D2 = self._subspaces, self.D1, self.D2
        ortho_u, ortho_y = (c.holds for c in self._orthogonality)
        if ortho_y or not _full_rank(D2, self.n_y):
            kal = _stabilizable("3(i)", "(A, B1)", A, self.B1)
        else:
            G = np.linalg.solve(D2 @ D2.T, np.hstack([self.C2, D2]))  # R_y⁻¹[C2 D2]
            Af = self.A - self.B1 @ D2.T @ G[:, : self.n]
            Bf = self.B1 - self.B1 @ D2.T @ G[:, self.n :]
            pair = "(A − B1D2ᵀR_y⁻¹C2, B1(I − D2ᵀR_y⁻¹D2))"
            kal = _stabilizable("3(i)", pair, self._unstable(Af), Bf)
        if ortho_u or not _full_rank(D1, self.n_u):
            lqr = _detectable("3(i)", "(C1, A)", self.C1, A)
        else:
            H = np.linalg.solve(D1.T @ D1, D1.T @ self.C1)  # R_u⁻¹D1ᵀC1
            Ac = self.A - self.B2 @ H
            Cc = self.C1 - D1 @ H
            pair = "((I − D1R_u⁻¹D1ᵀ)C1, A − B2R_u⁻¹D1ᵀC1)"
            lqr = _detectable("3(i)", pair, Cc, self._unstable(Ac))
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


def _stabilizable(label, pair, sub: UnstableSubspaces, B) -> AssumptionCheck:
    bad = sub.uncontrollable(B)
    detail = (
        ""
        if not bad
        else (
            f"Assumption {label} fails: {pair} is not stabilizable: uncontrollable mode "
            f"{_format_mode(bad[0])} {_not_stable(sub)}"
            + (f" (and {len(bad) - 1} more)" if len(bad) > 1 else "")
        )
    )
    return AssumptionCheck(
        label, f"{pair} stabilizable", not bad, detail, tuple(bad), StabilizabilityError, pair
    )


def _detectable(label, pair, C, sub: UnstableSubspaces) -> AssumptionCheck:
    bad = sub.unobservable(C)
    detail = (
        ""
        if not bad
        else (
            f"Assumption {label} fails: {pair} is not detectable: unobservable mode "
            f"{_format_mode(bad[0])} {_not_stable(sub)}"
            + (f" (and {len(bad) - 1} more)" if len(bad) > 1 else "")
        )
    )
    return AssumptionCheck(
        label, f"{pair} detectable", not bad, detail, tuple(bad), DetectabilityError, pair
    )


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
