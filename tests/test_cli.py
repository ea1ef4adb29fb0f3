"""The command line: JSON contract, the cost command, and one-line errors with exit 2."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import patterngen as pg
from patterngen.cli import main
from patterngen.systems import cart_pendulum as cp

KEYS = {"cost", "X", "U", "Y", "V", "K", "F", "W", "controller", "closed_loop_poles", "residuals"}


def cart_spec(name="vi", **weights):
    p = cp.CartPendulum().with_weights(**weights) if weights else cp.CartPendulum()
    plant = cp.linear_plant(p)
    X, U = cp.regulator_solution(name, p)
    spec = {k: getattr(plant, k).tolist() for k in ("A", "B1", "B2", "C1", "D1", "C2", "D2")}
    spec.update(Lam=cp.pattern(p).Lam.tolist(), X=X.tolist(), U=U.tolist())
    return spec


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def write(tmp_path, name, obj):
    path = tmp_path / name
    path.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return str(path)


def test_design_json_contract(tmp_path, capsys):
    spec = write(tmp_path, "spec.json", cart_spec())
    code, out, err = run(capsys, "design", spec, "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert KEYS <= set(data)
    assert set(data["controller"]) >= {"A", "B", "C", "D"}
    ref = pg.design(cp.linear_plant(), cp.pattern(), *cp.regulator_solution("vi"))
    assert data["cost"] == pytest.approx(ref.cost, rel=1e-12)
    assert len(data["closed_loop_poles"]) == 2 * 4 + 4
    assert all(isinstance(v, float) for v in data["residuals"].values())
    # the printed controller is the design's, and it is admissible with the printed cost
    ctrl = {k: data["controller"][k] for k in "ABCD"}
    tc = pg.transient_cost(cp.linear_plant(), cp.pattern(), ctrl)
    assert tc.cost == pytest.approx(data["cost"], rel=1e-8)


def test_design_from_toml_with_pi(tmp_path, capsys):
    toml = """
A = [[0.0, 1.0], [0.0, 0.0]]
B1 = [[0.0, 0.0], [1.0, 0.0]]
B2 = [[0.0], [1.0]]
C1 = [[1.0, 0.0], [0.0, 0.0]]
D1 = [[0.0], [1.0]]
C2 = [[1.0, 0.0]]
D2 = [[0.0, 1.0]]
Lam = [[0.0]]
Cp = [[1.0, 0.0]]
Pi = [[1.0]]
"""
    code, out, _ = run(capsys, "design", write(tmp_path, "s.toml", toml), "--json")
    assert code == 0
    data = json.loads(out)
    assert np.allclose(data["X"], [[1.0], [0.0]]) and data["cost"] == pytest.approx(2 * 2**0.5)


def test_design_summary_is_readable(tmp_path, capsys):
    code, out, _ = run(capsys, "design", write(tmp_path, "s.json", cart_spec()))
    assert code == 0 and "gamma*" in out and "worst residual" in out


def test_cost_of_own_and_foreign_controllers(tmp_path, capsys):
    spec = write(tmp_path, "spec.json", cart_spec())
    res = pg.design(cp.linear_plant(), cp.pattern(), *cp.regulator_solution("vi"))
    C = res.controller
    good = write(tmp_path, "k.json", {k: getattr(C, k).tolist() for k in "ABCD"})
    code, out, _ = run(capsys, "cost", spec, "--controller", good, "--json")
    data = json.loads(out)
    assert code == 0 and data["cost"] == pytest.approx(res.cost, rel=1e-8) and data["admissible"]
    bad = {k: getattr(C, k).tolist() for k in "ABCD"}
    bad["A"] = (C.A + 100 * np.eye(C.A.shape[0])).tolist()
    code, out, _ = run(
        capsys, "cost", spec, "--controller", write(tmp_path, "b.json", bad), "--json"
    )
    data = json.loads(out)
    assert code == 0 and data["cost"] is None and not data["admissible"] and data["reason"]


MALFORMED = [
    ("not json", r"not valid JSON"),
    ("[1, 2]", r"should hold an object"),
    (json.dumps({"A": [[0]]}), r"missing matrix"),
    (json.dumps({**cart_spec(), "B3": [[0]]}), r"unknown key"),
    (json.dumps({**cart_spec(), "A": [[0, 1], [2, 3]]}), r"matrix B1 has 4 rows, expected 2"),
    (json.dumps({**cart_spec(), "Lam": [[-1.0]]}), r"Assumption 1 fails"),
    (json.dumps({**cart_spec(), "C2": [[0.0, 1.0, 0.0, 0.0]]}), r"Assumption 2\(ii\).*detectable"),
    (json.dumps({**cart_spec(), "X": [[1.0] * 4] * 4}), r"Assumption 2\(i\).*\(9\)"),
    (json.dumps({k: v for k, v in cart_spec().items() if k != "U"}), r"give both X and U"),
    (json.dumps({**cart_spec(), "A": [[1e400, 0, 0, 0]] * 4}), r"non-finite|could not"),
    (json.dumps({**cart_spec(), "A": "abc"}), r"matrix A"),
]


@pytest.mark.parametrize(("text", "match"), MALFORMED)
def test_malformed_specs_give_one_line_and_exit_2(tmp_path, capsys, text, match):
    import re

    code, out, err = run(capsys, "design", write(tmp_path, "bad.json", text), "--json")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("error: ")
    assert re.search(match, err), err


@pytest.mark.parametrize(
    "argv",
    [
        ["design"],
        ["frobnicate"],
        ["design", "/no/such/file.json"],
        ["cost", "x.json"],
        ["design", "x.json", "--method", "magic"],
    ],
)
def test_usage_errors_give_one_line_and_exit_2(capsys, argv):
    code, _, err = run(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: ")


@pytest.mark.fixed_input  # subprocesses: never perturbed
def test_console_script_and_module_entry_points(tmp_path):
    spec = write(tmp_path, "spec.json", cart_spec())
    for cmd in (["patterngen"], [sys.executable, "-m", "patterngen"]):
        if cmd == ["patterngen"]:
            cmd = [str(__import__("pathlib").Path(sys.executable).with_name("patterngen"))]
        ok = subprocess.run([*cmd, "design", spec, "--json"], capture_output=True, text=True)
        assert ok.returncode == 0 and "cost" in json.loads(ok.stdout)
        bad = subprocess.run(
            [*cmd, "design", str(tmp_path / "none.json")], capture_output=True, text=True
        )
        assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr


def test_check_reports_the_assumptions(tmp_path, capsys):
    code, out, _ = run(capsys, "check", write(tmp_path, "s.json", cart_spec()))
    assert code == 0 and "3(iv)" in out and "FAILS" not in out
    bad = {**cart_spec(), "C2": [[0.0, 1.0, 0.0, 0.0]]}  # only θ̇: the cart position is invisible
    code, out, _ = run(capsys, "check", write(tmp_path, "b.json", bad))
    assert code == 0 and "FAILS" in out and "(C2, A) is not detectable" in out


@pytest.mark.parametrize(
    ("ctrl", "match"),
    [
        ({"A": [[0.0]], "B": [[1.0]], "C": [[1.0]]}, r"missing the matrices \['D'\]"),
        (
            {"A": [[0.0]], "B": [[1.0, 2.0]], "C": [[1.0]], "D": [[0.0]]},
            r"controller B has 2 columns",
        ),
        ({"A": [[0.0, 1.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]]}, r"controller A should be"),
        ("{", r"not valid JSON"),
    ],
)
def test_malformed_controllers_give_one_line_and_exit_2(tmp_path, capsys, ctrl, match):
    import re

    spec = write(tmp_path, "spec.json", cart_spec())
    code, out, err = run(capsys, "cost", spec, "--controller", write(tmp_path, "k.json", ctrl))
    assert code == 2 and out == "" and err.count("\n") == 1 and re.search(match, err), err
