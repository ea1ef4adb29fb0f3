"""How much memory a design needs, so that one that cannot fit is refused up front.

A Theorem 2 design holds O(n²) dense matrices (measured: 162 bytes·n² on the oscillator
chain, n = 50 … 1600, benchmarks/RESULTS.md) plus the map Ṽ ↦ Y of (25), r·n_y matrices
of size r × n, and the least-squares matrix of Ṽ; the independent check
(``verify="full"``) factors the closed loop of size N = 2n + r. The estimate below counts
those with a margin; it is compared with the memory the operating system says is
available (``MemAvailable`` of /proc/meminfo, else the physical memory).
"""

from __future__ import annotations

import os

from ..errors import DimensionError

__all__ = ["available_memory", "check_memory", "design_bytes"]


def design_bytes(n: int, n_u: int, n_y: int, n_w: int, r: int, *, full: bool = True) -> int:
    """Estimated peak bytes of a Theorem 2 design (module docstring)."""
    m = r * n_y  # unknowns of the Ṽ least squares
    dense = 40 * n * n  # Riccati pairs, Schur forms, 𝒫, 𝒬 and their factors (162 B·n²)
    basis = 3 * m * r * (n + n_w)  # Y and Δ for every Ṽ = E_ij
    lsq = m * r * (n + n_w)  # J
    loop = 30 * (2 * n + r) ** 2 if full else 0  # transient_cost of the closed loop
    return 8 * (dense + basis + lsq + loop)


def available_memory() -> int | None:
    """Bytes the OS reports as available (None if it cannot be read)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(plant, pattern) -> None:
    """Raise DimensionError, with the estimate, if the design cannot fit in memory."""
    need = design_bytes(plant.n, plant.n_u, plant.n_y, plant.n_w, pattern.r)
    have = available_memory()
    if have is not None and need > have:
        raise DimensionError(
            f"the design of this plant (n = {plant.n}, n_u = {plant.n_u}, n_y = {plant.n_y}, "
            f"n_w = {plant.n_w}, r = {pattern.r}) would need about {need / 2**30:.1f} GiB of "
            f"memory; this machine has {have / 2**30:.1f} GiB available"
        )
