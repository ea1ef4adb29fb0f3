"""
A ring of 10,000 identical agents, designed exactly through the block DFT
=========================================================================

Identical mass–spring–damper agents joined to their neighbours on a ring give
block-circulant plant matrices; the block DFT splits Theorem 2 into one small Riccati pair
per spatial frequency and a small pattern problem on the wave's two frequencies ±k —
exactly, not approximately. Here: the design of 10,000 agents (n = 20,000 states) in well
under a second, the same answer as the dense route on a small ring, a push on one agent
after which the whole wave re-phases (simulated through the same transform), and how local
the controller can be made.
"""

# %%
import matplotlib.pyplot as plt

import patterngen as pg
from patterngen.circulant import mass_spring_ring
from patterngen.reproduce.ring import data as showcase
from patterngen.reproduce.ring import figures

N = 10_000
ring = mass_spring_ring(N)  # m q̈_i = −c q̇_i − k(2q_i − q_{i−1} − q_{i+1}) + u_i + d_i
wave = pg.travelling_wave(N, 1.0, wave_number=1)  # p_i → sin(ωt − 2π i/N + τ)
res = pg.design(ring, wave, verify="full")
print(res.summary())

# %%
# The same answer as the dense route
# ----------------------------------
# On a small ring the dense Theorem 2 route can run too; cost, (X, U) and the controller
# agree to rounding.
small = mass_spring_ring(12)
wave12 = pg.travelling_wave(12, 1.0, wave_number=2)
ring_design = pg.design(small, wave12)
dense_design = pg.design(small.dense(), wave12)
print(f"ring {ring_design.cost:.12g}, dense {dense_design.cost:.12g}, relative difference "
      f"{abs(ring_design.cost - dense_design.cost) / dense_design.cost:.1e}")  # fmt: skip

# %%
# A push on one agent: the whole wave re-phases
# ---------------------------------------------
# The ring starts on the wave; agent 5000 is pushed at t = 20 s. Its neighbourhood
# rings and settles, and every agent converges to the re-phased wave
# Π e^{Λ(t − t_k)} ρ_o with ρ_o = ξ + Y(x − x̂) at the push (Theorem 2).
demo = showcase.run(N)
plt.figure(figures.wave_figure(demo))
plt.figure(figures.rephasing_figure(demo))

# %%
# How local can the controller be?
# --------------------------------
# The optimal gains couple every pair of agents, but their blocks decay exponentially
# with the distance. Truncated to ±m neighbours (the two generator states stay global),
# the controller stays admissible and its exact cost approaches γ* quickly.
print(demo.locality.table())
plt.figure(figures.locality_figure(demo))
plt.show()
