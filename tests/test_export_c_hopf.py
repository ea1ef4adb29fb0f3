"""The discrete Andronov–Hopf generator (patterngen.io.ccode.hopf) and its C export.

(a) The radius map ρ⁺ = ρ(1 + h(a² − ρ²)): a is stable exactly for 0 < ha² < 1 and
    attracts every 0 < ρ < √(a² + 1/h); μ = 0 is the linear generator.
(b) The compiled Hopf step (sanitizers on) equals the Python twin on random measurements;
    in closed loop with the sampled plant (ctypes) it equals simulate_hopf_discrete within
    the first-order rounding bound, and the amplitude converges to a in both.
(c) Refusals: no oscillation block, a non-rotation oscillation block, parameters outside
    the stability region, a plain StateSpace.
"""

from __future__ import annotations

import math
import re

import control
import numpy as np
import pytest

import patterngen as pg
from cbuild import (
    CStep,
    build_shared,
    closed_loop,
    compile_driver,
    flat,
    hopf_loop_bound,
    needs_cc,
    run_driver,
)
from patterngen.errors import ExportError
from patterngen.examples import double_integrator
from patterngen.io.ccode import controller_recursion, simulate_hopf_discrete
from patterngen.io.ccode.hopf import DiscreteHopf, discrete_hopf
from patterngen.simulate import simulate_linear
from patterngen.systems.chain import oscillator_chain


def sampled(pattern, T=0.1):
    """A chain of 4 masses (n = 8, two forces, two position sensors), sampled at T."""
    plant, _ = oscillator_chain(4, stride=2)
    return pg.design(*pg.c2d(plant, pattern, T))


@pytest.fixture(scope="module")
def two_oscillators():
    """Two rotation blocks (0.7 and 1.6 rad/s) and a constant: r = 5, ξ = x_K[8:13]."""
    return sampled(
        pg.combine(
            pg.oscillation(0.7, [1.0, 1.0], [0.0, np.pi / 2]),
            pg.oscillation(1.6, [0.5, 0.5], [0.0, np.pi]),
            pg.constant([0.2, 0.2]),
        )
    )


def radius_map(rho, h, a2, steps):
    for _ in range(steps):
        rho = rho * (1.0 + h * (a2 - rho * rho))
    return rho


# (a) ----------------------------------------------------------------------------------


@pytest.mark.parametrize("ha2", [0.05, 0.3, 0.5, 0.8, 0.97])
def test_the_amplitude_attracts_every_radius_below_the_bound(ha2):
    a, h = 0.7, ha2 / 0.49
    top = math.sqrt(a * a + 1.0 / h)
    rho = np.linspace(1e-6, top * (1 - 1e-6), 2001)
    assert np.allclose(radius_map(rho, h, a * a, 20000), a, rtol=1e-9, atol=0)
    beyond = math.sqrt(a * a + 2.0 / h) * 1.01  # |f(ρ)| > ρ: the radius diverges
    with np.errstate(over="ignore", invalid="ignore"):
        far = radius_map(np.array([beyond]), h, a * a, 200)[0]
    assert not np.isfinite(far) or abs(far) > 1e6


@pytest.mark.parametrize("ha2", [1.001, 1.2])
def test_outside_the_region_the_amplitude_is_unstable(ha2):
    a = 1.0
    rho = radius_map(np.array([a * (1 + 1e-9)]), ha2, 1.0, 20000)[0]
    assert abs(rho - a) > 1e-3  # |f'(a)| = |1 − 2ha²| > 1: the fixed point repels


def test_mu_zero_is_the_linear_generator(two_oscillators):
    K = two_oscillators.controller
    lin = DiscreteHopf(xi=(8, 10), amplitude=(1.0, 1.0), mu=(0.0, 0.0), dt=0.1, h=(0.0, 0.0),
                       a2=(1.0, 1.0), angle=(0.1, 0.23))  # fmt: skip
    Y = np.random.default_rng(3).standard_normal((50, 2))
    u_lin = controller_recursion(K.A, K.B, K.C, K.D, Y)
    assert np.array_equal(controller_recursion(K.A, K.B, K.C, K.D, Y, hopf=lin), u_lin)


def test_each_block_gets_its_amplitude_in_closed_loop(two_oscillators):
    w0 = np.ones(two_oscillators.plant.n_w)
    sim = simulate_hopf_discrete(two_oscillators, amplitude=[0.4, 0.2], mu=[3.0, 10.0],
                                 steps=3000, w0=w0)  # fmt: skip
    assert sim.hopf.xi == (8, 10)
    assert np.allclose(sim.radius[-1], [0.4, 0.2], rtol=1e-6)
    lin = simulate_linear(two_oscillators.plant, two_oscillators.controller, sim.t,
                          impulses=[(0.0, w0)])  # fmt: skip
    r_lin = np.hypot(lin.x_K[-1, 8], lin.x_K[-1, 9])  # the linear loop keeps its ρ_o
    assert abs(r_lin - 0.4) > 1e-2


# (b) ----------------------------------------------------------------------------------


@needs_cc
@pytest.mark.parametrize("c_type", ["double", "float"])
def test_the_compiled_hopf_step_equals_its_python_twin(tmp_path, two_oscillators, c_type):
    K = two_oscillators.controller
    out = pg.export_c(two_oscillators, tmp_path / "hopf.c", generator="hopf",
                      amplitude=[0.4, 0.2], mu=[3.0, 10.0], c_type=c_type)  # fmt: skip
    src = out.source.read_text()
    assert "#define HOPF_NHOPF 2" in src and "hopf_hopf_xi[2] = {8, 10}" in src
    assert "mu*T*a^2 = 0.048 in (0, 1)" in flat(out.header.read_text())
    Y = 0.1 * np.random.default_rng(5).standard_normal((80, 2))
    u_c = run_driver(compile_driver(tmp_path, "hopf", c_type), Y)
    dtype = np.float32 if c_type == "float" else np.float64
    u_py = controller_recursion(K.A, K.B, K.C, K.D, Y, dtype=dtype, hopf=out.hopf)
    scale = float(np.max(np.abs(u_py)))
    if c_type == "double":  # the same operations up to summation order, 80 steps
        tol = 1e-12 * scale
    else:  # two float32 evaluations differ by about as much as one differs from double
        u_d = controller_recursion(K.A, K.B, K.C, K.D, Y, hopf=out.hopf)
        tol = 10 * float(np.max(np.abs(u_py - u_d))) + 10 * np.finfo(np.float32).eps * scale
    assert np.max(np.abs(u_c - u_py)) <= tol


@needs_cc
def test_the_hopf_step_in_closed_loop_regulates_the_amplitude(tmp_path, two_oscillators):
    res = two_oscillators
    out = pg.export_c(res, tmp_path / "hl.c", generator="hopf", amplitude=[0.4, 0.2],
                      mu=[3.0, 10.0])  # fmt: skip
    step = CStep(build_shared(tmp_path, "hl"), "hl", **out.sizes)
    w0 = np.ones(res.plant.n_w)
    steps = 3000
    _, u_c = closed_loop(res.plant, step.step, steps, w0)
    sim = simulate_hopf_discrete(res, amplitude=[0.4, 0.2], mu=[3.0, 10.0], steps=steps, w0=w0)
    first = 400  # the bound's cost grows with the square of the horizon
    bound = hopf_loop_bound(res.plant, res.controller, out.hopf, sim.x[:first],
                            sim.x_K[:first], w0)  # fmt: skip
    assert np.all(np.abs(u_c[:first] - sim.u[:first]) <= bound)
    assert np.allclose(sim.radius[-1], [0.4, 0.2], rtol=1e-6)
    xi_c = np.array(step.state[:])  # the C controller's own state at the end
    assert np.allclose([np.hypot(*xi_c[8:10]), np.hypot(*xi_c[10:12])], [0.4, 0.2], rtol=1e-6)
    assert np.max(np.abs(u_c[-200:] - sim.u[-200:])) <= 1e-6 * np.max(np.abs(sim.u))


# (c) ----------------------------------------------------------------------------------


def test_refusals_are_one_line(tmp_path, two_oscillators):
    constant_only = sampled(pg.constant([1.0, 1.0]))
    cases = [
        (constant_only, 1.0, 1.0, "needs an oscillation block"),
        (two_oscillators, 1.0, 20.0, "0 < mu*T*a^2 < 1"),
        (two_oscillators, 1.0, -1.0, "positive"),
        (two_oscillators, float("nan"), 1.0, "positive and finite"),
        (two_oscillators, [1.0, 1.0, 1.0], 1.0, "one per oscillation block (2)"),
        (control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]], dt=0.1), 1.0, 1.0, "design itself"),
    ]
    for obj, a, mu, match in cases:
        with pytest.raises(ExportError, match=re.escape(match)) as e:
            pg.export_c(obj, tmp_path / "k.c", generator="hopf", amplitude=a, mu=mu)
        assert "\n" not in str(e.value)
    assert list(tmp_path.iterdir()) == []


def test_a_non_rotation_oscillation_block_is_refused():
    c, s = math.cos(0.2), math.sin(0.2)
    S = np.array([[1.0, 0.5], [0.0, 2.0]])
    skew = S @ np.array([[c, s], [-s, c]]) @ np.linalg.inv(S)  # eigenvalues e^{±0.2i}
    plant, _, _, _ = double_integrator()
    pd, pat = pg.c2d(plant, pg.oscillation(1.0, [1.0], [0.0]), 0.1)
    res = pg.design(pd, pg.TargetPattern(skew, pat.Pi @ np.linalg.inv(S), dt=0.1))
    with pytest.raises(ExportError, match="not a rotation"):
        discrete_hopf(res, 1.0, 1.0)
