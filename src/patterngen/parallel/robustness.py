"""Monte Carlo robustness: the designed controller, fixed, on N sampled (perturbed) plants.

For every plant ``sample_plant(rng)`` the closed loop with the design's controller is
evaluated by the independent :func:`patterngen.transient_cost` (which runs the
admissibility test (3) of :func:`patterngen.check_admissible`) and by three measures
that stay defined when the loop is no longer admissible:

* ``mode_drift`` — ``max |λ − μ|`` over the r slowest closed-loop modes λ, each matched
  to an eigenvalue μ of Λ (linear assignment): 0 when the Λ modes are kept exactly;
* ``pattern_rate`` — the real part, with its sign, of the one of those r modes farthest
  from the imaginary axis (> 0: the pattern grows, < 0: it dies out, at that rate);
* ``pattern_error`` — the **observed steady-state pattern error**: after an impulse
  ``w_o δ(t)`` from rest, the pattern output p(t) = Cp x + Dp u on the window
  ``[t_s, t_s + t_w]`` is fitted by least squares with the pattern family ``Π e^{Λt} ρ``
  (2) over all ρ; the error is ``‖p − Π e^{Λt} ρ_fit‖ / ‖p‖`` (Frobenius over the
  window's samples). ``t_s = SETTLE / σ`` with σ the nominal design's slowest transient
  decay rate (e^{-SETTLE} of a nominal transient remains: its floor on the nominal plant),
  ``t_w`` two periods of Λ's slowest oscillation (or ``t_s / 4`` when Λ has none). Without
  Cp, p := x and Π := X (the state pattern).

A perturbed plant generally moves the Λ modes of the loop (the pattern generator of (48)
is driven by the innovations, which no longer vanish on the nominal pattern), so
Definition 1 fails and the transient cost γ, which only an admissible loop has, is NaN;
``mode_drift``, ``pattern_rate`` and ``pattern_error`` then say by how much.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment

from .engine import one_line, open_engine

__all__ = ["RobustnessResult", "RobustnessSample", "robustness"]

#: The window starts when a nominal transient has decayed to e^{-SETTLE}.
SETTLE = 12.0
#: Samples in the fitting window.
WINDOW_SAMPLES = 200


@dataclass(frozen=True)
class RobustnessSample:
    """The fixed controller on one sampled plant (see the module docstring).

    Attributes
    ----------
    index : int
    admissible : bool
        Definition 1 (eq. (3)) holds for this plant.
    condition : str
        The failing condition of (3) (``"pattern modes"``, ``"spectrum"``, …) or ``""``.
    cost : float
        The transient cost γ (NaN when not admissible).
    transient_stable : bool
        Every mode but the r slowest has negative real part.
    mode_drift, pattern_rate, pattern_error : float
    error : str
        ``""``, or why this sample could not be evaluated (e.g. the sampler raised).
    """

    index: int
    admissible: bool
    condition: str
    cost: float
    transient_stable: bool
    mode_drift: float
    pattern_rate: float
    pattern_error: float
    error: str = ""


@dataclass(frozen=True)
class RobustnessResult:
    """A Monte Carlo robustness study: samples, the nominal reference, and summaries.

    Attributes
    ----------
    samples : tuple of RobustnessSample
    nominal_cost : float
        The design's γ* (the cost the controller has on the plant it was designed for).
    nominal_pattern_error : float
        ``pattern_error`` on the nominal plant (the floor of the measure).
    impulse : ndarray
        The ``w_o`` of the pattern-error runs.
    window : tuple of float
        ``(t_s, t_s + t_w)``.
    engine : str
    seconds : float
    """

    samples: tuple[RobustnessSample, ...]
    nominal_cost: float
    nominal_pattern_error: float
    impulse: np.ndarray
    window: tuple[float, float]
    engine: str
    seconds: float

    def fraction(self, field: str) -> float:
        """Fraction of evaluated samples with ``field`` true (``"admissible"``, …)."""
        ok = [s for s in self.samples if not s.error]
        return sum(bool(getattr(s, field)) for s in ok) / max(len(ok), 1)

    def quantiles(self, field: str, q=(0.05, 0.5, 0.95)) -> dict[float, float]:
        """Quantiles of a numeric field over the samples where it is finite (NaN if none)."""
        v = np.array([getattr(s, field) for s in self.samples], dtype=float)
        v = v[np.isfinite(v)]
        return {float(p): (float(np.quantile(v, p)) if v.size else math.nan) for p in q}

    def to_dict(self) -> dict:
        """The summary as plain numbers (what the formation demo writes to summary.json)."""

        def clean(d):
            return {f"q{round(100 * k):02d}": (None if math.isnan(v) else v) for k, v in d.items()}

        return {
            "samples": len(self.samples),
            "failed": sum(bool(s.error) for s in self.samples),
            "fraction_admissible": self.fraction("admissible"),
            "fraction_transient_stable": self.fraction("transient_stable"),
            "nominal_cost": self.nominal_cost,
            "nominal_pattern_error": self.nominal_pattern_error,
            "cost": clean(self.quantiles("cost")),
            "pattern_error": clean(self.quantiles("pattern_error")),
            "mode_drift": clean(self.quantiles("mode_drift")),
            "pattern_rate": clean(self.quantiles("pattern_rate")),
            "window": list(self.window),
        }

    def records(self) -> list[dict]:
        """One dict per sample."""
        return [{f.name: getattr(s, f.name) for f in fields(s)} for s in self.samples]

    def headline(self) -> str:
        """One line: N, admissible and stable fractions."""
        adm, stable = 100 * self.fraction("admissible"), 100 * self.fraction("transient_stable")
        return (
            f"{len(self.samples)} sampled plants: admissible {adm:.0f} %, "
            f"transient stable {stable:.0f} %"
        )

    def summary(self) -> str:
        """A readable multi-line summary."""

        def q(field, fmt=".3g"):
            d = self.quantiles(field)
            return " / ".join(f"{v:{fmt}}" for v in d.values())

        lines = [
            f"robustness on {self.engine}, {self.seconds:.1f} s: {self.headline()}",
            f"  nominal cost {self.nominal_cost:.6g}; cost (admissible) 5/50/95 %: {q('cost')}",
            f"  steady-state pattern error 5/50/95 %: {q('pattern_error')} "
            f"(nominal {self.nominal_pattern_error:.2g})",
            f"  pattern-mode drift 5/50/95 %: {q('mode_drift')}; rate: {q('pattern_rate')}",
        ]
        failed = [s for s in self.samples if s.error]
        if failed:
            lines.append(f"  {len(failed)} sample(s) failed, e.g. {failed[0].error}")
        return "\n".join(lines)

    __str__ = summary


def robustness(
    result,
    sample_plant: Callable,
    samples: int = 100,
    client=None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    seed: int = 0,
    impulse=None,
    progress: Callable[[int, int], None] | None = None,
) -> RobustnessResult:
    """Evaluate ``result``'s controller, unchanged, on ``samples`` plants ``sample_plant(rng)``.

    Parameters
    ----------
    result : DesignResult
        The design; its controller, pattern and X are kept fixed.
    sample_plant : callable
        ``sample_plant(rng) -> GeneralizedPlant`` with ``rng`` a ``numpy.random.Generator``
        (one independent stream per sample, from ``seed``: the same plants wherever they
        run). Must be picklable (module-level function, ``functools.partial``, or a
        lambda, which Dask pickles by value).
    samples : int
    client : distributed.Client, optional
        Run on this client; otherwise ``workers`` / ``scheduler`` as for
        :func:`patterngen.sweep` (``workers=0``: serially in this process).
    seed : int
    impulse : (n_w,) array_like, optional
        ``w_o`` of the pattern-error runs; default the unit input that moves ρ_o most
        (the top right singular vector of the design's W, ρ_o = W w_o (31)).
    progress : callable, optional
        ``progress(done, total)``.

    Returns
    -------
    RobustnessResult

    Examples
    --------
    >>> import patterngen as pg
    >>> from patterngen.examples import double_integrator
    >>> res = pg.design(*double_integrator())
    >>> rob = pg.robustness(res, lambda rng: res.plant, samples=3, workers=0)
    >>> rob.fraction("admissible"), abs(rob.samples[0].cost - res.cost) < 1e-9 * res.cost
    (1.0, True)
    """
    if not isinstance(samples, int) or samples < 1:
        raise ValueError(f"samples should be an integer ≥ 1, got {samples!r}")
    W = np.asarray(result.W, dtype=float)
    if impulse is None:
        _, _, Vt = np.linalg.svd(W)
        impulse = Vt[0]
    w_o = np.asarray(impulse, dtype=float).reshape(result.plant.n_w)
    window = _window(result)
    ctrl = result.controller
    fixed = ((ctrl.A, ctrl.B, ctrl.C, ctrl.D), result.pattern, result.X, w_o, window)
    nominal = _evaluate((-1, None, None, fixed, result.plant))
    streams = np.random.SeedSequence(seed).spawn(samples)
    tasks = [(k, sample_plant, streams[k], fixed, None) for k in range(samples)]
    start = time.perf_counter()
    with open_engine(workers=workers, scheduler=scheduler, client=client) as engine:
        out = engine.map(_evaluate, tasks, progress)
    rows = tuple(
        s if isinstance(s, RobustnessSample) else _failed(k, s.message) for k, s in enumerate(out)
    )
    return RobustnessResult(
        rows,
        float(result.cost),
        nominal.pattern_error,
        w_o,
        window,
        engine.description,
        time.perf_counter() - start,
    )


def _failed(k: int, message: str) -> RobustnessSample:
    nan = math.nan
    return RobustnessSample(k, False, "", nan, False, nan, nan, nan, message)


def _window(result) -> tuple[float, float]:
    """``(t_s, t_s + t_w)`` of the pattern-error fit (module docstring)."""
    poles = np.asarray(result.closed_loop_poles)
    r = result.pattern.r
    transient = poles[np.argsort(-poles.real)][r:]
    sigma = -float(transient[0].real) if transient.size else 1.0
    t_s = SETTLE / max(sigma, 1e-6)
    freqs = np.abs(np.linalg.eigvals(result.pattern.Lam).imag)
    freqs = freqs[freqs > 1e-9]
    t_w = 2 * 2 * np.pi / freqs.min() if freqs.size else t_s / 4
    return float(t_s), float(t_s + t_w)


def _evaluate(task) -> RobustnessSample:
    """One sampled plant (on a worker): admissibility, cost, drift, pattern error."""
    from ..analysis import closed_loop, transient_cost

    k, sampler, stream, fixed, plant = task
    ctrl, pattern, X, w_o, (t_s, t_e) = fixed
    try:
        if plant is None:
            plant = sampler(np.random.default_rng(stream))
        tc = transient_cost(plant, pattern, ctrl)
        rep = tc.admissibility
        cl = closed_loop(plant, ctrl)
        eigs = np.linalg.eigvals(cl.A)
        eigs = eigs[np.argsort(-eigs.real, kind="stable")]
        r = pattern.r
        slow, rest = eigs[:r], eigs[r:]
        lam = pattern.eigenvalues()
        D = np.abs(slow[:, None] - lam[None, :])
        i, j = linear_sum_assignment(D)
        drift = float(D[i, j].max())
        rate = float(slow.real[np.argmax(np.abs(slow.real))])
        scale = max(1.0, float(np.linalg.norm(cl.A, 1)))
        stable = bool(rest.size == 0 or rest[0].real < -1e-9 * scale)
        err = _pattern_error(cl, pattern, X, w_o, t_s, t_e)
    except Exception as e:
        return _failed(k, one_line(e))
    cost = tc.cost if tc.cost is not None else math.nan
    return RobustnessSample(k, rep.admissible, rep.condition, float(cost), stable, drift, rate, err)


def _pattern_error(cl, pattern, X, w_o, t_s, t_e) -> float:
    """Relative least-squares distance of p on [t_s, t_e] from {Π e^{Λt} ρ} (module doc)."""
    if cl.H is not None and pattern.Pi is not None:
        H, Pi = cl.H, pattern.Pi
    else:  # the state pattern: p := x, Π := X
        H, Pi = np.eye(cl.n, cl.A.shape[0]), np.asarray(X, dtype=float)
    ts = np.linspace(t_s, t_e, WINDOW_SAMPLES)
    dt = ts[1] - ts[0]
    z = sla.expm(cl.A * t_s) @ (cl.B @ w_o)  # x_cl(t_s) after w_o δ(t) from rest
    step, estep = sla.expm(cl.A * dt), sla.expm(pattern.Lam * dt)
    p = np.empty((ts.size, H.shape[0]))
    G = np.empty((ts.size, H.shape[0], pattern.r))  # Π e^{Λ(t − t_s)}
    E = np.eye(pattern.r)
    for m in range(ts.size):
        if not np.all(np.isfinite(z)):
            return math.inf
        p[m], G[m] = H @ z, Pi @ E
        z, E = step @ z, E @ estep
    A_ls, b_ls = G.reshape(-1, pattern.r), p.reshape(-1)
    rho, *_ = np.linalg.lstsq(A_ls, b_ls, rcond=None)
    size = float(np.linalg.norm(b_ls))
    if size == 0.0:
        return math.nan
    return float(np.linalg.norm(A_ls @ rho - b_ls)) / size
