"""Two independent Riccati equations at once: the LQR and Kalman equations (47) of one design.

Both are CAREs, or both DAREs for a sampled-data design (``RiccatiProblem.discrete``).

:func:`care_pair` is the one place where a design solves its pair of Riccati equations,
so that how the pair is scheduled (one after the other, or concurrently) is decided here
and nowhere else.

Concurrently means: the first equation is solved in a persistent helper process
(:mod:`patterngen.linalg.worker`) while this process solves the second; one child, started
on first use and reused by every later design. The SLICOT binding holds the GIL, so
threads would not overlap. Both equations are solved with one BLAS thread, on either
path, so the answer does not depend on the schedule: ``P``, ``K``, the residual and the
closed-loop eigenvalues are the same to the last bit whichever path ran.

A design hands each process more than its CARE (``then``): the helper solves (9) with 𝒦
right after 𝒫, this process the 𝒬-part of the Ṽ problem right after 𝒬, so both finish
together. Measured on the 2-core benchmark machine (SLICOT, the oscillator chain, one
BLAS thread, ``python -m benchmarks.bench_care_pair``; medians, load average ~1.2):

* ``care_pair`` alone, helper warm, concurrent / sequential: 0.84 at n = 10 (the spread
  reaches 1.05), 0.65 at 20, 0.55–0.60 from 40 up — see :data:`CONCURRENT_MIN_N`;
* a whole ``pg.design`` against its two ``care()`` one after the other in one process:
  0.58 at n = 200, 0.556 at 800 (the CPU-time ratio, which other users' load does not
  affect: 0.552), and the first design of a process (helper cold) 0.68 at 800, 0.80 at
  400, 2.2 at 200 — see :data:`COLD_START_MIN_N`; n = 1600: benchmarks/RESULTS.md.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import backends, worker
from .riccati import RiccatiSolution, care, dare

__all__ = [
    "COLD_START_MIN_N",
    "CONCURRENT_MIN_N",
    "CareProblem",
    "Later",
    "RiccatiProblem",
    "care_pair",
    "prestart",
]

#: Below this state dimension the pair is solved one after the other. The measured
#: crossover is below it (at n = 10 the concurrent pair takes 0.84 of the sequential one,
#: with repetitions up to 1.05; at 20, 0.65 [0.61, 0.94]); below 20 the saving is under
#: 2 ms per design, not worth a second process.
CONCURRENT_MIN_N = 20
#: From this size a pair is handed to a helper that is still starting (0.45–0.56 s
#: measured: a fresh interpreter importing numpy, scipy, SLICOT and patterngen). It gets
#: its equation through a spool file, so its start overlaps this process's solve; the
#: measured first design of a process is 0.80 of sequential at n = 400 and 2.2 at 200.
#: Below it the first pair of a process runs sequentially (the second starts the helper,
#: the third uses it).
COLD_START_MIN_N = 400


@dataclass(frozen=True, eq=False)
class RiccatiProblem:
    """The data of one (CARE) ``AᵀP + PA − (PB + S)R⁻¹(BᵀP + Sᵀ) + Q = 0``, or with
    ``discrete`` of one (DARE); see :func:`~patterngen.linalg.care` and
    :func:`~patterngen.linalg.dare`."""

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray | None = None
    S: np.ndarray | None = None
    name: str = "CARE"
    discrete: bool = False
    rtol: float = 1e-9

    def solve(self, backend: str = "auto") -> RiccatiSolution:
        """Solve and verify this equation with :func:`care` or :func:`dare` (``rtol``)."""
        solver = dare if self.discrete else care
        return solver(
            self.A, self.B, self.Q, self.R, self.S, backend=backend, rtol=self.rtol, name=self.name
        )


#: The 0.1 name.
CareProblem = RiccatiProblem


@dataclass(frozen=True, eq=False)
class Later:
    """What a ``then`` callable of :func:`care_pair` returned, or the exception it raised.

    The exception is kept, not raised, so that the caller raises it where the sequential
    code would have: after both equations' own errors.
    """

    value: object = None
    error: BaseException | None = None

    def get(self):
        """The value, or raise the stored exception."""
        if self.error is not None:
            raise self.error
        return self.value


def _later(then, sol: RiccatiSolution) -> Later | None:
    if then is None:
        return None
    try:
        return Later(then(sol))
    except Exception as e:  # kept for the caller (Later.get)
        return Later(error=e)


def _solve_then(
    problem: RiccatiProblem, backend: str, then
) -> tuple[RiccatiSolution, Later | None]:
    sol = problem.solve(backend)
    return sol, _later(then, sol)


def care_pair(
    first: RiccatiProblem,
    second: RiccatiProblem,
    *,
    backend: str = "auto",
    concurrent: bool | None = None,
    then: tuple[Callable | None, Callable | None] | None = None,
) -> (
    tuple[RiccatiSolution, RiccatiSolution] | tuple[RiccatiSolution, RiccatiSolution, Later, Later]
):
    """Solve two independent CAREs, concurrently when that pays; each is verified by :func:`care`.

    Parameters
    ----------
    first, second : RiccatiProblem
        The two equations; ``first`` goes to the helper process on the concurrent path.
    backend : {"auto", "scipy", "slicot", "sign"}
        The back end of both solves (see :func:`care`); a fallback to scipy stays inside
        :func:`care`, in whichever process it happens.
    concurrent : bool, optional
        ``True``: use the helper process whatever the size; ``False``: one after the
        other in this process. By default the environment variable
        ``PATTERNGEN_CARE_WORKERS`` decides (``0`` or ``1`` as False or True), and
        without it the size: concurrent from :data:`CONCURRENT_MIN_N` states up. Where no
        helper can run (a daemonic process, a Dask worker, a failed start) the pair is
        solved sequentially, silently — with one RuntimeWarning per process if
        ``concurrent=True`` asked for it; :func:`patterngen.linalg.worker.status` says why.
    then : (callable or None, callable or None), optional
        Work that needs only one of the solutions: ``then[i](solution_i)`` runs right
        after equation ``i``, in the process that solved it (so the helper does more than
        its CARE, and the two processes finish together). Each must be picklable (a
        module-level function or a :func:`functools.partial` of one). Its result, or its
        exception, comes back as a :class:`Later`.

    Returns
    -------
    (RiccatiSolution, RiccatiSolution) or (RiccatiSolution, RiccatiSolution, Later, Later)
        The solutions of ``first`` and ``second``, bit-identical on both paths (both are
        solved with one BLAS thread), and with ``then`` the two :class:`Later` (None for
        a side without one).

    Raises
    ------
    RiccatiError
        As :func:`care` would, for ``first`` before ``second``: the same type and message
        on both paths. Warnings (e.g. :class:`~patterngen.errors.RiccatiFallbackWarning`)
        reach the caller as warnings, those of ``first`` first.

    Examples
    --------
    >>> one = RiccatiProblem(np.eye(1), np.eye(1), np.zeros((1, 1)))
    >>> [float(s.P[0, 0]) for s in care_pair(one, one)]
    [2.0, 2.0]
    >>> a, b = care_pair(one, one, concurrent=True)  # the first in the helper process
    >>> float(a.P[0, 0]), bool(np.array_equal(a.P, b.P))
    (2.0, True)
    """
    t1, t2 = (None, None) if then is None else then
    mode = _mode(concurrent)
    n = max(first.A.shape[0], second.A.shape[0])
    with _one_blas_thread():
        outcomes = None
        if mode is True or (mode is None and n >= CONCURRENT_MIN_N and _worth_a_helper(n)):
            # A helper still starting (~0.5 s) gets the equation alone, and ``then[0]``
            # runs here afterwards: the two processes still finish together.
            warm = worker.status().state == "ready"
            outcomes = worker.run(
                (_solve_then, (first, backend, t1 if warm else None)),
                (_solve_then, (second, backend, t2)),
                wait=mode is True or n >= COLD_START_MIN_N,
            )
            if mode is True and worker.status().state == "unavailable":
                _warn_once_unavailable()
        if outcomes is not None:
            (a, la), (b, lb) = _replay(*outcomes)
            if not warm:  # then[0] was kept here
                la = _later(t1, a)
        else:
            a, b = first.solve(backend), second.solve(backend)
            la, lb = _later(t1, a), _later(t2, b)
    return (a, b) if then is None else (a, b, la, lb)


def prestart(n: int) -> None:
    """Start the helper now if a pair of size ``n`` would use it while it is still
    starting (its start then overlaps the caller's work before :func:`care_pair`; a
    design calls this on entry)."""
    if _mode(None) is not False and n >= COLD_START_MIN_N:
        worker.prestart()


_small_pairs = 0


def _worth_a_helper(n: int) -> bool:
    """Below COLD_START_MIN_N the first pair of a process does not start a helper (a
    one-design script or CLI call would only pay its start); from the second on it does,
    and the pairs after that use it."""
    global _small_pairs
    if n >= COLD_START_MIN_N or worker.status().state in ("starting", "ready"):
        return True
    _small_pairs += 1
    return _small_pairs > 1


def _mode(concurrent: bool | None) -> bool | None:
    if concurrent is not None:
        return bool(concurrent)
    value = os.environ.get(worker.ENV, "").strip().lower()
    if value in ("", "auto"):
        return None
    if value in ("0", "1"):
        return value == "1"
    raise ValueError(f"{worker.ENV} should be 0, 1 or auto, got {value!r}")


def _replay(first: worker.Outcome, second: worker.Outcome):
    """Issue the warnings and raise the error as the sequential path would have."""
    for outcome in (first, second):
        for message in outcome.warnings:
            warnings.warn(message, stacklevel=2)  # where care() puts its own: this module
        if outcome.error is not None:
            raise outcome.error
    sol, later = first.value
    return (_frozen(sol), later), second.value


def _frozen(sol: RiccatiSolution) -> RiccatiSolution:
    """Unpickled arrays are read-only already; make sure, as :func:`care` promises."""
    for a in (sol.P, sol.K, sol.closed_loop_eigenvalues, sol.R_tilde):
        if a is None:
            continue
        if a.flags.writeable:
            a.setflags(write=False)
    return sol


_warned = False


def _warn_once_unavailable() -> None:
    global _warned
    if not _warned:
        _warned = True
        why = worker.status().reason
        warnings.warn(
            f"care_pair(concurrent=True): no helper process ({why}); solving sequentially",
            RuntimeWarning,
            stacklevel=3,
        )


def _one_blas_thread():
    """Limit every loaded BLAS to one thread (:func:`.backends.one_blas_thread`)."""
    return backends.one_blas_thread()
