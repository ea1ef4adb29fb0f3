"""Exchange formats: a design as JSON, MATLAB ``.mat`` or NumPy ``.npz``, and specs from ``.mat``.

Bytes in, bytes out: this module never opens a file (the command line does, and writes
atomically). Three formats, chosen by the file's suffix (:func:`format_of`):

========= ============================================================================
``.json`` the ``controller`` object of ``patterngen design --json``: ``A, B, C, D``
          (nested lists), ``states``, ``inputs``, ``outputs`` (names)
``.mat``  ``scipy.io.savemat`` (MATLAB 5 format, ``load K.mat`` in MATLAB/Octave):
          the controller ``A, B, C, D``; the design ``X, U, Y, V, K, F, Lam`` and
          ``cost``; the names ``states, inputs, outputs`` as cell arrays of char
``.npz``  ``numpy.savez``: the same arrays and names as ``.mat``
========= ============================================================================

Every array is stored as a 2-D float64 matrix (``cost`` as 1 × 1), so a round trip is
exact (``np.array_equal``). ``K`` or ``F`` that a route does not compute (``F`` for
``"lmi"`` and ``"state-feedback"``) is stored as an empty 0 × 0 matrix, MATLAB's ``[]``.
The controller is ``ẋ_K = A x_K + B y``, ``u = C x_K + D y`` (for ``"state-feedback"``
its input is x), with the paper's signs (``u = +𝒦x``).

:func:`controller_from_bytes` reads any of the three back (a JSON file may also be the
whole ``design --json`` object, or a bare ``{A, B, C, D}``). :func:`spec_mapping_from_mat`
reads a spec saved from MATLAB — ``save spec.mat A B1 B2 C1 D1 C2 D2 Lam X U`` — into the
mapping :func:`patterngen.io.spec.spec_from_mapping` takes (both plant forms, and a named
``pattern`` as a MATLAB struct).
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np

from ..errors import DimensionError

__all__ = [
    "FORMATS",
    "MAT_VARIABLES",
    "controller_from_bytes",
    "controller_json",
    "design_arrays",
    "design_to_bytes",
    "format_of",
    "spec_mapping_from_mat",
]

#: File suffixes understood, without the dot.
FORMATS = ("json", "mat", "npz")
#: The matrices of a saved design, in this order (plus ``states, inputs, outputs``).
MAT_VARIABLES = ("A", "B", "C", "D", "X", "U", "Y", "V", "K", "F", "Lam", "cost")
_NAMES = ("states", "inputs", "outputs")


def format_of(path, what: str = "file") -> str:
    """``"json"``, ``"mat"`` or ``"npz"`` from ``path``'s suffix (one-line error otherwise).

    Examples
    --------
    >>> format_of("K.mat"), format_of("out/design.JSON")
    ('mat', 'json')
    """
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in FORMATS:
        raise DimensionError(
            f"{what} {path}: unknown format {Path(path).suffix or '(no suffix)'!r}; "
            f"use one of {', '.join('.' + f for f in FORMATS)}"
        )
    return suffix


def _labels(sys, attr: str, prefix: str, count: int) -> list[str]:
    names = [str(s) for s in getattr(sys, attr, None) or []]
    return names if len(names) == count else [f"{prefix}[{i}]" for i in range(count)]


def controller_json(result) -> dict:
    """The controller of a :class:`~patterngen.DesignResult` as the JSON object of
    ``design --json`` (``A, B, C, D`` as nested lists, and the signal names)."""
    K = result.controller
    return {
        "A": np.asarray(K.A, dtype=float).tolist(),
        "B": np.asarray(K.B, dtype=float).tolist(),
        "C": np.asarray(K.C, dtype=float).tolist(),
        "D": np.asarray(K.D, dtype=float).tolist(),
        "states": _labels(K, "state_labels", "xK", K.nstates),
        "inputs": _labels(K, "input_labels", "y", K.ninputs),
        "outputs": _labels(K, "output_labels", "u", K.noutputs),
    }


def design_arrays(result) -> dict[str, np.ndarray]:
    """The variables of a saved design (:data:`MAT_VARIABLES` and the names), as arrays.

    Matrices are 2-D float64 (``cost`` 1 × 1, a missing ``K``/``F`` 0 × 0); the names
    are 1-D arrays of str.

    Examples
    --------
    >>> import patterngen as pg
    >>> from patterngen.examples import double_integrator
    >>> v = design_arrays(pg.design(*double_integrator()))
    >>> [k for k in v], v["cost"].shape, v["Lam"].tolist()
    (['A', 'B', 'C', 'D', 'X', 'U', 'Y', 'V', 'K', 'F', 'Lam', 'cost', 'states', 'inputs', \
'outputs'], (1, 1), [[0.0]])
    """
    K = result.controller

    def mat(M) -> np.ndarray:
        return np.zeros((0, 0)) if M is None else np.atleast_2d(np.asarray(M, dtype=float))

    out = {
        "A": mat(K.A),
        "B": mat(K.B),
        "C": mat(K.C),
        "D": mat(K.D),
        "X": mat(result.X),
        "U": mat(result.U),
        "Y": mat(result.Y),
        "V": mat(result.V),
        "K": mat(result.K),
        "F": mat(result.F),
        "Lam": mat(result.pattern.Lam),
        "cost": mat([[result.cost]]),
    }
    names = controller_json(result)
    out.update({k: np.array(names[k], dtype=str) for k in _NAMES})
    return out


def design_to_bytes(result, fmt: str) -> bytes:
    """A design in format ``fmt`` (``"json"``, ``"mat"``, ``"npz"``), as the file's bytes."""
    if fmt == "json":
        return (json.dumps(controller_json(result)) + "\n").encode("utf-8")
    arrays = design_arrays(result)
    buf = io.BytesIO()
    if fmt == "mat":
        import scipy.io

        mat = {k: v for k, v in arrays.items() if k not in _NAMES}
        for k in _NAMES:  # a cell array of char rows in MATLAB
            cell = np.empty((len(arrays[k]), 1), dtype=object)
            cell[:, 0] = list(arrays[k])
            mat[k] = cell
        scipy.io.savemat(buf, mat, do_compression=False, oned_as="column")
    elif fmt == "npz":
        np.savez(buf, **arrays)
    else:
        raise DimensionError(f"unknown format {fmt!r}; use one of {list(FORMATS)}")
    return buf.getvalue()


def controller_from_bytes(data: bytes, fmt: str, source: str = "controller") -> dict:
    """Read a controller ``{A, B, C, D[, states]}`` saved in any of the three formats.

    Raises
    ------
    DimensionError
        One line: the file is not of its format, or lacks one of A, B, C, D.
    """
    if fmt == "json":
        try:
            obj = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise DimensionError(f"{source} is not valid JSON: {e}") from e
        if isinstance(obj, dict) and isinstance(obj.get("controller"), dict):
            obj = obj["controller"]  # the whole `design --json` object
        if not isinstance(obj, dict):
            raise DimensionError(f"{source} should hold an object with A, B, C, D")
        mats = obj
    elif fmt == "mat":
        mats = _loadmat(data, source)
    elif fmt == "npz":
        try:
            with np.load(io.BytesIO(data), allow_pickle=False) as z:
                mats = {k: z[k] for k in z.files}
        except (OSError, ValueError, zipfile.BadZipFile) as e:
            raise DimensionError(f"{source} is not a readable .npz file: {e}") from e
    else:
        raise DimensionError(f"unknown format {fmt!r}; use one of {list(FORMATS)}")
    missing = [k for k in "ABCD" if k not in mats]
    if missing:
        raise DimensionError(f"{source} is missing the matrices {missing} (needs A, B, C, D)")
    out = {k: mats[k] for k in "ABCD"}
    if "states" in mats:
        states = mats["states"]
        if fmt == "mat":
            states = _cellstr(states)
        out["states"] = [str(s) for s in np.asarray(states).reshape(-1)]
    return out


def _loadmat(data: bytes, source: str) -> dict:
    import scipy.io

    try:
        raw = scipy.io.loadmat(io.BytesIO(data))
    except NotImplementedError as e:  # MATLAB 7.3 files are HDF5
        raise DimensionError(
            f"{source} is a MATLAB v7.3 (HDF5) file; save it with save(..., '-v7')"
        ) from e
    except Exception as e:  # a corrupt file: scipy's parser raises many kinds (IndexError, …)
        raise DimensionError(f"{source} is not a readable MATLAB file: {e}") from e
    return {k: v for k, v in raw.items() if not (k.startswith("__") and k.endswith("__"))}


def _cellstr(v) -> list[str]:
    a = np.asarray(v)
    if a.dtype.kind == "U":  # a char matrix: one name per row
        return [str(s).strip() for s in a.reshape(-1)]
    return ["".join(np.asarray(c).reshape(-1).tolist()) for c in a.reshape(-1)]


def spec_mapping_from_mat(data: bytes, source: str = "SPEC") -> dict:
    """The spec mapping of a ``.mat`` file: the same keys as a JSON spec.

    Every variable must be a real numeric (or logical) matrix, except ``pattern``, which
    may be a MATLAB struct (or struct array, for a list of blocks) with the builder's
    fields: ``pattern = struct('kind', 'oscillation', 'omega', 1.2, 'amplitudes', [1 1],
    'phases', [0 pi/2])``. MATLAB's metadata (``__header__``, ``__version__``,
    ``__globals__``) is ignored; unknown keys are refused by
    :func:`~patterngen.io.spec.spec_from_mapping`.

    Raises
    ------
    DimensionError
        One line naming the variable: a char, cell, complex or struct entry where a
        matrix belongs, or a file that is not a MATLAB file.
    """
    raw = _loadmat(data, source)
    out: dict = {}
    for k, v in raw.items():
        if k == "pattern":
            out[k] = _pattern_from_struct(v, f"{source}: pattern")
        elif k in ("y_names", "u_names") and np.asarray(v).dtype.kind in "UO":
            out[k] = _cellstr(v)  # a cell array of names (or a char matrix, one per row)
        else:
            out[k] = _numeric(v, f"{source}: variable {k!r}")
    return out


def _numeric(v, where: str) -> list:
    """A real matrix as nested lists (as JSON would give it; float64 round-trips exactly)."""
    a = np.asarray(v)
    kind = a.dtype.kind
    if kind == "c":
        raise DimensionError(f"{where} is complex; the plant and pattern are real matrices")
    if kind not in "fiub":
        what = {"U": "text (char)", "O": "a cell array", "V": "a struct"}.get(kind, a.dtype.name)
        if a.dtype.names is not None:
            what = "a struct"
        raise DimensionError(f"{where} is {what}; it should be a real numeric matrix")
    return a.astype(float).tolist()


def _pattern_from_struct(v, where: str):
    a = np.asarray(v)
    if a.dtype.names is None:
        raise DimensionError(
            f"{where} should be a struct with a field 'kind' (or a struct array), "
            f"got {'a ' + a.dtype.name + ' array' if a.dtype.kind != 'O' else 'a cell array'}"
        )
    blocks = []
    for k, s in enumerate(a.reshape(-1)):
        here = f"{where}[{k}]" if a.size > 1 else where
        block = {}
        for name in a.dtype.names:
            f = np.asarray(s[name])
            if f.dtype.kind == "U":
                block[name] = "".join(str(c) for c in f.reshape(-1))
            elif f.dtype.kind in "fiub":
                vals = f.astype(float).reshape(-1).tolist()
                block[name] = vals[0] if f.size == 1 and name not in _VECTOR_FIELDS else vals
                if name == "Pi":
                    block[name] = f.astype(float).tolist()
            else:
                raise DimensionError(f"{here}: field {name!r} should be a number, vector or text")
        blocks.append(block)
    return blocks[0] if a.size == 1 else blocks


#: Pattern fields that are vectors even when they have one entry.
_VECTOR_FIELDS = ("amplitudes", "phases", "values", "direction", "Pi")
