"""Identical agents on a ring: the block-circulant generalized plant and the travelling wave.

Every matrix of (1) is block-circulant over N agents and given by its blocks at the
neighbour offsets: ``A={0: A0, 1: A1, -1: A_1}`` means block (i, i + o mod N) of A is A_o
(SPEC-NOTES §11), i.e. ``ẋ_i = Σ_o A_o x_{i+o} + …``. The agent sizes are those of the
blocks (m states, and n_w, n_u, n_z, n_y, n_p signals per agent). Heterogeneous agents —
masses, gains or couplings that differ along the ring — are not circulant and stay on the
dense route: ``pg.design(GeneralizedPlant(...), pattern)`` (:meth:`CirculantPlant.from_dense`
says which block breaks the symmetry).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from .._arrays import as_matrix
from ..errors import DimensionError, NonFiniteError
from ..problem.pattern import TargetPattern, oscillation
from ..problem.plant import GeneralizedPlant
from . import dft

__all__ = ["DENSE_MAX_N", "CirculantPlant", "NotCirculantError", "travelling_wave"]

#: Largest total state dimension n = N·m for which :meth:`CirculantPlant.dense` forms the
#: dense plant (its A alone is n² doubles: 200 MB at n = 5000).
DENSE_MAX_N = 5000
#: Relative tolerance of :meth:`CirculantPlant.from_dense`'s block comparison.
CIRCULANT_RTOL = 1e-12

_NAMES = ("A", "B1", "B2", "C1", "D1", "C2", "D2", "Cp", "Dp")
#: (rows, columns) of each block, in the agent sizes m, n_w, n_u, n_z, n_y, n_p.
_SHAPES = {
    "A": ("m", "m"),
    "B1": ("m", "nw"),
    "B2": ("m", "nu"),
    "C1": ("nz", "m"),
    "D1": ("nz", "nu"),
    "C2": ("ny", "m"),
    "D2": ("ny", "nw"),
    "Cp": ("np", "m"),
    "Dp": ("np", "nu"),
}


class NotCirculantError(DimensionError):
    """A dense plant is not block-circulant for the given number of agents (heterogeneous
    agents or couplings): it stays on the dense route, ``pg.design(plant, pattern)``."""


def _blocks(value, name: str, N: int) -> dict[int, np.ndarray]:
    """Validate one matrix: a mapping offset → 2-D block (or a bare array: offset 0)."""
    if not isinstance(value, Mapping):
        value = {0: value}
    if not value:
        raise DimensionError(
            f"matrix {name} has no blocks; give at least the block at offset 0, e.g. "
            f"{name}={{0: ...}}"
        )
    out = {}
    for key, block in value.items():
        if isinstance(key, bool) or not isinstance(key, numbers.Integral):
            raise DimensionError(
                f"matrix {name}: offset {key!r} is not an integer; the keys are neighbour "
                "offsets o (block (i, i + o mod N)), e.g. {0: ..., 1: ..., -1: ...}"
            )
        o = int(key)
        if not -N < o < N:
            raise DimensionError(
                f"matrix {name}: offset {o} is outside the ring of N = {N} agents (|o| < N)"
            )
        try:
            arr = as_matrix(block, name)
        except (DimensionError, NonFiniteError) as e:
            raise type(e)(f"{e} (in its block at offset {o})") from None
        if 0 in arr.shape:
            raise DimensionError(
                f"matrix {name}: the block at offset {o} should be a non-empty 2-D array, "
                f"got shape {arr.shape}"
            )
        out[o] = arr
    return dict(sorted(out.items()))


@dataclass(frozen=True, eq=False, init=False)
class CirculantPlant:
    """The generalized plant (1) of N identical agents on a ring (block-circulant).

    Parameters
    ----------
    N : int
        Number of agents, ≥ 1.
    A, B1, B2, C1, D1, C2, D2 : mapping int → array_like
        Each matrix by its blocks at the neighbour offsets: ``{0: A0, 1: A1, -1: A_1}``
        is block (i, i + o mod N) = A_o; offsets with ``|o| < N`` (offsets that coincide
        mod N add up). A bare 2-D array means ``{0: array}``. Block shapes: A m × m, B1
        m × n_w, B2 m × n_u, C1 n_z × m, D1 n_z × n_u, C2 n_y × m, D2 n_y × n_w, in the
        agent sizes.
    Cp, Dp : mapping int → array_like, optional
        The pattern output ``p = Cp x + Dp u`` (n_p per agent; Dp zero by default).

    Raises
    ------
    DimensionError
        An offset that is not an integer or not inside the ring, an empty matrix, blocks
        of inconsistent shapes (the message names the matrix and the offset).
    NonFiniteError
        A NaN or Inf in a block.

    Examples
    --------
    >>> import numpy as np
    >>> ring = CirculantPlant(
    ...     5, A={0: [[0.0, 1.0], [-2.0, -0.1]], 1: [[0.0, 0.0], [1.0, 0.0]],
    ...           -1: [[0.0, 0.0], [1.0, 0.0]]},
    ...     B1={0: [[0.0, 0.0], [1.0, 0.0]]}, B2={0: [[0.0], [1.0]]},
    ...     C1={0: [[1.0, 0.0], [0.0, 0.0]]}, D1={0: [[0.0], [1.0]]},
    ...     C2={0: [[1.0, 0.0]]}, D2={0: [[0.0, 0.1]]}, Cp={0: [[1.0, 0.0]]})
    >>> ring.n, ring.agent_n, ring.dense().A.shape
    (10, 2, (10, 10))
    """

    N: int
    A: Mapping[int, np.ndarray]
    B1: Mapping[int, np.ndarray]
    B2: Mapping[int, np.ndarray]
    C1: Mapping[int, np.ndarray]
    D1: Mapping[int, np.ndarray]
    C2: Mapping[int, np.ndarray]
    D2: Mapping[int, np.ndarray]
    Cp: Mapping[int, np.ndarray] | None
    Dp: Mapping[int, np.ndarray] | None

    def __init__(self, N, A, B1, B2, C1, D1, C2, D2, Cp=None, Dp=None):
        if isinstance(N, bool) or not isinstance(N, numbers.Integral) or N < 1:
            raise DimensionError(f"N (the number of agents) should be an integer ≥ 1, got {N!r}")
        N = int(N)
        given = dict(zip(_NAMES, (A, B1, B2, C1, D1, C2, D2, Cp, Dp), strict=True))
        if Cp is None and Dp is not None:
            raise DimensionError("matrix Dp was given without Cp; give both or neither")
        data = {k: None if v is None else _blocks(v, k, N) for k, v in given.items()}
        sizes = _agent_sizes(data)
        if data["Cp"] is not None and data["Dp"] is None:
            data["Dp"] = {0: np.zeros((sizes["np"], sizes["nu"]))}
        object.__setattr__(self, "N", N)
        for name, blocks in data.items():
            object.__setattr__(self, name, None if blocks is None else MappingProxyType(blocks))
        object.__setattr__(self, "_sizes", MappingProxyType(sizes))

    # -- sizes ---------------------------------------------------------------------------
    @property
    def agent_n(self) -> int:
        """States per agent (m)."""
        return self._sizes["m"]

    @property
    def agent_sizes(self) -> dict[str, int]:
        """Per-agent sizes ``{"n", "n_w", "n_u", "n_z", "n_y", "n_p"}``."""
        s = self._sizes
        return {"n": s["m"], "n_w": s["nw"], "n_u": s["nu"], "n_z": s["nz"], "n_y": s["ny"],
                "n_p": s["np"]}  # fmt: skip

    @property
    def n(self) -> int:
        """Total state dimension N·m."""
        return self.N * self._sizes["m"]

    @property
    def n_w(self) -> int:
        """Total disturbance dimension."""
        return self.N * self._sizes["nw"]

    @property
    def n_u(self) -> int:
        """Total control input dimension."""
        return self.N * self._sizes["nu"]

    @property
    def n_z(self) -> int:
        """Total performance output dimension."""
        return self.N * self._sizes["nz"]

    @property
    def n_y(self) -> int:
        """Total measured output dimension."""
        return self.N * self._sizes["ny"]

    @property
    def n_p(self) -> int:
        """Total pattern output dimension (0 without Cp)."""
        return self.N * self._sizes["np"]

    @property
    def dt(self) -> float:
        """The time base: continuous (0) — the circulant route is continuous-time."""
        return 0.0

    @property
    def discrete(self) -> bool:
        """False: the circulant route is continuous-time only."""
        return False

    # -- the transform -------------------------------------------------------------------
    def symbols(self, name: str, k=None) -> np.ndarray:
        """The symbol ``M̂(k) = Σ_o M_o ω^{k o}`` of matrix ``name`` (:mod:`.dft`).

        Returns a (K, a, b) complex array at the frequencies ``k`` (default: the
        representatives ``0 … ⌊N/2⌋``).
        """
        blocks = getattr(self, name)
        if blocks is None:
            raise DimensionError(f"the plant has no {name}")
        return dft.symbol(blocks, self.N, k)

    def dense(self) -> GeneralizedPlant:
        """The equivalent dense :class:`~patterngen.GeneralizedPlant` (agent-major states:
        x = col(x_0, …, x_{N−1})).

        Raises
        ------
        DimensionError
            If n = N·m exceeds ``DENSE_MAX_N`` (the dense plant would not fit sensibly).
        """
        if self.n > DENSE_MAX_N:
            raise DimensionError(
                f"the dense plant of N = {self.N} agents has n = {self.n} states, above "
                f"DENSE_MAX_N = {DENSE_MAX_N}: use the circulant route (pg.design(ring, "
                "pattern)), which never forms it"
            )
        mats = {k: getattr(self, k) for k in _NAMES}
        dense = {
            k: None if M is None else dft.dense_block_circulant(M, self.N) for k, M in mats.items()
        }
        return GeneralizedPlant(**dense)

    @classmethod
    def from_dense(cls, plant: GeneralizedPlant, N: int) -> CirculantPlant:
        """The circulant plant of a dense one with N identical agents (agent-major states).

        Raises
        ------
        NotCirculantError
            If a dimension is not a multiple of N or a matrix is not block-circulant: the
            message names the matrix and the first block that differs. Such a plant
            (heterogeneous agents) stays on the dense route.
        """
        if not isinstance(plant, GeneralizedPlant):
            raise DimensionError(f"plant should be a GeneralizedPlant, got {type(plant).__name__}")
        if plant.discrete:
            raise DimensionError("the circulant route is continuous-time only (plant.dt = 0)")
        N = int(N)
        kw = {}
        for name in _NAMES:
            M = getattr(plant, name)
            if M is None:
                continue
            if M.shape[0] % N or M.shape[1] % N:
                raise NotCirculantError(
                    f"matrix {name} of shape {M.shape} cannot hold N = {N} agents (its "
                    "dimensions are not multiples of N); a plant that is not a ring of "
                    "identical agents stays on the dense route: pg.design(plant, pattern)"
                )
            a, b = M.shape[0] // N, M.shape[1] // N
            B = M.reshape(N, a, N, b)
            first = B[0]  # blocks (0, o): offsets o
            i = np.arange(N)
            scale = max(float(np.abs(M).max(initial=0.0)), np.finfo(float).tiny)
            for o in range(N):
                diff = np.abs(B[i, :, (i + o) % N, :] - first[:, o, :][None]).max(axis=(1, 2))
                bad = np.flatnonzero(diff > CIRCULANT_RTOL * scale)
                if bad.size:
                    row = int(bad[0])
                    raise NotCirculantError(
                        f"matrix {name} is not block-circulant for N = {N} agents: block "
                        f"({row}, {(row + o) % N}) differs from block (0, {o}) by "
                        f"{diff[row]:.3g}; heterogeneous agents stay on the dense route: "
                        "pg.design(plant, pattern)"
                    )
            blocks = {o if o <= N // 2 else o - N: first[:, o, :] for o in range(N)}
            kept = {o: blk for o, blk in blocks.items() if np.any(blk)}
            kw[name] = kept or {0: first[:, 0, :]}
        return cls(N, **kw)

    def __reduce__(self):
        # the blocks are read-only views (MappingProxyType), which pickle cannot copy
        blocks = [None if getattr(self, k) is None else dict(getattr(self, k)) for k in _NAMES]
        return (type(self), (self.N, *blocks))

    def __repr__(self) -> str:
        s = self._sizes
        offs = sorted({o for k in _NAMES if getattr(self, k) is not None for o in getattr(self, k)})
        return (
            f"CirculantPlant(N={self.N}, agent: m={s['m']}, n_w={s['nw']}, n_u={s['nu']}, "
            f"n_z={s['nz']}, n_y={s['ny']}, n_p={s['np']}; offsets {offs})"
        )


def _agent_sizes(data) -> dict[str, int]:
    """The agent sizes implied by the blocks; every block checked against them."""
    sizes: dict[str, int] = {}
    for name in _NAMES:  # A first: m; then B1 → n_w, B2 → n_u, C1 → n_z, C2 → n_y, Cp → n_p
        blocks = data[name]
        if blocks is None:
            continue
        rows, cols = _SHAPES[name]
        for o, blk in blocks.items():
            for sym, got, what in ((rows, blk.shape[0], "rows"), (cols, blk.shape[1], "columns")):
                want = sizes.setdefault(sym, got)
                if got != want:
                    raise DimensionError(
                        f"matrix {name}: the block at offset {o} has {got} {what}, expected "
                        f"{want} ({_MEANING[sym]}); every block of {name} is "
                        f"{_MEANING[rows].split(' =')[0]} × {_MEANING[cols].split(' =')[0]}"
                    )
    sizes.setdefault("np", 0)
    return sizes


_MEANING = {
    "m": "m = states per agent",
    "nw": "n_w = disturbances per agent",
    "nu": "n_u = inputs per agent",
    "nz": "n_z = performance outputs per agent",
    "ny": "n_y = measurements per agent",
    "np": "n_p = pattern outputs per agent",
}


def travelling_wave(
    N: int, omega: float, wave_number: int = 1, *, amplitude: float = 1.0
) -> TargetPattern:
    """The travelling wave ``p_i(t) → α a sin(ωt − 2π·k·i/N + τ)`` of one output per agent.

    Agent i lags agent i − 1 by the phase 2πk/N (k = ``wave_number``): the wave travels
    towards increasing i for k > 0. In the convention of :func:`patterngen.oscillation`
    (``Π_i = [a cos b_i, a sin b_i]`` for ``a sin(ωt + b_i)``), with ``b_i = −2πki/N``:

        Λ = [[0, ω], [−ω, 0]],   Π_i = a [cos(2πki/N), −sin(2πki/N)].

    The size α and the phase τ of the wave are free (chosen by the controller, ρ_o), as for
    every pattern. Π has N rows, so it fits a plant with one pattern output per agent —
    the dense plant :meth:`CirculantPlant.dense` as well as the ring itself. Π lives on the
    spatial frequencies ±k alone (k mod N, and N − k).

    Parameters
    ----------
    N : int
        Number of agents.
    omega : float
        Temporal frequency ω > 0 [rad/s].
    wave_number : int
        Spatial wave number k (any integer; k and k + N are the same wave; k = 0 is
        synchronous motion, k = N/2 alternating).
    amplitude : float
        The relative amplitude a (the actual amplitude α·a is free).

    Examples
    --------
    >>> wave = travelling_wave(4, 2.0, wave_number=1)
    >>> (wave.Pi.round(12) + 0.0).tolist()  # agent i: sin(2t − πi/2 + τ)
    [[1.0, 0.0], [0.0, -1.0], [-1.0, 0.0], [0.0, 1.0]]
    """
    if isinstance(N, bool) or not isinstance(N, numbers.Integral) or N < 1:
        raise DimensionError(f"N (the number of agents) should be an integer ≥ 1, got {N!r}")
    if isinstance(wave_number, bool) or not isinstance(wave_number, numbers.Integral):
        raise DimensionError(f"wave_number should be an integer, got {wave_number!r}")
    omega = float(omega)
    if not (math.isfinite(omega) and omega > 0):
        raise DimensionError(f"omega should be a finite frequency > 0, got {omega!r}")
    amplitude = float(amplitude)
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise DimensionError(f"amplitude should be finite and > 0, got {amplitude!r}")
    i = np.arange(int(N))
    phases = -2 * np.pi * np.mod(int(wave_number) * i, int(N)) / int(N)
    return oscillation(omega, np.full(int(N), amplitude), phases)
