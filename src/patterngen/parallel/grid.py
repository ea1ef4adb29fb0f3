"""Sweep parameters: ``PATH=GRID`` on a spec mapping, and their full product grid.

A parameter addresses one value of a spec mapping (:mod:`patterngen.io.spec`), in either
plant form (generalized ``A, B1, …`` or LQG ``A, B, C, Q, R, …``):

==================== ==================================================================
``pattern.omega``    a field of a named pattern (:mod:`patterngen.io.patterns`);
                     ``pattern.0.omega`` in a list of blocks, ``pattern.phases.1`` an
                     element of a list: dotted segments, integers index lists
``KEY=GRID``         a plain scalar key (a number in the spec), or a builder field
``KEY[i,j]=GRID``    the entry (i, j) of matrix KEY (0-based), e.g. ``R[0,0]``
``KEY*=GRID``        KEY (a matrix, a list, a number) multiplied by the grid value, e.g.
                     ``R*=0.01:1:20:log`` scales the weight matrix R
==================== ==================================================================

``GRID`` is ``start:stop:count`` (``numpy.linspace``), ``start:stop:count:log``
(``numpy.geomspace``, start and stop > 0), a single number, or a comma list ``0.1,0.5,2``.
Several parameters make the full product grid (the first varies slowest), refused above
:data:`MAX_POINTS` points. Every problem is a one-line :class:`ParameterError`.
"""

from __future__ import annotations

import copy
import itertools
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..io.patterns import BUILDER_FIELDS

__all__ = ["MAX_POINTS", "Parameter", "apply", "grid_points", "parse_grid", "parse_parameter"]

#: The largest grid a sweep accepts.
MAX_POINTS = 10_000
_PATH = re.compile(r"^(?P<path>[A-Za-z_][\w.]*?)(?:\[(?P<index>[\d,\s]+)\])?(?P<scale>\*)?$")


@dataclass(frozen=True)
class Parameter:
    """One swept parameter.

    Attributes
    ----------
    name : str
        As written, e.g. ``"pattern.omega"``, ``"R[0,0]"``, ``"R*"`` (the table's column).
    path : tuple
        Keys and list indices from the spec's top level to the value.
    scale : bool
        True for ``KEY*=``: the value at ``path`` is multiplied, not replaced.
    values : tuple of float
    log : bool
        Whether the grid was geometric (the plot's axis is then logarithmic).
    """

    name: str
    path: tuple
    scale: bool
    values: tuple[float, ...]
    log: bool = False


def parse_grid(text: str, what: str = "GRID") -> tuple[tuple[float, ...], bool]:
    """``"0.2:3:60"`` → (60 values, False); ``"0.01:1:5:log"``, ``"0.5"``, ``"1,2,4"``.

    Examples
    --------
    >>> parse_grid("1:3:3")
    ((1.0, 2.0, 3.0), False)
    >>> parse_grid("1:100:3:log")[0]
    (1.0, 10.0, 100.0)
    >>> parse_grid("1,2.5")
    ((1.0, 2.5), False)
    """
    text = str(text).strip()
    parts = text.split(":")
    try:
        if len(parts) == 1:
            vals = tuple(float(v) for v in text.split(","))
            log = False
        elif len(parts) in (3, 4):
            log = len(parts) == 4
            if log and parts[3].strip().lower() != "log":
                raise ParameterError(f"{what} {text!r}: the 4th field may only be 'log'")
            start, stop, count = float(parts[0]), float(parts[1]), parts[2].strip()
            if not count.isdigit() or int(count) < 1:
                raise ParameterError(f"{what} {text!r}: count should be an integer ≥ 1")
            if log and not (start > 0 and stop > 0):
                raise ParameterError(f"{what} {text!r}: a log grid needs start, stop > 0")
            space = np.geomspace if log else np.linspace
            vals = tuple(float(v) for v in space(start, stop, int(count)))
        else:
            raise ValueError
    except ParameterError:
        raise
    except ValueError as e:
        raise ParameterError(
            f"{what} {text!r} is not a grid: use start:stop:count, start:stop:count:log, "
            "a number or a comma list"
        ) from e
    if not all(math.isfinite(v) for v in vals):
        raise ParameterError(f"{what} {text!r} holds a non-finite value")
    return vals, log


def parse_parameter(name: str, grid, base: Mapping) -> Parameter:
    """One parameter from its name (``pattern.omega``, ``R[0,0]``, ``R*``) and grid.

    ``grid`` is a GRID string or a sequence of numbers; the path is checked against
    ``base`` (the spec mapping) so that a typo fails before any design runs.

    Examples
    --------
    >>> spec = {"R": [[1.0]], "pattern": {"kind": "oscillation", "omega": 1.0}}
    >>> parse_parameter("pattern.omega", "1:2:3", spec).path
    ('pattern', 'omega')
    >>> parse_parameter("R*", [0.5, 2.0], spec).scale
    True
    """
    m = _PATH.match(name.strip())
    if m is None:
        raise ParameterError(
            f"--set {name}: not a parameter path; use KEY, KEY.FIELD (pattern.omega, "
            "pattern.0.omega), KEY[i,j] for an entry or KEY* to scale a matrix"
        )
    path: list = [int(s) if s.isdigit() else s for s in m["path"].split(".")]
    if m["index"]:
        path += [int(s) for s in m["index"].replace(" ", "").split(",") if s]
    if isinstance(grid, str):
        values, log = parse_grid(grid, f"--set {name}")
    else:
        values, log = tuple(float(v) for v in np.ravel(grid)), False
        if not values or not all(math.isfinite(v) for v in values):
            raise ParameterError(f"--set {name}: the grid should be non-empty and finite")
    param = Parameter(name.strip(), tuple(path), bool(m["scale"]), values, log)
    _check_path(param, base)
    return param


def _check_path(param: Parameter, base: Mapping) -> None:
    node, trail = base, []
    for k, key in enumerate(param.path):
        here = ".".join(map(str, trail)) or "the spec"
        last = k == len(param.path) - 1
        if isinstance(node, Mapping):
            if key not in node:
                kind = node.get("kind") if node is not base else None
                fields = {f for group in BUILDER_FIELDS.get(kind, ((), ())) for f in group}
                if last and key in fields:  # a builder field the spec left out
                    node = None
                    break
                raise ParameterError(
                    f"--set {param.name}: unknown parameter path: {here} has no key "
                    f"{key!r}; it has {sorted(map(str, node))}"
                    + (f" (fields of {kind}: {sorted(fields)})" if fields else "")
                )
            node = node[key]
        elif isinstance(node, list):
            if not isinstance(key, int) or key >= len(node):
                raise ParameterError(
                    f"--set {param.name}: unknown parameter path: {here} is a list of "
                    f"{len(node)}; index it with 0 … {len(node) - 1}"
                )
            node = node[key]
        else:
            raise ParameterError(
                f"--set {param.name}: unknown parameter path: {here} is the number "
                f"{node!r} and has no {key!r}"
            )
        trail.append(key)
    if param.scale:
        if not _numeric(node):
            raise ParameterError(f"--set {param.name}: {param.name[:-1]} is not numeric")
    elif node is not None and not _is_number(node):
        raise ParameterError(
            f"--set {param.name}: {'.'.join(map(str, param.path))} is "
            f"{'a matrix/list' if isinstance(node, list) else type(node).__name__}, not a "
            f"number; use '{param.name}*=GRID' to scale it or '{param.name}[i,j]=GRID' for "
            "one entry"
        )


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _numeric(v) -> bool:
    if isinstance(v, list):
        return bool(v) and all(_numeric(x) for x in v)
    return _is_number(v)


def _scaled(v, s: float):
    return [_scaled(x, s) for x in v] if isinstance(v, list) else v * s


def apply(base: Mapping, params: Sequence[Parameter], values: Sequence[float]) -> dict:
    """A deep copy of ``base`` with each parameter set to (or scaled by) its value.

    Examples
    --------
    >>> spec = {"R": [[2.0, 0.0], [0.0, 4.0]], "pattern": [{"kind": "constant"}]}
    >>> p = [parse_parameter("R*", "0.5", spec), parse_parameter("R[1,1]", "1", spec)]
    >>> apply(spec, p, (0.5, 1.0))["R"]
    [[1.0, 0.0], [0.0, 1.0]]
    """
    out = copy.deepcopy(dict(base))
    for param, value in zip(params, values, strict=True):
        node = out
        for key in param.path[:-1]:
            node = node[key]
        key = param.path[-1]
        node[key] = _scaled(node[key], value) if param.scale else float(value)
    return out


def grid_points(params: Sequence[Parameter]) -> list[tuple[float, ...]]:
    """The full product grid (the first parameter varies slowest), at most MAX_POINTS.

    Examples
    --------
    >>> spec = {"a": 1.0, "b": 2.0}
    >>> grid_points([parse_parameter("a", "1:2:2", spec), parse_parameter("b", "5", spec)])
    [(1.0, 5.0), (2.0, 5.0)]
    """
    if not params:
        raise ParameterError("a sweep needs at least one parameter (--set PATH=GRID)")
    names = [p.name for p in params]
    if len(set(names)) != len(names):
        raise ParameterError(f"a parameter is set twice: {names}")
    size = math.prod(len(p.values) for p in params)
    if size > MAX_POINTS:
        counts = " × ".join(str(len(p.values)) for p in params)
        raise ParameterError(
            f"the grid has {counts} = {size} points, more than the {MAX_POINTS} a sweep accepts"
        )
    return list(itertools.product(*(p.values for p in params)))
