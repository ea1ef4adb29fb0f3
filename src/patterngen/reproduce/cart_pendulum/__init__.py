"""The cart–pendulum of Section V: the experiments, their figures and their animation.

* ``data`` (:mod:`patterngen.reproduce.cart_pendulum.data`) — the experiments behind
  Figs. 3–7 (designs, simulations, the numbers the paper states), re-exported here:
  ``from patterngen.reproduce import cart_pendulum as rc; rc.fig3()`` returns the *data*
  of Fig. 3;
* ``figures`` (:mod:`patterngen.reproduce.cart_pendulum.figures`) — Figs. 3–7 drawn from
  that data (matplotlib), built on the generic :mod:`patterngen.plotting`;
* ``animation`` (:mod:`patterngen.reproduce.cart_pendulum.animation`) — the Fig. 6/7
  scenario as frames for ``fig6_7.gif``.

Importing this package does not import matplotlib; ``figures`` and ``animation`` do.
"""

from . import data
from .data import *  # noqa: F403 (the data's public names, listed once in data.__all__)

__all__ = list(data.__all__)
