"""The time base: ``dt`` in python-control's meaning, and what it changes in the theory.

``dt = 0`` is continuous time; ``dt > 0`` is discrete time with sampling period ``dt``;
``dt = True`` is discrete time with an unspecified period. (python-control's ``dt = None``,
"either", is read as continuous, the library's default.) Two time bases agree when both
are continuous, or both discrete with equal periods (``True`` agrees with any period).

One object per time base, :class:`Continuous` or :class:`Sampled` (:func:`of` maps a
``dt`` to it), carries everything the algorithms need to know about it, so that the
design pipeline, the independent evaluator and the simulator are written once (the shape
of ControlSystemsBase.jl's ``Continuous()``/``Discrete(Ts)``): the Riccati equation of
(47) (CARE or DARE, :mod:`patterngen.linalg.riccati`), the Lyapunov equation, the
stability region, and the rules of the admissibility test (3) and the transient cost (5):

===================  ====================================  ==================================
                     continuous (``dt = 0``)               discrete (``dt > 0``)
===================  ====================================  ==================================
"slowness" of λ      ``Re λ``                              ``|λ|``
transient stable     ``Re λ < −tol``                       ``|λ| < 1 − tol``
Schur selection      ``Re λ > cut``                        ``|λ| > cut``
‖𝔉_s‖²₂              ``tr(C W Cᵀ)``, ``AW + WAᵀ + BBᵀ = 0``  ``tr(C W Cᵀ) + ‖D‖²_F``,
                     (∞ when D ≠ 0)                        ``W = AWAᵀ + BBᵀ``
===================  ====================================  ==================================

**The discrete convention.** With ``F = F_s + F_u``, F_u carrying the r pattern modes, the
split is made with F_u **strictly proper**, ``F_u(z) = Z (zI − Λ)⁻¹ W``, so that F_s
carries the whole direct term ``D = D1 D_K D2``. This is what the decoupling of Lemma 2
gives, ``ρ = ξ + Ŷ r``, ``ρ⁺ = Λρ + W w``, ``z = Zρ + z_s`` (its algebra does not depend on
the time base), and it is the only convention under which (X, U) = (0, 0) is the standard
discrete H2 problem: then Z = C1 X + D1 U = 0, so F_u = 0 and the cost is the full
``Σ_{k≥0} ‖f(k)‖²_F`` of the closed loop, direct term included. A proper F_u (e.g. the
impulse response ``Z Λ^k ρ_o`` from k = 0) would move ``Z Λ⁻¹ W`` out of the cost.
In the time domain: after an impulse ``w(0) = w_o`` from rest, ``ρ_0 = 0``, ``ρ_k =
Λ^{k−1} W w_o`` (k ≥ 1) and the transient is ``z_s(k) = z(k) − Z ρ_k``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.linalg as sla

from .errors import ConditioningWarning, TimebaseError

__all__ = [
    "Continuous",
    "Sampled",
    "TimeBase",
    "describe",
    "is_discrete",
    "of",
    "require_continuous",
    "require_same_timebase",
    "same_timebase",
    "validate_dt",
]

#: Relative difference below which two sampling periods are the same.
PERIOD_RTOL = 1e-9


def validate_dt(dt, name: str = "dt") -> float | bool:
    """Return ``dt`` normalized: ``0.0``, a positive finite float, or ``True``.

    Examples
    --------
    >>> validate_dt(None), validate_dt(0.01), validate_dt(True)
    (0.0, 0.01, True)
    """
    if dt is None or dt is False:
        return 0.0
    if dt is True:
        return True
    try:
        value = float(dt)
    except (TypeError, ValueError) as e:
        raise TimebaseError(
            f"{name} should be 0 (continuous), a sampling period > 0 or True, got {dt!r}"
        ) from e
    if not math.isfinite(value) or value < 0:
        raise TimebaseError(
            f"{name} should be 0 (continuous), a sampling period > 0 or True, got {dt!r}"
        )
    return value


def is_discrete(dt) -> bool:
    """Whether ``dt`` (already validated) is a discrete time base."""
    return dt is True or (dt is not None and dt is not False and float(dt) > 0)


def same_timebase(a, b) -> bool:
    """Whether two validated time bases agree (module docstring)."""
    if not is_discrete(a) or not is_discrete(b):
        return not is_discrete(a) and not is_discrete(b)
    if a is True or b is True:
        return True
    return abs(float(a) - float(b)) <= PERIOD_RTOL * max(float(a), float(b))


def describe(dt) -> str:
    """``"continuous time"``, ``"discrete time (dt = 0.01)"`` or ``"discrete time"``."""
    if not is_discrete(dt):
        return "continuous time"
    return "discrete time" if dt is True else f"discrete time (dt = {float(dt):g})"


def require_continuous(plant, route: str) -> None:
    """Raise :class:`TimebaseError` if ``plant`` is discrete: ``route`` is continuous-only."""
    if is_discrete(plant.dt):
        raise TimebaseError(
            f"the {route} is not available in discrete time (the plant has "
            f"dt = {plant.dt}); use method='riccati' (or 'auto'), the discrete Theorem 2"
        )


def require_same_timebase(plant, pattern) -> None:
    """Raise :class:`TimebaseError` unless ``plant`` and ``pattern`` share their time base."""
    if not same_timebase(plant.dt, pattern.dt):
        raise TimebaseError(
            f"the plant is {describe(plant.dt)} but the pattern is {describe(pattern.dt)}; "
            "build both with the same dt (pg.c2d discretizes a continuous pair)"
        )


class TimeBase:
    """What a time base changes; :class:`Continuous` and :class:`Sampled` implement it."""

    dt: float | bool
    discrete: bool
    region: str
    riccati_name: str

    def riccati(self, A, B, Q, R=None, S=None, **options):
        """The stabilizing solution of this time base's Riccati equation (CARE or DARE)."""
        from .linalg.riccati import care, dare

        return (dare if self.discrete else care)(A, B, Q, R, S, **options)

    def lyapunov(self, A, C) -> np.ndarray:
        """X with ``A X + X Aᵀ + C = 0`` (continuous) or ``A X Aᵀ − X + C = 0`` (discrete)."""
        if self.discrete:
            return sla.solve_discrete_lyapunov(A, C)
        return sla.solve_continuous_lyapunov(A, -C)


def _lyapunov_certificate(solve, residual, margin: float) -> bool:
    """P = ``solve()`` is ≻ 0 with ``residual(P) + margin ‖P‖₂ < 1`` (the Lyapunov argument)."""
    try:
        with warnings.catch_warnings():  # scipy's note on near-axis eigenvalue pairs
            warnings.simplefilter("ignore", RuntimeWarning)
            P = solve()
    except (np.linalg.LinAlgError, ValueError):
        return False
    P = (P + P.T) / 2
    if not np.all(np.isfinite(P)):
        return False
    w = np.linalg.eigvalsh(P)
    return bool(w[0] > 0 and residual(P) + margin * w[-1] < 1.0)


class Continuous(TimeBase):
    """Continuous time (``dt = 0``): the paper's (1)–(5), (47); see the module docstring."""

    dt = 0.0
    discrete = False
    region = "stable"
    riccati_name = "CARE"

    def __repr__(self) -> str:
        return "Continuous()"

    @staticmethod
    def slowness(eigs: np.ndarray) -> np.ndarray:
        """``Re λ``: the pattern modes are the r largest."""
        return eigs.real

    @staticmethod
    def unstable(value: float, tol: float) -> bool:
        """Whether a slowness value is not stable by more than ``tol``."""
        return value >= -tol

    @staticmethod
    def selector(cut: float):
        """The ``scipy.linalg.schur`` callable selecting the modes beyond ``cut``."""
        return lambda z: z.real > cut

    @staticmethod
    def certified_stable(S: np.ndarray, rounding: float) -> bool:
        """Whether every matrix within ``rounding`` (2-norm) of S is Hurwitz.

        With P from ``S P + P Sᵀ = −I``: P ≻ 0 and ``‖S P + P Sᵀ + I‖₂ + 2 rounding ‖P‖₂ < 1``
        give (S + E)P + P(S + E)ᵀ ≺ 0 for ‖E‖₂ ≤ rounding (Lyapunov). Unlike an eigenvalue
        bound it does not depend on how E aligns with ill-conditioned eigenvectors.
        """
        eye = np.eye(S.shape[0])
        return _lyapunov_certificate(
            lambda: sla.solve_continuous_lyapunov(S, -eye),
            lambda P: np.linalg.norm(S @ P + P @ S.T + eye, 2),
            2 * rounding,
        )

    @staticmethod
    def h2(As, Bs, Cs, Ds, scale: float) -> tuple[float, str]:
        """``(‖𝔉_s‖²₂, reason)``: infinite, with the reason, when ``‖D‖ > 1e-12 · scale``."""
        if np.linalg.norm(Ds) > 1e-12 * scale:
            return math.inf, (
                "infinite: the transient has a direct term D1·D_K·D2 ≠ 0 (an impulse in z)"
            )
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            Wc = sla.solve_continuous_lyapunov(As, -Bs @ Bs.T)
        if any("eigenvalue pair" in str(w.message) for w in caught):  # scipy's own words
            warnings.warn(
                "transient_cost: the transient's Lyapunov equation is nearly singular (two "
                "transient eigenvalues sum to about zero: poles near the imaginary axis); "
                "scipy solved a perturbed equation, so the cost is approximate",
                ConditioningWarning,
                stacklevel=3,
            )
        return float(np.trace(Cs @ Wc @ Cs.T)), ""


class Sampled(TimeBase):
    """Discrete time (``dt > 0``, or ``True``: period unspecified): the unit circle in place
    of the imaginary axis, DAREs in place of (47)."""

    discrete = True
    region = "inside the unit circle"
    riccati_name = "DARE"

    def __init__(self, dt=True) -> None:
        self.dt = dt

    def __repr__(self) -> str:
        return f"Sampled(dt={self.dt!r})"

    @staticmethod
    def slowness(eigs: np.ndarray) -> np.ndarray:
        """``|λ|``: the pattern modes are the r largest."""
        return np.abs(eigs)

    @staticmethod
    def unstable(value: float, tol: float) -> bool:
        """Whether a modulus is not inside the unit circle by more than ``tol``."""
        return value >= 1.0 - tol

    @staticmethod
    def selector(cut: float):
        """The ``scipy.linalg.schur`` callable selecting the modes with ``|λ| > cut``."""
        cut2 = cut * cut if cut > 0 else -1.0  # no transient modes (cut = −∞): select all
        return lambda re, im: re * re + im * im > cut2  # LAPACK's SELECT(WR, WI)

    @staticmethod
    def certified_stable(S: np.ndarray, rounding: float) -> bool:
        """Whether every matrix within ``rounding`` (2-norm) of S is Schur stable.

        With P from ``S P Sᵀ − P = −I`` (Stein): P ≻ 0 and ``‖SPSᵀ − P + I‖₂ +
        (2‖S‖₂ + rounding) rounding ‖P‖₂ < 1`` give (S+E)P(S+E)ᵀ − P ≺ 0 for ‖E‖₂ ≤ rounding.
        """
        eye = np.eye(S.shape[0])
        return _lyapunov_certificate(
            lambda: sla.solve_discrete_lyapunov(S, eye),
            lambda P: np.linalg.norm(S @ P @ S.T - P + eye, 2),
            (2 * np.linalg.norm(S, 2) + rounding) * rounding,
        )

    @staticmethod
    def h2(As, Bs, Cs, Ds, scale: float) -> tuple[float, str]:
        """``(Σ_{k≥0} ‖f_s(k)‖²_F, "")`` = ``‖D‖²_F + tr(C W Cᵀ)``, ``W = A W Aᵀ + B Bᵀ``.

        Always finite (``scale`` is not used: a direct term is an ordinary sample).
        """
        Wc = sla.solve_discrete_lyapunov(As, Bs @ Bs.T) if As.size else np.zeros((0, 0))
        cost = float(np.trace(Cs @ Wc @ Cs.T)) if As.size else 0.0
        return cost + float(np.sum(Ds * Ds)), ""


CONTINUOUS = Continuous()


def of(dt) -> TimeBase:
    """The time base of a (validated) ``dt``: :data:`CONTINUOUS` or a :class:`Sampled`."""
    return Sampled(dt) if is_discrete(dt) else CONTINUOUS
