"""What the command line writes: files written atomically, and only after success.

Every file goes to a temporary file in the target directory first and is then renamed
over its name (``os.replace``, atomic on POSIX), so an interrupted run never leaves a
half-written file; only the files a command names are touched, never an unrelated file
in the directory. Commands compute everything first and write at the end.

:class:`UsageError` is the command line's own error (a bad combination of options),
shared by its modules; like every error it is printed as one line with exit status 2.
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

__all__ = ["UsageError", "command", "png_bytes", "prepare_out", "write_atomic", "write_files"]


class UsageError(Exception):
    """A command-line usage error: printed as one line ``error: ...``, exit status 2."""


def command(sub, name: str, summary: str, manual: str | None = None):
    """Register subcommand ``name`` on the subparsers ``sub`` and return its parser:
    ``summary`` in the command list, ``manual`` (kept as written) in its ``--help``."""
    import argparse

    raw = {"description": manual, "formatter_class": argparse.RawDescriptionHelpFormatter}
    return sub.add_parser(name, help=summary, **(raw if manual else {}))


def prepare_out(out: Path) -> None:
    """Create ``out`` and check that it is writable (one-line OSError otherwise)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=".write-test-"):
            pass
    except OSError as e:
        raise OSError(f"--out {out}: cannot create or write this directory ({e})") from e


def write_atomic(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (a temporary file beside it, then os.replace)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a file's usual mode instead
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_files(out: Path, files: dict[str, bytes]) -> list[Path]:
    """Write ``{name: bytes}`` into ``out``, each atomically (:func:`write_atomic`)."""
    return [write_atomic(Path(out) / name, data) for name, data in files.items()]


def png_bytes(fig, dpi: int = 110) -> bytes:
    """A matplotlib Figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
