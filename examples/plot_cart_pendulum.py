"""
The cart–pendulum of Section V
==============================

The paper's showcase: a pendulum on a cart, upright, made to swing at a prescribed
frequency while the cart moves. Table I lists six patterns (c_o, c_1, c_2) — swing about a
fixed position, swing while travelling, and so on. Here: the design for pattern (vi) of
Table I, its optimal cost, and the re-planning experiment of Figs. 4 and 5 — after each
impulse the optimal controller picks a new, cheaper trajectory of the same pattern, where
the classical regulator ((Y, V) = (0, 0)) drags the pendulum back to its old one.
``patterngen demo cart-pendulum`` reproduces all of Section V.
"""

# %%
# Theorem 2 on the linearized plant (51)
# --------------------------------------
import matplotlib.pyplot as plt

import patterngen as pg
from patterngen.reproduce import cart_pendulum as rc
from patterngen.reproduce.cart_pendulum import figures
from patterngen.systems import cart_pendulum as cp

params = cp.CartPendulum(h_x=100.0)  # the parameters (53), with ħ_x = 100
plant, pattern = cp.linear_plant(params), cp.pattern(params)
X, U = cp.regulator_solution("vi", params)  # (c_o, c_1, c_2) = (1, 1, 0)
res = pg.design(plant, pattern, X=X, U=U, verify="full")
print(f"γ* = {res.cost:.6g}, accuracy {res.accuracy:.1e}")
w_o = cp.impulse(0.6, params)  # d(t) = 0.6 δ(t): a force on the mass, to the right
print("ρ_o after d = 0.6 δ(t):", res.rho_o(w_o).round(4))

# %%
# Re-planning (Figs. 4 and 5)
# ---------------------------
# Pattern (1, 0, 1), ``d(t) = 0.6 δ(t) + 5 δ(t − 11)``. Blue: the optimal controller;
# red: the classical regulator; black: the target (11) after the first impulse.
rp = rc.replanning()
print("offset o_c after the 1st / 2nd impulse:", rp.offsets)
plt.figure(figures.fig5(rp))

# %%
# The snapshots of Fig. 4: (i) optimal, (ii) regulator, (iii) optimal with ħ_x = 3.
plt.figure(figures.fig4(rp))
plt.show()
