"""``patterngen cost SPEC --controller FILE``: the transient cost (5) of a given controller.

The independent evaluator :func:`patterngen.transient_cost`; ``null`` and a ``reason`` when
the controller is not admissible or its cost is infinite.
"""

from __future__ import annotations

import json
import math

from ..analysis import transient_cost
from .files import load_spec, read_controller

__all__ = ["add_parser", "run"]


def run(args) -> int:
    """Run ``patterngen cost`` with the parsed ``args``."""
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


def add_parser(sub) -> None:
    """The ``cost`` subcommand."""
    c = sub.add_parser("cost", help="transient cost of a given controller")
    c.add_argument("spec")
    c.add_argument(
        "--controller",
        required=True,
        metavar="FILE",
        help="the controller A, B, C, D (y to u): .json, .mat or .npz, e.g. from design --save",
    )
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=run)
