"""A model of the rounding errors of matrix expressions, for realistic error estimates.

A computed product ``fl(AB)`` differs from ``AB`` entry by entry by a sum of ``n`` rounding
errors of the terms ``a_ik b_kj``, each at most ``eps·|a_ik b_kj|`` and of no preferred
sign. Their root sum of squares,

    rss(A, B)_ij = sqrt(Σ_k a_ik² b_kj²),

is the standard deviation of that error when the individual errors are independent with
unit variance in units of eps — the realistic size (Higham, *Accuracy and Stability of
Numerical Algorithms*, 2nd ed., §2.8, the rule of thumb ``√n u``), against the worst case
``n·eps·(|A||B|)_ij`` of a rigorous bound. The accuracy estimates of the library
(:mod:`patterngen.design.theorem2.accuracy`, :mod:`patterngen.analysis.accuracy`) combine
such noise levels with exactly computed sensitivities (adjoint equations), and state a
multiple of the resulting standard deviation: they are estimates that follow the true
error, as the Kenney–Laub statistical estimates do, not bounds that exceed it by the
dimension.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["EPS", "ZERO_RTOL", "rss", "solve_noise", "sum_noise"]

EPS = float(np.finfo(float).eps)
#: A transient cost at or below ZERO_RTOL · ϱ(0, 0) (the LQG cost of the same plant, on
#: whose scale every cost evaluation rounds) is zero to working accuracy: the floor of
#: every route's relative accuracy.
ZERO_RTOL = 1e-12


def rss(A, B) -> np.ndarray:
    """``sqrt((A∘A)(B∘B))``: the root sum of squares of the terms of each entry of ``AB``.

    Examples
    --------
    >>> rss(np.array([[3.0, 4.0]]), np.array([[1.0], [1.0]])).tolist()
    [[5.0]]
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    return np.sqrt((A * A) @ (B * B))


def sum_noise(*parts) -> np.ndarray:
    """``eps·sqrt(Σ part²)``: the rounding noise of a sum of computed terms whose own noise
    levels (or magnitudes, for the final additions) are ``parts``, entrywise."""
    total = 0.0
    for p in parts:
        total = total + np.square(p)
    return EPS * np.sqrt(total)


def solve_noise(M) -> np.ndarray:
    """The rounding noise of solving with ``M`` as a perturbation of ``M`` itself.

    LU with partial pivoting is backward stable: the computed solution of ``M t = b`` solves
    ``(M + ΔM) t = b`` exactly with ``|ΔM| ≲ eps·|L||U|`` (Higham, Thm. 9.4); in the
    statistical model each entry of ΔM has standard deviation ``eps·rss(L, U)``. Its effect
    on a quantity that depends on ``M⁻¹`` is then the exact derivative with respect to M
    times this noise — which follows the true error, where the forward bound
    ``eps·cond(M)·|M⁻¹b|`` exceeds it by cond(M) (10⁹ on a badly scaled D1ᵀD1).

    Examples
    --------
    >>> solve_noise(np.diag([1.0, 4.0])).tolist() == (EPS * np.diag([1.0, 4.0])).tolist()
    True
    """
    p, lo, up = sla.lu(np.asarray(M, dtype=float))
    return EPS * (p @ rss(lo, up))
