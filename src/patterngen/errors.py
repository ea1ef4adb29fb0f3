"""The exception hierarchy of patterngen.

Every error the library raises on purpose is a :class:`PatterngenError`. Each one also
subclasses the built-in exception a Python user would expect (``ValueError`` for bad
data, ``numpy.linalg.LinAlgError`` for a numerical failure, ``ImportError`` for a
missing optional dependency), in the manner of python-control's ``ControlDimension``.

The message of every exception is a single line that names the matrix, the assumption
and, where there is one, the offending mode, so that the command-line interface can
print it verbatim.
"""

from __future__ import annotations

from numpy.linalg import LinAlgError

__all__ = [
    "AdmissibilityError",
    "AssumptionError",
    "ConditioningWarning",
    "DetectabilityError",
    "DimensionError",
    "ExportError",
    "GeneratorError",
    "MissingDependencyError",
    "NonFiniteError",
    "OrthogonalityError",
    "ParameterError",
    "PatternAssumptionError",
    "PatterngenError",
    "RankDeficiencyError",
    "RegulatorEquationError",
    "RegulatorInfeasibleError",
    "RiccatiError",
    "RiccatiFallbackWarning",
    "RobustnessError",
    "SchedulerError",
    "SerialFallbackWarning",
    "SimulationError",
    "SolverError",
    "StabilizabilityError",
    "TimebaseError",
    "VerificationError",
]


class PatterngenError(Exception):
    """Base class of every error raised on purpose by patterngen."""

    def __reduce__(self):
        # Pickle (the CARE helper process sends errors back) keeps the attributes, and does
        # not call __init__, whose keyword-only arguments are not in ``args``.
        return (_rebuild, (type(self), self.args, self.__dict__))


def _rebuild(cls, args, state):
    error = cls.__new__(cls, *args)
    error.args = args
    error.__dict__.update(state)
    return error


class DimensionError(PatterngenError, ValueError):
    """A matrix has the wrong shape; the message names it and gives both shapes."""


class TimebaseError(DimensionError):
    """Objects disagree on their time base (``dt``), or a route does not support it.

    The plant, the pattern and a controller must all be continuous (``dt = 0``) or all
    discrete with the same sampling period; the LMI, state-feedback and baseline routes
    exist only in continuous time.
    """


class NonFiniteError(PatterngenError, ValueError):
    """A matrix holds NaN or Inf; the message names the matrix and the first entry."""


class AssumptionError(PatterngenError, ValueError):
    """A standing assumption of the paper does not hold.

    Attributes
    ----------
    assumption : str
        The paper's label, e.g. ``"1"``, ``"2(i)"``, ``"3(iii)"``.
    matrix : str
        The matrix (or pair) the assumption is about, e.g. ``"(A, B2)"``.
    mode : complex or None
        The offending eigenvalue, when the failure is a mode.
    """

    def __init__(
        self, message: str, *, assumption: str, matrix: str, mode: complex | None = None
    ) -> None:
        super().__init__(message)
        self.assumption = assumption
        self.matrix = matrix
        self.mode = mode


class PatternAssumptionError(AssumptionError):
    """Assumption 1: Λ has an eigenvalue with negative real part."""


class StabilizabilityError(AssumptionError):
    """A pair (A, B) has an uncontrollable mode in the closed right half-plane."""


class DetectabilityError(AssumptionError):
    """A pair (C, A) has an unobservable mode in the closed right half-plane."""


class OrthogonalityError(AssumptionError):
    """Assumption 3(iii) or 3(iv), D1ᵀ[C1 D1] = [0 I] or D2[B1ᵀ D2ᵀ] = [0 I], fails."""


class RankDeficiencyError(AssumptionError):
    """A matrix the route needs of full rank is rank deficient: D1 (full column rank) or D2
    (full row rank) for the Riccati route, which needs a regular plant."""


class RegulatorEquationError(AssumptionError):
    """Assumption 2(i): a user-given (X, U) does not satisfy the regulator equation (9)."""


class RegulatorInfeasibleError(PatterngenError, ValueError):
    """The regulator equation (9) has no solution for the given (Π, Λ).

    Attributes
    ----------
    residual : float
        The relative residual of the least-squares solution.
    """

    def __init__(self, message: str, *, residual: float) -> None:
        super().__init__(message)
        self.residual = residual


class RobustnessError(PatterngenError, ValueError):
    """A robust design (``robust_to=``) cannot be made: more independent first-order
    invariance constraints than free parameters of (25), or a malformed uncertainty
    direction (unknown key, a direction that is zero). The message names the counts or
    the direction and what would help."""


class AdmissibilityError(PatterngenError, ValueError):
    """A controller is not admissible (Definition 1) where admissibility is required."""


class SimulationError(PatterngenError, ValueError):
    """A simulation cannot be set up (time grid, impulse times) or its integration failed."""


class GeneratorError(PatterngenError, ValueError):
    """A nonlinear pattern generator (54) is malformed or does not fit its controller."""


class ExportError(PatterngenError, ValueError):
    """A design cannot be exported as C code: a continuous design (give ``dt``), a route
    other than the discrete Theorem 2, a name that is not a C identifier, or generator
    parameters outside their stability region (:func:`patterngen.export_c`)."""


class RiccatiError(PatterngenError, LinAlgError):
    """No Riccati back end produced a verified stabilizing solution."""


class SolverError(PatterngenError, LinAlgError):
    """An optimization solver (the LMI route) did not return an optimal solution."""


class VerificationError(PatterngenError, LinAlgError):
    """A design failed its own check (residual, spectrum or cost) and was not returned."""


class ConditioningWarning(UserWarning):
    """A design succeeded but is numerically fragile (e.g. very large optimal gains)."""


class RiccatiFallbackWarning(UserWarning):
    """A fast Riccati back end failed its checks; the sound scipy back end was used instead."""


class MissingDependencyError(PatterngenError, ImportError):
    """An optional dependency is missing; the message names the extra to install."""


class ParameterError(PatterngenError, ValueError):
    """A sweep parameter (``--set PATH=GRID``) is malformed, unknown, or its grid too large."""


class SchedulerError(PatterngenError, ConnectionError):
    """The Dask scheduler of a sweep or robustness study cannot be reached or started."""


class SerialFallbackWarning(UserWarning):
    """dask.distributed is not installed: a sweep or robustness study runs serially."""
