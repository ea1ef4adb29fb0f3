"""
Robustness to the agents' masses
================================

A design is exact for the nominal plant. :func:`patterngen.robustness` keeps the
controller fixed and evaluates it on sampled plants — here the formation with every mass
drawn within ±10 % — with the independent evaluators: is the controller still admissible
(Definition 1), what is its transient cost, how far do the Λ modes drift, and how far is
the late response from the pattern. Note what this shows: the pattern generator of (48)
is not a robust internal model — a perturbed plant moves the Λ modes, and the study
reports by how much.
"""

# %%
import functools

import matplotlib.pyplot as plt

import patterngen as pg
from patterngen.plotting import robustness_figure
from patterngen.reproduce.formation import mass_sampler
from patterngen.systems import formation as fm

f = fm.formation(6, seed=0)
plant, pattern = fm.linear_plant(f), fm.pattern(f)
res = pg.design(plant, pattern, *fm.regulator_solution(f))
# 60 plants, serially (workers=K runs them on a Dask LocalCluster of K processes)
rob = pg.robustness(res, functools.partial(mass_sampler, f, 0.10), samples=60, workers=0)
print(rob.summary())

# %%
plt.figure(robustness_figure(rob, title="every mass ±10 %: 60 sampled plants"))
plt.show()
