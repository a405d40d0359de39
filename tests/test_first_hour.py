"""The first hour of a new user: the compile notice, the next steps after the main job, bound hits,
`mcatune mcas`, the CLI options that were missing, and the units of the outputs."""

from __future__ import annotations

import importlib
import sys

import pytest

from service.cli import main


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# -- the compile notice ------------------------------------------------------------------------------
def test_uncached_kernels_counts_a_kernel_until_its_first_call_caches_it(tmp_path, monkeypatch):
    import mcas.kernels as kernels

    (tmp_path / "fh_kernel_mod.py").write_text(
        "from mcas.kernels import compiled\n\n@compiled\ndef twice(x):\n    return 2.0 * x\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(kernels, "KERNELS", [])
    mod = importlib.import_module("fh_kernel_mod")
    try:
        assert kernels.uncached_kernels(("fh_kernel_mod",)) == 1
        assert kernels.uncached_kernels(("criteria",)) == 0          # filtered by module
        assert mod.twice(1.5) == 3.0                                  # compiles, writes the cache
        assert kernels.uncached_kernels(("fh_kernel_mod",)) == 0
    finally:
        sys.modules.pop("fh_kernel_mod", None)


@pytest.mark.parametrize("uncached, said", [(3, True), (0, False)])
def test_simulate_says_it_compiles_only_when_the_kernels_are_not_cached(capsys, monkeypatch, uncached, said):
    import mcas.kernels as kernels
    from service.cli_common import COMPILE_NOTICE, EVERY_RIDE_KERNELS

    seen = []
    monkeypatch.setattr(kernels, "uncached_kernels", lambda modules: seen.append(modules) or uncached)
    code, _, err = run_cli(capsys, "simulate", "--mca", "clrn")
    assert code == 0 and seen == [EVERY_RIDE_KERNELS]
    assert (COMPILE_NOTICE in err) is said
    assert ("compiling numerical kernels (once per install" in err) is said
    code, _, err = run_cli(capsys, "simulate", "--mca", "nope")
    assert code == 2 and len(err.strip().splitlines()) == 1  # an input error comes alone, notice or not


def test_the_rides_own_kernels_are_cached_after_one_ride(capsys):
    """The notice's test is exact: after one ride no kernel of EVERY_RIDE_KERNELS is left to compile
    (a module whose kernels only some rides call would make it print on every run)."""
    from mcas.kernels import uncached_kernels
    from service.cli_common import EVERY_RIDE_KERNELS

    assert run_cli(capsys, "simulate", "--mca", "clrn")[0] == 0
    assert uncached_kernels(EVERY_RIDE_KERNELS) == 0


# -- bound hits ----------------------------------------------------------------------------------------
def test_bound_hits_by_unit_coordinate_in_log_and_linear_space():
    from tuner.space import Param, SearchSpace

    space = SearchSpace((Param("q1", 10.0, 1000.0, log=True), Param("k", 0.4, 1.0), Param("c", 1.0, 3.0)))
    # q1 = 10 * 1000**0.0009: unit coordinate 0.00045 on the log axis (but 0.9 % of the linear range)
    hits = space.bound_hits({"q1": 10.0 * 100.0 ** 0.0009, "k": 1.0 - 0.0005, "c": 2.0, "other": 5.0})
    assert [(p.name, side) for p, side in hits] == [("q1", "low"), ("k", "high")]
    assert space.bound_hits({"q1": 10.0 * 100.0 ** 0.002, "k": 0.4 + 0.6 * 0.002, "c": 1.0}) == (
        (space.params[2], "low"),)


def test_widened_ranges_reach_a_decade_or_a_width_further_within_the_limits():
    from studies.bounds import widened
    from tuner.space import Param

    q1 = Param("q1", 19.9, 1990.0, log=True)
    assert widened(q1, "low", (0.0, float("inf"))) == pytest.approx((1.99, 1990))
    assert widened(Param("g", 1.0, 100.0, log=True), "high", (0.0, 500.0)) == (1.0, 500.0)
    assert widened(Param("k", 0.4, 1.0), "high", (0.0, 1.5)) == (0.4, 1.5)
    assert widened(Param("k", 0.4, 0.5), "high", (0.0, 1.5)) == pytest.approx((0.4, 0.6))
    assert widened(Param("k", 0.4, 1.5), "high", (0.0, 1.5)) is None          # at the admissible limit
    assert widened(Param("x", 0.0, 2.0), "low", (0.0, 5.0)) is None


def test_tune_flags_the_bound_hits_in_text_json_and_the_api(capsys, tmp_path):
    """k confined to [0.4, 0.5] while the optimum wants k_S near 1: the best k sits on the high bound."""
    db = f"sqlite:///{tmp_path / 'b.db'}"
    argv = ["tune", "--mca", "zyro", "--preset", "AT1", "--budget", "60", "--seed", "0", "--backend",
            "sequential", "--space", "k=0.4:0.5", "--db", db, "--no-progress"]
    code, out, _ = run_cli(capsys, *argv, "--json")
    assert code == 0
    import json

    d = json.loads(out)
    hit = next(h for h in d["best"]["at_bounds"] if h["name"] == "k")
    assert hit["bound"] == "high" and hit["value"] == pytest.approx(0.5, abs=1e-4)
    assert hit["widen"] == pytest.approx([0.4, 0.6]) and hit["space"] == "k=0.4:0.6" and not hit["at_limit"]
    assert hit["source"] == "--space (the study's own range)"
    code, text, _ = run_cli(capsys, "studies", "show", d["study_id"], "--db", db)
    assert code == 0
    k_line = next(line for line in text.splitlines() if line.startswith("  k "))
    assert "<- on the high bound of [0.4, 0.5] (--space (the study's own range))" in k_line
    widen = next(line for line in text.splitlines() if "widen them:" in line)
    assert "mcatune tune --mca ZyRo --preset AT1 --budget 60" in widen and "--space k=0.4:0.6" in widen
    assert f"bound hits: {len(d['best']['at_bounds'])} of 7 searched parameters" in text

    pytest.importorskip("fastapi")
    from fastapi.testclient import TestClient

    from service.api import ApiSettings, create_app

    with TestClient(create_app(ApiSettings(db_url=db, token="bound-hits-token-0123456789"))) as client:
        api = client.get(f"/api/studies/{d['study_id']}").json()
    assert api["best"]["at_bounds"] == d["best"]["at_bounds"]


def test_the_presets_ranges_say_where_they_come_from():
    from studies.bounds import range_sources

    at1 = range_sources("zyro", "AT1")
    assert at1["q1"] == "Tab. 5.13 AT1, printed [0.001, 0.1] in the thesis's normalisation"
    assert at1["k"] == "Tab. 5.13 AT1"
    assert set(range_sources("clrn", "AT2").values()) <= {"Tab. C.1 AT2"} | {
        v for v in range_sources("clrn", "AT2").values() if v.startswith("Tab. C.1 AT2, printed")}
    default = range_sources("zyro", "default", {"q2"})
    assert default["q1"].startswith("mcatune default (2 decades around the tuned default")
    assert default["q2"] == "--space (the study's own range)"


@pytest.mark.parametrize("value, message", [("k", "expected NAME=LO:HI"), ("k=a:1", "must be numbers"),
                                            ("k=0.4:1:cubic", "expected NAME=LO:HI"),
                                            ("nope=1:2", "space.nope")])
def test_bad_space_option_exits_2_naming_it(capsys, tmp_path, value, message):
    code, _, err = run_cli(capsys, "tune", "--mca", "zyro", "--preset", "AT1", "--budget", "4",
                           "--space", value, "--db", f"sqlite:///{tmp_path / 'x.db'}")
    assert code == 2 and message in err


# -- next steps, the k-free section, kinds of study -------------------------------------------------
def _tune(capsys, db, *argv):
    code, out, err = run_cli(capsys, "tune", "--budget", "4", "--seed", "0", "--backend", "sequential",
                             "--no-progress", "--db", db, *argv)
    assert code == 0, err
    return out


def _study_id(out: str) -> str:
    return next(line.split()[1] for line in out.splitlines() if line.startswith("study "))


def test_the_main_jobs_next_steps_lead_to_its_page_and_its_row_of_the_table(capsys, tmp_path):
    import json

    db = f"sqlite:///{tmp_path / 'n.db'}"
    out = _tune(capsys, db, "--mca", "zyro", "--preset", "AT1")
    sid = _study_id(out)
    nxt = out[out.index("Next:"):]
    assert f"http://127.0.0.1:8000/dashboard/study.html?id={sid}" in nxt
    assert "this preset tunes k" not in nxt and "is listed under 'Studies with k free or at several k'" in nxt
    code, table, _ = run_cli(capsys, "table", "--db", db)
    assert code == 0
    section = table[table.index("Studies with k free or at several k"):]
    row = next(line for line in section.splitlines() if sid[:8] in line)
    assert row.split()[:4] == ["ZyRo", "AT1", "free", "(tuned)"]
    code, js, _ = run_cli(capsys, "table", "--json", "--db", db)
    (free,) = json.loads(js)["k_free"]
    assert free["study_id"] == sid and free["k"] == "free" and free["MF"] is not None
    code, js, _ = run_cli(capsys, "studies", "list", "--json", "--db", db)
    assert json.loads(js)[0]["kind"] == {"rides": "track", "n_rides": 1, "csv_rides": False, "k": "free",
                                         "scales": []}
    pytest.importorskip("fastapi")
    from fastapi.testclient import TestClient

    from service.api import ApiSettings, create_app

    with TestClient(create_app(ApiSettings(db_url=db, token="next-steps-token-0123456789"))) as client:
        assert client.get("/api/table").json()["k_free"] == [free]


def test_list_api_and_hints_tell_ride_sets_csv_rides_and_multi_scale_studies_apart(capsys, tmp_path):
    import json
    import math

    db = f"sqlite:///{tmp_path / 'k.db'}"
    csv = tmp_path / "ride.csv"
    csv.write_text("t[s],f_y[m/s^2],omega_x[rad/s]\n"
                   + "".join(f"{i * 0.0125:.4f},{math.sin(i / 40):.6f},0\n" for i in range(800)))
    multi = _tune(capsys, db, "--mca", "clrn", "--tracks", "s-curve,corner", "--scales", "0.4,0.6")
    assert "tunes k" not in multi and "(scored at k = 0.4, 0.6)" in multi
    assert "mcatune table --track s-curve,corner" in multi
    _tune(capsys, db, "--mca", "clrn", "--track", str(csv), "--scale", "0.5")
    _tune(capsys, db, "--mca", "clrn", "--tracks", f"s-curve,{csv}", "--scale", "0.5")
    _tune(capsys, db, "--mca", "zyro", "--preset", "AT1")
    code, out, _ = run_cli(capsys, "studies", "list", "--db", db)
    rows = [line.split() for line in out.splitlines()[2:]]
    assert [r[4:7] for r in rows] == [["0.4,0.6", "ride", "set"], ["0.5", "CSV", "ride"],
                                      ["0.5", "ride", "set"], ["free", "built-in", "s-curve"]]
    assert "ride set of 2 (CSV)" in out.splitlines()[4] and "ride set of 2 " in out.splitlines()[2]

    pytest.importorskip("fastapi")
    from fastapi.testclient import TestClient

    from service.api import ApiSettings, create_app

    with TestClient(create_app(ApiSettings(db_url=db, token="kinds-of-study-token-0123"))) as client:
        listed = client.get("/api/studies").json()["studies"]
        detail = client.get(f"/api/studies/{listed[0]['id']}").json()
    kinds = [(s["kind"]["rides"], s["kind"]["k"], s["kind"]["csv_rides"]) for s in listed]
    assert kinds == [("ride-set", "several", False), ("csv", "fixed", True), ("ride-set", "fixed", True),
                     ("track", "free", False)]
    assert listed[0]["kind"]["scales"] == [0.4, 0.6] and listed[0]["kind"]["n_rides"] == 2
    assert detail["kind"] == listed[0]["kind"]                      # from the config, as from the list row
    code, js, _ = run_cli(capsys, "table", "--track", "s-curve,corner", "--json", "--db", db)
    (free,) = json.loads(js)["k_free"]
    assert free["k"] == "several" and free["scales"] == [0.4, 0.6]


# -- one scale rule per meaning ------------------------------------------------------------------------
def test_a_fixed_k_simulate_reports_what_the_table_and_a_fixed_k_study_report(capsys, tmp_path):
    """ADSK's default at k = 0.6 delivers k_S1 = 1.011 (k_S = 0.607): outside [0.9, 1], inside Tab. 5.9's
    k_S range [0.36, 1], so C4* fails on k_S1 (MF 9) and holds on k_S (MF 11)."""
    import json

    from studies.store import Store

    code, out, _ = run_cli(capsys, "simulate", "--mca", "adsk", "--scale", "0.6", "--json")
    d = json.loads(out)
    assert code == 0 and d["scale_criterion"] == "k_S1" and d["k_S1"] == pytest.approx(1.0106, abs=1e-3)
    assert (d["MF"], d["bits"]["C4"]) == (9, {"k_S": 0})
    assert d["other_scale_criterion"] == {"scale_criterion": "k_S", "MF": 11, "level": "Low",
                                          "G": [1, 0, 1, 1], "C4": {"k_S": 1}}
    assert any("judge k_S1 = k_S/k" in a for a in d["assumptions"])
    db = f"sqlite:///{tmp_path / 's.db'}"
    sid = _study_id(_tune(capsys, db, "--mca", "adsk", "--scale", "0.6"))
    store = Store(db)
    start = store.trial(sid, 0)                                      # the preset's values, as simulated
    store.close()
    assert start["MF"] == d["MF"]
    code, out, _ = run_cli(capsys, "simulate", "--mca", "adsk", "--scale", "0.6", "--scale-criterion", "k_S",
                           "--json")
    alt = json.loads(out)
    assert (alt["MF"], alt["other_scale_criterion"]["MF"], alt["scale_criterion"]) == (11, 9, "k_S")
    pytest.importorskip("fastapi")
    from fastapi.testclient import TestClient

    from service.api import ApiSettings, create_app

    token = "scale-rule-token-0123456789"
    with TestClient(create_app(ApiSettings(db_url=db, token=token))) as client:
        api = client.post("/api/simulate", json={"mca": "ADSK", "scale": 0.6},
                          headers={"Authorization": f"Bearer {token}"}).json()
    assert (api["MF"], api["scale_criterion"], api["other_scale_criterion"]) == (
        9, "k_S1", d["other_scale_criterion"])
    code, text, _ = run_cli(capsys, "simulate", "--mca", "adsk", "--scale", "0.6")
    assert ("C4* judged on k_S1 = k_S/k in [0.9, 1] (as mcatune table and every fixed-k study); on "
            "k_S = k*k_S1 (--scale-criterion k_S) MF would be 11") in text


# -- CLI options -------------------------------------------------------------------------------------
def test_export_with_best_ride_writes_the_ride_not_the_trials_to_the_terminal(capsys, tmp_path):
    db = f"sqlite:///{tmp_path / 'e.db'}"
    sid = _study_id(_tune(capsys, db, "--mca", "clrn", "--scale", "0.5"))
    ride = tmp_path / "best.csv"
    code, out, err = run_cli(capsys, "studies", "export", sid[:8], "--format", "csv", "--best-ride",
                             str(ride), "--db", db)
    assert code == 0 and out == "" and "the 4 trials were not printed; --out FILE" in err
    assert ride.read_text().startswith("t[s],x_E[m]")
    rows = tmp_path / "trials.csv"
    code, out, _ = run_cli(capsys, "studies", "export", sid[:8], "--best-ride", str(ride), "--out",
                           str(rows), "--rsi-cycle", "0.004", "--db", db)
    assert code == 0 and out == "" and len(rows.read_text().splitlines()) == 5
    t = [float(line.split(",")[0]) for line in ride.read_text().splitlines()[1:4]]
    assert t[1] - t[0] == pytest.approx(0.004)


@pytest.mark.parametrize("argv, message", [
    (["simulate", "--mca", "clrn", "--rsi-cycle", "0.004"], "--rsi-cycle: only applies with --export"),
    (["simulate", "--mca", "clrn", "--export", "x.csv", "--rsi-cycle", "0.005"],
     "--rsi-cycle: the KUKA RSI cycle is 0.004 or 0.012 s, got 0.005"),
    (["studies", "export", "abc", "--rsi-cycle", "0.012"], "--rsi-cycle: only applies with --best-ride"),
    (["tune", "--mca", "clrn", "--tracks", "s-curve,corner", "--aggregate", "quantile", "--budget", "4"],
     "--q: --aggregate quantile needs the quantile p"),
    (["tune", "--mca", "clrn", "--tracks", "s-curve,corner", "--q", "0.5", "--budget", "4"],
     "--q: only applies with --aggregate quantile"),
    (["tune", "--mca", "clrn", "--tracks", "s-curve,corner", "--aggregate", "quantile", "--q", "1.5",
      "--budget", "4"], "q"),
])
def test_rsi_cycle_and_q_are_checked(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and message in err
    assert not (tmp_path / "x.csv").exists()


def test_aggregate_quantile_takes_q(capsys, tmp_path):
    import json

    db = f"sqlite:///{tmp_path / 'q.db'}"
    out = _tune(capsys, db, "--mca", "clrn", "--scale", "0.5", "--tracks", "s-curve,corner,slalom",
                "--aggregate", "quantile", "--q", "0.75", "--json")
    assert json.loads(out)["aggregate"] == "q0.75"


def test_mcas_lists_the_twelve_mcas_without_simulating(capsys, monkeypatch):
    import json

    import mcas.pipeline
    from mcas.registry import mca_names

    monkeypatch.setattr(mcas.pipeline, "simulate_ride", lambda *a, **k: pytest.fail("mcas simulated a ride"))
    code, out, _ = run_cli(capsys, "mcas", "--json")
    rows = json.loads(out)
    assert code == 0 and [r["name"] for r in rows] == mca_names() and len(rows) == 12
    zyro = next(r for r in rows if r["name"] == "ZyRo")
    assert (zyro["causal"], zyro["params"], zyro["searched"]) == (False, 6, 6)
    assert "AT1" in zyro["tuning_presets"] and "thesis" in zyro["presets"]
    assert sum(r["causal"] for r in rows) == 11
    code, text, _ = run_cli(capsys, "mcas")
    line = next(line for line in text.splitlines() if line.split()[0] == "ZyRo")
    assert "offline" in line and "default,frontier,AT1,AT2,AT3" in line


# -- plots and units -----------------------------------------------------------------------------------
def test_ride_png_shows_s_y_and_alpha_apart_and_omega_dot_in_the_dashboards_unit():
    import matplotlib.pyplot as plt
    import numpy as np

    import criteria
    from service.dashboard.panels import FIG_5_15_PANELS
    from service.plots import SY_ALPHA_HEADROOM, ride_figure
    from service.simulation import score_ride

    ride = score_ride("CLRN", 0.4)
    fig = ride_figure(ride.motion, criteria.get_profile("default"))
    try:
        ax = fig.axes
        assert ax[4].get_ylabel() == "ω̇_x [rad/s²]"
        dash_unit = next(p.display_unit for p in FIG_5_15_PANELS if p.key == "omega_dot_x")
        assert dash_unit == "rad/s²"                                             # one unit on both faces
        assert max(abs(v) for ln in ax[4].lines[:1] for v in ln.get_ydata()) == pytest.approx(
            float(np.max(np.abs(ride.motion.omega_dot_x))))                      # drawn in rad/s², not deg
        s_y, alpha = ax[6].lines[0], ax[-1].lines[0]
        assert (s_y.get_linestyle(), alpha.get_linestyle()) == ("-", "--")
        # each curve's peak over its axis' half-height: S_y fills its axis, alpha about half of its own
        share = [max(abs(v) for v in ln.get_ydata()) / a.get_ylim()[1]
                 for ln, a in ((s_y, ax[6]), (alpha, ax[-1]))]
        assert share == pytest.approx([1 / SY_ALPHA_HEADROOM[0], 1 / SY_ALPHA_HEADROOM[1]])
    finally:
        plt.close(fig)


def test_analyze_names_the_hp_phase_it_judges_and_the_png_puts_gain_across(capsys, tmp_path):
    import matplotlib.pyplot as plt

    from service.analysis_plots import analysis_figure
    from service.analyze_cmd import analyze

    code, out, _ = run_cli(capsys, "analyze", "--mca", "clrn")
    assert code == 0
    head = next(line for line in out.splitlines() if line.startswith("omega rad/s"))
    assert head.split() == ["omega", "rad/s", "|HP|", "dB", "HP", "phase", "deg", "|LP|", "dB", "|HP+LP|",
                            "dB", "HP+LP", "phase", "deg"]
    at_1 = next(line for line in out.splitlines() if line.split()[:1] == ["1"]).split()
    line = next(line for line in out.splitlines() if line.startswith("Sinacori/Schroeder"))
    assert f"HP phase {at_1[2]} deg" in line and "(on HP alone)" in line
    _, (ride, freq, perception) = analyze("clrn")
    fig = analysis_figure(ride, freq, perception)
    try:
        sinacori = fig.axes[2]
        assert sinacori.get_xlabel().startswith("gain k·|HP|")
        assert sinacori.get_ylabel().startswith("phase distortion")
        for bode in fig.axes[:2]:  # the legend below the axes, clear of the omega label
            legend = bode.get_legend().get_bbox_to_anchor()
            assert bode.get_xlabel() == "ω (rad/s)" and legend.y1 < bode.bbox.y0
    finally:
        plt.close(fig)


# -- the dashboard in a browser (real mcatune serve, Chromium) --------------------------------------------
@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """``mcatune serve`` on a database holding a ZyRo AT1 study (k free) and a CLRN study at k = 0.4."""
    from dashboard_live import Server, browser_or_skip, chromium, output_dir

    browser_or_skip()
    out = output_dir(tmp_path_factory)
    db = f"sqlite:///{tmp_path_factory.mktemp('fh') / 'fh.db'}"
    common = ["--seed", "0", "--backend", "sequential", "--no-progress", "--db", db]
    assert main(["tune", "--mca", "zyro", "--preset", "AT1", "--budget", "30", *common]) == 0
    assert main(["tune", "--mca", "clrn", "--scale", "0.4", "--budget", "6", *common]) == 0
    with Server(db, out / "fh-server.log") as server, chromium() as browser:
        studies = {s["mca"]: s for s in server.http.get("/api/studies").json()["studies"]}
        yield {"server": server, "browser": browser, "out": out, "studies": studies}


def _visit(served, path, width=1280, height=800, ready="body"):
    from dashboard_live import new_page

    page, errors = new_page(served["browser"], width, height)
    page.goto(f"{served['server'].base}{path}")
    page.wait_for_selector(ready, timeout=60_000)
    return page, errors


def test_overview_lists_the_k_free_study_with_a_link_and_readable_thesis_cells(served, capsys):
    at1 = served["studies"]["ZyRo"]
    page, errors = _visit(served, "/dashboard/", ready="#grid[data-ready='1']")
    link = page.locator("#k-free-table a")
    assert link.count() == 1 and link.get_attribute("href") == f"study.html?id={at1['id']}"
    row = page.eval_on_selector("#k-free-table tbody tr", "r => [...r.cells].map(c => c.textContent)")
    assert row[:4] == ["ZyRo", "AT1", "free (tuned)", str(at1["best"]["MF"])]
    page.check("#thesis-layer")
    style = page.eval_on_selector("span.cell.thesis-only", "e => { const s = getComputedStyle(e); "
                                  "return [s.opacity, s.color]; }")
    assert style == ["1", "rgb(27, 31, 36)"]  # full opacity, the page's dark text colour (--fg)
    page.screenshot(path=str(served["out"] / "fh-overview-k-free.png"), full_page=True)
    assert errors == []
    page.close()


def test_study_page_at_800_px_shows_the_whole_criteria_table_and_the_sinacori_chart_as_the_png(served):
    clrn = served["studies"]["CLRN"]
    page, errors = _visit(served, f"/dashboard/study.html?id={clrn['id']}", 800, 900,
                          "#analysis[data-ready='1']")
    page.wait_for_selector("#bits-table")
    fits = page.eval_on_selector("#bits", "e => [e.scrollWidth, e.clientWidth]")
    assert fits[0] <= fits[1]                                       # nothing scrolled out of view after C3*
    right = page.eval_on_selector("#bits-table thead tr:first-child th:last-child",
                                  "e => e.getBoundingClientRect().right")
    assert right <= 800
    a = served["server"].http.get(f"/api/studies/{clrn['id']}/analysis").json()["frequency"]["sinacori"]
    chart = page.eval_on_selector("#analysis-sinacori", "n => [n.layout.xaxis.title.text, "
                                  "n.layout.yaxis.title.text, n.data[0].x[0], n.data[0].y[0]]")
    assert chart[:2] == ["gain k·|HP|", "phase distortion [deg]"]
    assert chart[2:] == pytest.approx([a["gain"], a["phase_distortion_deg"]])
    for key in ("bode-mag", "bode-phase", "sinacori"):  # the legend clear of the omega axis title
        boxes = page.eval_on_selector(f"#analysis-{key}", "n => [n.querySelector('.legend'), "
                                      "n.querySelector('.xtitle')].map(e => { "
                                      "const b = e.getBoundingClientRect(); return [b.top, b.bottom]; })")
        (legend_top, _), (_, title_bottom) = boxes
        assert legend_top >= title_bottom
    unit = page.eval_on_selector_all("#panels .plot",
                                     "ns => ns.map(n => n.layout?.yaxis?.title?.text || '')")
    assert any("rad/s²" in u for u in unit)
    page.screenshot(path=str(served["out"] / "fh-study-800.png"), full_page=True)
    assert errors == []
    page.close()
