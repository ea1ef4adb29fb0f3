"""``patterngen check SPEC``: which of Assumptions 2 and 3 hold, naming the failing modes."""

from __future__ import annotations

import numpy as np

from .files import load_spec

__all__ = ["add_parser", "run"]


def run(args) -> int:
    """Run ``patterngen check`` with the parsed ``args``."""
    spec = load_spec(args.spec)
    X = spec.X
    print(spec.plant.assumptions(None if X is None else np.asarray(X, dtype=float)))
    return 0


def add_parser(sub) -> None:
    """The ``check`` subcommand."""
    k = sub.add_parser("check", help="report which of Assumptions 2 and 3 hold")
    k.add_argument("spec")
    k.set_defaults(func=run)
