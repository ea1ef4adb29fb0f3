"""
Your own plant, from LQG weights
================================

A lightly damped mass–spring with a force input and a noisy position sensor: we want its
position to oscillate at 2 rad/s, with whatever amplitude and phase the last disturbance
makes cheapest. The plant is given the way a control engineer already has it — ``A, B,
C`` and the LQG weights — and the design is one call.
"""

# %%
# The design, in ten lines
# ------------------------
# :meth:`~patterngen.GeneralizedPlant.from_lqg` takes python-control's conventions
# (``Q, R, N`` as for ``control.lqr``, ``QN, RN`` as for ``control.lqe``); ``Cp`` picks
# the signal that must follow the pattern. :func:`patterngen.design` solves Theorem 2
# and checks its own answer before it returns.
import io

import control
import matplotlib.pyplot as plt
import numpy as np
import scipy.io

import patterngen as pg
from patterngen.plotting import simulation_figure
from patterngen.simulate import simulate_linear

A = [[0.0, 1.0], [-1.0, -0.2]]  # ÿ = −y − 0.2 ẏ + u
B, C = [[0.0], [1.0]], [[1.0, 0.0]]  # force in, position measured
plant = pg.GeneralizedPlant.from_lqg(
    A, B, C, Q=np.diag([1.0, 0.1]), R=[[0.1]], QN=np.eye(2), RN=[[1e-3]], Cp=C
)
pattern = pg.oscillation(2.0, amplitudes=[1.0], phases=[0.0])  # p → a sin(2t + φ)
res = pg.design(plant, pattern)
print(res.summary())

# %%
# What the controller does
# ------------------------
# Two impulses hit the plant's disturbance input w (here: a push on the velocity, then
# one on the position). After each, the pattern generator inside (48) re-plans: the
# dashed lines are the steady state (11) that Theorem 2 predicts from ρ_o (31), drawn
# until the next impulse.
t = np.linspace(0.0, 20.0, 2001)
push = np.zeros(plant.n_w)
push[1] = 1.0
kick = np.zeros(plant.n_w)
kick[0] = -1.5
sim = simulate_linear(
    plant, res.controller, t, impulses=[(0.0, push), (10.0, kick)], pattern=pattern
)
print("ρ_o after each impulse:", [np.round(seg.rho_o, 3).tolist() for seg in sim.targets])
plt.figure(simulation_figure(sim, plant, title="a damped oscillator made to oscillate"))

# %%
# The same run in python-control
# -------------------------------
# :meth:`~patterngen.simulate.Simulation.to_timeresponse` is a
# ``control.TimeResponseData`` with named signals, and
# :meth:`~patterngen.DesignResult.closed_loop` the named closed loop from w to
# (z, y, u, p), so every python-control tool applies.
resp = sim.to_timeresponse()
print(resp.output_labels)
cl = res.closed_loop()
print(cl)
# the pattern modes ±2j are closed-loop poles (Definition 1): the gain is infinite there
print(
    "closed-loop poles on the imaginary axis:", np.round(cl.poles()[abs(cl.poles().real) < 1e-6], 6)
)
mag = control.frequency_response(cl[["u[0]"], ["w[2]"]], [0.5, 1.0, 8.0]).magnitude
print("|u/w[2]| (sensor noise to force) at ω = 0.5, 1, 8 rad/s:", np.round(mag.ravel(), 4))
resp.plot()

# %%
# Hand it to MATLAB
# -----------------
# ``patterngen design spec.json --save K.mat`` writes the same file; in Python,
# :mod:`patterngen.io.exchange` gives the bytes. In MATLAB: ``S = load('K.mat'); K =
# ss(S.A, S.B, S.C, S.D);`` is the controller from y to u (``u = +𝒦x``).
from patterngen import exchange  # noqa: E402

data = exchange.design_to_bytes(res, "mat")
m = scipy.io.loadmat(io.BytesIO(data))
print(sorted(k for k in m if not k.startswith("__")))
print("exact round trip:", np.array_equal(m["A"], res.controller.A))
plt.show()
