"""The ``patterngen`` command line: the only module that reads files or prints.

    patterngen design SPEC [--method riccati|lmi|state-feedback] [--verify structure|full] [--json]
                                (a SPEC with "dt": T > 0 is designed in discrete time)
    patterngen design SPEC --baseline regulator|separation [--json]
    patterngen cost SPEC --controller CTRL.json [--json]
    patterngen check SPEC
    patterngen demo [cart-pendulum | double-integrator] [--out DIR]
    patterngen demo formation [--agents N] [--out DIR]
    patterngen sweep SPEC --set PATH=GRID [--set ...] [--workers K | --scheduler ADDR]
                     --out DIR [--json]

Every error is one line ``error: ...`` on stderr and exit status 2, never a traceback
(set ``PATTERNGEN_DEBUG=1`` to see one).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np

from . import __version__
from .analysis import transient_cost
from .cli_output import png_bytes, prepare_out, write_files
from .cli_sweep import add_sweep_parser
from .design import METHODS, DesignResult, baseline, design
from .design.baselines import KINDS as BASELINES
from .errors import DimensionError, PatterngenError
from .pattern import TargetPattern
from .spec import Spec, spec_from_mapping

__all__ = ["load_spec", "main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse prints usage + 2 lines)
        raise _UsageError(f"{message} (see '{self.prog} --help')")


class _UsageError(Exception):
    pass


def load_spec(path: str | Path) -> Spec:
    """Read a JSON or TOML design spec (keys: :mod:`patterngen.spec`) into a :class:`Spec`."""
    return spec_from_mapping(_read_mapping(path, "SPEC"), source=f"SPEC {path}")


def _read_mapping(path, what: str) -> dict:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise DimensionError(f"cannot read {what} file {path}: {e.strerror or e}") from e
    try:
        data = tomllib.loads(text) if p.suffix.lower() == ".toml" else json.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
        kind = "TOML" if p.suffix.lower() == ".toml" else "JSON"
        raise DimensionError(f"{what} file {path} is not valid {kind}: {e}") from e
    if not isinstance(data, dict):
        raise DimensionError(f"{what} file {path} should hold an object of named matrices")
    return data


def _matrix(M) -> list:
    return np.asarray(M, dtype=float).tolist()


def result_to_json(res: DesignResult) -> dict:
    """The ``--json`` object of ``patterngen design``."""
    C = res.controller
    out = {
        "method": res.method,
        "dt": res.plant.dt,
        "cost": res.cost,
        "accuracy": res.accuracy if np.isfinite(res.accuracy) else None,
        "X": _matrix(res.X),
        "U": _matrix(res.U),
        "Y": _matrix(res.Y),
        "V": _matrix(res.V),
        "K": None if res.K is None else _matrix(res.K),
        "F": None if res.F is None else _matrix(res.F),
        "W": _matrix(res.W),
        "Z": _matrix(res.Z),
        "Vtilde": _matrix(res.Vtilde),
        "controller": {
            "A": _matrix(C.A),
            "B": _matrix(C.B),
            "C": _matrix(C.C),
            "D": _matrix(C.D),
            "states": list(C.state_labels),
        },
        "closed_loop_poles": [[float(z.real), float(z.imag)] for z in res.closed_loop_poles],
        "residuals": {k: float(v) for k, v in res.residuals.items()},
        "verification": res.verification,
    }
    out.update({k: float(v) for k, v in res.details.items()})
    if res.xu is not None:
        out["xu"] = _xu_json(res.xu)
    return out


def _xu_json(rep) -> dict:
    """The Problem 1 report (``--xu optimal``) as JSON."""
    return {
        "dimension": rep.dimension,
        "symmetries": rep.symmetries,
        "cost": rep.cost,
        "cost_min_norm": rep.cost_min_norm,
        "gradient_norm": rep.gradient_norm,
        "unbounded": rep.unbounded,
        "radius": rep.radius,
        "refused": list(rep.refused),
        "theta": _matrix(np.atleast_2d(rep.theta))[0],
        "starts": [
            {
                "kind": s.kind,
                "cost": s.cost,
                "iterations": s.iterations,
                "gradient_norm": s.gradient_norm,
                "on_box": s.on_box,
                "theta0": [float(v) for v in s.theta0],
                "theta": [float(v) for v in s.theta],
            }
            for s in rep.starts
        ],
    }


def _cmd_design(args) -> int:
    if args.baseline is not None and args.method not in ("auto", "riccati"):
        raise _UsageError(
            f"--baseline {args.baseline} cannot be combined with --method {args.method}: "
            "a baseline is a fixed (non-optimal) controller of the form (48)"
        )
    spec = load_spec(args.spec)
    plant, pattern, X, U = spec.plant, spec.pattern, spec.X, spec.U
    if args.baseline is not None:
        res = baseline(plant, pattern, X=X, U=U, kind=args.baseline, verify=args.verify)
    else:
        res = design(plant, pattern, X=X, U=U, method=args.method, verify=args.verify, xu=args.xu)
    if args.json:
        print(json.dumps(result_to_json(res)))
    else:
        print(res.summary())
    return 0


def _cmd_cost(args) -> int:
    spec = load_spec(args.spec)
    plant, pattern, X = spec.plant, spec.pattern, spec.X
    ctrl = _read_mapping(args.controller, "controller")
    tc = transient_cost(plant, pattern, ctrl, X=X)
    finite = tc.cost is not None and math.isfinite(tc.cost)
    out = {
        "cost": tc.cost if finite else None,
        "admissible": tc.admissible,
        "infinite": tc.cost is not None and not finite,
        "reason": tc.reason,
    }
    if args.json:
        print(json.dumps(out))
    elif finite:
        print(f"transient cost gamma = {tc.cost:.10g} (controller is admissible)")
    else:
        print(f"transient cost undefined or infinite: {tc.reason}")
    return 0


def _cmd_check(args) -> int:
    spec = load_spec(args.spec)
    X = spec.X
    print(spec.plant.assumptions(None if X is None else np.asarray(X, dtype=float)))
    return 0


class _DefaultOut(str):
    """The --out default: ``demo-out``, except ``demo-formation`` for ``demo formation``."""


def _cmd_demo(args) -> int:
    formation_only = {"--agents": args.agents, "--scaling-max": args.scaling_max}
    if args.name != "formation":
        given = [k for k, v in formation_only.items() if v is not None]
        if args.workers is not None:
            given.append("--workers")
        if given:
            raise _UsageError(f"{', '.join(given)} apply to 'demo formation' only")
    if args.name == "formation":
        from .cli_sweep import demo_formation

        out = "demo-formation" if isinstance(args.out, _DefaultOut) else args.out
        return demo_formation(
            Path(out),
            agents=6 if args.agents is None else args.agents,
            workers=2 if args.workers is None else args.workers,
            scaling_max=400 if args.scaling_max is None else args.scaling_max,
        )
    if args.name == "cart-pendulum":
        return _demo_cart_pendulum(Path(args.out))
    return _demo_double_integrator()


#: The PNG resolution of the demo figures [dots per inch].
DEMO_DPI = 110
#: GIF playback rate: the animation has 5 frames per simulated second, played at 2x.
GIF_FPS = 10


def _demo_cart_pendulum(out: Path) -> int:
    """Section V of the paper: Figs. 3–7, an animated GIF and summary.json in ``out``.

    Everything is computed and drawn first; the seven files are then written, each
    atomically (:mod:`patterngen.cli_output`); nothing else in ``out`` is touched.
    """
    import tempfile
    import time

    start = time.perf_counter()
    prepare_out(out)
    steps = 6

    def step(k: int, message: str) -> None:
        print(
            f"[{k}/{steps} {time.perf_counter() - start:5.1f} s] {message}",
            file=sys.stderr,
            flush=True,
        )

    step(1, "Fig. 3: designing and simulating the six patterns of Table I")
    from .reproduce import cart_pendulum as rc

    f3 = rc.fig3()
    step(2, "Figs. 4/5: replanning, optimal (Y, V) vs the (Y, V) = (0, 0) regulator, ħ_x = 100, 3")
    rp = rc.replanning()
    step(3, "Figs. 6/7: nonlinear plant (50), linear (48) vs the Hopf generator (54)")
    na = rc.nonlinear_augmentation()
    step(4, "drawing fig3 … fig7")
    from . import plotting
    from .animation import fig6_7_animation

    files = {
        f"{name}.png": png_bytes(make(data), dpi=DEMO_DPI)
        for name, make, data in (
            ("fig3", plotting.fig3, f3),
            ("fig4", plotting.fig4, rp),
            ("fig5", plotting.fig5, rp),
            ("fig6", plotting.fig6, na),
            ("fig7", plotting.fig7, na),
        )
    }
    frames = fig6_7_animation(na)
    step(5, f"drawing fig6_7.gif ({frames.frame_count} frames)")
    from matplotlib.animation import PillowWriter

    writer = PillowWriter(fps=GIF_FPS)
    with tempfile.TemporaryDirectory() as tmp:  # Pillow writes to a path: a private one
        gif = Path(tmp) / "fig6_7.gif"
        with writer.saving(frames.fig, str(gif), dpi=frames.fig.dpi):
            for k in range(frames.frame_count):
                frames.update(k)
                writer.grab_frame()
        files["fig6_7.gif"] = gif.read_bytes()
    step(6, "writing the files")
    summary = rc.summary(f3, rp, na)
    summary["elapsed_seconds"] = round(time.perf_counter() - start, 2)
    files["summary.json"] = (json.dumps(summary, indent=2) + "\n").encode("utf-8")
    written = write_files(out, files)
    _print_demo_summary(summary, written)
    return 0


def _print_demo_summary(s: dict, written: list[Path]) -> None:
    costs = ", ".join(f"({k}) {v / 1e6:.2f}" for k, v in s["costs"].items())
    rep, nl = s["replanning"], s["nonlinear"]
    fall = f"falls at t = {nl['linear_fall_time']:.2f} s" if nl["linear_fell"] else "does not fall"
    print("Cart–pendulum of Section V (Ludeke & Iwasaki, IEEE TAC):")
    print(f"  Fig. 3 optimal costs [10^6]: {costs}")
    print(
        f"  Figs. 4/5 offset o_c after the 1st / 2nd impulse: optimal "
        f"{rep['optimal']['first']:.3f} / {rep['optimal']['second']:.3f} m, regulator "
        f"{rep['regulator']['first']:.3f} / {rep['regulator']['second']:.3f} m"
    )
    print(
        f"  Figs. 6/7 a_o = {s['a_o']:.4f}; linear controller {fall}; Hopf generator θ "
        f"amplitude over the last {nl['hopf_amplitude_window']:g} s = "
        f"{nl['hopf_theta_amplitude']:.4f} rad"
    )
    print(f"  wrote {len(written)} files in {s['elapsed_seconds']:.1f} s:")
    for p in written:
        print(f"    {p}")


def _demo_double_integrator() -> int:
    from .examples import double_integrator

    plant, pattern, X, U = double_integrator()
    print("Built-in example: the sliding block of Section II-B (ÿ = u + w₁, y = position + w₂),")
    print("pattern: come to rest at any position (Λ = 0). Theorem 2 design, fully verified:\n")
    res = design(plant, pattern, X=X, U=U, verify="full")
    print(res.summary())
    h2 = design(plant, TargetPattern(pattern.Lam), X=np.zeros_like(X), U=np.zeros_like(U))
    print(f"\nFor comparison, the standard H2 (LQG) cost, (X, U) = (0, 0): {h2.cost:.10g}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for the docs and the tests)."""
    parser = _Parser(
        prog="patterngen",
        description="Optimal linear control for autonomous "
        "pattern generation (Ludeke & Iwasaki, IEEE TAC).",
    )
    parser.add_argument("--version", action="version", version=f"patterngen {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    d = sub.add_parser("design", help="design the optimal controller for a SPEC file")
    d.add_argument(
        "spec",
        help="JSON or TOML file with A, B1, B2, C1, D1, C2, D2, Lam and either X, U or Cp, Dp, "
        "Pi; with dt > 0 the problem is discrete-time (the discrete Theorem 2)",
    )
    d.add_argument(
        "--method",
        default="auto",
        choices=METHODS,
        help="auto (default): Theorem 2 for every regular plant (D1 full column rank, D2 full "
        "row rank), the LMI route for a small singular one",
    )
    d.add_argument(
        "--baseline",
        choices=tuple(BASELINES),
        help="instead of the optimal design, the classical regulator (Section V-C) or the "
        "separation-principle controller (Section IV-B)",
    )
    d.add_argument(
        "--xu",
        default="min-norm",
        choices=("min-norm", "optimal"),
        help="without X, U in the SPEC: the solution of (9) of minimum ‖U‖ (default), or the "
        "optimal one (Problem 1: least transient cost over the whole solution set)",
    )
    d.add_argument("--verify", default="structure", choices=("structure", "full"))
    d.add_argument("--json", action="store_true", help="print one JSON object")
    d.set_defaults(func=_cmd_design)
    c = sub.add_parser("cost", help="transient cost of a given controller")
    c.add_argument("spec")
    c.add_argument("--controller", required=True, help="JSON file with A, B, C, D (y to u)")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=_cmd_cost)
    k = sub.add_parser("check", help="report which of Assumptions 2 and 3 hold")
    k.add_argument("spec")
    k.set_defaults(func=_cmd_check)
    add_sweep_parser(sub)
    m = sub.add_parser("demo", help="run a built-in example")
    m.add_argument(
        "name",
        nargs="?",
        default="cart-pendulum",
        choices=("cart-pendulum", "double-integrator", "formation"),
        help="cart-pendulum (default): reproduce Figs. 3-7 of Section V into --out; "
        "double-integrator: print a design summary; formation: N heterogeneous agents in "
        "a travelling wave (trajectories, re-phasing, baselines, robustness, ω sweep, "
        "scaling table, summary.json, spec.json), under two minutes",
    )
    m.add_argument(
        "--out",
        default=_DefaultOut("demo-out"),
        metavar="DIR",
        help="output directory (default: demo-out; demo-formation for formation)",
    )
    m.add_argument("--agents", type=int, metavar="N", help="formation: agents (default 6)")
    m.add_argument(
        "--workers",
        type=int,
        metavar="K",
        help="formation: Dask workers for robustness and sweep (default 2; 0: serial)",
    )
    m.add_argument(
        "--scaling-max",
        type=int,
        metavar="N",
        help="formation: largest N of the design-time table (default 400; sizes that "
        "would not fit the two-minute budget are skipped and listed)",
    )
    m.set_defaults(func=_cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``patterngen`` console script; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            code = args.func(args)
        for w in caught:  # one line each, like the errors
            print("warning: " + " ".join(str(w.message).split()), file=sys.stderr)
        return code
    except SystemExit as e:  # --help and --version
        return int(e.code or 0)
    except (_UsageError, PatterngenError, ValueError, ArithmeticError, OSError) as e:
        return _error(str(e))
    except Exception as e:
        if os.environ.get("PATTERNGEN_DEBUG"):
            raise
        return _error(
            f"internal error ({type(e).__name__}): {e}; rerun with "
            "PATTERNGEN_DEBUG=1 for a traceback"
        )


def _error(message: str) -> int:
    print("error: " + " ".join(message.split()), file=sys.stderr)
    return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
