"""The C text of an export: literals that round-trip, safe comments, the header and the source.

Everything here is plain text from plain arrays; what the numbers mean is decided by the
callers (:mod:`.linear`, :mod:`.hopf`, :mod:`.describe`). The generated files are C99,
pure ASCII, include no header at all (not even ``<stddef.h>``), allocate nothing and
write no global: the matrices are ``static const`` arrays of the ``.c`` file and the only
mutable data is the caller's ``NAME_state``.

Literals: a double is printed with ``%.17g`` (17 significant digits, which round-trip every
binary64 value); a float export rounds each entry to binary32 first and prints it with
``%.9g`` and the suffix ``f`` (9 digits round-trip every binary32 value, so the compiler's
decimal-to-float conversion gives back exactly that value). :func:`parse_array` reads a
printed array back from the finished text, for the exporter's own check.
"""

from __future__ import annotations

import re
import textwrap

import numpy as np

__all__ = ["c_array", "c_literal", "comment_block", "header_text", "parse_array", "source_text"]

#: Columns of the generated code (matrix rows and comment lines are wrapped to it).
WIDTH = 96
#: Significant digits that round-trip binary64 and binary32 values.
DIGITS = {"double": 17, "float": 9}


def c_literal(value: float, c_type: str = "double") -> str:
    """A C floating literal of ``value`` that round-trips (module docstring).

    Examples
    --------
    >>> c_literal(0.1), c_literal(-0.0), c_literal(2.0), c_literal(0.1, "float")
    ('0.10000000000000001', '-0.0', '2.0', '0.100000001f')
    """
    if c_type == "float":
        text = f"{float(np.float32(value)):.{DIGITS['float']}g}"
    else:
        text = f"{float(value):.{DIGITS['double']}g}"
    if not any(c in text for c in ".en"):  # "2" is an int literal, "2f" is not C at all
        text += ".0"
    return text + ("f" if c_type == "float" else "")


def c_array(name: str, M: np.ndarray, c_type: str) -> str:
    """``static const TYPE name[rows][cols] = {{...}, ...};``, a row per line, wrapped at
    :data:`WIDTH` columns (C99 guarantees only 4095 characters per source line)."""
    rows = []
    for row in np.asarray(M):
        text = ", ".join(c_literal(v, c_type) for v in row)
        lines = textwrap.wrap(text, WIDTH - 6, break_long_words=False, break_on_hyphens=False)
        rows.append("    {" + "\n     ".join(lines) + "}")
    shape = "".join(f"[{k}]" for k in np.shape(M))
    return f"static const {c_type} {name}{shape} = {{\n" + ",\n".join(rows) + "\n};\n"


def c_vector(name: str, v, c_type: str) -> str:
    """``static const TYPE name[k] = {...};`` (``c_type`` may be ``"int"``)."""
    if c_type == "int":
        body = ", ".join(str(int(x)) for x in v)
    else:
        body = ", ".join(c_literal(x, c_type) for x in v)
    return f"static const {c_type} {name}[{len(v)}] = {{{body}}};\n"


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?f?"


def parse_array(text: str, name: str) -> np.ndarray:
    """Read the array ``name`` back from generated C ``text`` (as float64).

    Examples
    --------
    >>> parse_array(c_array("K", np.array([[0.1, -2.0]]), "double"), "K").tolist()
    [[0.1, -2.0]]
    """
    m = re.search(rf"static const \w+ {re.escape(name)}((?:\[\d+\])+) = \{{(.*?)\}};", text, re.S)
    if m is None:
        raise LookupError(f"array {name} not found in the generated code")
    shape = tuple(int(k) for k in re.findall(r"\[(\d+)\]", m.group(1)))
    values = [float(s.rstrip("f")) for s in re.findall(_NUMBER, m.group(2))]
    return np.array(values, dtype=float).reshape(shape)


def comment_text(text: str) -> str:
    """``text`` made safe inside a C block comment, in ASCII.

    Non-ASCII and control characters become ``\\uXXXX``; ``*/`` and ``/*`` (which would end
    the comment, or draw -Wcomment) and ``??`` (a trigraph in C99) are broken apart.

    Examples
    --------
    >>> comment_text("θ */ ??/")
    '\\\\u03b8 * / ? ?/'
    """
    out = "".join(
        c if 0x20 <= ord(c) < 0x7F else f"\\u{ord(c):04x}" if ord(c) < 0x10000 else
        f"\\U{ord(c):08x}"
        for c in text
    )  # fmt: skip
    while "*/" in out or "/*" in out or "??" in out:
        out = out.replace("*/", "* /").replace("/*", "/ *").replace("??", "? ?")
    return out


def comment_block(lines: list[str]) -> str:
    """Lines as one C block comment (each made safe by :func:`comment_text`, and a long
    one wrapped at :data:`WIDTH` columns, its continuation indented)."""
    out = []
    for line in lines:
        text = comment_text(line)
        indent = " " * (len(text) - len(text.lstrip()) + 4)
        wrapped = textwrap.wrap(text, WIDTH - 3, subsequent_indent=indent,
                                break_long_words=False, break_on_hyphens=False)  # fmt: skip
        out += [(" * " + w).rstrip() for w in wrapped] or [" *"]
    return "/*\n" + "\n".join(out) + "\n */\n"


def header_text(name: str, c_type: str, sizes: dict, dt: float, comment: list[str]) -> str:
    """``NAME.h``: the comment, the four macros, the state type and the two prototypes."""
    M = name.upper()
    guard = f"PATTERNGEN_{M}_H"
    return (
        comment_block(comment)
        + f"#ifndef {guard}\n#define {guard}\n\n"
        + '#ifdef __cplusplus\nextern "C" {\n#endif\n\n'
        + f"#define {M}_NX {sizes['nx']} /* controller order */\n"
        + f"#define {M}_NY {sizes['ny']} /* measurements y */\n"
        + f"#define {M}_NU {sizes['nu']} /* inputs u */\n"
        + f"#define {M}_DT {_dt_literal(dt)} /* sampling period [s] */\n\n"
        + f"typedef struct {{\n    {c_type} x[{M}_NX];\n}} {name}_state;\n\n"
        + f"void {name}_init({name}_state *s); /* x = 0 */\n"
        + f"void {name}_step({name}_state *s, const {c_type} y[{M}_NY], {c_type} u[{M}_NU]);\n"
        + "/* u_k = C x_k + D y_k, then x_{k+1} = A x_k + B y_k */\n\n"
        + "#ifdef __cplusplus\n}\n#endif\n\n"
        + f"#endif /* {guard} */\n"
    )


def _dt_literal(dt: float) -> str:
    text = repr(float(dt))  # the shortest decimal that round-trips
    return text if any(c in text for c in ".e") else text + ".0"


def source_text(
    name: str,
    header_file: str,
    c_type: str,
    matrices: dict[str, np.ndarray],
    comment: list[str],
    hopf: dict | None = None,
) -> str:
    """``NAME.c``: the matrices (``static const``), ``NAME_init`` and ``NAME_step``.

    ``matrices`` maps ``"A", "B", "C", "D"`` to arrays; an all-zero matrix is left out of
    the file and of the step (adding its exact zeros would change nothing but the sign of
    a zero). ``hopf`` holds ``xi`` (the state index of each Hopf block's first entry),
    ``h`` (μT) and ``a2`` (a²) for the discrete Andronov–Hopf generator (:mod:`.hopf`).
    """
    M = name.upper()
    zero = {k: not np.any(v) for k, v in matrices.items()}
    zero0 = "0.0f" if c_type == "float" else "0.0"
    arrays = "".join(
        c_array(f"{name}_{k}", v, c_type) + "\n"
        if not zero[k]
        else f"/* {k} = 0 ({v.shape[0]} x {v.shape[1]}): left out of the step */\n\n"
        for k, v in matrices.items()
    )
    if hopf is not None:
        arrays += (
            f"#define {M}_NHOPF {len(hopf['xi'])} /* Andronov-Hopf blocks */\n"
            + c_vector(f"{name}_hopf_xi", hopf["xi"], "int")
            + c_vector(f"{name}_hopf_h", hopf["h"], c_type)
            + c_vector(f"{name}_hopf_a2", hopf["a2"], c_type)
            + "\n"
        )
    t = c_type

    def rows(out: str, count: str, left: str, right: str, what: str) -> str:
        """``out[i] = left x + right y`` for every row i; an all-zero matrix left out."""
        parts = [
            (f"{k.lower()}{v[0]}", k, v, size)  # cx, dy; ax, by
            for k, v, size in ((left, "x", f"{M}_NX"), (right, "y", f"{M}_NY"))
            if not zero[k]
        ]
        body = "".join(f"        {t} {acc} = {zero0};\n" for acc, *_ in parts)
        for acc, k, v, size in parts:
            vec = "s->x[j]" if v == "x" else "y[j]"
            body += (
                f"        for (j = 0; j < {size}; ++j) {{\n"
                f"            {acc} += {name}_{k}[i][j] * {vec};\n        }}\n"
            )
        total = " + ".join(acc for acc, *_ in parts) or zero0
        return (
            f"    for (i = 0; i < {count}; ++i) {{\n{body}"
            f"        {out}[i] = {total}; /* {what} */\n    }}\n"
        )

    step = (
        f"void {name}_step({name}_state *s, const {t} y[{M}_NY], {t} u[{M}_NU])\n{{\n"
        f"    {t} uk[{M}_NU];\n    {t} xn[{M}_NX];\n    int i;\n"
        + ("    int j;\n" if not (zero["A"] and zero["B"] and zero["C"] and zero["D"]) else "")
        + ("    (void)y;\n" if zero["B"] and zero["D"] else "")
        + rows("uk", f"{M}_NU", "C", "D", "u_k = C x_k + D y_k")
        + rows("xn", f"{M}_NX", "A", "B", "x_{k+1} = A x_k + B y_k")
        + (_hopf_step(name, t) if hopf is not None else "")
        + f"    for (i = 0; i < {M}_NU; ++i) {{\n        u[i] = uk[i];\n    }}\n"
        + f"    for (i = 0; i < {M}_NX; ++i) {{\n        s->x[i] = xn[i];\n    }}\n}}\n"
    )
    init = (
        f"void {name}_init({name}_state *s)\n{{\n    int i;\n"
        f"    for (i = 0; i < {M}_NX; ++i) {{\n        s->x[i] = {zero0};\n    }}\n}}\n\n"
    )
    return comment_block(comment) + f'#include "{header_file}"\n\n' + arrays + init + step


def _hopf_step(name: str, t: str) -> str:
    """The Andronov–Hopf correction: ``xn_b += g Λ_b ξ_b``, ``g = μT(a² − ‖ξ_b‖²)`` (.hopf)."""
    M, A = name.upper(), f"{name}_A"
    return (
        f"    for (i = 0; i < {M}_NHOPF; ++i) {{ /* xi_b+ = (1 + g) Lam_b xi_b + ... */\n"
        f"        const int k = {name}_hopf_xi[i];\n"
        f"        const {t} r2 = s->x[k] * s->x[k] + s->x[k + 1] * s->x[k + 1];\n"
        f"        const {t} g = {name}_hopf_h[i] * ({name}_hopf_a2[i] - r2);\n"
        f"        xn[k] += g * ({A}[k][k] * s->x[k] + {A}[k][k + 1] * s->x[k + 1]);\n"
        f"        xn[k + 1] += g * ({A}[k + 1][k] * s->x[k] + {A}[k + 1][k + 1] * s->x[k + 1]);\n"
        "    }\n"
    )
