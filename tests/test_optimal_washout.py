"""Linear optimal washout filters OpS, OpRN, OpT, OpTYM and their blocks (thesis 4.3, SPEC §4)."""

import dataclasses

import control
import numpy as np
import pytest
from scipy import linalg, signal

from mcas.algorithms import linear_optimal as lo
from mcas.algorithms import oprn, ops, opt
from mcas.algorithms.base import make_params
from mcas.blocks.nonlinear_scale import nonlinear_scale
from mcas.blocks.riccati import simulator_states, sivan_problem, solve_washout, telban_problem
from mcas.blocks.state_space import DiscreteStateSpace
from mcas.blocks.vestibular import VestibularModelError, observable_canonical, vestibular_model
from mcas.errors import McatuneError
from mcas.motion import G, scale
from mcas.tracks.track import track_from_lateral_acceleration

TS = 0.0125
SPECS = {"OpS": (ops.SPEC, ops.STRUCTURE), "OpRN": (oprn.SPEC, oprn.STRUCTURE),
         "OpT": (opt.SPEC_OPT, opt.OPT), "OpTYM": (opt.SPEC_OPTYM, opt.OPTYM)}
CASES = [(name, preset) for name in SPECS for preset in ("default", "thesis")]


def _params(name, preset):
    return SPECS[name][0].preset(preset)


def _track(a_y, omega_x=None, name="test"):
    t = np.arange(a_y.size) * TS
    tr = track_from_lateral_acceleration(name, t, a_y, v=3.6)
    if omega_x is not None:
        tr = dataclasses.replace(tr, omega_x=omega_x)
    return tr


# ---------------------------------------------------------------- vestibular models

@pytest.mark.parametrize("name", ["OpS", "OpRN", "Young-Meiry", "Telban", "OpTNon"])
def test_otolith_dc_gain_and_poles_from_parameters(name):
    oto = vestibular_model(name).otolith
    tf = oto.transfer_function()
    b1 = oto.B1 if oto.B1 > 0 else 1.0
    assert tf.dcgain() == pytest.approx(oto.G_O * oto.A0 / (oto.B0 * b1), rel=1e-12)
    poles = [-oto.B0] + ([-oto.B1] if oto.B1 > 0 else [])
    np.testing.assert_allclose(np.sort(tf.poles().real), np.sort(poles), rtol=1e-12)
    np.testing.assert_allclose(tf.zeros().real, [-oto.A0], rtol=1e-12)


@pytest.mark.parametrize("name", ["Young-Meiry", "Telban"])
def test_telban_otolith_gain_is_threshold_scaled(name):
    """Eq. 4.45: G_O = K_Oto/δ_Oto with K_Oto = 0.4·B0·B1/A0, so the DC gain is 0.4/δ_Oto."""
    oto = vestibular_model(name).otolith
    assert oto.dc_gain == pytest.approx(0.4 / oto.delta_Oto, rel=2e-3)


@pytest.mark.parametrize("name", ["OpS", "OpRN", "Young-Meiry", "Telban"])
def test_canal_washes_out_and_perceives_threshold_in_midband(name):
    scc = vestibular_model(name).canal
    tf = scc.transfer_function()
    assert abs(tf.dcgain()) < 1e-12                     # sustained rotation is not perceived
    np.testing.assert_allclose(np.sort(tf.poles().real), np.sort(scc.poles), rtol=1e-9)
    # between the break frequencies one threshold of rate gives ~1 threshold unit
    assert abs(tf(1j * 1.0)) * scc.delta_Scc == pytest.approx(1.0, rel=0.05)


def test_sivan_state_space_reproduces_eq_4_29():
    m = vestibular_model("OpS")
    s = m.state_space(("a_y", "phi"), ("f", "omega"))
    o, c = m.otolith, m.canal
    A_S, B_S = (c.tau1 + c.tau2) / (c.tau1 * c.tau2), 1 / (c.tau1 * c.tau2)
    np.testing.assert_allclose(s.A, [[-o.B0, 0, 0], [0, -A_S, 1], [0, -B_S, 0]], rtol=1e-12)
    np.testing.assert_allclose(s.B, [[o.G_O * (o.A0 - o.B0), G * o.G_O * (o.A0 - o.B0)],
                                     [0, -A_S * B_S * c.G_S], [0, -B_S**2 * c.G_S]], rtol=1e-12)
    np.testing.assert_allclose(s.D, [[o.G_O, G * o.G_O], [0, c.G_S * B_S]], rtol=1e-12)


@pytest.mark.parametrize("name", ["Young-Meiry", "Telban"])
@pytest.mark.parametrize("r_Sz", [0.0, 0.55])
def test_rate_input_state_space_equals_otolith_of_eq_4_39(name, r_Sz):
    """With u = [φ̇, a]: f̂ = H_oto·(a + g∫φ̇ − r_Sz·dφ̇/dt), ω̂ = H_scc·φ̇."""
    m = vestibular_model(name)
    s = m.state_space(("phi_dot", "a_y"), ("omega", "f"), r_Sz=r_Sz)
    Ho, Hc = m.otolith.transfer_function(), m.canal.transfer_function()
    for w in (0.03, 0.3, 3.0, 30.0):
        z = 1j * w
        H = s(z)
        assert H[1, 1] == pytest.approx(Ho(z), rel=1e-9)
        assert H[1, 0] == pytest.approx(Ho(z) * (G / z - r_Sz * z), rel=1e-9)
        assert H[0, 0] == pytest.approx(Hc(z), rel=1e-9)
        assert abs(H[0, 1]) < 1e-12


def test_observable_canonical_and_improper_models_rejected():
    A, B, C, D = observable_canonical([1.0, 3.0, 2.0], [[1.0, 0.0, 0.0]])
    H = (C @ np.linalg.solve(1j * np.eye(2) - A, B) + D)[0, 0]
    assert H == pytest.approx((1j)**2 / ((1j)**2 + 3j + 2))
    A2, B2, _, D2 = observable_canonical([2.0, 6.0, 4.0], [[2.0, 0.0, 0.0]])   # same after normalising
    np.testing.assert_allclose(A2, A)
    np.testing.assert_allclose(B2, B)
    np.testing.assert_allclose(D2, D)
    with pytest.raises(VestibularModelError, match="improper"):
        observable_canonical([1.0, 1.0], [[1.0, 0.0, 0.0]])
    with pytest.raises(VestibularModelError, match="canal"):
        vestibular_model("Young-Meiry").state_space(("a_y", "phi"), ("f", "omega"))
    with pytest.raises(VestibularModelError, match="otolith"):
        vestibular_model("OpS").state_space(("a_y", "phi"), ("f", "omega"), r_Sz=0.55)
    with pytest.raises(VestibularModelError, match="inputs"):
        vestibular_model("OpS").state_space(("a_y", "a_y"))
    with pytest.raises(McatuneError, match="known"):
        vestibular_model("nope")
    assert vestibular_model("OpT").name == "Telban" and vestibular_model("optym").name == "Young-Meiry"


# ---------------------------------------------------------------- Riccati design

@pytest.mark.parametrize("name,preset", CASES)
def test_feedback_equals_python_control_lqr_and_solves_eq_4_33(name, preset):
    sol = lo.design(SPECS[name][1], _params(name, preset))
    pr = sol.problem
    K, _, _ = control.lqr(pr.A, pr.B, pr.R1, pr.R2, pr.R12)
    # the CARE is ill-conditioned along the slow 0* modes (cond(P) ~ 1e15): agreement to 1e-4
    np.testing.assert_allclose(sol.F, K, rtol=1e-4, atol=1e-7 * np.abs(K).max())
    P = sol.P
    Ab = pr.A - pr.B @ np.linalg.solve(pr.R2, pr.R12.T)
    res = (P @ Ab + Ab.T @ P + pr.R1 - pr.R12 @ np.linalg.solve(pr.R2, pr.R12.T)
           - P @ pr.B @ np.linalg.solve(pr.R2, pr.B.T @ P))
    # backward error relative to ‖P‖‖A‖ + ‖R1‖ + ‖P B R2⁻¹ Bᵀ P‖ (P is huge along the slow 0* modes)
    scale_ = (np.linalg.norm(P, 2) * np.linalg.norm(Ab, 2) + np.linalg.norm(pr.R1, 2)
              + np.linalg.norm(P @ pr.B @ np.linalg.solve(pr.R2, pr.B.T @ P), 2))
    assert np.abs(res).max() < 1e-7 * scale_


@pytest.mark.parametrize("name,preset", CASES)
def test_washout_filters_are_stable(name, preset):
    sol = lo.design(SPECS[name][1], _params(name, preset))
    assert np.all(sol.closed_loop_poles.real < 0)
    d = DiscreteStateSpace.from_continuous(sol.W, TS)
    assert np.all(np.abs(d.poles) < 1)


def test_sivan_realisation_equals_eq_4_34():
    p = ops.OpSParams()
    sol = ops.design(p)
    vest = vestibular_model("OpS").state_space(("a_y", "phi"), ("f", "omega"))
    A_c, B_c = simulator_states(("iint_a", "int_a"), ("a_y", "phi"), p.zero_star)
    At, Bt = np.asarray(vest.A), np.asarray(vest.B)
    Ab, Bb = linalg.block_diag(At, A_c), np.vstack((Bt, B_c))
    nv = At.shape[0]
    F1, F2, F3 = sol.F[:, :nv], sol.F[:, nv:nv + Ab.shape[0]], sol.F_n
    for w in (0.01, 0.2, 2.0, 50.0):
        z = 1j * w
        res_b = np.linalg.solve(z * np.eye(Ab.shape[0]) - Ab, Bb)
        res_t = np.linalg.solve(z * np.eye(nv) - At, Bt)
        W434 = -np.linalg.solve(np.eye(2) + F2 @ res_b, F1 @ res_t + F3)
        np.testing.assert_allclose(sol.W(z), W434, rtol=1e-6, atol=1e-9)


def test_telban_realisation_equals_eq_4_53():
    p = opt.OpTYMParams()
    sol = opt.design_optym(p)
    vest = vestibular_model("Young-Meiry").state_space(("phi_dot", "a_y"), ("omega", "f"), r_Sz=p.r_Sz)
    A_c, B_c = simulator_states(opt.OPTYM.xc, opt.OPTYM.inputs, p.zero_star)
    At, Bt = np.asarray(vest.A), np.asarray(vest.B)
    ne, nc = At.shape[0], A_c.shape[0]
    F1, F2, F3 = sol.F[:, :ne], sol.F[:, ne:ne + nc], sol.F_n
    for w in (0.01, 0.2, 2.0, 50.0):
        z = 1j * w
        M = np.block([[z * np.eye(ne) - At + Bt @ F1, Bt @ F2], [B_c @ F1, z * np.eye(nc) - A_c + B_c @ F2]])
        W453 = np.hstack((F1, F2)) @ np.linalg.solve(M, np.vstack((Bt @ (np.eye(2) + F3), B_c @ F3))) - F3
        np.testing.assert_allclose(sol.W(z), W453, rtol=1e-6, atol=1e-9)


def test_sivan_and_telban_layouts_give_the_same_optimal_filters():
    """Eq. 4.30 (x_V, x_S separately) and eq. 4.51 (x_e = x_S − x_V) pose the same problem."""
    vest = vestibular_model("OpRN").state_space(("phi", "a_y"), ("omega", "f"))
    A_c, B_c = simulator_states(("iiint_a", "iint_a", "int_a"), ("phi", "a_y"))
    args = ((0.1, 0.2), (0.25, 0.8), (0.33, 0.2), (0.0009, 1e-5, 1e-5))
    Ws = solve_washout(sivan_problem(vest, A_c, B_c, *args)).W
    Wt = solve_washout(telban_problem(vest, A_c, B_c, *args)).W
    for w in (0.01, 0.5, 5.0):
        np.testing.assert_allclose(Ws(1j * w), Wt(1j * w), rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("name", ["OpS", "OpRN"])
def test_dc_gains_translation_washes_out_tilt_carries_sustained_force(name):
    """Sustained a_Vy: the platform acceleration goes to 0 (washout, the integrators x_c are
    weighted) and the tilt φ_S takes over: g·φ_S ≈ a_Vy (the otolith cannot tell them apart)."""
    spec, st = SPECS[name]
    W = lo.design(st, spec.params_type()).W
    dc = W.dcgain()
    ia, ip = st.inputs.index("a_y"), st.inputs.index("phi")
    assert abs(dc[ia, ia]) < 1e-6
    assert 0.5 < G * dc[ip, ia] <= 1.0 + 1e-9


@pytest.mark.parametrize("name", ["OpT", "OpTYM"])
def test_dc_gains_rate_input_structures(name):
    """u_S = [φ̇_S, a_Sy]: both DC gains from a_Vy vanish — the platform comes to rest (its tilt
    is the integral of φ̇_S; that it carries the sustained force is checked in the time domain
    below, on the ride's time scale, since the true DC is set by the 1/0* ≈ 28 h modes)."""
    spec, st = SPECS[name]
    W = lo.design(st, spec.params_type()).W
    assert np.abs(W.dcgain()[:, st.inputs.index("a_y")]).max() < 1e-6


# ---------------------------------------------------------------- discrete state space

def test_discrete_state_space_run_equals_dlsim_and_stepper():
    rng = np.random.default_rng(3)
    sys = control.rss(6, 2, 2, strictly_proper=False)
    d = DiscreteStateSpace.from_continuous(sys, TS)
    u = rng.normal(size=(400, 2))
    _, y_ref, x_ref = signal.dlsim((d.A, d.B, d.C, d.D, TS), u)
    y, x = d.run(u, return_states=True)
    np.testing.assert_allclose(y, y_ref, atol=1e-10)
    np.testing.assert_allclose(x, x_ref, atol=1e-10)
    st = d.stepper()
    ys = np.array([st.step(uk) for uk in u])
    np.testing.assert_allclose(ys, y, atol=1e-12)
    with pytest.raises(ValueError, match="shape"):
        d.run(u[:, :1])


# ---------------------------------------------------------------- MCAs on tracks

@pytest.mark.parametrize("name", list(SPECS))
def test_run_and_step_agree(name):
    spec, _ = SPECS[name]
    p = dataclasses.replace(spec.params_type())
    n = 1600
    t = np.arange(n) * TS
    a = 2.0 * np.sin(0.8 * t) * (t < 10)
    om = 0.05 * np.sin(1.3 * t) * (t > 5)
    target = scale(_track(a, om), 0.8)
    out = spec.run(target, p)
    st = spec.stepper(p, TS)
    for _ in range(2):   # reset() gives the same run again
        st.reset()
        steps = [st.step(f, w) for f, w in zip(target.f_y.tolist(), target.omega_x.tolist(), strict=True)]
        np.testing.assert_allclose([s.a_Sy for s in steps], out.a_Sy, atol=1e-12, rtol=0)
        np.testing.assert_allclose([s.phi for s in steps], out.phi, atol=1e-12, rtol=0)
        np.testing.assert_allclose([s.phi_dot for s in steps], out.phi_dot, atol=1e-12, rtol=0)


@pytest.mark.parametrize("name", list(SPECS))
def test_sustained_force_by_tilt_and_washout_to_neutral(name):
    """A 40 s constant 1 m/s² turn, then 60 s straight: during the turn the platform stops
    accelerating and g·φ_S carries the force; afterwards everything returns to neutral."""
    spec, _ = SPECS[name]
    t = np.arange(int(100 / TS)) * TS
    a = np.where((t > 1) & (t < 41), 1.0, 0.0)
    out = spec.run(scale(_track(a), 1.0), spec.params_type())
    i_turn = int(40 / TS)
    assert abs(out.a_Sy[i_turn]) < 0.05
    assert 0.7 < G * out.phi[i_turn] < 1.05
    assert abs(out.a_Sy[-1]) < 0.02 and abs(out.phi[-1]) < 0.01


@pytest.mark.parametrize("name", ["OpT", "OpTYM"])
def test_rotation_about_ee_and_tilt_rate_limit(name):
    spec, _ = SPECS[name]
    p = spec.params_type()
    t = np.arange(int(20 / TS)) * TS
    out = spec.run(scale(_track(np.where(t > 1, 3.0, 0.0)), 1.0), p)
    assert out.rotation_centre == (0.0, p.r_Sz) == (0.0, 0.55)
    assert np.max(np.abs(out.phi_dot)) <= p.tilt_rate_limit + 1e-15
    assert np.max(np.abs(out.internals["phi_dot_W"])) > p.tilt_rate_limit   # the limit was active
    np.testing.assert_allclose(np.diff(out.phi), TS * out.phi_dot[1:], atol=1e-15)
    assert any("4.43-4.44" in s for s in out.assumptions)


def test_nonlinear_scale_curve():
    a = np.linspace(-6, 6, 241)
    np.testing.assert_allclose(nonlinear_scale(a, 1.0, 1.0, 3.0, 3.0), a, atol=1e-12)
    s0, s1, am, bm = 1.0, 0.2, 2.0, 1.5
    b = nonlinear_scale(a, s0, s1, am, bm)
    np.testing.assert_allclose(nonlinear_scale(-a, s0, s1, am, bm), -b, atol=1e-15)   # odd
    assert nonlinear_scale(am, s0, s1, am, bm) == pytest.approx(bm)
    h = 1e-6
    assert (nonlinear_scale(h, s0, s1, am, bm) / h) == pytest.approx(s0, rel=1e-5)
    left = (nonlinear_scale(am, s0, s1, am, bm) - nonlinear_scale(am - h, s0, s1, am, bm)) / h
    assert left == pytest.approx(s1, abs=1e-4)
    assert np.all(np.diff(b) >= 0)   # monotone for these slopes
    with pytest.raises(McatuneError, match="a_max"):
        nonlinear_scale(a, 1, 1, 0.0, 1)


@pytest.mark.parametrize("name,field,value", [("OpS", "r1", 0.0), ("OpRN", "gamma2", -1.0),
                                               ("OpT", "q2", float("nan")),
                                               ("OpTYM", "tilt_rate_limit", 0.0)])
def test_bad_parameters_name_the_field(name, field, value):
    spec, _ = SPECS[name]
    with pytest.raises(McatuneError, match=field):
        make_params(spec.params_type, {field: value})


def test_unsolvable_design_gives_clear_error():
    p = dataclasses.replace(opt.OpTParams(), r2=0.0)   # bypasses make_params: R not positive definite
    with pytest.raises(McatuneError, match="OpT: weights: r2"):
        opt.run_opt(scale(_track(np.zeros(100)), 0.4), p)


@pytest.mark.parametrize("name", list(SPECS))
def test_default_preset_is_well_tuned_at_k04(name):
    """Done-when criterion (SPEC §4): MF ≥ 14 at k = 0.4 on the default track and plant."""
    criteria = pytest.importorskip("criteria")
    from mcas.pipeline import simulate_ride
    from mcas.tracks import get_track
    spec, _ = SPECS[name]
    motion = simulate_ride(spec, spec.params_type(), get_track("s-curve"), 0.4)
    assert criteria.evaluate(motion, criteria.get_profile("default")).MF >= 14

