"""Analysis that does not trust the design: closed loop, admissibility (3), cost (5)."""

from .admissibility import AdmissibilityReport, check_admissible
from .closed_loop import ClosedLoop, closed_loop, controller_arrays
from .transient import TransientCost, transient_cost

__all__ = [
    "AdmissibilityReport",
    "ClosedLoop",
    "TransientCost",
    "check_admissible",
    "closed_loop",
    "controller_arrays",
    "transient_cost",
]
