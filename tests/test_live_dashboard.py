"""The dashboard's ride pages in a browser (Playwright on Debian's Chromium, real ``mcatune serve``): a
running ride followed live by SSE, then the recorded ride with its axes against their ranges, its
timing histogram and events.  Skips without Chromium/Playwright unless CI=true."""

from __future__ import annotations

import threading

import pytest
from dashboard_live import Server, browser_or_skip, chromium, new_page, output_dir

from live.cycle import TrackInput, make_plan
from live.ride import RideServer, run_recorded
from live.robot_sim import run_robot_sim
from mcas.motion import scale
from mcas.plant.robocoaster import default_plant_profile
from mcas.registry import get_mca
from mcas.tracks import get_track
from studies.store import Store


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    browser_or_skip()
    out = output_dir(tmp_path_factory)
    url = f"sqlite:///{tmp_path_factory.mktemp('rides') / 'rides.db'}"
    Store(url).close()
    with Server(url, out / "server.log") as server, chromium() as browser:
        yield {"server": server, "browser": browser, "out": out, "url": url}


def test_ride_page_follows_a_running_ride_then_shows_axes_and_timing(served):
    spec = get_mca("CLRN")
    plan = make_plan(spec, spec.preset("default"), TrackInput(scale(get_track("s-curve"), 0.5)),
                     default_plant_profile(), 0.012, max_cycles=400)
    setup = {"mca": "CLRN", "source": "preset default", "input": "s-curve", "k": 0.5, "mode": "live"}
    store = Store(served["url"])
    rserver = RideServer(plan, setup, port=0)
    done = {}

    def ride():
        done["rec"], done["id"] = run_recorded(rserver, store)

    th = threading.Thread(target=ride)
    th.start()
    sim = threading.Thread(target=lambda: run_robot_sim(*rserver.address, cycle=0.012, max_late=10))
    page, errors = new_page(served["browser"])
    base = served["server"].base
    try:
        page.goto(f"{base}/dashboard/rides.html")
        page.wait_for_selector("#rides[data-ready='1'] tr[data-status='running'] a")
        page.click("tr[data-status='running'] a")
        page.wait_for_selector("body[data-ready='1']")
        sim.start()
        page.wait_for_selector("#live-state[data-cycle]", timeout=30_000)
        for _ in range(300):  # the page shows the cycles as the ride's progress arrives (SSE)
            if int(page.get_attribute("#live-state", "data-cycle") or 0) > 50:
                break
            page.wait_for_timeout(100)
        assert int(page.get_attribute("#live-state", "data-cycle")) > 50
        assert "phase" in page.text_content("#live-state")
        page.screenshot(path=str(served["out"] / "ride-live.png"), full_page=True)
        th.join(60)
        sim.join(30)
        page.wait_for_selector("#summary[data-status='done']", timeout=30_000)
        page.wait_for_selector("#histogram[data-plotted]")
        assert page.locator("#axes .plot[data-plotted]").count() == 6
        assert "range -185" in page.text_content("#axis-A1")
        cells = page.eval_on_selector_all("#timing tbody tr:first-child td",
                                          "els => els.map(e => e.textContent)")
        p999 = done["rec"].summary()["compute"]["p999_ms"]
        assert float(cells[2]) == pytest.approx(p999, rel=0.01)  # shown to 3 significant digits
        assert page.locator("#event-list tr[data-kind='washout']").count() == 1
        page.screenshot(path=str(served["out"] / "ride.png"), full_page=True)
        page.goto(f"{base}/dashboard/rides.html")
        page.wait_for_selector(f"tr[data-ride-id='{done['id']}'][data-status='done']")
        assert errors == []
    finally:
        page.close()
        store.close()
