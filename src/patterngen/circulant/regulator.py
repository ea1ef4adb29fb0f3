"""The regulator equation (9) on a ring: one small complex equation per spatial frequency.

With X̂ = (F ⊗ I)X, Û = (F ⊗ I)U, Π̂ = (F ⊗ I)Π (column type, :mod:`.dft`) and Λ shared by
all agents, (9) splits into independent equations, one per frequency k:

    X̂_k Λ = Â(k) X̂_k + B̂2(k) Û_k,   Π̂_k = Ĉp(k) X̂_k + D̂p(k) Û_k.               (9 at k)

By Parseval ‖U‖²_F = Σ_k ‖Û_k‖²_F and ‖X‖²_F = Σ_k ‖X̂_k‖²_F, so the solution of minimum
‖U‖_F with ties broken by minimum ‖X‖_F (that of :func:`patterngen.solve_regulator`, which
the dense route uses) is, frequency by frequency, the minimum-norm solution of (9 at k) with
the same tie-break. Where Π̂_k = 0 that is X̂_k = 0, Û_k = 0: the solution lives on the
support of Π̂ — for a travelling wave with wave number k the two frequencies ±k. The
complex minimizers at k and N − k are conjugate (their data are), so the assembled X, U
are real and, being the minimizer over the larger complex set, also the real one.

Each (9 at k) is solved in its Kronecker form ((m + n_u)·r unknowns, exactly the dense
route's fallback formulation): the least-squares solution and the null space by an SVD,
then ‖U‖ minimized over the null space, then ‖X‖ over the directions that leave U fixed
(:func:`patterngen.problem.regulator`'s ``_min_norm_u``, in complex arithmetic, same rank rules).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .._arrays import as_matrix
from ..errors import DimensionError, RegulatorEquationError, RegulatorInfeasibleError
from ..problem.regulator import FEASIBILITY_RTOL
from . import dft

__all__ = [
    "SUPPORT_RTOL",
    "FrequencyRegulator",
    "check_inputs",
    "columns_on",
    "dual_residual",
    "pi_hat",
    "regulator_residuals",
    "resolve_xu",
    "solve_at",
    "support",
]

#: A frequency with ‖Π̂_k‖ ≤ SUPPORT_RTOL·‖Π‖ is outside the pattern's support (its Π̂_k
#: is rounding: the FFT of an exact travelling wave leaves ~1e-16 there).
SUPPORT_RTOL = 1e-13


def support(Pi_hat: np.ndarray, Pi_norm: float) -> np.ndarray:
    """Indices (into the representatives) of the frequencies where Π̂_k is not negligible."""
    nrm = np.linalg.norm(Pi_hat, axis=(1, 2))
    return np.flatnonzero(nrm > SUPPORT_RTOL * max(Pi_norm, np.finfo(float).tiny))


@dataclass(frozen=True)
class FrequencyRegulator:
    """The minimum-norm solution of (9 at k).

    Attributes
    ----------
    X, U : (m, r), (n_u, r) complex ndarray
    residual : float
        Relative residual of (9 at k) (the normwise backward error of the stacked system).
    dimension : int
        Dimension of the solution set at this frequency.
    """

    X: np.ndarray
    U: np.ndarray
    residual: float
    dimension: int


def _tol(s, shape):
    return max(shape) * np.finfo(float).eps * (s[0] if s.size else 0.0) * 100


def solve_at(A, B2, Cp, Dp, Lam, Pi_hat, *, k: int) -> FrequencyRegulator:
    """Solve (9 at k) for its minimum-‖U‖, then minimum-‖X‖, solution (module docstring).

    Raises
    ------
    RegulatorInfeasibleError
        If (9 at k) has no solution (the message names the frequency).
    """
    m, nu, r = A.shape[0], B2.shape[1], Lam.shape[0]
    Ir = np.eye(r)
    # row-major vec: vec(M X N) = (M ⊗ Nᵀ) vec X
    top = np.hstack([np.kron(np.eye(m), Lam.T) - np.kron(A, Ir), -np.kron(B2, Ir)])
    bottom = np.hstack([np.kron(Cp, Ir), np.kron(Dp, Ir)])
    G = np.vstack([top, bottom])
    g = np.concatenate([np.zeros(m * r), Pi_hat.ravel()]).astype(complex)
    Uu, s, Vh = sla.svd(G, full_matrices=True)
    rank = int(np.sum(s > _tol(s, G.shape)))
    theta = Vh[:rank].conj().T @ ((Uu[:, :rank].conj().T @ g) / s[:rank])
    null = Vh[rank:].conj().T
    nx = m * r
    if null.shape[1]:
        Mu = null[nx:]
        alpha, *_ = sla.lstsq(Mu, -theta[nx:])
        theta = theta + null @ alpha
        _, su, Vu = sla.svd(Mu, full_matrices=True)
        keep = Vu[int(np.sum(su > _tol(su, Mu.shape))) :].conj().T  # leave U unchanged
        if keep.shape[1]:
            Mx = null[:nx] @ keep
            beta, *_ = sla.lstsq(Mx, -theta[:nx])
            theta = theta + null @ keep @ beta
    X, U = theta[:nx].reshape(m, r), theta[nx:].reshape(nu, r)
    scale = (np.linalg.norm(Lam) + np.linalg.norm(A) + np.linalg.norm(B2)
             + np.linalg.norm(Cp) + np.linalg.norm(Dp)) * np.linalg.norm(theta)  # fmt: skip
    scale += np.linalg.norm(Pi_hat)
    res = float(np.linalg.norm(G @ theta - g) / scale) if scale > 0 else 0.0
    if not res <= FEASIBILITY_RTOL:
        raise RegulatorInfeasibleError(
            f"regulator equation (9) has no solution at spatial frequency {k}: relative "
            f"residual {res:.2e} of the least-squares (X̂, Û) exceeds {FEASIBILITY_RTOL:.0e} "
            "(the pattern output cannot follow the pattern's component at this frequency)",
            residual=res,
        )
    return FrequencyRegulator(X, U, res, int(null.shape[1]))


def columns_on(index, hat, K):
    """The (K, ·, ·) array of the representatives with ``hat`` at ``index``, zero elsewhere."""
    full = np.zeros((K, *hat.shape[1:]), dtype=complex)
    full[index] = hat
    return full


def pi_hat(plant, pattern):
    """Π̂ at the representatives (column type)."""
    np_ = plant.agent_sizes["n_p"]
    return dft.forward(pattern.Pi.reshape(plant.N, np_, pattern.r))


def check_inputs(plant, pattern, X, U):
    """Validate the pattern and a given (X, U) against the ring, before any work; returns
    the given (X, U) as arrays (or ``(None, None)``)."""
    r, np_ = pattern.r, plant.agent_sizes["n_p"]
    if (X is None) != (U is None):
        raise DimensionError("give both X and U, or neither (then (9) is solved from Π)")
    if pattern.Pi is not None:
        if plant.Cp is None:
            raise DimensionError("the pattern has Π but the ring has no Cp; give Cp")
        if pattern.Pi.shape[0] != plant.n_p:
            raise DimensionError(
                f"matrix Pi has {pattern.Pi.shape[0]} rows but the ring has n_p = N·{np_} = "
                f"{plant.n_p} pattern outputs (travelling_wave(N, ...) fits n_p = 1 per agent)"
            )
    if X is None:
        if pattern.Pi is None:
            raise DimensionError(
                "no (X, U) given and the regulator equation (9) cannot be solved: it needs "
                "the pattern's Π and the ring's Cp"
            )
        return None, None
    X = as_matrix(X, "X", (plant.n, r), hint="X is n × r")
    return X, as_matrix(U, "U", (plant.n_u, r), hint="U is n_u × r")


def resolve_xu(plant, pattern, sym, X, U):
    """(S, X̂, Û, residuals): the minimum-norm solution of (9) per frequency of the support
    of Π̂, or a given (X, U) (checked by :func:`check_inputs`) on its own support."""
    N, r = plant.N, pattern.r
    sizes = plant.agent_sizes
    m, nu = sizes["n"], sizes["n_u"]
    if X is None:
        Pi_hat = pi_hat(plant, pattern)
        S = support(Pi_hat, float(np.linalg.norm(pattern.Pi)))
        sols = [solve_at(sym.A[j], sym.B2[j], sym.Cp[j], sym.Dp[j], pattern.Lam, Pi_hat[j],
                         k=int(sym.k[j])) for j in S]  # fmt: skip
        Xh = np.array([s.X for s in sols]).reshape(len(S), m, r)
        Uh = np.array([s.U for s in sols]).reshape(len(S), nu, r)
    else:
        Xd, Ud = X, U
        Xa, Ua = dft.forward(Xd.reshape(N, m, r)), dft.forward(Ud.reshape(N, nu, r))
        nrm = np.linalg.norm(Xa, axis=(1, 2)) ** 2 + np.linalg.norm(Ua, axis=(1, 2)) ** 2
        tot = float(np.linalg.norm(Xd) ** 2 + np.linalg.norm(Ud) ** 2)
        S = np.flatnonzero(np.sqrt(nrm) > SUPPORT_RTOL * math.sqrt(max(tot, 1e-300)))
        Xh, Uh = Xa[S], Ua[S]
    if S.size == 0:  # (X, U) = 0: the generator is uncoupled; keep frequency 0 as its loop
        S = np.array([0])
        Xh, Uh = np.zeros((1, m, r), complex), np.zeros((1, nu, r), complex)
    Xb = dft.inverse(columns_on(S, Xh, len(sym.k)), N)
    Ub = dft.inverse(columns_on(S, Uh, len(sym.k)), N)
    reg = regulator_residuals(plant, pattern, Xb, Ub)
    if X is not None:
        for value in reg.values():
            if not value <= FEASIBILITY_RTOL:
                raise RegulatorEquationError(
                    f"Assumption 2(i) fails: the given (X, U) violate the regulator equation "
                    f"(9): relative residual {value:.2e} > {FEASIBILITY_RTOL:.0e}",
                    assumption="2(i)",
                    matrix="(X, U)",
                )
    return S, Xh, Uh, reg


def regulator_residuals(plant, pattern, Xb, Ub) -> dict[str, float]:
    """Relative residuals of (9) in the agent domain (as regulator_residual)."""
    N, Lam = plant.N, pattern.Lam
    fro = lambda blocks: dft.frobenius(blocks, N)  # noqa: E731
    unk = math.sqrt(float(np.sum(Xb * Xb) + np.sum(Ub * Ub)))
    R = Xb @ Lam - dft.apply_columns(plant.A, Xb) - dft.apply_columns(plant.B2, Ub)
    scale = (np.linalg.norm(Lam) + fro(plant.A) + fro(plant.B2)) * unk
    out = {"regulator": float(np.linalg.norm(R) / scale) if scale > 0 else float(np.linalg.norm(R))}
    if pattern.Pi is not None and plant.Cp is not None:
        Pi = pattern.Pi.reshape(N, -1, pattern.r)
        Rp = dft.apply_columns(plant.Cp, Xb) + dft.apply_columns(plant.Dp, Ub) - Pi
        sp = (fro(plant.Cp) + fro(plant.Dp)) * unk + float(np.linalg.norm(Pi))
        out["regulator_pi"] = (
            float(np.linalg.norm(Rp) / sp) if sp > 0 else float(np.linalg.norm(Rp))
        )
    return out


def dual_residual(plant, Lam, Yb, Vb) -> float:
    """Relative residual of (25), ΛY − YA − VC2, in the agent domain."""
    N = plant.N
    R = Lam @ Yb - dft.apply_rows(Yb, plant.A) - dft.apply_rows(Vb, plant.C2)
    coef = np.linalg.norm(Lam) + dft.frobenius(plant.A, N) + dft.frobenius(plant.C2, N)
    unk = math.sqrt(float(np.sum(Yb * Yb) + np.sum(Vb * Vb)))
    nrm = float(np.linalg.norm(R))
    return nrm / (coef * unk) if coef * unk > 0 else nrm
