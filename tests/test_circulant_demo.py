"""``patterngen demo formation --ring N``: the ring showcase's files and summary."""

from __future__ import annotations

import json

import pytest

from patterngen.cli import main
from patterngen.cli.demo import RING_FILES

pytestmark = pytest.mark.fixed_input  # draws nothing: make test-perturbed skips it


def test_demo_ring_writes_its_files_and_only_those(tmp_path, capsys):
    (tmp_path / "keep.txt").write_text("untouched")
    assert main(["demo", "formation", "--ring", "120", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Ring of 120 identical agents" in out and "re-phases the wave" in out
    names = {p.name for p in tmp_path.iterdir()}
    assert names == {*RING_FILES, "keep.txt"}
    assert (tmp_path / "keep.txt").read_text() == "untouched"
    s = json.loads((tmp_path / "ring_summary.json").read_text())
    assert s["agents"] == 120 and s["n"] == 240 and s["support"] == [1]
    assert (
        s["accuracy"] < 1e-9
        and abs(s["cost_independent"] - s["cost_optimal"]) < 1e-9 * s["cost_optimal"]
    )
    assert s["final_deviation_from_target"] < 1e-6
    rows = s["locality"]["rows"]
    assert rows[0]["neighbours"] == 0 and all(r["admissible"] for r in rows)
    assert rows[-1]["ratio"] == pytest.approx(1.0, abs=1e-9)
    for name in RING_FILES[:-1]:
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["demo", "formation", "--ring", "8", "--agents", "4"], "--agents do not apply"),
        (["demo", "cart-pendulum", "--ring", "8"], "--ring apply to 'demo formation' only"),
        (["demo", "formation", "--ring", "2"], "--ring should be ≥ 3"),
    ],
)
def test_demo_ring_bad_arguments_are_one_line(argv, match, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and match in err[0]
