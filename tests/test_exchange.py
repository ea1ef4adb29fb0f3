"""Exchange formats: design --save as .json/.mat/.npz, controllers and .mat specs read back.

Round trips are exact (np.array_equal); every .mat file is read back independently with
scipy.io.loadmat; every refusal is one line with exit status 2.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
import scipy.io

import patterngen as pg
from patterngen import exchange as ex
from patterngen.cli import read_controller
from patterngen.examples import double_integrator
from patterngen.systems import cart_pendulum as cp
from test_cli import cart_spec, run, write

pytestmark = pytest.mark.fixed_input  # draws nothing: make test-perturbed skips it


@pytest.fixture(scope="module")
def cart_design():
    X, U = cp.regulator_solution("vi")
    return pg.design(cp.linear_plant(), cp.pattern(), X=X, U=U)


def test_mat_file_has_exactly_the_named_variables(tmp_path, capsys, cart_design):
    spec = write(tmp_path, "spec.json", cart_spec())
    code, out, err = run(capsys, "design", spec, "--save", str(tmp_path / "K.mat"))
    assert code == 0 and "wrote" in err and "gamma*" in out
    m = scipy.io.loadmat(tmp_path / "K.mat")  # independently of patterngen
    names = {k for k in m if not k.startswith("__")}
    assert names == {*ex.MAT_VARIABLES, "states", "inputs", "outputs"}
    res, C = cart_design, cart_design.controller
    for k, want in (("A", C.A), ("B", C.B), ("C", C.C), ("D", C.D), ("X", res.X), ("U", res.U),
                    ("Y", res.Y), ("V", res.V), ("K", res.K), ("F", res.F),
                    ("Lam", res.pattern.Lam)):  # fmt: skip
        assert m[k].dtype == np.float64 and np.array_equal(m[k], want), k
    assert m["cost"].shape == (1, 1) and m["cost"][0, 0] == res.cost
    states = ["".join(c[0]) for c in m["states"][:, 0]]
    assert states == list(C.state_labels)
    assert ["".join(c[0]) for c in m["inputs"][:, 0]] == ["y[0]"]


@pytest.mark.parametrize("fmt", ex.FORMATS)
def test_round_trip_is_exact_and_cost_reads_it_back(tmp_path, capsys, cart_design, fmt):
    spec = write(tmp_path, "spec.json", cart_spec())
    path = tmp_path / f"K.{fmt}"
    assert run(capsys, "design", spec, "--save", str(path))[0] == 0
    got = read_controller(path)
    C = cart_design.controller
    for k, want in zip("ABCD", (C.A, C.B, C.C, C.D), strict=True):
        assert np.array_equal(np.asarray(got[k], dtype=float), want), k
    assert got["states"] == list(C.state_labels)
    code, out, _ = run(capsys, "cost", spec, "--controller", str(path), "--json")
    assert code == 0
    assert json.loads(out)["cost"] == pytest.approx(cart_design.cost, rel=1e-8)


def test_json_save_is_the_controller_object_of_design_json(tmp_path, capsys):
    spec = write(tmp_path, "spec.json", cart_spec())
    code, out, _ = run(capsys, "design", spec, "--json", "--save", str(tmp_path / "K.json"))
    assert code == 0
    assert json.loads((tmp_path / "K.json").read_text()) == json.loads(out)["controller"]
    (tmp_path / "all.json").write_text(out)  # the whole design --json object is read too
    assert np.array_equal(
        read_controller(tmp_path / "all.json")["A"], json.loads(out)["controller"]["A"]
    )


def test_npz_matches_mat_and_missing_gains_are_empty():
    res = pg.design(*double_integrator(), method="state-feedback")  # F is not computed
    v = ex.design_arrays(res)
    assert v["F"].shape == (0, 0) and v["K"].shape == (1, 2)
    m = scipy.io.loadmat(io.BytesIO(ex.design_to_bytes(res, "mat")))
    with np.load(io.BytesIO(ex.design_to_bytes(res, "npz")), allow_pickle=False) as z:
        for k in ex.MAT_VARIABLES:
            assert np.array_equal(z[k], v[k]) and np.array_equal(m[k], v[k]), k
        assert list(z["states"]) == ["eta[0]"]


def test_mat_spec_both_plant_forms_and_a_struct_pattern(tmp_path, capsys):
    gen = cart_spec()
    scipy.io.savemat(tmp_path / "gen.mat", {k: np.array(v) for k, v in gen.items()})
    code, out, err = run(capsys, "design", str(tmp_path / "gen.mat"), "--json")
    assert code == 0, err
    ref = json.loads(run(capsys, "design", write(tmp_path, "gen.json", gen), "--json")[1])
    assert json.loads(out)["cost"] == ref["cost"]  # the same floats: the same design
    lqg = {"A": [[0.0, 1.0], [0.0, 0.0]], "B": [[0.0], [1.0]], "C": [[1.0, 0.0]], "Q": np.eye(2),
           "R": [[1.0]], "QN": np.eye(2), "RN": [[0.01]], "Cp": [[1.0, 0.0]]}  # fmt: skip
    pattern = {"kind": "oscillation", "omega": 1.2, "amplitudes": [1.0], "phases": [0.0]}
    scipy.io.savemat(tmp_path / "lqg.mat", {**{k: np.array(v) for k, v in lqg.items()},
                                            "pattern": pattern})  # fmt: skip
    code, out, err = run(capsys, "design", str(tmp_path / "lqg.mat"), "--json")
    assert code == 0, err
    js = {**{k: np.asarray(v).tolist() for k, v in lqg.items()}, "pattern": pattern}
    ref = json.loads(run(capsys, "design", write(tmp_path, "lqg.json", js), "--json")[1])
    assert json.loads(out)["cost"] == ref["cost"]


@pytest.mark.parametrize(
    ("variables", "message"),
    [
        ({"A": "abc"}, "variable 'A' is text (char); it should be a real numeric matrix"),
        ({"A": np.array([[1, "a"]], dtype=object)}, "variable 'A' is a cell array"),
        ({"A": np.array([[1j]])}, "variable 'A' is complex"),
        ({"A": {"x": 1.0}}, "variable 'A' is a struct"),
        ({"Lam": np.zeros((1, 1)), "extra": np.ones(1)}, "unknown key(s) ['extra']"),
        ({"pattern": np.ones((1, 1))}, "pattern should be a struct with a field 'kind'"),
    ],
)
def test_mat_spec_refusals_are_one_line(tmp_path, capsys, variables, message):
    base = {k: np.array(v) for k, v in cart_spec().items()}
    if "pattern" in variables:
        base.pop("Lam")
    base.update(variables)
    scipy.io.savemat(tmp_path / "bad.mat", base)
    code, out, err = run(capsys, "design", str(tmp_path / "bad.mat"))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message in err, err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["design", "{spec}", "--save", "{tmp}/K.txt"], "unknown format '.txt'"),
        (["design", "{spec}", "--save", "{tmp}/no/such/dir/K.mat"], "--save"),
        (["cost", "{spec}", "--controller", "{tmp}/garbage.mat"], "not a readable MATLAB file"),
        (["cost", "{spec}", "--controller", "{tmp}/garbage.npz"], "not a readable .npz file"),
        (["cost", "{spec}", "--controller", "{tmp}/partial.npz"], "missing the matrices"),
        (["design", "{tmp}/garbage.mat"], "not a readable MATLAB file"),
    ],
)
def test_exchange_errors_are_one_line(tmp_path, capsys, argv, message):
    spec = write(tmp_path, "spec.json", cart_spec())
    (tmp_path / "garbage.mat").write_bytes(b"not a mat file at all")
    (tmp_path / "garbage.npz").write_bytes(b"PK no zip")
    np.savez(tmp_path / "partial.npz", A=np.eye(2))
    argv = [a.format(spec=spec, tmp=tmp_path) for a in argv]
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    assert not list(tmp_path.glob(".*.tmp"))


def test_written_files_get_the_usual_mode_not_mkstemps_0600(tmp_path):
    import os
    import stat

    from patterngen.cli.output import write_atomic

    mask = os.umask(0o022)
    try:
        path = write_atomic(tmp_path / "k.json", b"{}")
    finally:
        os.umask(mask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["k.json"]  # no temporary file left
