"""exMPCFK (thesis 4.6.2) and MPC* (4.6.1): constraints, braking law, run/step, explicit == online, MF."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from stepping import assert_steps_equal_run

import criteria
from mcas.algorithms import exmpcfk as fk
from mcas.algorithms import mpc
from mcas.algorithms.base import make_params
from mcas.errors import McatuneError
from mcas.motion import G, scale
from mcas.pipeline import simulate_ride
from mcas.tracks import get_track
from mcas.tracks.track import Track

TOL = 1e-9


@pytest.fixture(scope="module")
def s_curve():
    return get_track("s-curve")


def sustained(f: float, seconds: float = 40.0, Ts: float = 0.0125) -> Track:
    """A large lateral specific force held for ``seconds`` (drives the platform to its limits)."""
    t = np.arange(int(round(seconds / Ts))) * Ts
    f_y = np.where(t > 0.5, f, 0.0)
    return Track(name="sustained", t=t, f_y=f_y, omega_x=np.zeros_like(t), omega_z=np.zeros_like(t))


def omega_dot(out, Ts):
    return np.diff(out.phi_dot) / Ts


# ---------------------------------------------------------------- exMPCFK
@pytest.mark.parametrize("f", [0.0, 1.0, 6.0, -9.0])
def test_exmpcfk_constraints_hold_on_any_run(s_curve, f):
    p = fk.ExMPCFKParams()
    track = s_curve if f == 0.0 else sustained(f)
    out = fk.run(scale(track, 0.4 if f == 0.0 else 1.0), p)
    # S_y, φ between MPC samples: held input → a parabola; a small overshoot between samples is bounded
    assert np.abs(out.S_y).max() <= p.S_max + 1e-6
    assert np.abs(out.phi).max() <= p.phi_max + 1e-6
    assert np.abs(out.phi_dot).max() <= p.omega_max + TOL          # linear between samples: exact
    assert np.abs(out.internals["omega_dot"]).max() <= p.omega_dot_max + TOL
    assert np.abs(omega_dot(out, track.Ts)).max() <= p.omega_dot_max + 1e-6
    assert np.abs(out.a_Sy).max() <= p.a_max + TOL
    assert np.abs(out.v_y).max() <= p.v_max + TOL


def test_exmpcfk_braking_law_keeps_platform_in_box_under_large_sustained_input():
    p = fk.ExMPCFKParams(S_max=2.0, phi_max=0.2)
    out = fk.run(scale(sustained(8.0), 1.0), p)
    k = out.internals["mpc_step"] == 1
    S, v, a = out.S_y[k], out.v_y[k], out.a_Sy[k]
    phi, w, wd = out.phi[k], out.phi_dot[k], out.internals["omega_dot"][k]
    brake_S = S + p.c_v * p.t1 * v + 0.5 * p.c_u * p.t1 ** 2 * a
    brake_phi = phi + p.c_v * p.t2 * w + 0.5 * p.c_u * p.t2 ** 2 * wd
    assert np.abs(brake_S).max() <= p.S_max + TOL
    assert np.abs(brake_phi).max() <= p.phi_max + TOL
    # the platform has been pushed to its limits, not simply kept still
    assert np.abs(out.S_y).max() > 0.5 * p.S_max and np.abs(out.phi).max() > 0.9 * p.phi_max
    assert np.abs(out.S_y).max() <= p.S_max + 1e-6 and np.abs(out.phi).max() <= p.phi_max + 1e-6
    # sustained specific force is reproduced by tilt, limited at φ_max: f → g·sin(φ_max) region
    assert out.phi[-1] == pytest.approx(p.phi_max, abs=0.02)


def test_exmpcfk_model_is_exact_held_input_double_integrator():
    A, B, C, D = fk.model(0.125)
    x = np.array([0.1, 0.2, 0.01, 0.02, 0.5])
    u = np.array([0.3, -0.1])
    S, v, phi, w = fk._fine(x, u, 0.125)
    xn = A @ x + B @ u
    assert np.allclose(xn[:4], [S, v, phi, w], atol=1e-15)
    y = C @ x + D @ u
    assert y[2] == pytest.approx(u[0] + G * x[2] - x[4])                  # f_Sy − y_ref (eq. 4.75, 4.85)


def test_exmpcfk_run_equals_step(s_curve):
    p = fk.ExMPCFKParams()
    target = scale(s_curve, 0.4)
    st = fk.ExMPCFKStepper(p, s_curve.Ts)
    steps = assert_steps_equal_run(fk.run(target, p), st, target, 900)
    st.reset()
    again = [st.step(f) for f in target.f_y[:50]]
    assert [s.phi for s in again] == [s.phi for s in steps[:50]]


def test_exmpcfk_explicit_equals_online_along_a_trajectory(s_curve):
    for module in ("ppopt", "cvxopt"):  # the [explicit] extra, not part of [test]
        pytest.importorskip(module, reason="the explicit exMPCFK controller needs pip install '.[explicit]'")
    p = fk.ExMPCFKParams(N=2)
    target = scale(s_curve, 0.4)
    online = fk.run(target, p)
    explicit = fk.run(target, dataclasses.replace(p, explicit=True))
    ctrl = fk.explicit_controller(dataclasses.replace(p, explicit=True))
    assert ctrl.n_regions > 10 and ctrl.build_time_s > 0
    assert np.abs(online.a_Sy).max() > 0.05                   # a non-trivial trajectory
    for name in ("a_Sy", "phi", "phi_dot", "S_y"):
        assert np.abs(getattr(explicit, name) - getattr(online, name)).max() <= 1e-8


def test_exmpcfk_bad_parameters_name_the_field(s_curve):
    with pytest.raises(McatuneError, match="N"):
        fk.run(scale(s_curve, 0.4), fk.ExMPCFKParams(N=2.5))
    with pytest.raises(McatuneError, match="T_mpc"):
        fk.run(scale(s_curve, 0.4), fk.ExMPCFKParams(T_mpc=0.13))
    with pytest.raises(McatuneError, match="q_y3"):
        make_params(fk.ExMPCFKParams, {"q_y3": -1.0})
    with pytest.raises(McatuneError, match="r1"):
        fk.build_qp(fk.ExMPCFKParams(r1=0.0))


@pytest.mark.parametrize(("T_mpc", "Ts", "ratio"), [
    (0.125, 0.0125, 10), (0.125, 0.125, 1), (0.12, 0.01, 12),
    (0.125, 0.004, None), (0.125, 0.01, None), (0.01, 0.0125, None)])
def test_oversampling_is_a_whole_number_of_track_samples(T_mpc, Ts, ratio):
    import re

    from mcas.blocks.linear_mpc import oversampling

    if ratio is not None:
        assert oversampling(T_mpc, Ts, "X.T_mpc") == ratio
        return
    with pytest.raises(McatuneError, match=r"^X\.T_mpc: ") as err:
        oversampling(T_mpc, Ts, "X.T_mpc")
    found = re.search(r"nearest are ([0-9.e-]+) s(?: or ([0-9.e-]+) s)?", str(err.value))
    nearest = [float(v) for v in found.groups() if v]
    assert all(abs(v / Ts - round(v / Ts)) < 1e-6 and v >= Ts * (1 - 1e-9) for v in nearest)  # admissible
    assert min(abs(v - T_mpc) for v in nearest) < Ts


def test_mpc_on_a_100_hz_ride_needs_a_matching_t_mpc():
    track = sustained(1.0, seconds=6.0, Ts=0.01)
    with pytest.raises(mpc.MPCParamError, match=r"MPC\.T_mpc: 0\.125 s .* nearest are 0\.12 s or 0\.13 s"):
        mpc.run(scale(track, 0.4), mpc.MPCParams())
    with pytest.raises(fk.ExMPCFKParamError, match=r"exMPCFK\.T_mpc: .* 0\.12 s or 0\.13 s"):
        fk.run(scale(track, 0.4), fk.ExMPCFKParams())
    out = mpc.run(scale(track, 0.4), mpc.MPCParams(T_mpc=0.12))
    assert np.all(np.isfinite(out.a_Sy)) and out.t.size == track.t.size


# ---------------------------------------------------------------- MPC*
def test_mpc_model_vestibular_and_tilt_physics():
    p = mpc.MPCParams()
    A, B, C = mpc.model(p)
    from mcas.blocks.vestibular import vestibular_model

    oto = vestibular_model("OpRN").otolith
    # DC gain u2 → sensed specific force = G_O·A0/B0 (u2 → f through the lag has gain 1);
    # the state is not asymptotically stable (S_y, v integrate), so use the subsystem x1, x2.
    sub = np.ix_([0, 1], [0, 1])
    dc = -C[0, [0, 1]] @ np.linalg.solve(A[sub], B[[0, 1], 1])
    assert dc == pytest.approx(oto.G_O * oto.A0 / oto.B0)
    # canal washes out: no DC response of ω̂ to a constant tilt rate
    sub = np.ix_([2, 6, 7], [2, 6, 7])
    assert -np.linalg.solve(A[sub], B[[2, 6, 7], 0])[1] == pytest.approx(0.0, abs=1e-12)
    # a_Sy = f − g φ (eq. 4.75): v̇ row
    assert A[4, 1] == 1.0 and A[4, 3] == pytest.approx(-G)


@pytest.mark.parametrize("f", [0.0, 6.0])
def test_mpc_constraints_hold(s_curve, f):
    p = mpc.MPCParams()
    track = s_curve if f == 0.0 else sustained(f, 30.0)
    out = mpc.run(scale(track, 0.4 if f == 0.0 else 1.0), p)
    assert np.abs(out.S_y).max() <= p.S_max + 1e-6
    assert np.abs(out.v_y).max() <= p.v_max + 1e-6
    assert np.abs(out.phi).max() <= p.phi_max + 1e-6
    assert np.abs(out.phi_dot).max() <= p.omega_max + TOL          # first-order lag: extremes at samples
    assert np.abs(out.internals["omega_dot"]).max() <= p.omega_dot_max + TOL
    du = np.diff(out.internals["u1"][:: 10])
    assert np.abs(du).max() <= p.du1_max + TOL


def test_mpc_run_equals_step(s_curve):
    p = mpc.MPCParams()
    target = scale(s_curve, 0.4)
    assert_steps_equal_run(mpc.run(target, p), mpc.MPCStepper(p, s_curve.Ts), target, 700)


def test_mpc_bad_parameters_name_the_field(s_curve):
    with pytest.raises(McatuneError, match="Nc"):
        mpc.build_qp(mpc.MPCParams(Np=3, Nc=4))
    with pytest.raises(McatuneError, match="Np"):
        mpc.build_qp(mpc.MPCParams(Np=3.5))
    with pytest.raises(McatuneError, match="T_mpc"):
        mpc.run(scale(s_curve, 0.4), mpc.MPCParams(T_mpc=0.03))


def test_mpc_held_transitions_are_the_zoh_over_m_samples():
    from mcas.blocks.lq_tracking import discretise_zoh

    p = mpc.MPCParams()
    A, B, _ = mpc.model(p)
    _, Phi, Gam = mpc.build_qp(p, 0.0125)
    assert Phi.shape == (11, 8, 8) and Gam.shape == (11, 8, 2)
    for m in range(11):
        Ad, Bd = discretise_zoh(A, B, m * 0.0125)
        assert np.allclose(Phi[m], Ad, rtol=0, atol=1e-13) and np.allclose(Gam[m], Bd, rtol=0, atol=1e-13)


def test_condensed_prediction_and_qp_terms_equal_the_numpy_products():
    from mcas.blocks.linear_mpc import ParametricQP, Prediction

    rng = np.random.default_rng(3)
    A, B = rng.normal(size=(5, 5)) * 0.4, rng.normal(size=(5, 2))
    A[1, 3] = 0.0
    N, Nc = 6, 3
    pred = Prediction.build(A, B, N, Nc, n_extra=2)
    Xu, Xt = np.zeros((5, 6)), np.hstack([np.eye(5), np.zeros((5, 2))])
    for i in range(N):
        assert np.allclose(pred.Xu[i], Xu, atol=1e-14) and np.allclose(pred.Xt[i], Xt, atol=1e-14)
        Xu, Xt = A @ Xu + B @ pred.Uu[i], A @ Xt
    Cx, Du, Et = rng.normal(size=(3, 5)), rng.normal(size=(3, 2)), rng.normal(size=(3, 7))
    M, L = pred.signal(range(1, N), Cx=Cx, Du=Du, Et=Et)
    for s, i in enumerate(range(1, N)):
        assert np.allclose(M[3 * s:3 * s + 3], Cx @ pred.Xu[i] + Du @ pred.Uu[i], atol=1e-14)
        assert np.allclose(L[3 * s:3 * s + 3], Cx @ pred.Xt[i] + Et, atol=1e-14)
    Mn, Ln = pred.signal([N], Cx=Cx)
    assert np.allclose(Mn, Cx @ pred.Xu[N], atol=1e-14) and np.allclose(Ln, Cx @ pred.Xt[N], atol=1e-14)
    with pytest.raises(ValueError, match="beyond the horizon"):
        pred.signal([N], Du=Du)
    with pytest.raises(ValueError, match="steps must lie in"):
        pred.signal([N + 1], Cx=Cx)
    w = rng.uniform(0.5, 2.0, size=M.shape[0])
    Mi, Li = pred.input_increments(slice(5, 7))
    qp = ParametricQP.from_terms([(M, L, w), (Mi, Li, 0.3)], [(M, L, -1.0, 1.0), (Mi, Li, -w[:6], w[:6])])
    H = 2 * M.T @ (w[:, None] * M) + 2 * 0.3 * Mi.T @ Mi
    F = 2 * M.T @ (w[:, None] * L) + 2 * 0.3 * Mi.T @ Li
    assert np.allclose(qp.H, H, atol=1e-13) and np.allclose(qp.F, F, atol=1e-13)
    assert np.array_equal(qp.A, np.vstack([M, Mi])) and np.array_equal(qp.L, np.vstack([L, Li]))
    assert np.array_equal(qp.hi, np.concatenate([np.ones(M.shape[0]), w[:6]]))
    assert np.array_equal(qp.lo, -qp.hi)


def test_online_qp_shortcuts_equal_a_cold_daqp_solve_along_a_path():
    """Interior minimiser and the held active set (``held_active_set``) give DAQP's answer."""
    from mcas.blocks.linear_mpc import INTERIOR_MARGIN, OnlineQP, interior_solution

    qp = fk.build_qp(fk.ExMPCFKParams())
    ctrl = OnlineQP(qp)
    t = np.linspace(0.0, 6.0, 400)
    thetas = np.stack([8.0 * np.sin(t), 2.5 * np.cos(t), 0.3 * np.sin(2 * t), 0.06 * np.cos(3 * t),
                       4.0 * np.sin(0.5 * t)], axis=1)
    held = 0
    for th in thetas:
        interior = interior_solution(*ctrl.interior_data, th, INTERIOR_MARGIN, np.empty(qp.n_U),
                                     np.empty(qp.A.shape[0]))
        before = ctrl.iterations
        U = ctrl.solve(th)
        held += not interior and ctrl.iterations == before
        assert np.abs(U - OnlineQP(qp).solve_qp(th)).max() <= 1e-9
    assert held >= 100          # most constrained steps of this path keep their active set


def test_mpc_sensed_reference_is_the_otolith_filter_kept_read_only(s_curve):
    target = scale(s_curve, 0.4)
    f_hat_V = mpc.sensed_reference(target.f_y, target.Ts)
    assert np.array_equal(f_hat_V, mpc.reference_otolith(target.Ts).run(target.f_y[:, None])[:, 0])
    assert mpc.sensed_reference(target.f_y.copy(), target.Ts) is f_hat_V and not f_hat_V.flags.writeable
    other = mpc.sensed_reference(0.5 * target.f_y, target.Ts)
    assert np.allclose(other, 0.5 * f_hat_V, atol=1e-12) and other is not f_hat_V


# ---------------------------------------------------------------- criteria
@pytest.mark.parametrize("spec", [fk.SPEC, mpc.SPEC], ids=lambda s: s.name)
def test_default_preset_is_well_tuned_at_k_04(s_curve, spec):
    motion = simulate_ride(spec, spec.params_type(), s_curve, 0.4)
    report = criteria.evaluate(motion, criteria.get_profile("default"))
    assert report.MF >= 14


def test_thesis_presets_load():
    th = fk.SPEC.preset("thesis")
    assert (th.q_y3, th.S_max, th.c_u, th.N) == (79.0, 10.86, 0.45, 4.0)
    assert mpc.SPEC.preset("thesis").S_max == 10.86
