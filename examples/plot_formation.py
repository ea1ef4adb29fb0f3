"""
A formation that moves as a travelling wave
===========================================

Six agents on a line with different masses and damping, each with its own force input
and a noisy position sensor, must oscillate as a travelling wave: equal amplitudes, each
lagging its neighbour by 2π/6, about a free common centre. One impulse on agent 0 starts
the wave; a kick on agent 3 mid-run disturbs it — and *all* agents re-phase to a new
steady state (11), predicted from ρ_o = W w_o + Y_cl x_cl (31), dashed.
``patterngen demo formation`` adds the baselines, robustness, a sweep and the scaling table.
"""

# %%
import matplotlib.pyplot as plt
import numpy as np

import patterngen as pg
from patterngen.plotting import cost_comparison, time_responses
from patterngen.reproduce import formation as rf
from patterngen.systems import formation as fm

f = fm.formation(6, seed=0)  # masses 0.5 … 2 kg, damping 0.05 … 0.5 N s/m
plant, pattern = fm.linear_plant(f), fm.pattern(f)
X, U = fm.regulator_solution(f)
res = pg.design(plant, pattern, X=X, U=U, verify="full")
print(f"n = {plant.n}, r = {pattern.r}, γ* = {res.cost:.6g}")

# %%
# The run: the wave starts, is kicked, re-phases
# ----------------------------------------------
rp = rf.rephasing(f, res)
sim = rp.sim
ends = [seg.t_k for seg in sim.targets[1:]] + [np.inf]
segments = zip(sim.targets, ends, strict=True)  # each steady state until the next impulse
targets = [(seg.t[seg.t < e], seg.x[seg.t < e, : f.N]) for seg, e in segments]
events = [(tk, f"impulse {u:g} N·s on agent {a}") for tk, a, u in rp.impulses]
fig = time_responses(
    sim.t, sim.x[:, : f.N], labels=[f"q{i} [m]" for i in range(f.N)], targets=targets,
    events=events, title="six heterogeneous agents, travelling wave, re-phasing after the kick",
)  # fmt: skip
plt.figure(fig)
print("neighbour lags after the kick [deg]:", np.round(rp.lags_deg[-1], 2))

# %%
# Optimal against the paper's baselines
# -------------------------------------
# The classical regulator ((Y, V) = (0, 0), Section V-C) and the separation-principle
# controller (Section IV-B) reach the same pattern at a higher transient cost.
costs = {
    "optimal": res.cost,
    "separation": pg.baseline(plant, pattern, X=X, U=U, kind="separation").cost,
    "regulator": pg.baseline(plant, pattern, X=X, U=U, kind="regulator").cost,
}
plt.figure(cost_comparison(costs, title="transient cost of three controllers (48)"))
plt.show()
