"""care_pair: the concurrent path gives the sequential path's answer to the last bit.

The reference is the sequential path (and care() itself, one BLAS thread), computed in
this process; the concurrent path solves the first equation in the helper process of
patterngen.linalg.worker. The paths are forced explicitly, at small n, so the tests do not
depend on the measured crossover.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import signal
import sys
import tempfile
import threading
import time
import types
import warnings

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

import patterngen as pg
from conftest import weighted
from patterngen.errors import RiccatiError, RiccatiFallbackWarning
from patterngen.linalg import care_pair as pair_module
from patterngen.linalg import worker
from patterngen.linalg.care_pair import CareProblem, care_pair
from patterngen.systems.chain import oscillator_chain


@pytest.fixture(autouse=True)
def _fresh_worker_state(monkeypatch):
    monkeypatch.delenv(worker.ENV, raising=False)
    yield
    worker._failures.clear()
    pair_module._warned = False


@pytest.fixture(scope="module", autouse=True)
def _stop_helper_after_module():
    yield
    worker.shutdown()


def random_pair(seed: int, n: int, m: int = 2, p: int = 2):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) / np.sqrt(n) - 0.5 * np.eye(n)  # a well-posed CARE
    B, C = rng.standard_normal((n, m)), rng.standard_normal((p, n))
    S = 0.1 * rng.standard_normal((n, m)) if seed % 2 else None
    return (
        CareProblem(A, B, C.T @ C + np.eye(n), None, S, "random LQR"),
        CareProblem(A.T, C.T, B @ B.T + np.eye(n), 2.0 * np.eye(p), None, "random Kalman"),
    )


def assert_same(a, b):
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.P, y.P)
        assert np.array_equal(x.K, y.K)
        assert np.array_equal(x.closed_loop_eigenvalues, y.closed_loop_eigenvalues)
        assert x.residual == y.residual and x.backend == y.backend
        assert not x.P.flags.writeable and not x.K.flags.writeable


def children() -> list[tuple[int, str]]:
    """(pid, state) of this process's child processes, zombies included."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == os.getpid():
                out.append((int(d), fields[0]))
    return out


@pytest.mark.parametrize("backend", ["auto", "scipy", "sign"])
@pytest.mark.parametrize(("seed", "n"), [(0, 3), (1, 12), (2, 30), (3, 70)])
def test_concurrent_is_bit_identical_to_sequential(backend, seed, n):
    first, second = random_pair(seed, n)
    concurrent = care_pair(first, second, backend=backend, concurrent=True)
    assert worker.status().state == "ready"
    assert_same(concurrent, care_pair(first, second, backend=backend, concurrent=False))
    with threadpool_limits(1):  # and both are what care() gives with one BLAS thread
        assert_same(concurrent, (first.solve(backend), second.solve(backend)))


def _weighted(plant, seed=3):
    """The plant with non-identity weights and both cross terms (a regular plant)."""
    rng = np.random.default_rng(seed)
    Su = np.diag(rng.uniform(0.5, 2.0, plant.n_u))
    Sy = np.diag(rng.uniform(0.1, 1.0, plant.n_y))
    Kc = 0.1 * rng.standard_normal((plant.n_u, plant.n))
    Lc = 0.1 * rng.standard_normal((plant.n, plant.n_y))
    return weighted(plant, Su, Sy, Kc, Lc @ Sy)  # B1 += Lc Sy D2, as benchmarks/suite.py


@pytest.mark.parametrize("weighted", [False, True])
def test_a_design_is_bit_identical_on_both_paths(monkeypatch, weighted):
    """(9) runs after 𝒫 in the helper, the 𝒬-part of the Ṽ problem after 𝒬 here."""
    plant, pattern = oscillator_chain(20)
    plant = _weighted(plant) if weighted else plant
    results = {}
    for flag in ("0", "1"):
        monkeypatch.setenv(worker.ENV, flag)
        results[flag] = pg.design(plant, pattern)
    a, b = results["0"], results["1"]
    assert worker.status().state == "ready"  # the helper did take part
    assert a.cost == b.cost and a.residuals == b.residuals
    assert np.array_equal(a.X, b.X) and np.array_equal(a.U, b.U)
    for key in ("P", "Q", "K", "F", "Y", "V", "W"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    for key in "ABCD":
        assert np.array_equal(getattr(a.controller, key), getattr(b.controller, key))


def test_the_environment_variable_switches_the_path(monkeypatch):
    worker.shutdown()
    first, second = random_pair(4, 80)  # above CONCURRENT_MIN_N, below COLD_START_MIN_N
    monkeypatch.setenv(worker.ENV, "0")
    care_pair(first, second)
    assert worker.status().state == "stopped"  # sequential: no helper started
    monkeypatch.setenv(worker.ENV, "1")
    care_pair(first, second)
    assert worker.status().state == "ready"
    monkeypatch.setenv(worker.ENV, "2")
    with pytest.raises(ValueError, match="PATTERNGEN_CARE_WORKERS should be 0, 1 or auto"):
        care_pair(first, second)


def test_auto_is_sequential_below_the_crossover():
    worker.shutdown()
    first, second = random_pair(5, pair_module.CONCURRENT_MIN_N - 1)
    care_pair(first, second)
    assert worker.status().state == "stopped"


def _outcome(pair, concurrent):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            care_pair(*pair, concurrent=concurrent)
            error = None
        except RiccatiError as e:
            error = (type(e), str(e))
    return error, [(w.category, str(w.message)) for w in caught]


BAD = CareProblem(np.eye(2), np.zeros((2, 1)), np.eye(2), name="unstabilizable")
GOOD = CareProblem(-np.eye(2), np.ones((2, 1)), np.eye(2), name="fine")
OTHER_BAD = CareProblem(2 * np.eye(3), np.zeros((3, 1)), np.eye(3), name="also bad")


@pytest.mark.parametrize(
    "pair",
    [(BAD, GOOD), (GOOD, BAD), (BAD, OTHER_BAD), (OTHER_BAD, BAD)],
    ids=["first fails", "second fails", "both fail", "both fail, swapped"],
)
def test_errors_and_warnings_reach_the_caller_as_on_the_sequential_path(pair):
    sequential = _outcome(pair, False)
    assert sequential[0] is not None and sequential[0][0] is RiccatiError
    assert _outcome(pair, True) == sequential


def test_a_warning_in_the_helper_is_a_warning_here():
    # A RiccatiFallbackWarning issued in the helper (after its CARE, through ``then``; a
    # module-level callable, so that the helper can unpickle it) arrives as on the
    # sequential path: same category, same message, in order (whatever the SLICOT build
    # does with the search-found CARE of the next test).
    warn = functools.partial(warnings.warn, category=RiccatiFallbackWarning)
    outcomes = []
    for concurrent in (False, True):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            care_pair(GOOD, GOOD, concurrent=concurrent, then=(warn, None))
        outcomes.append([(w.category, str(w.message)) for w in caught])
    assert worker.status().state == "ready"
    assert outcomes[0] == outcomes[1] and [c for c, _ in outcomes[0]] == [RiccatiFallbackWarning]


def test_a_fallback_warning_in_the_helper_is_a_warning_here():
    # a badly scaled CARE on which SLICOT misses rtol and scipy does not (found by search)
    rng = np.random.default_rng(99)
    A, B, C = rng.standard_normal((6, 6)), rng.standard_normal((6, 1)), rng.standard_normal((2, 6))
    t = 10.0 ** rng.uniform(-3, 3, 6)
    hard = CareProblem(A * t[:, None] / t[None, :], B * t[:, None], (C / t).T @ (C / t))
    sequential = _outcome((hard, GOOD), False)
    if not any(c is RiccatiFallbackWarning for c, _ in sequential[1]):
        pytest.skip("this installation's SLICOT solves the case without falling back")
    assert _outcome((hard, GOOD), True) == sequential
    with pytest.warns(RiccatiFallbackWarning, match="falling back to scipy"):
        a = care_pair(hard, GOOD, concurrent=True)
    assert a[0].backend == "scipy"


def test_no_processes_leak_over_many_calls():
    first, second = random_pair(6, 10)
    pids = set()
    for _ in range(40):
        care_pair(first, second, concurrent=True)
        pids.add(worker.status().pid)
    assert len(pids) == 1  # one helper, reused
    assert [pid for pid, _ in children()] == [pids.pop()]
    worker.shutdown()
    assert children() == [] and worker.status().state == "stopped"


def test_a_helper_killed_between_calls_is_replaced():
    first, second = random_pair(7, 10)
    ref = care_pair(first, second, concurrent=False)
    care_pair(first, second, concurrent=True)
    old = worker.status().pid
    os.kill(old, signal.SIGKILL)
    time.sleep(0.1)
    assert_same(care_pair(first, second, concurrent=True), ref)
    assert worker.status().pid not in (None, old) and old not in dict(children())


def test_a_helper_dying_mid_task_costs_a_warning_not_the_answer():
    care_pair(GOOD, GOOD, concurrent=True)

    def kill_helper():
        os.kill(worker.status().pid, signal.SIGKILL)
        return "here"

    with pytest.warns(RuntimeWarning, match="helper process died"):
        there, here = worker.run((time.sleep, (0.5,)), (kill_helper, ()), wait=True)
    assert (there.value, there.error, here.value) == (None, None, "here")  # sleep ran here
    assert children() == []


def test_an_interrupt_mid_task_stops_the_helper():
    care_pair(GOOD, GOOD, concurrent=True)

    def interrupted():
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        worker.run((time.sleep, (5.0,)), (interrupted, ()), wait=True)
    assert children() == [] and worker.status().state == "stopped"
    assert_same(care_pair(GOOD, GOOD, concurrent=True), care_pair(GOOD, GOOD, concurrent=False))


def test_an_unpicklable_answer_is_computed_here():
    there, here = worker.run((threading.Lock, ()), (len, ("ab",)), wait=True)
    assert here.value == 2 and type(there.value) is type(threading.Lock())


@pytest.mark.parametrize("executable", ["/nonexistent/python", "/bin/false"])
def test_a_helper_that_cannot_start_means_sequential(monkeypatch, executable):
    worker.shutdown()
    monkeypatch.setattr(sys, "executable", executable)
    first, second = random_pair(8, 70)
    ref = care_pair(first, second, concurrent=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # auto: silent
        for _ in range(3):
            assert_same(care_pair(first, second), ref)
    worker._failures.clear()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(6):
            assert_same(care_pair(first, second, concurrent=True), ref)
    assert [str(w.message)[:40] for w in caught] == [  # asked for: said once, when given up
        "care_pair(concurrent=True): no helper pr"
    ]
    assert worker.status().state == "unavailable"
    assert "failed 2 times (last: could not start" in worker.status().reason
    assert children() == []


def test_a_dask_worker_solves_sequentially(monkeypatch):
    worker.shutdown()
    fake = types.ModuleType("distributed")
    fake.get_worker = lambda: object()
    monkeypatch.setitem(sys.modules, "distributed", fake)
    assert worker.status() == worker.WorkerStatus("unavailable", None, "this is a Dask worker")
    first, second = random_pair(9, 70)
    care_pair(first, second)
    assert children() == []


def _status_in_this_process():
    first, second = random_pair(10, 70)
    care_pair(first, second)  # auto, above the crossover
    return worker.status(), multiprocessing.current_process().daemon


def test_a_daemonic_process_solves_sequentially():
    with multiprocessing.get_context("spawn").Pool(1) as pool:  # pool workers are daemons
        status, daemonic = pool.apply(_status_in_this_process)
    assert daemonic and status.state == "unavailable"
    assert status.reason == "this is a daemonic process"


def spool_files():
    return [
        f for f in os.listdir(worker._SPOOL_DIR or tempfile.gettempdir()) if "patterngen-care-" in f
    ]


@pytest.fixture
def private_spool(tmp_path, monkeypatch):
    """The spool directory of this test alone: another process on the machine (a second
    test run, another user's design) may have its own spool file in the shared one."""
    monkeypatch.setattr(worker, "_SPOOL_DIR", str(tmp_path))


@pytest.mark.usefixtures("private_spool")
def test_a_starting_helper_gets_its_task_through_a_spool_file_without_a_wait():
    first, second = random_pair(9, 120)  # 0.1 MiB: more than a pipe holds
    ref = care_pair(first, second, concurrent=False)
    worker.shutdown()
    worker.prestart()
    assert worker.status().state == "starting"
    t = time.perf_counter()
    there, here = worker.run((time.sleep, (0.0,)), (time.perf_counter, ()), wait=True)
    assert here.value - t < 0.3  # local began at once, not after the helper's ~1 s start
    assert there.error is None and worker.status().state == "ready"
    worker.shutdown()
    worker.prestart()
    assert_same(care_pair(first, second, concurrent=True), ref)  # through the spool file
    assert spool_files() == []


@pytest.mark.usefixtures("private_spool")
def test_a_spool_file_is_removed_when_the_helper_dies_before_reading_it():
    worker.shutdown()
    worker.prestart()

    pid = worker.status().pid

    def kill_starting_helper():
        assert spool_files() != []
        os.kill(pid, signal.SIGKILL)
        return "here"

    there, here = worker.run((len, ("abc",)), (kill_starting_helper, ()), wait=True)
    assert (there.value, here.value) == (3, "here")  # computed here instead
    assert spool_files() == [] and pid not in dict(children())  # reaped


def test_every_patterngen_error_survives_the_pipe_with_its_attributes():
    import pickle

    from patterngen import errors

    e = errors.RegulatorInfeasibleError("no solution", residual=0.5)
    e.add_note("a note")
    back = pickle.loads(pickle.dumps(e))
    assert (type(back), str(back), back.residual, back.__notes__) == (
        errors.RegulatorInfeasibleError,
        "no solution",
        0.5,
        ["a note"],
    )
    s = errors.StabilizabilityError("bad", assumption="3(ii)", matrix="(A, B2)", mode=1j)
    back = pickle.loads(pickle.dumps(s))
    assert (back.assumption, back.matrix, back.mode, str(back)) == ("3(ii)", "(A, B2)", 1j, "bad")
    for cls in vars(errors).values():
        if isinstance(cls, type) and issubclass(cls, errors.PatterngenError):
            x = cls.__new__(cls, "message")
            x.args = ("message",)
            assert type(pickle.loads(pickle.dumps(x))) is cls


def test_a_regulator_error_in_the_helper_is_raised_as_the_sequential_path_raises_it(monkeypatch):
    plant, pattern = oscillator_chain(30, stride=5)
    bad = pg.GeneralizedPlant(  # Π on p = 0·x: (9) has no solution
        A=plant.A, B1=plant.B1, B2=plant.B2, C1=plant.C1, D1=plant.D1, C2=plant.C2,
        D2=plant.D2, Cp=np.zeros_like(plant.Cp), Dp=plant.Dp,
    )  # fmt: skip
    raised = []
    for flag in ("1", "0"):
        monkeypatch.setenv(worker.ENV, flag)
        with pytest.raises(pg.errors.RegulatorInfeasibleError) as info:
            pg.design(bad, pattern)
        raised.append((str(info.value), info.value.residual))
    assert raised[0] == raised[1]


def test_a_small_first_pair_starts_no_helper_and_the_second_does(monkeypatch):
    worker.shutdown()
    monkeypatch.setattr(pair_module, "_small_pairs", 0)
    n = max(pair_module.CONCURRENT_MIN_N, 30)
    assert n < pair_module.COLD_START_MIN_N
    first, second = random_pair(10, n)
    ref = care_pair(first, second, concurrent=False)
    assert_same(care_pair(first, second), ref)
    assert worker.status().state == "stopped"  # a one-design process pays no start
    assert_same(care_pair(first, second), ref)
    assert worker.status().state in ("starting", "ready")  # ready for the third


def test_a_starting_helper_is_not_waited_for_at_shutdown():
    worker.shutdown()
    worker.prestart()
    pid = worker.status().pid
    t = time.perf_counter()
    worker.shutdown()
    assert time.perf_counter() - t < 0.2 and pid not in dict(children())  # killed, reaped
