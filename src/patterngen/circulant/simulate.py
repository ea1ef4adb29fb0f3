"""The ring's closed loop simulated through the block DFT, exactly, at any N.

With the controller (48) in block-circulant form the closed loop is block-diagonal in the
frequency basis (:mod:`.evaluate`): every frequency k outside the pattern's support S is an
independent LQG loop of (x̂_k, x̂̂_k) (2m complex states; k and N − k conjugate), and the
frequencies of S form one real loop with the r generator states, which holds the pattern.
Each is propagated exactly between impulses by its own matrix exponential (batched over
the frequencies, one per distinct time step); an impulse ``w_o δ(t − t_k)`` adds
``[B1; −𝓕D2; −ṼD2] w_o`` frequency by frequency (its transform ŵ). The agents' outputs
``p = Cp x + Dp u`` come back by one inverse FFT per sample. Work O(N m²) per sample, memory
O(N) plus the stored samples.

After each impulse the loop converges to the steady state (11) ``p → Π e^{Λ(t − t_k)} ρ_o``
with ``ρ_o = ξ + Y(x − x̂)`` at t_k⁺ (Theorem 2; Y lives on S): the wave re-phases. The
result is the same as :func:`patterngen.simulate_linear` of the dense plant and dense
controller (``tests/test_circulant_simulate.py`` compares them), which needs O(n²) memory
and an n × n matrix exponential.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .._inputs import GRID_RTOL, impulse_list, time_grid
from ..errors import NonFiniteError
from . import dft
from .evaluate import realify, realify_columns, realify_rows
from .result import CirculantDesignResult

__all__ = ["RingSimulation", "agent_impulse", "expm_batch", "simulate_ring"]


@dataclass(frozen=True, eq=False)
class RingSimulation:
    """A sampled trajectory of the ring's closed loop.

    Attributes
    ----------
    t : (T,) ndarray
        Sample times (right-continuous at impulses).
    p : (T, N·n_p) ndarray
        Pattern outputs of every agent.
    xi : (T, r) ndarray
        The generator state ξ.
    targets : tuple of (float, ndarray)
        ``(t_k, ρ_o)`` of each segment (start, then every impulse time): the steady state
        (11) ``p → Π e^{Λ(t − t_k)} ρ_o``.
    impulses : tuple of (float, ndarray)
        The impulses applied.
    x, x_K, u : ndarray or None
        With ``states=True``: plant state (T, n), controller state col(x̂, ξ) (T, n + r)
        and input (T, n_u), agent-major as :func:`patterngen.simulate_linear`.
    """

    t: np.ndarray
    p: np.ndarray
    xi: np.ndarray
    targets: tuple[tuple[float, np.ndarray], ...]
    impulses: tuple[tuple[float, np.ndarray], ...]
    Lam: np.ndarray
    Pi: np.ndarray
    x: np.ndarray | None = None
    x_K: np.ndarray | None = None
    u: np.ndarray | None = None

    def target_p(self, segment: int = -1) -> tuple[np.ndarray, np.ndarray]:
        """``(t, p_target)`` of the steady state (11) of a segment on the samples t ≥ t_k."""
        tk, rho = self.targets[segment]
        dt = self.t[1] - self.t[0]
        ts = self.t[self.t >= tk - GRID_RTOL * dt]
        xi = np.empty((ts.size, rho.size))
        if ts.size:
            step = sla.expm(self.Lam * dt)
            xi[0] = sla.expm(self.Lam * (ts[0] - tk)) @ rho
            for j in range(1, ts.size):
                xi[j] = step @ xi[j - 1]  # ξ_o(t) = e^{Λ(t − t_k)} ρ_o (11)
        return ts, xi @ self.Pi.T


def agent_impulse(plant, agent: int, w_agent) -> np.ndarray:
    """The dense impulse vector w_o (N·n_w) of a push ``w_agent`` on one agent."""
    nw = plant.agent_sizes["n_w"]
    w = np.zeros((plant.N, nw))
    w[int(agent) % plant.N] = np.asarray(w_agent, dtype=float).reshape(nw)
    return w.ravel()


#: Padé-13 coefficients and its scaling threshold θ₁₃ (Higham, SIAM J. Matrix Anal. Appl.
#: 26(4), 2005, doi:10.1137/04061101X), as in scipy.linalg.expm.
_PADE13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
           129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
           40840800.0, 960960.0, 16380.0, 182.0, 1.0)  # fmt: skip
_THETA13 = 5.371920351148152


def expm_batch(A: np.ndarray) -> np.ndarray:
    """``e^{A_j}`` for a stack of small matrices: scaling and squaring with the Padé-13
    approximant (Higham 2005), each matrix scaled by its own power of 2, all batched.

    scipy's ``expm`` takes stacks too but loops over them one by one; this is the same
    algorithm in numpy over the whole stack (tests compare it with scipy).
    """
    n = A.shape[-1]
    norm = np.abs(A).sum(axis=-2).max(axis=-1)  # ‖A‖₁
    s = np.maximum(0, np.ceil(np.log2(np.maximum(norm, 1e-300) / _THETA13))).astype(int)
    A = A / (2.0**s)[:, None, None]
    b = _PADE13
    eye = np.eye(n)
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4 + b[3] * A2
             + b[1] * eye)  # fmt: skip
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * eye
    E = np.linalg.solve(V - U, V + U)
    for j in range(int(s.max(initial=0))):
        sq = s > j
        E[sq] = E[sq] @ E[sq]
    return E


class _Loops:
    """The closed loop, split: batched LQG loops off S and the real pattern loop on S."""

    def __init__(self, res: CirculantDesignResult):
        sym, g, Lam = res.symbols, res.gains, res.pattern.Lam
        self.res, self.S = res, g.support
        self.off = np.setdiff1d(np.arange(len(sym.k)), self.S)
        d = sym.at(self.off)
        K, F = g.K[self.off], g.F[self.off]
        self.m = sym.A.shape[1]
        self.A_loop = np.block(
            [[d["A"], d["B2"] @ K], [-F @ d["C2"], d["A"] + d["B2"] @ K + F @ d["C2"]]]
        )
        self.B_loop = np.concatenate([d["B1"], -F @ d["D2"]], axis=1)
        s, w = sym.at(self.S), sym.weight[self.S]
        self.w = w
        R = lambda M: realify(M, w)  # noqa: E731
        Ks, Fs, Nh, Vt = g.K[self.S], g.F[self.S], g.N_hat, g.Vtilde_hat
        A_R, B2_R, C2_R = R(s["A"]), R(s["B2"]), R(s["C2"])
        K_R, F_R, N_R = R(Ks), R(Fs), realify_columns(Nh, w)
        Vt_R = realify_rows(Vt, w)
        Ak11 = R(s["A"] + s["B2"] @ Ks + Fs @ s["C2"])
        self.A_S = np.block([
            [A_R, B2_R @ K_R, B2_R @ N_R],
            [-F_R @ C2_R, Ak11, B2_R @ N_R],
            [-Vt_R @ C2_R, realify_rows(Vt @ s["C2"], w), Lam],
        ])  # fmt: skip
        D2_R = R(s["D2"])
        self.B_S = np.vstack([R(s["B1"]), -F_R @ D2_R, -Vt_R @ D2_R])
        self.K_R, self.N_R = K_R, N_R
        self.Y_R = realify_rows(res.hats["Y"], w)
        self.nS = A_R.shape[0]
        self._cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def phi(self, tau: float):
        key = round(tau, 14)
        if key not in self._cache:
            self._cache[key] = (expm_batch(self.A_loop * tau), sla.expm(self.A_S * tau))
        return self._cache[key]

    def split_w(self, w):
        """ŵ off S (batched) and the real w on S."""
        res = self.res
        nw = res.plant.agent_sizes["n_w"]
        wh = dft.forward(w.reshape(res.plant.N, nw, 1))  # (K, n_w, 1)
        return wh[self.off, :, 0], realify_columns(wh[self.S], self.w)[:, 0]

    def complexify(self, v, width):
        """Real S-coordinates (stacked per representative) back to the frequency values."""
        out, i = [], 0
        for w in self.w:
            if w == 1:
                out.append(v[..., i : i + width].astype(complex))
                i += width
            else:
                a, b = v[..., i : i + width], v[..., i + width : i + 2 * width]
                out.append((a - 1j * b) / np.sqrt(2))
                i += 2 * width
        return np.stack(out, axis=-2)  # (..., L, width)


def simulate_ring(
    result: CirculantDesignResult, t, *, impulses=(), rho0=None, states: bool = False
):
    """Simulate the ring's closed loop (plant and the designed (48)) through the transform.

    Parameters
    ----------
    result : CirculantDesignResult
    t : (T,) array_like
        Uniform, increasing sample times.
    impulses : sequence of (t_k, w_o)
        ``w(t) = Σ w_o δ(t − t_k)`` with w_o of length N·n_w (agent-major; a push on one
        agent: :func:`agent_impulse`).
    rho0 : (r,) array_like, optional
        Start on the steady state (11) with ρ_o = rho0: ``x(0) = x̂(0) = X rho0``,
        ``ξ(0) = rho0`` (the loop then stays on ``X e^{Λt} rho0`` until an impulse);
        default: zero initial state.
    states : bool
        Also return x, col(x̂, ξ) and u (T × n each: moderate N).

    Returns
    -------
    RingSimulation

    Examples
    --------
    >>> import numpy as np, patterngen as pg
    >>> from patterngen.circulant import mass_spring_ring
    >>> ring = mass_spring_ring(50)
    >>> res = pg.design(ring, pg.travelling_wave(50, 1.0))
    >>> sim = simulate_ring(res, np.linspace(0, 40, 401),
    ...                     impulses=[(0.0, agent_impulse(ring, 0, [1.0, 0.0]))])
    >>> ts, target = sim.target_p()
    >>> bool(np.abs(sim.p[-1] - target[-1]).max() < 1e-3 * np.abs(target).max())
    True
    """
    plant = result.plant
    t, dt = time_grid(t)
    imps = impulse_list(
        impulses, plant.n_w, t, "N agents × disturbances per agent; agent_impulse builds one"
    )
    L = _Loops(result)
    sizes = plant.agent_sizes
    m, np_, r = sizes["n"], sizes["n_p"], result.pattern.r
    sym = result.symbols
    Z = np.zeros((L.off.size, 2 * m), dtype=complex)
    s = np.zeros(L.A_S.shape[0])
    if rho0 is not None:  # x_cl(0) = col(X, X, I) ρ0, which lives on S
        rho0 = np.asarray(rho0, dtype=float).reshape(result.pattern.r)
        if not np.all(np.isfinite(rho0)):
            raise NonFiniteError("rho0 has a non-finite entry")
        XR = realify_columns(result.hats["X"], L.w) @ rho0
        s = np.concatenate([XR, XR, rho0])
    T = t.size
    P = np.empty((T, plant.N * np_))
    XI = np.empty((T, r))
    keep = {"x": [], "xh": [], "u": []} if states else None
    targets = []
    Kh = result.gains.K

    def record(i):
        xs = L.complexify(s[: L.nS], m)  # (L, m) x̂ on S
        xhs = L.complexify(s[L.nS : 2 * L.nS], m)
        us = L.complexify(L.K_R @ s[L.nS : 2 * L.nS] + L.N_R @ s[2 * L.nS :], sizes["n_u"])
        xk = np.zeros((len(sym.k), m), dtype=complex)
        xk[L.off], xk[L.S] = Z[:, :m], xs
        xhk = np.zeros_like(xk)
        xhk[L.off], xhk[L.S] = Z[:, m:], xhs
        uk = np.einsum("kum,km->ku", Kh, xhk)
        uk[L.S] = us
        pk = np.einsum("kpm,km->kp", sym.Cp, xk) + np.einsum("kpu,ku->kp", sym.Dp, uk)
        P[i] = dft.inverse(pk, plant.N).ravel()
        XI[i] = s[2 * L.nS :]
        if keep is not None:
            keep["x"].append(dft.inverse(xk, plant.N).ravel())
            keep["xh"].append(dft.inverse(xhk, plant.N).ravel())
            keep["u"].append(dft.inverse(uk, plant.N).ravel())

    def jump(w):
        nonlocal Z, s
        w_off, w_S = L.split_w(w)
        Z = Z + np.einsum("kab,kb->ka", L.B_loop, w_off)
        s = s + L.B_S @ w_S

    def advance(tau):
        nonlocal Z, s
        Phi, Phi_S = L.phi(tau)
        Z = np.einsum("kab,kb->ka", Phi, Z)
        s = Phi_S @ s

    def rho():  # ρ_o = ξ + Y(x − x̂) at t_k⁺ (Theorem 2)
        return s[2 * L.nS :] + L.Y_R @ (s[: L.nS] - s[L.nS : 2 * L.nS])

    snap, k = GRID_RTOL * dt, 0
    while k < len(imps) and imps[k][0] <= t[0] + snap:
        jump(imps[k][1])
        k += 1
    targets.append((float(t[0]), rho()))
    record(0)
    for i in range(1, T):
        tau = t[i - 1]
        while k < len(imps) and imps[k][0] <= t[i] + snap:
            tk = t[i] if imps[k][0] >= t[i] - snap else imps[k][0]
            if tk > tau:
                advance(tk - tau)
                tau = tk
            jump(imps[k][1])
            k += 1
            if targets[-1][0] == tk:
                targets[-1] = (float(tk), rho())
            else:
                targets.append((float(tk), rho()))
        if tau < t[i]:
            advance(t[i] - tau)
        record(i)
    extra = {}
    if keep is not None:
        xh = np.array(keep["xh"])
        extra = {"x": np.array(keep["x"]), "x_K": np.hstack([xh, XI]), "u": np.array(keep["u"])}
    return RingSimulation(
        t=t, p=P, xi=XI, targets=tuple(targets), impulses=imps, Lam=result.pattern.Lam,
        Pi=result.pattern.Pi, **extra,
    )  # fmt: skip
