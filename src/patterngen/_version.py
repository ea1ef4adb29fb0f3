"""The version of patterngen (one place; the package, the CLI and the C export read it)."""

__version__ = "0.1.0"
