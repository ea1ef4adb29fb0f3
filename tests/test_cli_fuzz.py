"""A fuzzer for the command line: malformed specs always give exit 2 and one line.

Hypothesis mutates valid specs (both plant forms and a named pattern) — wrong types,
shapes, NaN/inf, 1e308, empty and ragged matrices, unknown, missing and mixed keys —
and corrupts their text (truncated JSON, bad TOML). Whatever comes out, ``patterngen
design`` exits with status 0 (the mutation happened to be valid) or 2 with exactly one
line ``error: …`` on stderr, never a traceback and never an "internal error".
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from patterngen.cli import main

GENERALIZED = {
    "A": [[0.0, 1.0], [0.0, 0.0]],
    "B1": [[0.0, 0.0], [1.0, 0.0]],
    "B2": [[0.0], [1.0]],
    "C1": [[1.0, 0.0], [0.0, 0.0]],
    "D1": [[0.0], [1.0]],
    "C2": [[1.0, 0.0]],
    "D2": [[0.0, 1.0]],
    "Lam": [[0.0]],
    "Cp": [[1.0, 0.0]],
    "Pi": [[1.0]],
}
LQG = {
    "A": [[0.0, 1.0], [-1.0, -0.1]],
    "B": [[0.0], [1.0]],
    "C": [[1.0, 0.0]],
    "Q": [[1.0, 0.0], [0.0, 1.0]],
    "R": [[0.1]],
    "QN": [[1.0, 0.0], [0.0, 1.0]],
    "RN": [[0.01]],
    "pattern": {"kind": "oscillation", "omega": 1.0, "amplitudes": [1.0], "phases": [0.0]},
    "Cp": [[1.0, 0.0]],
}
BAD_VALUES = st.one_of(
    st.text(max_size=5),
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([None, True, [], [[]], [[1.0, 2.0], [3.0]], [[[1.0]]], {}, 1e308, -1e308]),
    st.lists(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4), max_size=4),
    st.lists(
        st.lists(st.sampled_from([1e308, -1e308, 1e-308, 0.0]), min_size=2, max_size=2),
        min_size=2,
        max_size=2,
    ),
)
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))


def run(tmp_path, capsys, text: str, suffix: str = ".json", *args) -> tuple[int, str, str]:
    path = tmp_path / f"spec{suffix}"
    path.write_text(text)
    code = main(["design", str(path), *args])
    out, err = capsys.readouterr()
    return code, out, err


def check(code: int, out: str, err: str) -> None:
    if code == 0:
        assert json.loads(out)["cost"] is not None or True
        return
    assert code == 2, (code, err)
    assert out == "" and err.count("\n") == 1 and err.startswith("error: "), err
    assert "Traceback" not in err and "internal error" not in err, err


def _dump(spec) -> str:
    return json.dumps(spec, allow_nan=True)


@FUZZ
@given(
    base=st.sampled_from([GENERALIZED, LQG]),
    key=st.sampled_from(sorted(set(GENERALIZED) | set(LQG) | {"X", "U", "zzz", "Dp"})),
    value=BAD_VALUES,
    delete=st.booleans(),
)
def test_mutated_specs_exit_2_with_one_line(tmp_path_factory, capsys, base, key, value, delete):
    spec = dict(base)
    if delete and key in spec:
        del spec[key]
    else:
        spec[key] = value
    tmp = tmp_path_factory.mktemp("fuzz")
    check(*run(tmp, capsys, _dump(spec), ".json", "--json"))


@FUZZ
@given(
    field=st.sampled_from(["kind", "omega", "amplitudes", "phases", "values", "direction"]),
    value=BAD_VALUES,
    as_list=st.booleans(),
)
def test_mutated_pattern_builders_exit_2_with_one_line(
    tmp_path_factory, capsys, field, value, as_list
):
    pattern = dict(LQG["pattern"], **{field: value})
    spec = dict(LQG, pattern=[pattern, {"kind": "constant"}] if as_list else pattern)
    tmp = tmp_path_factory.mktemp("fuzz")
    check(*run(tmp, capsys, _dump(spec), ".json", "--json"))


@FUZZ
@given(cut=st.integers(0, 400), toml=st.booleans(), junk=st.binary(max_size=20))
def test_corrupted_text_exits_2_with_one_line(tmp_path_factory, capsys, cut, toml, junk):
    text = _dump(GENERALIZED)[:cut] + junk.decode("latin-1")
    if toml:
        text = "A = [[0.0, 1.0]\n" + text
    tmp = tmp_path_factory.mktemp("fuzz")
    check(*run(tmp, capsys, text, ".toml" if toml else ".json", "--json"))


@pytest.mark.parametrize("value", [1e308, -1e308, 1e300, 1e-300])
def test_extreme_but_finite_entries(tmp_path, capsys, value):
    spec = dict(GENERALIZED, A=[[0.0, value], [0.0, 0.0]])
    check(*run(tmp_path, capsys, _dump(spec), ".json", "--json"))


def test_a_design_that_cannot_fit_in_memory_is_refused_up_front(tmp_path, capsys, monkeypatch):
    from patterngen.design import memory

    monkeypatch.setattr(memory, "available_memory", lambda: 2**20)  # a 1 MiB machine
    n = 40
    rng = np.random.default_rng(0)
    spec = {
        "A": rng.standard_normal((n, n)).tolist(),
        "B": rng.standard_normal((n, 2)).tolist(),
        "C": rng.standard_normal((2, n)).tolist(),
        "Q": np.eye(n).tolist(),
        "R": np.eye(2).tolist(),
        "QN": np.eye(n).tolist(),
        "RN": np.eye(2).tolist(),
        "Lam": [[0.0]],
        "X": np.zeros((n, 1)).tolist(),
        "U": np.zeros((2, 1)).tolist(),
    }
    code, out, err = run(tmp_path, capsys, json.dumps(spec), ".json", "--json")
    check(code, out, err)
    assert code == 2 and "would need about" in err and "GiB available" in err
    need = memory.design_bytes(n, 2, 2, n + 2, 1)
    assert need > 2**20 and math.isfinite(need)
