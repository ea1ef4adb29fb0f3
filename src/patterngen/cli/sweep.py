"""``patterngen sweep``: the command line's writer of a parameter sweep.

Part of the command line (with :mod:`patterngen.cli`, the only modules that read files or
print). Every output file is written only after the whole computation succeeded, each
atomically (a temporary file in DIR, then ``os.replace``), and only the files named here
are touched in DIR.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from .output import command, png_bytes, prepare_out, write_files

__all__ = ["SWEEP_HELP", "Progress", "add_parser", "cmd_sweep"]

SWEEP_HELP = """\
Design at every point of a parameter grid (each a full, verified pg.design), in parallel
on Dask. --set PATH=GRID, repeatable (several make the full product grid, at most 10^4
points):
  PATH   pattern.omega        a field of a named pattern (pattern.0.omega in a list of
                              blocks, pattern.phases.1 for a list element)
         KEY                  a scalar key of the spec
         KEY[i,j]             one entry of matrix KEY, e.g. 'R[0,0]=0.1:1:5'
         KEY*                 the whole matrix KEY scaled, e.g. 'R*=0.01:1:20:log'
  GRID   start:stop:count     linspace;  start:stop:count:log  geomspace (start, stop > 0)
         x  or  x1,x2,...     one value or a list
Writes DIR/sweep.csv (one row per point: the parameters, cost, route, accuracy,
seconds, error, warning; a refused point keeps its one-line error), DIR/sweep.png (cost
against the parameter) and, with --json, DIR/sweep.json (also printed on stdout).
"""


def add_parser(sub) -> None:
    """The ``sweep`` subcommand."""
    s = command(sub, "sweep", "designs over a parameter grid, in parallel on Dask", SWEEP_HELP)
    s.add_argument("spec", help="JSON or TOML spec (as for 'patterngen design')")
    s.add_argument(
        "--set",
        dest="sets",
        action="append",
        required=True,
        metavar="PATH=GRID",
        help="a swept parameter, e.g. pattern.omega=0.2:3.0:60 or 'R*=0.01:1:20:log'",
    )
    where = s.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        metavar="K",
        help="LocalCluster of K worker processes (default min(4, cores)); 0: serial",
    )
    where.add_argument(
        "--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://host:8786"
    )
    s.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="how long to wait for --scheduler (default 10)",
    )
    from ..design import METHODS

    s.add_argument("--method", default="auto", choices=METHODS, help="design route at every point")
    s.add_argument("--verify", default="full", choices=("structure", "full"))
    s.add_argument("--out", required=True, metavar="DIR", help="output directory")
    s.add_argument("--json", action="store_true", help="also write sweep.json and print it")
    s.set_defaults(func=cmd_sweep)


class Progress:
    """A progress bar on stderr: redrawn in place on a terminal, else a line every 10 %."""

    def __init__(self, what: str, width: int = 30) -> None:
        self.what, self.width, self.start = what, width, time.perf_counter()
        self.tty = sys.stderr.isatty()
        self.shown = -1

    def __call__(self, done: int, total: int) -> None:
        step = int(10 * done / max(total, 1))
        if not self.tty and step == self.shown and done != total:
            return
        self.shown = step
        fill = round(self.width * done / max(total, 1))
        bar = "#" * fill + "-" * (self.width - fill)
        line = f"[{bar}] {done}/{total} {self.what} {time.perf_counter() - self.start:6.1f} s"
        end = "\n" if (not self.tty or done == total) else ""
        print(("\r" if self.tty else "") + line, end=end, file=sys.stderr, flush=True)


def cmd_sweep(args) -> int:
    """``patterngen sweep``: see :data:`SWEEP_HELP`."""
    from ..parallel import dask_available, sweep
    from ..parallel.grid import grid_points
    from ..parallel.sweep import parse_parameters
    from .files import read_mapping as _read_mapping

    base = _read_mapping(args.spec, "SPEC")
    out = Path(args.out)
    params = parse_parameters(base, args.sets)  # bad --set: one-line error before any work
    total = len(grid_points(params))
    prepare_out(out)
    workers = args.workers
    if workers is not None and workers < 0:
        raise ValueError(f"--workers should be ≥ 0, got {workers}")
    if not dask_available() and not args.scheduler and workers != 0:
        print(
            f"note: dask.distributed is not installed: running the {total} points serially "
            "in this process (pip install 'patterngen[sweep]' for parallel runs)",
            file=sys.stderr,
            flush=True,
        )
        workers = 0
    res = sweep(
        base,
        args.sets,
        workers=workers,
        scheduler=args.scheduler,
        timeout=args.timeout,
        method=args.method,
        verify=args.verify,
        progress=Progress("points"),
    )
    from ..plotting import sweep_figure

    files = {"sweep.csv": res.to_csv().encode(), "sweep.png": png_bytes(sweep_figure(res))}
    if args.json:
        files["sweep.json"] = (res.to_json() + "\n").encode()
    written = write_files(out, files)
    if args.json:
        print(json.dumps(res.records()))
    else:
        print(res.summary())
        for p in written:
            print(f"  wrote {p}")
    return 0
