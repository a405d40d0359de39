"""Overview load time on the full Tab. 5.11 grid (≤ 1 s for 12 × 7 studies × 2000 trials).

The database is seeded directly through ``Store.write_batch`` (84 done studies of 2000 trials);
then ``mcatune serve`` runs on it and Chromium loads the overview until the heatmap is rendered.
The numbers go to ``overview_load.json`` in the test output directory (``$MCATUNE_TEST_OUTPUT``)
and are reported in docs/results/hardening.md.  No timing assertion by default (timings depend on
the machine); set ``MCATUNE_OVERVIEW_LOAD_LIMIT_S`` to enforce a limit on the first load.
"""

from __future__ import annotations

import json
import os
import time

import numpy as np
from dashboard_live import Server, browser_or_skip, chromium, new_page, output_dir

from studies.config import Study

SCALES = (0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


def seed_full_grid(url: str, n_trials: int = 2000) -> int:
    """84 done studies (12 MCAs × 7 scales) of ``n_trials`` trials each; returns the study count."""
    from mcas.registry import mca_names
    from studies.store import Store

    store = Store(url)
    rng = np.random.default_rng(0)
    n = 0
    for mca in mca_names():
        base = Study(mca=mca, budget=n_trials, scale=0.4, seed=0)
        for k in SCALES:
            sid = store.create_study({**base.store_fields(), "scale": k}, {**base.as_dict(), "scale": k})
            store.lease_job("seed", 600.0, study_id=sid)
            cost, mf = rng.random(n_trials), rng.integers(0, 16, n_trials)
            rows = [{"number": i, "params": {"x": float(c)}, "status": "ok", "cost": float(c),
                     "feasible": True, "MF": int(m), "G1": 1, "G2": 1, "G3": 1, "G4": 1}
                    for i, (c, m) in enumerate(zip(cost, mf, strict=True))]
            store.write_batch(sid, 0, rows, {}, "seed", best=rows[int(np.argmin(cost))])
            store.finish_job(sid, "seed", "done")
            n += 1
    store.close()
    return n


def test_overview_load_time_full_grid(tmp_path_factory):
    browser_or_skip()
    out = output_dir(tmp_path_factory)
    url = f"sqlite:///{tmp_path_factory.mktemp('grid') / 'grid.db'}"
    t0 = time.perf_counter()
    assert seed_full_grid(url) == 84
    seed_s = time.perf_counter() - t0
    loads = []
    with Server(url, out / "server-grid.log") as server:
        table = server.http.get("/api/table").json()
        with chromium() as browser:
            page, errors = new_page(browser)
            for _ in range(4):  # the first load is cold (server imports, browser cache empty)
                t0 = time.perf_counter()
                page.goto(f"{server.base}/dashboard/")
                page.wait_for_selector("#grid[data-ready='1']")
                wall = time.perf_counter() - t0
                mark = page.evaluate("performance.getEntriesByName('mcatune:heatmap-rendered')[0].startTime")
                loads.append({"wall_s": round(wall, 4), "rendered_ms": round(mark, 1)})
            shown = page.eval_on_selector_all("a.cell[data-mca]", "els => els.map(e => Number(e.dataset.mf))")
            page.screenshot(path=str(out / "overview-full-grid.png"), full_page=True)
    assert errors == []
    expected = sorted(c["MF"] for row in table["cells"].values() for c in row.values())
    assert len(shown) == 84 and sorted(shown) == expected
    result = {"studies": 84, "trials_per_study": 2000, "seed_s": round(seed_s, 2), "first_load": loads[0],
              "warm_loads": loads[1:],
              "warm_median_wall_s": float(np.median([x["wall_s"] for x in loads[1:]]))}
    (out / "overview_load.json").write_text(json.dumps(result, indent=1))
    print("overview load:", json.dumps(result))
    limit = os.environ.get("MCATUNE_OVERVIEW_LOAD_LIMIT_S")
    if limit:
        assert loads[0]["wall_s"] <= float(limit)
