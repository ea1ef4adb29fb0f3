"""patterngen: optimal linear control for autonomous pattern generation.

Implements Ludeke & Iwasaki, "Linear Optimal Control for Autonomous Pattern Generation",
IEEE Transactions on Automatic Control, doi:10.1109/TAC.2023.3326866.
"""

from . import errors
from .analysis import (
    AdmissibilityReport,
    TransientCost,
    check_admissible,
    closed_loop,
    transient_cost,
)
from .design import DesignResult, baseline, design, robust_tradeoff, uncertainty_directions, varrho
from .design.robust import RobustnessReport, TradeoffCurve
from .discretize import c2d
from .errors import (
    AssumptionError,
    DetectabilityError,
    DimensionError,
    NonFiniteError,
    OrthogonalityError,
    PatternAssumptionError,
    PatterngenError,
    RegulatorEquationError,
    RegulatorInfeasibleError,
    RiccatiError,
    RobustnessError,
    StabilizabilityError,
    TimebaseError,
    VerificationError,
)
from .parallel import RobustnessResult, SweepResult, robustness, sweep
from .pattern import TargetPattern, combine, constant, jordan, oscillation, ramp
from .plant import AssumptionReport, GeneralizedPlant
from .regulator import (
    DualRegulatorSolutionSet,
    RegulatorSolutionSet,
    dual_regulator_residual,
    regulator_residual,
    solve_dual_regulator,
    solve_regulator,
)

__version__ = "0.1.0"

__all__ = [
    "AdmissibilityReport",
    "AssumptionError",
    "AssumptionReport",
    "DesignResult",
    "DetectabilityError",
    "DimensionError",
    "DualRegulatorSolutionSet",
    "GeneralizedPlant",
    "NonFiniteError",
    "OrthogonalityError",
    "PatternAssumptionError",
    "PatterngenError",
    "RegulatorEquationError",
    "RegulatorInfeasibleError",
    "RegulatorSolutionSet",
    "RiccatiError",
    "RobustnessError",
    "RobustnessReport",
    "RobustnessResult",
    "StabilizabilityError",
    "SweepResult",
    "TargetPattern",
    "TimebaseError",
    "TradeoffCurve",
    "TransientCost",
    "VerificationError",
    "baseline",
    "c2d",
    "check_admissible",
    "closed_loop",
    "combine",
    "constant",
    "design",
    "dual_regulator_residual",
    "errors",
    "jordan",
    "oscillation",
    "ramp",
    "regulator_residual",
    "robust_tradeoff",
    "robustness",
    "solve_dual_regulator",
    "solve_regulator",
    "sweep",
    "transient_cost",
    "uncertainty_directions",
    "varrho",
]
