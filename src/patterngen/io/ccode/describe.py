"""The header comment of an export: what the code is, what it was designed for, how to use it.

Plain lines of text (made safe for C by :func:`.templates.comment_block`), ASCII Greek
(``Lam``, ``Pi``, ``xi``): what the controller is (the discrete Theorem 2's (48d) of
Ludeke & Iwasaki, IEEE TAC, doi:10.1109/TAC.2023.3326866), the plant and pattern sizes,
Λ's eigenvalues, dt, the cost and its accuracy, the patterngen version, which y index is
which measurement and which u index which input, the state's meaning, the steady-state
pattern the loop converges to (``x → Xξ, u → Uξ, p → Πξ, ξ_{k+1} = Λξ_k``, each mode of Λ
with its frequency per sample and in rad/s), and the numerics (operation count, float
error).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["flop_count", "header_comment", "pattern_modes"]

#: Matrices printed in the header (for X) only up to this many entries.
MAX_PRINTED = 400
#: Eigenvalues of Λ closer than this (relative to max(1, ‖Λ‖)) are one mode.
CLUSTER_TOL = 1e-6


def _num(z: complex | float, digits: int = 10) -> str:
    z = complex(z)
    if abs(z.imag) <= 1e-15 * max(1.0, abs(z)):
        return f"{z.real:.{digits}g}"
    return f"{z.real:.{digits}g} +/- {abs(z.imag):.{digits}g}i"


def pattern_modes(Lam, dt: float) -> list[str]:
    """One line per mode of Λ (a conjugate pair is one mode): what it does, how fast.

    Examples
    --------
    >>> c, s = np.cos(0.1), np.sin(0.1)
    >>> for line in pattern_modes(np.array([[c, s, 0], [-s, c, 0], [0, 0, 1.0]]), 0.1):
    ...     print(line)
    lambda = 1: constant
    lambda = 0.995004165 +/- 0.0998334166i, |lambda| = 1: oscillation, 0.1 rad/sample =
    1 rad/s (0.159155 Hz), period 62.8319 samples
    """
    Lam = np.asarray(Lam, dtype=float)
    tol = CLUSTER_TOL * max(1.0, float(np.linalg.norm(Lam)))
    groups: list[list[complex]] = []
    for z in np.linalg.eigvals(Lam):
        if z.imag < -tol:
            continue  # listed with its conjugate
        for g in groups:
            if abs(g[0] - z) <= tol:
                g.append(z)
                break
        else:
            groups.append([z])
    lines = []
    for g in sorted(groups, key=lambda g: (abs(np.angle(g[0])), abs(g[0]))):
        lam = complex(np.mean(g))
        m = len(g)
        chain = _chain_length(Lam, lam, m, tol)
        angle, modulus = abs(float(np.angle(lam))), abs(lam)
        head = f"lambda = {_num(lam, 9)}"
        if abs(lam.imag) > tol:
            head += f", |lambda| = {modulus:.9g}"
        if m > 1:
            head += f" (multiplicity {m}" + (f", Jordan chain of length {chain})" if chain > 1
                                              else ")")  # fmt: skip
        if angle <= tol:
            kind = "constant"
        elif abs(angle - math.pi) <= tol:
            kind = f"alternating sign every sample (pi rad/sample = {math.pi / dt:.6g} rad/s)"
        else:
            kind = (f"oscillation, {angle:.6g} rad/sample = {angle / dt:.6g} rad/s "
                    f"({angle / dt / (2 * math.pi):.6g} Hz), period {2 * math.pi / angle:.6g} "
                    "samples")  # fmt: skip
        if chain > 1 and angle <= tol:
            kind = f"polynomial of degree {chain - 1} in k" + (" (constant + ramp)" if chain == 2
                                                             else "")  # fmt: skip
        elif chain > 1:
            kind += f", times a polynomial of degree {chain - 1} in k"
        if abs(modulus - 1.0) > tol:
            kind += f", growing by {modulus:.9g} per sample"
        lines.append(f"{head}: {kind}")
    return lines


def _chain_length(Lam, lam: complex, m: int, tol: float) -> int:
    """Longest Jordan chain of λ: the smallest k with rank((Λ − λI)^k) = r − m."""
    r = Lam.shape[0]
    N = Lam - lam * np.eye(r)
    P = np.eye(r, dtype=complex)
    for k in range(1, m + 1):
        P = P @ N
        if np.linalg.matrix_rank(P, tol=math.sqrt(tol) * max(1.0, np.linalg.norm(P))) <= r - m:
            return k
    return m


def _matrix(name: str, M, digits: int = 6) -> list[str]:
    """``name = [...]`` one row per line, entries below 1e-12·max|M| (rounding) shown as 0."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    M = np.where(np.abs(M) <= 1e-12 * float(np.max(np.abs(M), initial=0.0)), 0.0, M)
    cells = [[f"{v:.{digits}g}" for v in row] for row in M]
    width = max(len(c) for row in cells for c in row)
    rows = ["[" + ", ".join(c.rjust(width) for c in row) + "]" for row in cells]
    pad = " " * (len(name) + 3)
    return [f"{name} = {rows[0]}", *(pad + row for row in rows[1:])]


def _span(first: int, last: int) -> str:
    return f"x[{first}]" if first == last else f"x[{first}] .. x[{last}]"


def flop_count(sizes: dict[str, int], zero: dict[str, bool], hopf_blocks: int = 0) -> tuple:
    """(multiplications, additions) of one step, as the generated loops do them."""
    nx, ny, nu = sizes["nx"], sizes["ny"], sizes["nu"]
    mul = add = 0
    for rows, left, right in ((nu, "C", "D"), (nx, "A", "B")):
        terms = (0 if zero[left] else nx) + (0 if zero[right] else ny)
        mul += rows * terms
        add += rows * terms + (rows if not (zero[left] or zero[right]) else 0)
    return mul + 9 * hopf_blocks, add + 6 * hopf_blocks


def header_comment(
    *, name, c_type, real, names, version, flops, hopf=None, float_error=None
) -> list[str]:
    """The lines of the header comment (module docstring)."""
    s = real.sizes
    res = real.result
    lines = [
        f"{name}.h / {name}.c: a sampled-data controller generated by patterngen {version}.",
        "Generated code: do not edit, regenerate it from the design.",
        "",
    ]
    if res is not None:
        lines += [
            "The optimal sampled-data pattern-generation controller (48d) of the discrete",
            'Theorem 2 (Ludeke & Iwasaki, "Linear Optimal Control for Autonomous Pattern',
            'Generation", IEEE TAC 2023, doi:10.1109/TAC.2023.3326866): a Kalman estimate',
            "xhat, the pattern generator xi and the direct term D from the innovation, as the",
            "discrete LTI system from the measurements y to the inputs u",
        ]
    else:
        lines += ["A discrete LTI controller from the measurements y to the inputs u"]
    lines += [
        "    u_k     = C x_k + D y_k",
        "    x_{k+1} = A x_k + B y_k",
        f"(A, B, C, D: {name}_A ... {name}_D in {name}.c, exactly the design's matrices).",
    ]
    if hopf is not None:
        lines += [
            "Its pattern generator is replaced by the discrete Andronov-Hopf generator, the",
            "counterpart of (54): for each oscillation block xi_b (below) the update gains",
            "    g Lam_b xi_b,  g = mu*T*(a^2 - |xi_b|^2)   (xi_b from before the step),",
            "so that |xi_b| is regulated to the amplitude a.",
        ]
    lines += [
        "",
        f"Use: {name}_state s; {name}_init(&s); then once per sample, every {name.upper()}_DT",
        f"seconds, {name}_step(&s, y, u) with the newest measurement y, and apply u at once",
        "(u_k depends on y_k through D). No allocation, no global written (one state per",
        "controller instance; reentrant); y and u may share memory.",
        f"Constant time per step: {flops[0]} multiplications and {flops[1]} additions.",
        "",
    ]
    lines += _designed_for(real, hopf) if res is not None else [f"dt = {real.dt!r} s", ""]
    lines += ["Signals (index in y[] and u[] -> signal)"]
    lines += [f"  y[{k}]  <- {n}" for k, n in enumerate(names["y"])]
    lines += [f"  u[{k}]  -> {n}" for k, n in enumerate(names["u"])]
    lines += ["", "State"]
    if res is not None:
        n, r = res.plant.n, res.pattern.r
        lines += [
            f"  {_span(0, n - 1)}  xhat: the estimate of the plant state x_k before y_k",
            f"  {_span(n, n + r - 1)}  xi: the pattern generator (the pattern's phase)",
            "",
        ]
        lines += _steady_state(res, hopf)
    else:
        lines += [f"  {_span(0, s['nx'] - 1)}  the controller state", ""]
    lines += _numerics(c_type, s, float_error)
    return lines


def _designed_for(real, hopf) -> list[str]:
    res = real.result
    p, pat = res.plant, res.pattern
    eigs = ", ".join(_num(z, 9) for z in pat.eigenvalues() if z.imag >= 0)
    acc = f"{res.accuracy:.1e}" if np.isfinite(res.accuracy) else "unknown"
    lines = [
        "Designed for",
        f"  plant    n = {p.n} states, n_u = {p.n_u} inputs, n_y = {p.n_y} measurements,",
        f"           n_w = {p.n_w} disturbances, n_z = {p.n_z} performance outputs",
        f"  pattern  r = {pat.r}, eigenvalues of Lam: {eigs}",
        f"  dt       {real.dt!r} s",
        f"  cost     gamma* = {res.cost:.12g} (the H2 cost of the transient, relative",
        f"           accuracy {acc})",
    ]
    if hopf is not None:
        lines += ["           (of the linear design; the Hopf generator changes the transient)"]
    return [*lines, ""]


def _steady_state(res, hopf) -> list[str]:
    lines = [
        "Steady state: after any disturbance the loop converges to the pattern",
        "    x_k -> X xi_k,  u_k -> U xi_k,"
        + ("  p_k -> Pi xi_k," if res.pattern.Pi is not None else "")
        + "  xi_{k+1} = Lam xi_k,",
        "with a xi_0 the controller picks for that disturbance (it re-plans). Modes of Lam:",
    ]
    lines += [f"  {m}" for m in pattern_modes(res.pattern.Lam, res.plant.dt)]
    if hopf is not None:
        for b, k in enumerate(hopf.xi):
            lines += [
                f"Hopf block {b}: xi_b = (x[{k}], x[{k + 1}]) = (xi[{k - res.plant.n}], "
                f"xi[{k - res.plant.n + 1}]), "
                f"rotation {hopf.angle[b]:.6g} rad/sample = {hopf.angle[b] / hopf.dt:.6g} rad/s,",
                f"  amplitude a = {hopf.amplitude[b]:.9g}, mu = {hopf.mu[b]:.9g}: "
                f"mu*T*a^2 = {hopf.h[b] * hopf.a2[b]:.6g} in (0, 1), |xi_b| -> a for",
                f"  |xi_b| < sqrt(a^2 + 1/(mu*T)) = "
                f"{math.sqrt(hopf.a2[b] + 1 / hopf.h[b]):.6g} (the radius map is stable there).",
            ]
        lines += ["xi = 0 is an unstable equilibrium: any disturbance starts the oscillation."]
    lines += ["Lam, Pi, U and X (6 digits; entries below 1e-12 of the largest shown as 0):"]
    for name, M in (("Lam", res.pattern.Lam), ("Pi", res.pattern.Pi), ("U", res.U), ("X", res.X)):
        if M is None:
            continue
        if np.size(M) > MAX_PRINTED:
            lines.append(f"{name}: {M.shape[0]} x {M.shape[1]}, in the design (--json, --save)")
        else:
            lines += _matrix(name, M)
    return [*lines, ""]


def _numerics(c_type: str, sizes, err) -> list[str]:
    if c_type == "double":
        return [
            "Numerics: double (IEEE 754 binary64). Every entry is printed with 17 significant",
            "digits, which round-trip: the arithmetic is the recursion's, up to the order of",
            "summation within each row (each of C x, D y, A x, B y is summed in index order,",
            "then C x + D y and A x + B y); another implementation differs by about",
            f"{sizes['nx'] + sizes['ny']} * 1.1e-16 relative to the sum of |terms| of a row.",
            "Do not compile with -ffast-math; contracting a*b + c into an FMA changes rounding",
            "at that level too.",
        ]
    lines = [
        "Numerics: float (IEEE 754 binary32) arrays and arithmetic; every entry rounded to",
        "float and printed with 9 significant digits (which round-trip binary32).",
        f"Measured error against double: max|u_f - u_d| / max|u_d| = {err.relative:.2e}",
        f"over {err.steps} samples of {err.sequence}",
        "(numpy float32 against float64"
        + (", the plant in float64)." if err.eigenvalue_shift is not None else ")."),
    ]
    if err.eigenvalue_shift is not None:
        lines += [
            f"Rounding to float moves the loop's pattern eigenvalues by up to "
            f"{err.eigenvalue_shift:.1e}",
            "(a slow drift of the pattern's amplitude or phase over ~1/that samples); its",
            f"transient modes stay inside the unit circle (radius {err.transient_radius:.6g}).",
        ]
    return lines
