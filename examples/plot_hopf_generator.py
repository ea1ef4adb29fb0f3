"""
The nonlinear Hopf generator (54)
=================================

A linear pattern generator has no preferred amplitude: every disturbance changes it, and
on the *nonlinear* cart–pendulum (50) a large enough one makes the pendulum fall.
Section V-D replaces Λ in (48) by a state-dependent 𝒪(ξ): an Andronov–Hopf oscillator
``σ₁ = μ₁(a_o² − ξ₁² − ξ₂²)`` that drives the swing to the amplitude a_o (and a rate
block for the cart's velocity). The rest of the optimal controller is unchanged.
"""

# %%
# Design (48), then augment it with (54)
# --------------------------------------
import matplotlib.pyplot as plt
import numpy as np

import patterngen as pg
from patterngen.generators import HopfBlock, PatternGenerator, RateBlock, augment
from patterngen.simulate import simulate_nonlinear
from patterngen.systems import cart_pendulum as cp
from patterngen.systems import cart_pendulum_nonlinear as cpn

params = cp.CartPendulum(h_x=100.0)
plant, pattern = cp.linear_plant(params), cp.pattern(params)
res = pg.design(plant, pattern, *cp.regulator_solution("vi", params))  # (1, 1, 0)
rho = res.W @ cp.impulse(0.6, params)  # ρ_o = Y B1 w_o after d = 0.6 δ(t)
a_o = float(np.hypot(rho[0], rho[1]))  # the amplitude the linear design would settle at
print(f"a_o = {a_o:.3f} (the paper: 0.132)")
gen = PatternGenerator([HopfBlock(params.omega, 100.0, a_o), RateBlock(0.0, 0.0)])
hopf = augment(res.controller, gen)  # Λ → 𝒪(ξ) in (48); μ₁ = 100, μ₂ = 0

# %%
# Both controllers on the nonlinear plant (50)
# --------------------------------------------
# ``d(t) = 0.6 δ(t) − 0.4 δ(t − 7)``; a run stops if the pendulum falls (``|θ| = π/2``).
nl = cpn.nonlinear_plant(params)
t = np.linspace(0.0, 20.0, 1001)
imps = [(0.0, cp.impulse(0.6, params)), (7.0, cp.impulse(-0.4, params))]
runs = {
    "linear (48)": simulate_nonlinear(nl, res.controller, t, impulses=imps, stop=cpn.fall_event),
    "with (54)": simulate_nonlinear(nl, hopf, t, impulses=imps, stop=cpn.fall_event),
}
fig, (ax_th, ax_x) = plt.subplots(2, 1, sharex=True, figsize=(9, 5.5), layout="constrained")
for (name, sim), color in zip(runs.items(), ("tab:green", "tab:blue"), strict=True):
    end = f" — falls at t = {sim.stopped_at:.1f} s" if sim.stopped else ""
    ax_th.plot(sim.t, sim.x[:, 0], color=color, label=name + end)
    ax_x.plot(sim.t, sim.x[:, 2], color=color)
for s in (1, -1):
    ax_th.axhline(s * a_o, color="0.3", ls=":", lw=0.9)
ax_th.set(ylabel="θ [rad]", ylim=(-0.45, 0.45), title="nonlinear plant (50), pattern (1, 1, 0)")
ax_x.set(ylabel="cart x_c [m]", xlabel="time t [s]")
ax_th.legend(loc="lower left", fontsize=9)
for ax in (ax_th, ax_x):
    ax.grid(alpha=0.3)
    for tk, _ in imps:
        ax.axvline(tk, color="0.5", ls=":", lw=0.8)
plt.show()
