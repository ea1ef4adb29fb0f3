"""Section V's statements, checked on simulations (Figs. 3–7), and the figure builders."""

from __future__ import annotations

import numpy as np
import pytest

import patterngen as pg
from patterngen.reproduce import cart_pendulum as rc
from patterngen.simulate import simulate_linear
from patterngen.systems import cart_pendulum as cp
from patterngen.systems import cart_pendulum_nonlinear as cpn


@pytest.fixture(scope="module")
def f3():
    return rc.fig3()


@pytest.fixture(scope="module")
def rp():
    return rc.replanning()


@pytest.fixture(scope="module")
def na():
    return rc.nonlinear_augmentation()


# -- Fig. 3 ------------------------------------------------------------------------------


def test_fig3_cost_falls_left_to_right_and_matches_an_independent_evaluation(f3):
    c = {k: r.cost for k, r in f3.runs.items()}
    assert c["i"] > c["ii"] > c["iii"] and c["iv"] > c["v"] > c["vi"]
    p = cp.CartPendulum()
    for name in ("i", "vi"):  # the cost printed in Fig. 3 is the controller's own γ
        tc = pg.transient_cost(cp.linear_plant(p), cp.pattern(p), f3.runs[name].design.controller)
        assert tc.cost == pytest.approx(c[name], rel=1e-7)


def test_fig3_durations_and_frames(f3):
    for run in f3.runs.values():
        assert run.sim.t[-1] == pytest.approx(11.0 if run.c[1] == 0 else 8.0)
    t = f3.runs["i"].sim.t
    from patterngen.reproduce.cart_pendulum.figures import frame_indices

    assert frame_indices(t).size == 56  # 5 frames/s over 0 ≤ t ≤ 11


@pytest.fixture(scope="module")
def f3_long(f3):
    """The Fig. 3 designs simulated for 40 s, targets from check_admissible (not (48)).

    The 11 s of the figure are ~5 time constants of the slowest transient pole
    (−0.45 ± 0.36j), not enough to settle to 1 %.
    """
    p = cp.CartPendulum()
    plant, pattern = cp.linear_plant(p), cp.pattern(p)
    t = np.linspace(0.0, 40.0, 2001)
    return {
        name: simulate_linear(
            plant,
            run.design.controller,
            t,
            impulses=[(0.0, cp.impulse(1.0, p))],
            pattern=pattern,
            X=run.design.X,
        )
        for name, run in f3.runs.items()
    }


def test_fig3_simulations_settle_on_the_predicted_pattern(f3, f3_long):
    """Each simulation ends on the Theorem 2 target X e^{Λt} ρ_o, ρ_o = W w_o."""
    for name, sim in f3_long.items():
        late = sim.t >= 35.0
        err = np.abs(sim.x[late] - sim.target.x[late]).max()
        assert err < 1e-4 * np.abs(sim.x).max(), (name, err)
        # the figure's run (eigenvectors of (48)) predicts Theorem 2's ρ_o = W w_o, and the
        # same target motion as this run's own eigenstructure (check_admissible); ρ_o itself
        # may differ where X is rank-deficient ((ii): only γ is visible in x)
        fig_target = f3.runs[name].sim.target
        w_o = cp.impulse(1.0)
        assert np.allclose(fig_target.rho_o, f3.runs[name].design.rho_o(w_o), atol=1e-12)
        k = fig_target.t.size
        assert np.allclose(fig_target.x, sim.target.x[:k], rtol=1e-8, atol=1e-9)


def test_fig3_offsets_measured_from_the_motion(f3, f3_long):
    """Red bars: o_c of (52) from ρ_o against the mean of x_c + ℓ_o θ over the last period."""
    p = cp.CartPendulum()
    assert f3.offsets["i"] == pytest.approx(0.0, abs=1e-9)  # c₁ = c₂ = 0: o_c = 0 by design
    assert f3.offsets["iv"] == pytest.approx(0.0, abs=1e-9)
    for name in ("i", "ii", "iv", "v"):
        measured = rc.measured_offset(f3_long[name], p, 40.0 + 1e-6)
        assert measured == pytest.approx(f3.offsets[name], abs=1e-3), name
    assert f3.offsets["ii"] > 1.0 and f3.offsets["v"] > 1.0  # travel is to the right
    assert set(f3.offsets) == {"i", "ii", "iv", "v"}  # only c₁ = 0 has a fixed offset
    # (iii), (vi): the cart travels at the optimal average velocity v_c = γ > 0
    for name in ("iii", "vi"):
        m = cp.motion_parameters(name, f3_long[name].target.rho_o)
        x = f3_long[name].x[:, 2]
        assert m.v_c > 0 and (x[-1] - x[-158]) / (157 * 0.02) == pytest.approx(m.v_c, rel=2e-2)


# -- Figs. 4, 5 --------------------------------------------------------------------------


def test_both_controllers_converge_to_the_same_target_after_the_first_impulse(rp):
    tg = rp.target
    sel = (rp.optimal.sim.t >= 8.0) & (rp.optimal.sim.t < 11.0)
    amp = np.abs(tg.x[sel]).max()
    for run in (rp.optimal, rp.regulator):
        assert np.abs(run.sim.x[sel] - tg.x[sel]).max() < 2e-2 * amp, run.title
    assert rp.offsets["optimal"][0] == pytest.approx(rp.offsets["regulator"][0], rel=1e-9)


def test_second_impulse_regulator_returns_optimal_replans(rp):
    """(ii) returns to its old o_c; (i) settles on a new one (o_c = γ = ρ_o[3] for (1,0,1))."""
    (o1, o2), (r1, r2) = rp.offsets["optimal"], rp.offsets["regulator"]
    assert r2 == pytest.approx(r1, abs=1e-6)
    assert abs(o2 - o1) > 1.0
    assert o2 == pytest.approx(rp.optimal.sim.target.rho_o[3], rel=1e-12)
    # and the simulated motions say the same (mean of x_c + ℓ_o θ over the last period)
    for key in ("optimal", "regulator", "optimal_soft"):
        for predicted, measured in zip(rp.offsets[key], rp.measured[key], strict=True):
            assert measured == pytest.approx(predicted, abs=5e-2), key
    assert rp.measured["regulator"][1] == pytest.approx(rp.measured["regulator"][0], abs=5e-2)
    assert abs(rp.measured["optimal"][1] - rp.measured["optimal"][0]) > 1.0


def test_replanned_rho_is_theorem_2_at_t_11(rp):
    """ρ_o := Y B1 w_o + Y (x(11) − x̂(11)) + ξ(11) with w_o = impulse(5) (Section V-C)."""
    run = rp.optimal
    res, p = run.design, run.params
    pre = simulate_linear(
        cp.linear_plant(p),
        res.controller,
        np.linspace(0.0, 11.0, 551),
        impulses=[(0.0, cp.impulse(0.6, p))],
    )
    x, xhat, xi = pre.x[-1], pre.x_K[-1, :4], pre.x_K[-1, 4:]
    rho = res.Y @ cp.linear_plant(p).B1 @ cp.impulse(5.0, p) + res.Y @ (x - xhat) + xi
    assert np.allclose(run.sim.targets[1].rho_o, rho, rtol=1e-9, atol=1e-12)
    assert run.sim.targets[1].t_k == 11.0


def test_regulator_is_the_48_structure_with_zero_generator_feedback(rp):
    """(Y, V) = (0, 0): the generator gets no measurement, so ξ evolves as e^{Λt} ξ(0)."""
    sim = rp.regulator.sim
    xi = sim.x_K[:, 4:]
    import scipy.linalg as sla

    Lam = cp.pattern(rp.regulator.params).Lam
    for k in (0, 500, 1000):
        assert np.allclose(xi[k], sla.expm(Lam * sim.t[k]) @ xi[0], atol=1e-9)


def test_softer_weight_moves_further_before_settling(rp):
    """Fig. 4 (iii): ħ_x = 3 allows a larger transient excursion than (i)."""
    assert rp.optimal_soft.sim.x[:, 2].max() > rp.optimal.sim.x[:, 2].max()
    sel = rp.optimal.sim.t < 11.0
    assert rp.optimal_soft.sim.x[sel, 2].max() > rp.optimal.sim.x[sel, 2].max()


# -- Figs. 6, 7 --------------------------------------------------------------------------


def test_a_o_matches_the_paper(na):
    assert na.a_o == pytest.approx(0.132, abs=5e-4)


def test_linear_controller_lets_the_nonlinear_pendulum_fall(na):
    """'Fell' := |θ| reaches π/2 (solve_ivp terminal event); it happens before t = 20."""
    sim = na.linear.sim
    assert na.linear_fall_time is not None and 7.0 < na.linear_fall_time < 20.0
    assert sim.stopped and abs(sim.x[-1, 0]) > 1.2  # last grid sample before the event
    # the same controller keeps the *linear* plant going (the fall is the nonlinearity's)
    lin = simulate_linear(
        cp.linear_plant(na.linear.params),
        na.linear.design.controller,
        np.linspace(0, 20, 1001),
        impulses=list(sim.impulses),
    )
    assert np.abs(lin.x[:, 0]).max() < 0.3


def test_hopf_generator_keeps_it_up_with_amplitude_a_o(na):
    """Augmented loop: no fall, and θ amplitude over the last 3 s within 3 % of a_o."""
    sim = na.hopf.sim
    assert na.hopf_fall_time is None and sim.t[-1] == pytest.approx(20.0)
    assert np.abs(sim.x[:, 0]).max() < np.pi / 9  # stays within 20° (Section V-D)
    assert na.hopf_theta_amplitude == pytest.approx(na.a_o, rel=3e-2)
    assert na.window == 3.0
    # the generator's own radius converged to a_o (the limit cycle of (54))
    xi = na.hopf.sim.x_K[-1, 4:6]
    assert np.hypot(*xi) == pytest.approx(na.a_o, rel=1e-2)


def test_hopf_cart_velocity_adjusts_after_the_second_impulse(na):
    """Section V-D: v_c is not regulated (μ₂ = 0) and is replanned by the second impulse."""
    sim, period = na.hopf.sim, np.pi
    x = sim.x[:, 2]

    def mean_velocity(t0):
        a, b = np.searchsorted(sim.t, [t0, t0 + 2 * period])
        return (x[b] - x[a]) / (sim.t[b] - sim.t[a])

    v_before, v_after = mean_velocity(7.0 - 2 * period - 1e-9), mean_velocity(20 - 2 * period)
    assert v_before > 0 and v_after > 0 and abs(v_before - v_after) > 0.1


def test_summary_keys(f3, rp, na):
    s = rc.summary(f3, rp, na)
    assert set(s["costs"]) == set(rc.ROMAN)
    assert {"a_o", "replanning", "nonlinear"} <= set(s)
    assert set(s["replanning"]["optimal"]) >= {"first", "second"}
    assert s["nonlinear"]["linear_fell"] is True
    assert s["nonlinear"]["fall_angle"] == pytest.approx(cpn.FALL_ANGLE)


# -- figure builders (drawn, not saved) ----------------------------------------------------


def test_figure_builders(f3, rp, na):
    from patterngen.reproduce.cart_pendulum import figures as plotting
    from patterngen.reproduce.cart_pendulum.animation import fig6_7_animation

    fig = plotting.fig3(f3)
    assert len(fig.axes) == 6
    titles = [ax.get_title(loc="right") for ax in fig.axes]
    assert titles[0] == f"{f3.runs['i'].cost / 1e6:.2f}"
    assert len(plotting.fig4(rp).axes) == 3 and len(plotting.fig6(na).axes) == 2
    for fig in (plotting.fig5(rp), plotting.fig7(na)):
        ax = fig.axes[-1]
        assert ax.get_xlabel() == "time t [s]" and "[m]" in ax.get_ylabel()
    frames = fig6_7_animation(na, fps=1)
    assert frames.frame_count == 21
    frames.update(frames.frame_count - 1)
    assert "fell" in frames.fig.axes[0].get_xlabel()
