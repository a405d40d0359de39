"""Tuning layer: cost (eq. 5.18), the pure evaluate worker, tuning presets and the tune() loop."""

from __future__ import annotations

import math
import pickle
import re

import pytest

from mcas.errors import McatuneError
from mcas.registry import get_mca, mca_names
from tuner.cost import (
    CostWeights,
    TuningProblem,
    TuningProblemError,
    clear_context_cache,
    evaluate,
    weighted_cost,
)
from tuner.presets import (
    TuningPresetError,
    default_preset,
    load_tuning_preset,
    parse_tuning_preset,
    tuning_preset_names,
)
from tuner.space import Param, SearchSpace
from tuner.tuning import tune

ZYRO_SPACE = SearchSpace((Param("q2", 0.005, 0.5, log=True), Param("r2", 0.69, 6900.0, log=True)))
GOOD_PRESET = {
    "criteria": "zyro-AT2",
    "weights": {"P": 256, "omega": 64, "omega_dot": 64, "sc": 4, "tr": 1, "fsh": 64, "Wo": 64},
    "scale": 0.4,
    "space": {"q1": {"low": 19.9, "high": 1990.0, "log": True}},
}


# ------------------------------------------------------------------ cost
def test_weighted_cost_is_the_weighted_sum_by_hand():
    w = CostWeights(P=1, fsh=2, omega=4, omega_dot=8, sc=16, tr=32, Wo=64)
    J = {"J_P": 1.0, "J_fsh": 0.5, "J_omega": 0.25, "J_omega_dot": 0.125, "J_sc": 0.0625, "J_tr": 0.03125,
         "J_Wo": 0.015625}
    assert weighted_cost(w, J) == pytest.approx(7 * 1.0)  # each term is exactly 1


def test_zero_weight_drops_an_overflowed_penalty():
    w = CostWeights(P=1, fsh=0, omega=0, omega_dot=0, sc=0, tr=0, Wo=0)
    J = {"J_P": 2.0, "J_fsh": math.inf, "J_omega": 0, "J_omega_dot": 0, "J_sc": 0, "J_tr": math.inf,
         "J_Wo": 0}
    assert weighted_cost(w, J) == 2.0


def test_bad_weight_names_the_field():
    with pytest.raises(TuningProblemError, match=r"weights\.omega"):
        CostWeights(omega=-1.0)
    with pytest.raises(TuningProblemError, match=r"weights\.Pz"):
        CostWeights.from_mapping({"Pz": 1.0})


def test_evaluation_cost_equals_sum_of_weighted_penalties():
    w = CostWeights(P=3, fsh=5, omega=7, omega_dot=11, sc=13, tr=17, Wo=19)
    problem = TuningProblem("zyro", ZYRO_SPACE, criteria="zyro-AT2", weights=w, scale=0.5)
    ev = evaluate(problem, {"q2": 0.05, "r2": 69.0})
    assert ev.status == "ok" and ev.error is None
    by_hand = sum(getattr(w, k) * ev.penalties[f"J_{k}"] for k in ("P", "fsh", "omega", "omega_dot", "sc",
                                                                    "tr", "Wo"))
    assert ev.cost == pytest.approx(by_hand, rel=1e-12)
    assert ev.penalties["J_sc"] > 0  # k_S ≈ 0.5 is above the AT2 range k_S ∈ [0.4, 0.4]
    assert ev.k == 0.5 and ev.k_S == pytest.approx(0.5, abs=0.01)
    assert ev.feasible == bool(ev.G[0]) and ev.MF == 8 * ev.G[0] + 4 * ev.G[1] + 2 * ev.G[2] + ev.G[3]


def test_evaluate_is_pure_and_problem_picklable():
    problem = TuningProblem("zyro", ZYRO_SPACE, scale=0.4)
    clone = pickle.loads(pickle.dumps(problem))
    assert clone == problem
    a, b = evaluate(problem, {"q2": 0.1, "r2": 10.0}), evaluate(clone, {"q2": 0.1, "r2": 10.0})
    assert (a.cost, a.MF, a.penalties) == (b.cost, b.MF, b.penalties)


def test_scale_in_space_moves_k_S():
    space = SearchSpace((Param("q2", 0.005, 0.5, log=True), Param("k", 0.4, 1.0)))
    problem = TuningProblem("zyro", space, criteria="zyro-AT1", scale=None)
    low, high = evaluate(problem, {"q2": 0.05, "k": 0.4}), evaluate(problem, {"q2": 0.05, "k": 0.8})
    assert low.k == 0.4 and high.k == 0.8
    assert high.k_S == pytest.approx(2 * low.k_S, rel=0.02)  # k_S = k·k_S1 with k_S1 ≈ const


def test_failing_parameter_becomes_failed_evaluation_with_reason():
    space = SearchSpace((Param("q1", -10.0, 10.0),))
    ev = evaluate(TuningProblem("zyro", space), {"q1": -1.0})
    assert ev.status == "failed" and not ev.ok and not ev.feasible
    assert "q1" in ev.error and "FieldError" in ev.error  # a ValueError naming its field
    assert math.isnan(ev.cost) and ev.MF is None


def test_missing_track_file_is_named_when_the_problem_is_built():
    with pytest.raises(TuningProblemError, match="track: .*no-such-track.csv"):
        TuningProblem("zyro", ZYRO_SPACE, track="no-such-track.csv")


def test_a_bad_track_snapshot_fails_the_evaluation_without_raising():
    problem = TuningProblem("zyro", ZYRO_SPACE, track="ride.csv", track_csv="t[s],f_y[m/s^2]\n0,0\n")
    ev = evaluate(problem, {"q2": 0.05, "r2": 69.0})
    assert ev.status == "failed" and "at least 3 samples" in ev.error


def test_a_csv_track_is_read_once_into_the_problem(tmp_path):
    """Workers (and a resume) use the snapshot: deleting or editing the file changes nothing."""
    from mcas.tracks import get_track, write_track_csv

    path = tmp_path / "ride.csv"
    write_track_csv(get_track("lane-change"), path)
    problem = TuningProblem("zyro", ZYRO_SPACE, track=str(path))
    assert problem.track_csv == path.read_text()
    params = {"q2": 0.05, "r2": 69.0}
    first = evaluate(problem, params)
    path.write_text("t[s],f_y[m/s^2]\n0,0\n")
    clear_context_cache()
    again = evaluate(problem, params)
    path.unlink()
    assert first.ok and again.ok and again.cost == first.cost and again.MF == first.MF


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"mca": "nope"}, "mca"), ({"space": SearchSpace((Param("zz", 0, 1),))}, r"space\.zz"),
     ({"scale": -1.0}, "scale"), ({"fixed": {"q2": 1.0}}, r"fixed\.q2"),
     ({"fixed": {"bogus": 1.0}}, "bogus")],
)
def test_bad_problem_names_the_field(kwargs, field):
    args = {"mca": "zyro", "space": ZYRO_SPACE, **kwargs}
    with pytest.raises(McatuneError, match=field) as err:  # a parameter name: the MCA's own rule
        TuningProblem(**args)
    assert re.search(field, err.value.field)  # the field as data, not only in the text


def test_k_in_space_and_fixed_scale_conflict():
    space = SearchSpace((Param("k", 0.4, 1.0),))
    with pytest.raises(TuningProblemError, match="scale"):
        TuningProblem("zyro", space, scale=0.4)


# ------------------------------------------------------------------ presets
def test_zyro_presets_follow_table_5_13():
    assert tuning_preset_names("ZyRo") == ["default", "frontier", "AT1", "AT2", "AT3"]
    at1 = load_tuning_preset("zyro", "at1")
    assert at1.criteria == "zyro-AT1" and at1.tunes_scale and at1.scale is None
    assert at1.weights.as_dict() == {"P": 1024, "fsh": 64, "omega": 512, "omega_dot": 64, "sc": 16, "tr": 0,
                                     "Wo": 64, "MF": 0, "MF_target": 15, "kS": 0,
                                     "violation": 0}  # thesis weights only
    space = {p.name: p for p in at1.space.params}
    assert (space["k"].low, space["k"].high) == (0.4, 1.0)
    assert (space["c"].low, space["c"].high) == (1.0, 1000.0)  # 1/c ∈ [0.001, 1] s
    assert (space["gamma"].low, space["gamma"].high) == (1.0, 100.0)  # 1/γ ∈ [0.01, 1] s
    # q1 keeps the printed decade width (2 decades) centred on the default 199
    q1 = space["q1"]
    assert math.log10(q1.high / q1.low) == pytest.approx(2.0, abs=1e-3)
    assert math.sqrt(q1.low * q1.high) == pytest.approx(199.0, rel=1e-3)
    assert dict(at1.thesis_ranges)["q1"] == (0.001, 0.1)
    at3 = load_tuning_preset("zyro", "AT3")
    assert at3.scale == 0.4 and not at3.tunes_scale and at3.weights.tr == 4 and at3.criteria == "zyro-AT3"


def test_clrn_presets_follow_table_c1():
    at2 = load_tuning_preset("CLRN", "AT2")
    space = {p.name: (p.low, p.high) for p in at2.space.params}
    assert space == {"hp_omega_n": (0.0, 12.0), "hp_zeta": (0.0, 1.0), "hp_omega_b": (0.0, 1.0),
                     "lp_omega_n": (0.0, 3.0)}
    assert at2.weights.fsh == 2 and at2.weights.Wo == 0 and at2.criteria == "clrn-AT"


@pytest.mark.parametrize("mca", mca_names())
def test_every_registered_mca_has_a_valid_default_preset(mca):
    preset = load_tuning_preset(mca, "default")
    spec = get_mca(mca)
    defaults = {f["name"]: f["default"] for f in spec.schema()}
    assert preset.scale == 0.4 and preset.weights == CostWeights(P=256, omega=64, omega_dot=64, sc=4, tr=1,
                                                                 fsh=64, Wo=64, MF=1000,
                                                                 violation=100)
    for p in preset.space.params:
        assert p.low <= defaults[p.name] <= p.high, p.name
        if p.log:  # two decades around the default unless clipped to the admissible limits
            assert p.high / p.low <= 100.0 * (1 + 1e-9)
            assert math.sqrt(p.low * p.high) == pytest.approx(defaults[p.name], rel=1e-9) \
                or p.high / p.low < 100.0 * (1 - 1e-9)
    problem = preset.problem()
    assert problem.mca == spec.name and problem.scale == 0.4
    for name in tuning_preset_names(mca):
        load_tuning_preset(mca, name).problem(scale=None)


def test_generated_default_preset_ranges():
    preset = default_preset(get_mca("zyro"))
    q1 = {p.name: p for p in preset.space.params}["q1"]
    assert q1.log and q1.low == pytest.approx(19.9) and q1.high == pytest.approx(1990.0)


def test_preset_scale_override():
    assert load_tuning_preset("zyro", "AT2").problem(scale=0.6).scale == 0.6
    with pytest.raises(TuningPresetError, match="scale"):
        load_tuning_preset("zyro", "AT1").problem(scale=0.6)


def test_unknown_preset_lists_the_known_ones():
    with pytest.raises(TuningPresetError, match="AT1"):
        load_tuning_preset("zyro", "AT9")


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"colour": "red"}, r"AT\.colour"),
        ({"criteria": "no-such-profile"}, r"AT\.criteria"),
        ({"weights": {"P": -1}}, r"AT\.weights\.P"),
        ({"weights": {"Q": 1}}, r"AT\.weights\.Q"),
        ({"space": {"q9": {"low": 1, "high": 2}}}, r"space\.q9"),
        ({"space": {"q1": {"low": 5, "high": 2}}}, r"space\.q1"),
        ({"space": {"q1": {"low": 1}}}, r"space\.q1\.high"),
        ({"space": {"q1": {"low": 1, "high": 2, "log": "yes"}}}, r"space\.q1\.log"),
        ({"space": {"q1": {"low": -1, "high": 2}}}, r"space\.q1.*admissible"),
        ({"space": {}}, r"AT\.space"),
        ({"scale": {"low": 0.4}}, r"AT\.scale"),
        ({"scale": "big"}, r"AT\.scale"),
        ({"fixed": {"q1": 3.0}}, r"fixed\.q1"),
        ({"base_preset": "nope"}, r"AT\.base_preset"),
        ({"assumptions": "text"}, r"AT\.assumptions"),
    ],
)
def test_bad_preset_names_the_field(change, field):
    with pytest.raises(McatuneError, match=field):
        parse_tuning_preset(get_mca("zyro"), "AT", {**GOOD_PRESET, **change})


def test_good_preset_mapping_parses():
    preset = parse_tuning_preset(get_mca("zyro"), "AT", GOOD_PRESET)
    assert preset.space.names == ("q1",) and preset.scale == 0.4


def test_clg_preset_file_matches_clg_parameters():
    clg = pytest.importorskip("mcas.algorithms.clg")
    from importlib import resources

    import yaml

    data = yaml.safe_load(resources.files("tuner").joinpath("data/presets/clg.yaml").read_text())
    for name, entry in data.items():
        preset = parse_tuning_preset(clg.SPEC, name, entry)
        assert set(preset.space.names) >= {"alpha_omega_n", "alpha_zeta", "alpha_omega_b"}


# ------------------------------------------------------------------ tune loop
def _clrn_problem() -> TuningProblem:
    return load_tuning_preset("clrn", "AT2").problem()


def test_tune_is_deterministic_per_seed():
    problem = _clrn_problem()
    a = tune(problem, "mvmo", 12, batch_size=3, seed=5)
    b = tune(problem, "mvmo", 12, batch_size=3, seed=5)
    c = tune(problem, "mvmo", 12, batch_size=3, seed=6)
    assert [t.evaluation.cost for t in a.trials] == [t.evaluation.cost for t in b.trials]
    assert [t.evaluation.params for t in a.trials] != [t.evaluation.params for t in c.trials]
    assert [t.number for t in a.trials] == list(range(12)) and a.evaluations == 12
    assert a.seed == 5 and a.sampler == "mvmo" and a.batch_size == 3 and a.wall_s > 0


def test_a_preset_instead_of_a_problem_is_a_clear_error():
    preset = load_tuning_preset("zyro", "AT1")
    with pytest.raises(TypeError, match=r"expected a TuningProblem, got TuningPreset \(.*\.problem\(\)"):
        tune(preset, "random", 3, seed=0)


def test_failed_evaluations_do_not_stop_the_run():
    space = SearchSpace((Param("q1", -200.0, 400.0), Param("q2", 0.005, 0.5, log=True)))
    problem = TuningProblem("zyro", space, criteria="zyro-AT2", scale=0.4)
    result = tune(problem, "random", 10, seed=3)
    failed = [t for t in result.trials if t.evaluation.status == "failed"]
    ok = [t for t in result.trials if t.evaluation.status == "ok"]
    assert result.evaluations == 10 and failed and ok
    assert all("q1" in t.evaluation.error for t in failed)
    assert all(t.evaluation.params["q1"] < 0 for t in failed)
    assert result.best.evaluation.status == "ok" and result.failed == len(failed)


def test_on_batch_gets_trials_and_a_resumable_state():
    from tuner.samplers import sampler_from_state

    seen = []
    problem = _clrn_problem()
    result = tune(problem, "mvmo", 8, batch_size=4, seed=2,
                  on_batch=lambda trials, state: seen.append(([t.number for t in trials], state)))
    assert [s[0] for s in seen] == [[0, 1, 2, 3], [4, 5, 6, 7]]
    resumed = sampler_from_state(seen[0][1])  # checkpoint after the first batch
    rest = tune(problem, resumed, batch_size=4)
    assert [t.evaluation.cost for t in rest.trials] == [t.evaluation.cost for t in result.trials[4:]]


def test_progress_reports_best_so_far():
    infos = []
    tune(_clrn_problem(), "random", 6, batch_size=2, seed=1, progress=infos.append)
    assert [i.done for i in infos] == [2, 4, 6]
    costs = [i.best_cost for i in infos]
    assert costs == sorted(costs, reverse=True)  # best-so-far never gets worse


def test_stop_ends_the_run_after_the_batch_that_meets_it():
    problem = _clrn_problem()
    full = tune(problem, "random", 12, batch_size=2, seed=4)
    seen = []

    def stop(records):
        seen.append(len(records))
        return len(records) >= 5  # met inside the third batch: that batch still completes

    early = tune(problem, "random", 12, batch_size=2, seed=4, stop=stop)
    assert seen == [2, 4, 6] and early.evaluations == 6
    assert [t.evaluation.cost for t in early.trials] == [t.evaluation.cost for t in full.trials[:6]]


def test_small_zyro_tune_improves_its_cost():
    problem = load_tuning_preset("zyro", "AT2").problem()
    result = tune(problem, "mvmo", 40, batch_size=1, seed=0)
    first = result.trials[0].evaluation
    assert result.best.evaluation.cost < first.cost
    assert result.best_MF is not None and result.best_MF >= first.MF
    assert result.best.rank <= result.trials[0].rank


def test_scalar_mapping_fast_path_equals_the_array_mapping():
    import numpy as np

    from tuner.mvmo_core import mapped_scalar, mapped_value

    rng = np.random.default_rng(0)
    for _ in range(200):
        u, xbar = rng.random(2)
        s1, s2 = rng.random(2) * 40
        expected = float(mapped_value(u, xbar, s1, s2))
        assert mapped_scalar(u, xbar, s1, s2) == pytest.approx(expected, abs=1e-14)


def test_mf_first_term_and_preset_start_point():
    from tuner.cost import preset_start_point

    pen = {f"J_{k}": 0.5 for k in ("P", "fsh", "omega", "omega_dot", "sc", "tr", "Wo")}
    w = CostWeights(P=1, fsh=0, omega=0, omega_dot=0, sc=0, tr=0, Wo=0, MF=10)
    assert weighted_cost(w, pen, MF=12) == pytest.approx(0.5 + 10 * 3)
    assert weighted_cost(w, pen, MF=15) == pytest.approx(0.5)
    assert weighted_cost(CostWeights(P=1, fsh=0, omega=0, omega_dot=0, sc=0, tr=0, Wo=0), pen, MF=3) == 0.5
    default = load_tuning_preset("clrn", "default")
    assert default.weights.MF > 0  # generated presets maximise MF first
    start = preset_start_point(default.problem())
    from mcas.registry import get_mca
    base = get_mca("clrn").preset("default")
    assert start == {p.name: getattr(base, p.name) for p in default.space.params}
    at1 = load_tuning_preset("zyro", "AT1").problem()
    assert preset_start_point(at1)["k"] == 0.4


def test_frontier_preset_frees_k_and_asks_for_mf_14_then_largest_k_s():
    from tuner.cost import weighted_cost as wc

    for mca in ("zyro", "clrn"):
        fp = load_tuning_preset(mca, "frontier")
        assert fp.tunes_scale and fp.scale is None and "frontier" in tuning_preset_names(mca)
        w = fp.weights
        zero = {f"J_{k}": 0.0 for k in ("P", "fsh", "omega", "omega_dot", "sc", "tr", "Wo")}
        # any MF >= 14 beats MF 13; among MF >= 14 the larger k_S wins
        assert wc(w, zero, MF=14, k_S=0.5) < wc(w, zero, MF=13, k_S=0.99)
        assert wc(w, zero, MF=14, k_S=0.9) < wc(w, zero, MF=15, k_S=0.6)


def test_generated_presets_respect_integer_and_untunable_parameters():
    mpc = load_tuning_preset("mpc", "default")
    space = {p.name: p for p in mpc.space.params}
    assert space["Np"].integer and space["Nc"].integer  # horizons are whole numbers
    assert "T_mpc" not in space  # must stay a multiple of the track's Ts: not searched
    assert load_tuning_preset("exmpcfk", "default").space.params[0].name != "T_mpc"
    # every candidate the default preset proposes is a valid MPC parameter set
    from tuner.samplers import make_sampler
    problem = mpc.problem()
    for cand in make_sampler("random", mpc.space, 20, seed=3).ask(20):
        params, _ = problem.mca_params(cand.params)
        assert float(params.Np).is_integer() and float(params.Nc).is_integer()
