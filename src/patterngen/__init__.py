"""patterngen: optimal linear control for autonomous pattern generation.

Implements Ludeke & Iwasaki, "Linear Optimal Control for Autonomous Pattern Generation",
IEEE Transactions on Automatic Control, doi:10.1109/TAC.2023.3326866.
"""

from . import errors, examples
from ._version import __version__  # noqa: F401  (the package version, one place)
from .analysis import (
    AdmissibilityReport,
    TransientCost,
    check_admissible,
    closed_loop,
    transient_cost,
)
from .circulant import CirculantDesignResult, CirculantPlant, travelling_wave
from .design import DesignResult, baseline, design, uncertainty_directions, varrho
from .design.theorem2.robust import RobustnessReport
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
from .io.ccode import export_c
from .parallel import RobustnessResult, SweepResult, robustness, sweep
from .parallel.tradeoff import TradeoffCurve, robust_tradeoff
from .problem.discretize import c2d
from .problem.pattern import TargetPattern, combine, constant, jordan, oscillation, ramp
from .problem.plant import AssumptionReport, GeneralizedPlant
from .problem.regulator import (
    DualRegulatorSolutionSet,
    RegulatorSolutionSet,
    dual_regulator_residual,
    regulator_residual,
    solve_dual_regulator,
    solve_regulator,
)

# Module paths that the 0.1 documentation named, before the modules moved into their
# rooms (problem/, io/): the same module objects under their old names, so that
# ``from patterngen.spec import spec_from_mapping`` keeps working.
_MOVED = {
    "plant": "problem.plant",
    "pattern": "problem.pattern",
    "regulator": "problem.regulator",
    "normalize": "problem.normalize",
    "weights": "problem.weights",
    "discretize": "problem.discretize",
    "nonlinear_plant": "problem.nonlinear",
    "spec": "io.spec",
    "spec_patterns": "io.patterns",
    "exchange": "io.exchange",
}


def _alias_moved_modules() -> None:
    import importlib
    import sys

    for old, new in _MOVED.items():
        module = importlib.import_module(f"{__name__}.{new}")
        sys.modules.setdefault(f"{__name__}.{old}", module)
        globals().setdefault(old, module)


_alias_moved_modules()

__all__ = [
    "AdmissibilityReport",
    "AssumptionError",
    "AssumptionReport",
    "CirculantDesignResult",
    "CirculantPlant",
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
    "examples",
    "export_c",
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
    "travelling_wave",
    "uncertainty_directions",
    "varrho",
]
