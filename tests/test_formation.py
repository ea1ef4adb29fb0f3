"""The heterogeneous formation (issue 11 part 5): plant, pattern, design, demo files."""

from __future__ import annotations

import json

import numpy as np
import pytest

import patterngen as pg
from patterngen.cli import main
from patterngen.reproduce import formation as rf
from patterngen.systems import formation as fm

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("spring", [0.0, 0.7])
def test_regulator_equation_exact_and_pattern_from_builders(spring):
    f = fm.formation(7, seed=2, spring=spring, omega=1.3)
    plant, pat = fm.linear_plant(f), fm.pattern(f)
    X, U = fm.regulator_solution(f)
    res = pg.regulator_residual(plant, pat, X, U)
    assert max(res.values()) < 1e-14
    lags = -2 * np.pi * np.arange(7) / 7
    ref = pg.combine(pg.oscillation(1.3, np.ones(7), lags), pg.constant(np.ones(7)))
    assert np.array_equal(pat.Lam, ref.Lam) and np.array_equal(pat.Pi, ref.Pi)
    assert len(set(f.masses)) == 7 and len(set(f.damping)) == 7  # heterogeneous
    # the minimum-norm (X, U) that pg.design finds from Π is this one (it is unique)
    sol = pg.solve_regulator(plant, pat)
    assert np.allclose(sol.X, X, atol=1e-10) and np.allclose(sol.U, U, atol=1e-10)


def test_design_cost_is_the_independent_cost_and_beats_both_baselines():
    plant, pat, X, U = fm.problem(5, seed=1)
    res = pg.design(plant, pat, X=X, U=U, verify="full")
    tc = pg.transient_cost(plant, pat, res.controller, X=X)
    assert tc.cost == pytest.approx(res.cost, rel=1e-8)
    reg = pg.baseline(plant, pat, X=X, U=U, kind="regulator")
    sep = pg.baseline(plant, pat, X=X, U=U, kind="separation")
    assert res.cost < sep.cost and res.cost < reg.cost


def test_rephasing_follows_the_predicted_steady_state():
    f = fm.formation(5, seed=1)
    plant, pat, X, U = fm.problem(5, seed=1)
    res = pg.design(plant, pat, X=X, U=U)
    rp = rf.rephasing(f, res)
    np.testing.assert_allclose(rp.rho[0], res.rho_o(fm.impulse(f, 0, 1.0)), rtol=1e-8)
    assert not np.allclose(rp.rho[0], rp.rho[1], rtol=0.1)  # the kick moved ρ_o
    assert rp.phase_error_deg < 1e-3 and rp.prediction_error < 1e-4
    assert np.all(np.abs(rp.lags_deg[0] - 72.0) < 1e-3)  # before the kick as well
    amp = rp.amplitudes[-1]
    assert np.ptp(amp) < 1e-5 * amp.mean()  # every agent with the same amplitude


def test_demo_formation_files_and_spec_recompute_the_cost(tmp_path, capsys):
    out = tmp_path / "demo"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    code = main(
        ["demo", "formation", "--agents", "4", "--out", str(out), "--workers", "0",
         "--scaling-max", "25"]
    )  # fmt: skip
    stdout, stderr = capsys.readouterr()
    assert code == 0, stderr
    assert "cost: optimal" in stdout and "summary.json" in stdout
    assert (out / "notes.txt").read_text() == "mine"
    from patterngen.cli.demo import FORMATION_FILES

    for name in FORMATION_FILES:
        assert (out / name).exists(), name
        if name.endswith(".png"):
            assert (out / name).read_bytes().startswith(PNG)
    assert not list(out.glob(".*.tmp"))  # no temporary file left
    s = json.loads((out / "summary.json").read_text())
    assert s["agents"] == 4 and s["phase_error_deg"] < 1e-3
    assert s["cost_optimal"] < s["cost_separation"] and s["cost_optimal"] < s["cost_regulator"]
    assert set(s["scaling"]) == {"10", "25"} and s["scaling_skipped"] == {}
    assert s["robustness"]["samples"] == 200 and s["robustness"]["fraction_transient_stable"] > 0
    assert len(s["sweep"]["cost"]) == 24
    # spec.json is what patterngen design reads, and it gives summary.json's cost
    assert main(["design", str(out / "spec.json"), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["cost"] == pytest.approx(s["cost_optimal"], rel=1e-12)
    spec = pg.spec.spec_from_mapping(json.loads((out / "spec.json").read_text()))
    ref = pg.design(spec.plant, spec.pattern, X=spec.X, U=spec.U, verify="full")
    assert ref.cost == pytest.approx(s["cost_optimal"], rel=1e-12)


def test_demo_formation_bad_arguments_are_one_line(tmp_path, capsys):
    assert main(["demo", "cart-pendulum", "--agents", "4", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "apply to 'demo formation' only" in err
    assert main(["demo", "formation", "--agents", "1", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--agents should be ≥ 2" in err


def test_scaling_skips_what_does_not_fit_the_budget():
    sc = rf.scaling((10, 400), budget=0.0)
    assert [r["N"] for r in sc.rows] == [10] and "skipped" in sc.skipped[400]
    row = sc.rows[0]
    assert row["n"] == 20 and row["design_seconds"] > 0 and row["riccati_seconds"] > 0
