"""
Sampled data: the discrete optimum against a discretized continuous controller
==============================================================================

A controller runs on a computer at a sampling period T. Discretizing the continuous
optimal controller (48) by zero-order hold or Tustin changes its loop: the pattern modes
leave the unit circle (the "pattern" slowly decays or grows) and its frequency is off.
``pg.c2d`` samples the *problem* instead — the ZOH plant, ``Λ_d = e^{ΛT}`` (exactly the
continuous frequency) and the noise and weight scalings under which the discrete cost
approximates the continuous one — and the discrete Theorem 2 designs the optimal
discrete controller for it: (48) plus a direct term (the current-estimator correction).
"""

# %%
import matplotlib.pyplot as plt
import numpy as np

import patterngen as pg
from patterngen.reproduce import sampled_data as sd
from patterngen.simulate import simulate_linear
from patterngen.systems import cart_pendulum as cp

T = 0.02  # 20 ms
plant, pattern = cp.linear_plant(), cp.pattern()
X, U = cp.regulator_solution("v")
continuous = pg.design(plant, pattern, X=X, U=U)

plant_d, pattern_d, X_d, U_d = sd.sampled_problem("v", T)  # pg.c2d + (9) in discrete time
discrete = pg.design(plant_d, pattern_d, X=X_d, U=U_d)
print(discrete.summary())
print(
    f"\ncontinuous γ* = {continuous.cost:.6g};  discrete γ* at T = {T * 1e3:g} ms = "
    f"{discrete.cost:.6g};  direct term ‖D‖ = {discrete.details['direct_term_norm']:.3g}"
)

# %%
# The continuous controller discretized by python-control (ZOH, Tustin) on the same
# sampled plant: is the loop still admissible, and what does its pattern do?
for periods in ((0.005, 0.02, 0.05),):
    cmp = sd.comparison(periods=periods)
    for i, Ti in enumerate(periods):
        d, z, t = (cmp.loops[k][i] for k in ("discrete", "zoh", "tustin"))
        print(
            f"T = {Ti * 1e3:4g} ms: discrete optimum admissible {d.admissible}, "
            f"ZOH admissible {z.admissible} (pattern rate {z.rate:.2g}/s), "
            f"Tustin admissible {t.admissible} (rate {t.rate:.2g}/s)"
        )

# %%
# The same impulse on the pendulum, d = 0.6 δ(t), in both loops: the continuous design
# on the continuous plant, and the discrete design on the sampled plant (its impulse is
# the sampled one, w_d = w_o/√T under c2d's scalings).
w0 = cp.impulse(0.6)
t = np.arange(0.0, 12.0, T)
sim_c = simulate_linear(plant, continuous.controller, t, impulses=[(0.0, w0)])
sim_d = simulate_linear(plant_d, discrete.controller, t, impulses=[(0.0, w0 / np.sqrt(T))])
fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
for ax, k, name in ((axes[0], 0, "θ [rad]"), (axes[1], 2, "cart position x_c [m]")):
    ax.plot(sim_c.t, sim_c.x[:, k], label="continuous optimum (48)")
    ax.step(sim_d.t, sim_d.x[:, k], where="post", label=f"discrete optimum, T = {T * 1e3:g} ms")
    ax.set_ylabel(name)
    ax.grid(alpha=0.3)
axes[0].legend(fontsize=8, loc="upper right")
axes[1].set_xlabel("time [s]")
fig.suptitle("Sampled-data design: the discrete optimum tracks the continuous one")
fig.tight_layout()

# %%
# Cost and frequency error against T (the table and figure of docs/sampled_data).
plt.figure(sd.figure(cmp))
plt.show()
