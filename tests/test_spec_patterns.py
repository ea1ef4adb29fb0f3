"""Patterns by name in a spec (issue 11 part 2): the builders' exact Λ, Π; one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

import patterngen as pg
from patterngen.cli import main
from patterngen.io.patterns import pattern_from_spec
from patterngen.io.spec import spec_from_mapping

pytestmark = pytest.mark.fixed_input  # draws nothing: make test-perturbed skips it

PLANT = {  # the sliding block of Section II-B, p = position
    "A": [[0.0, 1.0], [0.0, 0.0]],
    "B1": [[0.0, 0.0], [1.0, 0.0]],
    "B2": [[0.0], [1.0]],
    "C1": [[1.0, 0.0], [0.0, 0.0]],
    "D1": [[0.0], [1.0]],
    "C2": [[1.0, 0.0]],
    "D2": [[0.0, 1.0]],
    "Cp": [[1.0, 0.0]],
}
OSC = {"kind": "oscillation", "omega": 1.2, "amplitudes": [1, 1], "phases": [0, 1.5708]}


def same(a: pg.TargetPattern, b: pg.TargetPattern) -> bool:
    """Bit-for-bit equal Λ and Π."""
    if not np.array_equal(a.Lam, b.Lam):
        return False
    return (a.Pi is None and b.Pi is None) or np.array_equal(a.Pi, b.Pi)


@pytest.mark.parametrize(
    ("block", "ref"),
    [
        (OSC, pg.oscillation(1.2, [1, 1], [0, 1.5708])),
        ({"kind": "constant", "values": [1.0, 2.0]}, pg.constant([1.0, 2.0])),
        ({"kind": "constant"}, pg.constant()),
        ({"kind": "ramp", "direction": [1, -2]}, pg.ramp([1.0, -2.0])),
        ({"kind": "ramp"}, pg.ramp()),
        ({"kind": "jordan", "order": 3, "eigenvalue": 0.5}, pg.jordan(3, 0.5)),
        (
            [OSC, {"kind": "constant", "values": [1, 1]}, {"kind": "ramp", "direction": [0, 1]}],
            pg.combine(
                pg.oscillation(1.2, [1, 1], [0, 1.5708]), pg.constant([1, 1]), pg.ramp([0, 1])
            ),
        ),
    ],
)
def test_builder_blocks_equal_the_builders_exactly(block, ref):
    assert same(pattern_from_spec(block), ref)


def test_spec_with_named_pattern_designs_like_the_matrices():
    osc = {"kind": "oscillation", "omega": 2.0, "amplitudes": [1.0], "phases": [0.3]}
    named = spec_from_mapping({**PLANT, "pattern": [osc, {"kind": "constant", "values": [1]}]})
    ref = pg.combine(pg.oscillation(2.0, [1.0], [0.3]), pg.constant([1.0]))
    assert same(named.pattern, ref)
    by_matrix = spec_from_mapping({**PLANT, "Lam": ref.Lam.tolist(), "Pi": ref.Pi.tolist()})
    a = pg.design(named.plant, named.pattern)
    b = pg.design(by_matrix.plant, by_matrix.pattern)
    assert a.cost == b.cost


def test_toml_spec_with_builder_pattern(tmp_path, capsys):
    rows = "\n".join(f"{k} = {json.dumps(v)}" for k, v in PLANT.items())
    toml = rows + (
        '\npattern = {kind = "oscillation", omega = 1.2, amplitudes = [1], phases = [0.5]}\n'
    )
    path = tmp_path / "s.toml"
    path.write_text(toml)
    assert main(["design", str(path), "--json"]) == 0
    cost = json.loads(capsys.readouterr().out)["cost"]
    ref = pg.design(pg.GeneralizedPlant(**PLANT), pg.oscillation(1.2, [1.0], [0.5]))
    assert cost == pytest.approx(ref.cost, rel=1e-12)


def test_toml_array_of_tables(tmp_path, capsys):
    rows = "\n".join(f"{k} = {json.dumps(v)}" for k, v in PLANT.items())
    toml = rows + (
        '\n[[pattern]]\nkind = "oscillation"\nomega = 1.0\namplitudes = [1]\nphases = [0]\n'
        '[[pattern]]\nkind = "constant"\nvalues = [1]\n'
    )
    path = tmp_path / "s.toml"
    path.write_text(toml)
    assert main(["check", str(path)]) == 0, capsys.readouterr().err


@pytest.mark.parametrize(
    ("pattern", "words"),
    [
        ({"kind": "wave"}, ["unknown kind 'wave'", "oscillation"]),
        ({"omega": 1.0}, ["unknown kind None", "'kind' is missing"]),
        ({"kind": "oscillation", "omega": 1.0, "amplitudes": [1]}, ["missing field", "phases"]),
        ({**OSC, "omgea": 2.0}, ["unknown field", "omgea", "omega"]),
        ({**OSC, "omega": "fast"}, ["'omega' should be a finite number", "'fast'"]),
        ({**OSC, "omega": True}, ["'omega' should be a finite number"]),
        ({**OSC, "amplitudes": [1, 1, 1]}, ["3 amplitudes but 2 phases"]),
        ({**OSC, "amplitudes": 1.0}, ["'amplitudes' should be a non-empty list"]),
        ({**OSC, "phases": [0, "x"]}, ["'phases[1]' should be a finite number"]),
        ({"kind": "jordan", "order": 2.5}, ["'order' should be an integer"]),
        ({"kind": "jordan", "order": 1, "eigenvalue": -1.0}, ["Assumption 1"]),
        ([], ["empty list"]),
        ([OSC, {"kind": "constant", "values": [1]}], ["cannot combine", "rows"]),
        ([OSC, 3], ["pattern[1]", "should be a table"]),
        ("oscillation", ["should be a table"]),
    ],
)
def test_malformed_builders_are_one_line_errors(tmp_path, capsys, pattern, words):
    path = tmp_path / "spec.json"
    path.write_text(json.dumps({**PLANT, "pattern": pattern}))
    assert main(["design", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("error: SPEC ")
    for w in words:
        assert w in err, (w, err)


def test_pattern_and_lam_together_is_refused():
    with pytest.raises(pg.DimensionError, match="both by name"):
        spec_from_mapping({**PLANT, "pattern": OSC, "Lam": [[0.0]]})


def test_named_pattern_without_pi_needs_x_and_u():
    with pytest.raises(pg.DimensionError, match="has no Π"):
        spec_from_mapping({**PLANT, "pattern": {"kind": "constant"}})
    s = spec_from_mapping({**PLANT, "pattern": {"kind": "constant"}, "X": [[1], [0]], "U": [[0]]})
    assert s.pattern.Pi is None and s.pattern.r == 1
