"""``patterngen simulate``: what a design does, as a CSV file and a plot, without Python.

Part of the command line (with :mod:`patterngen.cli`, the only modules that read files or
print). The linear plant of the SPEC and a controller (a file from ``design --save``, or
the SPEC's optimal design) are simulated exactly (:func:`~patterngen.simulate.simulate_linear`)
under the impulses ``--impulse T:W1,...``; the predicted steady state (11) after each
impulse is drawn dashed when the controller is admissible (Definition 1). Two files are
written atomically into ``--out DIR`` after the run succeeded: ``response.csv`` (columns
``t``, the plant states ``x[i]``, the controller states, ``u[l]``, ``y[k]``, ``z[i]``,
``p[j]``) and ``response.png`` (:func:`patterngen.plotting.simulation_figure`).
"""

from __future__ import annotations

import io
import math
import sys
from pathlib import Path

import numpy as np

from .output import UsageError, command, png_bytes, prepare_out, write_files

__all__ = ["MAX_SAMPLES", "SIMULATE_HELP", "add_parser", "cmd_simulate", "parse_impulse"]

#: Largest number of samples ``--t-end/--dt`` may ask for.
MAX_SAMPLES = 1_000_000
#: Default number of steps when ``--dt`` is not given.
DEFAULT_STEPS = 2000

SIMULATE_HELP = """\
Simulate the linear plant of SPEC in closed loop with a controller, exactly (one matrix
exponential), under impulses w(t) = w_o δ(t − T), and write DIR/response.csv and
DIR/response.png (outputs p and y, input u, the predicted steady state (11) dashed).
  --impulse T:W1,...,Wn   an impulse at time T of the plant's input w (n = n_w
                          entries, in the plant's units of w); repeatable
  --controller FILE       .json, .mat or .npz (as 'design --save' writes); without it
                          the optimal design of SPEC ('patterngen design SPEC') is used
  --t-end T, --dt DT      samples 0, DT, ..., T (default DT = T/2000; DT is shortened
                          slightly when T is not a multiple of it)
"""


def add_parser(sub) -> None:
    """The ``simulate`` subcommand."""
    summary = "simulate a controller on the SPEC's plant: response.csv and response.png"
    s = command(sub, "simulate", summary, SIMULATE_HELP)
    s.add_argument("spec", help="JSON, TOML or .mat spec (as for 'patterngen design')")
    s.add_argument(
        "--controller",
        metavar="FILE",
        help="controller A, B, C, D (y to u): .json, .mat or .npz; default: the optimal design",
    )
    s.add_argument(
        "--impulse",
        dest="impulses",
        action="append",
        required=True,
        metavar="T:W1,W2,...",
        help="impulse w_o δ(t − T); repeatable, e.g. --impulse 0:1,0 --impulse 10:0,-0.5",
    )
    s.add_argument("--t-end", type=float, required=True, metavar="T", help="final time [s]")
    s.add_argument("--dt", type=float, metavar="DT", help="sample step (default T/2000)")
    s.add_argument("--out", required=True, metavar="DIR", help="output directory")
    s.set_defaults(func=cmd_simulate)


def parse_impulse(text: str, n_w: int) -> tuple[float, np.ndarray]:
    """``"T:W1,...,Wn"`` → ``(T, w_o)`` with ``n == n_w`` (one-line UsageError otherwise).

    Examples
    --------
    >>> parse_impulse("2.5:1,-0.5", 2)
    (2.5, array([ 1. , -0.5]))
    """
    where = f"--impulse {text!r}"
    head, sep, tail = text.partition(":")
    if not sep:
        raise UsageError(f"{where}: expected T:W1,...,W{n_w} (time, colon, {n_w} numbers)")
    try:
        tk = float(head)
        w = np.array([float(v) for v in tail.split(",")], dtype=float)
    except ValueError as e:
        raise UsageError(f"{where}: expected T:W1,...,W{n_w} of numbers ({e})") from e
    if not (math.isfinite(tk) and np.all(np.isfinite(w))):
        raise UsageError(f"{where}: the time and the entries should be finite")
    if w.size != n_w:
        raise UsageError(
            f"{where}: w_o has {w.size} entries, the plant's input w has n_w = {n_w} "
            f"(give T:W1,...,W{n_w})"
        )
    return tk, w


def time_grid(t_end: float, dt: float | None) -> np.ndarray:
    """Samples ``0 … t_end``, uniform, the step at most ``dt`` (one-line errors)."""
    if not (math.isfinite(t_end) and t_end > 0):
        raise UsageError(f"--t-end should be a finite time > 0, got {t_end:g}")
    if dt is None:
        dt = t_end / DEFAULT_STEPS
    if not (math.isfinite(dt) and 0 < dt <= t_end):
        raise UsageError(f"--dt should be > 0 and at most --t-end = {t_end:g}, got {dt:g}")
    steps = math.ceil(t_end / dt * (1 - 1e-12))
    if steps + 1 > MAX_SAMPLES:
        raise UsageError(
            f"--t-end {t_end:g} with --dt {dt:g} gives {steps + 1} samples; at most "
            f"{MAX_SAMPLES} (raise --dt)"
        )
    return np.linspace(0.0, t_end, steps + 1)


def cmd_simulate(args) -> int:
    """``patterngen simulate``: see :data:`SIMULATE_HELP`."""
    from ..design import design
    from ..errors import AdmissibilityError
    from ..simulate import simulate_linear
    from .files import load_spec, read_controller

    t = time_grid(args.t_end, args.dt)
    spec = load_spec(args.spec)
    plant, pattern = spec.plant, spec.pattern
    imps = [parse_impulse(text, plant.n_w) for text in args.impulses]
    for text, (tk, _) in zip(args.impulses, imps, strict=True):
        if not 0 <= tk <= t[-1]:
            raise UsageError(f"--impulse {text!r}: time {tk:g} lies outside [0, {t[-1]:g}]")
    out = Path(args.out)
    prepare_out(out)
    if args.controller is None:
        res = design(
            plant, pattern, X=spec.X, U=spec.U, robust_to=spec.robust_to,
            robust_weight=spec.robust_weight,
        )  # fmt: skip
        controller, X, where = res.controller, res.X, "the optimal design of SPEC"
        print(f"note: no --controller: simulating {where} (γ* = {res.cost:.6g})", file=sys.stderr)
    else:
        controller, X, where = read_controller(args.controller), spec.X, args.controller
    try:
        sim = simulate_linear(plant, controller, t, impulses=imps, pattern=pattern, X=X)
    except AdmissibilityError as e:  # no target (11) to draw: simulate all the same
        print(f"note: no steady state (11) drawn: {e}", file=sys.stderr)
        sim = simulate_linear(plant, controller, t, impulses=imps)
    from ..plotting import simulation_figure

    names = f"{len(imps)} impulse(s), controller {where}"
    fig = simulation_figure(sim, plant, title=f"patterngen simulate {args.spec}: {names}")
    files = {"response.csv": _csv(sim), "response.png": png_bytes(fig)}
    written = write_files(out, files)
    peak = float(np.max(np.abs(sim.x))) if sim.x.size else 0.0
    print(
        f"simulated t = 0 … {t[-1]:g} s ({t.size} samples, step {t[1] - t[0]:.4g} s), "
        f"{names}; max |x| = {peak:.4g}"
    )
    for seg in sim.targets:
        rho = ", ".join(f"{v:.6g}" for v in seg.rho_o)
        print(f"  steady state (11) from t = {seg.t_k:g}: ρ_o = [{rho}]")
    for p in written:
        print(f"  wrote {p}")
    return 0


def _csv(sim) -> bytes:
    """``response.csv``: a header of signal names, one row per sample (``%.12g``)."""
    signals = sim.signals
    data = np.column_stack([sim.t, *signals.values()])
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", fmt="%.12g", header=",".join(["t", *signals]), comments="")
    return buf.getvalue().encode("utf-8")
