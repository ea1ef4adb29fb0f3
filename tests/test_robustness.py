"""Monte Carlo robustness (issue 11 part 4): the fixed controller on sampled plants."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import patterngen as pg
from conftest import random_problem, riccati_conditioned, well_conditioned
from patterngen.systems import formation as fm


def nominal(plant, rng):
    return plant


@pytest.fixture(scope="module")
def formation_design():
    f = fm.formation(4, seed=3)
    plant, pat, X, U = fm.problem(4, seed=3)
    return f, pg.design(plant, pat, X=X, U=U)


def test_trivial_perturbation_gives_nominal_cost_and_full_admissibility(formation_design):
    _, res = formation_design
    rob = pg.robustness(res, functools.partial(nominal, res.plant), samples=5, workers=0)
    assert rob.fraction("admissible") == 1.0 and rob.fraction("transient_stable") == 1.0
    for s in rob.samples:
        assert s.cost == pytest.approx(res.cost, rel=1e-9)
        assert s.mode_drift < 1e-8 and abs(s.pattern_rate) < 1e-8 and s.error == ""
        assert s.pattern_error == pytest.approx(rob.nominal_pattern_error, rel=1e-9)
    assert rob.nominal_pattern_error < 1e-4  # e^{-12}-sized remainder of the transient
    d = rob.to_dict()
    assert d["fraction_admissible"] == 1.0 and d["cost"]["q50"] == pytest.approx(res.cost)
    assert "admissible 100 %" in str(rob)


def test_perturbed_masses_move_the_pattern_modes(formation_design):
    """The generator of (48) is no robust internal model: ±10 % masses move eig(Λ)."""
    f, res = formation_design
    from patterngen.reproduce.formation import mass_sampler

    rob = pg.robustness(res, functools.partial(mass_sampler, f, 0.1), samples=12, workers=0)
    assert rob.fraction("transient_stable") == 1.0
    assert rob.fraction("admissible") == 0.0  # Definition 1 fails: the Λ modes drift
    for s in rob.samples:
        assert s.condition == "pattern modes" and math.isnan(s.cost)
        assert 1e-5 < s.mode_drift < 0.2 and 1e-4 < s.pattern_error < 0.5
    again = pg.robustness(res, functools.partial(mass_sampler, f, 0.1), samples=12, workers=0)
    assert [s.mode_drift for s in again.samples] == [s.mode_drift for s in rob.samples]


def test_pattern_error_sees_a_wrong_pattern(formation_design):
    """A controller that keeps Λ but not Π: the measure is large, admissibility fails."""
    _, res = formation_design
    plant = res.plant
    Pi = res.pattern.Pi.copy()
    Pi[0] *= 2.0  # another spatial pattern, same Λ
    other = pg.design(plant, pg.TargetPattern(res.pattern.Lam, Pi))
    fake = type("R", (), {})()
    for k in ("W", "plant", "controller", "X", "cost", "closed_loop_poles"):
        setattr(fake, k, getattr(other, k))
    fake.pattern = res.pattern  # judged against the original pattern
    rob = pg.robustness(fake, functools.partial(nominal, plant), samples=1, workers=0)
    s = rob.samples[0]
    assert not s.admissible and s.condition == "pattern output"
    assert s.mode_drift < 1e-8 and s.pattern_error > 0.05


def test_a_failing_sampler_never_loses_the_others(formation_design):
    _, res = formation_design

    def sampler(rng):
        if rng.uniform() < 0.5:
            raise ValueError("bad draw")
        return res.plant

    rob = pg.robustness(res, sampler, samples=8, workers=0, seed=1)
    bad = [s for s in rob.samples if s.error]
    assert 0 < len(bad) < 8 and all(s.error == "ValueError: bad draw" for s in bad)
    assert all(s.admissible for s in rob.samples if not s.error)


def test_robustness_on_dask_equals_serial(formation_design):
    pytest.importorskip("distributed")
    f, res = formation_design
    from patterngen.reproduce.formation import mass_sampler

    sampler = functools.partial(mass_sampler, f, 0.1)
    serial = pg.robustness(res, sampler, samples=6, workers=0)
    dask = pg.robustness(res, sampler, samples=6, workers=2)
    assert "LocalCluster" in dask.engine
    for a, b in zip(serial.samples, dask.samples, strict=True):
        assert a.mode_drift == pytest.approx(b.mode_drift, rel=1e-9)
        assert a.pattern_error == pytest.approx(b.pattern_error, rel=1e-6)


def test_histogram_figure(formation_design):
    f, res = formation_design
    from patterngen.plotting import robustness_figure
    from patterngen.reproduce.formation import mass_sampler

    rob = pg.robustness(res, functools.partial(mass_sampler, f, 0.1), samples=5, workers=0)
    fig = robustness_figure(rob)
    assert len(fig.axes) == 3 and "no sample admissible" in fig._suptitle.get_text()
    rob1 = pg.robustness(res, functools.partial(nominal, res.plant), samples=2, workers=0)
    assert len(robustness_figure(rob1).axes) == 4


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 5),
    kind=st.sampled_from(["oscillation", "constant", "mixture"]),
)
def test_nominal_sampler_reproduces_the_design_cost_on_random_plants(seed, n, kind):
    from hypothesis import assume

    plant, pattern, X, U = random_problem(seed, n, 1, 1, kind)
    assume(riccati_conditioned(plant))
    try:
        res = pg.design(plant, pattern, X=X, U=U)
    except pg.PatterngenError:
        assume(False)
    assume(well_conditioned(res))
    rob = pg.robustness(res, functools.partial(nominal, plant), samples=1, workers=0)
    s = rob.samples[0]
    assert s.admissible and s.error == ""
    scale = max(res.cost, res.details["cost_h2"])
    assert abs(s.cost - res.cost) <= 1e-7 * scale
    cl = pg.closed_loop(plant, res.controller)
    scale = max(1.0, float(np.linalg.norm(cl.A, 1)))
    # a Jordan block of Λ ("mixture") splits by ~√(eps ‖A_cl‖) in floating point
    power = 0.5 if kind == "mixture" else 1.0
    assert s.mode_drift <= 1e3 * (np.finfo(float).eps * scale) ** power
