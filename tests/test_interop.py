"""python-control interop: Simulation.to_timeresponse() and DesignResult.closed_loop().

Checked against independent computations: the closed loop's matrices against
patterngen.analysis.closed_loop (eigenvalues and the transfer function at a few
frequencies), and the TimeResponseData's samples against the Simulation's own arrays and
against python-control's own impulse_response of closed_loop().
"""

from __future__ import annotations

import control
import matplotlib
import numpy as np
import pytest

import patterngen as pg
from patterngen.analysis import closed_loop as analysis_closed_loop
from patterngen.examples import double_integrator
from patterngen.simulate import simulate_linear, simulate_nonlinear
from patterngen.systems import cart_pendulum as cp

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def cart():
    plant, pattern = cp.linear_plant(), cp.pattern()
    X, U = cp.regulator_solution("vi")
    return plant, pattern, pg.design(plant, pattern, X=X, U=U)


def _same_spectrum(a, b, tol=1e-5):
    """Match eigenvalues one to one (a Jordan block of Λ splits by ±√eps, SPEC-NOTES §4)."""
    rest = list(b)
    assert len(a) == len(rest)
    for z in a:
        k = int(np.argmin([abs(z - v) for v in rest]))
        assert abs(z - rest.pop(k)) < tol * max(1.0, abs(z)), z


def _tf(A, B, C, D, s):
    return C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D


@pytest.mark.parametrize("method", ["riccati", "state-feedback", "separation"])
def test_closed_loop_matches_the_analysis_interconnection(cart, method):
    plant, pattern, res = cart
    X, U = res.X, res.U
    if method == "separation":
        res = pg.baseline(plant, pattern, X=X, U=U, kind="separation")
    elif method != "riccati":
        res = pg.design(plant, pattern, X=X, U=U, method=method)
    cl = res.closed_loop()
    assert isinstance(cl, control.StateSpace)
    P = plant
    if method == "state-feedback":
        from patterngen.design.state_feedback import state_feedback_plant

        P = state_feedback_plant(plant)
    ref = analysis_closed_loop(P, res.controller)
    assert cl.input_labels == [f"w[{i}]" for i in range(P.n_w)]
    expect = (
        [f"z[{i}]" for i in range(P.n_z)]
        + [f"y[{k}]" for k in range(P.n_y)]
        + [f"u[{k}]" for k in range(P.n_u)]
    )
    assert cl.output_labels == expect  # the cart-pendulum plant has no Cp
    assert cl.state_labels[: P.n] == [f"x[{i}]" for i in range(P.n)]
    assert cl.state_labels[P.n :] == list(res.controller.state_labels)
    np.testing.assert_allclose(cl.A, ref.A, atol=1e-12)  # same state order
    _same_spectrum(np.linalg.eigvals(cl.A), res.closed_loop_poles)
    C_ref = np.vstack([ref.C, ref.Cy, ref.Cu])
    D_ref = np.vstack([ref.D, ref.Dy, ref.Du])
    for s in (0.3j, 1.0 + 2.0j, 7.0j):
        np.testing.assert_allclose(
            _tf(cl.A, cl.B, cl.C, cl.D, s), _tf(ref.A, ref.B, C_ref, D_ref, s), atol=1e-9
        )


def test_closed_loop_appends_the_pattern_output():
    plant, pattern, X, U = double_integrator()
    res = pg.design(plant, pattern, X=X, U=U)
    cl = res.closed_loop()
    assert cl.output_labels[-1] == "p[0]"
    ref = analysis_closed_loop(plant, res.controller)
    np.testing.assert_allclose(cl.C[-1:], ref.H, atol=1e-14)


def test_to_timeresponse_has_named_signals_and_the_samples(cart):
    plant, pattern, res = cart
    t = np.linspace(0.0, 10.0, 501)
    w = cp.impulse(0.6)
    sim = simulate_linear(plant, res.controller, t, impulses=[(0.0, w)], pattern=pattern)
    resp = sim.to_timeresponse()
    assert isinstance(resp, control.TimeResponseData)
    cl = res.closed_loop()
    assert resp.output_labels == cl.output_labels
    assert resp.state_labels == cl.state_labels
    assert resp.input_labels == cl.input_labels
    np.testing.assert_array_equal(resp.time, sim.t)
    np.testing.assert_array_equal(resp.outputs["u[0]"], sim.u[:, 0])
    np.testing.assert_array_equal(resp.states["x[2]"], sim.x[:, 2])
    np.testing.assert_array_equal(resp.states["xi[0]"], sim.x_K[:, plant.n])
    z = sim.x @ plant.C1.T + sim.u @ plant.D1.T  # z = C1 x + D1 u
    np.testing.assert_allclose(resp.outputs["z[1]"], z[:, 1], atol=1e-14)
    np.testing.assert_array_equal(resp.inputs, np.zeros((plant.n_w, t.size)))


def test_to_timeresponse_equals_python_controls_impulse_response(cart):
    plant, _, res = cart
    t = np.linspace(0.0, 8.0, 401)
    cl = res.closed_loop()
    mine = simulate_linear(plant, res.controller, t, impulses=[(0.0, [1.0, 0.0])])
    with pytest.warns(UserWarning, match="feedthrough"):  # D2 w δ is not a sample; same here
        ref = control.impulse_response(cl, t, input=0)
    assert ref.output_labels == cl.output_labels
    for label in ("z[0]", "y[0]", "u[0]"):
        got = mine.to_timeresponse().outputs[label]
        want = np.asarray(ref.outputs[label]).reshape(-1)
        scale = np.max(np.abs(want))
        np.testing.assert_allclose(got[1:], want[1:], rtol=1e-6, atol=1e-8 * scale)


def test_timeresponse_plot_and_nonlinear(tmp_path):
    plant, pattern, X, U = double_integrator()
    res = pg.design(plant, pattern, X=X, U=U)
    t = np.linspace(0.0, 10.0, 101)
    lin = simulate_linear(plant, res.controller, t, impulses=[(0.0, [1.0, 0.0])])
    cplt = lin.to_timeresponse().plot()
    fig = cplt.figure
    assert len(fig.axes) == len(lin.to_timeresponse().output_labels)  # outputs only
    assert [ax.get_ylabel() for ax in fig.axes][:2] == ["z[0]", "z[1]"]
    fig.savefig(tmp_path / "resp.png")
    nl = simulate_nonlinear(plant, res.controller, t, impulses=[(0.0, [1.0, 0.0])])
    r = nl.to_timeresponse()
    assert r.output_labels == ["y[0]", "u[0]"]  # z and p are unknown to a nonlinear plant
    np.testing.assert_allclose(r.outputs["u[0]"], lin.u[:, 0], atol=1e-6)
    assert r.state_labels == ["x[0]", "x[1]", "xhat[0]", "xhat[1]", "xi[0]"]
