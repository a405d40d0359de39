"""CLRN and its building blocks: filter DC gains and poles, rate limit, run/step equality."""

import numpy as np
import pytest

from mcas.algorithms.clrn import CLRNParams, CLRNStepper, run
from mcas.blocks.filters import DiscreteFilter, complementary, highpass_2nd, highpass_3rd, lowpass_2nd
from mcas.blocks.slew import rate_limit
from mcas.errors import McatuneError
from mcas.motion import G, scale
from mcas.registry import get_mca
from mcas.tracks.s_curve import s_curve

TS = 0.0125


@pytest.mark.parametrize("wn,zeta,wb", [(1.0, 1.0, 0.1), (0.3, 0.7, 2.0), (2.5, 1.4, 0.01)])
def test_highpass_dc_gain_zero_and_poles(wn, zeta, wb):
    hp = highpass_3rd(wn, zeta, wb)
    assert abs(hp.dcgain()) < 1e-12
    expected = np.sort_complex(np.concatenate((np.roots([1, 2 * zeta * wn, wn**2]), [-wb])))
    np.testing.assert_allclose(np.sort_complex(hp.poles()), expected, atol=1e-9)
    d = DiscreteFilter.from_tf(hp, TS)
    assert abs(d.dc_gain) < 1e-8
    # discrete poles are the bilinear images of the continuous ones
    sp = (1 + expected * TS / 2) / (1 - expected * TS / 2)
    np.testing.assert_allclose(d.a, np.real(np.poly(sp)), atol=1e-12)


@pytest.mark.parametrize("wn,zeta", [(3.0, 1.0), (0.5, 0.4)])
def test_lowpass_dc_gain_one_and_poles(wn, zeta):
    lp = lowpass_2nd(wn, zeta)
    assert lp.dcgain() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(np.sort_complex(lp.poles()),
                               np.sort_complex(np.roots([1, 2 * zeta * wn, wn**2])), atol=1e-9)
    assert DiscreteFilter.from_tf(lp, TS).dc_gain == pytest.approx(1.0, abs=1e-9)
    # a constant input settles to itself through LP and to zero through HP
    u = np.ones(12000)
    assert DiscreteFilter.from_tf(lp, TS).run(u)[-1] == pytest.approx(1.0, abs=1e-6)
    assert abs(DiscreteFilter.from_tf(highpass_2nd(wn, zeta), TS).run(u)[-1]) < 1e-6


def test_complementary_filter_sums_to_one():
    hp = highpass_3rd(0.8, 1.0, 0.5)
    lp = complementary(hp)
    w = np.logspace(-2, 2, 30)
    np.testing.assert_allclose((hp(1j * w) + lp(1j * w)), np.ones_like(w), atol=1e-9)


def test_rate_limit_never_exceeded_and_reaches_target():
    u = np.concatenate((np.zeros(10), np.full(400, 0.3), np.zeros(400)))
    y = rate_limit(u, 0.1, TS)
    assert np.max(np.abs(np.diff(y))) <= 0.1 * TS + 1e-15
    assert y[405] == pytest.approx(0.3)
    assert y[-1] == pytest.approx(0.0)
    with pytest.raises(McatuneError, match="rate"):
        rate_limit(u, 0.0, TS)


def test_clrn_tilt_rate_never_above_limit_even_when_saturating():
    target = scale(s_curve(), 1.0)  # jerk 2.06 m/s^3 -> pure tilt would need 12 deg/s
    p = CLRNParams(lp_omega_n=8.0, lp_zeta=0.7)
    out = run(target, p)
    rate = np.abs(np.diff(out.internals["phi_T"])) / TS
    assert rate.max() <= p.tilt_rate_limit * (1 + 1e-12)
    assert rate.max() == pytest.approx(p.tilt_rate_limit, rel=1e-9)  # the limiter did engage


def test_clrn_sustained_force_carried_by_tilt_and_washout():
    """A long constant lateral force: tilt takes it over (g·sinφ → f), translation washes out."""
    from mcas.tracks.track import track_from_lateral_acceleration
    t = np.arange(0, 150, TS)
    a = np.where(t > 1.0, 0.8, 0.0)
    tr = track_from_lateral_acceleration("step", t, a, v=3.6)
    out = run(scale(tr, 1.0), CLRNParams())
    assert G * np.sin(out.phi[-1]) == pytest.approx(0.8, rel=1e-3)
    assert abs(out.a_Sy[-1]) < 1e-3
    # translational displacement returns to neutral (HPa/s^2 has zero DC gain)
    S = np.cumsum(np.cumsum(out.a_Sy) * TS) * TS
    assert abs(S[-1]) < 0.05 * np.abs(S).max()


def test_clrn_run_equals_step():
    target = scale(s_curve(), 0.6)
    p = CLRNParams()
    out = run(target, p)
    st = CLRNStepper(p, TS)
    for _ in range(2):  # reset() restores the initial state
        st.reset()
        steps = [st.step(f, w) for f, w in zip(target.f_y, target.omega_x, strict=True)]
        np.testing.assert_allclose([s.a_Sy for s in steps], out.a_Sy, atol=1e-12, rtol=0)
        np.testing.assert_allclose([s.phi for s in steps], out.phi, atol=1e-12, rtol=0)
        np.testing.assert_allclose([s.phi_dot for s in steps], out.phi_dot, atol=1e-12, rtol=0)


def test_clrn_presets_and_schema():
    spec = get_mca("clrn")
    presets = spec.presets()
    assert set(presets) >= {"default", "thesis"}
    assert presets["thesis"].hp_omega_n == 0.001 and presets["thesis"].lp_zeta == 1.4  # Tab. B.4
    names = [p["name"] for p in spec.schema()]
    assert "hp_omega_n" in names and all(p["unit"] for p in spec.schema())
    with pytest.raises(McatuneError, match="unknown preset"):
        spec.preset("nope")
