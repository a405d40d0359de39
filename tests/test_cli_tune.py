"""`mcatune tune`: --json keys on a small budget, human summary, bad input exits 2."""

from __future__ import annotations

import json

import pytest

from service.cli import main

SIMULATE_KEYS = {"mca", "scale", "MF", "level", "G", "bits", "k_S", "k_S1", "k_a", "e_f_sh", "e_f_sh_surge",
                 "max_omega", "max_omega_dot", "performance_indicator", "good_criterion",
                 "normalized_good_criterion", "penalties", "runtime_s", "assumptions"}
TUNE_KEYS = {"study_id", "best", "evaluations", "wall_s", "sampler"}


def run(capsys, *argv):
    code = main(["tune", *argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_tune_json_has_simulate_and_tune_keys(capsys):
    code, out, _ = run(capsys, "--mca", "clrn", "--preset", "AT2", "--budget", "6", "--seed", "1",
                       "--backend", "sequential", "--no-progress", "--json")
    assert code == 0
    d = json.loads(out)
    assert SIMULATE_KEYS | TUNE_KEYS <= set(d)
    assert d["mca"] == "CLRN" and d["evaluations"] == 6 and d["sampler"] == "mvmo" and d["seed"] == 1
    best = d["best"]
    assert {"params", "cost", "MF", "feasible", "k_S", "penalties"} <= set(best)
    assert set(best["params"]) == {"hp_omega_n", "hp_zeta", "hp_omega_b", "lp_omega_n"}
    assert best["MF"] == d["MF"] and best["k_S"] == pytest.approx(d["k_S"])  # the best ride is re-simulated
    assert d["scale"] == 0.4 and len(d["study_id"]) == 36
    assert any(a.startswith("cost:") for a in d["assumptions"])
    assert any(a.startswith("mvmo:") for a in d["assumptions"])


def test_tune_human_summary_and_progress_bar(capsys):
    code, out, err = run(capsys, "--mca", "zyro", "--preset", "AT1", "--budget", "3", "--seed", "2",
                         "--backend", "sequential", "--sampler", "random")
    assert code == 0
    assert "Best parameters:" in out and "MF =" in out and "k_S =" in out and "evaluations 3" in out
    assert "tune ZyRo/AT1" in err  # tqdm bar on stderr


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--mca", "nope", "--budget", "3"], "nope"),
        (["--mca", "zyro", "--budget", "0"], "error: budget: Input should be greater than or equal to 1"),
        (["--mca", "zyro", "--budget", "3", "--preset", "AT9"], "error: preset: unknown tuning preset 'AT9'"),
        (["--mca", "zyro", "--budget", "3", "--preset", "AT1", "--scale", "0.5"], "scale"),
        (["--mca", "zyro", "--budget", "3", "--scale", "7"], "scale"),
        (["--mca", "zyro", "--budget", "3", "--workers", "0"], "--workers"),
        (["--mca", "zyro", "--budget", "3", "--batch-size", "0"],
         "batch_size: Input should be greater than or equal to 1"),
        (["--mca", "zyro", "--budget", "3", "--track", "missing.csv"], "missing.csv"),
        (["--mca", "zyro", "--budget", "3", "--sampler-option", "fs_fin"], "--sampler-option"),
        (["--mca", "zyro", "--budget", "3", "--sampler-option", "n_particles=9"],
         "sampler_options.n_particles"),
        (["--mca", "zyro", "--budget", "3", "--sampler", "de", "--sampler-option", "strategy=best9bin"],
         "best9bin"),
    ],
)
def test_bad_input_exits_2_naming_the_field(capsys, argv, message):
    code, out, err = run(capsys, *argv, "--no-progress", "--backend", "sequential")
    assert code == 2 and out == ""
    assert message in err and err.startswith("mcatune: error:")


def test_sampler_options_are_used_and_reported(capsys):
    code, out, _ = run(capsys, "--mca", "zyro", "--preset", "AT1", "--budget", "8", "--seed", "3",
                       "--backend", "sequential", "--no-progress", "--json", "--sampler", "de",
                       "--sampler-option", "popsize=2", "--sampler-option", "mutation=[0.4, 0.9]",
                       "--sampler-option", "strategy=rand1bin")
    assert code == 0
    d = json.loads(out)
    assert d["sampler_options"] == {"popsize": 2, "mutation": [0.4, 0.9], "strategy": "rand1bin"}
    assert any("rand1bin, popsize 2*D, mutation (0.4, 0.9)" in a for a in d["assumptions"])


def test_unknown_sampler_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["tune", "--mca", "zyro", "--budget", "3", "--sampler", "annealing"])
    assert exc.value.code == 2
    assert "--sampler" in capsys.readouterr().err


def test_frontier_reports_the_largest_k_s_with_mf_14(capsys):
    code = main(["frontier", "--mca", "zyro", "--budget", "24", "--seed", "0", "--backend", "sequential",
                 "--no-progress", "--json"])
    rows = json.loads(capsys.readouterr().out)
    assert code == 0 and [r["mca"] for r in rows] == ["ZyRo"]
    r = rows[0]
    # the start point (tuned defaults at k = 0.4) already has MF >= 14, so k_S >= ~0.4
    assert r["MF"] >= 14 and r["k_S"] >= 0.39 and r["evaluations"] == 24 and r["thesis_k_S"] == 0.92


def test_mpc_on_a_ride_it_cannot_run_is_refused_before_the_budget(capsys, tmp_path):
    """T_mpc = 0.125 s is not whole samples of a 20 Hz ride: the study is refused up front (exit 2,
    naming the track and T_mpc with the nearest admissible values), not run as 2000 failures."""
    ride = tmp_path / "ride20hz.csv"
    ride.write_text("t[s],f_y[m/s^2]\n" + "".join(f"{i * 0.05:.2f},{1.0 if 40 < i < 120 else 0.0}\n"
                                                   for i in range(300)))
    db = tmp_path / "s.db"
    for mca in ("mpc", "exmpcfk"):
        code, out, err = run(capsys, "--mca", mca, "--budget", "2000", "--track", str(ride),
                             "--db", f"sqlite:///{db}", "--no-progress", "--backend", "sequential")
        assert code == 2 and out == ""
        assert err.startswith("mcatune: error: track:") and "T_mpc" in err and "0.1 s or 0.15 s" in err
    code, _, _ = run(capsys, "--mca", "zyro", "--budget", "2", "--track", str(ride), "--db", f"sqlite:///{db}",
                     "--no-progress", "--backend", "sequential")
    assert code == 0  # the same ride is fine for an MCA without an MPC step
    held = tmp_path / "held.yaml"
    held.write_text("T_mpc: 0.1\nS_max: 5\n")  # 0.1 s = 2 samples of the ride
    code, out, err = run(capsys, "--mca", "mpc", "--budget", "3", "--seed", "0", "--track", str(ride),
                         "--params", str(held), "--db", f"sqlite:///{db}", "--no-progress", "--backend",
                         "sequential", "--json")
    report = json.loads(out)
    assert code == 0, err
    assert report["held_params"] == {"T_mpc": 0.1, "S_max": 5.0} and "T_mpc" not in report["best"]["params"]
    assert "held fixed by the study (not searched): T_mpc=0.1, S_max=5.0" in report["assumptions"]
    code, out, err = run(capsys, "--mca", "mpc", "--budget", "2", "--track", str(ride), "--params", str(held),
                         "--param", "S_max=6", "--param", "v_max=2.5", "--db", f"sqlite:///{db}",
                         "--no-progress", "--backend", "sequential", "--json")
    assert code == 0, err  # --param wins over the file
    assert json.loads(out)["held_params"] == {"T_mpc": 0.1, "S_max": 6.0, "v_max": 2.5}


@pytest.mark.parametrize(("content", "flags", "message"), [
    (None, [], "--params: no such file"),
    ("T_mpc: [0.1\n", [], "not valid YAML/JSON"),
    ("- 0.1\n", [], "expected a mapping"),
    ("T_mpc: 0.1\nbogus: 1\n", [], "error: params.bogus: not a parameter of MPC"),
    ("T_mpc: -0.1\n", [], "error: params.T_mpc: -0.1 outside its admissible range"),
    ("T_mpc: 0.125\n", ["--param", "S_max"], "--param: expected NAME=VALUE, got 'S_max'"),
    ("T_mpc: 0.125\n", ["--param", "S_max=true"], "params.S_max: expected a number, got True"),
])
def test_bad_held_params_exit_2_naming_them(capsys, tmp_path, content, flags, message):
    path = tmp_path / "held.yaml"
    if content is not None:
        path.write_text(content)
    code, out, err = run(capsys, "--mca", "mpc", "--budget", "3", "--params", str(path), *flags, "--db",
                         f"sqlite:///{tmp_path / 's.db'}", "--no-progress", "--backend", "sequential")
    assert code == 2 and out == "" and message in err, err
