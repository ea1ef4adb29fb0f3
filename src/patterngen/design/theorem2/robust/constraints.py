"""The first-order invariance equations of the pattern modes, as linear constraints.

For one direction (δA, δB2, δC2) the pattern block of the perturbed loop moves as
Λ + εΔ + O(ε²), ``Δ = Y δA X + Y δB2 U + V δC2 X`` (:mod:`patterngen.design.theorem2.robust`).
With (Y, V) linear in the least-squares unknowns θ (Y = Σ θ_i Yb[i], V = Y𝓕 − Ṽ), so is
Δ = Σ θ_i Δ_i, and every equation below is a real linear functional ``tr(G Δ) = 0``:
one row of ``C θ = 0``.

**Which equations** (per spectral cluster of Λ; SPEC-NOTES §10). Λ is split by an ordered
complex Schur form and a Sylvester decoupling into its spectral clusters λ (eigenvalues
within ``CLUSTER_RTOL · max(1, ‖Λ‖)`` of each other), each with a right basis Q (r × m,
orthonormal columns), the dual left basis L (L Q = I, L annihilates the other clusters'
subspaces) and ``L Λ Q = λI + N``. The cluster's part of Λ + εΔ is, to first order,
``λI + N + ε D``, D := L Δ Q (the other clusters enter at O(ε²)).

* **Semisimple cluster** (N = 0: a simple eigenvalue, or repeated ones with a full set
  of eigenvectors, e.g. two identical oscillators or Λ = 0 with r > 1): impose ``D = 0``
  (m² complex equations). Then the cluster's eigenvalues move at O(ε²). The
  characteristic-polynomial equations would only fix ``tr D``: with m > 1 the
  eigenvalues could still split at O(ε) (they are λ + ε eig(D) + O(ε²)). For m = 1 the
  two agree: D = dλ/dε.
* **Defective cluster** (a Jordan block, N ≠ 0, nilpotent): impose the first-order
  coefficients of the cluster's characteristic polynomial,
  ``det((s − λ)I − N − εD) = (s − λ)^m − ε Σ_j (s − λ)^{m−1−j} tr(N^j D) + O(ε²)``,
  i.e. ``tr(N^j D) = 0`` for j = 0 … m − 1. For a single Jordan block of size m the
  eigenvalues then split at O(ε^{2/m}) instead of O(ε^{1/m}); more cannot be had to first
  order (the splitting of a Jordan block is governed by its second-order terms).

Over all clusters these are exactly the conditions of SPEC-NOTES §10: the char-poly
equations tr(B_k Δ) = 0 (Faddeev–LeVerrier, :func:`charpoly_drift`) are equivalent to the
clusters' local char-poly equations (the local polynomials are coprime), and the block
conditions strengthen them where an eigenvalue is repeated and semisimple. A non-real
cluster's equations are those of its conjugate conjugated, so only clusters with
Im λ ≥ 0 contribute (Re and Im parts of each complex equation; real ones are duplicated
harmlessly, the rank decision of :mod:`patterngen.design.theorem2.robust.solve` removes them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = [
    "CLUSTER_RTOL",
    "SEMISIMPLE_RTOL",
    "Cluster",
    "charpoly_drift",
    "drift_basis",
    "faddeev_leverrier",
    "functionals",
    "pattern_clusters",
]

#: Eigenvalues of Λ within CLUSTER_RTOL · max(1, ‖Λ‖_F) of each other form one cluster (a
#: Jordan block of size m ≤ 3 splits by ~eps^{1/m} ≤ 6e-6 in floating point).
CLUSTER_RTOL = 1e-5
#: A cluster is semisimple when ‖L Λ Q − λI‖_F ≤ SEMISIMPLE_RTOL · max(1, ‖Λ‖_F).
SEMISIMPLE_RTOL = 1e-6


@dataclass(frozen=True, eq=False)
class Cluster:
    """One spectral cluster of Λ (module docstring).

    Attributes
    ----------
    eigenvalue : complex
        λ, the mean of the cluster's eigenvalues.
    multiplicity : int
        m, the algebraic multiplicity.
    semisimple : bool
    right : (r, m) complex ndarray
        Q, orthonormal columns spanning the cluster's invariant subspace.
    left : (m, r) complex ndarray
        L with L Q = I, zero on the other clusters' invariant subspaces.
    nilpotent : (m, m) complex ndarray
        N = L Λ Q − λI (zero for a semisimple cluster, up to rounding).
    mirror : bool
        Im λ < 0: the conjugate of another cluster; it adds no equations.
    """

    eigenvalue: complex
    multiplicity: int
    semisimple: bool
    right: np.ndarray
    left: np.ndarray
    nilpotent: np.ndarray
    mirror: bool

    @property
    def real(self) -> bool:
        """Whether λ is real (within the clustering tolerance)."""
        return not self.mirror and self.eigenvalue.imag == 0.0

    def functionals(self) -> np.ndarray:
        """``(g, r, r)`` complex G with the cluster's equations ``tr(G_j Δ) = 0``."""
        Q, L, m = self.right, self.left, self.multiplicity
        if self.semisimple:  # D_ab = L[a] Δ Q[:, b] = tr(Q[:, b] L[a] Δ)
            return np.array([np.outer(Q[:, b], L[a]) for a in range(m) for b in range(m)])
        powers = [np.eye(m, dtype=complex)]
        for _ in range(m - 1):
            powers.append(powers[-1] @ self.nilpotent)
        return np.array([Q @ Nj @ L for Nj in powers])  # tr(N^j L Δ Q) = tr(Q N^j L Δ)

    def block(self, Delta: np.ndarray) -> np.ndarray:
        """D = L Δ Q, the cluster's first-order block."""
        return self.left @ Delta @ self.right

    def eigenvalue_drift(self, Delta: np.ndarray) -> np.ndarray:
        """The m first-order drift coefficients of the cluster's eigenvalues.

        Semisimple: dλ/dε, the eigenvalues of D (λ(ε) = λ + ε dλ/dε + O(ε²)). Defective
        (size m): κ ω^j, j = 0 … m − 1, with κ = c^{1/m} (principal root),
        c = tr(N^{m−1} D) and ω = e^{2πi/m}: λ(ε) ≈ λ + κ ω^j ε^{1/m} (the Puiseux leading
        term; zero when the cluster's constraints hold, and the splitting is then of a
        higher order).
        """
        D = self.block(Delta)
        m = self.multiplicity
        if self.semisimple:
            return np.sort_complex(np.linalg.eigvals(D))
        c = np.trace(np.linalg.matrix_power(self.nilpotent, m - 1) @ D)
        kappa = complex(c) ** (1.0 / m) if c != 0 else 0j
        return kappa * np.exp(2j * np.pi * np.arange(m) / m)

    @property
    def order(self) -> tuple[float, float]:
        """Exponents of ε in the eigenvalue movement: ``(nominal, robust)``."""
        if self.semisimple:
            return 1.0, 2.0
        return 1.0 / self.multiplicity, 2.0 / self.multiplicity


def pattern_clusters(Lam) -> tuple[Cluster, ...]:
    """The spectral clusters of Λ, each with its bases (module docstring).

    Examples
    --------
    >>> cs = pattern_clusters(np.array([[0.0, 1.0], [-1.0, 0.0]]))
    >>> [(complex(c.eigenvalue), c.multiplicity, c.semisimple, c.mirror) for c in cs]
    [(-1j, 1, True, True), (1j, 1, True, False)]
    >>> cj, = pattern_clusters(np.array([[0.0, 1.0], [0.0, 0.0]]))
    >>> cj.multiplicity, cj.semisimple
    (2, False)
    """
    Lam = np.asarray(Lam, dtype=float)
    r = Lam.shape[0]
    scale = max(1.0, float(np.linalg.norm(Lam)))
    tol = CLUSTER_RTOL * scale
    w = np.linalg.eigvals(Lam)
    groups = _single_linkage(w, tol)
    out = []
    for members in groups:
        lam = complex(np.mean(w[members]))
        m = len(members)
        if abs(lam.imag) <= tol:
            lam = complex(lam.real, 0.0)
        chosen = w[members]
        T, Z, sdim = sla.schur(
            Lam.astype(complex),
            output="complex",
            sort=lambda x, c=chosen: bool(np.min(np.abs(c - x)) <= tol / 10 + 1e-300),
        )
        if sdim != m:  # the eigenvalues LAPACK recomputed moved: select by nearness to λ
            T, Z, sdim = sla.schur(
                Lam.astype(complex), output="complex", sort=lambda x, c=lam: abs(x - c) <= tol
            )
        Q1, Q2 = Z[:, :m], Z[:, m:]
        T11, T12, T22 = T[:m, :m], T[:m, m:], T[m:, m:]
        if m < r:  # T11 S − S T22 = −T12 decouples the cluster from the rest
            S = sla.solve_sylvester(T11, -T22, -T12)
            L = Q1.conj().T - S @ Q2.conj().T
        else:
            L = Q1.conj().T
        N = T11 - lam * np.eye(m)
        semisimple = float(np.linalg.norm(N)) <= SEMISIMPLE_RTOL * scale
        if semisimple:
            N = np.zeros((m, m), dtype=complex)
        out.append(Cluster(lam, m, semisimple, Q1, L, N, lam.imag < 0))
    return tuple(sorted(out, key=lambda c: (c.eigenvalue.real, c.eigenvalue.imag)))


def _single_linkage(w, tol) -> list[list[int]]:
    """Groups of indices of w chained by distances ≤ tol."""
    groups: list[list[int]] = []
    for i in range(len(w)):
        near = [g for g in groups if np.min(np.abs(w[g] - w[i])) <= tol]
        merged = [i] + [j for g in near for j in g]
        groups = [g for g in groups if g not in near] + [sorted(merged)]
    return groups


def functionals(clusters) -> tuple[np.ndarray, np.ndarray]:
    """Every equation of the non-mirror clusters as real functionals.

    Returns ``(G, weight)``: G of shape (2g, r, r) real — the real and imaginary parts of
    each complex functional, so that the equations read ``tr(G_j Δ) = 0`` — and per row the
    weight of its drift in ``Σ(drift)²``: √2 for a non-real cluster (it stands for its
    conjugate too), 1 otherwise.
    """
    rows, weights = [], []
    for c in clusters:
        if c.mirror:
            continue
        G = c.functionals()
        w = 1.0 if c.real else np.sqrt(2.0)
        rows += [G.real, G.imag]
        weights += [np.full(G.shape[0], w), np.full(G.shape[0], w)]
    if not rows:
        return np.zeros((0, 0, 0)), np.zeros(0)
    return np.concatenate(rows), np.concatenate(weights)


def drift_basis(Yb, Vb, X, U, dA, dB2, dC2) -> np.ndarray:
    """``(m, r, r)``: Δ_i = Yb[i] (δA X + δB2 U) + Vb[i] δC2 X, the drift of θ = e_i."""
    M = dA @ X + dB2 @ U  # (n, r)
    return Yb @ M + Vb @ (dC2 @ X)


def faddeev_leverrier(Lam) -> tuple[np.ndarray, np.ndarray]:
    """``(B, c)``: adj(sI − Λ) = Σ_k s^k B_k and det(sI − Λ) = s^r + Σ_k c_k s^k.

    B has shape (r, r, r) with ``B[k]`` = B_k (B_{r−1} = I, B_{k−1} = ΛB_k + c_k I);
    c has shape (r,).

    Examples
    --------
    >>> B, c = faddeev_leverrier(np.array([[0.0, 2.0], [-2.0, 0.0]]))  # s² + 4
    >>> (c + 0.0).tolist(), B[1].tolist()
    ([4.0, 0.0], [[1.0, 0.0], [0.0, 1.0]])
    """
    Lam = np.asarray(Lam, dtype=float)
    r = Lam.shape[0]
    B = np.zeros((r, r, r))
    c = np.zeros(r)
    M = np.eye(r)
    for k in range(1, r + 1):  # M_k = B_{r−k}; c_{r−k} = −tr(Λ M_k)/k
        B[r - k] = M
        c[r - k] = -np.trace(Lam @ M) / k
        M = Lam @ M + c[r - k] * np.eye(r)
    return B, c


def charpoly_drift(Lam, Delta) -> np.ndarray:
    """``dc_k/dε = −tr(B_k Δ)``, k = 0 … r − 1: the first-order drift of the coefficients
    of det(sI − Λ − εΔ) (Jacobi's formula with the adjugate)."""
    B, _ = faddeev_leverrier(Lam)
    return -np.einsum("kab,ba->k", B, np.asarray(Delta, dtype=float))
