"""``patterngen design SPEC``: the optimal controller (or a baseline), printed and saved.

    patterngen design SPEC [--method auto|riccati|lmi|state-feedback] [--verify structure|full]
                      [--xu min-norm|optimal] [--json]
                      [--save K.json|K.mat|K.npz | --save DIR/NAME.c [--c-type double|float]
                       [--generator linear|hopf --amplitude A --mu MU]]
    patterngen design SPEC --baseline regulator|separation [--json] [--save FILE]

A SPEC with ``"dt": T > 0`` is designed in discrete time; one with ``robust_to`` robustly
(:mod:`patterngen.design.theorem2.robust`).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..design import METHODS, DesignResult, baseline, design
from ..design.baselines import KINDS as BASELINES
from ..io.exchange import controller_json, design_to_bytes, format_of
from .export import add_export_options, c_export_requested, require_sampled, write_c
from .files import load_spec
from .output import UsageError, write_atomic

__all__ = ["add_parser", "result_to_json", "run"]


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
    scalars = ("dimension", "symmetries", "cost", "cost_min_norm", "gradient_norm", "unbounded")
    return {
        **{k: getattr(rep, k) for k in (*scalars, "radius")},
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


def run(args) -> int:
    """Run ``patterngen design`` with the parsed ``args``."""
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


def add_parser(sub) -> None:
    """The ``design`` subcommand and its options."""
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
    d.set_defaults(func=run)
