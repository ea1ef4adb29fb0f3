"""Patterns by name in a spec: ``pattern = {kind = "oscillation", ...}`` → a TargetPattern.

A spec may give its pattern (Π, Λ) of (2) as a builder of :mod:`patterngen.problem.pattern`
instead of the matrices ``Lam``/``Pi``. One block is a mapping with a ``kind`` and that
builder's fields; a list of blocks is combined block-diagonally (:func:`pattern.combine`):

=============== ============================================ =====================
kind            fields (``?`` optional)                      builder
=============== ============================================ =====================
``oscillation`` ``omega``, ``amplitudes``, ``phases`` [rad]  :func:`oscillation`
``constant``    ``values?``                                  :func:`constant`
``ramp``        ``direction?``                               :func:`ramp`
``jordan``      ``order``, ``eigenvalue?``, ``Pi?``          :func:`jordan`
=============== ============================================ =====================

In TOML: ``pattern = {kind = "oscillation", omega = 1.2, amplitudes = [1, 1], phases =
[0, 1.5708]}``, or ``[[pattern]]`` tables for a list. The result is exactly the builder's
(same Λ and Π, bit for bit). Every problem is a :class:`DimensionError` with a one-line
message that names the block (``pattern[1] (ramp)``) and the field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from numbers import Real

import numpy as np

from ..errors import DimensionError, PatterngenError
from ..problem.pattern import TargetPattern, combine, constant, jordan, oscillation, ramp

__all__ = ["BUILDER_FIELDS", "pattern_from_spec"]

#: kind → (required fields, optional fields).
BUILDER_FIELDS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "oscillation": (("omega", "amplitudes", "phases"), ()),
    "constant": ((), ("values",)),
    "ramp": ((), ("direction",)),
    "jordan": (("order",), ("eigenvalue", "Pi")),
}


def pattern_from_spec(block, where: str = "pattern") -> TargetPattern:
    """Build the TargetPattern of a spec's ``pattern`` entry (one block or a list of blocks).

    Parameters
    ----------
    block : mapping or sequence of mappings
        ``{"kind": ..., fields...}``; a list is combined block-diagonally.
    where : str
        The location used in messages, e.g. ``"SPEC s.toml: pattern"``.

    Returns
    -------
    TargetPattern

    Raises
    ------
    DimensionError
        One line naming the block and the field: unknown kind, missing or unknown field,
        a field of the wrong type, or parts that cannot be combined.

    Examples
    --------
    >>> import patterngen as pg
    >>> pat = pattern_from_spec({"kind": "oscillation", "omega": 1.2,
    ...                          "amplitudes": [1, 1], "phases": [0, 1.5708]})
    >>> ref = pg.oscillation(1.2, [1, 1], [0, 1.5708])
    >>> bool(np.array_equal(pat.Lam, ref.Lam) and np.array_equal(pat.Pi, ref.Pi))
    True
    >>> pattern_from_spec([{"kind": "oscillation", "omega": 2, "amplitudes": [1],
    ...                     "phases": [0]}, {"kind": "constant", "values": [1]}]).r
    3
    >>> pattern_from_spec({"kind": "wave"})
    Traceback (most recent call last):
    ...
    patterngen.errors.DimensionError: pattern: unknown kind 'wave'; ...
    """
    if isinstance(block, Mapping):
        return _one(block, where)
    if isinstance(block, Sequence) and not isinstance(block, str):
        if not block:
            raise DimensionError(f"{where}: an empty list of blocks; give at least one")
        parts = [_one(b, f"{where}[{k}]") for k, b in enumerate(block)]
        try:
            return combine(*parts)
        except PatterngenError as e:
            raise DimensionError(f"{where}: cannot combine the blocks: {e}") from e
    raise DimensionError(
        f"{where}: should be a table {{kind = ..., ...}} or a list of them, got "
        f"{type(block).__name__}"
    )


def _one(block, where: str) -> TargetPattern:
    if not isinstance(block, Mapping):
        raise DimensionError(f"{where}: should be a table {{kind = ..., ...}}, got {block!r}")
    kind = block.get("kind")
    if not isinstance(kind, str) or kind not in BUILDER_FIELDS:
        raise DimensionError(
            f"{where}: unknown kind {kind!r}; choose one of {sorted(BUILDER_FIELDS)}"
            + (" (the key 'kind' is missing)" if "kind" not in block else "")
        )
    where = f"{where} ({kind})"
    required, optional = BUILDER_FIELDS[kind]
    missing = [f for f in required if f not in block]
    if missing:
        raise DimensionError(f"{where}: missing field(s) {missing}; it takes {_fields(kind)}")
    unknown = sorted(set(block) - {"kind", *required, *optional}, key=str)
    if unknown:
        raise DimensionError(f"{where}: unknown field(s) {unknown}; it takes {_fields(kind)}")
    try:
        if kind == "oscillation":
            a = _vector(block["amplitudes"], "amplitudes", where)
            b = _vector(block["phases"], "phases", where)
            if a.size != b.size:
                raise DimensionError(f"{where}: {a.size} amplitudes but {b.size} phases")
            return oscillation(_number(block["omega"], "omega", where), a, b)
        if kind == "constant":
            values = block.get("values")
            return constant(None if values is None else _vector(values, "values", where))
        if kind == "ramp":
            d = block.get("direction")
            return ramp(None if d is None else _vector(d, "direction", where))
        order = _number(block["order"], "order", where)
        if order != int(order) or order < 1:
            raise DimensionError(f"{where}: field 'order' should be an integer ≥ 1, got {order}")
        Pi = block.get("Pi")
        return jordan(int(order), _number(block.get("eigenvalue", 0.0), "eigenvalue", where), Pi)
    except DimensionError as e:
        if str(e).startswith(where):
            raise
        raise DimensionError(f"{where}: {e}") from e
    except PatterngenError as e:  # Assumption 1 (a stable eigenvalue), non-finite values
        raise DimensionError(f"{where}: {e}") from e


def _fields(kind: str) -> str:
    required, optional = BUILDER_FIELDS[kind]
    return ", ".join([*required, *(f"{f} (optional)" for f in optional)]) or "no fields"


def _number(value, name: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise DimensionError(f"{where}: field '{name}' should be a finite number, got {value!r}")
    return float(value)


def _vector(value, name: str, where: str) -> np.ndarray:
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Sequence) or not value:
        raise DimensionError(
            f"{where}: field '{name}' should be a non-empty list of numbers, got {value!r}"
        )
    return np.array([_number(v, f"{name}[{k}]", where) for k, v in enumerate(value)])
