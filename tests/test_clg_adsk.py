"""CLG and ADSK (thesis 4.1.2, 4.2.2): cylindrical washout physics, adaptation, run/step, MF."""

import dataclasses

import control
import numpy as np
import pytest

import criteria
from mcas.algorithms import adsk, clg
from mcas.algorithms.base import make_params
from mcas.blocks.filters import DiscreteFilter, highpass_2nd
from mcas.errors import McatuneError
from mcas.motion import G, scale
from mcas.pipeline import simulate_ride
from mcas.plant.profile import PlantProfile
from mcas.tracks.s_curve import s_curve
from mcas.tracks.track import track_from_lateral_acceleration

TS = 0.0125
R0, Z0 = PlantProfile().head_radius, PlantProfile().head_height


@pytest.fixture(scope="module")
def track():
    return s_curve()


@pytest.fixture(scope="module")
def clg_out(track):
    return clg.run(scale(track, 0.4), clg.CLGParams())


@pytest.fixture(scope="module")
def adsk_out(track):
    return adsk.run(scale(track, 0.4), adsk.ADSKParams())


def _extended(track, seconds):
    """The track followed by ``seconds`` of straight (no lateral acceleration)."""
    n = int(round(seconds / TS))
    t = np.arange(track.t.size + n) * TS
    return track_from_lateral_acceleration("extended", t, np.concatenate((track.f_y, np.zeros(n))), v=3.6)


def test_clg_radius_and_height_nearly_constant(clg_out):
    cyl = clg_out.cylindrical
    assert np.max(np.abs(cyl.R - R0)) < 0.005  # m: the R channel keeps the circle (thesis 4.1.2)
    assert np.max(np.abs(cyl.z - Z0)) < 0.01
    assert np.max(np.abs(cyl.alpha)) > 0.3  # while the α channel does move the cabin
    # the R and z channels are not dead: the tilted cabin feeds them a little
    assert np.max(np.abs(cyl.z - Z0)) > 1e-5


def test_clg_head_moves_tangentially_with_the_highpass_acceleration(clg_out):
    cyl = clg_out.cylindrical
    np.testing.assert_allclose(clg_out.a_Sy, cyl.R * cyl.alpha_ddot + 2 * cyl.R_dot * cyl.alpha_dot,
                               atol=1e-12)  # e_α part of eq. 4.7
    # α̇ is the trapezoidal integral of α̈ (and α of α̇): the plant receives consistent derivatives
    np.testing.assert_allclose(np.diff(cyl.alpha_dot), 0.5 * TS * (cyl.alpha_ddot[1:] + cyl.alpha_ddot[:-1]),
                               atol=1e-12)
    np.testing.assert_allclose(np.diff(cyl.alpha), 0.5 * TS * (cyl.alpha_dot[1:] + cyl.alpha_dot[:-1]),
                               atol=1e-12)


@pytest.mark.parametrize("mca,params", [(clg, clg.CLGParams()), (adsk, adsk.ADSKParams())])
def test_washout_to_neutral_after_the_ride(track, mca, params):
    out = mca.run(scale(_extended(track, 150.0), 0.4), params)
    cyl = out.cylindrical
    assert abs(cyl.alpha[-1]) < 0.02 * np.max(np.abs(cyl.alpha))
    assert abs(cyl.alpha_dot[-1]) < 1e-3
    assert abs(out.phi[-1]) < 1e-4 and abs(cyl.theta[-1]) < 1e-4
    assert abs(cyl.R[-1] - R0) < 1e-4 and abs(cyl.z[-1] - Z0) < 1e-4


def test_clg_sustained_lateral_force_is_carried_by_tilt():
    t = np.arange(0.0, 150.0, TS)
    a = np.where(t > 1.0, 0.8, 0.0)
    out = clg.run(scale(track_from_lateral_acceleration("step", t, a, v=3.6), 1.0), clg.CLGParams())
    cyl = out.cylindrical
    # eq. 3.8: f_y = a_y + g·cosθ·sinφ → the whole 0.8 m/s² from gravity, nothing from translation
    assert G * np.cos(cyl.theta[-1]) * np.sin(out.phi[-1]) == pytest.approx(0.8, abs=2e-3)
    assert abs(out.a_Sy[-1]) < 2e-3
    assert abs(cyl.alpha_dot[-1]) < 0.02 and abs(cyl.theta[-1]) < 1e-3  # no sustained circling


def test_clg_pitch_compensates_the_centripetal_acceleration(track, clg_out):
    cyl = clg_out.cylindrical
    assert np.all(cyl.theta <= 1e-12)  # always tilted backwards against −Rα̇² (eq. 4.8, 4.11)
    theta_star = -np.arcsin(cyl.R * cyl.alpha_dot**2 / G)
    assert np.max(np.abs(cyl.theta - theta_star)) < 0.2 * np.max(np.abs(theta_star))
    motion = simulate_ride(clg.SPEC, clg.CLGParams(), track, 0.4)
    centripetal = R0 * cyl.alpha_dot**2
    assert np.max(np.abs(motion.f_x)) < 0.25 * np.max(centripetal)  # the felt surge is mostly removed


@pytest.mark.parametrize("mca,params", [(clg, clg.CLGParams()), (adsk, adsk.ADSKParams())])
def test_tilt_rate_limits_never_exceeded(track, mca, params):
    out = mca.run(scale(track, 1.0), params)  # k = 1: pure tilt would need 12°/s
    roll = np.abs(np.diff(out.internals["phi_lm"], prepend=0.0)) / TS
    pitch = np.abs(np.diff(out.cylindrical.theta, prepend=0.0)) / TS
    assert roll.max() <= params.roll_rate_limit * (1 + 1e-12)
    assert pitch.max() <= params.pitch_rate_limit * (1 + 1e-12)
    assert roll.max() == pytest.approx(params.roll_rate_limit, rel=1e-9)  # the limiter did engage
    unlimited = np.abs(np.diff(out.internals["phi_T"])) / TS
    assert unlimited.max() > params.roll_rate_limit


@pytest.mark.parametrize("k,wn,zeta,wb", [(1.0, 0.03, 1.4, 0.9), (0.9, 0.6, 1.0, 20.0), (0.5, 0.2, 0.7, 0.3)])
def test_lpa_plus_hpa_is_one(k, wn, zeta, wb):
    hp, lp = clg.channel_highpass(k, wn, zeta, wb), clg.channel_lowpass(k, wn, zeta, wb)
    assert abs(hp.dcgain()) < 1e-12 and lp.dcgain() == pytest.approx(1.0, abs=1e-12)
    w = np.logspace(-3, 2, 40)
    np.testing.assert_allclose(hp(1j * w) + lp(1j * w), np.ones_like(w), atol=1e-9)
    dh, dl = DiscreteFilter.bilinear(hp, TS), DiscreteFilter.bilinear(lp, TS)
    # discrete DC: HPa has its zeros at z = 1 (Σb = 0), LPa passes z = 1 unchanged (Σb = Σa)
    assert abs(sum(dh.b)) < 1e-12 and sum(dl.b) == pytest.approx(sum(dl.a), abs=1e-12)
    u = np.random.default_rng(1).normal(size=500)
    np.testing.assert_allclose(dh.run(u) + dl.run(u), u, atol=1e-9)


def test_hp2_trapezoid_step_equals_bilinear_filter_then_trapezoid():
    """With fixed parameters the (time-varying capable) HP₂ recursion is the Tustin HP₂ filter."""
    K, zeta, wn = 0.8, 0.9, 0.4
    u = np.random.default_rng(2).normal(size=400)
    s = v = a = 0.0
    rows = []
    for x in u:
        s, v, a = clg.hp2_trapezoid_step(s, v, a, x, K, zeta, wn, TS / 2)
        rows.append((s, v, a))
    s_, v_, a_ = np.array(rows).T
    ref = DiscreteFilter.bilinear(K * highpass_2nd(wn, zeta), TS).run(u)
    np.testing.assert_allclose(a_, ref, atol=1e-12)


@pytest.mark.parametrize("wb", [0.01, 0.9, 20.0])
def test_first_order_highpass_is_the_bilinear_filter(wb):
    ref = DiscreteFilter.bilinear(control.tf([1.0, 0.0], [1.0, wb]), TS)
    np.testing.assert_allclose(clg.first_order_highpass(wb, TS), (ref.b[0], ref.b[1], ref.a[1]), atol=1e-14)


def test_clg_run_equals_step(track):
    tr = dataclasses.replace(track, omega_x=0.05 * np.sin(0.5 * track.t))  # exercise the HPω channel too
    target = scale(tr, 0.6)
    p = clg.CLGParams()
    out = clg.run(target, p)
    st = clg.CLGStepper(p, TS)
    for _ in range(2):  # reset() restores the initial state
        st.reset()
        steps = [st.step(f, w) for f, w in zip(target.f_y, target.omega_x, strict=True)]
        for name in ("a_Sy", "phi", "phi_dot"):
            np.testing.assert_allclose([getattr(s, name) for s in steps], getattr(out, name),
                                       atol=1e-12, rtol=0)
    cyl = out.cylindrical
    np.testing.assert_allclose(st.last[:4], [cyl.R[-1], cyl.R_dot[-1], cyl.R_ddot[-1], cyl.alpha[-1]],
                               atol=1e-12)


def test_adsk_run_equals_step(track):
    target = scale(track, 0.4)
    p = adsk.ADSKParams()
    out = adsk.run(target, p)
    st = adsk.ADSKStepper(p, TS)
    for _ in range(2):
        st.reset()
        steps = [st.step(f, w) for f, w in zip(target.f_y, target.omega_x, strict=True)]
        for name in ("a_Sy", "phi", "phi_dot"):
            np.testing.assert_allclose([getattr(s, name) for s in steps], getattr(out, name),
                                       atol=1e-12, rtol=0)
    assert st.last[1:4] == pytest.approx((out.internals["K"][-1], out.internals["zeta"][-1],
                                          out.internals["omega_n"][-1]), abs=1e-12)


def test_adsk_frozen_is_clg(track):
    p = adsk.ADSKParams(adapt_step=0.0)
    a = adsk.run(scale(track, 0.4), p)
    c = clg.run(scale(track, 0.4), clg.CLGParams(**{f.name: getattr(p, f.name)
                                                     for f in dataclasses.fields(clg.CLGParams)}))
    for name in ("K", "zeta", "omega_n"):
        assert np.ptp(a.internals[name]) == 0.0
    np.testing.assert_allclose(a.phi, c.phi, atol=1e-8)
    np.testing.assert_allclose(a.cylindrical.alpha, c.cylindrical.alpha, atol=1e-8)


def test_adsk_adapted_parameters_stay_within_bounds(track):
    p = adsk.ADSKParams()
    out = adsk.run(scale(track, 0.6), p)
    for name in adsk.ADAPTED:
        hist = out.internals[name]
        assert np.all(hist >= getattr(p, f"{name}_min")) and np.all(hist <= getattr(p, f"{name}_max"))
    assert any(np.ptp(out.internals[name]) > 0 for name in adsk.ADAPTED)  # it does adapt
    # tight bounds are hit and respected
    tight = dataclasses.replace(p, omega_n_min=p.alpha_omega_n, omega_n_max=p.alpha_omega_n * 1.01,
                                K_min=p.alpha_k * 0.99 if p.alpha_k > 0 else 0.0, K_max=p.alpha_k)
    hist = adsk.run(scale(track, 0.6), tight).internals
    assert hist["omega_n"].max() <= tight.omega_n_max and hist["omega_n"].min() >= tight.omega_n_min
    assert hist["K"].max() <= tight.K_max and hist["K"].min() >= tight.K_min
    assert hist["omega_n"].max() == tight.omega_n_max or hist["omega_n"].min() == tight.omega_n_min


def test_adsk_adaptation_lowers_its_own_cost(track, adsk_out):
    frozen = adsk.run(scale(track, 0.4), adsk.ADSKParams(adapt_step=0.0))
    assert adsk_out.internals["J_ADSK"].sum() < frozen.internals["J_ADSK"].sum()


def test_adsk_returns_to_initial_parameters_without_motion():
    t = np.arange(0.0, 20.0, TS)
    out = adsk.run(scale(track_from_lateral_acceleration("still", t, np.zeros_like(t), v=3.6), 1.0),
                   adsk.ADSKParams())
    p = adsk.ADSKParams()
    for name, init in (("K", p.alpha_k), ("zeta", p.alpha_zeta), ("omega_n", p.alpha_omega_n)):
        np.testing.assert_allclose(out.internals[name], init, atol=0)
    assert np.all(out.phi == 0.0) and np.all(out.cylindrical.alpha == 0.0)


def test_bad_parameters_are_rejected_naming_the_field():
    with pytest.raises(McatuneError, match="alpha_zeta"):
        make_params(clg.CLGParams, {"alpha_zeta": -1.0})
    with pytest.raises(McatuneError, match="roll_rate_limit"):
        make_params(clg.CLGParams, {"roll_rate_limit": 0.0})
    with pytest.raises(McatuneError, match="alpha_omega_n"):
        make_params(adsk.ADSKParams, {"alpha_omega_n": 5.0})  # initial value outside [ω_n,min, ω_n,max]
    with pytest.raises(McatuneError, match="K_min"):
        make_params(adsk.ADSKParams, {"K_min": 1.0, "K_max": 0.9})
    with pytest.raises(McatuneError, match="adapt_step"):
        make_params(adsk.ADSKParams, {"adapt_step": 2.0})
    with pytest.raises(McatuneError, match="R0"):
        clg.run(scale(s_curve(), 0.4), clg.CLGParams(), plant=PlantProfile(ee_initial=(-0.35, 0.0, 2.292)))


def test_thesis_presets():
    th = clg.SPEC.preset("thesis")  # Tab. B.4
    assert (th.alpha_omega_n, th.alpha_zeta, th.alpha_omega_b) == (0.03, 1.4, 0.9)
    assert (th.R_omega_n, th.R_zeta, th.R_omega_b) == (0.6, 1.0, 20.0)
    ta = adsk.SPEC.preset("thesis")  # Tab. B.6
    assert (ta.alpha_k, ta.alpha_zeta, ta.alpha_omega_n, ta.alpha_omega_b) == (0.9, 1.4, 0.03, 0.9)
    assert (ta.w_a, ta.w_k, ta.w_zeta, ta.w_omega, ta.w_v, ta.w_s) == (5, 10, 65, 75, 30, 1.5)
    for spec in (clg.SPEC, adsk.SPEC):
        assert set(spec.presets()) >= {"default", "thesis"}


@pytest.mark.parametrize("spec,params", [(clg.SPEC, clg.CLGParams()), (adsk.SPEC, adsk.ADSKParams())])
def test_default_presets_reach_high_mf_at_k_04(track, spec, params):
    """Done-when criterion (regression): MF ≥ 14 at k = 0.4, default track, plant and criteria."""
    report = criteria.evaluate(simulate_ride(spec, params, track, 0.4), criteria.get_profile("default"))
    assert report.MF >= 14


def test_pipeline_hands_the_plant_geometry_to_clg():
    """A non-default head radius reaches CLG's cylindrical channels through simulate_ride."""
    from mcas.plant.profile import PlantProfile
    from mcas.tracks import get_track

    track = get_track("s-curve")
    wide = PlantProfile(ee_initial=(3.0, 0.0, 2.292))
    for spec in (clg.SPEC, adsk.SPEC):
        m = simulate_ride(spec, spec.preset("default"), track, 0.4, wide)
        assert m.R[0] == pytest.approx(wide.head_radius, abs=1e-9)
        assert abs(m.R - wide.head_radius).max() < 0.01
