"""
Robust pattern generation: modes that stay in place when the plant is not the model
===================================================================================

The optimal controller (48) makes the loop converge to the pattern only for the exact
plant: a wrong mass moves the Λ modes, and the pattern slowly grows, decays or drifts in
frequency. ``pg.design(..., robust_to=[...])`` takes the uncertain parameters as design
input — one direction ``{"A": δA, "B2": δB2, "C2": δC2}`` per parameter, here from
:func:`patterngen.uncertainty_directions` — and returns the least-cost controller whose
pattern modes do not move to first order along them (semisimple modes then move at
O(ε²)). ``result.robustness`` reports the drifts, robust and nominal, and the price.

Below: the formation with every agent's mass off by up to ±10 %, and the cart–pendulum of
Section V with an uncertain pendulum mass, on the linear and the nonlinear plant.
"""

# %%
# The formation: one direction per agent's mass. The model returns a
# GeneralizedPlant, so the derivatives are central differences (a model that accepts
# complex input gets the complex step).
import matplotlib.pyplot as plt
import numpy as np

import patterngen as pg
from patterngen.reproduce import robust as rr
from patterngen.reproduce.robust.data import PENDULUM
from patterngen.reproduce.robust.figures import robust_figure
from patterngen.systems import cart_pendulum as cp
from patterngen.systems import formation as fm

f = fm.formation(6, seed=0)
plant, pattern, X, U = fm.linear_plant(f), fm.pattern(f), *fm.regulator_solution(f)
names = [f"m{i}" for i in range(6)]
dirs = pg.uncertainty_directions(
    lambda m: fm.linear_plant(f.with_masses(m)), np.asarray(f.masses), names=names
)
res = pg.design(plant, pattern, X=X, U=U, robust_to=dirs)
print(res)

# %%
# The same controllers, fixed, on 60 formations with every mass drawn within ±10 %
# (:func:`patterngen.robustness`), and the cart–pendulum with the pendulum mass ±10 %,
# measuring the cart position only (the paper's sensor) or the pendulum angle too. A
# pattern "persists" when its late pattern error is below 5 %.
cases = (
    rr.formation_case(samples=60),
    rr.cart_pendulum_case(sensors=1, samples=30),
    rr.cart_pendulum_case(sensors=2, samples=30),
)
for case in cases:
    print(f"\n{case.system} (regulator baseline γ = {case.regulator_cost:.4g})")
    for label, study in (("nominal", case.nominal), ("robust", case.robust)):
        d = study.to_dict()
        fe = d["frequency_error_q05_q50_q95"]
        print(
            f"  {label:8s} γ = {d['cost']:.4g}: persist {100 * d['fraction_persistent']:.0f} %, "
            f"admissible {100 * d['fraction_admissible']:.0f} %, median frequency error "
            f"{fe[1]:.1e}, median mode drift {d['mode_drift']['q50']:.1e}"
        )

# %%
# With one sensor, the robust design pays 20× the nominal cost, and more: (25) leaves the
# oscillation part of Y one complex degree of freedom per eigenvalue (n_y = 1), and the
# invariance equation removes it — the oscillator of the generator then runs open loop,
# like the classical regulator's, so an impulse no longer starts or re-plans the
# oscillation (its ρ_o = W w_o has no oscillation part). Measuring the angle too leaves
# freedom: the oscillation keeps its feedback at 3.4× the nominal cost.
nom, rob, _ = rr.pendulum_designs(sensors=1)
w_o = cp.impulse(0.6, PENDULUM)
print("one sensor: ρ_o of the oscillation, nominal", nom.W[:2] @ w_o, "robust", rob.W[:2] @ w_o)

# %%
# The trade-off (``robust_weight`` swept by :func:`patterngen.robust_tradeoff`) and the
# nonlinear plant (50) with the generator (54) in place of Λ (amplitude regulated to each
# design's own a_o), the angle measured, the pendulum mass from 0.9 to 1.1 kg.
curves = {k: rr.pendulum_tradeoff(k) for k in (1, 2)}
runs = rr.nonlinear_case(
    sensors=2, masses=(0.9, 1.0, 1.1), controllers=("(54)",), t_final=24.0, window=6.0
)
for run in runs:
    print(
        f"{run.design:8s} m = {run.mass:.2f}: late frequency {run.frequency:.4f} rad/s, "
        f"amplitude {run.amplitude:.4f} (a_o {run.a_o:.4f}), pattern error {run.pattern_error:.1e}"
    )
plt.figure(robust_figure(rr.RobustDemo(cases, curves, runs)))
plt.show()
