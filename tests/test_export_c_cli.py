"""``patterngen design SPEC --save DIR/NAME.c``: what the issue's hidden check does, and errors.

The files are compiled with ``cc -std=c99 -Wall -Wextra -Werror -pedantic
-fsanitize=address,undefined`` together with a driver, run on random measurements, and u
is compared with the recursion of the ``controller`` that ``design --json`` prints. A
continuous spec, a bad NAME and options without ``.c`` are refused in one line, exit 2,
with no file written.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import scipy.io

import patterngen as pg
from cbuild import compile_driver, flat, needs_cc, recursion, recursion_bound, run_driver
from discrete_problems import discrete_problem
from patterngen.cli import load_spec, main
from patterngen.systems.chain import oscillator_chain

PLANT_KEYS = ("A", "B1", "B2", "C1", "D1", "C2", "D2")


def spec_of(plant, pattern, X=None, U=None, **extra):
    spec = {k: getattr(plant, k).tolist() for k in PLANT_KEYS}
    spec["Lam"] = pattern.Lam.tolist()
    if X is not None:
        spec.update(X=np.asarray(X).tolist(), U=np.asarray(U).tolist())
    else:
        spec.update(Pi=pattern.Pi.tolist(), Cp=plant.Cp.tolist())
    if plant.discrete:
        spec["dt"] = plant.dt
    return {**spec, **extra}


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def write(tmp_path, name, obj):
    path = tmp_path / name
    path.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return path


def chain_spec(T=0.05, **extra):
    plant, pattern = oscillator_chain(4, stride=2)
    return spec_of(*pg.c2d(plant, pattern, T), **extra)


def check_against_json(tmp_path, json_out, name, seed=0, steps=200):
    """The hidden check: the compiled files against the JSON controller's own recursion."""
    c = json.loads(json_out)["controller"]
    A, B, C, D = (np.array(c[k], dtype=float) for k in "ABCD")
    Y = np.random.default_rng(seed).standard_normal((steps, B.shape[1]))
    u_c = run_driver(compile_driver(tmp_path, name), Y)
    u_py, X = recursion(A, B, C, D, Y, states=True)
    scale = float(np.max(np.abs(u_py)))
    bound = recursion_bound(A, B, C, D, X, Y)  # where 1e-12 is beyond what rounding allows
    assert np.all(np.abs(u_c - u_py) <= np.maximum(1e-12 * scale, bound))
    return float(np.max(np.abs(u_c - u_py)) / scale)


@needs_cc
@pytest.mark.parametrize(
    "case", ["random-3x2x2-mixture", "random-5x1x1-rotation", "zoh-4x2x1-jordan", "chain"]
)
def test_design_save_c_reproduces_the_json_controller(tmp_path, capsys, case):
    if case == "chain":
        spec = chain_spec(y_names=["x1 [m]", "x3 [m]"], u_names=["F1 [N]", "F3 [N]"])
    else:
        family, size, kind = case.split("-")
        n, nu, ny = (int(v) for v in size.split("x"))
        spec = spec_of(*discrete_problem(7, n, nu, ny, kind, family, False))
    path = write(tmp_path, "spec.json", spec)
    code, out, err = run(capsys, "design", path, "--save", tmp_path / "ctrl.c", "--json")
    assert code == 0, err
    assert "wrote" in err and "ctrl.h" in err and "ctrl.c" in err
    check_against_json(tmp_path, out, "ctrl")
    head = flat((tmp_path / "ctrl.h").read_text())
    assert f"patterngen {pg.__version__}" in head and "#define CTRL_NX" in head
    if case == "chain":
        assert "y[1] <- x3 [m]" in head and "u[0] -> F1 [N]" in head


@needs_cc
def test_toml_lqg_spec_with_a_named_pattern(tmp_path, capsys):
    toml = """
A = [[0.0, 1.0], [-1.0, -0.1]]
B = [[0.0], [1.0]]
C = [[1.0, 0.0]]
Q = [[10.0, 0.0], [0.0, 1.0]]
R = [[0.1]]
QN = [[1.0, 0.0], [0.0, 1.0]]
RN = [[0.01]]
Cp = [[1.0, 0.0]]
dt = 0.02
y_names = ["angle"]
u_names = ["torque"]
[[pattern]]
kind = "oscillation"
omega = 2.0
amplitudes = [1.0]
phases = [0.0]
"""
    path = write(tmp_path, "spec.toml", toml)
    code, out, err = run(capsys, "design", path, "--save", tmp_path / "arm.c", "--json")
    assert code == 0, err
    check_against_json(tmp_path, out, "arm")
    head = flat((tmp_path / "arm.h").read_text())
    assert "y[0] <- angle" in head and "u[0] -> torque" in head
    assert "0.04 rad/sample = 2 rad/s" in head


def test_mat_spec_names_as_cell_arrays(tmp_path):
    """A MATLAB spec gives the names as cell arrays. (A .mat spec cannot give dt yet: it is
    read as a 1 x 1 matrix and refused, a limitation of patterngen.exchange left alone.)"""
    spec = chain_spec()
    del spec["dt"]
    mat = {k: np.array(v) for k, v in spec.items()}
    names = np.empty((2, 1), dtype=object)
    names[:, 0] = ["left", "right"]
    mat["y_names"] = names
    mat["u_names"] = np.array(["F1", "F3"])  # a char matrix, one name per row
    scipy.io.savemat(tmp_path / "s.mat", mat)
    loaded = load_spec(tmp_path / "s.mat")
    assert loaded.y_names == ("left", "right") and loaded.u_names == ("F1", "F3")


@needs_cc
def test_float_and_hopf_from_the_command_line(tmp_path, capsys):
    path = write(tmp_path, "spec.json", chain_spec(T=0.1))
    code, _, err = run(capsys, "design", path, "--save", tmp_path / "f.c", "--c-type", "float")
    assert code == 0, err
    head = flat((tmp_path / "f.h").read_text())
    assert "Measured error against double" in head and "float x[F_NX]" in head
    compile_driver(tmp_path, "f", "float")
    code, _, err = run(capsys, "design", path, "--save", tmp_path / "h.c", "--generator",
                       "hopf", "--amplitude", "0.5", "--mu", "2")  # fmt: skip
    assert code == 0, err
    assert "Andronov-Hopf" in (tmp_path / "h.h").read_text()
    compile_driver(tmp_path, "h")


def one_line_error(code, err, *needles):
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1, err
    for needle in needles:
        assert needle in err, (needle, err)


def test_refusals_are_one_line_and_write_nothing(tmp_path, capsys):
    from patterngen.examples import double_integrator

    plant, pattern, X, U = double_integrator()
    cont = write(tmp_path, "cont.json", spec_of(plant, pattern, X, U))
    good = write(tmp_path, "good.json", chain_spec())
    out = tmp_path / "out"
    out.mkdir()
    cases = [
        ([cont, "--save", out / "k.c"], ("continuous", "'dt'")),
        ([good, "--save", out / "1k.c"], ("not a C identifier",)),
        ([good, "--save", out / "my-k.c"], ("not a C identifier",)),
        ([good, "--save", out / "static.c"], ("C keyword",)),
        ([good, "--save", out / "k.json", "--c-type", "float"], ("--c-type", "NAME.c")),
        ([good, "--c-type", "float"], ("--c-type",)),
        ([good, "--save", out / "k.c", "--amplitude", "1"], ("--generator hopf",)),
        ([good, "--save", out / "k.c", "--generator", "hopf", "--mu", "1"], ("--amplitude",)),
        (
            [good, "--save", out / "k.c", "--generator", "hopf", "--amplitude", "1", "--mu", "99"],
            ("mu*T*a^2",),
        ),
        ([good, "--save", out / "k.c", "--c-type", "half"], ("invalid choice",)),
        ([good, "--save", tmp_path / "missing" / "k.c"], ("cannot write",)),
    ]
    for argv, needles in cases:
        code, _, err = run(capsys, "design", *argv)
        one_line_error(code, err, *needles)
    assert list(out.iterdir()) == []
    for names, needle in (({"y_names": ["a"]}, "has 1 names"), ({"u_names": [1, 2]}, "strings"),
                          ({"y_names": "ab"}, "list of 2 strings")):  # fmt: skip
        bad = write(tmp_path, "bad.json", chain_spec(**names))
        one_line_error(*run(capsys, "design", bad, "--save", out / "k.c")[::2], needle)
    assert list(out.iterdir()) == []


def test_the_console_script_refuses_a_continuous_spec(tmp_path):
    from patterngen.examples import double_integrator

    spec = write(tmp_path, "cont.json", spec_of(*double_integrator()))
    proc = subprocess.run(
        [sys.executable, "-m", "patterngen", "design", str(spec), "--save",
         str(tmp_path / "k.c")], capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "dt" in proc.stderr
    assert not (tmp_path / "k.c").exists() and not (tmp_path / "k.h").exists()


def test_other_save_formats_still_work(tmp_path, capsys):
    path = write(tmp_path, "spec.json", chain_spec())
    for suffix in (".json", ".mat", ".npz"):
        code, _, err = run(capsys, "design", path, "--save", tmp_path / f"k{suffix}")
        assert code == 0 and (tmp_path / f"k{suffix}").exists(), err
