"""The showcases, one folder each: data beside the figures drawn from it.

* :mod:`.cart_pendulum` — Section V of the paper (Figs. 3–7, the animation);
* :mod:`.formation` — N heterogeneous agents moving as a travelling wave.

Each has ``data.py`` (no plotting) and ``figures.py`` (matplotlib, built on the generic
:mod:`patterngen.plotting`).
"""
