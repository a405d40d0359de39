"""CLI commands on the study store (SPEC §8): tune, sweep, table, studies ..., worker.

Every command takes ``--db URL`` (default: ``MCATUNE_DB``, else ``sqlite:///mcatune.db`` in
the working directory).  ``tune`` and ``sweep`` create studies and run them in this process
on the chosen backend; ``worker`` drains the queue (leases jobs) until stopped.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
import time
from typing import Any

from mcas.errors import McatuneError
from mcas.plant.robot_check import robot_text
from service import formatting, outcome
from service.cli_common import InputError, Interrupted, announce_compile, dump_json, rsi_cycle, writing
from studies.bounds import bound_hits, bound_lines
from studies.schema import PENALTY_COLUMNS
from studies.store import display_url

STATUS_EXIT = {"done": 0, "cancelled": 3, "failed": 1, "lost": 4}


def _store(args: argparse.Namespace, create: bool = True):
    from studies.store import Store, StoreUnavailable

    try:
        return Store(args.db, create=create)
    except StoreUnavailable as exc:
        raise InputError(f"--db: {exc}") from None


WORKER_WAIT_DB_S = 60.0
"""How long ``mcatune worker`` waits for a database that is not there yet (``--wait-db``)."""
WAIT_POLL_S = 0.5


def _may_appear(url: str | None) -> bool:
    """Whether a database that cannot be opened may still appear: a SQLite file not created yet, or
    a database server not answering yet (a file that is not a database never becomes one)."""
    from studies.store import database_url, sqlite_file

    path = sqlite_file(database_url(url))
    return path is None or not path.exists()


def _store_when_ready(args: argparse.Namespace):
    """The worker's store, once its database exists and answers: a worker started together with
    ``mcatune serve`` (systemd, a container) waits for the server to create and migrate it, at most
    ``--wait-db`` seconds, saying so once."""
    from studies.store import database_url

    deadline = time.monotonic() + args.wait_db
    said = False
    while True:
        try:
            return _store(args, create=False)  # a worker never starts an empty database of its own
        except InputError as exc:
            if not _may_appear(args.db) or time.monotonic() >= deadline:
                raise
            if not said:
                print(f"mcatune: worker: waiting up to {args.wait_db:g} s for the study database "
                      f"{display_url(database_url(args.db))} ({str(exc).split(': ')[-1]}; --wait-db)",
                      file=sys.stderr, flush=True)
                said = True
            time.sleep(WAIT_POLL_S)


def _backend(args: argparse.Namespace):
    from tuner.backends import make_backend

    workers = 1 if args.backend == "sequential" else _workers(args)
    return make_backend(args.backend, workers, address=getattr(args, "ray_address", None))


def _workers(args: argparse.Namespace) -> int:
    """``--workers``, checked by the backends' rule (:func:`tuner.backends.check_workers`)."""
    from tuner.backends import check_workers

    try:
        return check_workers(args.workers)
    except McatuneError as exc:
        raise InputError(exc.message, field="--workers") from None


def _progress_bar(args: argparse.Namespace, total: int, desc: str):
    if getattr(args, "no_progress", False) or getattr(args, "json", False) and not sys.stderr.isatty():
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=total, file=sys.stderr, unit="eval", dynamic_ncols=True, desc=desc)

    def progress(info: Any) -> None:
        bar.update(min(info.done, total) - bar.n)
        mf = "-" if info.best_MF is None else info.best_MF
        bar.set_postfix_str(f"best cost {info.best_cost:.4g}, MF {mf}, k_S {info.best_k_S:.3f}, "
                            f"{info.rate:.1f} eval/s", refresh=False)

    return bar, progress


def _config_from_args(args: argparse.Namespace, mca: str, scale: float | None, sweep_id: str | None = None):
    """The study of the command's arguments, validated as every face validates one (``Study``)."""
    from studies.config import Study

    _workers(args)
    params = {}
    if getattr(args, "params", None):
        from service.simulation import read_params_file

        try:
            params = dict(read_params_file(args.params))
        except McatuneError as exc:
            raise InputError(f"--params: {exc}") from None
    params.update(_name_values(getattr(args, "param", None) or [], "--param"))
    fields = {"space": _space_ranges(getattr(args, "space", None) or [], mca, args.preset),
              "mca": mca, "budget": args.budget, "preset": args.preset, "scale": scale, "track": args.track,
              "plant": getattr(args, "plant", None), "params": params, "sampler": args.sampler,
              "sampler_options": _name_values(args.sampler_option or [], "--sampler-option"),
              "seed": args.seed, "sweep_id": sweep_id,
              "batch_size": args.batch_size if args.batch_size is not None
              else 1 if args.backend == "sequential" else args.workers}
    if getattr(args, "tracks", None) or getattr(args, "ride_scales", None):
        from service.ride_set_cmd import ride_set_fields  # a ride set: its first ride is its track

        if args.tracks:
            del fields["track"]
        fields.update(ride_set_fields(args))
    return Study.submit(fields)


def _space_ranges(items: list[str], mca: str, preset: str) -> dict[str, dict[str, Any]]:
    """Repeatable ``--space NAME=LO:HI[:log|:lin]``: search-range overrides (the study's ``space``); the
    scaling defaults to the preset's own for that parameter (log for ZyRo's q1 ...), else linear."""
    from tuner.presets import load_tuning_preset

    try:
        own = {p.name: p.log for p in load_tuning_preset(mca, preset).space.params}
    except McatuneError:
        own = {}  # an unknown MCA or preset: the study's own check names it
    out: dict[str, dict[str, Any]] = {}
    for item in items:
        name, sep, text = item.partition("=")
        parts = text.split(":")
        if not sep or not name.strip() or len(parts) not in (2, 3) or parts[2:] not in ([], ["log"], ["lin"]):
            raise InputError(f"--space: expected NAME=LO:HI or NAME=LO:HI:log|lin, got {item!r}")
        try:
            low, high = float(parts[0]), float(parts[1])
        except ValueError:
            raise InputError(f"--space: {name.strip()}: LO and HI must be numbers, got {text!r}") from None
        name = name.strip()
        out[name] = {"low": low, "high": high,
                     "log": parts[2] == "log" if len(parts) == 3 else own.get(name, False)}
    return out


def _name_values(items: list[str], flag: str) -> dict[str, Any]:
    """Repeatable ``NAME=VALUE`` options (``--sampler-option``, ``--param``); VALUE is read as JSON
    (1e-3, true, [0.5, 1]), else kept as a string (best1bin)."""
    out: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"expected NAME=VALUE, got {item!r}", field=f"{flag}")
        try:
            value = json.loads(text)
        except ValueError:
            value = text
        out[name.strip()] = value
    return out


def _run(store, study_id: str, args: argparse.Namespace, backend, desc: str) -> Any:
    from studies.runner import run_study

    study = store.get_study(study_id)
    announce_compile()
    bar, progress = _progress_bar(args, study["budget"], desc)
    if bar is not None:
        bar.update(study["n_trials"])
    try:
        return run_study(store, study_id, backend=backend, progress=progress)
    except KeyboardInterrupt:
        raise Interrupted(f"study {study_id} stopped after {store.n_trials(study_id)} trials and marked "
                          f"cancelled; continue it with: mcatune studies resume {study_id[:8]}") from None
    finally:
        if bar is not None:
            bar.close()


def best_summary(store, study_id: str) -> dict[str, Any]:
    """Study row + best trial + the best ride's criteria report (from the stored artifact)."""
    from studies.trials import best_trial

    study, rows = store.get_study(study_id), store.trials(study_id)
    top = best_trial(rows)
    best = None if top is None else next(r for r in rows if r["number"] == top.number)
    ride = store.get_artifact(study_id, "best_ride")
    return {"study": study, "best": best, "ride": ride}


def _study_json(study: dict[str, Any]) -> dict[str, Any]:
    from studies.kind import study_kind

    out = {k: v for k, v in study.items() if k != "job"}
    out["kind"] = study_kind(study)
    job = study.get("job") or {}
    out["job"] = {k: job.get(k) for k in ("state", "lease_owner", "lease_expires_at", "cancel_requested",
                                          "attempts")}
    return out


def cmd_tune(args: argparse.Namespace) -> int:
    """Create a study in the store (a ride-set study with ``--tracks``), run it here, print the best
    ride (SPEC §8 ``tune``)."""
    config = _config_from_args(args, args.mca, args.scale)
    store = _store(args)
    sid = store.create_study(config.store_fields(), config.as_dict())
    rides = f" on {len(config.tracks)} rides" if config.tracks else ""
    t0 = time.perf_counter()
    with _backend(args) as backend:
        outcome = _run(store, sid, args, backend, f"tune {config.mca}/{config.preset}{rides}")
    wall = time.perf_counter() - t0
    return _report_study(store, sid, args, wall, outcome.status)


def _report_study(store, sid: str, args: argparse.Namespace, wall: float | None, status: str) -> int:
    """Print a study's result (a ride-set study's per ride); the exit code of its ``status``."""
    info = best_summary(store, sid)
    study, best = info["study"], info["best"]
    if best is None or best["status"] != "ok":
        print(f"mcatune: study {sid} {status}: no successful evaluation "
              f"({study.get('error') or (best or {}).get('error') or 'no trials'})", file=sys.stderr)
        return STATUS_EXIT.get(status, 1) or 1
    if study["config"].get("tracks"):
        from service.ride_set_cmd import report_ride_set

        report_ride_set(info, args, wall, display_url(store.url))
    else:
        _report_single(store, sid, info, args, wall)
    return STATUS_EXIT.get(status, 1)


def _report_single(store, sid: str, info: dict[str, Any], args: argparse.Namespace,
                   wall: float | None) -> None:
    """The result of a single-track study: JSON, or the assumptions, criteria bits and best trial."""
    study, best, ride = info["study"], info["best"], info["ride"]
    options = study["config"].get("sampler_options") or {}
    k_S1 = ride["report"].get("k_S1") if ride else (best["k_S"] / study["scale"] if study["scale"] else None)
    hits = bound_hits(study["config"], best["params"])
    if args.json:
        payload: dict[str, Any] = dict(ride["report"]) if ride else {}
        payload.update({"mca": study["mca"], "scale": ride["k"] if ride else study["scale"],
                        "study_id": sid, "status": study["status"],
                        "best": {"number": best["number"], "params": best["params"], "cost": best["cost"],
                                 "MF": best["MF"], "G": [best["G1"], best["G2"], best["G3"], best["G4"]],
                                 "feasible": best["feasible"], "drivable": best.get("drivable"),
                                 "k_S": best["k_S"], "k_S1": k_S1,
                                 "k_a": best["k_a"],
                                 "e_f_sh": best["e_f_sh"],
                                 "penalties": {n: best[n] for n in PENALTY_COLUMNS},
                                 "at_bounds": hits},
                        "evaluations": study["n_trials"], "budget": study["budget"], "wall_s": wall,
                        "sampler": study["sampler"], "sampler_options": options, "seed": study["seed"],
                        "preset": study["preset"], "held_params": study["config"].get("params") or {},
                        "db": display_url(store.url)})
        print(dump_json(payload))
    else:
        print(f"study {sid} [{study['status']}] in {display_url(store.url)}")
        settings = f" ({', '.join(f'{k}={v}' for k, v in options.items())})" if options else ""
        print(f"tuned {study['mca']} with preset {study['preset']}, sampler {study['sampler']}{settings}, "
              f"seed {'none (fresh entropy)' if study['seed'] is None else study['seed']}")
        if study["config"].get("params"):
            print("held fixed " + ", ".join(f"{k}={v}" for k, v in study["config"]["params"].items()))
        print(f"evaluations {study['n_trials']} of budget {study['budget']}"
              + (f" in {wall:.1f} s ({study['n_trials'] / wall:.1f} eval/s)" if wall else ""))
        if ride:  # the assumptions under their heading first: the output ends with the result
            print(f"\nAssumptions in force ({len(ride['report']['assumptions'])}):")
            print("\n".join(f"  - {a}" for a in ride["report"]["assumptions"]))
            print()
            print(formatting.report_bits(ride["report"], study["mca"]))
        if ride and "robot" in ride["report"]:
            print(robot_text(ride["report"]["robot"]))
        print(f"\nbest trial #{best['number']}: cost F = {best['cost']:.6g}, MF = {best['MF']}, "
              f"k_S = {best['k_S']:.4f}" + ("" if k_S1 is None else f" (k_S1 = {k_S1:.4f})")
              + f", k_a = {best['k_a']:.4f}, e*_f,sh = {best['e_f_sh']:.4f}")
        print_best_params(best["params"], hits, study, display_url(store.url))
        for line in outcome.start_point_lines(store.trial(sid, 0), best, study["mca"], study["preset"]):
            print(line)
        print()
        print("\n".join(outcome.next_steps(study, display_url(store.url))))


def print_best_params(params: dict[str, Any], hits: list[dict[str, Any]], study: dict[str, Any],
                      db: str) -> None:
    """The best trial's searched values, each on a search bound marked, then the ``tune`` that widens them."""
    width = max(len(n) for n in params)
    side = {h["name"]: h for h in hits}
    print("Best parameters:")
    for n, v in params.items():
        h = side.get(n)
        mark = (f"{v:<12.6g} <- on the {h['bound']} bound of [{h['low']:.4g}, {h['high']:.4g}] "
                f"({h['source']})" if h else f"{v:.6g}")
        print(f"  {n:<{width}} = {mark}")
    config = study["config"]
    kept = "".join(f" --space {n}={r['low']:.4g}:{r['high']:.4g}"
                   for n, r in (config.get("space") or {}).items() if n not in side)
    again = (f"mcatune tune --mca {study['mca']} --preset {study['preset']} --budget {study['budget']}"
             + (f" --tracks {','.join(config['tracks'])}" if config.get("tracks") else "")
             + (f" --scale {study['scale']:g}" if study.get("scale") is not None and not config.get("tracks")
                else "")
             + outcome.db_option(db) + kept)
    for line in bound_lines(hits, len(params), again):
        print(line)


def cmd_sweep(args: argparse.Namespace) -> int:
    """MCAs × scale factors, one study per cell (the Tab. 5.11 grid), run on the chosen backend."""
    import uuid

    from mcas.registry import get_mca, mca_names
    from studies.config import SweepCells

    try:
        scales = [float(s) for s in args.scales.split(",") if s.strip()]
    except ValueError as exc:
        raise InputError(f"--scales: {exc}") from None
    if not scales:
        raise InputError("--scales: give at least one scale factor")
    cells = SweepCells.parse(args.mcas.split(","), scales)  # each MCA and scale once, as over the API
    mcas = mca_names() if args.mcas.lower() == "all" else [get_mca(m).name for m in cells.mcas]
    scales = cells.scales
    sweep_id = str(uuid.uuid4())
    configs = [_config_from_args(args, m, k, sweep_id) for m in mcas for k in scales]  # all validated first
    store = _store(args)
    ids = [store.create_study(c.store_fields(), c.as_dict()) for c in configs]
    print(f"sweep {sweep_id}: {len(ids)} studies ({len(mcas)} MCAs x {len(scales)} scales)", file=sys.stderr)
    statuses = []
    t0 = time.perf_counter()
    with _backend(args) as backend:
        for c, sid in zip(configs, ids, strict=True):
            try:
                outcome = _run(store, sid, args, backend, f"{c.mca} k={c.scale:g}")
            except Interrupted as exc:
                left = len(ids) - len(statuses) - 1
                raise Interrupted(f"{exc}; {left} more studies of sweep {sweep_id[:8]} stay queued "
                                  "('mcatune worker --once' runs them)" if left else str(exc)) from None
            statuses.append(outcome.status)
    wall = time.perf_counter() - t0
    table = _table_payload(store, sweep_id)
    if args.json:
        print(dump_json({"sweep_id": sweep_id, "studies": ids, "statuses": statuses, "wall_s": wall,
                         "table": table}))
    else:
        print(formatting.mf_grid(table))
        print(f"\nsweep {sweep_id}: {statuses.count('done')}/{len(ids)} studies done in {wall:.1f} s")
    return 0 if all(s == "done" for s in statuses) else 1


def _table_payload(store, sweep_id: str | None, track: str | None = None) -> dict[str, Any]:
    from studies.table import best_mf_table, thesis_table

    t = best_mf_table(store, sweep_id, track)
    t["thesis"] = thesis_table()
    return t


THESIS_FRONTIER = {"ZyRo": 0.92}
"""The thesis's largest k_S with MF ≥ 14: ZyRo auto-tuned AT1 (Tab. 5.13); other MCAs not reported."""


def frontier_of(store, study_id: str) -> dict[str, Any]:
    """Largest k_S among the study's trials with MF ≥ 14 (None when no trial reaches 14)."""
    good = [t for t in store.trials(study_id) if t["status"] == "ok" and (t["MF"] or 0) >= 14
            and t["k_S"] is not None]
    if not good:
        return {"k_S": None, "MF": None, "number": None, "params": None}
    best = max(good, key=lambda t: (t["k_S"], -t["number"]))
    return {"k_S": best["k_S"], "MF": best["MF"], "number": best["number"], "params": best["params"]}


def cmd_frontier(args: argparse.Namespace) -> int:
    """For each MCA: the largest global scale factor k_S with MF ≥ 14, found by tuning with k free."""
    from mcas.registry import get_mca, mca_names

    args.preset = "frontier"
    mcas = mca_names() if args.mca.lower() == "all" else [get_mca(m).name for m in args.mca.split(",")]
    configs = [_config_from_args(args, m, None) for m in mcas]
    store = _store(args)
    rows = []
    with _backend(args) as backend:
        for c in configs:
            sid = store.create_study(c.store_fields(), c.as_dict())
            outcome = _run(store, sid, args, backend, f"frontier {c.mca}")
            rows.append({"mca": c.mca, "study_id": sid, "status": outcome.status,
                         "evaluations": store.n_trials(sid), **frontier_of(store, sid),
                         "thesis_k_S": THESIS_FRONTIER.get(c.mca)})
    if args.json:
        print(dump_json(rows))
        return 0
    body = [(r["mca"], "-" if r["k_S"] is None else f"{r['k_S']:.3f}", r["MF"] or "-", r["evaluations"],
             "-" if r["thesis_k_S"] is None else f"{r['thesis_k_S']:.2f}", r["study_id"][:8]) for r in rows]
    print("Largest global scale factor k_S with MF >= 14 (tuned with the outer scale k free)")
    print(formatting.table(("MCA", "k_S", "MF", "evaluations", "thesis", "study"), body))
    return 0


def cmd_table(args: argparse.Namespace) -> int:
    table = _table_payload(_store(args), args.sweep, args.track)
    if args.json:
        print(dump_json(table))
    else:
        print(formatting.mf_grid(table))
    return 0


def cmd_studies_list(args: argparse.Namespace) -> int:
    rows = _store(args).list_studies()
    if args.json:
        print(dump_json([_study_json(r) for r in rows]))
        return 0
    from studies.kind import kind_label, study_kind

    header = ("id", "status", "mca", "preset", "k", "rides", "track", "sampler", "trials", "best MF",
              "best cost", "created")
    body = []
    for r in rows:
        rides, k = kind_label(study_kind(r), r["scale"])
        track = r["track"] if len(r["track"]) <= 24 else r["track"][:21] + "..."
        body.append((r["id"][:8], r["status"], r["mca"], r["preset"], k, rides, track, r["sampler"],
                     f"{r['n_trials']}/{r['budget']}", "-" if r["best_MF"] is None else r["best_MF"],
                     "-" if r["best_cost"] is None else f"{r['best_cost']:.4g}", str(r["created_at"])[:19]))
    print(formatting.table(header, body) if body else "no studies")
    return 0


def _find(store, ident: str) -> str:
    from studies.store import StoreError

    try:
        return store.find_study(ident)
    except StoreError as exc:
        raise InputError(str(exc)) from None


def cmd_studies_show(args: argparse.Namespace) -> int:
    store = _store(args)
    sid = _find(store, args.id)
    if args.json:
        info = best_summary(store, sid)
        ride = info["ride"]
        print(dump_json({"study": _study_json(info["study"]), "best": info["best"],
                         "report": ride["report"] if ride else None}))
        return 0
    study = store.get_study(sid)
    print(f"study {sid} [{study['status']}]")
    for k in ("mca", "preset", "scale", "track", "sampler", "seed", "budget", "batch_size", "n_trials",
              "error", "created_at", "updated_at"):
        value = "the worker's (not started)" if k == "batch_size" and not study[k] else study[k]
        print(f"  {k:<11} {value}")
        if k == "sampler" and study["config"].get("sampler_options"):
            print(f"  {'settings':<11} {json.dumps(study['config']['sampler_options'])}")
        if k == "preset" and study["config"].get("params"):
            print(f"  {'held':<11} {json.dumps(study['config']['params'])}")
    print(f"  job         {study['job']['state']} (owner {study['job']['lease_owner']}, "
          f"attempts {study['job']['attempts']}, cancel {study['job']['cancel_requested']})")
    if study["n_trials"]:
        print()
        return _report_study(store, sid, argparse.Namespace(json=False), None, study["status"]) and 0
    return 0


def cmd_studies_resume(args: argparse.Namespace) -> int:
    """Continue a cancelled, failed or crashed study here, from its last checkpoint."""
    from studies.runner import lease_is_live

    store = _store(args)
    sid = _find(store, args.id)
    study = store.get_study(sid)
    if study["status"] == "done":
        print(f"study {sid} is already done ({study['n_trials']} trials): nothing to do", file=sys.stderr)
        return _report_study(store, sid, args, None, "done")
    if study["status"] == "running" and lease_is_live(study["job"]):  # as the API's 409
        raise InputError(f"study {sid!r} is running (worker {study['job']['lease_owner']}); only a "
                         "cancelled, failed or crashed study can be resumed", field="study_id")
    store.requeue(sid)
    t0 = time.perf_counter()
    with _backend(args) as backend:
        outcome = _run(store, sid, args, backend, f"resume {study['mca']}/{study['preset']}")
    return _report_study(store, sid, args, time.perf_counter() - t0, outcome.status)


def cmd_studies_cancel(args: argparse.Namespace) -> int:
    store = _store(args)
    sid = _find(store, args.id)
    before = store.get_study(sid)["status"]
    status = store.request_cancel(sid)
    if before in ("done", "failed", "cancelled"):
        print(f"study {sid} is already {before}: nothing to cancel")
    elif status == "cancelled":
        print(f"study {sid}: cancelled")
    else:
        print(f"study {sid}: cancel requested; it stops after its current batch (now {status})")
    return 0


RIDE_EXPORT_KEYS = ("status", "cost", "feasible", "drivable", "MF", "G", "k_S", "k_a", "e_f_sh", "error")
"""The per-ride columns of a ride-set study's CSV export: ``ride.<track>.<key>`` for each ride."""


def _trials_csv(trials: list[dict[str, Any]]) -> str:
    """One row per trial: its parameters, its columns and, of a ride set, each ride's results."""
    names = sorted({p for t in trials for p in t["params"]})
    cols = [c for c in trials[0] if c not in ("study_id", "params", "number", "rides")] if trials else []
    rides = [r["track"] for r in (trials[0].get("rides") or ())] if trials else []
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["number", *[f"param.{n}" for n in names], *cols,
                *[f"ride.{r}.{k}" for r in rides for k in RIDE_EXPORT_KEYS]])
    for t in trials:
        per_ride = {r["track"]: r for r in t.get("rides") or ()}
        w.writerow([t["number"], *[t["params"].get(n, "") for n in names],
                    *["" if t[c] is None else t[c] for c in cols],
                    *[_ride_cell(per_ride.get(r, {}).get(k)) for r in rides for k in RIDE_EXPORT_KEYS]])
    return buf.getvalue()


def _ride_cell(value: Any) -> Any:
    """A per-ride value as a CSV cell (the G bits as one string, 1011)."""
    return "" if value is None else "".join(map(str, value)) if isinstance(value, list) else value


def cmd_studies_export(args: argparse.Namespace) -> int:
    """A study's trials as CSV or JSON (a ride-set study's with its per-ride results)."""
    cycle = rsi_cycle(args.rsi_cycle, "--best-ride", args.best_ride)
    store = _store(args)
    sid = _find(store, args.id)
    study, trials = store.get_study(sid), store.trials(sid)
    if args.best_ride and not args.out:  # the ride is what was asked for: no 2,000 rows on the terminal
        _write_best_ride(store, sid, args.best_ride, cycle)
        print(f"the {len(trials)} trials were not printed; --out FILE writes them too", file=sys.stderr)
        return 0
    if args.format == "json":
        text = dump_json({"study": _study_json(study), "trials": [
            {k: v for k, v in t.items() if k != "study_id" and not (k == "rides" and v is None)}
            for t in trials]})
    else:
        text = _trials_csv(trials)
    if args.out:
        with writing(args.out, "--out"), open(args.out, "w") as fh:
            fh.write(text)
    else:
        sys.stdout.write(text if text.endswith("\n") else text + "\n")
    if args.best_ride:
        _write_best_ride(store, sid, args.best_ride, cycle)
    return 0


def _write_best_ride(store, sid: str, path: str, cycle: float) -> None:
    """Re-simulate the best trial (:func:`studies.replay.replay`) and write its EE pose and axis values
    at the RSI rate."""
    from mcas.plant.rsi_export import write_rsi_csv
    from studies.config import Study
    from studies.replay import replay
    from studies.trials import best_trial

    best = best_trial(t for t in store.trials(sid) if t["status"] == "ok")
    if best is None:
        raise InputError(f"study {sid}: no successful trial to export")
    ride = replay(Study.stored(store.get_study(sid)["config"]), best.params)
    with writing(path, "--best-ride"):
        write_rsi_csv(ride.motion, path, cycle=cycle)
    print(f"best ride (trial #{best.number}) written to {path}", file=sys.stderr)


def cmd_worker(args: argparse.Namespace) -> int:
    """Take queued studies by lease and run them until the queue is empty (--once) or forever."""
    from studies.runner import DEFAULT_LEASE_TTL_S, run_study, worker_id

    if not 0 <= args.wait_db < float("inf"):
        raise InputError(f"--wait-db: must be a finite number of seconds >= 0, got {args.wait_db}")
    store = _store_when_ready(args)
    owner = args.name or worker_id()
    done = 0
    print(f"mcatune: worker {owner} takes queued studies from {store.url} ({args.backend} backend"
          f"{'' if args.backend == 'sequential' else f', {args.workers} workers'}); one JSON line per "
          "finished study on stdout" + ("" if args.once else "; Ctrl-C stops"), file=sys.stderr, flush=True)
    with _backend(args) as backend:
        while True:
            sid = store.lease_job(owner, args.lease_ttl or DEFAULT_LEASE_TTL_S)
            if sid is None:
                if args.once:
                    print(f"mcatune: worker {owner}: the queue is empty; {done} studies run", file=sys.stderr)
                    break
                time.sleep(args.poll)
                continue
            try:
                outcome = run_study(store, sid, backend=backend, owner=owner, leased=True,
                                    lease_ttl_s=args.lease_ttl or DEFAULT_LEASE_TTL_S, on_interrupt="requeue")
            except KeyboardInterrupt:
                print(json.dumps({"worker": owner, "study_id": sid, "status": "released",
                                  "trials": store.n_trials(sid)}), flush=True)
                raise Interrupted(f"worker {owner} stopped; study {sid} is back in the queue after "
                                  f"{store.n_trials(sid)} trials") from None
            done += 1
            print(json.dumps({"worker": owner, "study_id": sid, "status": outcome.status,
                              "trials": outcome.trials}), flush=True)
            if args.max_studies and done >= args.max_studies:
                break
    return 0


def _db_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--db", default=None, metavar="URL",
                   help="study database URL (default: $MCATUNE_DB, else sqlite:///mcatune.db)")


def _exec_args(p: argparse.ArgumentParser, default_backend: str = "process") -> None:
    p.add_argument("--workers", type=int, default=2, help="parallel workers (process/ray; default 2)")
    p.add_argument("--backend", default=default_backend, choices=("sequential", "process", "ray"),
                   help=f"evaluation backend (default {default_backend})")
    p.add_argument("--ray-address", default=None, help="Ray cluster address (default: $RAY_ADDRESS or local)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def _study_args(p: argparse.ArgumentParser) -> None:
    from tuner.samplers import DEFAULT_SAMPLER, SAMPLER_NAMES

    p.add_argument("--preset", default="default", help="tuning preset, e.g. AT1 (default: 'default')")
    p.add_argument("--budget", type=int, required=True, help="number of evaluations per study")
    p.add_argument("--sampler", default=DEFAULT_SAMPLER, choices=SAMPLER_NAMES,
                   help=f"optimiser (default {DEFAULT_SAMPLER}; mvmo-classic: the thesis's MVMO)")
    p.add_argument("--sampler-option", action="append", default=None, metavar="NAME=VALUE",
                   help="a sampler setting, repeatable, e.g. local_search_prob=0.05 for mvmo-sh; VALUE "
                        "is JSON or a plain string; an unknown NAME lists the valid ones")
    p.add_argument("--space", action="append", default=None, metavar="NAME=LO:HI",
                   help="search range of one parameter (or k), repeatable, e.g. q1=1.99:1990; replaces the "
                        "preset's range, keeps its log/linear scaling (append :log or :lin to choose)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default: fresh)")
    p.add_argument("--batch-size", type=int, default=None, help="evaluations per batch/checkpoint "
                                                                "(default: the worker count)")
    p.add_argument("--track", default="s-curve", help="built-in track name or CSV file (default s-curve)")
    p.add_argument("--plant", default=None, metavar="FILE", help="plant profile YAML (default: packaged)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def _study_command(sub: argparse._SubParsersAction, name: str, func: Any, extra: Any,
                   defaults: dict[str, Any] | None = None, **kw: Any) -> None:
    """A command that creates studies: its own arguments (``extra``), then the study, execution and
    database options."""
    p = sub.add_parser(name, **kw)
    extra(p)
    _study_args(p)
    _exec_args(p)
    _db_arg(p)
    p.set_defaults(func=func, **(defaults or {}))


def _tune_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mca", required=True, help="MCA name (case-insensitive)")
    p.add_argument("--scale", type=float, default=None,
                   help="fixed outer scale k (default: the preset's; not with presets that tune k)")
    p.add_argument("--params", default=None, metavar="FILE",
                   help="YAML/JSON file of MCA parameters held fixed (e.g. limits S_max, phi_max, or "
                        "T_mpc: 0.12 for a 100 Hz ride); a searched one leaves the search space")
    p.add_argument("--param", action="append", default=None, metavar="NAME=VALUE",
                   help="one held MCA parameter, repeatable, e.g. T_mpc=0.12; wins over --params")
    from service.ride_set_cmd import add_ride_set_arguments
    add_ride_set_arguments(p, ride_scales=True)


def _sweep_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mcas", required=True, help="'all' or a comma-separated list of MCA names")
    p.add_argument("--scales", required=True, help="comma-separated outer scale factors, e.g. 0.4,0.5")
    from service.ride_set_cmd import add_ride_set_arguments
    add_ride_set_arguments(p)


def register(sub: argparse._SubParsersAction) -> None:
    _study_command(sub, "tune", cmd_tune, _tune_args,
                   help="auto-tune one MCA with MVMO or a baseline (thesis 5.5)",
                   description="Create a study, tune the MCA's parameters (and, for AT1-style presets, the "
                               "outer scale k) by minimising F = sum w_k J_k (eq. 5.18), store every trial "
                               "and print the best ride's criteria table.")
    _study_command(sub, "sweep", cmd_sweep, _sweep_args,
                   help="tune MCAs x scale factors, one study per cell (Tab. 5.11 grid)")
    _study_command(sub, "frontier", cmd_frontier,
                   lambda p: p.add_argument("--mca", required=True,
                                            help="MCA name, comma-separated names, or 'all'"),
                   defaults={"preset": "frontier"},
                   help="largest k_S with MF >= 14 per MCA (tuning with k free)")

    tb = sub.add_parser("table", help="best MF per MCA x scale factor (thesis Tab. 5.11 layout)")
    tb.add_argument("--sweep", default=None, help="only the studies of this sweep id")
    tb.add_argument("--track", default=None, help="only the studies on this track or ride set "
                                                  "(default: the sweep's own, else s-curve, the ride of "
                                                  "Tab. 5.11)")
    tb.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    _db_arg(tb)
    tb.set_defaults(func=cmd_table)

    _register_studies(sub)
    wk = sub.add_parser("worker", help="take queued studies by lease and run them")
    wk.add_argument("--once", action="store_true", help="exit when the queue is empty")
    wk.add_argument("--max-studies", type=int, default=0, help="exit after this many studies (0: no limit)")
    wk.add_argument("--poll", type=float, default=2.0, help="seconds between queue polls (default 2)")
    wk.add_argument("--lease-ttl", type=float, default=None, help="lease time-to-live in s (default 120)")
    wk.add_argument("--name", default=None, help="worker name (default host:pid)")
    wk.add_argument("--wait-db", type=float, default=WORKER_WAIT_DB_S, metavar="S",
                    help="wait up to S seconds for a database not created (or a server not answering) "
                         "yet, e.g. when started together with 'mcatune serve' "
                         f"(default {WORKER_WAIT_DB_S:g})")
    _exec_args(wk, default_backend="sequential")
    _db_arg(wk)
    wk.set_defaults(func=cmd_worker)


def _register_studies(sub: argparse._SubParsersAction) -> None:
    """``mcatune studies list|show|resume|cancel|export``."""
    st = sub.add_parser("studies", help="list, show, resume, cancel or export stored studies")
    ss = st.add_subparsers(dest="studies_command", required=True, metavar="ACTION")

    def action(name: str, help: str, func: Any, *, study: bool = True, json_flag: bool = True):
        p = ss.add_parser(name, help=help)
        if study:
            p.add_argument("id", help="study id or unique prefix")
        if json_flag:
            p.add_argument("--json", action="store_true")
        _db_arg(p)
        p.set_defaults(func=func)
        return p

    action("list", "all studies", cmd_studies_list, study=False)
    action("show", "one study: configuration, progress, best trial", cmd_studies_show)
    _exec_args(action("resume", "continue a crashed or interrupted study from its last checkpoint",
                      cmd_studies_resume))
    action("cancel", "stop a study (a queued one at once, a running one after its batch)", cmd_studies_cancel,
           json_flag=False)
    ex = action("export", "trials as CSV/JSON; the best ride as RSI CSV", cmd_studies_export, json_flag=False)
    ex.add_argument("--format", choices=("csv", "json"), default="csv")
    ex.add_argument("--out", default=None, metavar="FILE", help="write the trials here (default stdout; "
                                                                "with --best-ride only to this file)")
    ex.add_argument("--best-ride", default=None, metavar="OUT.csv", help="EE trajectory of the best trial "
                                                                         "(the trials then go only to --out)")
    ex.add_argument("--rsi-cycle", type=float, default=None, help="with --best-ride: RSI cycle in s, 0.012 "
                                                                  "(default) or 0.004")
