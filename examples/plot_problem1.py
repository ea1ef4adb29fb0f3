"""
Problem 1: the cheapest way to make one output oscillate
========================================================

Two carts, coupled by a spring, each pushed by its own force. We ask only that the first
cart oscillates, ``p = x₁ → a sin(ωt + φ)`` with free amplitude and phase; what the second
cart does is up to the controller. The regulator equation (9) then has a whole family of
solutions (X, U): the motion of the second cart and the split of the work between the two
forces. ``xu="min-norm"`` (the default) takes the one of least ‖U‖; ``xu="optimal"``
(Problem 1) searches the whole family for the least transient cost.
"""

# %%
import matplotlib.pyplot as plt
import numpy as np

import patterngen as pg
from patterngen.simulate import simulate_linear

k, m1, m2, c = 1.0, 1.0, 2.0, 0.1  # spring, masses, damping
A = np.array(
    [
        [0.0, 1.0, 0.0, 0.0],
        [-k / m1, -c / m1, k / m1, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [k / m2, 0.0, -k / m2, -c / m2],
    ]
)
B = np.array([[0.0, 0.0], [1 / m1, 0.0], [0.0, 0.0], [0.0, 1 / m2]])
C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])  # both positions measured
plant = pg.GeneralizedPlant.from_lqg(
    A,
    B,
    C,
    Q=np.diag([10.0, 1.0, 10.0, 1.0]),  # positions and velocities
    R=np.diag([1.0, 1.0]),  # both forces
    QN=np.eye(4),
    RN=0.01 * np.eye(2),  # position sensors with noise intensity 0.01
    Cp=[[1.0, 0.0, 0.0, 0.0]],  # the pattern output: the first cart's position
)
pattern = pg.oscillation(1.5, amplitudes=[1.0], phases=[0.0])

mn = pg.design(plant, pattern)  # xu="min-norm"
best = pg.design(plant, pattern, xu="optimal")
print(best.summary())
print(f"\nmin-norm (X, U): γ = {mn.cost:.4g};  optimal (X, U): γ* = {best.cost:.4g}")

# %%
# The same impulse on both loops (a unit push on every state channel, w = 1), then the
# predicted steady state (11), dashed.
t = np.linspace(0.0, 20.0, 2001)
w0 = np.ones(plant.n_w)
fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
for col, (name, res) in enumerate((("min-norm (X, U)", mn), ("optimal (X, U)", best))):
    sim = simulate_linear(plant, res.controller, t, impulses=[(0.0, w0)], pattern=pattern, X=res.X)
    target = sim.targets[0]
    ax = axes[0, col]
    ax.plot(t, sim.x[:, 0], label="cart 1 (p)")
    ax.plot(t, sim.x[:, 2], label="cart 2")
    ax.plot(target.t, target.x[:, 0], "k--", lw=0.8, label="steady state (11)")
    ax.plot(target.t, target.x[:, 2], "k:", lw=0.8)
    ax.set_title(f"{name}: γ = {res.cost:.3g}")
    ax.set_ylabel("position [m]")
    ax.legend(fontsize=8, loc="upper right")
    axes[1, col].plot(t, sim.u[:, 0], label="force on cart 1")
    axes[1, col].plot(t, sim.u[:, 1], label="force on cart 2")
    axes[1, col].set_xlabel("time [s]")
    axes[1, col].set_ylabel("force [N]")
    axes[1, col].legend(fontsize=8, loc="upper right")
fig.suptitle("Problem 1: the same pattern on cart 1, the cheapest realization")
fig.tight_layout()
plt.show()
