"""Shared by the design routes: input checks, (X, U), and the named controller they return."""

from __future__ import annotations

from .._arrays import as_matrix
from ..errors import DimensionError, RegulatorEquationError
from ..problem.pattern import TargetPattern
from ..problem.plant import GeneralizedPlant
from ..problem.regulator import FEASIBILITY_RTOL, regulator_residual, solve_regulator
from ..timebase import require_same_timebase

__all__ = ["check_types", "named_controller", "resolve_xu"]


def check_types(plant, pattern) -> None:
    """Refuse anything but a GeneralizedPlant and a TargetPattern of the same time base."""
    if not isinstance(plant, GeneralizedPlant):
        raise DimensionError(
            f"plant should be a patterngen.GeneralizedPlant, got "
            f"{type(plant).__name__}; see GeneralizedPlant.from_statespace"
        )
    if not isinstance(pattern, TargetPattern):
        raise DimensionError(
            f"pattern should be a patterngen.TargetPattern, got {type(pattern).__name__}"
        )
    require_same_timebase(plant, pattern)


def resolve_xu(plant: GeneralizedPlant, pattern: TargetPattern, X, U, *, K=None, solved=None):
    """Return a validated (X, U) satisfying (9) and the per-equation residuals.

    A given ``(X, U)`` is checked against (9); without one, (9) is solved (it needs Π and
    Cp) and the minimum-‖U‖_F solution is taken (Section II-C). ``solved`` (a
    :class:`~patterngen.linalg.care_pair.Later` of :func:`solve_regulator`) is that
    solution computed already; its error, if any, is raised here.

    Raises
    ------
    RegulatorEquationError
        If a given (X, U) violates (9) (Assumption 2(i)).
    RegulatorInfeasibleError
        If (9) has no solution.
    """
    if (X is None) != (U is None):
        raise DimensionError("give both X and U, or neither (then (9) is solved from Π)")
    if X is None:
        if pattern.Pi is None or plant.Cp is None:
            raise DimensionError(
                "no (X, U) given and the regulator equation (9) cannot be "
                "solved: it needs the pattern's Π and the plant's Cp"
            )
        sol = solve_regulator(plant, pattern, K=K) if solved is None else solved.get()
        return sol.X, sol.U, regulator_residual(plant, pattern, sol.X, sol.U)
    X = as_matrix(X, "X", (plant.n, pattern.r), hint="X is n × r")
    U = as_matrix(U, "U", (plant.n_u, pattern.r), hint="U is n_u × r")
    res = regulator_residual(plant, pattern, X, U)
    for key, value in res.items():
        if not value <= FEASIBILITY_RTOL:
            what = "X Λ = A X + B2 U" if key == "regulator" else "Π = Cp X + Dp U"
            raise RegulatorEquationError(
                f"Assumption 2(i) fails: the given (X, U) violate the regulator equation (9) "
                f"{what}: relative residual {value:.2e} > {FEASIBILITY_RTOL:.0e}",
                assumption="2(i)",
                matrix="(X, U)",
            )
    return X, U, res


def named_controller(matrices, plant: GeneralizedPlant, states, name: str, *, measured="y"):
    """``control.ss`` of ``(A_K, B_K, C_K, D_K)`` from ``measured`` (``"y"`` or ``"x"``) to u.

    ``states`` lists ``(label, count)`` blocks, e.g. ``(("xhat", n), ("xi", r))`` gives
    the states ``xhat[0], …, xi[r-1]``; the controller has the plant's ``dt``.
    """
    import control

    n_in = plant.n_y if measured == "y" else plant.n
    return control.ss(
        *matrices,
        inputs=[f"{measured}[{k}]" for k in range(n_in)],
        outputs=[f"u[{k}]" for k in range(plant.n_u)],
        states=[f"{label}[{i}]" for label, count in states for i in range(count)],
        name=name,
        dt=plant.dt,
    )
