"""MVMO / MVMO-SH: mapping function, archive, schedules, mutation, determinism, resume, benchmarks."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from sampler_log import run_batches

from tuner.baselines import RandomSampler
from tuner.mvmo import DEFAULT_SETTINGS, MVMOClassicSampler, MVMOSampler
from tuner.mvmo_core import (
    Archive,
    MVMOSettings,
    MVMOSettingsError,
    Particle,
    distinct_mean_variance,
    fs_schedule,
    m_schedule,
    mapped_value,
    mapping_h,
    mutate,
    offspring,
    select_variables,
)
from tuner.mvmo_sh import MVMOSHSampler, SwarmSettings, crossover, good_count
from tuner.sampler import SamplerError
from tuner.samplers import optimize, sampler_from_state
from tuner.space import Param, SearchSpace


def box(dim: int, low: float = -100.0, high: float = 100.0) -> SearchSpace:
    return SearchSpace(tuple(Param(f"x{i}", low, high) for i in range(dim)))


def vec(params: dict) -> np.ndarray:
    return np.array(list(params.values()), dtype=float)


SHIFT10 = np.linspace(-50.0, 60.0, 10)


def shifted_sphere(p: dict) -> float:
    x = vec(p)
    return float(np.sum((x - SHIFT10[: x.size]) ** 2))


def rosenbrock(p: dict) -> float:  # on [-100, 100]^D scaled to [-2.048, 2.048]^D, optimum 0 at shift
    z = (vec(p) - SHIFT10[: len(p)]) / 100.0 * 2.048 + 1.0
    return float(np.sum(100.0 * (z[1:] - z[:-1] ** 2) ** 2 + (1.0 - z[:-1]) ** 2))


def rastrigin(p: dict) -> float:
    z = (vec(p) - SHIFT10[: len(p)]) / 100.0 * 5.12
    return float(10.0 * z.size + np.sum(z**2 - 10.0 * np.cos(2.0 * np.pi * z)))


# ------------------------------------------------------------------ mapping function
def test_mapping_hand_computed_value():
    # x̄=0.2, s1=2, s2=3, u=0.3: h(u)=0.2(1-e^-0.6)+0.8e^-2.1=0.188203, h(0)=0.8e^-3=0.039830,
    # h(1)=0.2(1-e^-2)+0.8=0.972933 -> x = 0.188203 + 0.066897*0.3 - 0.039830 = 0.168442
    assert mapping_h(0.2, 2.0, 3.0, 0.3) == pytest.approx(0.1882028, abs=1e-6)
    assert mapped_value(0.3, 0.2, 2.0, 3.0) == pytest.approx(0.1684422, abs=1e-6)


def test_mapping_endpoints_monotone_onto():
    rng = np.random.default_rng(0)
    u = np.linspace(0.0, 1.0, 2001)
    for _ in range(200):
        xbar, s1, s2 = rng.random(), rng.uniform(0, 60), rng.uniform(0, 60)
        x = mapped_value(u, xbar, s1, s2)
        assert x[0] == pytest.approx(0.0, abs=1e-12) and x[-1] == pytest.approx(1.0, abs=1e-12)
        assert np.all(np.diff(x) >= -1e-12)
        assert np.all((x >= 0) & (x <= 1))


def test_mapping_identity_for_zero_shape_and_fixed_point_for_large_shape():
    u = np.linspace(0, 1, 11)
    np.testing.assert_allclose(mapped_value(u, 0.3, 0.0, 0.0), u, atol=1e-15)
    inner = np.linspace(0.05, 0.95, 19)
    np.testing.assert_allclose(mapped_value(inner, 0.37, 800.0, 800.0), 0.37, atol=1e-12)


# ------------------------------------------------------------------ archive and statistics
def test_archive_feasibility_first_and_capacity():
    a = Archive.empty(3, 1)
    a, _ = a.insert(np.array([0.1]), 5.0, False)
    a, _ = a.insert(np.array([0.2]), 50.0, True)  # feasible beats a cheaper infeasible one
    a, _ = a.insert(np.array([0.3]), 1.0, False)
    assert a.cost.tolist() == [50.0, 1.0, 5.0] and a.feasible.tolist() == [True, False, False]
    a, changed = a.insert(np.array([0.4]), 7.0, False)  # worse than the worst kept: rejected
    assert not changed and len(a) == 3
    a, changed = a.insert(np.array([0.5]), 60.0, True)
    assert changed and a.cost.tolist() == [50.0, 60.0, 1.0] and a.x[:, 0].tolist() == [0.2, 0.5, 0.3]


def test_distinct_mean_variance_hand_case():
    values = np.array([[0.2, 0.5], [0.2, 0.5], [0.4, 0.5]])
    mean, var = distinct_mean_variance(values)  # column 0: distinct {0.2, 0.4}
    np.testing.assert_allclose(mean, [0.3, 0.5])
    np.testing.assert_allclose(var, [0.01, 0.0], atol=1e-15)


def test_particle_shape_is_minus_log_variance_and_kept_when_variance_zero():
    p = Particle.start(2, MVMOSettings())
    p = p.record(np.array([0.2, 0.5]), 3.0, True)
    assert p.s == (0.0, 0.0)  # one member: variance 0, s stays 0
    p = p.record(np.array([0.4, 0.5]), 2.0, True)
    assert p.s[0] == pytest.approx(-math.log(0.01)) and p.s[1] == 0.0
    assert p.archive.best_x.tolist() == [0.4, 0.5]
    unchanged = p.record(np.array([0.9, 0.9]), math.nan, True, ok=False)
    assert unchanged is p  # failed trials never enter the archive


# ------------------------------------------------------------------ schedules, selection, mutation
def test_schedules():
    s = MVMOSettings()
    assert fs_schedule(0.0, s) == 1.0 and fs_schedule(1.0, s) == 20.0
    assert fs_schedule(0.5, s) == pytest.approx(1.0 + 0.25 * 19.0)
    assert s.m_range(10) == (6, 1) and s.m_range(1) == (1, 1) and s.m_range(3) == (2, 1)
    assert m_schedule(0.0, 6, 1, rand=1.0) == 6 and m_schedule(1.0, 6, 1, rand=1.0) == 1
    assert m_schedule(0.5, 6, 1, rand=0.0) == 1  # m* = round(3.5) = 4, m = round(1 + 0) = 1


def test_sequential_plus_random_selection():
    rng = np.random.default_rng(1)
    pointer, firsts = 0, []
    for _ in range(12):
        idx, pointer = select_variables(rng, pointer, 5, 3)
        assert len(set(idx)) == 3 and idx[0] == pointer
        firsts.append(int(idx[0]))
    assert firsts == [4, 3, 2, 1, 0] * 2 + [4, 3]


def test_mutate_changes_only_selected_and_updates_d():
    rng = np.random.default_rng(2)
    parent = np.full(4, 0.5)
    s = np.array([0.0, 10.0, 0.5, 10.0])
    d = np.ones(4)
    child, d_new = mutate(rng, parent, np.full(4, 0.5), s, d, [0, 1, 2], 1.0, 0.25)
    child, d_new = np.asarray(child), np.asarray(d_new)
    assert child[3] == 0.5 and d_new[3] == 1.0  # not selected
    assert d_new[0] == 1.0  # s = 0: d unchanged, x = u
    assert 1.0 * 1.0 < d_new[1] <= 1.375  # s > d: d grows by Δd ∈ [1, 1.5]
    assert 1 / 1.5 <= d_new[2] < 1.0  # s < d: d shrinks
    assert np.all((child >= 0) & (child <= 1))


def test_crossover_stays_in_unit_cube_and_good_count():
    rng = np.random.default_rng(3)
    for _ in range(200):
        a, b, c = rng.random((3, 6))
        x = np.asarray(crossover(rng, a, b, c, rng.random(), retries=100))
        assert np.all((x >= 0) & (x <= 1))
    sw = SwarmSettings(n_particles=10)
    assert good_count(0.0, 10, sw) == 7 and good_count(1.0, 10, sw) == 10  # GP=2 < 3: all good
    assert good_count(0.5, 10, sw) == 5  # g = 0.7 - 0.5*0.5 = 0.45, round(4.5) = 5
    assert good_count(0.0, 4, sw) == 3 and good_count(0.0, 3, sw) == 3  # round(2.1) = 2 < 3: all good


def test_settings_errors_name_the_field():
    with pytest.raises(MVMOSettingsError, match="archive_size"):
        MVMOSettings(archive_size=0)
    with pytest.raises(MVMOSettingsError, match="delta_d0"):
        MVMOSettings(delta_d0=1.5)
    with pytest.raises(MVMOSettingsError, match="bogus"):
        MVMOSampler(box(2), 10, 0, bogus=1)
    with pytest.raises(MVMOSettingsError, match="n_particles"):
        MVMOSHSampler(box(2), 10, 0, n_particles=0)


# ------------------------------------------------------------------ sampler behaviour
@pytest.mark.parametrize("cls", [MVMOSampler, MVMOSHSampler])
def test_seeded_determinism(cls):
    a = run_batches(cls(box(4), 200, seed=11), shifted_sphere, 10, 6)
    b = run_batches(cls(box(4), 200, seed=11), shifted_sphere, 10, 6)
    c = run_batches(cls(box(4), 200, seed=12), shifted_sphere, 10, 6)
    assert a == b and a != c


@pytest.mark.parametrize("cls", [MVMOSampler, MVMOSHSampler])
def test_json_round_trip_mid_run_gives_identical_continuation(cls):
    s1 = cls(box(5), 400, seed=7)
    run_batches(s1, rastrigin, 12, 5)
    pending = s1.ask(3)  # serialise with candidates still out
    state = json.dumps(s1.state_dict())
    s2 = sampler_from_state(json.loads(state))
    assert isinstance(s2, cls) and s2.pending == s1.pending
    for s in (s1, s2):
        s.tell([c.result(rastrigin(c.params)) for c in pending])
    assert run_batches(s1, rastrigin, 8, 5) == run_batches(s2, rastrigin, 8, 5)
    assert json.dumps(s1.state_dict()) == json.dumps(s2.state_dict())


@pytest.mark.parametrize("cls, bound", [(MVMOSampler, 1e-4), (MVMOSHSampler, 1e-4)])
def test_shifted_sphere_d10_reaches_small_error(cls, bound):
    # measured (seeds 0-2, batch 1): MVMO 4e-11..5e-9, MVMO-SH 4e-9..9e-7
    space = box(10)
    result = optimize(shifted_sphere, space, cls(space, 10_000, seed=0), batch_size=1)
    assert len(result.trials) == 10_000
    assert result.best.cost < bound


@pytest.mark.parametrize("f", [rosenbrock, rastrigin])
@pytest.mark.parametrize("cls", [MVMOSampler, MVMOSHSampler])
def test_beats_random_search_at_equal_budget(cls, f):
    space = box(5)
    mvmo = [optimize(f, space, cls(space, 1500, seed=s), 5).best.cost for s in range(3)]
    rand = [optimize(f, space, RandomSampler(space, 1500, seed=s), 5).best.cost for s in range(3)]
    assert np.median(mvmo) < 0.5 * np.median(rand)


def test_log_and_integer_variables_respected():
    space = SearchSpace((Param("w", 1e-4, 1e2, log=True), Param("n", 1, 9, integer=True), Param("a", 0, 1)))

    def f(p):
        assert isinstance(p["n"], int) and 1 <= p["n"] <= 9 and 1e-4 <= p["w"] <= 1e2
        return (math.log10(p["w"]) + 2.0) ** 2 + (p["n"] - 4) ** 2 + (p["a"] - 0.3) ** 2

    for cls in (MVMOSampler, MVMOSHSampler):
        best = optimize(f, space, cls(space, 600, seed=1), 4).best
        assert best.params["n"] == 4 and best.params["w"] == pytest.approx(1e-2, rel=0.05)
        assert best.x[1] == pytest.approx((4 - 1) / 8)  # archive holds the snapped integer point


@pytest.mark.parametrize("cls", [MVMOSampler, MVMOSHSampler])
def test_failing_evaluations_do_not_break_ask_tell(cls):
    space = box(3, 0.0, 1.0)

    def f(p):
        if p["x0"] > 0.7:
            raise RuntimeError("solver diverged")
        if p["x1"] > 0.8:
            return math.nan
        return (p["x0"] - 0.5) ** 2 + (p["x1"] - 0.5) ** 2 + p["x2"] ** 2

    results = [optimize(f, space, cls(space, 600, seed=seed), 6) for seed in range(3)]
    for result in results:
        failed = [t for t in result.trials if t.status == "failed"]
        assert failed and len(result.trials) == 600 and result.best.status == "ok"
        assert any("solver diverged" in t.error for t in failed)
        assert any("non-finite" in t.error for t in failed)
    # measured medians: MVMO 9e-5, MVMO-SH 2e-6 (random search at 600 evaluations: ~4e-3)
    assert np.median([r.best.cost for r in results]) < 1e-3


def test_start_point_is_asked_first_and_infeasible_ranks_below_feasible():
    space = box(2, 0.0, 1.0)
    s = MVMOSampler(space, 50, seed=0, start={"x0": 0.25, "x1": 0.75})
    first = s.ask(1)[0]
    assert first.params == {"x0": 0.25, "x1": 0.75}
    s.tell([first.result(0.0, feasible=False)])
    c = s.ask(1)[0]
    s.tell([c.result(10.0, feasible=True)])
    assert s.best_x.tolist() == list(c.x)  # the feasible trial is the archive best despite its cost


def test_budget_and_bad_tell():
    s = MVMOSampler(box(2), 5, seed=0)
    cands = s.ask(10)
    assert len(cands) == 5 and s.ask(1) == [] and not s.is_finished
    with pytest.raises(SamplerError, match="trial number 99"):
        s.tell([cands[0].result(1.0).__class__(99, cands[0].x, {}, 1.0)])
    s.tell([c.result(1.0) for c in cands])
    assert s.is_finished
    with pytest.raises(SamplerError, match="already told"):
        s.tell([cands[0].result(1.0)])
    with pytest.raises(SamplerError, match="n must be a positive integer"):
        s.ask(0)


def test_reference_code_schedules_linear_fs_and_rising_m():
    s = MVMOSettings(fs_ini=0.5, fs_power=1.0, m_ini_share=1 / 6, m_fin_share=0.5)
    assert fs_schedule(0.0, s) == 0.5 and fs_schedule(0.5, s) == pytest.approx(0.5 + 0.5 * 19.5)
    assert s.m_range(12) == (2, 6) and s.m_range(1) == (1, 1) and s.m_range(7) == (1, 4)
    assert m_schedule(1.0, 2, 6, rand=0.0) == 6  # m rises to round(D/2)
    with pytest.raises(MVMOSettingsError, match="m_fin_share"):
        MVMOSettings(m_fin_share=1.5)
    with pytest.raises(MVMOSettingsError, match="snap_prob"):
        MVMOSettings(snap_prob=-0.1)


def test_random_d_ini_spreads_within_its_band_and_needs_a_generator():
    s = MVMOSettings(d_ini_spread=0.5)
    d = np.array(Particle.start(50, s, np.random.default_rng(0)).d)
    assert np.all((d >= 0.5) & (d <= 1.5)) and d.std() > 0.1
    assert Particle.start(3, MVMOSettings()).d == (1.0, 1.0, 1.0)
    with pytest.raises(MVMOSettingsError, match="random generator"):
        Particle.start(3, s)


def _children(settings, n=400):
    rng = np.random.default_rng(5)
    s, d = [8.0] * 3, [8.0] * 3
    return np.array([mutate(rng, [0.5] * 3, [0.5] * 3, s, d, [0, 1, 2], 10.0, 0.25, settings)[0]
                     for _ in range(n)])


def test_widened_scale_spreads_offspring_and_snap_pins_boundary_values():
    classic, wide = _children(MVMOSettings()), _children(MVMOSettings(fs_random_prob=1.0))
    assert wide.std() > 2 * classic.std()  # 1 + 0.25·fs*·(1 − rand) is a flatter mapping than fs*·(1 + rand)
    snapped = _children(MVMOSettings(fs_random_prob=1.0, snap_prob=1.0, snap_band=0.3))
    assert not np.any((snapped > 0.7) & (snapped < 1.0)) and not np.any((snapped > 0.0) & (snapped < 0.3))
    assert np.any(snapped == 1.0) and np.any(snapped == 0.0)


def test_classic_settings_draw_the_same_random_stream_as_before():
    a, b = np.random.default_rng(9), np.random.default_rng(9)
    x = mutate(a, [0.5] * 3, [0.5] * 3, [4.0] * 3, [1.0] * 3, [0, 2], 2.0, 0.25)
    y = mutate(b, [0.5] * 3, [0.5] * 3, [4.0] * 3, [1.0] * 3, [0, 2], 2.0, 0.25, MVMOSettings())
    assert x == y and a.random() == b.random()


def test_restart_off_by_default_leaves_state_and_stream_unchanged():
    a, b = MVMOSampler(box(4), 120, seed=3), MVMOSampler(box(4), 120, seed=3, restart_patience=0.0)
    assert MVMOSettings().restart_patience == 0 and "restart" not in a.state_dict()["algorithm"]
    assert run_batches(a, rastrigin, 20, 3) == run_batches(b, rastrigin, 20, 3)
    assert not any("restart" in line for line in a.assumptions)


def test_restart_after_stall_empties_archive_and_restarts_schedules():
    s = MVMOSampler(box(3), 100, seed=5, restart_patience=0.2)
    run_batches(s, lambda p: 1.0, 21, 1)  # flat: trial 0 is the only improvement
    assert s.restart["count"] == 1 and s.restart["origin"] == 21 and len(s.particle.archive) == 0
    run_batches(s, lambda p: 1.0, 79, 1)
    # restarts at 21, 42, 63 (then fewer than 20 evaluations are left)
    assert s.restart["count"] == 3 and s.restart["origin"] == 63 and s.is_finished
    assert any("restart" in line for line in s.assumptions)
    with pytest.raises(MVMOSettingsError, match="restart_patience"):
        MVMOSettings(restart_patience=1.5)


def test_restart_state_round_trip_gives_identical_continuation():
    def stepped(p):  # plateaus: stalls, so the search restarts
        return float(np.floor(rastrigin(p) / 40.0))

    s1 = MVMOSampler(box(5), 300, seed=7, restart_patience=0.1)
    run_batches(s1, stepped, 30, 3)
    pending = s1.ask(2)
    state = json.dumps(s1.state_dict())
    s2 = sampler_from_state(json.loads(state))
    assert s2.restart == s1.restart
    for s in (s1, s2):
        s.tell([c.result(stepped(c.params)) for c in pending])
    assert run_batches(s1, stepped, 40, 3) == run_batches(s2, stepped, 40, 3)
    assert s1.restart["count"] >= 1 and json.dumps(s1.state_dict()) == json.dumps(s2.state_dict())


def test_broad_share_redraws_every_variable_early_then_follows_the_m_schedule():
    settings = MVMOSettings(broad_share=0.3)
    particle = Particle.start(6, settings)
    for i in range(8):  # an archive with variance in every variable
        particle = particle.record(np.random.default_rng(i).random(6), float(i), True)
    rng, parent = np.random.default_rng(1), np.array(particle.archive.rows[0])
    for ff, changed in ((0.0, 6), (0.29, 6)):
        child, _ = offspring(rng, particle, settings, ff)
        assert np.count_nonzero(np.asarray(child) != parent) == changed
    child, _ = offspring(rng, particle, settings, 0.99)  # m <= m_ini = D/2 + 1 = 4 after the phase
    assert 1 <= np.count_nonzero(np.asarray(child) != parent) <= 4
    with pytest.raises(MVMOSettingsError, match="broad_share"):
        MVMOSettings(broad_share=1.0)


def test_early_particles_run_round_robin_then_the_best_archive_continues():
    s = MVMOSampler(box(3), 40, seed=2, early_particles=2, early_share=0.5)
    xs = {}

    def odd_is_better(c):
        xs[c.number] = c.x
        return c.result(0.0 if c.number % 2 else 1.0 + c.number)

    for _ in range(20):  # the early phase: trial numbers 0..19
        s.tell([odd_is_better(c) for c in s.ask(1)])
    assert len(s.early) == 1
    assert set(s.particle.archive.rows) == {xs[n] for n in range(0, 20, 2)}
    assert set(s.early[0].archive.rows) == {xs[n] for n in range(1, 20, 2)}
    s.tell([odd_is_better(c) for c in s.ask(1)])  # trial 20: the odd particle (best cost 0) is kept
    assert s.early == [] and {xs[n] for n in range(1, 20, 2)} <= set(s.particle.archive.rows)
    assert xs[20] in s.particle.archive.rows and "early" in s.state_dict()["algorithm"]
    with pytest.raises(MVMOSettingsError, match="early_particles"):
        MVMOSettings(early_particles=0)


def test_early_particles_off_by_default_leaves_state_and_stream_unchanged():
    a = MVMOSampler(box(4), 120, seed=3)
    b = MVMOSampler(box(4), 120, seed=3, early_particles=3)  # early_share = 0: off
    c = MVMOSampler(box(4), 120, seed=3, early_share=0.4)  # one particle: off
    assert "early" not in a.state_dict()["algorithm"] and a.early == b.early == c.early == []
    logs = [run_batches(s, rastrigin, 20, 3) for s in (a, b, c)]
    assert logs[0] == logs[1] == logs[2]


def test_early_particles_state_round_trip_gives_identical_continuation():
    s1 = MVMOSampler(box(5), 200, seed=7, early_particles=3, early_share=0.3, broad_share=0.1,
                     crossover_prob=0.5)
    run_batches(s1, rastrigin, 10, 3)  # mid early phase (60 trial numbers)
    pending = s1.ask(2)
    s2 = sampler_from_state(json.loads(json.dumps(s1.state_dict())))
    assert len(s2.early) == 2 and s2.early == s1.early
    for s in (s1, s2):
        s.tell([c.result(rastrigin(c.params)) for c in pending])
    assert run_batches(s1, rastrigin, 40, 3) == run_batches(s2, rastrigin, 40, 3)  # crosses the switch
    assert s1.early == [] and json.dumps(s1.state_dict()) == json.dumps(s2.state_dict())


def test_crossover_moves_every_variable_along_an_archive_direction():
    def changed(sampler):  # variables of the next child that differ from the archive best
        best = sampler.particle.archive.best_x
        return np.count_nonzero(np.asarray(sampler.ask(1)[0].x) != best)

    plain = MVMOSampler(box(6), 100, seed=1, crossover_prob=0.0)
    xo = MVMOSampler(box(6), 100, seed=1, crossover_prob=1.0)
    for s in (plain, xo):
        run_batches(s, rastrigin, 10, 1)
    assert changed(plain) <= 3  # m <= round(D/6) .. round(D/2) at ff = 0.1
    assert changed(xo) == 6  # x_best + β(x_best − x_r): the random other member differs everywhere
    assert MVMOSettings().crossover_prob == 0 and DEFAULT_SETTINGS.crossover_prob > 0  # on in 'mvmo' only
    classic = MVMOClassicSampler(box(4), 60, seed=4)
    off = MVMOSampler(box(4), 60, seed=4, settings=MVMOSettings())
    assert run_batches(classic, rastrigin, 20, 3) == run_batches(off, rastrigin, 20, 3)
    assert any("crossover" in line for line in xo.assumptions)
    assert not any("crossover" in line for line in classic.assumptions)
    with pytest.raises(MVMOSettingsError, match="crossover_prob"):
        MVMOSettings(crossover_prob=1.5)


def test_mvmo_sh_rejects_the_single_particle_settings_by_name():
    for name, value in (("crossover_prob", 0.5), ("early_particles", 2), ("restart_patience", 0.1)):
        with pytest.raises(MVMOSettingsError, match=name):
            MVMOSHSampler(box(3), 50, seed=0, **{name: value})
    assert MVMOSHSampler(box(3), 50, seed=0, broad_share=0.2).settings.broad_share == 0.2
