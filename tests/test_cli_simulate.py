"""`mcatune simulate`: JSON contract, human table, plot/export files, bad input → exit 2."""

import json
import subprocess
import sys

import numpy as np
import pytest

from service.cli import main

REQUIRED_KEYS = {"mca", "scale", "MF", "level", "G", "bits", "k_S", "k_S1", "k_a", "e_f_sh",
                 "e_f_sh_surge", "max_omega", "max_omega_dot", "performance_indicator", "good_criterion",
                 "normalized_good_criterion", "penalties", "runtime_s", "assumptions"}


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("mca", ["zyro", "CLRN"])
def test_default_presets_reach_high_mf_at_k04(capsys, mca):
    code, out, _ = run_cli(capsys, "simulate", "--mca", mca, "--scale", "0.4", "--json")
    assert code == 0
    d = json.loads(out)
    assert REQUIRED_KEYS <= set(d)
    assert d["MF"] >= 14 and d["level"] == "High"
    assert len(d["G"]) == 4 and d["MF"] == 8 * d["G"][0] + 4 * d["G"][1] + 2 * d["G"][2] + d["G"][3]
    assert set(d["penalties"]) == {"J_P", "J_fsh", "J_omega", "J_omega_dot", "J_sc", "J_tr", "J_Wo"}
    assert set(d["performance_indicator"]) >= {"lambda1", "lambda2"}
    assert "partial" in d["good_criterion"]
    assert any("workspace" in a for a in d["assumptions"])  # our box is named as ours
    assert d["scale"] == 0.4 and d["runtime_s"] > 0


def test_human_table_has_tab_b11_columns(capsys):
    code, out, _ = run_cli(capsys, "simulate", "--mca", "zyro")
    assert code == 0
    for col in ("x_E", "psi_E", "alpha", "omega_Sx", "omega_dot_Sx", "e_sh", "k_S", "k_a", "MF"):
        assert col in out
    assert "Assumptions in force" in out


def test_all_prints_one_row_per_mca(capsys):
    from mcas.registry import mca_names
    code, out, _ = run_cli(capsys, "simulate", "--mca", "all", "--json")
    assert code == 0
    rows = json.loads(out)
    assert [r["mca"] for r in rows] == mca_names()
    assert all(any("workspace" in a for a in r["assumptions"]) for r in rows)
    code, out, _ = run_cli(capsys, "simulate", "--mca", "all")
    assert code == 0 and out.rstrip().endswith("--json lists them per MCA")


def test_plot_and_export_write_files(capsys, tmp_path):
    png, csv = tmp_path / "ride.png", tmp_path / "ride.csv"
    code, _, _ = run_cli(capsys, "simulate", "--mca", "clrn", "--plot", str(png), "--export", str(csv),
                         "--rsi-cycle", "0.004")
    assert code == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("t[s],x_E[m]")
    t = np.array([float(line.split(",")[0]) for line in lines[1:]])
    assert np.allclose(np.diff(t), 0.004)


def test_track_csv_and_params_file(capsys, tmp_path):
    t = np.arange(0, 20, 0.0125)
    f = np.where((t > 2) & (t < 8), 1.5, 0.0)
    path = tmp_path / "ride.csv"
    path.write_text("t[s],a_y[m/s^2]\n" + "\n".join(f"{a:.4f},{b}" for a, b in zip(t, f, strict=True)))
    params = tmp_path / "p.yaml"
    params.write_text("q1: 150\nr2: 40\n")
    code, out, _ = run_cli(capsys, "simulate", "--mca", "zyro", "--track", str(path), "--params",
                           str(params), "--json")
    assert code == 0
    d = json.loads(out)
    assert d["track"] == "ride" and d["params"]["q1"] == 150


@pytest.mark.parametrize("argv,needle", [
    (["--mca", "nope"], "unknown MCA"),
    (["--mca", "zyro", "--scale", "0"], "scale"),
    (["--mca", "zyro", "--scale", "1.6"], "scale"),
    (["--mca", "zyro", "--preset", "bogus"], "unknown preset"),
    (["--mca", "zyro", "--track", "no-such-track"], "no-such-track"),
    (["--mca", "all", "--track", "no-such-file.csv"], "track: no such file no-such-file.csv"),
    (["--mca", "zyro", "--plant", "no-such-plant.yaml"], "plant: no such file no-such-plant.yaml"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    code, out, err = run_cli(capsys, "simulate", *argv)
    assert code == 2 and out == ""
    assert needle in err and len(err.strip().splitlines()) == 1


def test_bad_csv_and_bad_params_name_the_problem(capsys, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t[s],f_y[m/s^2]\n0,0\n0.0125,nan\n0.025,0\n")
    code, _, err = run_cli(capsys, "simulate", "--mca", "clrn", "--track", str(bad))
    assert code == 2 and "row 2" in err and "f_y" in err
    params = tmp_path / "p.yaml"
    params.write_text("q1: -3\n")
    code, _, err = run_cli(capsys, "simulate", "--mca", "zyro", "--params", str(params))
    assert code == 2 and "q1" in err
    params.write_text("nonsense: 1\n")
    code, _, err = run_cli(capsys, "simulate", "--mca", "zyro", "--params", str(params))
    assert code == 2 and "nonsense" in err


def test_console_script_entry_point():
    proc = subprocess.run([sys.executable, "-m", "service.cli", "simulate", "--mca", "zyro", "--scale",
                           "0.4", "--json"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["MF"] >= 14
    proc = subprocess.run([sys.executable, "-m", "service.cli", "simulate", "--mca", "zyro", "--scale",
                           "-1"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "scale" in proc.stderr


def test_version(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"mcatune {version('mcatune')}"


def test_all_mcas_on_a_ride_some_cannot_run(capsys, tmp_path):
    """A 20 Hz ride: MPC and exMPCFK need T_mpc = 0.125 s to be whole samples, so they are listed as
    not run (with the nearest admissible T_mpc); the other ten are scored; the exit code says so."""
    ride = tmp_path / "ride20hz.csv"
    ride.write_text("t[s],f_y[m/s^2]\n" + "".join(f"{i * 0.05:.2f},{1.0 if 40 < i < 120 else 0.0}\n"
                                                   for i in range(300)))
    code, out, _ = run_cli(capsys, "simulate", "--mca", "all", "--track", str(ride))
    assert code == 1
    not_run = [line for line in out.splitlines() if line.startswith("not run: ")]
    assert [line.split(":")[1].strip() for line in not_run] == ["MPC", "exMPCFK"]
    assert all("nearest are 0.1 s or 0.15 s" in line for line in not_run)
    code, out, _ = run_cli(capsys, "simulate", "--mca", "all", "--track", str(ride), "--json")
    rows = json.loads(out)
    assert code == 1 and len(rows) == 12
    assert {r["mca"] for r in rows if "error" in r} == {"MPC", "exMPCFK"}
    assert all(isinstance(r["MF"], int) for r in rows if "error" not in r)
