"""Design specs: a mapping of named matrices (from JSON, TOML, …) into plant, pattern, (X, U).

A spec gives the plant in one of two forms, never both:

* the generalized plant (1): ``A, B1, B2, C1, D1, C2, D2``;
* the LQG weights, in python-control's conventions (:meth:`GeneralizedPlant.from_lqg`):
  ``A, B, C, Q, R`` (``N`` optional) for ``z'z = x'Qx + 2x'Nu + u'Ru`` and ``QN, RN``
  (``G``, ``NN`` optional) for the noises.

and the pattern as ``Lam`` (with ``Pi`` optional) or by name, ``pattern = {kind =
"oscillation", omega = 1.2, amplitudes = [1, 1], phases = [0, 1.5708]}`` (or ``constant``,
``ramp``, ``jordan``, or a list of such blocks combined block-diagonally;
:mod:`patterngen.io.patterns`), plus either ``X, U`` or ``Cp`` (with ``Pi`` or a
``pattern`` that has one; ``Dp`` optional). The optional key ``dt`` (python-control's
meaning: a sampling period > 0, or ``true``) makes the plant and the pattern
discrete-time; it is 0 (continuous) when absent. ``Lam`` is then the discrete Λ itself; a
named pattern is the continuous one sampled, Λ_d = e^{ΛT} (as :func:`patterngen.c2d`
does), which needs a numeric ``dt``. The optional ``y_names`` and ``u_names`` (lists of
n_y and n_u strings) name the measurements and inputs, e.g. in an exported C header.
Reading files is the command line's job; this module turns the mapping it read into
validated objects, and every problem into one-line errors.

The optional ``robust_to`` (a list of tables with keys ``A``, ``B2``, ``C2`` and
optionally ``name``: uncertainty directions, :mod:`patterngen.design.theorem2.robust`) and
``robust_weight`` (a number ≥ 0) make the design robust.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import DimensionError
from ..problem.pattern import TargetPattern
from ..problem.plant import GeneralizedPlant
from ..timebase import is_discrete, validate_dt
from .patterns import pattern_from_spec

__all__ = ["GENERALIZED_KEYS", "LQG_KEYS", "Spec", "spec_from_mapping"]

#: The generalized plant (1), all required.
GENERALIZED_KEYS = ("A", "B1", "B2", "C1", "D1", "C2", "D2")
#: The LQG form: required first, optional after.
LQG_REQUIRED = ("A", "B", "C", "Q", "R", "QN", "RN")
LQG_KEYS = (*LQG_REQUIRED, "N", "G", "NN")
#: Keys shared by both forms.
COMMON_KEYS = (
    "Cp", "Dp", "Lam", "Pi", "X", "U", "pattern", "dt", "y_names", "u_names", "robust_to",
    "robust_weight",
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class Spec:
    """A validated design spec.

    Attributes
    ----------
    plant : GeneralizedPlant
    pattern : TargetPattern
    X, U : ndarray or None
        The regulator solution (9) when the spec gives one.
    form : str
        ``"generalized"`` or ``"lqg"``: how the spec gave the plant.
    source : str
        Where the spec came from, for messages.
    y_names, u_names : tuple of str or None
        The names of the measurements y[k] and inputs u[l], when the spec gives them.
    robust_to : tuple of Direction or None
        The uncertainty directions of ``robust_to``, validated against the plant.
    robust_weight : float or None
    """

    plant: GeneralizedPlant
    pattern: TargetPattern
    X: np.ndarray | None
    U: np.ndarray | None
    form: str
    source: str = "SPEC"
    y_names: tuple[str, ...] | None = None
    u_names: tuple[str, ...] | None = None
    robust_to: tuple | None = None
    robust_weight: float | None = None


def spec_from_mapping(data: Mapping, source: str = "SPEC") -> Spec:
    """Validate a spec mapping; see the module docstring for its keys.

    Raises
    ------
    DimensionError
        For unknown, missing or mixed keys (one line naming them), and, from the plant and
        pattern constructors, for malformed matrices.

    Examples
    --------
    >>> s = spec_from_mapping({"A": [[0.0]], "B": [[1.0]], "C": [[1.0]], "Q": [[1.0]],
    ...     "R": [[1.0]], "QN": [[1.0]], "RN": [[0.01]], "Lam": [[0.0]], "Cp": [[1.0]],
    ...     "Pi": [[1.0]]})
    >>> s.form, s.plant.n_w, s.plant.n_z
    ('lqg', 2, 2)
    """
    if not isinstance(data, Mapping):
        raise DimensionError(f"{source} should hold an object of named matrices")
    gen = [k for k in GENERALIZED_KEYS[1:] if k in data]
    lqg = [k for k in LQG_KEYS[1:] if k in data]
    if gen and lqg:
        raise DimensionError(
            f"{source}: mixes generalized-plant keys {gen} with LQG keys {lqg}; give the plant "
            f"either as {list(GENERALIZED_KEYS)} or as {list(LQG_REQUIRED)} (N, G, NN optional)"
        )
    form = "lqg" if lqg else "generalized"
    plant_keys = LQG_KEYS if lqg else GENERALIZED_KEYS
    known = set(plant_keys) | set(COMMON_KEYS)
    unknown = sorted(set(data) - known, key=str)
    if unknown:
        raise DimensionError(f"{source}: unknown key(s) {unknown}; known keys are {sorted(known)}")
    named = "pattern" in data
    if named and ("Lam" in data or "Pi" in data):
        both = [k for k in ("Lam", "Pi") if k in data]
        raise DimensionError(
            f"{source}: gives the pattern both by name ('pattern') and as {both}; give one"
        )
    required = (*(LQG_REQUIRED if lqg else GENERALIZED_KEYS), *(() if named else ("Lam",)))
    missing = [k for k in required if k not in data]
    if missing:
        raise DimensionError(
            f"{source}: missing matrix/matrices {missing}"
            + ("" if named or "Lam" not in missing else " (or a named 'pattern')")
        )
    dt = validate_dt(data.get("dt", 0.0), f"{source}: dt")
    pattern = (
        _named_pattern(data["pattern"], dt, source)
        if named
        else TargetPattern(data["Lam"], data.get("Pi"), dt=dt)
    )
    if "X" not in data and "U" not in data and not (pattern.Pi is not None and "Cp" in data):
        raise DimensionError(
            f"{source}: give either X and U, or Cp and Pi (Dp optional)"
            + (" (this pattern block has no Π: give its values/direction)" if named else "")
        )
    extra = {"Cp": data.get("Cp"), "Dp": data.get("Dp"), "dt": dt}
    if lqg:
        plant = GeneralizedPlant.from_lqg(
            data["A"],
            data["B"],
            data["C"],
            Q=data["Q"],
            R=data["R"],
            N=data.get("N"),
            G=data.get("G"),
            QN=data["QN"],
            RN=data["RN"],
            NN=data.get("NN"),
            **extra,
        )
    else:
        plant = GeneralizedPlant(**{k: data[k] for k in GENERALIZED_KEYS}, **extra)
    names = {
        key: _names(data.get(key), count, f"{source}: {key}")
        for key, count in (("y_names", plant.n_y), ("u_names", plant.n_u))
    }
    robust_to, robust_weight = _robust(plant, data, source)
    return Spec(
        plant, pattern, data.get("X"), data.get("U"), form, source, **names,
        robust_to=robust_to, robust_weight=robust_weight,
    )  # fmt: skip


def _names(value, count: int, where: str) -> tuple[str, ...] | None:
    """A list of ``count`` strings (or None when absent), else a one-line DimensionError."""
    if value is None:
        return None
    if isinstance(value, str) or not isinstance(value, list | tuple):
        raise DimensionError(f"{where} should be a list of {count} strings, got {value!r}")
    bad = [v for v in value if not isinstance(v, str)]
    if bad:
        raise DimensionError(f"{where} should hold strings, got {bad[0]!r}")
    if len(value) != count:
        raise DimensionError(f"{where} has {len(value)} names, the plant has {count} signals")
    return tuple(value)


def _robust(plant, data, source: str):
    """``(robust_to, robust_weight)`` of a spec, validated (one-line errors)."""
    from ..problem.uncertainty import validate_directions

    directions = data.get("robust_to")
    if directions is not None:
        directions = validate_directions(plant, directions, source=f"{source}: robust_to") or None
    weight = data.get("robust_weight")
    if weight is not None:
        ok = isinstance(weight, (int, float)) and not isinstance(weight, bool)
        if not ok or not weight >= 0:
            raise DimensionError(f"{source}: robust_weight should be a number ≥ 0, got {weight!r}")
        if directions is None:
            raise DimensionError(f"{source}: robust_weight needs robust_to (the directions)")
        weight = float(weight)
    return directions, weight


def _named_pattern(block, dt, source: str) -> TargetPattern:
    """A named pattern; in a discrete spec the continuous one sampled, Λ_d = e^{ΛT}."""
    pattern = pattern_from_spec(block, f"{source}: pattern")
    if not is_discrete(dt):
        return pattern
    if dt is True:
        raise DimensionError(
            f"{source}: a named pattern in a discrete-time spec is sampled as e^{{ΛT}}, which "
            "needs a numeric dt (the sampling period), not dt = true; or give Lam itself"
        )
    return TargetPattern(sla.expm(pattern.Lam * dt), pattern.Pi, dt=dt)  # exact sampling
