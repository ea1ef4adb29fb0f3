"""`patterngen design SPEC --json` with ``dt`` in the spec: the discrete Theorem 2 end to end."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import patterngen as pg
from discrete_problems import discrete_problem
from patterngen.cli import main
from patterngen.reproduce import sampled_data as sd
from references_discrete import sb10ed_cost

PLANT_KEYS = ("A", "B1", "B2", "C1", "D1", "C2", "D2")


def spec_of(plant, pattern, X, U):
    spec = {k: getattr(plant, k).tolist() for k in PLANT_KEYS}
    spec.update(Lam=pattern.Lam.tolist(), X=np.asarray(X).tolist(), U=np.asarray(U).tolist())
    spec["dt"] = plant.dt
    return spec


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def write(tmp_path, name, obj):
    path = tmp_path / name
    path.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return str(path)


@pytest.mark.parametrize("family", ["random", "zoh"])
def test_design_json_at_zero_pattern_is_sb10ed(tmp_path, capsys, family):
    plant, pattern, X, U = discrete_problem(8, 4, 2, 2, "rotation", family, False, True)
    code, out, err = run(capsys, "design", write(tmp_path, "s.json", spec_of(plant, pattern, X, U)),
                         "--json")  # fmt: skip
    assert code == 0, err
    res = json.loads(out)
    assert res["method"] == "riccati" and res["dt"] == plant.dt
    ref, K = sb10ed_cost(plant)
    assert abs(res["cost"] - ref) <= 1e-8 * ref
    n = plant.n
    assert np.allclose(np.array(res["controller"]["D"]), K[3], rtol=1e-8, atol=1e-10)
    assert res["controller"]["states"][:n] == [f"xhat[{i}]" for i in range(n)]


def test_design_json_pattern_case_is_verified_and_costed_by_the_cost_command(tmp_path, capsys):
    plant, pattern, X, U = discrete_problem(9, 3, 1, 2, "mixture", "random", False)
    spec = write(tmp_path, "s.json", spec_of(plant, pattern, X, U))
    code, out, err = run(capsys, "design", spec, "--json", "--verify", "full")
    assert code == 0, err
    res = json.loads(out)
    assert abs(res["cost_independent"] - res["cost"]) <= 1e-8 * res["cost"]
    api = pg.design(plant, pattern, X=X, U=U)
    assert res["cost"] == pytest.approx(api.cost, rel=1e-12)
    ctrl = write(tmp_path, "k.json", {k: res["controller"][k] for k in "ABCD"})
    code, out, err = run(capsys, "cost", spec, "--controller", ctrl, "--json")
    assert code == 0, err
    cost = json.loads(out)
    assert cost["admissible"] and cost["cost"] == pytest.approx(res["cost"], rel=1e-9)


def test_toml_lqg_spec_with_dt_and_pi(tmp_path, capsys):
    """The sampled cart–pendulum's θ pattern from Π: (X, U) solved in discrete time."""
    plant_d, pattern_d, _, _ = sd.sampled_problem("iv", 0.05)
    A = plant_d.A.tolist()
    toml = f"""
A = {A}
B = {plant_d.B2.tolist()}
C = {plant_d.C2.tolist()}
Q = {(plant_d.C1.T @ plant_d.C1).tolist()}
R = [[1.0]]
G = {plant_d.B1[:, :1].tolist()}
QN = [[1.0]]
RN = {(plant_d.D2 @ plant_d.D2.T).tolist()}
Lam = {pattern_d.Lam[:2, :2].tolist()}
Cp = [[1.0, 0.0, 0.0, 0.0]]
Pi = [[1.0, 0.0]]
dt = 0.05
"""
    code, out, err = run(capsys, "design", write(tmp_path, "s.toml", toml), "--json")
    assert code == 0, err
    res = json.loads(out)
    assert res["dt"] == 0.05 and res["residuals"]["regulator"] <= 1e-10
    assert np.allclose(np.array(res["X"])[0], [1.0, 0.0])  # Π = Cp X


def test_discrete_errors_are_one_line_with_exit_2(tmp_path, capsys):
    plant, pattern, X, U = discrete_problem(10, 3, 1, 1, "constant", "random", False)
    good = spec_of(plant, pattern, X, U)
    for extra, message in (
        (["--method", "lmi"], "not available in discrete time"),
        (["--method", "state-feedback"], "not available in discrete time"),
        (["--baseline", "regulator"], "not available in discrete time"),
    ):
        code, _, err = run(capsys, "design", write(tmp_path, "s.json", good), *extra)
        assert code == 2 and message in err and err.count("\n") == 1, err
    for dt, message in ((-0.1, "sampling period"), ("fast", "sampling period")):
        code, _, err = run(capsys, "design", write(tmp_path, "b.json", {**good, "dt": dt}))
        assert code == 2 and message in err and err.count("\n") == 1, err
    inside = {**good, "Lam": [[0.5]]}
    code, _, err = run(capsys, "design", write(tmp_path, "c.json", inside))
    assert code == 2 and "inside the unit circle" in err


def test_console_script_runs(tmp_path):
    plant, pattern, X, U = discrete_problem(10, 3, 1, 1, "constant", "random", False)
    spec = write(tmp_path, "s.json", spec_of(plant, pattern, X, U))
    proc = subprocess.run(
        [sys.executable, "-m", "patterngen", "design", spec], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert "discrete time dt = 0.1" in proc.stdout
