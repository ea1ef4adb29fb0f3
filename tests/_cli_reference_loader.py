"""Import docs/_cli_reference.py for the tests (it is not a package module)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

_PATH = Path(__file__).resolve().parent.parent / "docs" / "_cli_reference.py"
_spec = importlib.util.spec_from_file_location("_cli_reference", _PATH)
_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_mod)
cli_help = _mod.cli_help
