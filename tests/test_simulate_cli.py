"""``patterngen simulate``: response.csv against simulate_linear, the PNG, one-line errors."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import patterngen as pg
from patterngen.simulate import simulate_linear
from patterngen.systems import cart_pendulum as cp
from test_cli import cart_spec, run, write

pytestmark = pytest.mark.fixed_input  # draws nothing: make test-perturbed skips it

PNG = b"\x89PNG\r\n\x1a\n"


def test_simulate_writes_the_exact_response_and_a_plot(tmp_path, capsys):
    spec = write(tmp_path, "spec.json", cart_spec())
    assert run(capsys, "design", spec, "--save", str(tmp_path / "K.npz"))[0] == 0
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "mine.txt").write_text("mine")
    code, out, err = run(
        capsys, "simulate", spec, "--controller", str(tmp_path / "K.npz"),
        "--impulse", "0:0.006,0", "--impulse", "7.5:0,0.1", "--t-end", "15", "--dt", "0.01",
        "--out", str(tmp_path / "out"),
    )  # fmt: skip
    assert code == 0, err
    assert "steady state (11) from t = 7.5" in out and "response.png" in out
    rows = list(csv.reader((tmp_path / "out" / "response.csv").read_text().splitlines()))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    plant = cp.linear_plant()
    n, r = plant.n, cp.pattern().r
    assert header == (
        ["t"] + [f"x[{i}]" for i in range(n)] + [f"xhat[{i}]" for i in range(n)]
        + [f"xi[{j}]" for j in range(r)] + ["u[0]", "y[0]"]
        + [f"z[{i}]" for i in range(plant.n_z)]
    )  # fmt: skip
    assert data.shape == (1501, len(header))
    X, U = cp.regulator_solution("vi")
    res = pg.design(plant, cp.pattern(), X=X, U=U)
    t = np.linspace(0, 15, 1501)
    ref = simulate_linear(plant, res.controller, t, impulses=[(0.0, [0.006, 0]), (7.5, [0, 0.1])])
    np.testing.assert_allclose(data[:, 0], t, rtol=1e-11)
    np.testing.assert_allclose(data[:, 1 : 1 + n], ref.x, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(data[:, header.index("u[0]")], ref.u[:, 0], rtol=1e-10, atol=1e-12)
    assert (tmp_path / "out" / "response.png").read_bytes().startswith(PNG)
    assert (tmp_path / "out" / "mine.txt").read_text() == "mine"
    assert not list((tmp_path / "out").glob(".*.tmp"))


def test_simulate_without_controller_designs_and_without_admissibility_still_runs(tmp_path, capsys):
    spec = write(tmp_path, "spec.json", cart_spec())
    code, _, err = run(
        capsys, "simulate", spec, "--impulse", "0:0.006,0", "--t-end", "2", "--out",
        str(tmp_path / "a"),
    )  # fmt: skip
    assert code == 0 and "no --controller" in err
    stab = {"A": [[-1.0]], "B": [[0.0]], "C": [[0.0]], "D": [[0.0]]}  # u = 0: not admissible
    ctrl = write(tmp_path, "K0.json", stab)
    code, out, err = run(
        capsys, "simulate", spec, "--controller", ctrl, "--impulse", "0:0.006,0",
        "--t-end", "2", "--out", str(tmp_path / "b"),
    )  # fmt: skip
    assert code == 0, err
    assert "no steady state (11) drawn" in err and "steady state (11) from" not in out
    assert (tmp_path / "b" / "response.csv").exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--impulse", "0:1"], "w_o has 1 entries, the plant's input w has n_w = 2"),
        (["--impulse", "0,1,0"], "expected T:W1,...,W2"),
        (["--impulse", "a:1,0"], "expected T:W1,...,W2 of numbers"),
        (["--impulse", "0:nan,0"], "should be finite"),
        (["--impulse", "20:1,0"], "lies outside [0, 10]"),
        (["--impulse", "0:1,0", "--dt", "0"], "--dt should be > 0"),
        (["--impulse", "0:1,0", "--dt", "1e-7"], "at most 1000000"),
        (["--impulse", "0:1,0", "--controller", "{tmp}/K.txt"], "cannot read controller"),
    ],
)
def test_simulate_errors_are_one_line(tmp_path, capsys, extra, message):
    spec = write(tmp_path, "spec.json", cart_spec())
    extra = [a.format(tmp=tmp_path) for a in extra]
    code, out, err = run(
        capsys, "simulate", spec, "--t-end", "10", "--out", str(tmp_path / "o"), *extra
    )
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "o" / "response.csv").exists()


def test_simulate_t_end_must_be_positive(tmp_path, capsys):
    spec = write(tmp_path, "spec.json", cart_spec())
    code, _, err = run(
        capsys, "simulate", spec, "--impulse", "0:1,0", "--t-end", "-1", "--out", str(tmp_path)
    )
    assert code == 2 and "--t-end should be a finite time > 0" in err
