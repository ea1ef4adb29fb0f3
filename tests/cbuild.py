"""Compile and run exported C controllers (tests/test_export_c*.py).

Two builds of the generated files:

* an executable with a small driver, compiled with exactly the issue's flags
  ``cc -std=c99 -Wall -Wextra -Werror -pedantic -fsanitize=address,undefined``; the driver
  reads n_y numbers per line from stdin and prints u with ``%.17g`` (run with
  ``UBSAN_OPTIONS=halt_on_error=1``, and any sanitizer report fails the test);
* a shared library for ctypes (``-shared -fPIC``), without sanitizers: an ASan-instrumented
  library can only be loaded into a process whose first library is the ASan runtime, so
  the sanitized shared library is exercised in a subprocess started with
  ``LD_PRELOAD=libasan.so libubsan.so`` (:func:`sanitizer_preload`), never in pytest's own.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(
    CC is None, reason="no C compiler (cc or gcc) on PATH: the exported C cannot be compiled"
)
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
SANITIZE = ["-fsanitize=address,undefined"]
RUN_ENV = {**os.environ, "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1"}


def driver_text(name: str, c_type: str = "double") -> str:
    """A C driver: y from stdin (n_y numbers per sample), u to stdout with %.17g."""
    M = name.upper()
    return f"""#include <stdio.h>
#include "{name}.h"

int main(void)
{{
    {name}_state s;
    {c_type} y[{M}_NY];
    {c_type} u[{M}_NU];
    double v;
    int i;
    {name}_init(&s);
    for (;;) {{
        for (i = 0; i < {M}_NY; ++i) {{
            if (scanf("%lf", &v) != 1) {{
                return 0;
            }}
            y[i] = ({c_type})v;
        }}
        {name}_step(&s, y, u);
        for (i = 0; i < {M}_NU; ++i) {{
            printf("%.17g%c", (double)u[i], i + 1 < {M}_NU ? ' ' : '\\n');
        }}
    }}
}}
"""


def _cc(args: list[str], cwd: Path) -> None:
    proc = subprocess.run([CC, *args], cwd=cwd, capture_output=True, text=True)
    assert proc.returncode == 0 and not proc.stderr.strip(), proc.stderr


def compile_driver(directory: Path, name: str, c_type: str = "double") -> Path:
    """``directory/NAME.c`` with the driver, compiled with the issue's flags."""
    (directory / f"drive_{name}.c").write_text(driver_text(name, c_type))
    exe = directory / f"drive_{name}"
    _cc([*STRICT, *SANITIZE, f"{name}.c", f"drive_{name}.c", "-o", exe.name], directory)
    return exe


def run_driver(exe: Path, Y: np.ndarray) -> np.ndarray:
    """u for the measurements ``Y`` (one row per sample), from the compiled driver."""
    text = "\n".join(" ".join(repr(float(v)) for v in row) for row in np.atleast_2d(Y))
    proc = subprocess.run(
        [str(exe)], input=text + "\n", capture_output=True, text=True, env=RUN_ENV
    )
    assert proc.returncode == 0 and not proc.stderr.strip(), proc.stderr
    return np.array([[float(v) for v in line.split()] for line in proc.stdout.splitlines()])


def build_shared(directory: Path, name: str, *, sanitize: bool = False) -> Path:
    """``libNAME.so`` from ``directory/NAME.c`` (strict flags; sanitizers only on request)."""
    lib = directory / f"lib{name}{'_san' if sanitize else ''}.so"
    flags = [*STRICT, *(SANITIZE if sanitize else ["-O2"]), "-shared", "-fPIC"]
    _cc([*flags, f"{name}.c", "-o", lib.name], directory)
    return lib


def sanitizer_preload() -> str | None:
    """``LD_PRELOAD`` for a sanitized shared library, or None when the runtimes are absent."""
    libs = []
    for lib in ("libasan.so", "libubsan.so"):
        path = subprocess.run([CC, f"-print-file-name={lib}"], capture_output=True, text=True)
        found = path.stdout.strip()
        if path.returncode != 0 or not os.path.isabs(found) or not os.path.exists(found):
            return None
        libs.append(found)
    return " ".join(libs)


class CStep:
    """``NAME_init`` / ``NAME_step`` of a compiled shared library, through ctypes."""

    def __init__(self, lib: Path, name: str, nx: int, ny: int, nu: int, c_type="double"):
        self.real = ctypes.c_float if c_type == "float" else ctypes.c_double
        self.dtype = np.float32 if c_type == "float" else np.float64
        self.lib = ctypes.CDLL(str(lib))
        self.init = getattr(self.lib, f"{name}_init")
        self.step_fn = getattr(self.lib, f"{name}_step")
        self.state = (self.real * nx)()
        self.y = (self.real * ny)()
        self.u = (self.real * nu)()
        self.init.restype = self.step_fn.restype = None
        self.reset()

    def reset(self) -> None:
        self.init(ctypes.byref(self.state))

    def step(self, y) -> np.ndarray:
        for k, v in enumerate(np.asarray(y, dtype=float)):
            self.y[k] = float(self.dtype(v))
        self.step_fn(ctypes.byref(self.state), self.y, self.u)
        return np.array(self.u[:], dtype=float)


def closed_loop(plant, step, steps: int, w0) -> tuple[np.ndarray, np.ndarray]:
    """The sampled plant in closed loop with a step function u = step(y): (x, u) per sample.

    ``x⁺ = Ax + B1w + B2u``, ``y = C2x + D2w``, ``w(0) = w0`` and 0 after — the loop of
    ``patterngen.simulate.simulate_discrete`` with an impulse at t = 0.
    """
    x = np.zeros(plant.n)
    X, U = np.empty((steps, plant.n)), np.empty((steps, plant.n_u))
    for k in range(steps):
        w = np.asarray(w0, dtype=float) if k == 0 else np.zeros(plant.n_w)
        u = step(plant.C2 @ x + plant.D2 @ w)
        X[k], U[k] = x, u
        x = plant.A @ x + plant.B1 @ w + plant.B2 @ u
    return X, U


def recursion(A, B, C, D, Y, *, states=False):
    """``u_k = C x_k + D y_k``, ``x_{k+1} = A x_k + B y_k`` from x_0 = 0 (the JSON controller);
    with ``states`` also the states x_k."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
    x, U, X = np.zeros(A.shape[0]), [], []
    for y in np.atleast_2d(Y):
        X.append(x)
        U.append(C @ x + D @ y)
        x = A @ x + B @ y
    return (np.array(U), np.array(X)) if states else np.array(U)


def _propagate(A: np.ndarray, local: np.ndarray) -> np.ndarray:
    """``E_k = Σ_{j<k} |A^{k−1−j}| δ_j`` (entrywise): the first-order bound on the state
    error at step k of ``e⁺ = A e + δ`` when every step j adds an error ``|δ_j| ≤ local[j]``."""
    N, d = local.shape
    powers = np.empty((N, d, d))
    P = np.eye(d)
    for k in range(N):
        powers[k] = np.abs(P)
        P = A @ P
    E = np.zeros((N, d))
    for k in range(1, N):
        E[k] = np.einsum("jab,jb->a", powers[:k][::-1], local[:k])
    return E


def recursion_bound(A, B, C, D, X, Y) -> np.ndarray:
    """Entrywise first-order bound on ``|u_k − u'_k|`` between two implementations of the
    recursion that sum in different orders (X: the states along the run, Y: the inputs).

    A sum of m products is off by at most m·eps·Σ|terms| in each implementation (twice that
    for their difference); a state error propagates through A (Higham, *Accuracy and
    Stability of Numerical Algorithms*, 2nd ed., §3.1 and §3.5, to first order).
    """
    A, B, C, D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
    eps, m = np.finfo(float).eps, A.shape[0] + B.shape[1] + 1
    X, Y = np.abs(X), np.abs(np.atleast_2d(Y))
    local_x = 2 * m * eps * (X @ np.abs(A).T + Y @ np.abs(B).T)
    local_u = 2 * m * eps * (X @ np.abs(C).T + Y @ np.abs(D).T)
    return local_u + _propagate(A, local_x) @ np.abs(C).T


def loop_bound(plant, K, x, x_K, w0) -> np.ndarray:
    """Entrywise first-order bound on ``|u_k − u'_k|`` between two evaluations of the closed
    loop of the sampled plant with the controller K that round differently: this module's
    :func:`closed_loop` (y, then u, then the updates) and patterngen.simulate's, which
    iterates the closed-loop matrix (whose products are rounded too). Every rounded
    quantity is bounded by m·eps times the magnitudes of its terms, two nesting levels and
    two implementations (4 m eps); the state error propagates through A_cl.
    """
    A, B1, B2, C2, D2 = (np.asarray(getattr(plant, k), dtype=float)
                         for k in ("A", "B1", "B2", "C2", "D2"))  # fmt: skip
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    N, eps = x.shape[0], np.finfo(float).eps
    m = plant.n + Ak.shape[0] + plant.n_y + plant.n_u + plant.n_w
    W = np.zeros((N, plant.n_w))
    W[0] = w0
    ay = np.abs(x) @ np.abs(C2).T + np.abs(W) @ np.abs(D2).T
    au = np.abs(x_K) @ np.abs(Ck).T + ay @ np.abs(Dk).T
    ax = np.abs(x) @ np.abs(A).T + np.abs(W) @ np.abs(B1).T + au @ np.abs(B2).T
    ak = np.abs(x_K) @ np.abs(Ak).T + ay @ np.abs(Bk).T
    A_cl = np.block([[A + B2 @ Dk @ C2, B2 @ Ck], [Bk @ C2, Ak]])
    E = _propagate(A_cl, 4 * m * eps * np.hstack([ax, ak]))
    Cu = np.hstack([np.abs(Dk) @ np.abs(C2), np.abs(Ck)])
    return 4 * m * eps * au + E @ Cu.T


def hopf_loop_bound(plant, K, hopf, x, x_K, w0) -> np.ndarray:
    """Entrywise first-order bound on ``|u_k − u'_k|`` between two evaluations of the loop of
    the sampled plant with the Hopf controller (:mod:`patterngen.io.ccode.hopf`) whose
    controller steps sum in different orders (the plant's arithmetic is the same in both).

    The local errors are those of the step (2 m eps times the magnitudes of its terms, the
    Hopf correction included); they propagate through the loop's Jacobian along the run,
    ``e_{k+1} = J_k e_k + δ_k``, ``J_k = A_cl + E (g_k L − 2h L ξ_k ξ_kᵀ) Eᵀ`` per block.
    """
    A, B2, C2, D2 = (np.asarray(getattr(plant, k), dtype=float) for k in ("A", "B2", "C2", "D2"))
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    N, n, nk = x.shape[0], plant.n, Ak.shape[0]
    eps, m = np.finfo(float).eps, nk + plant.n_y + 3
    W = np.zeros((N, plant.n_w))
    W[0] = w0
    ay = np.abs(x) @ np.abs(C2).T + np.abs(W) @ np.abs(D2).T
    au = np.abs(x_K) @ np.abs(Ck).T + ay @ np.abs(Dk).T
    ak = np.abs(x_K) @ np.abs(Ak).T + ay @ np.abs(Bk).T
    A_cl = np.block([[A + B2 @ Dk @ C2, B2 @ Ck], [Bk @ C2, Ak]])
    J = np.repeat(A_cl[None], N, axis=0)
    for k0, h, a2 in zip(hopf.xi, hopf.h, hopf.a2, strict=True):
        s = slice(k0, k0 + 2)
        L, xi = Ak[s, s], x_K[:, s]
        r2 = np.sum(xi**2, axis=1)
        Lxi = xi @ L.T
        ak[:, s] += (np.abs(h * (a2 - r2)) + h * (a2 + r2))[:, None] * (np.abs(xi) @ np.abs(L).T)
        Jb = h * (a2 - r2)[:, None, None] * L - 2 * h * Lxi[:, :, None] * xi[:, None, :]
        J[:, n + k0 : n + k0 + 2, n + k0 : n + k0 + 2] += Jb
    local = 2 * m * eps * np.hstack([au @ np.abs(B2).T, ak])
    Phi = np.zeros((0, n + nk, n + nk))
    E = np.zeros((N, n + nk))
    for k in range(N):
        E[k] = np.einsum("jab,jb->a", np.abs(Phi), local[:k]) if k else 0.0
        Phi = np.concatenate([J[k] @ Phi, np.eye(n + nk)[None]])  # Φ(k+1, j+1) = J_k Φ(k, j+1)
    Cu = np.hstack([np.abs(Dk) @ np.abs(C2), np.abs(Ck)])
    return 2 * m * eps * au + E @ Cu.T


def flat(header: str) -> str:
    """The text of a generated header with the comment's `` * `` prefixes and line breaks
    (comments are wrapped at 96 columns) collapsed to single spaces, for searching."""
    return " ".join(" ".join(re.sub(r"^ \* ?", "", line) for line in header.splitlines()).split())
