"""Array kernels: arrays in, arrays out, no knowledge of plants or patterns."""

from .riccati import CareSolution, RiccatiSolution, care, care_residual, dare, dare_residual
from .structure import Mode, UnstableSubspaces, uncontrollable_modes, unobservable_modes
from .sylvester import PatternSylvester

__all__ = [
    "CareSolution",
    "Mode",
    "PatternSylvester",
    "RiccatiSolution",
    "UnstableSubspaces",
    "care",
    "care_residual",
    "dare",
    "dare_residual",
    "uncontrollable_modes",
    "unobservable_modes",
]
