"""Parameter sweeps: a full, verified design at every point of a grid, on Dask.

Every point is an independent ``pg.design(plant, pattern, X, U, method=..., verify=...)``
(Theorem 2 for a regular plant when ``method="auto"``), run on the engine of
:mod:`patterngen.parallel.engine`. A point whose design is refused (an assumption fails,
(9) has no solution, a self-check fails) is kept as a row with its one-line ``error``; it
never stops the sweep.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from ..errors import ParameterError
from .engine import one_line, open_engine
from .grid import Parameter, apply, grid_points, parse_parameter

__all__ = ["SweepResult", "SweepRow", "parse_parameters", "sweep"]


@dataclass(frozen=True)
class SweepRow:
    """One grid point.

    Attributes
    ----------
    values : tuple of float
        The parameter values, in the order of ``SweepResult.parameters``.
    cost : float
        γ* of the design, NaN when it was refused.
    route : str
        ``result.method`` (``"riccati"``, ``"lmi"``, …), ``""`` when refused.
    accuracy : float
        The design's ``accuracy`` when the DesignResult reports one, else NaN.
    seconds : float
        Wall time of the design on its worker.
    error : str
        ``""``, or the one-line reason the point was refused (``"TypeName: message"``).
    warning : str
        Warnings the design issued (e.g. ConditioningWarning), ``"; "``-joined, or ``""``.
    """

    values: tuple[float, ...]
    cost: float
    route: str
    accuracy: float
    seconds: float
    error: str
    warning: str = ""

    @property
    def ok(self) -> bool:
        """Whether the design at this point succeeded."""
        return not self.error


@dataclass(frozen=True)
class SweepResult:
    """The table of a sweep: one :class:`SweepRow` per grid point, in grid order.

    Attributes
    ----------
    parameters : tuple of Parameter
    rows : tuple of SweepRow
    engine : str
        Where it ran, e.g. ``"Dask LocalCluster, 2 workers"``.
    seconds : float
        Wall time of the whole sweep.
    """

    parameters: tuple[Parameter, ...]
    rows: tuple[SweepRow, ...]
    engine: str
    seconds: float

    @property
    def names(self) -> tuple[str, ...]:
        """The parameter names (the table's first columns)."""
        return tuple(p.name for p in self.parameters)

    @property
    def costs(self) -> list[float]:
        """The costs in grid order (NaN for refused points)."""
        return [r.cost for r in self.rows]

    def records(self) -> list[dict]:
        """One dict per point: the parameters by name, ``cost, route, accuracy, seconds,
        error``; NaN becomes None (what ``--json`` writes)."""

        def clean(v):
            return None if isinstance(v, float) and math.isnan(v) else v

        return [
            {
                **dict(zip(self.names, r.values, strict=True)),
                "cost": clean(r.cost),
                "route": r.route,
                "accuracy": clean(r.accuracy),
                "seconds": r.seconds,
                "error": r.error,
                "warning": r.warning,
            }
            for r in self.rows
        ]

    def to_csv(self) -> str:
        """The table as CSV text (empty fields for NaN), header first."""
        import csv
        import io

        buf = io.StringIO()
        cols = [*self.names, "cost", "route", "accuracy", "seconds", "error", "warning"]
        w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
        w.writeheader()
        for rec in self.records():
            w.writerow({k: ("" if rec[k] is None else _fmt(rec[k])) for k in cols})
        return buf.getvalue()

    def to_json(self) -> str:
        """The records as a JSON array (``null`` for NaN)."""
        return json.dumps(self.records(), indent=1)

    def summary(self) -> str:
        """A readable multi-line summary."""
        ok = [r for r in self.rows if r.ok]
        lines = [
            f"sweep over {' × '.join(f'{p.name} ({len(p.values)})' for p in self.parameters)}"
            f" = {len(self.rows)} points on {self.engine}, {self.seconds:.1f} s",
            f"  designed {len(ok)}, refused {len(self.rows) - len(ok)}",
        ]
        if ok:
            best = min(ok, key=lambda r: r.cost)
            at = ", ".join(f"{n} = {v:.6g}" for n, v in zip(self.names, best.values, strict=True))
            lines.append(f"  lowest cost {best.cost:.10g} at {at}")
        errors = sorted({r.error.split(":")[0] for r in self.rows if r.error})
        if errors:
            lines.append(f"  refusals: {', '.join(errors)}")
        return "\n".join(lines)

    __str__ = summary


def _fmt(v) -> str:
    return repr(v) if isinstance(v, float) else str(v)


def sweep(
    base,
    grid,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    timeout: float | None = None,
    method: str = "auto",
    verify: str = "full",
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Design at every point of a parameter grid, in parallel on Dask.

    Parameters
    ----------
    base : mapping or callable
        A spec mapping (as read from a JSON/TOML spec, :mod:`patterngen.io.spec`) whose values
        the parameters replace; or a picklable callable ``build(**values)`` returning a
        spec mapping, a :class:`patterngen.io.spec.Spec`, or ``(plant, pattern)`` /
        ``(plant, pattern, X, U)``.
    grid : mapping or sequence of str
        ``{name: GRID}`` (GRID a string such as ``"0.2:3.0:60"`` or ``"0.01:1:20:log"``, or a
        sequence of numbers), or ``["pattern.omega=0.2:3:60", "R*=0.1:10:5:log"]``; names
        and GRID syntax as in :mod:`patterngen.parallel.grid` (``pattern.omega``,
        ``pattern.0.omega``, ``KEY``, ``KEY[i,j]``, ``KEY*`` to scale a matrix). For a
        callable ``base`` the names are its keyword arguments. Full product grid, at most
        ``MAX_POINTS`` points.
    workers : int, optional
        LocalCluster size (default ``min(4, cores)``); 0 runs serially in this process.
    scheduler : str, optional
        Address of a running Dask scheduler.
    client : distributed.Client, optional
        A client of your own.
    timeout : float, optional
        Seconds to wait for ``scheduler`` (default 10).
    method, verify : str
        Passed to :func:`patterngen.design` at every point (``verify="full"``, the default,
        also checks each design with the independent ``transient_cost``).
    progress : callable, optional
        ``progress(done, total)``, called in this process as points complete.

    Returns
    -------
    SweepResult

    Raises
    ------
    ParameterError
        A malformed or unknown parameter path or grid, or a grid over ``MAX_POINTS``.
    SchedulerError
        The scheduler cannot be reached.

    Examples
    --------
    >>> import patterngen as pg
    >>> spec = {"A": [[0.0, 1.0], [0.0, 0.0]], "B1": [[0.0, 0.0], [1.0, 0.0]],
    ...         "B2": [[0.0], [1.0]], "C1": [[1.0, 0.0], [0.0, 0.0]], "D1": [[0.0], [1.0]],
    ...         "C2": [[1.0, 0.0]], "D2": [[0.0, 1.0]], "Cp": [[1.0, 0.0]],
    ...         "pattern": {"kind": "oscillation", "omega": 1.0, "amplitudes": [1.0],
    ...                     "phases": [0.0]}}
    >>> res = pg.sweep(spec, {"pattern.omega": "0.5:2:4"}, workers=0)
    >>> len(res.rows), all(r.ok for r in res.rows), res.rows[0].route
    (4, True, 'riccati')
    """
    params = parse_parameters(base, grid)
    points = grid_points(params)
    names = tuple(p.name for p in params)
    tasks = [(base, params, names, v, method, verify) for v in points]
    start = time.perf_counter()
    with open_engine(
        workers=workers, scheduler=scheduler, client=client, timeout=timeout
    ) as engine:
        out = engine.map(_design_point, tasks, progress)
    rows = tuple(
        r if isinstance(r, SweepRow) else SweepRow(v, math.nan, "", math.nan, math.nan, r.message)
        for r, v in zip(out, points, strict=True)
    )
    return SweepResult(tuple(params), rows, engine.description, time.perf_counter() - start)


def parse_parameters(base, grid) -> list[Parameter]:
    if isinstance(grid, str):
        grid = [grid]
    if isinstance(grid, Mapping):
        items = list(grid.items())
    elif isinstance(grid, Sequence):
        items = []
        for s in grid:
            if not isinstance(s, str) or "=" not in s:
                raise ParameterError(
                    f"--set {s!r}: expected PATH=GRID, e.g. pattern.omega=0.2:3:60"
                )
            name, text = s.split("=", 1)
            items.append((name, text))
    else:
        raise ParameterError("grid should be a mapping {name: GRID} or a list of 'PATH=GRID'")
    if callable(base) and not isinstance(base, Mapping):
        out = []
        for name, g in items:
            probe = parse_parameter(name, g, {name: 0.0})  # grid syntax only
            if probe.scale or len(probe.path) != 1:
                raise ParameterError(
                    f"--set {name}: a callable base takes keyword arguments, not paths"
                )
            out.append(probe)
        return out
    if not isinstance(base, Mapping):
        raise ParameterError("base should be a spec mapping or a callable build(**values)")
    return [parse_parameter(name, g, base) for name, g in items]


def _design_point(task) -> SweepRow:
    """One grid point on a worker: build the spec, design, return the row (never raises)."""
    import warnings

    from ..design import design
    from ..io.spec import Spec, spec_from_mapping

    base, params, names, values, method, verify = task
    t0 = time.perf_counter()
    caught: list = []
    try:
        where = ", ".join(f"{n}={v:.6g}" for n, v in zip(names, values, strict=True))
        if callable(base) and not isinstance(base, Mapping):
            built = base(**dict(zip(names, values, strict=True)))
        else:
            built = apply(base, params, values)
        if isinstance(built, Mapping):
            built = spec_from_mapping(built, source=f"SPEC at {where}")
        robust = {}
        if isinstance(built, Spec):
            plant, pattern, X, U = built.plant, built.pattern, built.X, built.U
            robust = {"robust_to": built.robust_to, "robust_weight": built.robust_weight}
        else:
            plant, pattern, X, U = (*built, None, None)[:4]
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = design(plant, pattern, X=X, U=U, method=method, verify=verify, **robust)
    except Exception as e:
        return SweepRow(values, math.nan, "", math.nan, time.perf_counter() - t0, one_line(e))
    said = "; ".join(dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught))
    return SweepRow(
        values,
        float(res.cost),
        res.method,
        _accuracy(res),
        time.perf_counter() - t0,
        "",
        " ".join(said.split()),
    )


def _accuracy(res) -> float:
    """The design's ``accuracy`` (a field being added to DesignResult), NaN when absent."""
    acc = getattr(res, "accuracy", None)
    if acc is None:
        acc = res.details.get("accuracy")
    if acc is None:
        return math.nan
    for attr in ("relative", "value", "cost"):  # an object with one number in it
        if not isinstance(acc, int | float) and hasattr(acc, attr):
            acc = getattr(acc, attr)
    try:
        return float(acc)
    except (TypeError, ValueError):
        return math.nan
