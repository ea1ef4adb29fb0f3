"""
A parameter sweep
=================

How does the optimal transient cost γ* depend on the frequency of the pattern, and on the
price of the input? :func:`patterngen.sweep` designs at every point of a grid — each point
a full, verified :func:`patterngen.design` — and keeps a refused point as a row with its
one-line reason instead of stopping. The grid uses the paths of ``patterngen sweep
--set``: ``pattern.omega`` is a field of a named pattern, ``R*`` scales the whole matrix R.
"""

# %%
import matplotlib.pyplot as plt

import patterngen as pg
from patterngen.plotting import sweep_figure

spec = {  # a spec mapping, exactly as in a JSON spec file (LQG form, named pattern)
    "A": [[0.0, 1.0], [-1.0, -0.2]],
    "B": [[0.0], [1.0]],
    "C": [[1.0, 0.0]],
    "Q": [[1.0, 0.0], [0.0, 0.1]],
    "R": [[0.1]],
    "QN": [[1.0, 0.0], [0.0, 1.0]],
    "RN": [[0.001]],
    "Cp": [[1.0, 0.0]],
    "pattern": {"kind": "oscillation", "omega": 1.0, "amplitudes": [1.0], "phases": [0.0]},
}
# workers=0 runs the points in this process; workers=K starts a Dask LocalCluster of K
# processes, scheduler="tcp://host:8786" uses a running cluster.
res = pg.sweep(spec, {"pattern.omega": "0.2:4.0:20", "R*": "0.1,1,10"}, workers=0)
print(res.summary())

# %%
# One line per input weight: a dearer input (R scaled up) costs more at every frequency;
# the cheapest point is in the summary above.
plt.figure(sweep_figure(res, title="γ* against the pattern frequency, three input weights"))
print(res.to_csv().splitlines()[0])
plt.show()
