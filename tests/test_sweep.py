"""Sweeps on Dask (issue 11 part 3): every point equals an independent pg.design."""

from __future__ import annotations

import copy
import json
import math
import sys

import numpy as np
import pytest

import patterngen as pg
from patterngen.cli import main
from patterngen.errors import ParameterError, SchedulerError, SerialFallbackWarning
from patterngen.io.spec import spec_from_mapping
from patterngen.parallel import grid, sweep

pytestmark = pytest.mark.fixed_input  # draws nothing: make test-perturbed skips it

BASE = {  # a double integrator in LQG form, p = position, a named oscillation
    "A": [[0.0, 1.0], [0.0, 0.0]],
    "B": [[0.0], [1.0]],
    "C": [[1.0, 0.0]],
    "Q": [[1.0, 0.0], [0.0, 0.1]],
    "R": [[0.1]],
    "QN": [[0.0, 0.0], [0.0, 1.0]],
    "RN": [[0.01]],
    "Cp": [[1.0, 0.0]],
    "pattern": {"kind": "oscillation", "omega": 1.2, "amplitudes": [1.0], "phases": [0.0]},
}
OMEGAS = (0.5, 1.0, 2.0)
SCALES = (-1.0, 0.5)  # R scaled by −1 is not a weight: a refused point


def independent(omega, scale):
    """The point's spec written by hand and designed by pg.design (no sweep code)."""
    spec = copy.deepcopy(BASE)
    spec["pattern"]["omega"] = omega
    spec["R"] = [[0.1 * scale]]
    s = spec_from_mapping(spec)
    return pg.design(s.plant, s.pattern, X=s.X, U=s.U, verify="full")


def check_rows(res):
    assert res.names == ("pattern.omega", "R*")
    assert [r.values for r in res.rows] == [(w, s) for w in OMEGAS for s in SCALES]
    for row in res.rows:
        w, s = row.values
        if s < 0:
            assert not row.ok and math.isnan(row.cost) and row.route == ""
            assert (
                row.error.startswith("AssumptionError: ") and "positive semidefinite" in row.error
            )
            assert "\n" not in row.error
            continue
        ref = independent(w, s)
        assert row.ok and row.route == ref.method == "riccati"
        assert row.cost == pytest.approx(ref.cost, rel=1e-12, abs=0)
        assert math.isnan(row.accuracy) or row.accuracy >= 0


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    from patterngen.parallel.engine import _local_cluster

    with _local_cluster(2) as c:
        yield c
    assert isinstance(c, distributed.Client)


def test_sweep_on_two_workers_equals_independent_designs(client):
    res = sweep(BASE, {"pattern.omega": OMEGAS, "R*": "-1,0.5"}, client=client)
    check_rows(res)
    assert "client" in res.engine or "Dask" in res.engine


def test_cli_sweep_two_workers_csv_json_png(tmp_path, capsys):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(BASE))
    out = tmp_path / "out"
    (out).mkdir()
    (out / "unrelated.txt").write_text("keep me")
    argv = ["sweep", str(spec), "--set", "pattern.omega=0.5,1,2", "--set", "R*=-1,0.5"]
    code = main([*argv, "--workers", "2", "--out", str(out), "--json"])
    stdout, stderr = capsys.readouterr()
    assert code == 0, stderr
    records = json.loads(stdout)
    assert json.loads((out / "sweep.json").read_text()) == records
    assert (out / "unrelated.txt").read_text() == "keep me"
    assert (out / "sweep.png").read_bytes().startswith(b"\x89PNG")
    assert "points" in stderr and "#" in stderr  # the progress bar
    assert len(records) == 6
    for rec in records:
        assert set(rec) >= {"pattern.omega", "R*", "cost", "route", "accuracy", "error"}
        if rec["R*"] < 0:
            assert rec["cost"] is None and rec["error"].startswith("AssumptionError")
        else:
            ref = independent(rec["pattern.omega"], rec["R*"])
            assert rec["cost"] == pytest.approx(ref.cost, rel=1e-12) and rec["error"] == ""
    lines = (out / "sweep.csv").read_text().splitlines()
    assert lines[0].startswith("pattern.omega,R*,cost,route,accuracy") and len(lines) == 7
    assert float(lines[2].split(",")[2]) == records[1]["cost"]  # repr: exact round trip


def test_serial_fallback_without_dask(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed → ImportError
    assert not pg.parallel.dask_available()
    with pytest.warns(SerialFallbackWarning, match="serially"):
        res = sweep(BASE, {"pattern.omega": OMEGAS, "R*": SCALES})
    check_rows(res)
    assert "serial" in res.engine
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(BASE))
    code = main(["sweep", str(spec), "--set", "pattern.omega=1", "--out", str(tmp_path / "o")])
    _, err = capsys.readouterr()
    assert code == 0
    notes = [line for line in err.splitlines() if "not installed" in line]
    assert len(notes) == 1 and "serially" in notes[0]


def test_generalized_form_paths_and_callable_base():
    from patterngen.examples import double_integrator

    plant, *_ = double_integrator()
    spec = {k: getattr(plant, k).tolist() for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    spec.update(
        Cp=[[1.0, 0.0]], pattern=[dict(BASE["pattern"]), {"kind": "constant", "values": [1]}]
    )
    res = sweep(spec, ["pattern.0.omega=1:2:2", "C1[0,0]=2"], workers=0)
    for row in res.rows:
        w, c = row.values
        p = dict(spec, C1=[[c, 0.0], [0.0, 0.0]])
        p["pattern"] = [dict(BASE["pattern"], omega=w), {"kind": "constant", "values": [1]}]
        s = spec_from_mapping(p)
        assert row.cost == pytest.approx(pg.design(s.plant, s.pattern).cost, rel=1e-12)

    def build(omega):
        return double_integrator()[0], pg.combine(pg.oscillation(omega, [1.0], [0.0]))

    res2 = sweep(build, {"omega": [1.0, 2.0]}, workers=0)
    assert [r.ok for r in res2.rows] == [True, True]
    for row in res2.rows:
        assert row.cost == pytest.approx(pg.design(*build(row.values[0])).cost, rel=1e-12)


@pytest.mark.parametrize(
    ("sets", "words"),
    [
        (["pattern.omega"], ["expected PATH=GRID"]),
        (["pattern.omgea=1:2:3"], ["unknown parameter path", "omgea", "omega"]),
        (["Lam=1"], ["no key 'Lam'"]),
        (["R=1:2:3"], ["not a number", "R*=GRID"]),
        (["R[3,0]=1"], ["is a list of 1"]),
        (["pattern.omega=1:2"], ["not a grid"]),
        (["pattern.omega=1:2:x"], ["count should be an integer"]),
        (["pattern.omega=0:2:3:log"], ["log grid needs start, stop > 0"]),
        (["pattern.omega=1:2:101", "R*=1:2:100"], ["101 × 100 = 10100 points"]),
        (["pattern.omega=1", "pattern.omega=2"], ["set twice"]),
        (["9x=1"], ["not a parameter path"]),
    ],
)
def test_bad_set_is_one_line_error(tmp_path, capsys, sets, words):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(BASE))
    argv = ["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "0"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("error: ")
    for w in words:
        assert w in err, (w, err)
    assert not (tmp_path / "o").exists()  # refused before anything was written


def test_unreachable_scheduler_is_one_line_error_within_timeout(tmp_path, capsys):
    pytest.importorskip("distributed")
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(BASE))
    argv = ["sweep", str(spec), "--set", "pattern.omega=1", "--out", str(tmp_path / "o")]
    assert main([*argv, "--scheduler", "tcp://127.0.0.1:9", "--timeout", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot reach the Dask scheduler" in err
    with pytest.raises(SchedulerError):
        sweep(BASE, {"pattern.omega": [1.0]}, scheduler="tcp://127.0.0.1:9", timeout=1)


def test_grid_syntax():
    assert grid.parse_grid("0.2:3.0:60")[0] == tuple(np.linspace(0.2, 3.0, 60))
    vals, log = grid.parse_grid("0.01:1:20:log")
    assert log and vals == tuple(np.geomspace(0.01, 1, 20))
    with pytest.raises(ParameterError):
        grid.parse_grid("1:2:3:lin")
    p = grid.parse_parameter("R*", "2", BASE)
    assert grid.apply(BASE, [p], [2.0])["R"] == [[0.2]] and BASE["R"] == [[0.1]]
