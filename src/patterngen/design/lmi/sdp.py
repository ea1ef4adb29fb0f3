"""The conic programs of Theorem 1: the LMIs (45) over the solution set of (25), in cvxpy.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 1 and Appendices C, D.

Arrays in (the scaled data of :mod:`~patterngen.design.lmi.scaling`), a dict of arrays
out; :mod:`~patterngen.design.lmi` decides what a solution is worth. Two programs:

* ``"min"``: minimize tr(℧) subject to the closed LMIs (45) — the infimum of Theorem 1;
* ``"margin"`` (:mod:`~patterngen.design.lmi.boundary`): maximize t subject to
  tr(℧) ≤ c, every LMI of (45) with margin t (for the ℧ block: t c/n_w, since
  tr(℧) ≤ c caps it there), and, given a direction Ω, ``He(Ω T) ⪰ 2tI``, which makes
  σ_min(T) ≥ t (``‖Tx‖ ≥ xᵀΩTx ≥ t`` for unit x).

Two forms of (45), the same set:

* ``"full"`` (regular plants): (45) as printed, one LMI in (Q, P, M, G, H).
* ``"split"`` (singular plants). M is free and sits only in the (2,1) block of 𝐌, so by
  Appendix C's choice (56) the first LMI of (45) holds for some M iff its diagonal
  blocks do — the two inequalities (58) in Schur form. In a singular plant the parts
  ``N1 H_s`` of H (N1 spanning ker D1: unpenalized inputs) and ``G_s N2ᵀ`` of G (N2
  spanning ker D2ᵀ: noise-free measurements) enter only one of them, each as
  ``He(𝒰 K 𝒱ᵀ)``, and the infimum sends them to infinity (cheap control, singular
  filtering). We eliminate them (Finsler's lemma): the first inequality of (58) is
  required on ker (B2N1)ᵀ only, the second on ker N2ᵀC2 only. After the solve they are
  put back as ``H_s = −ρ₁/2 (B2N1)ᵀ`` and ``G_s = −ρ₂/2 C2ᵀN2`` with ρ from :func:`lift`.
  Measured: on 8 random singular plants the full form's verified costs and objectives
  disagreed by up to 4e-3, its points were up to 5e-3 outside the cones (Clarabel's
  tolerances are relative to the diverging iterates) and, on the one checked against the
  regularized optima, its objective was 8e-4 above the infimum; the split form's objective
  is within 1e-5 of that limit on 23 of 30 plants (5e-5 … 5e-3 on five, no usable point
  on two).

The free variables are parametrized exactly, so that every equality holds by construction:
(Y, V) by an orthonormal basis of the solution set of (25) (:func:`effective_basis`) and L
by one of ``{L : D1 L D2 = 0}`` (:func:`direct_term_basis`), the printed ``𝐋 = 0`` of (45).
For a regular plant that basis is empty and L = 0 (Appendix D); for a singular one the
controller (46) has the direct term ``D_φ = L``, whose transient ``D1 L D2`` is zero.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ...problem.plant import GeneralizedPlant
from ...problem.regulator import solve_dual_regulator

__all__ = [
    "Singular",
    "direct_term_basis",
    "effective_basis",
    "lift",
    "singular_structure",
    "solve_theorem1",
]

#: Directions of (25) or of {D1 L D2 = 0} below this relative effect on (45) are dropped.
EFFECTIVE_RTOL = 1e-9
#: Clarabel's iteration limit.
MAX_ITER = 400
#: :func:`lift` returns this multiple of the least ρ (plus the projected margin's share).
LIFT_FACTOR = 2.0


def numerical_rank(M) -> int:
    """Rank with the LAPACK-style tolerance ``max(shape) · eps · σ_max``."""
    s = np.linalg.svd(M, compute_uv=False)
    if not s.size:
        return 0
    return int(np.sum(s > max(M.shape) * np.finfo(float).eps * s[0]))


@dataclass(frozen=True)
class Singular:
    """Orthonormal bases that split u and y into regular and singular parts.

    Attributes
    ----------
    R1, N1 : ndarray
        The row space of D1 and ker D1 (the inputs z does not see).
    R2, N2 : ndarray
        The range of D2 and ker D2ᵀ (the measurement directions without noise).
    Bperp, Cperp : ndarray
        ker (B2 N1)ᵀ and ker (N2ᵀ C2): where the two inequalities (58) are imposed.
    """

    R1: np.ndarray
    N1: np.ndarray
    R2: np.ndarray
    N2: np.ndarray
    Bperp: np.ndarray
    Cperp: np.ndarray

    @property
    def regular(self) -> bool:
        """D1 of full column rank and D2 of full row rank."""
        return self.N1.shape[1] == 0 and self.N2.shape[1] == 0


def singular_structure(D1, D2, B2, C2) -> Singular:
    """The :class:`Singular` bases of a plant.

    Examples
    --------
    >>> s = singular_structure(np.array([[1.0, 0.0]]), np.eye(1), np.eye(2), np.eye(1, 2))
    >>> s.regular, np.abs(s.N1).ravel().tolist(), np.abs(s.Bperp).ravel().tolist()
    (False, [0.0, 1.0], [1.0, 0.0])
    """
    r1, r2 = numerical_rank(D1), numerical_rank(D2)
    W1t = np.linalg.svd(D1)[2]
    U2 = np.linalg.svd(D2)[0]
    R1, N1, R2, N2 = W1t[:r1].T, W1t[r1:].T, U2[:, :r2], U2[:, r2:]
    return Singular(R1, N1, R2, N2, _kernel((B2 @ N1).T), _kernel(N2.T @ C2))


def _kernel(M) -> np.ndarray:
    """An orthonormal basis of ker M for M of shape (k, n); the identity when k = 0."""
    if M.shape[0] == 0:
        return np.eye(M.shape[1])
    Vt = np.linalg.svd(M)[2]
    return Vt[numerical_rank(M) :].T


def direct_term_basis(D1, D2) -> np.ndarray:
    """An orthonormal basis ``(k, n_u, n_y)`` of ``{L : D1 L D2 = 0}`` (45).

    With ``[N1 R1]`` and ``[N2 R2]`` as in :class:`Singular`, ``D1 L D2 = 0`` iff
    ``R1ᵀ L R2 = 0``, so the space is spanned by ``N1_i e_jᵀ`` and ``R1_i N2_jᵀ``:
    ``k = n_u n_y − rank(D1) rank(D2)``.

    Examples
    --------
    >>> direct_term_basis(np.eye(2), np.eye(1)).shape  # regular: L = 0
    (0, 2, 1)
    >>> B = direct_term_basis(np.array([[1.0, 0.0]]), np.eye(1))  # u₂ is not penalized
    >>> B.shape, B[0].ravel().tolist()
    ((1, 2, 1), [0.0, 1.0])
    """
    nu, ny = D1.shape[1], D2.shape[0]
    s = singular_structure(D1, D2, np.zeros((1, nu)), np.zeros((ny, 1)))
    basis = [np.outer(s.N1[:, i], e) for i in range(s.N1.shape[1]) for e in np.eye(ny)]
    basis += [
        np.outer(s.R1[:, i], s.N2[:, j]) for i in range(s.R1.shape[1]) for j in range(s.N2.shape[1])
    ]
    out = np.array(basis).reshape(len(basis), nu, ny)
    out[np.abs(out) < 1e-15] = 0.0  # exact zeros where the SVD left rounding
    return out


def _seen(blocks):
    """Rows W of an orthonormal basis change keeping the directions ``blocks`` sees."""
    m = blocks.shape[0]
    if m == 0:
        return np.zeros((0, 0))
    W, s, _ = np.linalg.svd(blocks, full_matrices=False)
    return W[:, : int(np.sum(s > EFFECTIVE_RTOL * (s[0] if s.size else 0.0)))]


def effective_basis(plant, pattern, F, X, U):
    """An orthonormal basis of the solutions of (25) that matter to (45).

    (45) sees (Y, V) only through XY, UY and XV. Solutions of (25) with XY = UY = XV = 0
    (e.g. the rows of Y for a zero column of X and U, as in Table I's patterns (i)–(iii))
    are free: an interior-point solver lets them drift (to 1e6 on the cart–pendulum), and
    with them S = (I − YX)⁻¹ of (40) and the controller's gains. We drop them, which puts
    those components of (Y, V) at zero, the minimum-norm choice.
    """
    sol_set = solve_dual_regulator(plant, pattern, F=F)  # (25), exactly
    Yb, Vb = sol_set.Y_basis, sol_set.V_basis
    m = Yb.shape[0]
    if m == 0:
        return Yb, Vb
    seen = np.hstack(
        [
            np.einsum("nr,krm->knm", X, Yb).reshape(m, -1),
            np.einsum("ur,krm->kum", U, Yb).reshape(m, -1),
            np.einsum("nr,kry->kny", X, Vb).reshape(m, -1),
        ]
    )
    Wk = _seen(seen)
    return np.tensordot(Wk.T, Yb, 1), np.tensordot(Wk.T, Vb, 1)


def problem_bases(d, pattern, split: bool):
    """``(Yb, Vb, Lb)`` for :func:`solve_theorem1`; in the split form the directions of L
    that (58) and (45) do not see (``B2 L D2 = 0 = D1 L C2``) are dropped, as for (25)."""
    Yb, Vb = effective_basis(plant_of(d), pattern, d.F, d.X, d.U)
    Lb = direct_term_basis(d.D1, d.D2)
    if split and Lb.shape[0]:
        k = Lb.shape[0]
        seen = np.hstack(
            [
                np.einsum("nu,kuy,yw->knw", d.B2, Lb, d.D2).reshape(k, -1),
                np.einsum("zu,kuy,ym->kzm", d.D1, Lb, d.C2).reshape(k, -1),
            ]
        )
        Lb = np.tensordot(_seen(seen).T, Lb, 1)
    return Yb, Vb, Lb


def plant_of(d) -> GeneralizedPlant:
    """The scaled data ``d`` as a GeneralizedPlant (for :func:`solve_dual_regulator`)."""
    return GeneralizedPlant(A=d.A, B1=d.B1, B2=d.B2, C1=d.C1, D1=d.D1, C2=d.C2, D2=d.D2)


def lift(Psi, Nmat, factor: float = LIFT_FACTOR) -> float:
    """A ρ ≥ 0 with ``Psi − ρ Nmat Nmatᵀ ≺ 0`` (Finsler's lemma).

    Psi must be negative definite on ker Nmatᵀ; else ``numpy.linalg.LinAlgError``. In the
    basis ``[W, W_n]`` of ker Nmatᵀ and its complement the condition is the Schur
    complement ``S − ρΓ ≺ 0`` with ``S = Ψ_nn − Ψ_nwΨ_ww⁻¹Ψ_wn`` and ``Γ = W_nᵀNNᵀW_n``;
    we return ``factor`` times the least ρ plus ``|λ_max(Ψ_ww)| / λ_min(Γ)``, so that the
    lifted inequality keeps a margin of the order of the projected one.

    Examples
    --------
    >>> lift(np.diag([-1.0, 3.0]), np.array([[0.0], [1.0]]), factor=2.0)  # 2·3 + 1
    7.0
    """
    k = numerical_rank(Nmat)
    if k == 0:
        return 0.0
    Uu = np.linalg.svd(Nmat, full_matrices=True)[0]
    W, Wn = Uu[:, k:], Uu[:, :k]
    Gam = Wn.T @ Nmat @ Nmat.T @ Wn
    S = Wn.T @ Psi @ Wn
    margin = 1.0
    if W.shape[1]:
        Pww = W.T @ Psi @ W
        top = float(np.linalg.eigvalsh(Pww)[-1])
        if not top < 0:
            raise np.linalg.LinAlgError("the projected LMI (58) is not strictly satisfied")
        Pwn = W.T @ Psi @ Wn
        S = S - Pwn.T @ np.linalg.solve(Pww, Pwn)
        margin = -top
    Li = np.linalg.inv(np.linalg.cholesky((Gam + Gam.T) / 2))
    rho = float(np.linalg.eigvalsh(Li @ ((S + S.T) / 2) @ Li.T)[-1])
    return factor * max(rho, 0.0) + margin / float(np.linalg.eigvalsh(Gam)[0])


def _span(cp, basis, c, shape):
    """``Σ c_k basis_k`` as a cvxpy expression (a zero array if the basis is empty)."""
    if c is None:
        return np.zeros(shape)
    return cp.reshape(basis.reshape(basis.shape[0], -1).T @ c, shape, order="C")


def _value(expr, shape):
    return np.asarray(expr if isinstance(expr, np.ndarray) else expr.value).reshape(shape)


def solve_theorem1(
    cp,
    d,
    pattern,
    tol,
    equilibrate,
    extra=None,
    *,
    split: bool,
    bases=None,
    level: float | None = None,
    Omega: np.ndarray | None = None,
) -> dict:
    """Solve the ``"min"`` or ``"margin"`` program in scaled coordinates ``d``.

    Parameters
    ----------
    split : bool
        The "split" form (module docstring) instead of the "full" one.
    bases : tuple, optional
        ``(Yb, Vb, Lb)`` from :func:`problem_bases`; computed when omitted.
    level : float, optional
        Given: the ``"margin"`` program with ``tr(℧) ≤ level``; else ``"min"``.
    Omega : (n, n) ndarray, optional
        The direction of ``He(Ω T) ⪰ 2tI`` (``"margin"`` only).

    Returns
    -------
    dict
        ``status`` (cvxpy's, or ``"solver_error"``) and, when the solver returned a point,
        ``Q, P, Y, V, G, H, L`` (H and G lifted in the split form), ``value`` (tr ℧),
        ``margin`` (the distance of the point inside the cones, from their eigenvalues),
        ``size`` (the largest entry of the cone matrices), ``t`` and ``iterations``;
        ``lifted`` is False when :func:`lift` failed (then H and G are None).
    """
    A, B1, B2, C1, D1, C2, D2, X, U = d.A, d.B1, d.B2, d.C1, d.D1, d.C2, d.D2, d.X, d.U
    n, nu, ny, r = A.shape[0], B2.shape[1], C2.shape[0], X.shape[1]
    nw, nz = B1.shape[1], C1.shape[0]
    Yb, Vb, Lb = problem_bases(d, pattern, split) if bases is None else bases
    cy = cp.Variable(Yb.shape[0], name="c") if Yb.shape[0] else None
    Y = _span(cp, Yb, cy, (r, n))  # (Y, V) = Σ c_k (Y_k, V_k) solves (25)
    V = _span(cp, Vb, cy, (r, ny))
    cl = cp.Variable(Lb.shape[0], name="l") if Lb.shape[0] else None
    L = _span(cp, Lb, cl, (nu, ny))  # D1 L D2 = 0 by construction: 𝐋 = 0 of (45)
    Q = cp.Variable((n, n), symmetric=True, name="Q")
    P = cp.Variable((n, n), symmetric=True, name="P")
    Om = cp.Variable((nw, nw), symmetric=True, name="Om")
    T = np.eye(n) - X @ Y  # T := I − XY
    N = B2 @ L - X @ V  # N := B2 L − X V (45)
    E = L @ C2 - U @ Y  # E := L C2 − U Y (45)
    Iz = np.eye(nz)
    if split:
        sg = singular_structure(D1, D2, B2, C2)
        Hr = cp.Variable((sg.R1.shape[1], n), name="Hr") if sg.R1.shape[1] else None
        Gr = cp.Variable((n, sg.R2.shape[1]), name="Gr") if sg.R2.shape[1] else None
        H = sg.R1 @ Hr if Hr is not None else np.zeros((nu, n))  # H = R1 H_r (+ N1 H_s)
        G = Gr @ sg.R2.T if Gr is not None else np.zeros((n, ny))  # G = G_r R2ᵀ (+ G_s N2ᵀ)
        CQ, AQ = C1 @ Q + D1 @ H, A @ Q + B2 @ H
        Co, PA = C1 @ T + D1 @ E, P @ A + G @ C2
        Sa = cp.bmat([[AQ + AQ.T, CQ.T], [CQ, -Iz]])  # (58), first, in Schur form
        Sb = cp.bmat([[PA + PA.T, Co.T], [Co, -Iz]])  # (58), second, in Schur form
        Pa = sla.block_diag(sg.Bperp, Iz)  # on ker (B2N1)ᵀ: N1 H_s eliminated
        Pb = sla.block_diag(sg.Cperp, Iz)  # on ker N2ᵀC2: G_s N2ᵀ eliminated
        neg = [Pa.T @ Sa @ Pa, Pb.T @ Sb @ Pb]
    else:
        M = cp.Variable((n, n), name="M")
        G = cp.Variable((n, ny), name="G")
        H = cp.Variable((nu, n), name="H")
        bM = cp.bmat([[A @ Q + B2 @ H, A @ T + B2 @ E], [M, P @ A + G @ C2]])  # (45)
        bH = cp.hstack([C1 @ Q + D1 @ H, C1 @ T + D1 @ E])  # (45)
        neg = [cp.bmat([[bM + bM.T, bH.T], [bH, -Iz]])]  # (45), first
    bG = cp.vstack([T @ B1 + N @ D2, P @ B1 + G @ D2])  # (45)
    bP = cp.bmat([[Q, T], [T.T, P]])  # (45)
    pos = [cp.bmat([[bP, bG], [bG.T, Om]])]  # (45), second
    neg = [(S + S.T) / 2 for S in neg]
    pos = [(S + S.T) / 2 for S in pos]
    if level is None:
        t = None
        cons = [S << 0 for S in neg] + [S >> 0 for S in pos]  # (45), closed
        prob = cp.Problem(cp.Minimize(cp.trace(Om)), cons)
    else:
        t = cp.Variable(name="t")
        cons = [S + t * np.eye(S.shape[0]) << 0 for S in neg]
        weight = np.concatenate([np.ones(2 * n), np.full(nw, level / nw)])  # ℧: see below
        cons += [S - t * np.diag(weight) >> 0 for S in pos]
        cons.append(cp.trace(Om) <= level)  # tr(℧) < γ_o of Theorem 1, with γ_o = level
        if Omega is not None:
            OT = Omega @ T
            cons.append((OT + OT.T) / 2 - t * np.eye(n) >> 0)  # σ_min(T) ≥ t
        prob = cp.Problem(cp.Maximize(t), cons)
    opts = dict(tol_feas=tol, tol_gap_abs=tol, tol_gap_rel=tol, max_iter=MAX_ITER)
    opts["equilibrate_enable"] = equilibrate
    opts.update(extra or {})
    try:
        with warnings.catch_warnings():  # the status is checked by the caller
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver="CLARABEL", **opts)
    except cp.error.SolverError:
        return {"status": "solver_error"}
    except TypeError as e:  # cvxpy's message for an unknown Clarabel setting
        raise ValueError(f"solver_options: {e}") from e
    if Q.value is None or P.value is None or Om.value is None:
        return {"status": str(prob.status)}
    mats = [-S.value for S in neg] + [S.value for S in pos]
    out = {
        "status": str(prob.status),
        "value": float(np.trace(Om.value)),
        "Q": (Q.value + Q.value.T) / 2,
        "P": (P.value + P.value.T) / 2,
        "Y": _value(Y, (r, n)),
        "V": _value(V, (r, ny)),
        "L": _value(L, (nu, ny)),
        "H": _value(H, (nu, n)),
        "G": _value(G, (n, ny)),
        "margin": float(min(np.linalg.eigvalsh(S)[0] for S in mats)),
        "size": float(max(np.abs(S).max() for S in mats)),
        "t": None if t is None else float(t.value),
        "iterations": int(prob.solver_stats.num_iters or 0),
        "lifted": True,
    }
    if split:  # put N1 H_s and G_s N2ᵀ back (Finsler), with ρ from lift
        Na = np.vstack([B2 @ sg.N1, np.zeros((nz, sg.N1.shape[1]))])
        Nb = np.vstack([C2.T @ sg.N2, np.zeros((nz, sg.N2.shape[1]))])
        try:
            rho1, rho2 = lift(Sa.value, Na), lift(Sb.value, Nb)
        except np.linalg.LinAlgError:
            out.update(lifted=False, H=None, G=None)
            return out
        out["H"] = out["H"] - (rho1 / 2) * sg.N1 @ (B2 @ sg.N1).T  # He(B2 N1 H_s) = −ρ₁ NaNaᵀ
        out["G"] = out["G"] - (rho2 / 2) * C2.T @ sg.N2 @ sg.N2.T  # He(G_s N2ᵀC2) = −ρ₂ NbNbᵀ
    return out
