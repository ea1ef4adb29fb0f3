"""From one conic solve of Theorem 1 to a verified candidate: (46), (40), (10), the check.

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866, Theorem 1, Lemma 4.

:class:`Run` holds one design problem and the log of its conic solves; :meth:`Run.solve`
solves one program of :mod:`~patterngen.design.lmi.sdp` and reconstructs the controller
(46) there, :meth:`Run.verify` maps any Φ to (10) through (40) and evaluates it with the
independent :func:`~patterngen.transient_cost`. A candidate is a dict: ``cost`` is the
verified cost (None if the check failed, and then ``reason`` says why), ``objective`` is
tr(℧) at the point, ``kind`` is ``"min"``, ``"margin"`` or ``"lemma4"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...analysis.transient import transient_cost
from ...problem.regulator import dual_regulator_residual
from .boundary import SCALE_FLOOR
from .controller import controller_10, phi_46, theta_40
from .sdp import problem_bases, singular_structure, solve_theorem1

__all__ = ["Run"]

#: Refuse a reconstruction when T = I − XY or R = P̂ − 𝒫̄ is this ill-conditioned.
COND_MAX = 1e12
#: A minimization is credible (its objective may be β) if its point is inside the cones
#: to −FEAS_ATOL and its cone matrices are below SIZE_MAX (scaled units, where the
#: predicted solution is O(1)); beyond that rounding (eps · size) exceeds the margins.
FEAS_ATOL = 1e-7
SIZE_MAX = 1e7
#: Largest accepted relative residual of (25) after undoing the scaling.
DUAL_RTOL = 1e-8
#: Statuses whose point is reconstructed and checked (the check decides, not the status).
USABLE = ("optimal", "optimal_inaccurate")


@dataclass
class Run:
    """One design: the problem, the solver settings, and the log of every conic solve."""

    cp: object
    plant: object
    pattern: object
    X: np.ndarray
    U: np.ndarray
    extra: dict
    statuses: list = field(default_factory=list)

    def __post_init__(self):
        p = self.plant
        self.split = not singular_structure(p.D1, p.D2, p.B2, p.C2).regular  # lmi_sdp

    def set_reference(self, ref) -> float:
        """Take β from the minimization ``ref``; set the unit s (lmi_boundary)."""
        self.beta, self.cost_lqg = ref["objective"], ref["scaling"].cost_h2
        floor = SCALE_FLOOR * self.cost_lqg if self.cost_lqg else 0.0
        self.scale = max(abs(self.beta), floor, np.finfo(float).tiny)
        return self.beta

    def sigma(self, ref, delta: float) -> float:
        """σ = δ s / (γ_LQG − β): the weight of the LQG point in the back-off's convex
        combination whose cost bound is β + δ s (lmi_boundary)."""
        span = (self.cost_lqg - self.beta) if self.cost_lqg is not None else np.inf
        return float(np.clip(delta * self.scale / span, 0.0, 1.0)) if span > 0 else 1.0

    def solve(self, scaling, tol, equilibrate, *, kind, delta=0.0, **program):
        """One conic solve in ``scaling``; the candidate it gives, or None (no point)."""
        data = scaling.apply(self.plant, self.X, self.U)
        Yb, Vb, Lb = problem_bases(data, self.pattern, self.split)
        bases = (*scaling.whitened(Yb, Vb, self.X, self.U), Lb)  # lmi_scaling
        sol = solve_theorem1(
            self.cp, data, self.pattern, tol, equilibrate, self.extra,
            split=self.split, bases=bases, **program,
        )  # fmt: skip
        self.statuses.append(sol["status"])
        if sol["status"] not in USABLE or "Q" not in sol:
            return None
        sol["objective"] = sol["value"] / scaling.cw**2
        credible = sol["margin"] >= -FEAS_ATOL and sol["size"] <= SIZE_MAX
        out = {"objective": sol["objective"], "cost": None, "reason": "", "sol": sol}
        out.update(scaling=scaling, kind=kind, delta=delta, eps=0.0, credible=credible)
        out["status"] = sol["status"]
        if not sol["lifted"]:
            out["reason"] = "the split LMI (58) is not strictly satisfied: no gain lifts it"
            return out
        d = data
        try:
            phi = phi_46(d.A, d.B2, d.C1, d.D1, d.C2, d.X, d.U, *(sol[k] for k in "QPYVGHL"))
            if phi.cond_T > COND_MAX or phi.cond_R > COND_MAX:
                raise np.linalg.LinAlgError(
                    f"cond(T) = {phi.cond_T:.1e}, cond(R) = {phi.cond_R:.1e}"
                )
        except np.linalg.LinAlgError as e:
            out["reason"] = (
                f"the LMI solution is numerically on the boundary det(I − XY) = 0 or "
                f"R = P̂ − 𝒫̄ singular ({e})"
            )
            return out
        return self.verify(out, phi, d, scaling, sol["Y"], sol["V"])

    def verify(self, out, phi, d, scaling, Y, V) -> dict:
        """Θ by (40), the controller (10), undo the scaling, and the independent check.

        (40) holds for any Ỹ; we take Appendix D's Ỹ = Y and, if that realization fails
        the check, Ỹ = 0. The two are similar (Lemma 4: Ỹ does not change the closed
        loop) but not equally well scaled: with the large gains of a singular plant the
        terms ỸB_θ of D_θ2 made ‖A_cl‖ exceed the 1e9 · (stability margin) that
        transient_cost can resolve (measured: ‖A_cl‖₁ 3e8 against 2e7 for Ỹ = 0).
        """
        plant, pattern, Lam = self.plant, self.pattern, self.pattern.Lam
        Yo, Vo = Y @ scaling.Ts_inv, V / scaling.sy[None, :]  # Ỹ = Y T_s, Ṽ = V S_y
        dual_res = dual_regulator_residual(plant.A, plant.C2, Lam, Yo, Vo)
        if not dual_res <= DUAL_RTOL:
            out["reason"] = (
                f"(Y, V) violates the dual regulator equation (25) after unscaling "
                f"(relative residual {dual_res:.1e} > {DUAL_RTOL:.0e})"
            )
            return out
        for Ytilde in (Y, np.zeros_like(Y)):
            try:
                theta = theta_40(phi, d.B2, d.C2, Lam, d.X, d.U, Y, V, Ytilde)
            except np.linalg.LinAlgError as e:
                out["reason"] = f"S = (I − YX)⁻¹ of (40) does not exist ({e})"
                return out
            ctrl = scaling.controller(*controller_10(theta, d.C2, Lam, d.X, d.U), plant.n)
            tc = transient_cost(plant, pattern, ctrl, X=self.X)  # the independent check
            out.update(phi=phi, theta=theta, ctrl=ctrl, tc=tc, Y=Yo, V=Vo, dual_res=dual_res)
            if tc.cost is not None and math.isfinite(tc.cost):
                out["cost"] = float(tc.cost)
                return out
        out["reason"] = (  # inf: a direct term D1 D_K D2 ≠ 0
            f"the reconstructed controller failed transient_cost ({tc.reason}); "
            f"cond(I − XY) = {phi.cond_T:.1e}, cond(R) = {phi.cond_R:.1e}"
        )
        return out
