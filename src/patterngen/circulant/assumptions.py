"""Assumptions 2 and 3 at every spatial frequency: batched Hautus (PBH) tests on the symbols.

The dense plant is unitarily similar to blockdiag over k of the symbols, so (A, B2) is
stabilizable iff (Â(k), B̂2(k)) is at every k, and likewise for every pair of Assumptions
2(ii), 3(i) and 3(ii). Each test is a PBH test, batched with numpy: for every eigenvalue λ
of Â(k) that is not stable (Re λ ≥ −``STABLE_MARGIN``·max(1, ‖Â(k)‖₁), the margin of
:class:`patterngen.linalg.UnstableSubspaces`), the smallest singular value of
``[Â(k) − λI, B̂(k)]`` relative to ``‖[Â(k) B̂(k)]‖`` decides (``PBH_RTOL``: a computed
eigenvalue of a defective symbol is off by ~√eps, so the threshold is above that).

As in the dense route (:func:`patterngen.design.theorem2.pipeline.riccati_pair_or_named_cause`), a
design does not run these tests up front: a verified stabilizing Riccati solution at a
frequency certifies 3(ii)/2(ii) there. They run on the frequencies whose Riccati equation
failed, to name the cause; :func:`ring_assumptions` runs them on every frequency.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DetectabilityError, StabilizabilityError
from .symbols import RingSymbols

__all__ = ["PBH_RTOL", "STABLE_MARGIN", "FrequencyCheck", "ring_assumptions", "uncontrollable"]

#: Relative smallest singular value of [Â − λI, B̂] below which a mode is uncontrollable.
PBH_RTOL = 1e-7
#: A mode with Re λ ≥ −STABLE_MARGIN·max(1, ‖Â(k)‖₁) is not stable (as UnstableSubspaces).
STABLE_MARGIN = 1e-6


def _h(M):
    return np.conj(np.swapaxes(M, -1, -2))


def uncontrollable(A: np.ndarray, B: np.ndarray) -> list[tuple[int, complex]]:
    """``(index, λ)`` of every not-stable uncontrollable mode of the batch (A[j], B[j])."""
    K, m, _ = A.shape
    if K == 0:
        return []
    lam = np.linalg.eigvals(A)  # (K, m)
    norm1 = np.abs(A).sum(axis=1).max(axis=1)
    unstable = lam.real >= -STABLE_MARGIN * np.maximum(1.0, norm1)[:, None]
    j, i = np.nonzero(unstable)
    if j.size == 0:
        return []
    M = np.concatenate([A[j] - lam[j, i][:, None, None] * np.eye(m), B[j]], axis=2)
    smin = np.linalg.svd(M, compute_uv=False)[:, -1]
    scale = np.maximum(np.linalg.norm(np.concatenate([A[j], B[j]], axis=2), axis=(1, 2)), 1e-300)
    bad = np.flatnonzero(smin <= PBH_RTOL * scale)
    return [(int(j[b]), complex(lam[j[b], i[b]])) for b in bad]


@dataclass(frozen=True)
class FrequencyCheck:
    """One assumption at every spatial frequency.

    Attributes
    ----------
    label : str
        The paper's label, ``"2(ii)"``, ``"3(i)"``, ``"3(ii)"``.
    statement : str
        E.g. ``"(A, B2) stabilizable"``.
    holds : bool
    failures : tuple of (int, complex)
        ``(frequency, mode)`` of each offending mode (frequencies 0 … ⌊N/2⌋; N − k is
        the conjugate of k, with the conjugate mode).
    detail : str
        The error message when it fails, else empty.
    matrix : str
        The pair, e.g. ``"(A, B2)"``.
    """

    label: str
    statement: str
    holds: bool
    failures: tuple[tuple[int, complex], ...]
    detail: str
    matrix: str

    def error(self):
        """The :class:`StabilizabilityError` / :class:`DetectabilityError` of a failure."""
        k, mode = self.failures[0]
        cls = StabilizabilityError if "stabilizable" in self.statement else DetectabilityError
        err = cls(self.detail, assumption=self.label, matrix=self.matrix, mode=mode)
        err.frequency = k
        return err


def _check(label, pair, kind, sym: RingSymbols, A, B, idx) -> FrequencyCheck:
    """PBH on (A[idx], B[idx]); ``kind`` "stabilizable" or "detectable" (B = Cᴴ, A = Aᴴ)."""
    bad = [(int(sym.k[idx[j]]), lam) for j, lam in uncontrollable(A[idx], B[idx])]
    if kind == "detectable":
        bad = [(k, complex(np.conj(lam))) for k, lam in bad]
    detail = ""
    if bad:
        k, lam = bad[0]
        conj = "" if (2 * k) % sym.N == 0 else f" (and at its conjugate {sym.N - k})"
        word = "uncontrollable" if kind == "stabilizable" else "unobservable"
        more = f"; {len(bad) - 1} more mode(s) fail" if len(bad) > 1 else ""
        detail = (
            f"Assumption {label} fails: {pair} is not {kind} at spatial frequency {k}{conj}: "
            f"{word} mode λ = {lam:.6g} of the symbol Â({k}) is not stable{more}"
        )
    return FrequencyCheck(label, f"{pair} {kind}", not bad, tuple(bad), detail, pair)


def ring_assumptions(sym: RingSymbols, idx=None, *, only=("2(ii)", "3(i)", "3(ii)")):
    """The per-frequency checks of Assumptions 2(ii), 3(i), 3(ii) on the representatives
    ``idx`` (default all); returns a tuple of :class:`FrequencyCheck`.

    3(i) is checked on the pairs the Riccati equations see (normalized signals, cross
    terms removed), as :meth:`patterngen.GeneralizedPlant.assumptions` does for a regular
    plant: ``(Â − Ŝ_f Ĉ2', B̂1(I − D̂2'ᴴD̂2'))`` stabilizable and
    ``((I − D̂1'D̂1'ᴴ)Ĉ1, Â − B̂2'Ŝ_cᴴ)`` detectable.
    """
    idx = np.arange(len(sym.k)) if idx is None else np.asarray(idx, dtype=int)
    A = sym.A
    out = []
    if "3(ii)" in only:
        out.append(_check("3(ii)", "(A, B2)", "stabilizable", sym, A, sym.B2n, idx))
        out.append(_check("3(ii)", "(C2, A)", "detectable", sym, _h(A), _h(sym.C2n), idx))
    elif "2(ii)" in only:
        out.append(_check("2(ii)", "(C2, A)", "detectable", sym, _h(A), _h(sym.C2n), idx))
    if "3(i)" in only:
        nw, nz = sym.B1.shape[2], sym.C1.shape[1]
        Af = A - sym.S_f @ sym.C2n
        Bf = sym.B1 @ (np.eye(nw) - _h(sym.D2n) @ sym.D2n)
        pair_f = "(A − B1D2ᵀR_y⁻¹C2, B1(I − D2ᵀR_y⁻¹D2))"
        out.append(_check("3(i)", pair_f, "stabilizable", sym, Af, Bf, idx))
        Ac = A - sym.B2n @ _h(sym.S_c)
        Cc = (np.eye(nz) - sym.D1n @ _h(sym.D1n)) @ sym.C1
        pair_c = "((I − D1R_u⁻¹D1ᵀ)C1, A − B2R_u⁻¹D1ᵀC1)"
        out.append(_check("3(i)", pair_c, "detectable", sym, _h(Ac), _h(Cc), idx))
    return tuple(out)
