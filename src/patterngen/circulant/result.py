"""The result of a ring design: dense O(N) patterns, per-frequency gains, a lazy controller.

Everything whose size is O(N) is stored dense, in the same layout as the dense route's
:class:`~patterngen.DesignResult` (agent-major): ``X`` (n × r), ``U`` (n_u × r), ``Y``,
``V`` (r × n, r × n_y), ``Vtilde``, ``W``, ``Z`` — compare them with the dense result
entry by entry. The N × N block matrices 𝒫, 𝒬, 𝒦, 𝓕 are stored by their symbols at the
representative frequencies (``P_hat`` … ``F_hat``) and formed on request
(``dense_P()`` … ``dense_F()``; their blocks at every offset: ``K_offsets()``,
``F_offsets()``). ``controller`` is the dense python-control ``StateSpace`` of (48),
assembled on first access for n + r ≤ ``CONTROLLER_MAX_N`` states (a DimensionError naming
the size otherwise; the structured controller is ``controller_symbols()``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._display import Summarized, accuracy_line
from ..errors import DimensionError
from ..linalg.rounding import ZERO_RTOL
from ..problem.pattern import TargetPattern
from . import dft
from .plant import CirculantPlant
from .symbols import RingSymbols

__all__ = [
    "CONTROLLER_MAX_N",
    "CirculantDesignResult",
    "ControllerSymbols",
    "controller_matrices",
    "dense_controller",
]

#: Largest number of controller states n + r for which ``controller`` is formed densely.
CONTROLLER_MAX_N = 4000


@dataclass(frozen=True, eq=False)
class ControllerSymbols:
    """The controller (48) in block-circulant form (user signals).

    ``x̂' = (A + B2𝒦 + 𝓕C2) x̂ + B2N ξ − 𝓕 y``, ``ξ' = Λξ + ṼC2 x̂ − Ṽ y``,
    ``u = 𝒦 x̂ + N ξ`` with N = U − 𝒦X: the block-circulant parts by their symbols at the
    representatives, the generator couplings by theirs on the support.

    Attributes
    ----------
    K, F : (K, n_u, m), (K, m, n_y) complex ndarray
        𝒦̂(k), 𝓕̂(k).
    support : (L,) ndarray of int
        Indices of the pattern's frequencies among the representatives.
    N_hat, Vtilde_hat : (L, n_u, r), (L, r, n_y) complex ndarray
        N̂ = Û − 𝒦̂X̂ (column type) and Ṽ̂ (row type) on the support.
    """

    K: np.ndarray
    F: np.ndarray
    support: np.ndarray
    N_hat: np.ndarray
    Vtilde_hat: np.ndarray


@dataclass(frozen=True, eq=False, repr=False)
class CirculantDesignResult(Summarized):
    """A verified ring design (Theorem 2 through the block DFT).

    Attributes
    ----------
    plant : CirculantPlant
    pattern : TargetPattern
    method : str
        ``"circulant"``.
    cost : float
        γ* = Σ_k ϱ_k(0, 0) + the pattern correction on the support (:mod:`.vtilde`).
    accuracy : float
        A bound on ``|cost − true cost of the returned controller| / cost``
        (:mod:`patterngen.circulant.design`).
    X, U, Y, V, Vtilde, W, Z : ndarray
        Dense, as in :class:`~patterngen.DesignResult` (n × r, n_u × r, r × n, r × n_y,
        r × n_y, r × n_w, n_z × r); user signals.
    frequencies : (K,) ndarray of int
        The representatives ``0 … ⌊N/2⌋`` at which the symbols are given.
    support : tuple of int
        The pattern's frequencies (representatives), e.g. ``(k,)`` for a travelling wave
        with wave number k (with its conjugate N − k).
    P_hat, Q_hat : (K, m, m) complex ndarray
        Symbols of 𝒫 and 𝒬 of (47).
    K_hat, F_hat : (K, n_u, m), (K, m, n_y) complex ndarray
        Symbols of 𝒦 (u = +𝒦x) and 𝓕, user signals.
    closed_loop_poles : ndarray
        eig(A + B2𝒦) ∪ eig(Λ) ∪ eig(A + 𝓕C2) over all N frequencies.
    residuals, details : mapping str → float
        Residuals and self-checks (worst over frequencies); route numbers.
    verification : str
        ``"structure"`` or ``"full"``.
    symbols, gains, hats
        What the controller and the evaluations are built from: the plant's normalized
        symbols (:class:`~.symbols.RingSymbols`), the controller's
        (:class:`ControllerSymbols`, also ``controller_symbols()``) and X̂, Û, Ŷ, V̂, Ṽ̂ on
        the support (``hats["index"]``: the support's indices among ``frequencies``).

    Examples
    --------
    >>> import patterngen as pg
    >>> from patterngen.circulant import mass_spring_ring
    >>> res = pg.design(mass_spring_ring(6), pg.travelling_wave(6, 1.0))
    >>> res.X.shape, res.K_hat.shape, res.controller.nstates
    ((12, 2), (4, 1, 2), 14)
    """

    plant: CirculantPlant
    pattern: TargetPattern
    method: str
    cost: float
    accuracy: float
    X: np.ndarray
    U: np.ndarray
    Y: np.ndarray
    V: np.ndarray
    Vtilde: np.ndarray
    W: np.ndarray
    Z: np.ndarray
    frequencies: np.ndarray
    support: tuple[int, ...]
    P_hat: np.ndarray
    Q_hat: np.ndarray
    K_hat: np.ndarray
    F_hat: np.ndarray
    closed_loop_poles: np.ndarray
    residuals: Mapping[str, float]
    verification: str
    details: Mapping[str, float] = field(default_factory=dict)
    symbols: RingSymbols | None = field(default=None, repr=False)
    gains: ControllerSymbols | None = field(default=None, repr=False)
    hats: Mapping[str, np.ndarray] = field(default_factory=dict, repr=False)

    # -- dense forms on request ----------------------------------------------------------
    def _dense(self, hat: np.ndarray, what: str) -> np.ndarray:
        N = self.plant.N
        rows, cols = hat.shape[1] * N, hat.shape[2] * N
        if max(rows, cols) > CONTROLLER_MAX_N:
            raise DimensionError(
                f"{what} of N = {N} agents is {rows} × {cols}, above {CONTROLLER_MAX_N}: "
                "use its symbols or its blocks at the offsets"
            )
        return dft.dense_block_circulant(dft.offsets_of(hat, N), N)

    def dense_P(self) -> np.ndarray:
        """𝒫 as a dense n × n matrix (moderate N)."""
        return self._dense(self.P_hat, "𝒫")

    def dense_Q(self) -> np.ndarray:
        """𝒬 as a dense n × n matrix (moderate N)."""
        return self._dense(self.Q_hat, "𝒬")

    def dense_K(self) -> np.ndarray:
        """𝒦 (u = +𝒦x) as a dense n_u × n matrix (moderate N)."""
        return self._dense(self.K_hat, "𝒦")

    def dense_F(self) -> np.ndarray:
        """𝓕 as a dense n × n_y matrix (moderate N)."""
        return self._dense(self.F_hat, "𝓕")

    def K_offsets(self) -> np.ndarray:
        """The blocks 𝒦_o at every offset o = 0 … N − 1 (row N − o is offset −o)."""
        return dft.offsets_of(self.K_hat, self.plant.N)

    def F_offsets(self) -> np.ndarray:
        """The blocks 𝓕_o at every offset o = 0 … N − 1 (row N − o is offset −o)."""
        return dft.offsets_of(self.F_hat, self.plant.N)

    def controller_symbols(self) -> ControllerSymbols:
        """The controller (48) in block-circulant form (O(N) memory at any N)."""
        return self.gains

    @cached_property
    def controller(self):
        """The controller (48) from y to u as a dense python-control ``StateSpace``.

        States ``xhat[i]`` (i < n, agent-major) and ``xi[j]``; inputs ``y[k]``, outputs
        ``u[l]``, as the dense route's. Formed on first access.

        Raises
        ------
        DimensionError
            If n + r exceeds ``CONTROLLER_MAX_N`` (the message names the size).
        """
        plant, N, r = self.plant, self.plant.N, self.pattern.r
        if plant.n + r > CONTROLLER_MAX_N:
            raise DimensionError(
                f"the dense controller of N = {N} agents would have n + r = {plant.n + r} "
                f"states, above CONTROLLER_MAX_N = {CONTROLLER_MAX_N}; use "
                "result.controller_symbols() (block-circulant form) or "
                "patterngen.circulant.simulate_ring, which work at any N"
            )
        return dense_controller(self)

    # -- readable output -----------------------------------------------------------------
    def _headline(self) -> tuple[str, ...]:
        p = self.plant
        size = f"N={p.N}, agent n={p.agent_n}, r={self.pattern.r}"
        return (f"cost={self.cost:.10g}", f"accuracy={self.accuracy:.1e}", size,
                f"support={list(self.support)}")  # fmt: skip

    def summary(self) -> str:
        """A readable multi-line summary."""
        p = self.plant
        worst = max(self.residuals.values(), default=0.0)
        poles = self.closed_loop_poles
        transient = poles[np.argsort(-poles.real)][self.pattern.r :]
        lines = [
            f"patterngen design (circulant): N = {p.N} agents of m = {p.agent_n} states "
            f"(n = {p.n}), r = {self.pattern.r}, pattern frequencies {list(self.support)}",
            f"  optimal transient cost  gamma* = {self.cost:.10g}",
        ]
        lines += [f"  {k:22s} = {v:.10g}" for k, v in self.details.items()]
        lines += [
            f"  slowest transient pole  {transient[0]:.6g}" if transient.size else "",
            f"  worst residual          {worst:.2e}  ({self.verification} verification)",
            accuracy_line(self.cost, self.accuracy, ZERO_RTOL * self.details.get("cost_h2", 0.0)),
        ]
        return "\n".join(line for line in lines if line)


def controller_matrices(res: CirculantDesignResult, gains: ControllerSymbols | None = None):
    """``(A_K, B_K, C_K, D_K)`` of (48), dense, from the symbols (moderate N); ``gains``
    replaces the design's (e.g. a truncated controller, :mod:`.locality`)."""
    N, sym = res.plant.N, res.symbols
    g = res.gains if gains is None else gains
    Lam = res.pattern.Lam
    r = Lam.shape[0]
    off = lambda hat: dft.offsets_of(hat, N)  # noqa: E731
    dense = lambda hat: dft.dense_block_circulant(off(hat), N)  # noqa: E731
    A11 = dense(sym.A + sym.B2 @ g.K + g.F @ sym.C2)  # A + B2𝒦 + 𝓕C2
    Kd, Fd = dense(g.K), dense(g.F)
    s = g.support

    def columns(hat_on_s, rows):  # column type on S → dense (N·rows) × r
        full = np.zeros((len(sym.k), rows, r), dtype=complex)
        full[s] = hat_on_s
        return dft.inverse(full, N).reshape(N * rows, r)

    def row_blocks(hat_on_s, cols):  # row type on S → dense r × (N·cols)
        full = np.zeros((len(sym.k), r, cols), dtype=complex)
        full[s] = hat_on_s
        return np.transpose(dft.inverse_rows(full, N), (1, 0, 2)).reshape(r, N * cols)

    m, nu, ny = sym.A.shape[1], sym.B2.shape[2], sym.C2.shape[1]
    BN = columns(sym.B2[s] @ g.N_hat, m)  # B2 (U − 𝒦X)
    VC = row_blocks(g.Vtilde_hat @ sym.C2[s], m)  # Ṽ C2
    Nd = columns(g.N_hat, nu)
    Vd = row_blocks(g.Vtilde_hat, ny)
    Ak = np.block([[A11, BN], [VC, Lam]])
    Bk = np.vstack([-Fd, -Vd])
    Ck = np.hstack([Kd, Nd])
    return Ak, Bk, Ck, np.zeros((Ck.shape[0], Bk.shape[1]))


def dense_controller(res: CirculantDesignResult, gains: ControllerSymbols | None = None):
    """(48) as a named python-control ``StateSpace`` (states ``xhat[i]``, ``xi[j]``)."""
    import control

    plant, N, r = res.plant, res.plant.N, res.pattern.r
    Ak, Bk, Ck, Dk = controller_matrices(res, gains)
    sizes = plant.agent_sizes
    return control.ss(
        Ak,
        Bk,
        Ck,
        Dk,
        inputs=[f"y[{k}]" for k in range(N * sizes["n_y"])],
        outputs=[f"u[{k}]" for k in range(N * sizes["n_u"])],
        states=[f"xhat[{i}]" for i in range(plant.n)] + [f"xi[{j}]" for j in range(r)],
        name="pattern_controller",
    )
