"""Pouliot's performance indicator (eq. 5.2) and Fischer's good criterion (eq. 5.3-5.13), by hand."""

from __future__ import annotations

import numpy as np
import pytest
from criteria_motion_factory import make_motion, sine_track

from criteria import evaluate, get_profile
from criteria.finite_difference import time_derivative
from criteria.good_criterion import good_criterion, normalized_good_criterion
from criteria.performance_indicator import average_square_error, performance_indicator
from mcas.errors import McatuneError

N1 = 401            # samples t_0 … t_N
N = N1 - 1
TS = 0.01
T = TS * np.arange(N1)
P = get_profile()


def test_perfect_tracking_scores_zero():
    r = evaluate(make_motion(sine_track(N1), k=0.7))
    assert r.performance.lambda1 == pytest.approx(0.0, abs=1e-12)
    assert r.performance.lambda2 == pytest.approx(0.0, abs=1e-12)
    assert r.good.lambda1 == pytest.approx(0.0, abs=1e-12)
    assert r.good.lambda2 == pytest.approx(0.0, abs=1e-12)
    assert all(v == pytest.approx(0.0, abs=1e-12) for v in r.good.partial.values())
    assert r.normalized_good.lambda1 == pytest.approx(0.0, abs=1e-12)


def test_pure_scaling_has_zero_shape_error_and_known_scale_error():
    # scaled target f_V = a·t (k = 0.5 on a ramp 2a·t); simulated 0.8·f_V
    a = 0.3
    m = make_motion(2 * a * T, k=0.5, f_y=0.8 * a * T)
    r = evaluate(m)
    part = r.good.partial
    # eq. 5.6: 1/N Σ_{j=0..N} |0.2·a·t_j| = 0.2·a·Ts·(N+1)/2
    assert part["lambda1f_sc"] == pytest.approx(0.2 * a * TS * N1 / 2, rel=1e-12)
    assert part["lambda1f_sh"] == pytest.approx(0.0, abs=1e-14)
    # rates: d/dt(0.2·a·t) = 0.2·a exactly (central differences are exact on a line)
    assert part["lambda2f_sc"] == pytest.approx(0.2 * a * N1 / N, rel=1e-12)
    assert part["lambda2f_sh"] == pytest.approx(0.0, abs=1e-12)
    # norms (eq. 5.9-5.10): f_norm = a·t_N, ḟ_norm = a
    assert r.good.f_norm == pytest.approx(a * T[-1], rel=1e-12)
    assert r.good.f_dot_norm == pytest.approx(a, rel=1e-12)
    assert r.good.lambda1 == pytest.approx(0.2 * N1 / (2 * N), rel=1e-12)
    assert r.good.lambda2 == pytest.approx(0.2 * N1 / N, rel=1e-12)
    # eq. 5.13: normalised by δ_O (no rotation)
    assert r.normalized_good.lambda1 == pytest.approx(part["lambda1f_sc"] / P.delta_O, rel=1e-12)
    # Pouliot: rms of 0.2·a·t and of 0.2·a, normalised by a_max
    rms = 0.2 * a * np.sqrt(np.mean(T ** 2))
    assert r.performance.lambda1 == pytest.approx(100 * rms / P.a_max, rel=1e-12)
    assert r.performance.lambda2 == pytest.approx(100 * 0.2 * a / P.a_max, rel=1e-12)


def test_rotation_against_a_non_rotating_target_is_all_shape_error():
    w = 0.05
    m = make_motion(sine_track(N1), k=0.5, omega_x=np.full(N1, w))
    r = evaluate(m)
    assert r.good.partial["lambda1w_sh"] == pytest.approx(w * N1 / N, rel=1e-12)
    assert r.good.partial["lambda1w_sc"] == 0.0
    assert r.good.omega_norm == pytest.approx(w, rel=1e-12)
    assert r.good.lambda1 == pytest.approx(N1 / N, rel=1e-12)
    assert r.good.lambda2 == pytest.approx(0.0, abs=1e-12)  # constant: no rate error
    assert r.normalized_good.lambda1 == pytest.approx(w * N1 / N / P.delta_S, rel=1e-12)
    assert r.performance.lambda1 == pytest.approx(100 * w / P.omega_max, rel=1e-12)


def test_omega_norm_as_printed_sums_target_and_simulated_rates():
    # target roll rate w, simulated 0.5·w: scale error 0.5·w, no shape error;
    # eq. 5.11 as printed: ω_norm = max|ω_V + ω_S| = 1.5·w (neither max|ω_S| nor max|ω_V|)
    w = 0.04
    k = 0.5
    m = make_motion(sine_track(N1), k=k, omega_Vx=np.full(N1, w / k), omega_x=np.full(N1, 0.5 * w))
    r = evaluate(m)
    assert r.good.partial["lambda1w_sc"] == pytest.approx(0.5 * w * N1 / N, rel=1e-12)
    assert r.good.partial["lambda1w_sh"] == pytest.approx(0.0, abs=1e-15)
    assert r.good.omega_norm == pytest.approx(1.5 * w, rel=1e-12)
    assert r.good.lambda1 == pytest.approx(N1 / (3 * N), rel=1e-12)


def test_omega_norm_includes_yaw_rate_as_printed():
    w = 0.05
    m = make_motion(sine_track(N1), k=0.5, omega_x=np.full(N1, w), omega_z=np.full(N1, 3 * w))
    r = evaluate(m)
    assert r.good.omega_norm == pytest.approx(3 * w, rel=1e-12)
    assert r.good.lambda1 == pytest.approx(N1 / (3 * N), rel=1e-12)


def test_zero_norm_term_counts_zero():
    zeros = np.zeros((2, 5))
    gc = good_criterion(zeros, np.ones((2, 5)), zeros, zeros, np.zeros(5), 0.1)
    assert gc.f_norm == 0.0 and gc.lambda1 == 0.0
    assert gc.partial["lambda1f_sh"] == pytest.approx(np.sqrt(2) * 5 / 4, rel=1e-12)


def test_normalized_good_criterion_weights():
    gc = good_criterion(np.ones((1, 4)), 0.5 * np.ones((1, 4)), np.zeros((1, 4)), 0.2 * np.ones((1, 4)),
                        np.zeros(4), 0.1)
    ngc = normalized_good_criterion(gc, delta_O=0.5, delta_S=0.1)
    # λ*_1f = 1/3·4·0.5, λ*_1ω = 1/3·4·0.2
    assert ngc.lambda1 == pytest.approx((4 / 3 * 0.5) / 0.5 + (4 / 3 * 0.2) / 0.1, rel=1e-12)
    assert ngc.lambda2 == pytest.approx(0.0, abs=1e-12)


def test_pouliot_error_measure_rms_versus_mse():
    d = 0.3
    e = np.vstack((np.full(N1, d), np.zeros(N1)))
    assert average_square_error(e, "rms") == pytest.approx(d, rel=1e-12)
    assert average_square_error(e, "mse") == pytest.approx(d * d, rel=1e-12)
    m = make_motion(sine_track(N1), k=0.5, f_x=np.full(N1, d))
    rms = evaluate(m).performance
    mse = evaluate(m, P.with_overrides(pi_error_measure="mse")).performance
    assert rms.lambda1f == pytest.approx(d) and mse.lambda1f == pytest.approx(d * d)
    assert rms.lambda1 == pytest.approx(100 * d / P.a_max, rel=1e-12)
    with pytest.raises(McatuneError, match="pi_error_measure"):
        average_square_error(e, "mae")


def test_performance_indicator_normalisers():
    pi = performance_indicator(np.ones((1, 5)), np.zeros((1, 5)), np.zeros((1, 5)), np.full((1, 5), 0.1),
                               0.1, a_max=2.0, omega_max=0.5)
    assert pi.lambda1 == pytest.approx(100 * (1.0 / 2.0 + 0.1 / 0.5), rel=1e-12)
    assert pi.lambda2 == pytest.approx(0.0, abs=1e-12)


def test_finite_difference_schemes():
    x = T ** 2
    np.testing.assert_allclose(time_derivative(x, TS, "central2"), 2 * T, atol=1e-10)
    backward = time_derivative(x, TS, "backward1")
    np.testing.assert_allclose(backward[1:], 2 * T[1:] - TS, atol=1e-10)
    assert backward[0] == backward[1]
    edge1 = time_derivative(x, TS, "central2-edge1")
    np.testing.assert_allclose(edge1[1:-1], 2 * T[1:-1], atol=1e-10)
    assert edge1[0] == pytest.approx(TS, rel=1e-9)  # forward difference at the start
    with pytest.raises(McatuneError, match="derivative_scheme"):
        time_derivative(x, TS, "spline")


def test_derivative_scheme_changes_rate_measures_only():
    m = make_motion(sine_track(N1), k=0.5, f_y=0.5 * sine_track(N1) ** 3 / 4)
    central = evaluate(m)
    backward = evaluate(m, P.with_overrides(derivative_scheme="backward1"))
    assert central.good.lambda1 == backward.good.lambda1
    assert central.good.lambda2 != backward.good.lambda2
    assert central.MF == backward.MF
