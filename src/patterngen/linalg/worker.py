"""One persistent helper process that runs one array kernel while this process runs another.

The SLICOT binding holds the GIL (two threads gave 0.97–1.02× of sequential at n = 400), so
:func:`patterngen.linalg.care_pair.care_pair` overlaps its two Riccati solves across two
*processes*: this module keeps one helper, started lazily and reused by every later call.

How the helper is started, and why:

* A fresh interpreter (``sys.executable -c …``) through :mod:`subprocess`, not ``fork``:
  forking after OpenBLAS has started its threads can deadlock the child. Not
  :mod:`multiprocessing`'s ``spawn``/``forkserver`` either, which re-import the user's
  ``__main__`` in the child (an unguarded script would run its designs twice) and refuse
  to start from a daemonic process.
* BLAS runs one thread in the helper (``OPENBLAS_NUM_THREADS=1`` and threadpoolctl), as
  the caller does while the helper works: the results are bit-identical to a one-thread
  solve here, and two processes on two cores are not oversubscribed.
* Data goes through the helper's stdin/stdout as pickles (protocol 5). At n = 1600 a CARE
  is ~82 MiB both ways; pickling and the pipe cost 0.09–0.2 s of a ~60 s solve
  (benchmarks/bench_care_pair.py), so shared memory, with its clean-up, is not worth it.
* The helper ignores SIGINT (the caller owns its life), leaves when its stdin closes (so
  it never outlives this process), is closed and reaped at exit, and is forgotten by a
  forked child of this process. A caller interrupted mid-task kills it (the pipe is then
  out of step) and the next call starts a new one.

No helper is used from a daemonic process, from a Dask worker (those already own a core
each), inside the helper itself, or after it failed to start twice; :func:`status` says
why. Whoever calls :func:`run` then computes both halves itself.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import pickle
import select
import subprocess
import sys
import tempfile
import threading
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "ENV",
    "Outcome",
    "WorkerStatus",
    "capture",
    "prestart",
    "run",
    "shutdown",
    "start",
    "status",
]

#: ``0``: never use the helper, ``1``: use it whatever the size; unset or ``auto``: the
#: measured rule of :func:`~patterngen.linalg.care_pair.care_pair`.
ENV = "PATTERNGEN_CARE_WORKERS"
#: Longest wait [s] for a starting helper (it imports numpy, scipy and the SLICOT binding;
#: 0.45–0.56 s measured on the 2-core benchmark machine).
START_TIMEOUT = 120.0
#: After this many failed starts or crashes, the helper is not tried again in this process.
MAX_FAILURES = 2
PROTOCOL = 5
#: The tag of a task handed over through a spool file: ``(SPOOLED, path)``.
SPOOLED = "patterngen-spooled-task"
_SPOOL_DIR = "/dev/shm" if os.access("/dev/shm", os.W_OK) else None
_SRC = str(Path(__file__).resolve().parents[2])  # the directory that holds ``patterngen``
_LOOP = __name__.rsplit(".", 1)[0] + "._worker_loop"  # the helper's side


@dataclass
class Outcome:
    """What one call returned or raised, and the warnings it issued, in order."""

    value: object = None
    error: BaseException | None = None
    warnings: list[Warning] = field(default_factory=list)


@dataclass(frozen=True)
class WorkerStatus:
    """``state`` is ``"stopped"``, ``"starting"``, ``"ready"`` or ``"unavailable"``."""

    state: str
    pid: int | None = None
    reason: str | None = None


def capture(fn: Callable, *args) -> Outcome:
    """Call ``fn(*args)``; record its warnings (all of them) and its exception, if any."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            value, error = fn(*args), None
        except Exception as e:
            value, error = None, e
    msgs = [w.message if isinstance(w.message, Warning) else w.category(w.message) for w in caught]
    return Outcome(value, error, msgs)


class _Helper:
    """The running helper process and its two pipes."""

    def __init__(self) -> None:
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
        env.update(MKL_NUM_THREADS="1", **{ENV: "0"})
        code = f"import sys; sys.path.insert(0, {_SRC!r}); from {_LOOP} import serve; serve()"
        self.proc = subprocess.Popen(
            [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env
        )
        self.ready = False
        self.spool: str | None = None

    def poll_ready(self, timeout: float | None) -> bool:
        """Whether the helper has said it is ready (waiting up to ``timeout`` seconds)."""
        if not self.ready and select.select([self.proc.stdout], [], [], timeout)[0]:
            tag = pickle.load(self.proc.stdout)  # EOFError if it died while starting
            self.ready = tag == ("ready", self.proc.pid)
            if not self.ready:
                raise OSError(f"unexpected greeting {tag!r} from the helper")
        return self.ready

    def send(self, payload: bytes) -> None:
        """Hand over one task: through the pipe when ready, else through a spool file.

        A helper that is still starting does not read its stdin yet, and a pipe holds
        64 KiB: writing ~15 MiB (n = 800) would block this process for the rest of the
        helper's start. A file (in RAM under ``/dev/shm`` where there is one) and its name
        through the pipe do not block; the helper reads and deletes the file.
        """
        if not self.ready:
            fd, self.spool = tempfile.mkstemp(prefix="patterngen-care-", dir=_SPOOL_DIR)
            with os.fdopen(fd, "wb") as fh:
                fh.write(payload)
            payload = pickle.dumps((SPOOLED, self.spool), protocol=PROTOCOL)
        self.proc.stdin.write(payload)
        self.proc.stdin.flush()

    def unspool(self) -> None:
        """Delete a spool file the helper did not read (it died, or was killed)."""
        if self.spool is not None:
            with contextlib.suppress(OSError):
                os.unlink(self.spool)
            self.spool = None

    def close(self, kill: bool = False) -> None:
        try:
            if kill or not self.ready:  # a starting helper holds nothing: no wait for it
                self.proc.kill()
            self.proc.stdin.close()  # the helper leaves its loop on EOF
            self.proc.wait(timeout=5)
        except (OSError, ValueError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait()
        finally:
            self.proc.stdout.close()
            self.unspool()


_lock = threading.Lock()
_helper: _Helper | None = None
_failures: list[str] = []
_IN_HELPER = False


def _forbidden() -> str | None:
    """Why this process must not start a helper, or None."""
    if _IN_HELPER:
        return "this is the helper process"
    mp = sys.modules.get("multiprocessing")
    if mp is not None and mp.current_process().daemon:
        return "this is a daemonic process"
    dask = sys.modules.get("distributed")
    if dask is not None:
        try:
            dask.get_worker()
            return "this is a Dask worker"
        except Exception:
            pass
    if len(_failures) >= MAX_FAILURES:
        return f"the helper failed {len(_failures)} times (last: {_failures[-1]})"
    return None


def status() -> WorkerStatus:
    """The state of this process's helper.

    Examples
    --------
    >>> status().state in ("stopped", "starting", "ready", "unavailable")
    True
    """
    why = _forbidden()
    h = _helper
    if h is not None and h.proc.poll() is None:
        return WorkerStatus("ready" if h.ready else "starting", h.proc.pid)
    return WorkerStatus("unavailable", None, why) if why else WorkerStatus("stopped")


def start() -> _Helper | None:
    """Start the helper if none is running and none is forbidden; do not wait for it."""
    global _helper
    if _helper is not None and _helper.proc.poll() is None:
        return _helper
    _drop(failure="it exited" if _helper is not None and _helper.ready else "could not start")
    if _forbidden() is not None:
        return None
    try:
        _helper = _Helper()
    except (OSError, ValueError, subprocess.SubprocessError) as e:
        _failures.append(f"could not start: {e}")
    return _helper


def _drop(*, failure: str | None = None, kill: bool = False) -> None:
    """Close and reap the helper; count ``failure`` (if it died by itself, or ``kill``)."""
    global _helper
    if _helper is not None:
        if failure is not None and (kill or _helper.proc.poll() is not None):
            _failures.append(failure)
        _helper.close(kill=kill)
        _helper = None


def run(remote: tuple[Callable, tuple], local: tuple[Callable, tuple], *, wait: bool):
    """``remote`` in the helper and ``local`` here, at the same time; two :class:`Outcome`.

    Returns None, having computed nothing, when no helper can be used now: it is forbidden,
    busy with another thread's call, failed, or still starting and ``wait`` is false (it is
    started then, for the next call). With ``wait``, a helper that is still starting gets
    its task through a spool file (:meth:`_Helper.send`) and ``local`` begins at once: the
    helper's start overlaps ``local`` (a thread could not hand the task over meanwhile,
    since ``local``, the SLICOT binding, holds the GIL). A helper that dies mid-task, or
    does not start within :data:`START_TIMEOUT`, is replaced by ``remote`` computed here,
    with a RuntimeWarning if it had been ready.
    """
    if not _lock.acquire(blocking=False):
        return None
    try:
        h = start()
        try:
            if h is None or not (h.poll_ready(0) or wait):
                return None
        except (OSError, EOFError, pickle.UnpicklingError) as e:
            _drop(failure=f"could not start ({e!r})", kill=True)
            return None
        payload = pickle.dumps(remote, protocol=PROTOCOL)
        try:
            try:
                h.send(payload)
                sent = True
            except OSError:  # it died since it was started
                sent = False
            here = capture(local[0], *local[1])
            there = _receive(h, remote) if sent else _lost(h, remote)
        except BaseException:
            _drop(kill=True)  # interrupted mid-task: its pipe is out of step now
            raise
        return there, here
    finally:
        _lock.release()


def prestart() -> None:
    """Start the helper now (without waiting), so that its start overlaps other work."""
    if _lock.acquire(blocking=False):
        try:
            start()
        finally:
            _lock.release()


def _receive(h: _Helper, remote) -> Outcome:
    try:
        if not h.poll_ready(START_TIMEOUT):  # silent for START_TIMEOUT: hung
            return _lost(h, remote)
        there = pickle.load(h.proc.stdout)
    except (OSError, EOFError, pickle.UnpicklingError):
        return _lost(h, remote)
    except Exception:  # an answer that does not unpickle (read whole: the pipe is in step)
        return capture(remote[0], *remote[1])
    h.spool = None  # read and deleted by the helper
    if there is None:  # the helper could not pickle its answer
        return capture(remote[0], *remote[1])
    if there.error is not None:
        there.error.add_note(f"(raised in the CARE helper process, pid {h.proc.pid})")
    return there


def _lost(h: _Helper, remote) -> Outcome:
    """The helper died, or never became ready (silently, then): compute ``remote`` here."""
    if h.proc.poll() is None:  # alive but silent past START_TIMEOUT
        h.proc.kill()
    code = h.proc.wait()
    _drop(failure=f"{'died' if h.ready else 'could not start'} (exit code {code})")
    if h.ready:
        warnings.warn(
            f"the CARE helper process died (exit code {code}); solving its equation here",
            RuntimeWarning,
            stacklevel=4,
        )
    return capture(remote[0], *remote[1])


def shutdown() -> None:
    """Stop the helper (if any) and reap it; the next concurrent call starts a new one."""
    with _lock:
        _drop()


def _forget_after_fork() -> None:
    """In a forked child: the parent's helper is not ours; close our copies of its pipes."""
    global _helper, _lock
    _lock = threading.Lock()
    if _helper is not None:
        for f in (_helper.proc.stdin, _helper.proc.stdout):
            try:
                f.close()
            except OSError:
                pass
        _helper.proc.returncode = 0  # never wait() for another process's child
        _helper = None


def _at_exit() -> None:
    """Stop the helper at interpreter exit, even if a daemon thread is mid-call with it."""
    if _lock.acquire(timeout=1.0):
        try:
            _drop()
        finally:
            _lock.release()
    elif _helper is not None:
        _helper.proc.kill()
        _helper.proc.wait()


atexit.register(_at_exit)
os.register_at_fork(after_in_child=_forget_after_fork)
