"""OpTNon (thesis 4.4): optokinetic perception, shifted Riccati F(η), interpolation bound, run/step, MF."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from stepping import assert_steps_equal_run

import criteria
from mcas.algorithms import optnon as on
from mcas.blocks.riccati import solve_shifted_riccati, solve_washout
from mcas.errors import McatuneError
from mcas.motion import scale
from mcas.pipeline import simulate_ride
from mcas.tracks import get_track

P = on.OpTNonParams()


@pytest.fixture(scope="module")
def s_curve():
    return get_track("s-curve")


def test_optokinetic_state_is_series_highpass_of_the_organ():
    import control

    from mcas.blocks.vestibular import vestibular_model

    oto = control.ss(vestibular_model("OpTNon").otolith.transfer_function())
    aug = on.optokinetic(oto, 2.0)
    for w in (0.01, 0.3, 5.0):
        s = 1j * w
        expect = oto(s) * (2.0 * s / (2.0 * s + 1.0))          # y_o · τ_OK s/(τ_OK s + 1)
        assert complex(np.squeeze(aug(s))) == pytest.approx(complex(np.squeeze(expect)), rel=1e-9)
    # the optokinetic state makes the perceived sustained specific force wash out (zero DC gain)
    assert abs(complex(np.squeeze(aug(1e-9j)))) < 1e-6


def test_F_at_eta_zero_is_the_linear_optimal_feedback():
    prob = on.problem(P)
    F0, _ = solve_shifted_riccati(prob, 0.0, prob.xc_slice)
    assert np.allclose(F0, solve_washout(prob).F, rtol=1e-8, atol=1e-10)


def test_interpolated_F_matches_direct_riccati_at_sampled_eta():
    rng = np.random.default_rng(1)
    err = on.interpolation_error(P, rng.uniform(0.0, P.eta_max, 12))
    assert err < 2e-3
    # on the grid points themselves the table is exact
    table = on.feedback_table(P, 0.0125)
    prob = on.problem(P)
    e = float(table.eta[5])
    F_direct, _ = solve_shifted_riccati(prob, e, prob.xc_slice)
    assert np.allclose(table.at(e)[0], F_direct, rtol=1e-12, atol=1e-12)


def test_larger_eta_gives_stronger_washout_feedback():
    """η rises with platform excursion → stronger feedback on x_c (faster washout, thesis 4.4)."""
    prob = on.problem(P)
    gains = []
    for eta in (0.0, 0.1, 0.5):
        F, _ = solve_shifted_riccati(prob, eta, prob.xc_slice)
        nn = prob.n_noise
        Acl = prob.A[:-nn, :-nn] - prob.B[:-nn] @ F[:, :-nn]
        assert np.linalg.eigvals(Acl).real.max() < 1e-6            # closed loop (marginally) stable
        gains.append(np.linalg.norm(F[:, prob.xc_slice]))
    assert gains[0] < gains[1] < gains[2]


def test_eta_follows_the_simulator_states(s_curve):
    out = on.run(scale(s_curve, 0.4), P)
    eta = out.internals["eta"]
    xc_eta = P.Q2_S * out.S_y ** 2 + P.Q2_v * out.v_y ** 2 + P.Q2_phi * out.phi ** 2
    assert np.allclose(eta, np.minimum(xc_eta, P.eta_max), atol=1e-12)
    assert eta.max() > 0.01 and eta.min() >= 0


def test_run_equals_step(s_curve):
    target = scale(s_curve, 0.4)
    assert_steps_equal_run(on.run(target, P), on.OpTNonStepper(P, s_curve.Ts), target, 800)


def test_riccati_per_step_agrees_with_interpolated_table(s_curve):
    track = get_track("s-curve")
    target = scale(track, 0.4)
    p_exact = dataclasses.replace(P, riccati_per_step=True)
    st = on.OpTNonStepper(p_exact, track.Ts)
    n = 300
    exact = np.array([st.step(f).a_Sy for f in target.f_y[:n]])
    interp = on.run(target, P).a_Sy[:n]
    assert np.abs(exact - interp).max() <= 1e-3 * max(np.abs(exact).max(), 1e-3)


def test_bad_parameters_are_rejected_naming_the_field():
    from mcas.algorithms.base import make_params

    with pytest.raises(McatuneError, match="tau_OK"):
        make_params(on.OpTNonParams, {"tau_OK": 0.0})
    with pytest.raises(McatuneError, match="eta"):
        solve_shifted_riccati(on.problem(P), -1.0)


def test_default_preset_is_well_tuned_at_k_04(s_curve):
    motion = simulate_ride(on.SPEC, P, s_curve, 0.4)
    assert criteria.evaluate(motion, criteria.get_profile("default")).MF >= 14


def test_thesis_preset_loads_and_runs(s_curve):
    th = on.SPEC.preset("thesis")
    assert (th.q2, th.tau_OK) == (20.0, 2.0)
    out = on.run(scale(s_curve, 0.4), th)
    assert np.all(np.isfinite(out.a_Sy)) and np.abs(out.phi).max() > 0
