"""`mcatune analyze`: JSON contract, human report, plot, non-linear MCAs, bad input → exit 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mcas.analysis.frequency import bode, linear_transfer_functions
from mcas.registry import get_mca
from service.cli import main


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_json_of_a_linear_mca(capsys):
    code, out, _ = run_cli(capsys, "analyze", "--mca", "clrn", "--scale", "0.4", "--json")
    assert code == 0
    d = json.loads(out)
    keys = {"mca", "scale", "MF", "k_S", "frequency", "frequency_error", "perception", "assumptions"}
    assert keys <= set(d)
    assert d["mca"] == "CLRN" and d["frequency_error"] is None
    f = d["frequency"]
    # the Bode data are those of the MCA's default filters (eq. 5.1)
    ref = bode(linear_transfer_functions("CLRN", get_mca("CLRN").preset("default")))
    np.testing.assert_allclose(f["bode"]["total_db"], ref.magnitude_db(), rtol=1e-10)
    assert f["sinacori"]["k"] == 0.4 and f["sinacori"]["region"] in ("high", "medium", "low")
    assert f["sinacori"]["gain"] == pytest.approx(0.4 * f["sinacori"]["hp_gain"])
    assert {z["channel"] for z in f["zaichik"]} == {"roll", "lateral"}
    ch = d["perception"]["channels"]
    assert set(ch) == {"f_y", "f_x", "omega_x", "omega_y"}
    assert ch["f_y"]["threshold"] == 0.17 and ch["f_y"]["physical_max"] > 0
    assert any("Sinacori" in a for a in d["assumptions"]) and any("perception" in a for a in d["assumptions"])


def test_nonlinear_mca_reports_perception_only(capsys):
    code, out, _ = run_cli(capsys, "analyze", "--mca", "ZyRo", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["frequency"] is None and "not a linear time-invariant MCA" in d["frequency_error"]
    assert d["perception"]["max_perceived_error"] > 0


def test_human_report_and_plot(capsys, tmp_path):
    png = tmp_path / "analysis.png"
    code, out, _ = run_cli(capsys, "analyze", "--mca", "OpS", "--plot", str(png), "--thresholds", "Benson")
    assert code == 0
    assert "Sinacori/Schroeder at 1 rad/s" in out and "Zaichik lateral" in out and "perc max" in out
    assert "assumptions in force" in out and "--json lists them" in out
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("argv, field", [
    (["--mca", "nope"], "unknown MCA"),
    (["--mca", "CLRN", "--otolith", "Zeus"], "otolith: unknown model"),
    (["--mca", "CLRN", "--thresholds", "Mars"], "thresholds: unknown"),
    (["--mca", "CLRN", "--scale", "-1"], "scale"),
    (["--mca", "CLRN", "--preset", "default", "--params", "x.yaml"], "mutually exclusive"),
])
def test_bad_input_exits_2_naming_the_field(capsys, argv, field):
    code, _, err = run_cli(capsys, "analyze", *argv)
    assert code == 2 and field in err


def test_closed_pipe_ends_quietly():
    """`mcatune analyze --json | head -1`: the ~90 kB answer overflows the pipe, the reader leaves;
    the CLI exits 141 without a traceback."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "service.cli", "analyze", "--mca", "clrn", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141, err
    assert "Traceback" not in err
