"""What the command line reads: specs (JSON, TOML, ``.mat``) and saved controllers.

Every error is a one-line DimensionError naming the file; the commands turn it into
``error: ...`` and exit status 2 (:mod:`.main`).
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

from ..errors import DimensionError
from ..io.exchange import controller_from_bytes, spec_mapping_from_mat
from ..io.spec import Spec, spec_from_mapping

__all__ = ["load_spec", "read_controller", "read_mapping"]


def load_spec(path: str | Path) -> Spec:
    """Read a JSON, TOML or ``.mat`` design spec (keys: :mod:`patterngen.io.spec`) into a Spec."""
    return spec_from_mapping(read_mapping(path, "SPEC"), source=f"SPEC {path}")


def _read_bytes(path, what: str) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as e:
        raise DimensionError(f"cannot read {what} file {path}: {e.strerror or e}") from e


def read_controller(path: str | Path) -> dict:
    """A controller ``{A, B, C, D[, states]}`` from a ``.json`` (or ``.toml``), ``.mat`` or
    ``.npz`` file, such as ``patterngen design --save`` writes (:mod:`patterngen.io.exchange`).
    Any other suffix is read as JSON."""
    suffix = Path(path).suffix.lower()
    if suffix == ".toml":
        return read_mapping(path, "controller")
    fmt = suffix[1:] if suffix in (".mat", ".npz") else "json"
    return controller_from_bytes(_read_bytes(path, "controller"), fmt, f"controller file {path}")


def read_mapping(path, what: str) -> dict:
    """The mapping of a JSON, TOML or ``.mat`` file (``what`` names it in messages)."""
    p = Path(path)
    if p.suffix.lower() == ".mat":
        return spec_mapping_from_mat(_read_bytes(path, what), f"{what} {path}")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise DimensionError(
            f"{what} file {path} is not text (a JSON or TOML file; a MATLAB spec needs the "
            "suffix .mat)"
        ) from e
    except OSError as e:
        raise DimensionError(f"cannot read {what} file {path}: {e.strerror or e}") from e
    try:
        data = tomllib.loads(text) if p.suffix.lower() == ".toml" else json.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
        kind = "TOML" if p.suffix.lower() == ".toml" else "JSON"
        raise DimensionError(f"{what} file {path} is not valid {kind}: {e}") from e
    if not isinstance(data, dict):
        raise DimensionError(f"{what} file {path} should hold an object of named matrices")
    return data
