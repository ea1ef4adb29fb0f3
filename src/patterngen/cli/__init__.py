"""The ``patterngen`` command line; with ``cli_*`` the only modules that read files or print.

    patterngen design SPEC [--method riccati|lmi|state-feedback] [--verify structure|full] [--json]
                      [--save K.json|K.mat|K.npz | --save DIR/NAME.c [--c-type double|float]
                       [--generator linear|hopf --amplitude A --mu MU]]
                      (a SPEC with "dt": T > 0 is designed in discrete time)
    patterngen design SPEC --baseline regulator|separation [--json] [--save FILE]
    patterngen cost SPEC --controller K.json|K.mat|K.npz [--json]
    patterngen simulate SPEC [--controller FILE] --impulse T:W1,W2,... [--impulse ...]
                        --t-end T [--dt DT] --out DIR
    patterngen check SPEC
    patterngen demo [cart-pendulum | double-integrator] [--out DIR]
    patterngen demo formation [--agents N] [--out DIR]
    patterngen sweep SPEC --set PATH=GRID [--set ...] [--workers K | --scheduler ADDR]
                     --out DIR [--json]

A SPEC is a JSON, TOML or MATLAB ``.mat`` file (keys: :mod:`patterngen.io.spec`); saved
designs and controllers are JSON, ``.mat`` or ``.npz`` (:mod:`patterngen.io.exchange`).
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

from .._version import __version__
from ..analysis import transient_cost
from ..design import METHODS, DesignResult, baseline, design
from ..design.baselines import KINDS as BASELINES
from ..errors import DimensionError, PatterngenError
from ..io.exchange import (
    controller_from_bytes,
    controller_json,
    design_to_bytes,
    format_of,
    spec_mapping_from_mat,
)
from ..io.spec import Spec, spec_from_mapping
from .demo import add_demo_parser
from .export import add_export_options, c_export_requested, require_sampled, write_c
from .output import UsageError, write_atomic
from .simulate import add_simulate_parser
from .sweep import add_sweep_parser

__all__ = ["build_parser", "load_spec", "main", "read_controller", "result_to_json"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse prints usage + 2 lines)
        raise UsageError(f"{message} (see '{self.prog} --help')")


def load_spec(path: str | Path) -> Spec:
    """Read a JSON, TOML or ``.mat`` design spec (keys: :mod:`patterngen.io.spec`) into a Spec."""
    return spec_from_mapping(_read_mapping(path, "SPEC"), source=f"SPEC {path}")


def _read_bytes(path, what: str) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as e:
        raise DimensionError(f"cannot read {what} file {path}: {e.strerror or e}") from e


def read_controller(path: str | Path) -> dict:
    """A controller ``{A, B, C, D[, states]}`` from a ``.json`` (or ``.toml``), ``.mat`` or
    ``.npz`` file, such as ``patterngen design --save`` writes (:mod:`patterngen.io.exchange`).
    Any other suffix is read as JSON."""
    suffix = Path(path).suffix.lower()
    if suffix == ".toml":
        return _read_mapping(path, "controller")
    fmt = suffix[1:] if suffix in (".mat", ".npz") else "json"
    return controller_from_bytes(_read_bytes(path, "controller"), fmt, f"controller file {path}")


def _read_mapping(path, what: str) -> dict:
    p = Path(path)
    if p.suffix.lower() == ".mat":
        return spec_mapping_from_mat(_read_bytes(path, what), f"{what} {path}")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise DimensionError(
            f"{what} file {path} is not text (a JSON or TOML file; a MATLAB spec needs the "
            "suffix .mat)"
        ) from e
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
        "controller": controller_json(res),  # also what `--save K.json` writes
        "closed_loop_poles": [[float(z.real), float(z.imag)] for z in res.closed_loop_poles],
        "residuals": {k: float(v) for k, v in res.residuals.items()},
        "verification": res.verification,
    }
    out.update({k: float(v) for k, v in res.details.items()})
    if res.xu is not None:
        out["xu"] = _xu_json(res.xu)
    if res.robustness is not None:
        out["robustness"] = res.robustness.to_json()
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
        raise UsageError(
            f"--baseline {args.baseline} cannot be combined with --method {args.method}: "
            "a baseline is a fixed (non-optimal) controller of the form (48)"
        )
    c_export = c_export_requested(args)  # --save DIR/NAME.c: options and NAME, before any work
    fmt = None if args.save is None or c_export else format_of(args.save, "--save")
    spec = load_spec(args.spec)
    plant, pattern, X, U = spec.plant, spec.pattern, spec.X, spec.U
    if c_export:
        require_sampled(plant)  # a continuous spec is refused before it is designed
    robust = {"robust_to": spec.robust_to, "robust_weight": spec.robust_weight}
    if args.baseline is not None:
        if spec.robust_to is not None:
            raise UsageError(f"--baseline {args.baseline} does not take the SPEC's robust_to")
        res = baseline(plant, pattern, X=X, U=U, kind=args.baseline, verify=args.verify)
    else:
        res = design(
            plant, pattern, X=X, U=U, method=args.method, verify=args.verify, xu=args.xu, **robust
        )
    if c_export:
        written = write_c(args, res, spec)
    elif fmt is not None:
        try:
            write_atomic(Path(args.save), design_to_bytes(res, fmt))
        except OSError as e:
            raise OSError(f"--save {args.save}: cannot write it ({e.strerror or e})") from e
    if args.json:
        print(json.dumps(result_to_json(res)))
    else:
        print(res.summary())
    if c_export:
        print(f"wrote {written.header} and {written.source} (C99)", file=sys.stderr)
    elif fmt is not None:
        print(f"wrote {args.save} ({fmt})", file=sys.stderr)
    return 0


def _cmd_cost(args) -> int:
    spec = load_spec(args.spec)
    plant, pattern, X = spec.plant, spec.pattern, spec.X
    ctrl = read_controller(args.controller)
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
        help="JSON, TOML or .mat file: the plant (A, B1, B2, C1, D1, C2, D2, or the LQG "
        "weights A, B, C, Q, R, QN, RN), the pattern (Lam or a named pattern) and X, U or Cp, "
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
    d.add_argument(
        "--save",
        metavar="FILE",
        help="also write the design to FILE: .json (the controller object of --json), .mat "
        "(MATLAB: A, B, C, D, X, U, Y, V, K, F, Lam, cost, names), .npz (the same arrays) or "
        ".c (DIR/NAME.c and DIR/NAME.h: the sampled-data controller as C99, for a SPEC with dt)",
    )
    add_export_options(d)
    d.set_defaults(func=_cmd_design)
    c = sub.add_parser("cost", help="transient cost of a given controller")
    c.add_argument("spec")
    c.add_argument(
        "--controller",
        required=True,
        metavar="FILE",
        help="the controller A, B, C, D (y to u): .json, .mat or .npz, e.g. from design --save",
    )
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=_cmd_cost)
    k = sub.add_parser("check", help="report which of Assumptions 2 and 3 hold")
    k.add_argument("spec")
    k.set_defaults(func=_cmd_check)
    add_simulate_parser(sub)
    add_sweep_parser(sub)
    add_demo_parser(sub)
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
    except (UsageError, PatterngenError, ValueError, ArithmeticError, OSError) as e:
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
