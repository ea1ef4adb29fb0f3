"""
From design to firmware: the sampled-data controller as C
=========================================================

The cart–pendulum of Section V, sampled at T = 20 ms: the discrete Theorem 2 designs the
optimal sampled-data controller (48d), :func:`patterngen.export_c` writes it as C99
(``pend.h``, ``pend.c``: ``pend_init``, ``pend_step``, no allocation, no mutable
globals), the system's C compiler builds it, and ``ctypes`` runs the compiled step in
closed loop with the sampled plant — next to the Python simulation of the same loop. The
same design is exported in single precision and with the discrete Andronov–Hopf generator
(amplitude regulation, the counterpart of (54)). Without a C compiler the files are still
written, and the example says so.
"""

# %%
import ctypes
import shutil
import subprocess
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import patterngen as pg
from patterngen.io.ccode import simulate_hopf_discrete
from patterngen.reproduce import sampled_data as sd
from patterngen.simulate import simulate_linear
from patterngen.systems import cart_pendulum as cp

T = 0.02
plant, pattern, X, U = sd.sampled_problem("v", T)  # pg.c2d + (9) in discrete time
res = pg.design(plant, pattern, X=X, U=U)
out = Path(tempfile.mkdtemp())
names = {"y": ["cart position x_c [m]"], "u": ["force on the cart [N]"]}
double = pg.export_c(res, out / "pend.c", names=names)
single = pg.export_c(res, out / "pendf.c", c_type="float", names=names)
hopf = pg.export_c(res, out / "pendh.c", generator="hopf", amplitude=0.1, mu=20.0, names=names)
print(
    f"wrote {double.header.name}, {double.source.name}: {double.sizes}, "
    f"{double.flops[0]} multiplications per step"
)
print("\n".join(double.header.read_text().splitlines()[20:44]))

# %%
# Compile each export as a shared library with the strict flags (the tests also build
# them with ``-fsanitize=address,undefined``) and wrap its step for Python.
cc = shutil.which("cc") or shutil.which("gcc")


def c_step(export):
    """``u = step(y)`` of the compiled ``NAME_step``, or None without a compiler."""
    if cc is None:
        return None
    lib = export.source.with_suffix(".so")
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-shared", "-fPIC"]
    subprocess.run([cc, *flags, str(export.source), "-o", str(lib)], check=True)
    real = ctypes.c_float if export.c_type == "float" else ctypes.c_double
    dll = ctypes.CDLL(str(lib))
    state = (real * export.sizes["nx"])()
    y, u = (real * export.sizes["ny"])(), (real * export.sizes["nu"])()
    getattr(dll, f"{export.name}_init")(ctypes.byref(state))
    step = getattr(dll, f"{export.name}_step")

    def call(measurement):
        """One sample: the controller state before the step, and u."""
        before = np.array(state[:])
        y[:] = [float(v) for v in measurement]
        step(ctypes.byref(state), y, u)
        return before, np.array(u[:])

    return call


def c_loop(step, steps, w0):
    """The sampled plant in closed loop with a C step: plant state, controller state, u."""
    x, xs, xks, us = np.zeros(plant.n), [], [], []
    for k in range(steps):
        w = w0 if k == 0 else np.zeros(plant.n_w)
        xk, u = step(plant.C2 @ x + plant.D2 @ w)
        xs.append(x)
        xks.append(xk)
        us.append(u)
        x = plant.A @ x + plant.B1 @ w + plant.B2 @ u
    return np.array(xs), np.array(xks), np.array(us)


steps = 750  # 15 s
w0 = cp.impulse(0.6) / np.sqrt(T)  # d = 0.6 δ(t), sampled (c2d's scaling)
t = np.arange(steps) * T
py = simulate_linear(plant, res.controller, t, impulses=[(0.0, w0)])
py_hopf = simulate_hopf_discrete(res, amplitude=0.1, mu=20.0, steps=steps, w0=w0)
runs = {e.name: c_step(e) for e in (double, single, hopf)}
if cc is None:
    print("no C compiler (cc, gcc) found: the C files were written but are not run here")
else:
    loops = {k: c_loop(step, steps, w0) for k, step in runs.items()}
    scale = np.max(np.abs(py.u))
    for key, ref in (("pend", py.u), ("pendf", py.u), ("pendh", py_hopf.u)):
        print(
            f"{key}: max |u_C - u_Python| / max |u| = "
            f"{np.max(np.abs(loops[key][2] - ref)) / scale:.2e}"
        )
    print(
        f"stated float error: {single.float_error.relative:.2e} "
        f"over {single.float_error.steps} samples"
    )

# %%
# The C controller in the loop: θ and u from the compiled double step on top of the
# Python simulation, their difference (double and float) against the float error the
# header states, and the Hopf export regulating the oscillation's amplitude in ξ.
fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
top = (  # (axis, Python trace, index into the C loop, labels, y label)
    (axes[0, 0], py.x, 0, ("Python (48d)", "compiled C, double"), "θ [rad]"),
    (axes[0, 1], py.u, 2, ("Python", "compiled C"), "u: force [N]"),
)
for ax, trace, part, (python, compiled), ylabel in top:
    ax.plot(t, trace[:, 0], lw=3, alpha=0.4, label=python)
    if cc is not None:
        ax.plot(t, loops["pend"][part][:, 0], "k--", lw=1, label=compiled)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
ax = axes[1, 0]
if cc is not None:
    for key, label in (("pend", "double"), ("pendf", "float")):
        diff = np.abs(loops[key][2][:, 0] - py.u[:, 0]) / scale
        ax.semilogy(t, np.maximum(diff, 1e-18), label=f"C {label}")
    ax.axhline(single.float_error.relative, color="C1", ls=":", label="stated float error")
    ax.set_ylim(1e-18, 30 * single.float_error.relative)
else:
    ax.text(0.5, 0.5, "no C compiler here", ha="center", transform=ax.transAxes)
ax.set_ylabel("|u_C − u_Python| / max|u|")
ax.set_xlabel("time [s]")
ax.legend(fontsize=8)
ax = axes[1, 1]
k = hopf.hopf.xi[0]
ax.plot(t, py_hopf.radius[:, 0], lw=3, alpha=0.4, label="Python, Hopf generator")
if cc is not None:
    xk = loops["pendh"][1]
    ax.plot(t, np.hypot(xk[:, k], xk[:, k + 1]), "k--", lw=1, label="compiled C, Hopf")
ax.plot(t, np.hypot(py.x_K[:, k], py.x_K[:, k + 1]), label="linear generator (48d)")
ax.axhline(0.1, color="k", ls=":", label="amplitude a = 0.1")
ax.set_ylabel("‖ξ₁‖ (oscillation block)")
ax.set_xlabel("time [s]")
ax.legend(fontsize=8)
fig.suptitle(f"From design to firmware: the cart–pendulum at T = {T * 1e3:g} ms in C")
fig.tight_layout()
plt.show()
