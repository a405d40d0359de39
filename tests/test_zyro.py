"""ZyRo: exact discrete LQ tracking (eq. 4.68-4.74)."""

import dataclasses

import control
import numpy as np
import pytest

from mcas.algorithms.zyro import ZyRoParams, model, run
from mcas.blocks.lq_tracking import discretise_zoh, solve_lq_tracking, solve_lq_tracking_kkt
from mcas.errors import McatuneError
from mcas.motion import G, scale
from mcas.tracks.s_curve import s_curve


def test_kkt_solution_equals_riccati_recursion():
    rng = np.random.default_rng(3)
    p = ZyRoParams(q1=5.0, q2=0.3, r1=0.1, r2=2.0)
    A, B, C = model(p)
    Ad, Bd = discretise_zoh(A, B, 0.05)
    r = np.column_stack((rng.normal(size=300), np.zeros(300)))
    x0 = rng.normal(size=5)
    Q, R = np.diag([p.q1, p.q2]), np.diag([p.r1, p.r2])
    a = solve_lq_tracking(Ad, Bd, C, Q, R, r, x0)
    b = solve_lq_tracking_kkt(Ad, Bd, C, Q, R, r, x0)
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
    np.testing.assert_allclose(a.u, b.u, atol=1e-9)
    # optimality: perturbing u raises the cost
    def cost(u):
        x = [x0]
        for k in range(len(u)):
            x.append(Ad @ x[-1] + Bd @ u[k])
        y = np.array(x[1:]) @ C.T - r
        return np.einsum("ij,jk,ik->", y, Q, y) + np.einsum("ij,jk,ik->", u, R, u)
    base = cost(a.u)
    for _ in range(3):
        assert cost(a.u + 1e-3 * rng.normal(size=a.u.shape)) > base


def test_zoh_discretisation_matches_model_dynamics():
    A, B, _ = model(ZyRoParams())
    Ad, Bd = discretise_zoh(A, B, 0.0125)
    # a_Sy = f_Sy − g·φ: the v_y row integrates x3 − g·x4 (eq. 4.68)
    assert A[1, 2] == 1 and A[1, 3] == -G
    ref = control.c2d(control.ss(A, B, np.eye(5), 0), 0.0125, method="zoh")
    np.testing.assert_allclose(Ad, ref.A, atol=1e-12)
    np.testing.assert_allclose(Bd, ref.B, atol=1e-12)
    # the PT1 lags map to exp(−γ·Ts) and exp(−c·Ts)
    assert Ad[2, 2] == pytest.approx(np.exp(-20.0 * 0.0125))
    assert Ad[4, 4] == pytest.approx(np.exp(-1.25 * 0.0125))


def test_zyro_tracks_target_closely_for_large_q1():
    target = scale(s_curve(), 0.4)
    lo = run(target, dataclasses.replace(ZyRoParams(), q1=1.0))
    hi = run(target, dataclasses.replace(ZyRoParams(), q1=1e3))
    def err(out):
        return np.abs(out.a_Sy + G * np.sin(out.phi) - target.f_y).max()
    assert err(hi) < 0.02 < err(lo)


def test_zyro_washout_ends_near_neutral():
    target = scale(s_curve(), 0.4)
    out = run(target, ZyRoParams())
    assert abs(out.S_y[-1]) < 0.05 and abs(out.phi[-1]) < 0.01 and abs(out.v_y[-1]) < 0.05
    # a larger washout weight q2 pulls the platform in harder
    tight = run(target, dataclasses.replace(ZyRoParams(), q2=50.0))
    assert np.abs(tight.S_y).max() < np.abs(out.S_y).max()


def test_zyro_output_consistent_with_states():
    target = scale(s_curve(), 0.5)
    out = run(target, ZyRoParams())
    Ts = target.Ts
    # v_y integrates a_Sy (trapezoid error of the ZOH model only)
    np.testing.assert_allclose(np.diff(out.v_y), Ts * 0.5 * (out.a_Sy[1:] + out.a_Sy[:-1]), atol=2e-5)
    np.testing.assert_allclose(np.diff(out.phi) / Ts, 0.5 * (out.phi_dot[1:] + out.phi_dot[:-1]), atol=2e-4)
    assert out.S_y[0] == 0 and out.phi[0] == 0


@pytest.mark.parametrize("field", ["q1", "r2", "gamma"])
def test_zyro_rejects_bad_parameters(field):
    from mcas.algorithms.base import make_params
    with pytest.raises(McatuneError, match=field):
        make_params(ZyRoParams, {field: float("nan")})
    with pytest.raises(McatuneError, match=field):
        make_params(ZyRoParams, {field: -1.0})
