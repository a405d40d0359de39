"""ADRN (thesis 4.2.1, eq. 4.13-4.17): adaptation, coordination, LIM, run/step, presets, MF."""

import dataclasses
import math

import numpy as np
import pytest

import criteria
from mcas.algorithms import adrn
from mcas.algorithms.adrn import ADRNParams, ADRNStepper, adaptation_cost, run
from mcas.algorithms.base import make_params
from mcas.errors import McatuneError
from mcas.motion import G, scale
from mcas.pipeline import simulate_ride
from mcas.tracks import get_track
from mcas.tracks.track import track_from_lateral_acceleration

TS = 0.0125


def _step_track(level: float, t_end: float = 60.0, t_on: float = 1.0, ramp: float = 2.0):
    t = np.arange(0.0, t_end, TS)
    a = level * np.clip((t - t_on) / ramp, 0.0, 1.0)
    return track_from_lateral_acceleration("ramp-step", t, a, v=3.6)


def _with_tail(track, tail: float):
    """The track followed by ``tail`` seconds of straight driving (zero lateral force)."""
    n = int(round(tail / track.Ts))
    t = np.concatenate((track.t, track.t[-1] + track.Ts * np.arange(1, n + 1)))
    a = np.concatenate((track.f_y, np.zeros(n)))
    return track_from_lateral_acceleration("tail", t, a, v=3.6)


def _cost_integral(out, target, p):
    a_dy = target.f_y * np.cos(out.phi) - G * np.sin(out.phi)  # eq. 4.13, recomputed here
    J = adaptation_cost(p, a_dy, out.a_Sy, target.omega_x, out.phi_dot, out.S_y, out.v_y, out.phi,
                        out.internals["p1"], out.internals["p2"], out.internals["p3"])
    np.testing.assert_allclose(J, out.internals["J_ADRN"], rtol=1e-12, atol=1e-15)
    return float(np.sum(J) * target.Ts)


def test_first_step_by_hand():
    """Sample 0 from rest with a constant input: a_dy = f, a_Sy = p10·f, φ̇ = 0.121·f; eq. 4.17 step."""
    p = ADRNParams(p10=0.5, p20=-0.121, G1=2.0, G2=0.3, w1=0.4, w4=0.0, k_y1=0.5, k_y2=0.2)
    f = 0.6
    st = ADRNStepper(p, TS)
    o = st.step(f, 0.0)
    assert o.a_Sy == pytest.approx(0.5 * f, abs=1e-15)
    assert o.phi == 0.0
    assert o.phi_dot == pytest.approx(0.121 * f, abs=1e-15)  # below the 6°/s LIM
    # J = ½[(f − 0.5f)² + w1·(0 − φ̇)²] (motion and parameter terms zero at rest)
    assert st.cost == pytest.approx(0.5 * ((0.5 * f) ** 2 + 0.4 * (p.p20 * f) ** 2), abs=1e-15)
    # ∂J/∂p1 = (a_dy − a_Sy)·(−a_dy), ∂J/∂p2 = −w1·(0 − φ̇)·(−f) = w1·p2·f²
    assert st.grad[0] == pytest.approx(-(0.5 * f) * f, abs=1e-15)
    assert st.grad[1] == pytest.approx(0.4 * p.p20 * f * f, abs=1e-15)
    assert st.grad[2] == 0.0
    st.step(f, 0.0)
    assert st.p1 == pytest.approx(0.5 + TS * 2.0 * 0.5 * f * f, abs=1e-15)
    assert st.p2 == pytest.approx(p.p20 - TS * 0.3 * 0.4 * p.p20 * f * f, abs=1e-15)
    assert st.S_y == pytest.approx(0.5 * TS**2 * 0.5 * f, abs=1e-15)
    assert st.v_y == pytest.approx(TS * 0.5 * f, abs=1e-15)


def test_gradient_matches_finite_differences_of_frozen_runs():
    """The propagated sensitivities give ∂J/∂p_i of the frozen-parameter recursion (eq. 4.16-4.17)."""
    t = np.arange(0.0, 8.0, TS)
    f = 0.8 * np.sin(0.9 * t) + 0.3 * np.sin(2.3 * t)
    w = 0.05 * np.sin(1.7 * t)
    base = dataclasses.replace(ADRNParams(), G1=0.0, G2=0.0, G3=0.0, w4=0.3, w5=0.2)

    def costs(p):
        st = ADRNStepper(p, TS)
        J, grads = [], []
        for fk, wk in zip(f, w, strict=True):
            st.step(fk, wk)
            J.append(st.cost)
            grads.append(st.grad)
        return np.array(J), np.array(grads)

    J0, grad = costs(base)
    assert np.abs(grad).max() > 1e-3
    for i, name in enumerate(("p10", "p20", "p30")):
        eps = 1e-6
        Jp, _ = costs(dataclasses.replace(base, **{name: getattr(base, name) + eps}))
        Jm, _ = costs(dataclasses.replace(base, **{name: getattr(base, name) - eps}))
        np.testing.assert_allclose((Jp - Jm) / (2 * eps), grad[:, i], rtol=1e-5, atol=1e-8)


def test_adaptive_parameters_stay_within_bounds():
    p = dataclasses.replace(ADRNParams(), G1=200.0, G2=5.0, G3=50.0, w6=1e-4, w7=1e-3, w8=1e-3,
                            p1_max=1.2, p2_min=-0.3, p3_max=1.1)
    tr = get_track("s-curve")
    w = 0.2 * np.sin(2 * np.pi * tr.t / 7.0)
    target = scale(dataclasses.replace(tr, omega_x=w), 1.0)
    out = run(target, p)
    reached = []
    for i in (1, 2, 3):
        h = out.internals[f"p{i}"]
        lo, hi = getattr(p, f"p{i}_min"), getattr(p, f"p{i}_max")
        assert np.all(h >= lo) and np.all(h <= hi), f"p{i} left [{lo}, {hi}]"
        reached.append(np.isclose(h, lo).any() or np.isclose(h, hi).any())
    assert any(reached), "the bounds were never active: test too weak"
    assert np.all(np.isfinite(out.a_Sy)) and np.all(np.isfinite(out.phi))


def test_adaptation_lowers_its_own_cost_vs_frozen_initial_parameters():
    target = scale(get_track("s-curve"), 0.4)
    p = ADRNParams()
    frozen = dataclasses.replace(p, G1=0.0, G2=0.0, G3=0.0)
    out_a, out_f = run(target, p), run(target, frozen)
    for i in (1, 2, 3):  # frozen really is frozen, adaptive really adapts
        assert np.all(out_f.internals[f"p{i}"] == getattr(p, f"p{i}0"))
    assert np.ptp(out_a.internals["p1"]) > 1e-3
    assert _cost_integral(out_a, target, p) < _cost_integral(out_f, target, frozen)


def test_washout_to_neutral_at_the_end():
    tr = get_track("s-curve")
    out = run(scale(tr, 0.4), ADRNParams())
    assert abs(out.phi[-1]) < math.radians(0.1)        # tilt back to neutral (thesis 5.4.2)
    assert abs(out.phi_dot[-1]) < 1e-3
    long = run(scale(_with_tail(tr, 60.0), 0.4), ADRNParams())
    assert abs(long.S_y[-1]) < 0.02 * np.abs(long.S_y).max()
    assert abs(long.v_y[-1]) < 1e-2
    assert abs(long.a_Sy[-1]) < 1e-3
    assert abs(long.phi[-1]) < 1e-5


def test_sustained_lateral_force_carried_by_tilt():
    """A long constant force: tan φ_S → f/g (a_dy = 0, eq. 4.13), the sway channel washes out."""
    level = 0.8
    out = run(scale(_step_track(level), 1.0), ADRNParams())
    assert math.tan(out.phi[-1]) == pytest.approx(level / G, rel=1e-3)
    assert abs(out.a_Sy[-1]) < 1e-3
    f_S = out.a_Sy[-1] * math.cos(out.phi[-1]) + G * math.sin(out.phi[-1])  # f_y = a_y cos φ + g sin φ
    assert f_S == pytest.approx(level, rel=5e-3)


def test_tilt_rate_limit_never_exceeded_and_engages():
    p = ADRNParams()
    out = run(scale(get_track("s-curve"), 1.0), p)  # pure tilt would need ≈ 12°/s
    assert np.abs(out.phi_dot).max() <= p.tilt_rate_limit * (1 + 1e-12)
    assert np.abs(out.phi_dot).max() == pytest.approx(p.tilt_rate_limit, rel=1e-9)
    assert np.abs(np.diff(out.phi)).max() <= p.tilt_rate_limit * TS * (1 + 1e-12)


def test_tilt_angle_limit_holds():
    p = ADRNParams()
    out = run(scale(_step_track(8.0, t_end=40.0, ramp=20.0), 1.0), p)  # tan φ = 0.82 → 39° > 30°
    assert np.abs(out.phi).max() <= p.tilt_angle_limit + 1e-12
    assert np.abs(out.phi).max() == pytest.approx(p.tilt_angle_limit, rel=1e-9)


def test_run_equals_step_and_reset_reproduces():
    tr = get_track("s-curve")
    w = 0.05 * np.sin(2 * np.pi * tr.t / 5.0)
    target = scale(dataclasses.replace(tr, omega_x=w), 0.7)
    p = ADRNParams()
    out = run(target, p)
    st = ADRNStepper(p, tr.Ts)
    for _ in range(2):
        steps = [st.step(f, wx) for f, wx in zip(target.f_y, target.omega_x, strict=True)]
        np.testing.assert_allclose([s.a_Sy for s in steps], out.a_Sy, rtol=0, atol=1e-12)
        np.testing.assert_allclose([s.phi for s in steps], out.phi, rtol=0, atol=1e-12)
        np.testing.assert_allclose([s.phi_dot for s in steps], out.phi_dot, rtol=0, atol=1e-12)
        st.reset()
    assert np.ptp(out.internals["p3"]) > 0  # the roll-rate channel adapted too


@pytest.mark.parametrize("values,field", [
    ({"G1": -1.0}, "G1"),
    ({"p20": 0.2}, "p20"),
    ({"k_y2": math.nan}, "k_y2"),
    ({"p10": 2.0}, "p10"),
    ({"p30": 0.5, "p3_min": 0.6}, "p30"),
    ({"tilt_rate_limit": 0.0}, "tilt_rate_limit"),
    ({"w9": 1.0}, "w9"),
])
def test_bad_parameters_name_the_field(values, field):
    with pytest.raises(McatuneError, match=field):
        make_params(ADRNParams, values)


def test_bad_sample_time_rejected():
    with pytest.raises(McatuneError, match="Ts"):
        ADRNStepper(ADRNParams(), 0.0)


def test_thesis_preset_is_table_B5():
    """Preset ``printed`` is Tab. B.5 as printed; ``thesis`` reads k_y1, k_y2 the other way round."""
    printed = adrn.SPEC.preset("printed")
    table = {"G1": 0.47, "G2": 0.00579, "G3": 0.0108, "p10": 1.0, "p20": -0.121, "p30": 0.7, "rho": 1.0,
             "k_y1": 0.0001, "k_y2": 0.04, "w1": 0.06, "w2": 0.002, "w3": 0.0001, "w4": 0.0, "w5": 0.0,
             "w6": 0.194, "w7": 17.26, "w8": 46.45}
    assert {k: getattr(printed, k) for k in table} == table
    th = adrn.SPEC.preset("thesis")
    assert {k: getattr(th, k) for k in table} == {**table, "k_y1": 0.04, "k_y2": 0.0001}
    # k_y1 = 2 zeta omega_n, k_y2 = omega_n^2 (5.4.2): zeta = 2 at omega_n = 0.01 rad/s as read
    assert math.isclose(th.k_y1 / (2 * math.sqrt(th.k_y2)), 2.0)
    assert any("k_y1 = 0.04" in r for r in adrn.SPEC.preset_readings("thesis"))
    assert adrn.SPEC.preset_readings("printed") == ()
    # the dataclass defaults: the shipped default, or preset s-curve where a ride-set default replaced it
    assert adrn.SPEC.presets().get("s-curve", adrn.SPEC.preset("default")) == ADRNParams()


def test_default_preset_reaches_high_MF_at_k04():
    """Done-when criterion (regression): MF ≥ 14 at k = 0.4, default track, plant and criteria."""
    motion = simulate_ride(adrn.SPEC, adrn.SPEC.preset("default"), get_track("s-curve"), 0.4)
    report = criteria.evaluate(motion, criteria.get_profile("default"))
    assert report.MF >= 14
    assert any("ADRN" in a for a in motion.assumptions)
