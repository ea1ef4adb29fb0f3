"""Data for the paper's figures (no plotting here; see :mod:`patterngen.plotting`)."""
