"""The parser of ``patterngen`` and its error handling: every error one line, exit 2."""

from __future__ import annotations

import argparse
import os
import sys
import warnings

from .._version import __version__
from ..errors import PatterngenError
from . import check, cost, demo, design, simulate, sweep
from .output import UsageError

__all__ = ["build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse prints usage + 2 lines)
        raise UsageError(f"{message} (see '{self.prog} --help')")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for the docs and the tests)."""
    parser = _Parser(
        prog="patterngen",
        description="Optimal linear control for autonomous "
        "pattern generation (Ludeke & Iwasaki, IEEE TAC).",
    )
    parser.add_argument("--version", action="version", version=f"patterngen {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for command in (design, cost, check, simulate, sweep, demo):
        command.add_parser(sub)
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
