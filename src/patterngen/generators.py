"""Nonlinear pattern generators, eq. (54) of Section V-D, and controllers that embed them.

The optimal controller (48) contains the linear pattern generator ``ξ̇ = Λξ + Ṽ(C2x̂ − y)``.
Section V-D replaces ``Λξ`` by ``O(ξ)ξ`` with a block-diagonal ``O`` whose blocks are

* the Andronov–Hopf oscillator ``O₁ = [[σ₁, ω], [−ω, σ₁]]``, ``σ₁ = μ₁(a_o² − ξ₁² − ξ₂²)``,
  whose limit cycle has radius ``a_o`` (:class:`HopfBlock`);
* the modified double integrator ``O₂ = [[0, 1], [0, σ₂]]``, ``σ₂ = μ₂(v_o − ξ₄)``, which
  drives the rate ``ξ₄`` to ``v_o`` when ``μ₂ v_o > 0`` (:class:`RateBlock`);
* any linear block ``Λ_i`` kept as it is (:class:`LinearBlock`).

With every σ set to zero each block is the corresponding block of Λ; :attr:`PatternGenerator.Lam`
is that matrix, and :func:`augment` checks it against the controller it modifies.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Section V-D, eq. (54).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg as sla

from ._arrays import as_matrix, frozen
from .analysis.closed_loop import controller_arrays
from .errors import DimensionError, GeneratorError, NonFiniteError

__all__ = [
    "GeneratorController",
    "HopfBlock",
    "LinearBlock",
    "PatternGenerator",
    "RateBlock",
    "augment",
]

#: Relative tolerance of the check that the controller's ξ-block equals the generator's Λ.
LAM_RTOL = 1e-9


def _real(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as e:
        raise GeneratorError(f"{name} should be a real number, got {value!r}") from e
    if not math.isfinite(v):
        raise NonFiniteError(f"{name} should be finite, got {v}")
    return v


@dataclass(frozen=True)
class HopfBlock:
    """The Andronov–Hopf block ``O₁ = [[σ, ω], [−ω, σ]]``, ``σ = μ(a_o² − ξ₁² − ξ₂²)`` (54).

    For ``μ > 0`` the block ``ξ̇ = O₁ξ`` has the orbitally stable limit cycle of radius
    ``a_o``, rotating clockwise in the (ξ₁, ξ₂) plane at ``ω`` like ``Λ₁ = [[0, ω], [−ω, 0]]``.

    Examples
    --------
    >>> HopfBlock(omega=2.0, mu=100.0, a_o=0.1).matrix(np.array([0.1, 0.0])).tolist()
    [[0.0, 2.0], [-2.0, 0.0]]
    """

    omega: float
    mu: float
    a_o: float

    def __post_init__(self) -> None:
        for name in ("omega", "mu", "a_o"):
            object.__setattr__(self, name, _real(getattr(self, name), f"HopfBlock {name}"))
        if self.a_o < 0:
            raise GeneratorError(f"HopfBlock a_o is an amplitude and should be ≥ 0, got {self.a_o}")

    size = 2

    @property
    def Lam(self) -> np.ndarray:
        """The linear block Λ₁ it replaces (σ = 0)."""
        return np.array([[0.0, self.omega], [-self.omega, 0.0]])

    def matrix(self, xi: np.ndarray) -> np.ndarray:
        """O₁(ξ) for this block's two entries of ξ."""
        sigma = self.mu * (self.a_o**2 - xi[0] ** 2 - xi[1] ** 2)  # σ₁ of (54)
        return np.array([[sigma, self.omega], [-self.omega, sigma]])  # O₁ of (54)


@dataclass(frozen=True)
class RateBlock:
    """The modified double integrator ``O₂ = [[0, 1], [0, σ]]``, ``σ = μ(v_o − ξ₂)`` (54).

    The block's second entry (ξ₄ in Section V) is a rate; for ``μ v_o > 0`` it converges
    to ``v_o`` and the first entry grows like ``v_o t + β``. With ``μ = 0`` it is the
    Jordan block Λ₂.

    Examples
    --------
    >>> RateBlock(mu=1.0, v_o=0.5).matrix(np.array([0.0, 0.2])).tolist()
    [[0.0, 1.0], [0.0, 0.3]]
    """

    mu: float
    v_o: float

    def __post_init__(self) -> None:
        for name in ("mu", "v_o"):
            object.__setattr__(self, name, _real(getattr(self, name), f"RateBlock {name}"))

    size = 2

    @property
    def Lam(self) -> np.ndarray:
        """The Jordan block Λ₂ it replaces (σ = 0)."""
        return np.array([[0.0, 1.0], [0.0, 0.0]])

    def matrix(self, xi: np.ndarray) -> np.ndarray:
        """O₂(ξ) for this block's two entries of ξ."""
        sigma = self.mu * (self.v_o - xi[1])  # σ₂ of (54)
        return np.array([[0.0, 1.0], [0.0, sigma]])  # O₂ of (54)


@dataclass(frozen=True, eq=False)
class LinearBlock:
    """A block of Λ kept linear: ``O_i(ξ) = Λ_i``.

    Examples
    --------
    >>> LinearBlock([[0.0]]).size
    1
    """

    Lam: np.ndarray

    def __post_init__(self) -> None:
        Lam = as_matrix(self.Lam, "LinearBlock Lam")
        if Lam.shape[0] != Lam.shape[1]:
            raise DimensionError(f"matrix LinearBlock Lam should be square, got shape {Lam.shape}")
        object.__setattr__(self, "Lam", Lam)

    @property
    def size(self) -> int:
        """Number of entries of ξ this block acts on."""
        return self.Lam.shape[0]

    def matrix(self, xi: np.ndarray) -> np.ndarray:
        """Λ_i, independent of ξ."""
        return self.Lam


@dataclass(frozen=True, eq=False)
class PatternGenerator:
    """The nonlinear pattern generator ``ξ̇ = O(ξ) ξ``, ``O = diag(O₁, O₂, …)`` of (54).

    Parameters
    ----------
    blocks : sequence of HopfBlock, RateBlock or LinearBlock
        In the order of the entries of ξ (and of the blocks of Λ).

    Examples
    --------
    The generator of Section V-D for ``(c_o, c_1, c_2) = (1, 1, 0)``:

    >>> gen = PatternGenerator([HopfBlock(2.0, 100.0, 0.132), RateBlock(0.0, 0.0)])
    >>> gen.r, gen.Lam.tolist()[1]
    (4, [-2.0, 0.0, 0.0, 0.0])
    >>> gen(np.array([0.132, 0.0, 5.0, 0.3])).round(6).tolist()  # on the limit cycle
    [0.0, -0.264, 0.3, 0.0]
    """

    blocks: tuple

    def __post_init__(self) -> None:
        blocks = tuple(self.blocks)
        if not blocks:
            raise GeneratorError("PatternGenerator blocks should hold at least one block")
        for k, b in enumerate(blocks):
            if not (hasattr(b, "matrix") and hasattr(b, "size") and hasattr(b, "Lam")):
                raise GeneratorError(
                    f"PatternGenerator blocks[{k}] is a {type(b).__name__}; expected a "
                    "HopfBlock, RateBlock or LinearBlock"
                )
        object.__setattr__(self, "blocks", blocks)

    @property
    def r(self) -> int:
        """Dimension of ξ."""
        return sum(b.size for b in self.blocks)

    @cached_property
    def Lam(self) -> np.ndarray:
        """The linear pattern dynamics Λ it replaces: O with every σ set to zero."""
        return frozen(sla.block_diag(*(b.Lam for b in self.blocks)))

    def O(self, xi) -> np.ndarray:  # noqa: E743 - the paper's symbol
        """The matrix O(ξ) of (54)."""
        xi = self._check(xi)
        out, k = [], 0
        for b in self.blocks:
            out.append(b.matrix(xi[k : k + b.size]))
            k += b.size
        return sla.block_diag(*out)

    def __call__(self, xi) -> np.ndarray:
        """The generator's vector field ``O(ξ) ξ``."""
        xi = self._check(xi)
        out, k = np.empty(self.r), 0
        for b in self.blocks:
            s = slice(k, k + b.size)
            out[s] = b.matrix(xi[s]) @ xi[s]
            k += b.size
        return out

    def _check(self, xi) -> np.ndarray:
        xi = np.asarray(xi, dtype=float).reshape(-1)
        if xi.size != self.r:
            raise DimensionError(f"ξ has {xi.size} entries, the generator expects r = {self.r}")
        return xi


@dataclass(frozen=True, eq=False)
class GeneratorController:
    """An LTI controller whose pattern generator ``Λξ`` is replaced by ``O(ξ)ξ`` (Section V-D).

    ``ẋ_K = A x_K + B y + E (O(ξ)ξ − Λξ)``, ``u = C x_K + D y``, where ``ξ = x_K[xi]``, E
    injects into the ξ rows and ``Λ = A[xi, xi]``. For (48) this is exactly
    ``ξ̇ = O(ξ)ξ + Ṽ(C2x̂ − y)`` with the rest of (48) unchanged. Build it with
    :func:`augment`.

    Attributes
    ----------
    A, B, C, D : ndarray
        The linear controller (from y to u) it modifies.
    generator : PatternGenerator
    xi : tuple of int
        Positions of ξ in the controller state.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    generator: PatternGenerator
    xi: tuple[int, ...]

    @property
    def nstates(self) -> int:
        """Number of controller states."""
        return self.A.shape[0]

    def correction(self, x_K) -> np.ndarray:
        """``E (O(ξ)ξ − Λξ)``: what the nonlinear generator adds to the linear ``ẋ_K``."""
        x_K = np.asarray(x_K, dtype=float)
        idx = list(self.xi)
        xi = x_K[idx]
        out = np.zeros_like(x_K)
        out[idx] = self.generator(xi) - self.generator.Lam @ xi
        return out

    def derivative(self, x_K, y) -> np.ndarray:
        """``ẋ_K`` for the controller state ``x_K`` and the measurement ``y``."""
        x_K = np.asarray(x_K, dtype=float)
        return self.A @ x_K + self.B @ np.asarray(y, dtype=float) + self.correction(x_K)

    def output(self, x_K, y) -> np.ndarray:
        """``u = C x_K + D y``."""
        return self.C @ np.asarray(x_K, dtype=float) + self.D @ np.asarray(y, dtype=float)


def augment(controller, generator: PatternGenerator, *, xi=None) -> GeneratorController:
    """Replace the linear pattern generator of ``controller`` by ``generator`` (54).

    Parameters
    ----------
    controller : control.StateSpace, dict or (A, B, C, D) tuple
        An LTI controller from y to u containing a pattern generator ``ξ̇ = Λξ + …``, e.g.
        ``DesignResult.controller`` of (48).
    generator : PatternGenerator
        Its ``Lam`` must equal the controller's ξ-block ``A[xi, xi]``.
    xi : sequence of int, optional
        Positions of ξ in the controller state. Default: the states labelled ``xi[j]`` of a
        ``StateSpace`` (as (48) names them), otherwise the last ``generator.r`` states.

    Returns
    -------
    GeneratorController

    Raises
    ------
    DimensionError
        If the controller's matrices do not fit together or ``xi`` has the wrong size.
    GeneratorError
        If ``generator.Lam`` differs from the controller's ξ-block.

    Examples
    --------
    >>> import patterngen as pg
    >>> from patterngen.examples import double_integrator
    >>> res = pg.design(*double_integrator())
    >>> ctrl = augment(res.controller, PatternGenerator([LinearBlock([[0.0]])]))
    >>> ctrl.xi, ctrl.correction(np.ones(3)).tolist()
    ((2,), [0.0, 0.0, 0.0])
    """
    if not isinstance(generator, PatternGenerator):
        raise GeneratorError(f"generator should be a PatternGenerator, got {type(generator)}")
    A, B, C, D = _lti(controller)
    nk, r = A.shape[0], generator.r
    if xi is None:
        labels = list(getattr(controller, "state_labels", []) or [])
        xi = [k for k, s in enumerate(labels) if str(s).startswith("xi[")]
        if not xi:
            xi = list(range(nk - r, nk))
    xi = tuple(int(k) for k in xi)
    if len(xi) != r or len(set(xi)) != r or any(not 0 <= k < nk for k in xi):
        raise DimensionError(
            f"xi should list {r} distinct positions among the controller's {nk} states, got {xi}"
        )
    block = A[np.ix_(xi, xi)]
    err = np.linalg.norm(block - generator.Lam)
    if err > LAM_RTOL * max(1.0, np.linalg.norm(generator.Lam)):
        raise GeneratorError(
            f"the generator's Λ (σ = 0) differs from the controller's ξ-block A[xi, xi] by "
            f"{err:.2e} (Frobenius); the blocks must follow the order of Λ"
        )
    return GeneratorController(frozen(A), frozen(B), frozen(C), frozen(D), generator, xi)


class _Sizes:
    """Sizes for :func:`controller_arrays` when no plant is at hand."""

    def __init__(self, n_y: int, n_u: int) -> None:
        self.n_y, self.n_u = n_y, n_u


def _lti(controller):
    if hasattr(controller, "A") and hasattr(controller, "dt"):
        B, C = np.atleast_2d(controller.B), np.atleast_2d(controller.C)
    elif isinstance(controller, dict) and "B" in controller and "C" in controller:
        B, C = np.atleast_2d(controller["B"]), np.atleast_2d(controller["C"])
    else:
        try:
            _, B, C, _ = controller
        except (TypeError, ValueError) as e:
            raise DimensionError(
                "controller should be a StateSpace, a dict or an (A, B, C, D) tuple"
            ) from e
        B, C = np.atleast_2d(B), np.atleast_2d(C)
    return controller_arrays(controller, _Sizes(B.shape[1], C.shape[0]))
