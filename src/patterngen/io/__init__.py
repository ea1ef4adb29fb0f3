"""Reading and writing designs; for now the C export (:mod:`patterngen.io.ccode`).

The spec and exchange modules (:mod:`patterngen.spec`, :mod:`patterngen.exchange`) will
move here too. Like them, nothing here imports the command line.
"""

from .ccode import CExport, HopfSimulation, export_c, simulate_hopf_discrete

__all__ = ["CExport", "HopfSimulation", "export_c", "simulate_hopf_discrete"]
