"""The plant at every spatial frequency, normalized like :mod:`patterngen.problem.normalize`.

The dense normalization of a regular plant, ``S_u = (D1ᵀD1)^{-1/2}``, ``S_y =
(D2D2ᵀ)^{-1/2}``, is a function of block-circulant matrices and therefore block-circulant
with the symbols ``Ŝ_u(k) = (D̂1(k)ᴴD̂1(k))^{-1/2}``, ``Ŝ_y(k) = (D̂2(k)D̂2(k)ᴴ)^{-1/2}``
(the Hermitian square roots; the transform is unitary). So the normalized plant of
:mod:`patterngen.problem.normalize` has, at every frequency k,

    B̂2' = B̂2 Ŝ_u,  D̂1' = D̂1 Ŝ_u,  D̂p' = D̂p Ŝ_u,  Ĉ2' = Ŝ_y Ĉ2,  D̂2' = Ŝ_y D̂2,

with ``D̂1'ᴴD̂1' = I``, ``D̂2'D̂2'ᴴ = I`` and the cross terms ``Ĉ1ᴴD̂1'``, ``B̂1D̂2'ᴴ`` kept.
Regularity (D1 of full column rank, D2 of full row rank) is decided as the dense plant's:
the singular values of the dense D1 are those of all its symbols, and one below
``REGULAR_RTOL`` times the largest makes the plant singular; the error names the frequency.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import RankDeficiencyError
from ..problem.plant import REGULAR_RTOL
from . import dft
from .plant import CirculantPlant

__all__ = ["RingSymbols", "ring_symbols"]


def _h(M):
    return np.conj(np.swapaxes(M, -1, -2))


@dataclass(frozen=True, eq=False)
class RingSymbols:
    """The symbols of a :class:`CirculantPlant` at the representative frequencies.

    Attributes
    ----------
    N : int
    k : (K,) ndarray of int
        The frequencies ``0 … ⌊N/2⌋``.
    weight : (K,) ndarray
        2 for a conjugate pair {k, N − k}, 1 for k ≡ −k.
    A, B1, B2, C1, D1, C2, D2, Cp, Dp : (K, ·, ·) complex ndarray
        The user's symbols (Cp, Dp None without a pattern output).
    B2n, D1n, C2n, D2n, Dpn : (K, ·, ·) complex ndarray
        The normalized ones (module docstring).
    S_u, S_u_inv, S_y, S_y_inv : (K, ·, ·) complex ndarray
        ``Ŝ_u = R̂_u^{-1/2}``, its inverse, ``Ŝ_y = R̂_y^{-1/2}``, its inverse.
    blocks : mapping str → mapping int → ndarray
        The plant's blocks at their offsets (for :meth:`extended`).
    """

    N: int
    k: np.ndarray
    weight: np.ndarray
    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    D1: np.ndarray
    C2: np.ndarray
    D2: np.ndarray
    Cp: np.ndarray | None
    Dp: np.ndarray | None
    B2n: np.ndarray
    D1n: np.ndarray
    C2n: np.ndarray
    D2n: np.ndarray
    Dpn: np.ndarray | None
    S_u: np.ndarray
    S_u_inv: np.ndarray
    S_y: np.ndarray
    S_y_inv: np.ndarray
    blocks: dict = field(default_factory=dict)
    _extended: dict = field(default_factory=dict, repr=False)

    def extended(self, name: str) -> np.ndarray:
        """The user's symbol ``name`` at the representatives in ``numpy.clongdouble``
        (computed once): the reference the error models measure residuals against. A
        matrix with only an offset-0 block has the same symbol at every frequency: then a
        batch of size 1."""
        if name not in self._extended:
            blocks = self.blocks[name]
            k = self.k[:1] if set(blocks) == {0} else self.k
            self._extended[name] = dft.symbol(blocks, self.N, k, extended=True)
        return self._extended[name]

    @property
    def S_c(self) -> np.ndarray:
        """The LQR cross term ``Ĉ1ᴴD̂1'``."""
        return _h(self.C1) @ self.D1n

    @property
    def S_f(self) -> np.ndarray:
        """The Kalman cross term ``B̂1D̂2'ᴴ``."""
        return self.B1 @ _h(self.D2n)

    def at(self, idx) -> dict[str, np.ndarray]:
        """Every symbol at the representatives ``idx`` (indices into ``k``)."""
        names = ("A", "B1", "B2", "C1", "D1", "C2", "D2", "Cp", "Dp", "B2n", "D1n", "C2n",
                 "D2n", "Dpn", "S_u", "S_u_inv", "S_y", "S_y_inv")  # fmt: skip
        return {n: None if getattr(self, n) is None else getattr(self, n)[idx] for n in names}


def _inv_sqrt_pair(R):
    """``(R^{-1/2}, R^{1/2})`` of Hermitian positive definite matrices, batched."""
    w, E = np.linalg.eigh((R + _h(R)) / 2)
    return (E / np.sqrt(w)[:, None, :]) @ _h(E), (E * np.sqrt(w)[:, None, :]) @ _h(E)


def _per_frequency(fn, R, blocks):
    """``fn`` on every frequency — on one only when the matrix is a single offset-0 block
    (its symbol is then the same at every k: ``R̂_u^{-1/2}``, ``R̂_u^{1/2}`` broadcast)."""
    if set(blocks) != {0}:
        return fn(R)
    return tuple(np.repeat(x, R.shape[0], axis=0) for x in fn(R[:1]))


def _rank_check(D: np.ndarray, want: int, name: str, k: np.ndarray, what: str, hint: str):
    s = np.linalg.svd(D if len(k) < 2 or np.any(D != D[:1]) else D[:1], compute_uv=False)
    s = np.broadcast_to(s, (len(k), s.shape[1]))  # (K, min)
    top = float(s.max(initial=0.0))
    ranks = np.sum(s > REGULAR_RTOL * top, axis=1) if s.shape[1] else np.zeros(len(k), int)
    bad = np.flatnonzero(ranks < want)
    if bad.size:
        j = int(bad[0])
        raise RankDeficiencyError(
            f"the ring is singular: matrix {name} has rank {int(ranks[j])} at spatial frequency "
            f"{int(k[j])}, not full {what} rank {want}, so the Riccati route (Theorem 2) does "
            f"not apply; {hint}",
            assumption="regular plant",
            matrix=name,
        )


def ring_symbols(plant: CirculantPlant) -> RingSymbols:
    """The symbols of ``plant`` at the representatives, normalized (module docstring).

    Raises
    ------
    RankDeficiencyError
        If D1 (D2) loses column (row) rank at some frequency; the message names it.
    """
    N = plant.N
    k = dft.representatives(N)
    sym = {name: None if getattr(plant, name) is None else plant.symbols(name, k)
           for name in ("A", "B1", "B2", "C1", "D1", "C2", "D2", "Cp", "Dp")}  # fmt: skip
    sizes = plant.agent_sizes
    _rank_check(sym["D1"], sizes["n_u"], "D1", k, "column",
                "every input needs a weight in z = C1 x + D1 u at every spatial frequency "
                "(e.g. an offset-0 block ε·I in D1)")  # fmt: skip
    _rank_check(_h(sym["D2"]), sizes["n_y"], "D2", k, "row",
                "every measurement needs noise at every spatial frequency (e.g. an offset-0 "
                "block ε·I in D2)")  # fmt: skip
    S_u, S_u_inv = _per_frequency(_inv_sqrt_pair, _h(sym["D1"]) @ sym["D1"], plant.D1)
    S_y, S_y_inv = _per_frequency(_inv_sqrt_pair, sym["D2"] @ _h(sym["D2"]), plant.D2)
    return RingSymbols(
        N=N,
        k=k,
        weight=dft.conjugate_weights(N, k),
        **sym,
        B2n=sym["B2"] @ S_u,
        D1n=sym["D1"] @ S_u,
        C2n=S_y @ sym["C2"],
        D2n=S_y @ sym["D2"],
        Dpn=None if sym["Dp"] is None else sym["Dp"] @ S_u,
        S_u=S_u,
        S_u_inv=S_u_inv,
        S_y=S_y,
        S_y_inv=S_y_inv,
        blocks={name: dict(getattr(plant, name)) for name in sym if sym[name] is not None},
    )
