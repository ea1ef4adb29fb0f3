"""The discrete counterpart of the Andronov–Hopf generator (54), for the sampled controller (48d).

Section V-D of Ludeke & Iwasaki (IEEE TAC, doi:10.1109/TAC.2023.3326866) replaces the
oscillation block ``Λ₁ = [[0, ω], [−ω, 0]]`` of the generator ``ξ̇ = Λξ + Ṽ(C2x̂ − y)`` by
``O₁(ξ) = Λ₁ + σI``, ``σ = μ(a² − ‖ξ₁‖²)`` (54), whose limit cycle has radius a. In the
sampled controller (48d) the block is ``Λ_d = e^{Λ₁T}``, a rotation by ωT, and the
generator row is ``ξ⁺ = Λ_d ξ + Ṽ(C2x̂ − y)``. **The discrete block** used here is

    ξ_b⁺ = (1 + T μ (a² − ‖ξ_b‖²)) Λ_d,b ξ_b + [Ṽ(C2x̂ − y)]_b,

i.e. the linear step plus the correction ``g Λ_d,b ξ_b`` with ``g = h(a² − ‖ξ_b‖²)``,
``h = μT``, computed from the state before the step.

**Why this block.** σI commutes with Λ₁, so the flow of (54) over one period is the exact
rotation e^{Λ₁T} = Λ_d times the radial flow of ``ρ̇ = μρ(a² − ρ²)``; one explicit Euler
step of the radial flow gives ``ρ(t + T) = ρ(1 + Tμ(a² − ρ²)) + O(T²)``. The discrete block
is therefore the exact rotation (the pattern's frequency, unchanged) times an Euler step
of the amplitude. It reduces to ``Λ_d`` for μ = 0, and on the circle ‖ξ_b‖ = a it *is*
``Λ_d``: the limit cycle is exactly the linear pattern (48d) converges to, x → Xξ,
u → Uξ, p → Πξ, of amplitude a in ξ_b (p's amplitudes are a times Π's).

**Stability condition.** Since Λ_d,b is orthogonal, ‖ξ_b⁺‖ = f(‖ξ_b‖) for the
autonomous block, ``f(ρ) = ρ(1 + h(a² − ρ²))``. Its fixed points are 0, with
``f'(0) = 1 + ha² > 1`` (unstable: any disturbance starts the oscillation), and a, with
``f'(a) = 1 − 2ha²``: stable if and only if ``0 < 2ha² < 2``, that is **0 < μ T a² < 1**
(monotone convergence for μTa² ≤ 1/2, alternating above). In ``s = ρ √(h/(1 + ha²))`` the
map is the cubic ``s ↦ c s (1 − s²)`` with ``c = 1 + ha² ∈ (1, 2)``, which maps (0, 1)
into itself (its maximum is ``2c/√27 < 1``) and, like the logistic map below its first
period doubling, attracts all of (0, 1) to its fixed point: every radius
``0 < ρ < √(a² + 1/h)`` converges to a (checked numerically in the tests). Beyond
``√(a² + 1/h)`` the factor 1 + g is negative; beyond ``√(a² + 2/h)`` the radius diverges,
so h = μT must be small enough for the radii the loop reaches. Parameters outside
``0 < μTa² < 1`` are refused.

**The other blocks of Λ** (constants, λ = −1, Jordan/rate blocks, further oscillations
when only some are given parameters — here every rotation block gets one) are kept
linear: the rate block of (54) has no discrete counterpart here. A 2 × 2 block with
complex eigenvalues that is not a rotation (ΛᵀΛ ≠ I) is refused: ‖ξ_b‖ is not constant
on its pattern, so amplitude regulation in that norm would distort the pattern (give Λ in
rotation form; a named ``oscillation`` pattern sampled by ``dt`` is one). A pattern with
no rotation block is refused.

In closed loop the innovation ``Ṽ(C2x̂ − y)`` vanishes on the limit cycle; the loop's
convergence to it is local and is shown numerically (:func:`simulate_hopf_discrete`, the
tests, and the C step, which computes the same correction in the same order).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..._arrays import frozen
from ...errors import ExportError
from .linear import Realization, closed_loop_run, realization

__all__ = ["DiscreteHopf", "HopfSimulation", "discrete_hopf", "simulate_hopf_discrete"]

#: A 2 × 2 block L of Λ is a rotation when ‖LᵀL − I‖ ≤ ROTATION_TOL (and its angle is
#: not 0 or π: complex eigenvalues); entries below STRUCTURE_TOL·‖Λ‖ separate blocks.
ROTATION_TOL = 1e-9
STRUCTURE_TOL = 1e-14


@dataclass(frozen=True)
class DiscreteHopf:
    """The discrete Andronov–Hopf blocks of an exported controller (module docstring).

    Attributes
    ----------
    xi : tuple of int
        Index in the controller state ``x_K`` of each block's first entry.
    amplitude, mu : tuple of float
        a and μ of each block.
    dt : float
        The sampling period T.
    h, a2 : tuple of float
        ``μT`` and ``a²`` of each block, exactly as the C code holds them.
    angle : tuple of float
        The rotation of each block per sample [rad] (ω = angle / T).
    """

    xi: tuple[int, ...]
    amplitude: tuple[float, ...]
    mu: tuple[float, ...]
    dt: float
    h: tuple[float, ...]
    a2: tuple[float, ...]
    angle: tuple[float, ...]

    def apply(self, xn: np.ndarray, x: np.ndarray, A: np.ndarray) -> None:
        """Add ``g Λ_b ξ_b`` to the linear update ``xn`` (in place, in xn's dtype, in the C
        code's order); ``x`` is the state before the step, ``A`` the controller's A."""
        real = xn.dtype.type
        for k, h, a2 in zip(self.xi, self.h, self.a2, strict=True):
            x0, x1 = x[k], x[k + 1]
            r2 = x0 * x0 + x1 * x1
            g = real(h) * (real(a2) - r2)  # g = μT(a² − ‖ξ_b‖²)
            xn[k] += g * (A[k, k] * x0 + A[k, k + 1] * x1)  # ξ_b⁺ ∋ g Λ_d,b ξ_b
            xn[k + 1] += g * (A[k + 1, k] * x0 + A[k + 1, k + 1] * x1)

    def settling_steps(self, decay: float) -> int:
        """Samples for a radius to grow from ``decay·a`` to a and settle to ``decay``."""
        steps = 0
        for h, a2 in zip(self.h, self.a2, strict=True):
            q = abs(1.0 - 2.0 * h * a2)  # f'(a)
            settle = 1 if q == 0 else math.ceil(math.log(decay) / math.log(q))
            steps = max(steps, settle + math.ceil(math.log(1 / decay) / math.log1p(h * a2)))
        return steps


def _blocks(Lam: np.ndarray) -> list[tuple[int, int]]:
    """The finest contiguous block-diagonal partition of Λ, as (start, stop) pairs."""
    r = Lam.shape[0]
    small = np.abs(Lam) <= STRUCTURE_TOL * max(1.0, float(np.linalg.norm(Lam)))
    cuts = [0] + [k for k in range(1, r) if small[:k, k:].all() and small[k:, :k].all()] + [r]
    return list(itertools.pairwise(cuts))


def _per_block(value, count: int, name: str) -> tuple[float, ...]:
    vals = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    if vals.size == 1:
        vals = np.repeat(vals, count)
    if vals.size != count:
        raise ExportError(
            f"{name} should be one number or one per oscillation block ({count}), got {vals.size}"
        )
    if not np.all(np.isfinite(vals)) or np.any(vals <= 0):
        raise ExportError(f"{name} should be positive and finite, got {vals.tolist()}")
    return tuple(float(v) for v in vals)


def discrete_hopf(obj, amplitude, mu) -> DiscreteHopf:
    """The discrete Hopf blocks for a discrete Theorem 2 design (module docstring).

    Parameters
    ----------
    obj : DesignResult
        A discrete Theorem 2 design whose Λ has at least one 2 × 2 rotation block.
    amplitude, mu : float or sequence of float
        a > 0 and μ > 0, one value for every rotation block or one per block.

    Raises
    ------
    ExportError
        No design (a plain StateSpace), no rotation block, a non-rotation oscillation
        block, or parameters outside ``0 < μ T a² < 1``.

    Examples
    --------
    >>> import patterngen as pg
    >>> plant = pg.examples.double_integrator()[0]
    >>> pd, pat = pg.c2d(plant, pg.oscillation(1.0, [1.0], [0.0]), 0.1)
    >>> hopf = discrete_hopf(pg.design(pd, pat), amplitude=0.5, mu=2.0)
    >>> hopf.xi, round(hopf.h[0] * hopf.a2[0], 12), round(hopf.angle[0], 12)
    ((2,), 0.05, 0.1)
    """
    real = obj if isinstance(obj, Realization) else realization(obj)
    res = real.result
    if res is None:
        raise ExportError(
            "the Hopf generator needs the design itself (its pattern Λ and where ξ sits in "
            "the controller state); a plain StateSpace has neither"
        )
    Lam, n = res.pattern.Lam, res.plant.n
    if np.linalg.norm(real.A[n:, n:] - Lam) > 1e-12 * max(1.0, float(np.linalg.norm(Lam))):
        raise ExportError("the controller's xi-block A[n:, n:] is not the pattern's Lam")
    starts, angles = [], []
    for i, j in _blocks(Lam):
        L = Lam[i:j, i:j]
        if j - i != 2:
            continue
        eig = np.linalg.eigvals(L)
        if abs(eig[0].imag) <= ROTATION_TOL:
            continue  # real eigenvalues: a constant, alternating or Jordan block, kept linear
        err = float(np.linalg.norm(L.T @ L - np.eye(2)))
        if err > ROTATION_TOL:
            raise ExportError(
                f"the oscillation block xi[{i}..{j - 1}] of Lam is not a rotation (|L'L - I| "
                f"= {err:.1e}), so |xi_b| is not constant on its pattern and cannot be "
                f"regulated; give Lam in rotation form (a named 'oscillation' pattern is)"
            )
        starts.append(n + i)
        angles.append(abs(math.atan2(L[0, 1] - L[1, 0], L[0, 0] + L[1, 1])))
    if not starts:
        eigs = ", ".join(f"{z:.6g}" for z in np.linalg.eigvals(Lam))
        raise ExportError(
            f"the Hopf generator needs an oscillation block in Lam (a 2 x 2 rotation); this "
            f"pattern has none (eigenvalues {eigs})"
        )
    a = _per_block(amplitude, len(starts), "amplitude")
    m = _per_block(mu, len(starts), "mu")
    T = real.dt
    h = tuple(mi * T for mi in m)
    a2 = tuple(ai * ai for ai in a)
    for hi, a2i, ai, mi in zip(h, a2, a, m, strict=True):
        if not 0.0 < hi * a2i < 1.0:
            raise ExportError(
                f"the discrete Hopf block needs 0 < mu*T*a^2 < 1 (the radius map "
                f"rho+ = rho(1 + mu*T*(a^2 - rho^2)) has the stable fixed point a only then); "
                f"got mu = {mi:g}, T = {T:g}, a = {ai:g}: mu*T*a^2 = {hi * a2i:.6g}"
            )
    return DiscreteHopf(tuple(starts), a, m, T, h, a2, tuple(angles))


@dataclass(frozen=True, eq=False)
class HopfSimulation:
    """A closed-loop run of the sampled plant with the Hopf controller (one row per sample).

    Attributes
    ----------
    t : (N,) ndarray
        Sample times k·T.
    x, x_K, y, u : ndarray
        Plant state, controller state ``col(x̂, ξ)``, measurement and input.
    radius : (N, blocks) ndarray
        ``‖ξ_b‖`` of each Hopf block.
    hopf : DiscreteHopf
    """

    t: np.ndarray
    x: np.ndarray
    x_K: np.ndarray
    y: np.ndarray
    u: np.ndarray
    radius: np.ndarray
    hopf: DiscreteHopf


def simulate_hopf_discrete(
    result, *, amplitude, mu, steps: int, w0=None, x0=None, controller_state0=None
) -> HopfSimulation:
    """The sampled plant in closed loop with (48d) and its discrete Hopf generator, in Python.

    The plant ``x⁺ = Ax + B1w + B2u``, ``y = C2x + D2w`` (``w(0) = w0``, then 0); the
    controller ``u_k = C x_k + D y_k``, ``x_{k+1} = A x_k + B y_k + E g Λ_b ξ_b`` — exactly
    what ``export_c(result, ..., generator="hopf")`` compiles to.

    Examples
    --------
    >>> import patterngen as pg
    >>> plant = pg.examples.double_integrator()[0]
    >>> pd, pat = pg.c2d(plant, pg.oscillation(1.0, [1.0], [0.0]), 0.1)
    >>> res = pg.design(pd, pat)
    >>> sim = simulate_hopf_discrete(res, amplitude=0.5, mu=2.0, steps=3000, w0=[1.0, 0.0])
    >>> bool(abs(sim.radius[-1, 0] - 0.5) < 1e-6)
    True
    """
    real = realization(result)
    hopf = discrete_hopf(real, amplitude, mu)
    run = closed_loop_run(
        result.plant, real, int(steps), w0=w0, x0=x0, controller_state0=controller_state0,
        hopf=hopf,
    )  # fmt: skip
    radius = np.column_stack([np.hypot(run.x_K[:, k], run.x_K[:, k + 1]) for k in hopf.xi])
    return HopfSimulation(
        t=frozen(np.arange(int(steps)) * real.dt),
        x=frozen(run.x),
        x_K=frozen(run.x_K),
        y=frozen(run.y),
        u=frozen(run.u),
        radius=frozen(radius),
        hopf=hopf,
    )
