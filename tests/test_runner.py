"""The crash-safe runner: exact resume after kill -9, cancel, no-op re-run, invalid configs (SQLite, PG)."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time

import pytest

from studies.config import Study, StudyConfigError
from studies.runner import run_study
from studies.store import Store
from tuner.backends import make_backend
from tuner.cost import clear_context_cache

CONFIG = {"mca": "zyro", "preset": "AT2", "budget": 48, "seed": 7, "batch_size": 4, "sampler": "mvmo"}


def cli(*args: str, db: str, **kw) -> subprocess.Popen:
    env = {**os.environ, "MCATUNE_DB": db, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "service.cli", *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def trial_key(store: Store, sid: str) -> list[tuple]:
    return [(t["number"], json.dumps(t["params"], sort_keys=True), t["cost"], t["MF"])
            for t in store.trials(sid)]


def reference(db_url: str, **override) -> tuple[Store, str]:
    store = Store(db_url)
    cfg = Study.submit({**CONFIG, **override})
    sid = store.create_study(cfg.store_fields(), cfg.as_dict())
    assert run_study(store, sid).status == "done"
    return store, sid


def test_uninterrupted_study_stores_every_trial_once(db_url):
    store, sid = reference(db_url)
    s = store.get_study(sid)
    nums = [t["number"] for t in store.trials(sid)]
    assert s["status"] == "done" and s["n_trials"] == 48 and nums == list(range(48))
    assert store.latest_checkpoint(sid)["batch"] == 48 // 4 - 1
    ride = store.get_artifact(sid, "best_ride")
    assert len(ride["series"]["t"]) == 3571 and ride["report"]["MF"] >= 12
    # re-running a finished study is a no-op: same trials, same checkpoint
    before = trial_key(store, sid)
    last = store.latest_checkpoint(sid)["batch"]
    assert run_study(store, sid).status == "done"
    store.requeue(sid)
    assert run_study(store, sid).status == "done" and store.n_trials(sid) == 48
    assert trial_key(store, sid) == before and store.latest_checkpoint(sid)["batch"] == last


def test_kill_9_at_random_moments_then_resume_is_exact(db_url):
    ref_store, ref_sid = reference(db_url, budget=400)  # several checkpoints apart (CHECKPOINT_INTERVAL_S)
    expected = trial_key(ref_store, ref_sid)
    rng = random.Random(2024)
    args = ["tune", "--mca", "zyro", "--preset", "AT2", "--budget", "400", "--seed", "7", "--batch-size", "4",
            "--backend", "sequential", "--no-progress", "--json"]
    store = Store(db_url)
    before = {s["id"] for s in store.list_studies()}
    proc = cli(*args, db=db_url)
    sid, kills = None, 0
    while kills < 3:
        deadline = time.time() + 120
        while time.time() < deadline:  # wait until this run has stored at least one new batch
            new = [s for s in store.list_studies() if s["id"] not in before]
            if new:
                sid = new[0]["id"]
                if store.n_trials(sid) > (kills * 4 if kills else 0):
                    break
            time.sleep(0.05)
        time.sleep(rng.uniform(0.0, 0.4))
        if proc.poll() is not None:
            break  # finished before we could kill it again
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
        kills += 1
        n = store.n_trials(sid)
        assert n % 4 == 0 and n < 400  # whole batches only
        proc = cli("studies", "resume", sid, "--backend", "sequential", "--no-progress", "--json", db=db_url)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert kills >= 1
    got = trial_key(store, sid)
    assert [g[0] for g in got] == list(range(400))  # exactly budget, unique numbers
    assert got == expected  # the same trials as the uninterrupted run
    assert json.loads(out)["best"]["cost"] == min(e[2] for e in expected if e[2] is not None)


def test_cancel_stops_a_running_study(db_url):
    store = Store(db_url)
    proc = cli("tune", "--mca", "zyro", "--preset", "AT2", "--budget", "20000", "--seed", "1",
               "--batch-size", "4", "--backend", "sequential", "--no-progress", db=db_url)
    deadline, sid = time.time() + 120, None
    while time.time() < deadline and sid is None:
        rows = [s for s in store.list_studies() if s["n_trials"] > 0]
        sid = rows[0]["id"] if rows else None
        time.sleep(0.05)
    assert sid is not None
    c = cli("studies", "cancel", sid[:8], db=db_url)
    c.communicate(timeout=60)
    assert c.returncode == 0
    proc.communicate(timeout=120)
    s = store.get_study(sid)
    assert s["status"] == "cancelled" and 0 < s["n_trials"] < 20000 and s["n_trials"] % 4 == 0
    assert proc.returncode == 3


def interactive_sigint() -> None:
    """SIGINT as an interactive shell leaves it for a foreground job (a test runner started in the
    background inherits it ignored, and so would the CLI: then Ctrl-C would do nothing)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def wait_for_trials(store: Store, at_least: int, exclude: set[str] = frozenset(),
                    timeout: float = 120) -> str:
    """Id of the first study not in ``exclude`` once it has stored ``at_least`` trials."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        rows = [s for s in store.list_studies() if s["id"] not in exclude and s["n_trials"] >= at_least]
        if rows:
            return rows[0]["id"]
        time.sleep(0.02)
    raise AssertionError(f"no study reached {at_least} trials in {timeout} s")


def test_a_csv_track_is_stored_with_the_study_and_resume_needs_no_file(db_url, tmp_path):
    """The CSV is read once, at creation: a resume after the file is gone gives the same trials."""
    from mcas.tracks import get_track, write_track_csv

    path = tmp_path / "ride.csv"
    write_track_csv(get_track("lane-change"), path)
    ref_store, ref_sid = reference(db_url, track=str(path), budget=16)
    store = Store(db_url)
    cfg = Study.submit({**CONFIG, "track": str(path), "budget": 16})
    sid = store.create_study(cfg.store_fields(), cfg.as_dict())
    assert store.get_study(sid)["config"]["track_csv"] == path.read_text()

    def stop_after_two_batches(p):
        if p.done >= 8:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        run_study(store, sid, progress=stop_after_two_batches)
    path.unlink()
    clear_context_cache()  # nothing this process resolved before may help
    assert store.get_study(sid)["status"] == "cancelled" and store.n_trials(sid) == 8
    store.requeue(sid)
    assert run_study(store, sid).status == "done"
    assert trial_key(store, sid) == trial_key(ref_store, ref_sid)
    ride = store.get_artifact(sid, "best_ride")
    assert ride["series"]["t"][-1] == pytest.approx(get_track("lane-change").t[-1])


def test_a_plant_profile_file_is_stored_with_the_study(tmp_path):
    from importlib import resources

    text = resources.files("mcas.plant").joinpath("data/robocoaster.yaml").read_text()
    path = tmp_path / "lab.yaml"
    path.write_text(text)
    cfg = Study.submit({**CONFIG, "plant": str(path)})
    assert cfg.plant_yaml == path.read_text()
    path.unlink()
    stored = Study.submit(cfg.as_dict())  # a resume: the file is gone
    assert stored.problem().plant == cfg.problem().plant is not None
    with pytest.raises(StudyConfigError, match="plant: .*not valid YAML"):
        Study.submit({**CONFIG, "plant": "lab.yaml", "plant_yaml": "a: [\n"})
    with pytest.raises(StudyConfigError, match="plant_yaml"):
        Study.submit({**CONFIG, "plant_yaml": text})


def test_ctrl_c_marks_the_study_cancelled_and_resume_is_exact(db_url):
    """Ctrl-C in a terminal signals the whole process group, the pool workers included: the CLI
    exits 130 with one line saying how to continue, no traceback, and whole batches only."""
    ref_store, ref_sid = reference(db_url, budget=800)  # several checkpoints long
    expected = trial_key(ref_store, ref_sid)
    store = Store(db_url)
    proc = cli("tune", "--mca", "zyro", "--preset", "AT2", "--budget", "800", "--seed", "7",
               "--batch-size", "4", "--backend", "process", "--workers", "2", "--no-progress",
               db=db_url, start_new_session=True, preexec_fn=interactive_sigint)
    sid = wait_for_trials(store, 8, exclude={ref_sid})
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and f"mcatune studies resume {sid[:8]}" in err
    s = store.get_study(sid)
    assert s["status"] == "cancelled" and "interrupted after" in s["error"]
    assert 8 <= s["n_trials"] < 800 and s["n_trials"] % 4 == 0
    assert store.get_study(sid)["job"]["state"] == "finished"  # no worker takes it by itself
    resumed = cli("studies", "resume", sid, "--backend", "sequential", "--no-progress", db=db_url)
    _, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    assert trial_key(store, sid) == expected


def test_an_interrupt_inside_the_connection_pool_adds_no_traceback(capsys):
    """SQLAlchemy's pool logs a traceback when Ctrl-C/SIGTERM lands while it returns a connection
    (then re-raises); during a CLI run that record is dropped, other warnings still reach stderr."""
    import logging

    from service.cli import _interrupts_stop_the_run

    pool = logging.getLogger("sqlalchemy.pool.impl.QueuePool")
    before = signal.getsignal(signal.SIGTERM), list(logging.getLogger().handlers)
    with _interrupts_stop_the_run(True):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            pool.error("Exception during reset or similar", exc_info=True)
        pool.warning("pool is tired")
    err = capsys.readouterr().err
    assert "Traceback" not in err and "reset or similar" not in err
    assert err == "mcatune: sqlalchemy.pool.impl.QueuePool: pool is tired\n"
    assert (signal.getsignal(signal.SIGTERM), logging.getLogger().handlers) == before  # restored


def test_sigterm_stops_a_worker_and_hands_its_study_back_at_once(db_url):
    ref_store, ref_sid = reference(db_url, budget=4000)
    expected = trial_key(ref_store, ref_sid)
    store = Store(db_url)
    cfg = Study.submit({**CONFIG, "budget": 4000})
    sid = store.create_study(cfg.store_fields(), cfg.as_dict())
    proc = cli("worker", "--once", "--backend", "sequential", "--name", "w1", db=db_url)
    wait_for_trials(store, 4, exclude={ref_sid})
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    line = json.loads(out.splitlines()[-1])
    assert line["status"] == "released" and line["study_id"] == sid and line["trials"] % 4 == 0
    assert "back in the queue" in err and "Traceback" not in err
    s = store.get_study(sid)
    assert s["status"] == "queued" and s["job"]["state"] == "queued" and 4 <= s["n_trials"] < 4000
    assert store.lease_job("w2", 60) == sid  # no lease to wait out
    assert run_study(store, sid, owner="w2", leased=True).status == "done"
    assert trial_key(store, sid) == expected


@pytest.mark.parametrize("field,value,needle", [
    ("budget", 0, "budget"), ("mca", "nope", "mca"), ("sampler", "grid", "sampler"),
    ("preset", "AT9", "preset"), ("scale", 2.0, "scale"), ("weights", {"P": "x"}, "weights.P"),
    ("space", {"q1": {"low": 5, "high": 1}}, "space.q1"), ("track", "moon", "track"),
    ("sampler_options", {"local_search_prob": 0.1}, "sampler_options.local_search_prob: not a setting"),
    ("sampler_options", {"archive_size": 0}, "sampler_options.archive_size: must be an integer >= 1, got 0"),
    ("sampler_options", {"archive_size": 10**6}, "sampler_options.archive_size: at most 1000"),
    ("sampler_options", {"fs_fin": float("inf")}, "sampler_options.fs_fin: Input should be a finite number"),
    ("sampler_options", {"fs_fin": {"a": 1}}, "sampler_options.fs_fin: expected true/false, an integer, a "
     "number, text or a list, got {'a': 1}"),
    ("sampler_options", [1, 2], "sampler_options: Input should be a valid dictionary"),
    ("params", {"nope": 1}, r"params.nope: not a parameter of ZyRo \(known: c, gamma"),
    ("params", {"k": 0.5}, "params.k: the outer scale is not an MCA parameter; use scale"),
    ("params", {"gamma": -1}, r"params.gamma: -1.0 outside its admissible range \[0.0, 100000.0\]"),
    ("params", {"gamma": "fast"}, "params.gamma: expected a number or true/false, got .fast."),
    ("params", {"q1": 1, "q2": 1, "r1": 1, "r2": 1, "c": 1, "gamma": 1}, "params: holds every searched"),
    ("params", [1], "params: Input should be a valid dictionary"),
])
def test_invalid_configs_rejected_naming_the_field_and_nothing_written(db_url, field, value, needle):
    store = Store(db_url)
    with pytest.raises(StudyConfigError, match=needle):
        Study.submit({**CONFIG, field: value})
    assert store.list_studies() == []


def test_held_params_leave_the_space_and_reach_every_evaluation(db_url):
    """A held parameter is not searched, every trial runs with its value (the stored cost is what
    evaluate() gives with it, not with the preset's), and the assumptions say so."""
    from tuner.cost import evaluate

    config = Study.submit({**CONFIG, "budget": 8, "params": {"gamma": 35, "q1": 150}})
    problem = config.problem()
    assert "gamma" not in problem.space.names and "q1" not in problem.space.names
    assert dict(problem.fixed) == {"gamma": 35.0, "q1": 150.0}
    assert "held fixed by the study (not searched): gamma=35.0, q1=150.0" in problem.assumptions
    store = Store(db_url)
    sid = store.create_study(config.store_fields(), config.as_dict())
    assert run_study(store, sid).status == "done"
    trials = store.trials(sid)
    assert all("gamma" not in t["params"] for t in trials)
    t = trials[3]
    assert evaluate(problem, t["params"]).cost == pytest.approx(t["cost"], rel=1e-12)
    unheld = Study.submit({**CONFIG, "budget": 8}).problem()
    assert evaluate(unheld, {**t["params"], "gamma": 20.0, "q1": 150.0}).cost != pytest.approx(t["cost"])
    assert store.get_study(sid)["config"]["params"] == {"gamma": 35.0, "q1": 150.0}


def test_cli_rejects_bad_study_without_writing(tmp_path):
    db = f"sqlite:///{tmp_path / 'x.db'}"
    p = cli("tune", "--mca", "zyro", "--budget", "0", "--no-progress", db=db)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2 and "budget" in err
    p = cli("studies", "list", "--json", db=db)
    out, _ = p.communicate(timeout=60)
    assert json.loads(out) == []


def test_sampler_options_reach_the_sampler_and_survive_a_resume(db_url):
    """MVMO-SH with its local search on (SPEC §6: optional): the options are stored with the study,
    the stored assumptions name them, and a study stopped half-way resumes to the same trials."""
    options = {"local_search_prob": 0.5, "local_search_evals": 16}
    config = Study.submit({**CONFIG, "sampler": "mvmo-sh", "budget": 40, "batch_size": 4,
                                       "sampler_options": options})
    store = Store(db_url)
    whole = store.create_study(config.store_fields(), config.as_dict())
    run_study(store, whole)
    first = store.create_study(config.store_fields(), config.as_dict())

    def progress(info):
        if info.done == 8:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(store, first, progress=progress, on_interrupt="requeue")
    assert store.get_study(first)["n_trials"] == 8
    run_study(store, first)
    a, b = store.trials(whole), store.trials(first)
    assert [t["params"] for t in a] == [t["params"] for t in b] and len(a) == 40
    assert store.get_study(whole)["config"]["sampler_options"] == {"local_search_prob": 0.5,
                                                                     "local_search_evals": 16}
    ride = store.get_artifact(whole, "best_ride")
    assert any("local_search_prob=0.5" in line for line in ride["report"]["assumptions"])
    default = Study.submit({**CONFIG, "sampler": "mvmo-sh", "budget": 40, "batch_size": 4})
    plain = store.create_study(default.store_fields(), default.as_dict())
    run_study(store, plain)
    assert [t["params"] for t in store.trials(plain)] != [t["params"] for t in a]


def test_study_queued_without_batch_size_takes_the_workers_and_resumes_with_it(db_url):
    """A study without batch_size (as the API and the dashboard queue one) runs in batches of the
    worker's --workers, records that size, and a resume elsewhere with another backend replays it."""
    store = Store(db_url)
    cfg = Study.submit({**CONFIG, "budget": 8, "batch_size": None})
    assert cfg.batch_size is None
    sid = store.create_study(cfg.store_fields(), cfg.as_dict())
    proc = cli("worker", "--once", "--backend", "process", "--workers", "2", "--name", "w1", db=db_url)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert json.loads(out.splitlines()[-1])["status"] == "done"
    s = store.get_study(sid)
    batches = [t["batch"] for t in store.trials(sid)]
    assert s["batch_size"] == 2 and s["config"]["batch_size"] == 2
    assert batches == [0, 0, 1, 1, 2, 2, 3, 3]
    expected = trial_key(store, sid)
    # the same study stopped after two batches of a 2-process worker and resumed on a sequential one
    # (parallelism 1): it keeps its recorded batches of 2 and replays the same trials
    twin = store.create_study(cfg.store_fields(), cfg.as_dict())

    def stop_after_two_batches(info):
        if info.done >= 4:
            raise KeyboardInterrupt

    with make_backend("process", 2) as backend, pytest.raises(KeyboardInterrupt):
        run_study(store, twin, backend=backend, owner="w2", progress=stop_after_two_batches,
                  on_interrupt="requeue")
    assert store.n_trials(twin) == 4 and store.get_study(twin)["batch_size"] == 2
    assert run_study(store, twin, owner="w3").status == "done"
    assert [t["batch"] for t in store.trials(twin)] == batches
    assert trial_key(store, twin) == expected


def test_batches_written_together_at_most_every_interval_keep_the_same_trials(db_url, monkeypatch):
    """Checkpoints no longer cost a commit per batch: with a long interval the study is written after
    its first batch and at its end, each trial keeps its own batch number, and the trials equal a run
    that wrote every batch."""
    import sqlalchemy as sa

    import studies.runner as runner
    from studies.schema import checkpoint

    monkeypatch.setattr(runner, "CHECKPOINT_INTERVAL_S", 0.0)
    every_store, every = reference(db_url)
    monkeypatch.setattr(runner, "CHECKPOINT_INTERVAL_S", 3600.0)
    store, sid = reference(db_url)
    assert trial_key(store, sid) == trial_key(every_store, every)
    assert [t["batch"] for t in store.trials(sid)] == [n // 4 for n in range(48)]
    with store.engine.connect() as conn:
        rows = conn.execute(sa.select(checkpoint.c.study_id, checkpoint.c.batch, checkpoint.c.n_trials)
                            .order_by(checkpoint.c.batch)).all()
    assert [(r.batch, r.n_trials) for r in rows if r.study_id == sid] == [(0, 4), (11, 48)]
    assert len([r for r in rows if r.study_id == every]) == 12


RIDE_SET = {"mca": "CLRN", "scale": 0.5, "budget": 240, "seed": 5, "batch_size": 4, "sampler": "mvmo",
            "tracks": ["s-curve", "corner"], "aggregate": "mean"}


def ride_trial_key(store: Store, sid: str) -> list[tuple]:
    return [(*key, json.dumps(t["rides"], sort_keys=True)) for key, t in zip(trial_key(store, sid),
                                                                             store.trials(sid), strict=True)]


def test_kill_9_of_a_ride_set_study_then_resume_is_exact(db_url):
    """``tune --tracks`` killed after a stored batch, then ``studies resume``: the same trials, with the
    same per-ride results, as the uninterrupted ride-set study."""
    ref_store = Store(db_url)
    cfg = Study.submit(RIDE_SET)
    ref_sid = ref_store.create_study(cfg.store_fields(), cfg.as_dict())
    assert run_study(ref_store, ref_sid).status == "done"
    expected = ride_trial_key(ref_store, ref_sid)
    assert all(len(json.loads(k[-1])) == 2 for k in expected)
    proc = cli("tune", "--mca", "clrn", "--scale", "0.5", "--tracks", "s-curve,corner", "--aggregate",
               "mean", "--budget", "240", "--seed", "5", "--batch-size", "4", "--backend", "sequential",
               "--no-progress", "--json", db=db_url)
    store = Store(db_url)
    sid = wait_for_trials(store, 4, exclude={ref_sid})
    time.sleep(random.Random(20).uniform(0.0, 0.3))
    proc.send_signal(signal.SIGKILL)
    proc.wait(30)
    n = store.n_trials(sid)
    assert n % 4 == 0 and 4 <= n < 240  # whole batches only (several checkpoints apart)
    assert store.get_study(sid)["config"] == ref_store.get_study(ref_sid)["config"]
    resumed = cli("studies", "resume", sid, "--backend", "sequential", "--no-progress", "--json", db=db_url)
    out, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    assert ride_trial_key(store, sid) == expected
    d = json.loads(out)
    assert d["stored"] is True and [r["track"] for r in d["rides"]] == ["s-curve", "corner"]
    assert d["best"]["cost"] == min(k[2] for k in expected)


def test_an_interrupt_while_the_best_ride_is_stored_cancels_the_study_and_a_resume_finishes_it(
        db_url, monkeypatch):
    """Every trial is stored when Ctrl-C lands during the best-ride replay: the study is marked
    cancelled (it stayed 'running' with its lease held), and a resume only stores the best ride."""
    import studies.runner as runner

    store = Store(db_url)
    cfg = Study.submit({**CONFIG, "budget": 8})
    sid = store.create_study(cfg.store_fields(), cfg.as_dict())
    real = runner.best_ride_artifact

    def interrupted(*args, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "best_ride_artifact", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_study(store, sid)
    s = store.get_study(sid)
    assert s["status"] == "cancelled" and s["n_trials"] == 8 and s["job"]["state"] == "finished"
    monkeypatch.setattr(runner, "best_ride_artifact", real)
    store.resume_stopped(sid)
    assert run_study(store, sid).status == "done" and store.n_trials(sid) == 8
    assert store.get_artifact(sid, "best_ride") is not None
