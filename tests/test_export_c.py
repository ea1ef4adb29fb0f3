"""pg.export_c: the generated C compiles cleanly and reproduces the controller it exports.

(a) Random sampled-data designs (pg.c2d of tests/conftest.py's random plants, the discrete
    Theorem 2), with and without a direct term (D = 0 through a plain StateSpace): the
    files compile with ``-std=c99 -Wall -Wextra -Werror -pedantic
    -fsanitize=address,undefined``, and on random measurements u equals the recursion of
    the design's own A, B, C, D to 1e-12 relative to max|u| (the arithmetic is the
    recursion's up to summation order: ~1e-16 per sum).
(b) Through ctypes, the C step closes the loop with the sampled plant, and the response
    equals patterngen.simulate's discrete simulation of the same loop; once more with the
    sanitized shared library in a subprocess (LD_PRELOAD of the sanitizer runtimes).
(c) float: the C response in closed loop is within a tolerance derived from the error the
    header states.
(d) Literals round-trip, comments are safe, and every refusal is one line.
"""

from __future__ import annotations

import dataclasses
import math
import re
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import patterngen as pg
from cbuild import (
    CStep,
    build_shared,
    closed_loop,
    compile_driver,
    flat,
    loop_bound,
    needs_cc,
    recursion,
    recursion_bound,
    run_driver,
    sanitizer_preload,
)
from conftest import PATTERN_KINDS, random_lam, random_plant
from patterngen.errors import ExportError
from patterngen.io.ccode.templates import c_literal, comment_block, comment_text
from patterngen.simulate import simulate_linear

COMPILES = settings(max_examples=20, deadline=None, suppress_health_check=list(HealthCheck))
LOOPS = settings(max_examples=6, deadline=None, suppress_health_check=list(HealthCheck))
#: The C step against the Python recursion: the same operations up to summation order.
RTOL = 1e-12


def sampled_design(seed, n, nu, ny, kind, T):
    """A verified discrete Theorem 2 design of pg.c2d(random plant) with (X, U) from (9)."""
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, kind)
    plant_d, pattern_d = pg.c2d(random_plant(rng, n, nu, ny), pg.TargetPattern(Lam), T)
    sol = pg.solve_regulator(plant_d, pattern_d)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.errors.ConditioningWarning)
        try:
            return pg.design(plant_d, pattern_d, X=X, U=U)
        except (pg.PatterngenError, pg.errors.ConditioningWarning):
            assume(False)  # a refused or fragile design has nothing to export


designs = st.tuples(
    st.integers(0, 2**31 - 1),
    st.integers(2, 5),
    st.integers(1, 2),
    st.integers(1, 3),
    st.sampled_from(PATTERN_KINDS),
    st.floats(0.02, 0.5),
)


def relative(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))


@pytest.fixture
def oscillator():
    """A sampled double integrator with a 1 rad/s oscillation and a constant (r = 3)."""
    from patterngen.examples import double_integrator

    plant, _, _, _ = double_integrator()
    pattern = pg.combine(pg.oscillation(1.0, [1.0], [0.0]), pg.constant([0.5]))
    return pg.design(*pg.c2d(plant, pattern, 0.1))


# (a) ----------------------------------------------------------------------------------


@needs_cc
@COMPILES
@given(designs, st.booleans())
def test_random_designs_compile_and_reproduce_the_recursion(problem, direct):
    seed, ny = problem[0], problem[3]
    res = sampled_design(*problem)
    K = res.controller
    D = K.D if direct else np.zeros_like(K.D)
    exported = res if direct else control.ss(K.A, K.B, K.C, D, dt=K.dt)
    with tempfile.TemporaryDirectory() as tmp:
        out = pg.export_c(exported, Path(tmp) / "ctl.c")
        src = out.source.read_text()
        assert ("static const double ctl_D" in src) == bool(np.any(D))
        Y = np.random.default_rng(seed + 1).standard_normal((60, ny))
        u_c = run_driver(compile_driver(Path(tmp), "ctl"), Y)
    u_py, X = recursion(K.A, K.B, K.C, D, Y, states=True)
    assert u_c.shape == u_py.shape
    # 1e-12 relative to max|u| (the contract), or, where rounding theory allows more
    # for this controller, its first-order bound (measured: ~1e-15, tests/cbuild.py)
    bound = recursion_bound(K.A, K.B, K.C, D, X, Y)
    scale = float(np.max(np.abs(u_py)))
    assert np.all(np.abs(u_c - u_py) <= np.maximum(RTOL * scale, bound))


@needs_cc
def test_exact_zero_blocks_are_left_out_and_change_nothing(tmp_path):
    """B = 0 and D = 0 leave y unused ((void)y): still warning-free, and u = C A^k x ... = 0."""
    A = np.array([[0.5, 0.0], [1.0, 0.25]])
    sys_ = control.ss(A, np.zeros((2, 1)), [[1.0, -1.0]], [[0.0]], dt=0.1)
    out = pg.export_c(sys_, tmp_path / "zero.c")
    src = out.source.read_text()
    assert "(void)y;" in src and "zero_B" not in src and "zero_D" not in src
    assert out.flops == (2 * 2 + 1 * 2, 2 * 2 + 1 * 2)
    u = run_driver(compile_driver(tmp_path, "zero"), np.ones((5, 1)))
    assert np.array_equal(u, np.zeros((5, 1)))


@needs_cc
def test_names_that_would_break_a_comment_still_compile(tmp_path, oscillator):
    names = {"y": ["position */ int x; /* ??/"], "u": ["force θ\n\\"]}
    out = pg.export_c(oscillator, tmp_path / "odd.c", names=names)
    head = out.header.read_text()
    assert head.isascii() and "force \\u03b8" in head
    u = run_driver(compile_driver(tmp_path, "odd"), np.ones((3, 1)))
    assert u.shape == (3, 1)


# (b) ----------------------------------------------------------------------------------


@needs_cc
@LOOPS
@given(designs)
def test_the_c_step_in_closed_loop_equals_the_python_simulation(problem):
    res = sampled_design(*problem)
    plant, K = res.plant, res.controller
    w0 = np.ones(plant.n_w) / math.sqrt(plant.n_w)
    steps = 300
    with tempfile.TemporaryDirectory() as tmp:
        out = pg.export_c(res, Path(tmp) / "loop.c")
        step = CStep(build_shared(Path(tmp), "loop"), "loop", **out.sizes)
        _, u_c = closed_loop(plant, step.step, steps, w0)
    sim = simulate_linear(plant, K, np.arange(steps) * plant.dt, impulses=[(0.0, w0)])
    # the two loops round differently; their difference is bounded by rounding theory
    # (first order, tests/cbuild.py: typically 1e-3 of the bound, 1e-16..1e-9 relative)
    assert np.all(np.abs(u_c - sim.u) <= loop_bound(plant, K, sim.x, sim.x_K, w0))


SANITIZED_LOOP = """
import sys, numpy as np
sys.path.insert(0, {tests!r})
from cbuild import CStep, closed_loop
import patterngen as pg
from patterngen.examples import double_integrator
plant, _, _, _ = double_integrator()
pattern = pg.combine(pg.oscillation(1.0, [1.0], [0.0]), pg.constant([0.5]))
res = pg.design(*pg.c2d(plant, pattern, 0.1))
step = CStep({lib!r}, "san", 5, 1, 1)
x, u = closed_loop(res.plant, step.step, 400, [1.0, 0.0])
np.save({out!r}, u)
"""


@needs_cc
def test_the_sanitized_shared_library_in_closed_loop(tmp_path, oscillator):
    preload = sanitizer_preload()
    if preload is None:
        pytest.skip("the compiler's libasan.so/libubsan.so runtimes were not found")
    pg.export_c(oscillator, tmp_path / "san.c")
    lib = build_shared(tmp_path, "san", sanitize=True)
    script = SANITIZED_LOOP.format(
        tests=str(Path(__file__).parent), lib=str(lib), out=str(tmp_path / "u.npy")
    )
    env = {"LD_PRELOAD": preload, "ASAN_OPTIONS": "detect_leaks=0",
           "UBSAN_OPTIONS": "halt_on_error=1", "PATH": "/usr/bin:/bin"}  # fmt: skip
    proc = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                          text=True)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "runtime error" not in proc.stderr and "AddressSanitizer" not in proc.stderr
    K = oscillator.controller
    sim = simulate_linear(oscillator.plant, K, np.arange(400) * 0.1, impulses=[(0.0, [1.0, 0.0])])
    err = np.abs(np.load(tmp_path / "u.npy") - sim.u)
    bound = loop_bound(oscillator.plant, K, sim.x, sim.x_K, [1.0, 0.0])
    assert np.all(err <= bound)
    # the test can fail: a 1e-9 relative change of one entry of D is far outside the bound
    wrong = control.ss(K.A, K.B, K.C, K.D * (1 + 1e-9), dt=K.dt)
    sim_w = simulate_linear(oscillator.plant, wrong, np.arange(400) * 0.1,
                            impulses=[(0.0, [1.0, 0.0])])  # fmt: skip
    assert np.any(np.abs(sim_w.u - sim.u) > 10 * bound)


# (c) ----------------------------------------------------------------------------------


@needs_cc
@LOOPS
@given(designs)
def test_float_export_is_within_its_stated_error(problem):
    res = sampled_design(*problem)
    plant = res.plant
    with tempfile.TemporaryDirectory() as tmp:
        try:
            out = pg.export_c(res, Path(tmp) / "flt.c", c_type="float")
        except ExportError as e:  # refused only for a loop that float would destabilize
            assert "unstable" in str(e)
            return
        err = out.float_error
        head = out.header.read_text()
        assert f"{err.relative:.2e}" in head and f"over {err.steps} samples" in flat(head)
        assert "float x[FLT_NX]" in head and "f," in out.source.read_text()
        compile_driver(Path(tmp), "flt", "float")  # warning-free with the sanitizers too
        step = CStep(build_shared(Path(tmp), "flt"), "flt", **out.sizes, c_type="float")
        w0 = np.ones(plant.n_w) / math.sqrt(plant.n_w)
        _, u_c = closed_loop(plant, step.step, err.steps, w0)
    sim = simulate_linear(plant, res.controller, np.arange(err.steps) * plant.dt,
                          impulses=[(0.0, w0)])  # fmt: skip
    # The same float process as the stated (numpy float32) measurement with other rounding
    # (summation order): its error is of the stated size, not 10 times it.
    tol = 10 * err.relative + 10 * float(np.finfo(np.float32).eps)
    assert relative(u_c, sim.u) <= tol


# (d) ----------------------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_double_literals_round_trip(v):
    text = c_literal(v)
    assert re.fullmatch(r"-?\d+(\.\d*)?(e[-+]\d+)?|-?\d+\.\d*e[-+]\d+|-?\d(\.\d+)?e[-+]\d+", text)
    assert float(text) == v and math.copysign(1.0, float(text)) == math.copysign(1.0, v)


@settings(max_examples=300, deadline=None)
@given(st.floats(-3.4e38, 3.4e38))
def test_float_literals_round_trip(v):
    text = c_literal(v, "float")
    assert text.endswith("f") and any(c in text for c in ".e")
    assert np.float32(float(text[:-1])) == np.float32(v)


def test_comments_cannot_be_closed_by_text():
    block = comment_block(["a */ b", "/* c", "??/", "é"])
    assert block.count("*/") == 1 and block.count("/*") == 1 and "??" not in block
    assert block.isascii() and comment_text("ok") == "ok"


@pytest.mark.parametrize("name", ["1ctl", "my-ctl", "_ctl", "int", "static", "", "ctlé", "a b"])
def test_a_bad_name_is_refused_in_one_line(tmp_path, oscillator, name):
    with pytest.raises(ExportError) as e:
        pg.export_c(oscillator, tmp_path / "k.c", name=name)
    assert "\n" not in str(e.value) and repr(name) in str(e.value)
    assert list(tmp_path.iterdir()) == []


def test_a_continuous_design_is_refused_and_says_give_dt(tmp_path):
    from patterngen.examples import double_integrator

    res = pg.design(*double_integrator())
    with pytest.raises(ExportError, match="give the sampling period 'dt'") as e:
        pg.export_c(res, tmp_path / "k.c")
    assert "\n" not in str(e.value) and list(tmp_path.iterdir()) == []
    with pytest.raises(ExportError, match="continuous StateSpace"):
        pg.export_c(res.controller, tmp_path / "k.c")


def test_other_unsupported_inputs_are_refused(tmp_path, oscillator):
    lmi = dataclasses.replace(oscillator, method="lmi")
    cases = [
        (lmi, {}, "only the discrete Theorem 2"),
        (oscillator, {"c_type": "long double"}, "c_type"),
        (oscillator, {"generator": "rate"}, "generator"),
        (oscillator, {"amplitude": 1.0}, "generator='hopf'"),
        (oscillator, {"generator": "hopf", "mu": 1.0}, "needs both"),
        (oscillator, {"names": {"y": ["a", "b"]}}, "has 2 names"),
        (oscillator, {"names": {"z": ["a"]}}, "mapping"),
        (oscillator, {"names": {"u": "force"}}, "list of strings"),
        (oscillator, {"names": {"u": 3}}, "list of strings"),
        (control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]], dt=True), {}, "dt = True"),
        (control.ss([[1.0]], [[1e39]], [[1.0]], [[0.0]], dt=0.1), {"c_type": "float"},
         "overflows float"),
        ("not a design", {}, "DesignResult"),
    ]  # fmt: skip
    for obj, kw, match in cases:
        with pytest.raises(ExportError, match=re.escape(match)) as e:
            pg.export_c(obj, tmp_path / "k.c", **kw)
        assert "\n" not in str(e.value)
    with pytest.raises(ExportError, match=r"end in \.c"):
        pg.export_c(oscillator, tmp_path / "k.h")
    assert list(tmp_path.iterdir()) == []


def test_the_header_says_what_the_code_is(tmp_path, oscillator):
    res = oscillator
    out = pg.export_c(res, tmp_path / "osc.c", names={"y": ["cart position [m]"]})
    head = out.header.read_text()
    text_of = flat(head)
    for text in (
        f"patterngen {pg.__version__}",
        "(48d)",
        "doi:10.1109/TAC.2023.3326866",
        f"n = {res.plant.n} states, n_u = 1 inputs, n_y = 1 measurements",
        f"n_w = {res.plant.n_w} disturbances",
        "r = 3, eigenvalues of Lam: 0.995004165 +/- 0.0998334166i, 1",
        "dt       0.1 s",
        f"gamma* = {res.cost:.12g}",
        f"accuracy {res.accuracy:.1e}",
        "y[0]  <- cart position [m]",
        "u[0]  -> u[0]",
        "x[0] .. x[1]  xhat",
        "x[2] .. x[4]  xi",
        "x_k -> X xi_k,  u_k -> U xi_k,  p_k -> Pi xi_k,  xi_{k+1} = Lam xi_k",
        "oscillation, 0.1 rad/sample = 1 rad/s (0.159155 Hz)",
        "lambda = 1: constant",
        "#define OSC_NX 5 /* controller order */",
        "#define OSC_DT 0.1 /* sampling period [s] */",
        "typedef struct {\n    double x[OSC_NX];\n} osc_state;",
        "void osc_init(osc_state *s); /* x = 0 */",
        "void osc_step(osc_state *s, const double y[OSC_NY], double u[OSC_NU]);",
        f"Constant time per step: {out.flops[0]} multiplications",
    ):
        assert text in head or " ".join(text.split()) in text_of, text
    src = out.source.read_text()
    assert "malloc" not in src and "#include <" not in src and "#include <" not in head
    assert len(re.findall(r"^static const double osc_[ABCD]\[", src, flags=re.M)) == 4
    assert not re.search(r"^(?!static const)\w[^(]*=", src, flags=re.M)  # no mutable global
    assert out.flops == (5 * 6 + 1 * 6, 5 * 6 + 1 * 6 + 5 + 1)


def test_the_files_are_written_atomically_and_only_those(tmp_path, oscillator):
    (tmp_path / "other.txt").write_text("keep")
    out = pg.export_c(oscillator, tmp_path / "ctl.c")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ctl.c", "ctl.h", "other.txt"]
    assert out.header == tmp_path / "ctl.h" and out.name == "ctl"
    out2 = pg.export_c(oscillator, tmp_path / "ctl.c", name="pend")
    assert '#include "ctl.h"' in out2.source.read_text() and "pend_step" in out2.header.read_text()
    with pytest.raises(OSError, match="cannot write the C files"):
        pg.export_c(oscillator, tmp_path / "missing" / "ctl.c")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ctl.c", "ctl.h", "other.txt"]


def test_a_large_float_error_warns(tmp_path, oscillator, monkeypatch):
    import patterngen.io.ccode as ccode

    monkeypatch.setattr(ccode, "FLOAT_WARN", 0.0)  # the oscillator loses ~1e-6: warn at any
    with pytest.warns(pg.errors.ConditioningWarning, match="single precision u differs"):
        out = pg.export_c(oscillator, tmp_path / "w.c", c_type="float")
    assert out.float_error.relative > 0
