"""Block-DFT kernels: symbols of block-circulant matrices and the unitary transform.

A block-circulant matrix M on a ring of N agents is given by its blocks ``M_o`` at the
offsets o: block (i, j) of M is ``Σ_{o ≡ j − i (mod N)} M_o`` (SPEC-NOTES §11), so
``(M x)_i = Σ_o M_o x_{i+o}``. With ω = e^{2π𝑖/N} and the unitary block DFT

    T = F ⊗ I,   F_{k,i} = ω^{−k i} / √N,   x̂_k = (1/√N) Σ_i ω^{−k i} x_i,

(numpy's forward ``fft`` with ``norm="ortho"``), every such matrix is block-diagonalized:

    T M Tᴴ = blockdiag(M̂(0), …, M̂(N − 1)),   M̂(k) = Σ_o M_o ω^{k o}.        (symbol)

Proof: (M x)_i = Σ_o M_o x_{i+o} = Σ_o M_o (1/√N) Σ_k ω^{k(i+o)} x̂_k
= (1/√N) Σ_k ω^{k i} M̂(k) x̂_k. ``tests/test_circulant.py`` checks it against the dense
matrix. For real blocks M̂(N − k) = conj(M̂(k)): the frequencies k and N − k are complex
conjugates, and only the representatives ``k = 0 … ⌊N/2⌋`` are computed (``rfft``
order). The transpose of M is block-circulant with symbol M̂(k)ᴴ.

Matrices that are not square in the agents come in two kinds:

* *column type* (n × r, like X, U, Π): agent blocks ``X_i`` (N, m, r), transformed like a
  state, ``X̂_k = (1/√N) Σ_i ω^{−k i} X_i`` (:func:`forward`, :func:`inverse`);
* *row type* (r × n, like Y, V, Ṽ): agent blocks ``Y_i`` (N, r, m), ``Ŷ_k = (1/√N) Σ_i
  ω^{k i} Y_i``, so that ``Y X = Σ_k Ŷ_k X̂_k`` and ``(Y M)^_k = Ŷ_k M̂(k)``
  (:func:`forward_rows`, :func:`inverse_rows`).

Every function is O(N) in memory (never an N × N block matrix) and O(N log N) in time.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = [
    "apply_columns",
    "apply_rows",
    "conjugate_weights",
    "dense_block_circulant",
    "dft_matrix",
    "expand",
    "forward",
    "forward_rows",
    "frobenius",
    "inverse",
    "inverse_rows",
    "offsets_of",
    "representatives",
    "symbol",
]


def representatives(N: int) -> np.ndarray:
    """The frequencies solved: ``0 … ⌊N/2⌋`` (k and N − k are conjugate)."""
    return np.arange(N // 2 + 1)


def conjugate_weights(N: int, k=None) -> np.ndarray:
    """How many frequencies each representative stands for: 2, or 1 for k ≡ −k (mod N).

    Examples
    --------
    >>> conjugate_weights(6).tolist()
    [1.0, 2.0, 2.0, 1.0]
    """
    k = representatives(N) if k is None else np.asarray(k)
    return np.where((2 * k) % N == 0, 1.0, 2.0)


def _phases(N: int, k: np.ndarray, offsets: np.ndarray, sign: int, extended=False) -> np.ndarray:
    """``ω^{sign·k·o}`` (K, n_off), with k·o reduced mod N first (exact angles); in
    ``numpy.clongdouble`` with ``extended``."""
    prod = np.mod(np.outer(k, offsets), N)
    if extended:
        pi = 4 * np.arctan(np.longdouble(1))
        return np.exp(sign * 2j * pi * prod.astype(np.longdouble) / N)
    return np.exp(sign * 2j * np.pi * prod.astype(float) / N)


def symbol(blocks: Mapping[int, np.ndarray], N: int, k=None, *, extended=False) -> np.ndarray:
    """``M̂(k) = Σ_o M_o ω^{k o}`` at the frequencies ``k`` (default: the representatives);
    with ``extended`` in ``numpy.clongdouble`` (the error models' reference symbols).

    Parameters
    ----------
    blocks : mapping int → (a, b) ndarray
        The blocks at their offsets.
    N : int
        Number of agents.
    k : (K,) array_like of int, optional

    Returns
    -------
    (K, a, b) complex ndarray

    Examples
    --------
    >>> s = symbol({0: np.array([[2.0]]), 1: np.array([[-1.0]]), -1: np.array([[-1.0]])}, 4)
    >>> s[:, 0, 0].real.round(12).tolist()  # 2 − 2 cos(2πk/4)
    [0.0, 2.0, 4.0]
    """
    k = representatives(N) if k is None else np.atleast_1d(np.asarray(k, dtype=np.int64))
    offs = np.array(sorted(blocks), dtype=np.int64)
    M = np.stack([np.asarray(blocks[o], dtype=float) for o in offs])  # (n_off, a, b)
    if extended:
        M = M.astype(np.longdouble)
    return np.einsum("ko,oab->kab", _phases(N, k, offs, +1, extended), M)


def expand(hat: np.ndarray, N: int) -> np.ndarray:
    """All N symbols from the ⌊N/2⌋ + 1 representatives (``M̂(N − k) = conj(M̂(k))``)."""
    rest = np.conj(hat[1 : (N + 1) // 2][::-1])
    return np.concatenate([hat, rest], axis=0)


def offsets_of(hat: np.ndarray, N: int) -> np.ndarray:
    """The blocks ``M_o`` at every offset o = 0 … N − 1 from the representatives' symbols.

    ``M_o = (1/N) Σ_k M̂(k) ω^{−k o}``, real for Hermitian-symmetric symbols; returns
    (N, a, b). Offset −o is row ``N − o``.
    """
    return np.fft.irfft(np.conj(hat), n=N, axis=0)


def forward(x: np.ndarray) -> np.ndarray:
    """Column type: ``x̂_k = (1/√N) Σ_i ω^{−k i} x_i`` for the representatives, axis 0."""
    return np.fft.rfft(x, axis=0, norm="ortho")


def inverse(xhat: np.ndarray, N: int) -> np.ndarray:
    """Column type: ``x_i = (1/√N) Σ_k ω^{k i} x̂_k`` (real) from the representatives."""
    return np.fft.irfft(xhat, n=N, axis=0, norm="ortho")


def forward_rows(y: np.ndarray) -> np.ndarray:
    """Row type: ``ŷ_k = (1/√N) Σ_i ω^{k i} y_i`` for the representatives (y real)."""
    return np.conj(np.fft.rfft(y, axis=0, norm="ortho"))


def inverse_rows(yhat: np.ndarray, N: int) -> np.ndarray:
    """Row type: ``y_i = (1/√N) Σ_k ω^{−k i} ŷ_k`` (real) from the representatives."""
    return np.fft.irfft(np.conj(yhat), n=N, axis=0, norm="ortho")


def dft_matrix(N: int, block: int) -> np.ndarray:
    """The dense unitary ``T = F ⊗ I_block`` (tests and moderate N only)."""
    i = np.arange(N)
    F = np.exp(-2j * np.pi * np.mod(np.outer(i, i), N) / N) / np.sqrt(N)
    return np.kron(F, np.eye(block))


def dense_block_circulant(blocks: Mapping[int, np.ndarray] | np.ndarray, N: int) -> np.ndarray:
    """The dense (N a) × (N b) matrix with block ``(i, i + o mod N)`` = ``M_o``.

    ``blocks`` is a mapping offset → block or an (N, a, b) array of the blocks at offsets
    0 … N − 1 (as :func:`offsets_of` returns).

    Examples
    --------
    >>> dense_block_circulant({1: np.eye(1)}, 3).astype(int).tolist()
    [[0, 1, 0], [0, 0, 1], [1, 0, 0]]
    """
    if isinstance(blocks, Mapping):
        items = [(o, np.asarray(M, dtype=float)) for o, M in blocks.items()]
    else:
        items = [(o, blocks[o]) for o in range(N)]
    a, b = items[0][1].shape
    out = np.zeros((N, a, N, b), dtype=np.result_type(*(M.dtype for _, M in items)))
    i = np.arange(N)
    for o, M in items:
        out[i, :, (i + o) % N, :] += M
    return out.reshape(N * a, N * b)


def apply_columns(blocks: Mapping[int, np.ndarray], X: np.ndarray) -> np.ndarray:
    """``M X`` in the agent domain: ``(M X)_i = Σ_o M_o X_{i+o}``; X as (N, b, r) blocks.

    No transform is involved (an independent check of the frequency-domain algebra).
    """
    out = None
    for o, M in blocks.items():
        term = np.einsum("ab,nbr->nar", M, np.roll(X, -o, axis=0))
        out = term if out is None else out + term
    return out


def apply_rows(Y: np.ndarray, blocks: Mapping[int, np.ndarray]) -> np.ndarray:
    """``Y M`` in the agent domain: ``(Y M)_j = Σ_o Y_{j−o} M_o``; Y as (N, r, a) blocks."""
    out = None
    for o, M in blocks.items():
        term = np.einsum("nra,ab->nrb", np.roll(Y, o, axis=0), M)
        out = term if out is None else out + term
    return out


def frobenius(blocks: Mapping[int, np.ndarray], N: int) -> float:
    """‖M‖_F of the dense block-circulant matrix (offsets that coincide mod N added)."""
    folded: dict[int, np.ndarray] = {}
    for o, M in blocks.items():
        folded[o % N] = folded.get(o % N, 0.0) + np.asarray(M, dtype=float)
    return float(np.sqrt(N * sum(float(np.sum(M * M)) for M in folded.values())))
