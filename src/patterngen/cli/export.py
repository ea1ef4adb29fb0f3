"""``patterngen design SPEC --save DIR/NAME.c``: the options of the C export.

The exporter is :mod:`patterngen.io.ccode`.

The ``.c`` suffix of ``--save`` selects the exporter; ``--c-type``, ``--generator``,
``--amplitude`` and ``--mu`` are meaningful only then (a one-line usage error otherwise).
The options and NAME are checked before any work, and a continuous spec is refused before
it is designed (give ``dt``: the sampled-data optimum).
"""

from __future__ import annotations

from pathlib import Path

from ..io.ccode import C_TYPES, GENERATORS, CExport, check_name, export_c
from ..io.ccode.linear import require_sampled
from .output import UsageError

__all__ = ["add_export_options", "c_export_requested", "require_sampled", "write_c"]


def add_export_options(parser) -> None:
    """The options of ``design --save DIR/NAME.c``."""
    g = parser.add_argument_group("C export (with --save DIR/NAME.c, a sampled-data SPEC)")
    g.add_argument(
        "--c-type",
        choices=C_TYPES,
        help="the arithmetic of NAME.c: double (default) or float (its measured error against "
        "double is stated in NAME.h)",
    )
    g.add_argument(
        "--generator",
        choices=GENERATORS,
        help="linear (default): the controller (48d) as designed; hopf: its oscillation "
        "blocks become discrete Andronov-Hopf blocks (amplitude regulation, (54)); needs "
        "--amplitude and --mu",
    )
    g.add_argument(
        "--amplitude",
        type=float,
        metavar="A",
        help="with --generator hopf: the amplitude a > 0 of |xi| on each oscillation block",
    )
    g.add_argument(
        "--mu",
        type=float,
        metavar="MU",
        help="with --generator hopf: the gain mu > 0 (needs 0 < MU*dt*A^2 < 1)",
    )


def c_export_requested(args) -> bool:
    """Whether ``--save`` names a ``.c`` file; checks the export options and NAME first."""
    is_c = args.save is not None and Path(args.save).suffix.lower() == ".c"
    given = [
        opt
        for opt, value in (
            ("--c-type", args.c_type),
            ("--generator", args.generator),
            ("--amplitude", args.amplitude),
            ("--mu", args.mu),
        )
        if value is not None
    ]
    if given and not is_c:
        raise UsageError(f"{given[0]} is only meaningful with --save DIR/NAME.c (the C export)")
    if not is_c:
        return False
    check_name(Path(args.save).stem)
    hopf = args.generator == "hopf"
    if hopf and (args.amplitude is None or args.mu is None):
        raise UsageError("--generator hopf needs --amplitude A and --mu MU")
    if not hopf and (args.amplitude is not None or args.mu is not None):
        raise UsageError("--amplitude and --mu are the Hopf generator's: add --generator hopf")
    return True


def write_c(args, result, spec) -> CExport:
    """Export ``result`` to ``args.save`` with the spec's signal names."""
    names = {k: list(v) for k, v in (("y", spec.y_names), ("u", spec.u_names)) if v is not None}
    return export_c(
        result,
        args.save,
        c_type=args.c_type or "double",
        generator=args.generator,
        amplitude=args.amplitude,
        mu=args.mu,
        names=names or None,
    )
