"""Robust designs (issue 19): directions, spec and CLI, Problem 1, regular plants."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import random_lam, random_plant, random_regular_plant, riccati_conditioned
from patterngen.cli import main
from patterngen.design.theorem2.pipeline import prepare
from patterngen.design.theorem2.robust import uncertainty_directions, validate_directions
from patterngen.design.theorem2.robust.problem1 import gamma_star_robust
from patterngen.design.theorem2.robust.solve import robust_problem
from patterngen.examples import double_integrator
from test_robust import (
    design_pair,
    independent_optimum,
    measured_drift,
    problem,
    random_directions,
)

SETTINGS = settings(
    settings.get_profile(settings._current_profile),
    max_examples=8,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


# ----------------------------------------------------------------- directions
def spring_mass(p):
    m, k = p["m"], p["k"]
    return {
        "A": np.array([[0.0, 1.0], [-k / m, -0.1 / m]]),
        "B2": np.array([[0.0], [1.0 / m]]),
        "C2": np.array([[1.0, 0.0]]),
    }


def test_uncertainty_directions_exact_derivatives():
    """Complex step, central differences (also forced for a GeneralizedPlant model) and
    the analytic derivative agree."""
    m, k = 2.0, 3.0
    exact_m = {"A": [[0, 0], [k / m**2, 0.1 / m**2]], "B2": [[0], [-1 / m**2]], "C2": [[0, 0]]}
    cs, ck = uncertainty_directions(spring_mass, {"m": m, "k": k})
    (ce,) = uncertainty_directions(spring_mass, {"m": m, "k": k}, names=["m"], method="central")
    assert (cs.name, cs.method, ck.name, ce.method) == ("m", "complex-step", "k", "central")
    for key in ("A", "B2", "C2"):
        np.testing.assert_allclose(cs[key], exact_m[key], rtol=0, atol=1e-15)
        np.testing.assert_allclose(ce[key], exact_m[key], rtol=0, atol=1e-9)
    np.testing.assert_allclose(ck["A"], [[0, 0], [-1 / m, 0]], atol=1e-15)

    def plant_of(theta):  # returns a (real) GeneralizedPlant: central differences
        M = spring_mass({"m": theta[0], "k": theta[1]})
        return pg.GeneralizedPlant(
            A=M["A"], B1=np.eye(2)[:, :1], B2=M["B2"], C1=np.eye(2), D1=np.ones((2, 1)),
            C2=M["C2"], D2=[[1.0]],
        )  # fmt: skip

    dm, _ = uncertainty_directions(plant_of, [m, k], names=["mass", "stiffness"])
    assert (dm.name, dm.method) == ("mass", "central")
    np.testing.assert_allclose(dm["B2"], exact_m["B2"], atol=1e-9)
    (dscalar,) = uncertainty_directions(lambda mm: spring_mass({"m": mm, "k": k}), m)
    assert dscalar.name == "theta" and dscalar.method == "complex-step"


def test_uncertainty_directions_refuse_a_parameter_outside_A_B2_C2():
    def model(p):
        out = spring_mass(p)
        out["B1"] = np.array([[p["noise"]], [0.0]])  # a parameter that only enters B1
        return out

    with pytest.raises(pg.RobustnessError, match="'noise' does not enter A, B2 or C2"):
        uncertainty_directions(model, {"m": 1.0, "k": 1.0, "noise": 0.1})
    with pytest.raises(pg.RobustnessError, match="names"):
        uncertainty_directions(spring_mass, [1.0, 2.0], names=["m"])


@pytest.mark.parametrize(
    "entry, error, text",
    [
        ({"B1": [[1.0]]}, pg.RobustnessError, r"unknown key\(s\) \['B1'\]"),
        ({"B2": [[1.0, 0.0]]}, pg.DimensionError,
         r"\['B2'\] has shape \(1, 2\), the plant's B2 is \(2, 1\)"),
        ({"A": [[np.nan, 0.0], [0.0, 0.0]]}, pg.NonFiniteError, "non-finite"),
        ({"A": np.zeros((2, 2))}, pg.RobustnessError, "is zero in A, B2 and C2"),
        ("A", pg.RobustnessError, "should be a mapping"),
    ],
)  # fmt: skip
def test_validate_directions_one_line_errors(entry, error, text):
    plant = double_integrator()[0]
    with pytest.raises(error, match=text) as e:
        validate_directions(plant, [entry])
    assert "\n" not in str(e.value)
    with pytest.raises(pg.RobustnessError, match="list of directions"):
        validate_directions(plant, {"A": np.eye(2)})


# ---------------------------------------------------------------- spec and CLI
def spec_and_dirs(tmp_path, fmt):
    rng, plant, pattern, X, U = problem(8, "oscillation", 4, 2, 2)
    dirs = random_directions(rng, plant, 1)
    keys = ("A", "B1", "B2", "C1", "D1", "C2", "D2")
    spec = {k: getattr(plant, k).tolist() for k in keys}
    spec.update(Lam=pattern.Lam.tolist(), X=X.tolist(), U=U.tolist())
    spec["robust_to"] = [{k: v.tolist() for k, v in d.items()} | {"name": "delta"} for d in dirs]
    path = tmp_path / f"spec.{fmt}"
    if fmt == "json":
        path.write_text(json.dumps(spec))
    else:
        path.write_text(_toml(spec))
    return path, spec, (plant, pattern, X, U, dirs)


def _toml(spec):
    def mat(M):
        return (
            "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in M) + "]"
        )

    lines = [f"{k} = {mat(v)}" for k, v in spec.items() if k != "robust_to"]
    for d in spec["robust_to"]:
        lines.append("[[robust_to]]")
        lines += [f'name = "{d["name"]}"'] + [f"{k} = {mat(d[k])}" for k in ("A", "B2", "C2")]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("fmt", ["json", "toml"])
def test_spec_key_through_the_cli(tmp_path, capsys, fmt):
    path, _, (plant, pattern, X, U, dirs) = spec_and_dirs(tmp_path, fmt)
    assert main(["design", str(path), "--json"]) == 0
    out, _ = capsys.readouterr()
    data = json.loads(out)
    ref = pg.design(plant, pattern, X=X, U=U, robust_to=dirs)
    assert data["cost"] == pytest.approx(ref.cost, rel=1e-9)
    rob = data["robustness"]
    assert rob["constraints"] == 2 and rob["free_parameters"] == 4
    assert rob["robust"][0]["name"] == "delta" and rob["robust"][0]["drift"] < 1e-9
    assert rob["cost_nominal"] == pytest.approx(pg.design(plant, pattern, X=X, U=U).cost, rel=1e-9)
    assert main(["design", str(path)]) == 0  # the summary shows it
    out = capsys.readouterr().out
    assert "1 direction(s): 2 independent constraints" in out and "robust cost" in out


@pytest.mark.parametrize(
    "bad, text",
    [
        ({"A": [[1.0]]}, "has shape (1, 1), the plant's A is (4, 4)"),
        ({"C2": [[0.0] * 4] * 2}, "is zero in A, B2 and C2"),
        ({"D1": [[1.0]]}, "unknown key(s) ['D1']"),
        ("oops", "should be a mapping"),
    ],
)
def test_bad_directions_in_a_spec_exit_2_with_one_line(tmp_path, capsys, bad, text):
    path, spec, _ = spec_and_dirs(tmp_path, "json")
    spec["robust_to"] = [bad]
    path.write_text(json.dumps(spec).replace("NaN", "NaN"))
    assert main(["design", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("error: ") and text in err


def test_spec_robust_weight_and_nan(tmp_path, capsys):
    path, spec, (plant, pattern, X, U, dirs) = spec_and_dirs(tmp_path, "json")
    spec["robust_weight"] = 2.5
    path.write_text(json.dumps(spec))
    assert main(["design", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr()[0])
    assert data["robustness"]["weight"] == 2.5
    ref = pg.design(plant, pattern, X=X, U=U, robust_to=dirs, robust_weight=2.5)
    assert data["cost"] == pytest.approx(ref.cost, rel=1e-9)
    for weight in (-1.0, "big"):
        spec["robust_weight"] = weight
        path.write_text(json.dumps(spec))
        assert main(["design", str(path)]) == 2
        assert "robust_weight should be a number" in capsys.readouterr()[1]
    spec.pop("robust_weight")
    spec["robust_to"][0]["A"][0][0] = float("nan")
    path.write_text(json.dumps(spec))
    assert main(["design", str(path)]) == 2
    assert "non-finite" in capsys.readouterr()[1]


# ---------------------------------------------------------------- Problem 1
def p1_problem(seed):
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, "oscillation")
    plant = random_plant(rng, 4, 2, 3, Cp_rows=1)
    pattern = pg.TargetPattern(Lam, rng.standard_normal((1, 2)))
    return rng, plant, pattern


@SETTINGS
@given(seed=st.integers(0, 2**31 - 1))
def test_problem1_robust_gradient_matches_finite_differences(seed):
    rng, plant, pattern = p1_problem(seed)
    assume(riccati_conditioned(plant, 1e5))
    dirs = random_directions(rng, plant, 1)
    setup = prepare(plant, pattern, regulator=True)
    for weight in (None, 3.0):
        robust = robust_problem(plant, pattern, setup.form, dirs, weight)
        sol = setup.regulator.get()
        theta = rng.standard_normal(sol.dimension)
        value, GX, GU = gamma_star_robust(setup, *sol.point(theta), robust=robust)
        grad = np.tensordot(sol.X_basis, GX, 2) + np.tensordot(sol.U_basis, GU, 2)
        h = 1e-5 * max(1.0, float(np.linalg.norm(theta)))
        for k in range(sol.dimension):
            e = np.zeros(sol.dimension)
            e[k] = h
            fp = gamma_star_robust(setup, *sol.point(theta + e), robust=robust)[0]
            fm = gamma_star_robust(setup, *sol.point(theta - e), robust=robust)[0]
            fd = (fp - fm) / (2 * h)
            # central differences: O(h²) truncation, O(eps |γ*| / h) rounding
            assert abs(fd - grad[k]) <= 1e-5 * np.linalg.norm(grad) + 1e-10 * abs(value) / h


def test_problem1_robust_design():
    rng, plant, pattern = p1_problem(4)
    dirs = random_directions(rng, plant, 1)
    res = pg.design(plant, pattern, xu="optimal", robust_to=dirs)
    assert res.xu is not None and res.robustness is not None
    assert res.verification == "full"
    at_min_norm = pg.design(plant, pattern, robust_to=dirs)  # the robust design at min-‖U‖
    assert res.cost <= at_min_norm.cost * (1 + 1e-9)
    assert res.xu.cost_min_norm == pytest.approx(at_min_norm.cost, rel=1e-9)
    d = dirs[0]
    assert measured_drift(res, d, 1e-3) / measured_drift(res, d, 1e-4) > 50  # second order
    empty = pg.design(plant, pattern, xu="optimal", robust_to=[])
    nominal = pg.design(plant, pattern, xu="optimal")
    assert empty.cost == nominal.cost and empty.robustness is None


# ------------------------------------------------------------ regular plants
@SETTINGS
@given(seed=st.integers(0, 2**31 - 1), dt=st.sampled_from([0.0, 0.1]))
def test_regular_plants_cross_terms_and_weights(seed, dt):
    """Without Assumption 3 (u, y rescaled, cross terms): the same checks."""
    rng = np.random.default_rng(seed)
    Lam = random_lam(rng, "oscillation")
    plant, pattern = random_regular_plant(rng, 4, 2, 3), pg.TargetPattern(Lam)
    assume(riccati_conditioned(plant, 1e5))
    if dt:
        plant, pattern = pg.c2d(plant, pattern, dt)
    sol = pg.solve_regulator(plant, pattern)
    X, U = sol.point(rng.standard_normal(sol.dimension))
    dirs = random_directions(rng, plant, 1)
    nom, rob = design_pair(plant, pattern, X, U, dirs)
    d = dirs[0]
    assert measured_drift(rob, d, 1e-3) / measured_drift(rob, d, 1e-4) > 50
    best, _ = independent_optimum(rob, dirs)
    assert abs(best - rob.cost) <= 1e-6 * rob.cost and rob.cost >= nom.cost * (1 - 1e-9)
