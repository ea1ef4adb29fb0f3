"""Export a sampled-data controller as C99: ``NAME.h`` and ``NAME.c`` (:func:`export_c`).

The controller is exactly ``result.controller`` of the discrete Theorem 2 (48d) — the
``A, B, C, D`` that ``patterngen design SPEC --json`` prints under ``"controller"`` — and
the generated step is its recursion, ``u_k = C x_k + D y_k`` then
``x_{k+1} = A x_k + B y_k`` (:mod:`.linear`); or the same controller with its pattern
generator replaced by the discrete Andronov–Hopf generator (:mod:`.hopf`). The code is
C99, ASCII, includes no header, allocates nothing, writes no global (the matrices are
``static const``), and takes constant time per step (:mod:`.templates`); the header
comment says what the controller was designed for (:mod:`.describe`).

Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866.
"""

from __future__ import annotations

import os
import re
import tempfile
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import ConditioningWarning, ExportError
from .describe import flop_count, header_comment
from .hopf import DiscreteHopf, HopfSimulation, discrete_hopf, simulate_hopf_discrete
from .linear import FloatError, Realization, controller_recursion, float_error, realization
from .templates import header_text, parse_array, source_text

__all__ = [
    "C_TYPES",
    "GENERATORS",
    "CExport",
    "DiscreteHopf",
    "FloatError",
    "HopfSimulation",
    "check_name",
    "controller_recursion",
    "export_c",
    "simulate_hopf_discrete",
]

#: The arithmetic of the generated code.
C_TYPES = ("double", "float")
#: The pattern generator: (48d)'s linear Λ, or the discrete Andronov–Hopf blocks.
GENERATORS = ("linear", "hopf")
#: A float export whose measured relative error exceeds this warns (ConditioningWarning).
FLOAT_WARN = 1e-2
#: Keywords of C99, C11 and C23: refused as NAME.
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while _Bool _Complex _Imaginary _Alignas _Alignof "
    "_Atomic _Generic _Noreturn _Static_assert _Thread_local alignas alignof bool constexpr "
    "false nullptr static_assert thread_local true typeof typeof_unqual _BitInt _Decimal32 "
    "_Decimal64 _Decimal128".split()
)
_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


@dataclass(frozen=True, eq=False)
class CExport:
    """What :func:`export_c` wrote.

    Attributes
    ----------
    header, source : Path
        ``NAME.h`` and ``NAME.c``.
    name : str
        The C prefix NAME (``NAME_step``; ``NAME_NX`` upper-cased in macros).
    c_type : str
        ``"double"`` or ``"float"``.
    generator : str
        ``"linear"`` or ``"hopf"``.
    sizes : dict
        ``nx``, ``ny``, ``nu``.
    flops : tuple of int
        (multiplications, additions) per step.
    float_error : FloatError or None
        The measured float-against-double error (``c_type="float"`` only).
    hopf : DiscreteHopf or None
        The Hopf blocks (``generator="hopf"`` only).
    """

    header: Path
    source: Path
    name: str
    c_type: str
    generator: str
    sizes: dict
    flops: tuple
    float_error: FloatError | None = None
    hopf: DiscreteHopf | None = None


def check_name(name: str) -> str:
    """``name`` if it is a valid C identifier for the export, else a one-line ExportError.

    A letter, then letters, digits and ``_``; not a C keyword; no leading underscore
    (reserved for the implementation at file scope).

    Examples
    --------
    >>> check_name("pendulum_ctrl")
    'pendulum_ctrl'
    """
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        hint = " (a leading underscore is reserved in C)" if str(name).startswith("_") else ""
        raise ExportError(
            f"the C name {name!r} is not a C identifier: use a letter, then letters, digits "
            f"or '_'{hint}; the files are NAME.h and NAME.c with NAME_step, NAME_NX, ..."
        )
    if name in C_KEYWORDS:
        raise ExportError(f"the C name {name!r} is a C keyword; choose another NAME")
    return name


def export_c(
    result, path, name=None, *, c_type="double", generator=None, amplitude=None, mu=None,
    names=None,
) -> CExport:  # fmt: skip
    """Write a sampled-data controller as C99: ``NAME.h`` and ``NAME.c``.

    Parameters
    ----------
    result : DesignResult or control.StateSpace
        A discrete Theorem 2 design (``pg.design`` of a plant with ``dt > 0``); its
        ``controller`` (48d) is exported exactly. A plain discrete ``StateSpace`` (any
        discrete LTI controller, e.g. one without direct term) is exported too, with a
        shorter header and without the Hopf option.
    path : str or Path
        ``DIR/FILE.c``: the source; the header is ``DIR/FILE.h`` beside it. Both are
        written atomically (a temporary file, then a rename), only after everything
        succeeded.
    name : str, optional
        The C prefix NAME (default: FILE): ``NAME_state``, ``NAME_init``, ``NAME_step``,
        macros ``NAME_NX`` … upper-cased. A C identifier, not a keyword.
    c_type : {"double", "float"}
        The arithmetic; ``"float"`` states its measured error against double in the header.
    generator : {None, "linear", "hopf"}
        ``"hopf"``: the pattern generator's rotation blocks become discrete Andronov–Hopf
        blocks of amplitude ``amplitude`` and gain ``mu`` (:mod:`.hopf`; needs
        ``0 < mu·dt·amplitude² < 1``).
    amplitude, mu : float or sequence of float, optional
        For ``generator="hopf"`` only: one value, or one per rotation block of Λ.
    names : mapping, optional
        ``{"y": [...], "u": [...]}``: the measurements' and inputs' names for the header
        (default ``y[k]``, ``u[l]``; the spec keys ``y_names``, ``u_names``).

    Returns
    -------
    CExport

    Raises
    ------
    ExportError
        A continuous design (give ``dt``: the sampled-data optimum; never discretized
        silently), a route other than the discrete Theorem 2, a bad NAME, options that
        do not fit, an unstable float loop, Hopf parameters outside their region.
    OSError
        When the files cannot be written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import patterngen as pg
    >>> plant, pattern, X, U = pg.examples.double_integrator()
    >>> res = pg.design(*pg.c2d(plant, pattern, 0.05))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     exp = pg.export_c(res, pathlib.Path(tmp) / "ctrl.c")
    ...     header = exp.header.read_text()
    >>> exp.header.name, exp.sizes, exp.flops
    ('ctrl.h', {'nx': 3, 'ny': 1, 'nu': 1}, (16, 20))
    >>> print(header.split("#define CTRL_NX")[1].splitlines()[0])
     3 /* controller order */
    >>> "void ctrl_step(ctrl_state *s, const double y[CTRL_NY], double u[CTRL_NU]);" in header
    True
    """
    path = Path(path)
    if path.suffix.lower() != ".c":
        raise ExportError(f"the C source path should end in .c, got {str(path)!r}")
    name = check_name(path.stem if name is None else name)
    if c_type not in C_TYPES:
        raise ExportError(f"c_type should be one of {list(C_TYPES)}, got {c_type!r}")
    generator = "linear" if generator is None else generator
    if generator not in GENERATORS:
        raise ExportError(f"generator should be one of {list(GENERATORS)}, got {generator!r}")
    if generator == "linear" and (amplitude is not None or mu is not None):
        raise ExportError("amplitude and mu are the Hopf generator's: give generator='hopf'")
    if generator == "hopf" and (amplitude is None or mu is None):
        raise ExportError("generator='hopf' needs both amplitude and mu")
    real = realization(result)
    hopf = discrete_hopf(real, amplitude, mu) if generator == "hopf" else None
    signal_names = _names(names, real)
    h_text, c_text, info = _render(real, name, path.with_suffix(".h").name, c_type, hopf,
                                   signal_names)  # fmt: skip
    _write({path.with_suffix(".h"): h_text, path: c_text})
    return CExport(path.with_suffix(".h"), path, name, c_type, generator, real.sizes, **info)


def _names(names, real: Realization) -> dict[str, list[str]]:
    s = real.sizes
    out = {"y": [f"y[{k}]" for k in range(s["ny"])], "u": [f"u[{k}]" for k in range(s["nu"])]}
    if names is None:
        return out
    if not isinstance(names, Mapping) or set(names) - {"y", "u"}:
        raise ExportError('names should be a mapping {"y": [...], "u": [...]} (either optional)')
    for key, count in (("y", s["ny"]), ("u", s["nu"])):
        given = names.get(key)
        if given is None:
            continue
        if not isinstance(given, list | tuple) or not all(isinstance(v, str) for v in given):
            raise ExportError(f"names[{key!r}] should be a list of strings")
        if len(given) != count:
            raise ExportError(f"names[{key!r}] has {len(given)} names, the controller {count}")
        out[key] = list(given)
    return out


def _render(real, name, header_file, c_type, hopf, names):
    """The two texts, checked: every printed matrix reads back as the exported one."""
    from ..._version import __version__

    mats = {"A": real.A, "B": real.B, "C": real.C, "D": real.D}
    if c_type == "float":
        big = max(float(np.max(np.abs(M))) for M in mats.values())
        if big > float(np.finfo(np.float32).max):
            raise ExportError(f"an entry of magnitude {big:.3g} overflows float; use double")
    zero = {k: not np.any(M) for k, M in mats.items()}
    flops = flop_count(real.sizes, zero, 0 if hopf is None else len(hopf.xi))
    ferr = float_error(real, hopf) if c_type == "float" else None
    if ferr is not None and ferr.relative > FLOAT_WARN:
        warnings.warn(
            f"in single precision u differs from double by {ferr.relative:.1e} of max|u| "
            f"({ferr.steps} samples of {ferr.sequence}); the header states it, but consider "
            "c_type='double'",
            ConditioningWarning,
            stacklevel=3,
        )
    comment = header_comment(name=name, c_type=c_type, real=real, names=names,
                             version=__version__, flops=flops, hopf=hopf,
                             float_error=ferr)  # fmt: skip
    hopf_arrays = None if hopf is None else {"xi": hopf.xi, "h": hopf.h, "a2": hopf.a2}
    h_text = header_text(name, c_type, real.sizes, real.dt, comment)
    c_text = source_text(name, header_file, c_type, mats,
                         [f"{name}.c: see {header_file}; generated by patterngen {__version__}."],
                         hopf=hopf_arrays)  # fmt: skip
    dtype = np.float32 if c_type == "float" else np.float64
    for k, M in mats.items():
        if zero[k]:
            continue
        back = parse_array(c_text, f"{name}_{k}")
        if back.shape != M.shape or not np.array_equal(back.astype(dtype), M.astype(dtype)):
            raise ExportError(f"internal: matrix {k} does not read back exactly from {name}.c")
    for text in (h_text, c_text):
        if not text.isascii():
            raise ExportError("internal: the generated code is not ASCII")
    return h_text, c_text, {"flops": flops, "float_error": ferr, "hopf": hopf}


def _write(files: dict[Path, str]) -> None:
    """Write every file atomically: temporary files beside them, then one rename each."""
    tmps: list[str] = []
    mask = os.umask(0)
    os.umask(mask)
    try:
        for path, text in files.items():
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
            tmps.append(tmp)
            with os.fdopen(fd, "w", encoding="ascii", newline="\n") as f:
                f.write(text)
            os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes 0600; a file's usual mode instead
        for path, tmp in zip(files, tmps, strict=True):
            os.replace(tmp, path)
    except OSError as e:
        for tmp in tmps:
            Path(tmp).unlink(missing_ok=True)
        where = next(iter(files)).parent
        raise OSError(f"cannot write the C files in {where}: {e.strerror or e}") from e
    except BaseException:
        for tmp in tmps:
            Path(tmp).unlink(missing_ok=True)
        raise
