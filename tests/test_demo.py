"""``patterngen demo cart-pendulum --out DIR``: files, summary.json, progress and errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from patterngen.cli import build_parser, main

pytestmark = pytest.mark.fixed_input  # draws nothing: make test-perturbed skips it

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_demo_cart_pendulum_writes_figures_gif_and_summary(tmp_path, capsys):
    out = tmp_path / "demo"
    code = main(["demo", "cart-pendulum", "--out", str(out)])
    stdout, stderr = capsys.readouterr()
    assert code == 0, stderr
    for k in range(3, 8):
        data = (out / f"fig{k}.png").read_bytes()
        assert data.startswith(PNG) and len(data) > 20_000, k
    from PIL import Image

    with Image.open(out / "fig6_7.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames >= 20
        assert gif.size[0] > gif.size[1]  # two panels side by side
    # progress, one line per step, and a readable report
    steps = [line for line in stderr.splitlines() if line.startswith("[")]
    assert len(steps) >= 5 and all("s]" in line for line in steps)
    assert "fig3.png" in stdout and "summary.json" in stdout

    s = json.loads((out / "summary.json").read_text())
    assert set(s) >= {"costs", "a_o", "replanning", "nonlinear"}
    c = s["costs"]
    assert set(c) == {"i", "ii", "iii", "iv", "v", "vi"}
    assert all(1e5 < v < 1e9 for v in c.values())  # plant units, not divided by 10⁶
    assert c["i"] > c["ii"] > c["iii"] and c["iv"] > c["v"] > c["vi"]
    assert s["a_o"] == pytest.approx(0.132, abs=5e-4)
    rep = s["replanning"]
    assert rep["regulator"]["second"] == pytest.approx(rep["regulator"]["first"], abs=1e-6)
    assert abs(rep["optimal"]["second"] - rep["optimal"]["first"]) > 1.0
    assert rep["optimal"]["first"] == pytest.approx(rep["regulator"]["first"], rel=1e-9)
    nl = s["nonlinear"]
    assert nl["linear_fell"] is True and 0.0 < nl["linear_fall_time"] < 20.0
    assert nl["hopf_fell"] is False
    assert nl["hopf_theta_amplitude"] == pytest.approx(s["a_o"], rel=3e-2)
    assert np.isfinite(s["elapsed_seconds"])


def test_demo_default_name_and_choices():
    parser = build_parser()
    args = parser.parse_args(["demo"])
    assert args.name == "cart-pendulum" and args.out == "demo-out"
    assert parser.parse_args(["demo", "double-integrator"]).name == "double-integrator"


def test_demo_double_integrator_still_prints(capsys):
    assert main(["demo", "double-integrator"]) == 0
    assert "gamma*" in capsys.readouterr().out


def test_demo_unwritable_out_is_one_line_error(tmp_path, capsys):
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a directory")
    code = main(["demo", "cart-pendulum", "--out", str(blocker / "sub")])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("error: --out ")


def test_demo_unknown_name_is_a_usage_error(capsys):
    assert main(["demo", "pendulum"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid choice" in err
