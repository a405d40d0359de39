"""Dashboard: panel thresholds, convergence, parameters, the dashboard endpoints, and
browser tests (Playwright on Debian's Chromium) against a real ``mcatune serve`` and a real
``mcatune worker`` (helpers in ``dashboard_live.py``).

The browser tests skip when /usr/bin/chromium or playwright is missing, but FAIL when CI=true.
Screenshots go to ``$MCATUNE_TEST_OUTPUT`` (default: a pytest temporary directory).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml
from dashboard_live import (
    TOKEN,
    Server,
    browser_or_skip,
    chromium,
    new_page,
    output_dir,
    wait_done,
    worker,
)

import criteria
from mcas.motion import scale
from mcas.plant.profile import WorkspaceLimits
from mcas.plant.rsi_export import RSI_HEADER
from mcas.tracks import get_track
from service.dashboard.convergence import TrialDataError, convergence
from service.dashboard.panels import FIG_5_15_PANELS, PanelDataError, fig_5_15_panels
from service.dashboard.parameters import parameter_rows, params_yaml
from service.dashboard.settings import DashboardSettings, DashboardSettingsError
from studies.config import Study


# -- Fig. 5.15 panels ---------------------------------------------------------------------------
def _series(target, **channels):
    n = target.t.size
    out = {name: np.zeros(n) for name in ("a_Sy", "f_x", "f_y", "omega_x", "omega_y", "omega_dot_x",
                                          "omega_dot_y", "S_y", "alpha", "phi", "theta")}
    out["t"] = target.t
    out.update(channels)
    return {k: np.asarray(v).tolist() for k, v in out.items()}


@pytest.fixture(scope="module")
def target():
    return scale(get_track("s-curve"), 0.5)


def _panel(panels, key):
    return next(p for p in panels.panels if p.key == key)


def _lines(panel, role):
    return [ln for ln in panel.lines if ln.role == role]


def _bounds(panels, key):
    """The constant threshold values of one panel, sorted."""
    return sorted(ln.y[0] for ln in _lines(_panel(panels, key), "threshold"))


def test_f_y_band_is_shape_corrected_target_plus_minus_k_e_delta_O(target):
    prof = criteria.get_profile("default")
    panels = fig_5_15_panels(_series(target, f_y=0.8 * target.f_y), target, prof, WorkspaceLimits())
    f_y = _panel(panels, "f_y")
    upper, lower = _lines(f_y, "threshold")
    # k_Sy = Σ|0.8 f_V| / Σ|f_V| = 0.8 exactly; band half-width k_e·δ_O = 1 · 0.17 m/s² (Tab. 5.9)
    np.testing.assert_allclose(upper.y, 0.8 * target.f_y + 0.17, atol=1e-12)
    np.testing.assert_allclose(lower.y, 0.8 * target.f_y - 0.17, atol=1e-12)
    np.testing.assert_allclose(_lines(f_y, "target")[0].y, target.f_y)
    assert "k_Sy = 0.800" in upper.name
    assert [p.key for p in panels.panels] == [s.key for s in FIG_5_15_PANELS]


def test_rotational_thresholds_in_display_units(target):
    prof = criteria.get_profile("default")
    panels = fig_5_15_panels(_series(target), target, prof, WorkspaceLimits())
    for key in ("omega_x", "omega_y"):  # ω_th = 6 °/s, drawn in °/s
        assert _bounds(panels, key) == pytest.approx([-6.0, 6.0])
    for key in ("omega_dot_x", "omega_dot_y"):  # ω̇_th = 0.2 rad/s², drawn in rad/s²
        assert _bounds(panels, key) == pytest.approx([-0.2, 0.2])
    for key in ("phi", "theta"):  # tilt_max = 30°
        assert _bounds(panels, key) == pytest.approx([-30.0, 30.0])
    assert _bounds(panels, "alpha") == pytest.approx([-180.0, 180.0])
    assert _lines(_panel(panels, "a_Sy"), "threshold") == []
    assert _lines(_panel(panels, "S_y"), "threshold") == []


def test_pitch_thresholds_follow_the_profile(target):
    prof = dataclasses.replace(criteria.get_profile("default"), pitch_in_C2=False)
    panels = fig_5_15_panels(_series(target), target, prof, WorkspaceLimits())
    assert _lines(_panel(panels, "omega_y"), "threshold") == []
    assert len(_lines(_panel(panels, "omega_x"), "threshold")) == 2


def test_simulated_angles_are_converted_to_degrees(target):
    phi = np.full(target.t.size, np.pi / 6)
    prof = criteria.get_profile("default")
    panels = fig_5_15_panels(_series(target, phi=phi), target, prof, WorkspaceLimits())
    np.testing.assert_allclose(_lines(_panel(panels, "phi"), "simulated")[0].y, 30.0)
    assert _panel(panels, "phi").unit == "°"


def test_panels_name_the_bad_series(target):
    prof, lim = criteria.get_profile("default"), WorkspaceLimits()
    series = _series(target)
    del series["omega_x"]
    with pytest.raises(PanelDataError, match=r"series\.omega_x: missing"):
        fig_5_15_panels(series, target, prof, lim)
    series = _series(target)
    series["alpha"] = series["alpha"][:-3]
    with pytest.raises(PanelDataError, match=r"series\.alpha: expected 3571 samples"):
        fig_5_15_panels(series, target, prof, lim)
    short = {k: v[:100] for k, v in _series(target).items()}
    with pytest.raises(PanelDataError, match=r"series\.t: the ride has 100 samples"):
        fig_5_15_panels(short, target, prof, lim)


# -- convergence --------------------------------------------------------------------------------
def test_incumbent_is_feasibility_first_then_cost():
    trials = [  # given out of order on purpose
        {"number": 3, "cost": 3.0, "MF": 15, "status": "ok", "feasible": True},
        {"number": 0, "cost": 5.0, "MF": 10, "status": "ok", "feasible": False},
        {"number": 2, "cost": None, "MF": None, "status": "failed", "feasible": False},
        {"number": 1, "cost": 9.0, "MF": 12, "status": "ok", "feasible": True},
        {"number": 4, "cost": 1.0, "MF": 14, "status": "ok", "feasible": False},
    ]
    c = convergence(trials)
    assert c.evaluations.tolist() == [1, 2, 3, 4, 5]
    # #0 infeasible 5 → #1 feasible 9 beats it → failed #2 changes nothing → #3 feasible 3
    # → #4 is cheaper but infeasible and loses
    assert c.incumbent_number.tolist() == [0, 1, 1, 3, 3]
    assert c.best_cost.tolist() == [5.0, 9.0, 9.0, 3.0, 3.0]
    assert c.best_MF.tolist() == [10, 12, 12, 15, 15]
    assert c.max_MF.tolist() == [10, 12, 12, 15, 15]
    assert c.as_dict()["cost"][2] is None


def test_convergence_with_only_failures_has_no_incumbent_value():
    c = convergence([{"number": 0, "cost": None, "MF": None, "status": "failed", "feasible": False}])
    assert c.as_dict()["best_cost"] == [None] and c.as_dict()["best_MF"] == [None]
    assert convergence([]).as_dict()["evaluations"] == []


def test_convergence_names_the_bad_row():
    with pytest.raises(TrialDataError, match=r"trials\[1\]\.cost: expected a number or null, got 'x'"):
        convergence([{"number": 0, "cost": 1.0}, {"number": 1, "cost": "x"}])
    with pytest.raises(TrialDataError, match=r"trials\[0\]\.number: missing"):
        convergence([{"cost": 1.0}])


# -- parameters ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def clrn_problem():
    return Study(mca="CLRN", budget=5, scale=0.5).problem()


def test_parameter_rows_carry_search_bounds(clrn_problem):
    space = {p.name: p for p in clrn_problem.space.params}
    best = {name: 0.5 * (p.low + p.high) for name, p in space.items()}
    rows = {r.name: r for r in parameter_rows(clrn_problem, best)}
    assert rows["k"].value == 0.5 and rows["k"].searched is False
    for name, p in space.items():
        assert rows[name].searched and (rows[name].low, rows[name].high) == (p.low, p.high)
        assert rows[name].value == pytest.approx(best[name])
    assert list(rows)[0] == "k"


def test_params_yaml_reads_back_with_simulate_params_file(clrn_problem, tmp_path):
    from mcas.registry import get_mca
    from service.simulation import load_params_file

    name, p = next((q.name, q) for q in clrn_problem.space.params)
    best = {"number": 7, "params": {name: p.low}, "MF": 13, "cost": 0.25}
    text = params_yaml({"id": "abc", "preset": "default"}, clrn_problem, best)
    doc = yaml.safe_load(text)
    assert (doc["mca"], doc["scale"], doc["trial"], doc["MF"]) == ("CLRN", 0.5, 7, 13)
    path = tmp_path / "p.yaml"
    path.write_text(text)
    loaded = load_params_file(get_mca("CLRN"), path)
    assert getattr(loaded, name) == pytest.approx(p.low)


def test_settings_name_the_bad_field():
    with pytest.raises(DashboardSettingsError, match="^path:"):
        DashboardSettings(path="dashboard/")
    with pytest.raises(DashboardSettingsError, match="^poll_s:"):
        DashboardSettings(poll_s=0)


# -- the dashboard endpoints (in-process) ---------------------------------------------------------
@pytest.fixture(scope="module")
def client_and_study(tmp_path_factory):
    from fastapi.testclient import TestClient

    from service.api.app import create_app
    from service.api.settings import ApiSettings
    from service.dashboard import mount_dashboard
    from studies.runner import run_study
    from studies.store import Store

    url = f"sqlite:///{tmp_path_factory.mktemp('dash') / 'd.db'}"
    store = Store(url)
    config = Study(mca="CLRN", budget=4, scale=0.5, seed=1)
    sid = store.create_study(config.store_fields(), config.as_dict())
    run_study(store, sid)
    queued = store.create_study(config.store_fields(), config.as_dict())
    app = mount_dashboard(create_app(ApiSettings(db_url=url, token=TOKEN), store=store))
    with TestClient(app) as client:
        yield client, app, store, sid, queued


def test_pages_and_plotly_are_served_offline(client_and_study):
    client, *_ = client_and_study
    for page in ("/dashboard/", "/dashboard/study.html", "/dashboard/jobs.html"):
        r = client.get(page)
        assert r.status_code == 200 and "<main" in r.text
        assert "cdn" not in r.text.lower() and "https://" not in r.text
    js = client.get("/dashboard/vendor/plotly.min.js")
    assert js.status_code == 200 and js.headers["content-type"].startswith("text/javascript")
    assert "plotly.js" in js.text[:500]
    assert client.get("/", follow_redirects=False).headers["location"] == "/dashboard/"


def test_mounting_twice_is_a_no_op(client_and_study):
    from service.dashboard import mount_dashboard

    _, app, *_ = client_and_study
    n = len(app.routes)
    mount_dashboard(app)
    assert len(app.routes) == n


def test_study_endpoints(client_and_study):
    client, _, store, sid, _ = client_and_study
    row = store.get_study(sid)
    conv = client.get(f"/api/dashboard/studies/{sid}/convergence").json()
    assert len(conv["evaluations"]) == 4 and conv["best_MF"][-1] == row["best_MF"]
    assert conv["best_cost"][-1] == pytest.approx(row["best_cost"])
    panels = client.get(f"/api/dashboard/studies/{sid}/panels").json()
    axes = [f"axis_A{i}" for i in range(1, 7)]
    assert [p["key"] for p in panels["panels"]] == [s.key for s in FIG_5_15_PANELS] + axes
    assert len(panels["t"]) == 3571 and panels["report"]["MF"] == row["best_MF"]
    a1 = panels["panels"][len(FIG_5_15_PANELS)]   # the robot's A1 between its range of ±185°
    assert a1["unit"] == "°" and [ln["role"] for ln in a1["lines"]] == ["simulated", "threshold", "threshold"]
    assert a1["lines"][1]["y"][0] == -185.0 and a1["lines"][2]["y"][0] == 185.0
    a1_max = panels["report"]["robot"]["axes"]["A1"]["max_deg"]
    assert max(a1["lines"][0]["y"]) == pytest.approx(a1_max, abs=1e-4)
    params = client.get(f"/api/dashboard/studies/{sid}/parameters").json()
    assert params["trial"] == row["best_number"] and params["rows"][0]["name"] == "k"
    track = client.get("/api/dashboard/tracks/s-curve").json()
    assert track["has_path"] and len(track["x"]) == len(track["t"]) == 3571
    meta = client.get("/api/dashboard/meta").json()
    assert meta["levels"][0] == {"name": "High", "min_MF": 14}
    assert meta["thesis_bits"]["CLRN"]["0.40"]["MF"] == 15


def test_study_track_is_the_studys_own_track(client_and_study, tmp_path):
    """A built-in track, and a CSV track from the text stored with the study (the file is gone)."""
    from mcas.tracks import get_track, write_track_csv

    client, _, store, sid, _ = client_and_study
    own = client.get(f"/api/dashboard/studies/{sid}/track").json()
    assert own == client.get("/api/dashboard/tracks/s-curve").json()
    path = write_track_csv(get_track("lane-change"), tmp_path / "ride.csv")
    config = Study.submit({"mca": "CLRN", "budget": 2, "scale": 0.5, "track": str(path)})  # reads the file
    csv_sid = store.create_study(config.store_fields(), config.as_dict())
    path.unlink()
    track = client.get(f"/api/dashboard/studies/{csv_sid}/track").json()
    assert not track["has_path"] and track["name"] == "ride"
    assert track["f_y"] == pytest.approx(get_track("lane-change").f_y.tolist())
    assert client.get("/api/dashboard/studies/nope/track").status_code == 404


def test_rsi_csv_download_is_the_resampled_best_ride(client_and_study):
    client, _, _, sid, _ = client_and_study
    r = client.get(f"/api/dashboard/studies/{sid}/best/rsi.csv")
    assert r.status_code == 200 and "attachment" in r.headers["content-disposition"]
    lines = r.text.splitlines()
    assert tuple(lines[0].split(",")) == RSI_HEADER
    t = np.array([float(line.split(",")[0]) for line in lines[1:]])
    # 3571 samples at Ts = 0.0125 s span 44.625 s → floor(44.625 / 0.012) + 1 = 3719 RSI set points
    assert t.size == 3719 and np.allclose(np.diff(t), 0.012)
    r4 = client.get(f"/api/dashboard/studies/{sid}/best/rsi.csv?cycle=0.004")
    assert len(r4.text.splitlines()) - 1 == 11157  # floor(44.625 / 0.004) + 1
    for cycle in ("0", "0.01", "1"):  # the controller's cycles only (live.rsi.CYCLES_S)
        bad = client.get(f"/api/dashboard/studies/{sid}/best/rsi.csv?cycle={cycle}")
        message = f"cycle: the KUKA RSI cycle is 0.004 or 0.012 s, got {cycle}"
        assert bad.status_code == 422 and bad.json()["message"] == message, bad.text


def test_endpoints_name_what_is_missing(client_and_study):
    client, _, _, _, queued = client_and_study
    r = client.get("/api/dashboard/studies/nope/panels")
    assert r.status_code == 404 and r.json()["message"] == "study_id: unknown study 'nope'"
    for path in ("parameters", "best/params.yaml", "best/rsi.csv"):
        r = client.get(f"/api/dashboard/studies/{queued}/{path}")
        assert r.status_code == 404 and "no successful trial yet" in r.json()["message"]
    r = client.get(f"/api/dashboard/studies/{queued}/panels")
    assert r.status_code == 404 and "no best ride yet" in r.json()["message"]
    assert client.get(f"/api/dashboard/studies/{queued}/convergence").json()["evaluations"] == []
    r = client.get("/api/dashboard/tracks/nope")
    assert r.status_code == 404 and r.json()["message"].startswith("name: unknown track 'nope'")


# -- browser tests (real mcatune serve + mcatune worker, Chromium) --------------------------------
@pytest.fixture(scope="module")
def live(tmp_path_factory):
    """Server + worker on a fresh database, after a 2 MCA × 2 scale sweep with budget 20."""
    browser_or_skip()
    out = output_dir(tmp_path_factory)
    url = f"sqlite:///{tmp_path_factory.mktemp('live') / 'live.db'}"
    from studies.store import Store

    Store(url).close()  # create the schema once, before two processes race to migrate it
    with worker(url, out / "worker.log"), Server(url, out / "server.log") as server:
        r = server.http.post("/api/sweeps", json={"mcas": ["CLRN", "CLG"], "scales": [0.4, 0.5], "budget": 20,
                                                  "seed": 1})
        assert r.status_code == 202, r.text
        with chromium() as browser:
            assert wait_done(server.http, r.json()["ids"]) == ["done"] * 4
            yield {"server": server, "browser": browser, "out": out}


def _page(live, width=1280, height=800):
    return new_page(live["browser"], width, height)


def _open(live, path: str):
    """A new page at ``path`` of the live server, and the console errors it collects."""
    page, errors = _page(live)
    page.goto(f"{live['server'].base}{path}")
    return page, errors


def _close(page, errors: list) -> None:
    """The page logged no console error; close it."""
    assert errors == []
    page.close()


def _grid_values(page):
    js = ("els => els.map(e => [e.dataset.mca, e.dataset.scale, e.querySelector('.mf').textContent, "
          "e.dataset.studyId])")
    return page.eval_on_selector_all("a.cell[data-mca]", js)


def test_overview_shows_the_mf_of_api_table(live):
    server, out = live["server"], live["out"]
    table = server.http.get("/api/table").json()
    page, errors = _open(live, "/dashboard/")
    page.wait_for_selector("#grid[data-ready='1']")
    shown = {(m, k): (int(mf), sid) for m, k, mf, sid in _grid_values(page)}
    expected = {(m, k): (c["MF"], c["study_id"]) for m, row in table["cells"].items() for k, c in row.items()}
    assert shown == expected and len(shown) == 4
    for (m, k), _ in expected.items():  # every cell shows what the MCA delivers of k (k_S1 = k_S/k)
        text = page.text_content(f"a.cell[data-mca='{m}'][data-scale='{k}'] .ks1")
        assert float(text.split()[1]) == pytest.approx(table["cells"][m][k]["k_S1"], abs=5e-3)
    page.screenshot(path=str(out / "overview.png"), full_page=True)
    # the thesis layer adds Tab. 5.11 to every cell, e.g. CLG at 0.50 was MF 10 by hand
    page.check("#thesis-layer")
    ref = page.text_content("a.cell[data-mca='CLG'][data-scale='0.50'] .ref")
    assert ref == f"thesis {table['thesis']['MF']['CLG'][1]}"
    assert page.locator("span.cell.thesis-only").count() == 12 * 7 - 4
    page.screenshot(path=str(out / "overview-thesis-layer.png"), full_page=True)
    # keyboard: the cells are links, arrow keys move between them
    page.focus("a.cell[data-row='0'][data-col='0']")
    page.keyboard.press("ArrowRight")
    assert page.evaluate("document.activeElement.dataset.col") == "1"
    page.keyboard.press("ArrowDown")
    assert page.evaluate("document.activeElement.dataset.row") == "1"
    assert page.text_content("#jobs") == "No running or queued jobs."
    page.set_viewport_size({"width": 390, "height": 844})
    page.screenshot(path=str(out / "overview-narrow.png"), full_page=True)
    assert page.evaluate("document.documentElement.scrollWidth") <= 390
    _close(page, errors)


def test_cell_click_opens_the_study_with_plots(live):
    server, out = live["server"], live["out"]
    page, errors = _open(live, "/dashboard/")
    page.wait_for_selector("#grid[data-ready='1']")
    cell = page.locator("a.cell[data-mca='CLG'][data-scale='0.40']")
    sid = cell.get_attribute("data-study-id")
    cell.click()
    page.wait_for_selector("body[data-ready='1']", timeout=30_000)
    assert f"id={sid}" in page.url
    assert int(page.get_attribute("#convergence", "data-plotted")) == 3 * 20
    plotted = page.eval_on_selector_all("#panels .plot", "els => els.map(e => Number(e.dataset.plotted))")
    assert len(plotted) == len(FIG_5_15_PANELS) + 6 and min(plotted) >= 3571  # S_y: the simulated line only
    assert page.locator("#panels .plot .scatterlayer .trace").count() >= 2 * len(FIG_5_15_PANELS)
    # the robot's six axes, each between its range (simulated + two limit lines)
    for i in range(1, 7):
        assert page.locator(f"#panel-axis_A{i} .scatterlayer .trace").count() == 3
    assert page.locator("#track .plot").count() == 4
    ride = server.http.get(f"/api/studies/{sid}/best/timeseries").json()
    cells = page.eval_on_selector_all("#bits-table tbody tr:first-child td",
                                      "els => els.map(e => e.textContent)")
    cols = [c for c in ride["report"]["table_row"] if c != "MF"]
    assert cells[:-1] == [str(ride["report"]["table_row"][c]) for c in cols]
    assert cells[-1].startswith(str(ride["report"]["MF"]))
    assert page.locator("#params-table tbody tr").count() >= 2
    with page.expect_download() as dl:
        page.click("text=Best ride as RSI CSV")
    assert Path(dl.value.path()).read_text().splitlines()[0] == ",".join(RSI_HEADER)
    page.screenshot(path=str(out / "study.png"), full_page=True)
    page.set_viewport_size({"width": 800, "height": 900})  # the parameters table fits, no sideways scroll
    wide = page.evaluate("w => [w.scrollWidth, w.clientWidth]", page.query_selector("#params"))
    assert wide[0] <= wide[1], wide
    _close(page, errors)


def test_form_submits_a_study_that_reaches_done(live):
    server, out = live["server"], live["out"]
    page, errors = _open(live, "/dashboard/jobs.html")
    page.wait_for_selector("#jobs-table")
    page.select_option("#f-mca", "CLRN")
    page.fill("#f-scale", "0.6")
    page.fill("#f-budget", "10")
    page.select_option("#f-sampler", "mvmo")
    page.fill("#f-seed", "3")
    page.fill("#f-token", "wrong-token-wrong-token")
    page.click("#f-submit")
    page.wait_for_selector("#form-status.error")
    assert "Authorization" in page.text_content("#form-status")
    page.fill("#f-token", TOKEN)
    assert page.get_attribute("#f-batch", "placeholder") == "the worker's"  # left empty: the worker's
    assert "archive_size" in page.text_content("#f-options-hint")  # mvmo's setting names
    for field, text, message in [  # each bad entry is named in the status line, nothing is queued
            ("#f-options", "{fs_fin: 10}", "sampler settings: a JSON object"),
            ("#f-options", '{"bogus": 1}', "sampler_options.bogus"),
            ("#f-options", '{"fs_fin": 10}', None),
            ("#f-params", "[0.2]", "held parameters: a JSON object"),
            ("#f-params", '{"tilt_rate_limit": -1}', "params.tilt_rate_limit")]:
        page.fill(field, text)
        if message is None:
            continue
        page.click("#f-submit")
        page.wait_for_function("m => document.querySelector('#form-status').textContent.includes(m)",
                               arg=message)
        assert "error" in page.get_attribute("#form-status", "class")
    page.fill("#f-params", '{"tilt_rate_limit": 0.05}')
    page.focus("#f-options")
    page.keyboard.press("Enter")  # the form submits from the keyboard
    link = page.wait_for_selector("#new-study-link")
    sid = link.get_attribute("href").split("id=")[1]
    page.wait_for_selector(f"tr[data-study-id='{sid}'] .status[data-status='done']", timeout=60_000)
    stored = server.http.get(f"/api/studies/{sid}").json()
    assert stored["n_trials"] == 10 and stored["config"]["sampler_options"] == {"fs_fin": 10}
    assert stored["config"]["params"] == {"tilt_rate_limit": 0.05}
    assert stored["batch_size"] == stored["config"]["batch_size"] >= 1  # recorded by the worker
    trials = server.http.get(f"/api/studies/{sid}/trials").json()["trials"]
    assert {t["params"].get("tilt_rate_limit") for t in trials} == {None}  # held, so not searched
    assert page.evaluate("sessionStorage.getItem('mcatune.token')") == TOKEN
    page.screenshot(path=str(out / "jobs.png"), full_page=True)
    _close(page, errors)


def test_form_tunes_on_an_uploaded_ride_and_names_a_bad_row(live, tmp_path):
    from mcas.tracks import get_track, write_track_csv

    server = live["server"]
    page, errors = _open(live, "/dashboard/jobs.html")
    page.wait_for_selector("#f-track option[value='lane-change']", state="attached")
    page.fill("#f-token", TOKEN)
    page.select_option("#f-mca", "CLG")
    page.fill("#f-budget", "6")
    bad = tmp_path / "bad.csv"
    bad.write_text("t[s],f_y[m/s^2]\n0,0\n0.0125,oops\n0.025,0\n")
    page.set_input_files("#f-track-file", str(bad))
    page.click("#f-submit")
    page.wait_for_selector("#form-status.error")
    said = page.text_content("#form-status")
    assert "track_csv" in said and "data row 2" in said
    ride = write_track_csv(get_track("lane-change"), tmp_path / "ride.csv")
    page.set_input_files("#f-track-file", str(ride))
    page.click("#f-submit")
    sid = page.wait_for_selector("#new-study-link").get_attribute("href").split("id=")[1]
    page.wait_for_selector(f"tr[data-study-id='{sid}'] .status[data-status='done']", timeout=60_000)
    stored = server.http.get(f"/api/studies/{sid}").json()
    assert stored["track"] == "upload.csv" and stored["config"]["track_csv"] == ride.read_text()
    best = server.http.get(f"/api/studies/{sid}/best/timeseries").json()
    assert len(best["series"]["t"]) == get_track("lane-change").n
    page.goto(f"{server.base}/dashboard/study.html?id={sid}")
    page.wait_for_selector("body[data-ready='1']", timeout=30_000)
    assert page.locator("#track .plot").count() == 2  # f_y and omega_x: a CSV ride has no XY path
    _close(page, errors)


def test_jobs_page_cancels_a_running_study_and_resumes_it_to_done(live):
    """The row's button follows the status: Cancel while queued/running, Resume once cancelled; the
    resumed study is taken by the worker and continues from its checkpoint to the full budget, every
    trial stored once (a budget of several checkpoints, so the click lands mid-run)."""
    server, budget = live["server"], 3000
    r = server.http.post("/api/studies", json={"mca": "CLRN", "preset": "AT2", "budget": budget, "seed": 5})
    sid = r.json()["id"]
    page, errors = _open(live, "/dashboard/jobs.html")
    page.wait_for_selector("#f-mca option", state="attached")  # form filled, token field restored
    page.fill("#f-token", TOKEN)
    row = f"tr[data-study-id='{sid}']"
    page.wait_for_selector(f"{row} .status[data-status='running']", timeout=60_000)
    button = page.locator(f"{row} button:text('Cancel')")
    handle = button.element_handle()
    page.wait_for_timeout(1500)  # three progress snapshots later it is still the same button
    assert handle.evaluate("b => b.isConnected")
    button.click()
    page.wait_for_selector(f"{row} .status[data-status='cancelled']", timeout=60_000)
    stopped = server.http.get(f"/api/studies/{sid}").json()
    assert stopped["status"] == "cancelled" and 0 < stopped["n_trials"] < budget
    page.click(f"{row} button:text('Resume')")
    page.wait_for_selector(f"{row} .status[data-status='done']", timeout=120_000)
    done = server.http.get(f"/api/studies/{sid}").json()
    assert done["n_trials"] == budget and done["job"]["attempts"] == 2
    numbers = [t["number"] for offset in range(0, budget, 1000) for t in server.http.get(
        f"/api/studies/{sid}/trials", params={"limit": 1000, "offset": offset}).json()["trials"]]
    assert numbers == list(range(budget))  # none lost, none twice
    assert page.locator(f"{row} button").count() == 0
    _close(page, errors)


def test_study_page_analysis_plots_and_rating_form(live):
    """The Analysis section plots Bode and Sinacori of a linear study; the rating form stores
    a mark through the API with the session token and lists it."""
    server, out = live["server"], live["out"]
    sid = next(s["id"] for s in server.http.get("/api/studies").json()["studies"] if s["mca"] == "CLRN")
    page, errors = _open(live, f"/dashboard/study.html?id={sid}")
    page.wait_for_selector("#analysis[data-ready='1']", timeout=30_000)
    bode = server.http.get(f"/api/studies/{sid}/analysis").json()["frequency"]["bode"]
    assert int(page.get_attribute("#analysis-bode-mag", "data-plotted")) == 3 * len(bode["omega"])
    assert int(page.get_attribute("#analysis-sinacori", "data-plotted")) == 1
    assert page.locator("#perception-table tbody tr").count() >= 2
    assert page.locator("#r-score option").count() == 1 + 13
    page.fill("#r-rater", "anna")
    page.select_option("#r-score", "2.3")
    page.fill("#r-comment", "smooth")
    page.fill("#r-token", TOKEN)
    page.focus("#r-comment")
    page.keyboard.press("Tab")                      # keyboard: comment -> token -> submit
    page.keyboard.press("Tab")
    assert page.evaluate("document.activeElement.id") == "r-submit"
    page.keyboard.press("Enter")
    page.wait_for_selector("#ratings-table tbody tr")
    stored = server.http.get("/api/ratings", params={"study_id": sid}).json()["ratings"]
    assert [(r["rater"], r["score"], r["comment"]) for r in stored] == [("anna", 2.3, "smooth")]
    page.screenshot(path=str(out / "study-analysis.png"), full_page=True)
    _close(page, errors)


def test_a_ride_set_from_the_form_shows_its_mf_per_ride_and_its_own_grid(live):
    """Last in this module: its study adds a CLRN k = 0.45 cell on the ride set s-curve,corner.  The
    form sends the track and the picked rides as ``tracks``; the study page shows MF per ride; the
    overview's track choice shows the ride set's grid, its cells marked as worst-ride MF."""
    server, out = live["server"], live["out"]
    page, errors = _open(live, "/dashboard/jobs.html")
    page.wait_for_selector("#f-rides option[value='corner']", state="attached")
    page.fill("#f-token", TOKEN)
    page.select_option("#f-mca", "CLRN")
    for field, value in (("#f-scale", "0.45"), ("#f-budget", "4"), ("#f-seed", "2")):
        page.fill(field, value)
    page.select_option("#f-track", "s-curve")
    page.select_option("#f-rides", ["s-curve", "corner"])   # the track itself is not listed twice
    page.select_option("#f-aggregate", "mean")
    page.click("#f-submit")
    sid = page.wait_for_selector("#new-study-link").get_attribute("href").split("id=")[1]
    assert "2 rides" in page.text_content("#form-status")
    assert wait_done(server.http, [sid]) == ["done"]
    study = server.http.get(f"/api/studies/{sid}").json()
    assert study["config"]["tracks"] == ["s-curve", "corner"] and study["config"]["aggregate"] == "mean"
    best = study["best"]
    page.goto(f"{server.base}/dashboard/study.html?id={sid}")
    page.wait_for_selector("body[data-ready='1']", timeout=30_000)
    assert page.is_visible("#rides-table")
    texts = "els => els.map(e => e.textContent)"
    assert page.eval_on_selector_all("#rides-table thead th[data-track]", texts) == ["s-curve", "corner"]
    mfs = page.eval_on_selector_all("#rides-table tr[data-row='MF'] td", texts)
    assert [int(m.split()[0]) for m in mfs] == [ride["MF"] for ride in best["rides"]]
    assert page.text_content("#best-mf").split()[0] == str(min(ride["MF"] for ride in best["rides"]))
    page.screenshot(path=str(out / "study-ride-set.png"), full_page=True)
    single = next(s for s in server.http.get("/api/studies").json()["studies"] if s["id"] != sid)
    page.goto(f"{server.base}/dashboard/study.html?id={single['id']}")
    page.wait_for_selector("body[data-ready='1']", timeout=30_000)
    assert not page.is_visible("#rides-section") and page.locator("#rides-table").count() == 0
    page.goto(f"{server.base}/dashboard/")
    page.wait_for_selector("#grid[data-ready='1']")
    assert page.locator("a.cell.ride-set").count() == 0 and "on s-curve" in page.text_content("caption")
    page.select_option("#track", "s-curve,corner")
    page.wait_for_selector("a.cell.ride-set")
    assert _grid_values(page) == [["CLRN", "0.45", str(best["MF"]), sid]]
    assert "worst-ride MF" in page.text_content("caption")
    assert "worst-ride MF" in page.get_attribute("a.cell.ride-set", "aria-label")
    page.screenshot(path=str(out / "overview-ride-set.png"), full_page=True)
    _close(page, errors)
