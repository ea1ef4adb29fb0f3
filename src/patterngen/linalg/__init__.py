"""Array kernels: arrays in, arrays out, no knowledge of plants or patterns."""

from .riccati import CareSolution, care, care_residual
from .structure import Mode, UnstableSubspaces, uncontrollable_modes, unobservable_modes
from .sylvester import PatternSylvester

__all__ = [
    "CareSolution",
    "Mode",
    "PatternSylvester",
    "UnstableSubspaces",
    "care",
    "care_residual",
    "uncontrollable_modes",
    "unobservable_modes",
]
