"""The command line's design routes: --method lmi | state-feedback and --baseline."""

from __future__ import annotations

import json

import numpy as np
import pytest

import patterngen as pg
from patterngen.cli import main
from patterngen.design.state_feedback import state_feedback_plant
from patterngen.systems import cart_pendulum as cp

#: The JSON contract of the Riccati route (tests/test_cli.py), which every route keeps.
KEYS = {"cost", "X", "U", "Y", "V", "K", "F", "W", "controller", "closed_loop_poles", "residuals"}


def cart_spec(name="vi", **changes):
    plant = cp.linear_plant()
    X, U = cp.regulator_solution(name)
    spec = {k: getattr(plant, k).tolist() for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    spec.update(Lam=cp.pattern().Lam.tolist(), X=X.tolist(), U=U.tolist())
    spec.update(changes)
    return spec


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def write(tmp_path, obj, name="spec.json"):
    path = tmp_path / name
    path.write_text(json.dumps(obj))
    return str(path)


def spec_plant(spec):
    return pg.GeneralizedPlant(
        **{k: spec[k] for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    ), pg.TargetPattern(spec["Lam"])


@pytest.mark.lmi
def test_design_method_lmi_json(tmp_path, capsys):
    pytest.importorskip("cvxpy")
    spec = cart_spec("vi")
    code, out, err = run(capsys, "design", write(tmp_path, spec), "--method", "lmi", "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert KEYS <= set(data) and data["method"] == "lmi"
    assert {"lmi_gap", "lmi_objective"} <= set(data)  # details merged at the top level
    assert data["lmi_gap"] <= 1e-6 and data["F"] is None
    ref = pg.design(cp.linear_plant(), cp.pattern(), *cp.regulator_solution("vi"))
    assert data["cost"] == pytest.approx(ref.cost, rel=5e-7)  # see test_lmi's Table I test
    # the printed controller is admissible with the printed cost
    ctrl = {k: data["controller"][k] for k in "ABCD"}
    plant, pattern = spec_plant(spec)
    assert pg.transient_cost(plant, pattern, ctrl).cost == pytest.approx(data["cost"], rel=1e-8)
    assert data["controller"]["states"][:1] == ["q[0]"]


@pytest.mark.lmi
def test_lmi_route_takes_a_plant_without_assumption_3(tmp_path, capsys):
    pytest.importorskip("cvxpy")
    spec = cart_spec("v", D1=[[0.3], [0.0], [0.0], [0.0], [2.0]])  # D1ᵀC1 ≠ 0, D1ᵀD1 ≠ 1
    path = write(tmp_path, spec)
    code, out, _ = run(capsys, "design", path, "--json")  # auto: a regular plant, Theorem 2
    assert code == 0
    riccati = json.loads(out)
    assert riccati["method"] == "riccati"
    code, out, _ = run(capsys, "design", path, "--method", "lmi", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["cost"] == pytest.approx(riccati["cost"], rel=1e-6)
    plant, pattern = spec_plant(spec)
    ctrl = {k: data["controller"][k] for k in "ABCD"}
    tc = pg.transient_cost(plant, pattern, ctrl, X=spec["X"])
    assert tc.cost == pytest.approx(data["lmi_objective"], rel=1e-5)


def test_design_method_state_feedback_json(tmp_path, capsys):
    spec = cart_spec("v")
    code, out, _ = run(
        capsys, "design", write(tmp_path, spec), "--method", "state-feedback", "--json"
    )
    assert code == 0
    data = json.loads(out)
    assert KEYS <= set(data) and data["method"] == "state-feedback"
    assert data["cost"] < data["cost_49"]
    # the controller takes x: evaluate it on the plant with y = x
    plant, pattern = spec_plant(spec)
    ctrl = {k: data["controller"][k] for k in "ABCD"}
    assert np.shape(ctrl["B"])[1] == plant.n
    tc = pg.transient_cost(state_feedback_plant(plant), pattern, ctrl)
    assert tc.cost == pytest.approx(data["cost"], rel=1e-8)


@pytest.mark.parametrize("kind", ["regulator", "separation"])
def test_design_baseline_json(tmp_path, capsys, kind):
    spec = cart_spec("vi")
    code, out, _ = run(capsys, "design", write(tmp_path, spec), "--baseline", kind, "--json")
    assert code == 0
    data = json.loads(out)
    assert KEYS <= set(data) and data["method"] == kind
    ref = pg.baseline(cp.linear_plant(), cp.pattern(), *cp.regulator_solution("vi"), kind=kind)
    assert data["cost"] == pytest.approx(ref.cost, rel=1e-12)
    opt = pg.design(cp.linear_plant(), cp.pattern(), *cp.regulator_solution("vi"))
    assert data["cost"] > opt.cost
    code, out, _ = run(capsys, "design", write(tmp_path, spec), "--baseline", kind)
    assert code == 0 and "gamma  =" in out and "gamma*" not in out  # not called optimal


@pytest.mark.parametrize("method", ["lmi", "state-feedback"])
def test_baseline_and_a_non_default_method_are_exclusive(tmp_path, capsys, method):
    path = write(tmp_path, cart_spec())
    code, out, err = run(capsys, "design", path, "--baseline", "regulator", "--method", method)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "cannot be combined" in err


def test_unknown_baseline_is_a_usage_error(tmp_path, capsys):
    code, _, err = run(capsys, "design", write(tmp_path, cart_spec()), "--baseline", "lqg")
    assert code == 2 and err.count("\n") == 1 and "--baseline" in err
