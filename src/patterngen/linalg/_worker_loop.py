"""The helper process's side of :mod:`patterngen.linalg.worker` (run as its main loop)."""

from __future__ import annotations

import os
import pickle
import signal
import sys

from . import worker


def serve() -> None:  # pragma: no cover - runs in the helper process
    """Read ``(fn, args)`` from stdin, write ``worker.capture(fn, *args)`` back, until EOF."""
    worker._IN_HELPER = True
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # stray prints of a library go to stderr, never into the pipe
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the caller owns this process's life
    from threadpoolctl import threadpool_limits

    from . import backends, riccati  # noqa: F401  (imported before the first task)

    backends.slicot_binding()
    threadpool_limits(1)
    inp = sys.stdin.buffer

    def reply(obj) -> None:
        try:
            data = pickle.dumps(obj, protocol=worker.PROTOCOL)
        except Exception:  # an unpicklable answer: the caller computes it itself
            data = pickle.dumps(None)
        out.write(data)
        out.flush()

    try:
        reply(("ready", os.getpid()))
        while True:
            try:
                task = pickle.load(inp)
            except EOFError:
                return
            if task[0] == worker.SPOOLED:  # handed over while this process was starting
                with open(task[1], "rb") as fh:
                    task = pickle.load(fh)
                os.unlink(fh.name)
            fn, args = task
            reply(worker.capture(fn, *args))
    except OSError:  # BrokenPipeError: the caller has gone, and so do we
        return
