"""The generalized plant (1) and the standing assumptions 2 and 3 of the paper.

    ẋ = A x + B1 w + B2 u,   p = Cp x + Dp u,   z = C1 x + D1 u,   y = C2 x + D2 w.   (1)

With ``dt > 0`` (python-control's meaning) the plant is the discrete-time
``x⁺ = A x + B1 w + B2 u`` with the same outputs, and every "stable" below means "inside the
unit circle" (:mod:`patterngen.design.theorem2`).

Ludeke & Iwasaki, "Linear Optimal Control for Autonomous Pattern Generation", IEEE TAC,
doi:10.1109/TAC.2023.3326866.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .._arrays import as_matrix
from ..errors import DimensionError
from ..linalg.structure import UnstableSubspaces
from ..timebase import is_discrete, validate_dt
from .assumptions import (
    ORTHOGONALITY_RTOL,
    REGULAR_RTOL,
    AssumptionCheck,
    AssumptionReport,
    assumption_report,
    checks_3i,
    orthogonality_checks,
    structural_checks,
)

__all__ = [
    "ORTHOGONALITY_RTOL",
    "REGULAR_RTOL",
    "AssumptionCheck",
    "AssumptionReport",
    "GeneralizedPlant",
    "state_feedback_plant",
]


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

    # -- assumptions (problem/assumptions.py) ------------------------------------------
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
        if X is not None:
            X = as_matrix(X, "X", (self.n, None))
        return assumption_report(self, X, only)

    @cached_property
    def _subspaces(self) -> UnstableSubspaces:
        """The not-stable subspaces of A in this plant's time base (one Schur form)."""
        return UnstableSubspaces(self.A, discrete=self.discrete)

    @cached_property
    def _structural_checks(self):
        return structural_checks(self)

    @cached_property
    def _orthogonality(self):
        return orthogonality_checks(self)

    @cached_property
    def _checks_3i(self):
        return checks_3i(self)


def state_feedback_plant(plant: GeneralizedPlant) -> GeneralizedPlant:
    """The plant with ``y = x``: ``C2 = I``, ``D2 = 0`` (on which Corollary 1's state
    feedback is evaluated).

    Examples
    --------
    >>> from patterngen.examples import double_integrator
    >>> state_feedback_plant(double_integrator()[0]).C2.tolist()
    [[1.0, 0.0], [0.0, 1.0]]
    """
    return dataclasses.replace(plant, C2=np.eye(plant.n), D2=np.zeros((plant.n, plant.n_w)))
