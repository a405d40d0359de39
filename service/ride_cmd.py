"""``mcatune ride`` (the trajectory PC over KUKA RSI), ``mcatune robot-sim`` (the controller's side, to
rehearse a ride) and ``mcatune rides list|show|export`` (recorded rides)."""

from __future__ import annotations

import argparse
import json
import socket
import sys
from pathlib import Path

from live.rsi import check_cycle
from mcas.errors import FieldError
from service.cli_common import InputError, dump_json

DEFAULT_RSI_PORT = 49152


def _cycle(value: str) -> float:
    try:
        return check_cycle(float(value), "--cycle")
    except FieldError as exc:
        raise argparse.ArgumentTypeError(exc.message) from None


def _store(args: argparse.Namespace):
    from studies.store import Store, StoreUnavailable

    try:
        return Store(args.db)
    except StoreUnavailable as exc:
        raise InputError(f"--db: {exc}") from None


def _from_study(args, store):
    """(spec, params, track, k, plant, setup) of a study's best trial (``--study``)."""
    from studies.config import Study
    from studies.trials import best_trial
    from tuner.cost import problem_context

    try:
        sid = store.find_study(args.study)
    except Exception as exc:  # noqa: BLE001 - unknown/ambiguous id: one line
        raise InputError(f"--study: {exc}") from None
    top = best_trial(store.trials(sid))
    if top is None:
        raise InputError(f"--study: study {sid[:8]} has no trials yet")
    study = Study.from_mapping(store.get_study(sid)["config"])
    problem = study.problem()
    ctx = problem_context(problem)
    params, k = problem.mca_params(top.params, ctx.spec)
    if ctx.track is None:
        raise InputError("--study: a ride-set study: pass --track to choose the ride")
    return ctx.spec, params, ctx.track, k, ctx.plant, {
        "source": f"study {sid} trial {top.number}", "study_id": sid, "params": dict(top.params)}


def _from_args(args):
    import dataclasses

    from mcas.plant.profile import load_plant_profile
    from mcas.registry import get_mca
    from service.simulation import check_scale, load_params_file, parameter_preset

    if not args.mca:
        raise InputError("--mca or --study is required")
    spec = get_mca(args.mca)
    if args.params:
        params, source = load_params_file(spec, args.params), f"file {args.params}"
    else:
        preset = args.preset or "default"
        params, source = parameter_preset(spec, preset), f"preset {preset}"
    return spec, params, None, check_scale(args.scale), load_plant_profile(args.plant), {
        "source": source, "params": dataclasses.asdict(params)}


def cmd_ride(args: argparse.Namespace) -> int:
    from live.cycle import StreamInput, TrackInput, make_plan, make_playback
    from live.ride import RideServer, run_recorded
    from mcas.motion import scale
    from mcas.tracks import get_track

    store = None if args.no_store else _store(args)
    if args.study:
        if store is None:
            raise InputError("--study needs the store (drop --no-store)")
        spec, params, track, k, plant, setup = _from_study(args, store)
        if args.scale is not None:
            k = args.scale
    else:
        args.scale = 0.4 if args.scale is None else args.scale
        spec, params, track, k, plant, setup = _from_args(args)
    if args.track or track is None:
        try:
            track = get_track(args.track or "s-curve")
        except OSError as exc:
            raise InputError(f"--track: {exc}") from None
    note = None
    if args.input:
        if not spec.causal:
            raise InputError(f"--input: {spec.name} is not causal (its output needs the future): it can only "
                             "play a precomputed ride (drop --input)")
        port = _udp_port(args.input)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind((args.host, port))
        cap = args.max_cycles or int(3600 / args.cycle)
        source = StreamInput(sock, track.Ts, k, capacity=int(cap * args.cycle / track.Ts) + 2,
                             lag=args.input_lag)
        plan = make_plan(spec, params, source, plant, args.cycle, max_cycles=args.max_cycles)
        input_name = f"udp:{args.host}:{port}"
    elif spec.causal:
        plan = make_plan(spec, params, TrackInput(scale(track, k)), plant, args.cycle,
                         max_cycles=args.max_cycles)
        input_name = track.name
    else:
        plan = make_playback(spec, params, track, k, plant, args.cycle, max_cycles=args.max_cycles)
        input_name = track.name
        note = (f"{spec.name} is not causal (its output needs the future): playing its precomputed ride, "
                "as the thesis's trajectory PC did")
    setup.update({"mca": spec.name, "k": k, "input": input_name, "cycle_ms": args.cycle * 1e3,
                  "live": spec.causal, "mode": "live" if spec.causal else "precomputed"})
    server = RideServer(plan, setup, host=args.host, port=args.port, first_timeout=args.wait)
    if note:
        print(f"mcatune ride: {note}", file=sys.stderr)
    print(f"mcatune ride: {spec.name} ({setup['source']}) on {input_name}, k = {k}, RSI cycle "
          f"{args.cycle * 1e3:g} ms; waiting for the controller on udp "
          f"{server.address[0]}:{server.address[1]}",
          file=sys.stderr, flush=True)
    rec, ride_id = run_recorded(server, store)
    summary = rec.summary()
    if ride_id:
        summary["id"] = ride_id
    if args.json:
        print(dump_json(summary))
    else:
        print(_ride_text(summary, ride_id))
    return 0 if rec.status in ("done", "stopped") else 1


def _udp_port(text: str) -> int:
    value = text.removeprefix("udp:")
    try:
        port = int(value)
    except ValueError:
        raise InputError(f"--input: expected udp:PORT, got {text!r}") from None
    if not 0 < port < 65536:
        raise InputError(f"--input: port must be in 1..65535, got {port}")
    return port


def _ride_text(s: dict, ride_id: str | None) -> str:
    c, comp, ans = s["counts"], s["compute"], s["answer"]
    fmt = "{:.3f}".format
    lines = [f"ride {ride_id or '(not stored)'}: {s['status']}, {s['cycles']} cycles at {s['cycle_ms']:g} ms "
             f"({', '.join(f'{k} {v}' for k, v in s['phase_cycles'].items() if v)})",
             f"compute per cycle: p50 {fmt(comp['p50_ms'] or 0)} ms, p99 {fmt(comp['p99_ms'] or 0)} ms, "
             f"p99.9 {fmt(comp['p999_ms'] or 0)} ms, max {fmt(comp['max_ms'] or 0)} ms",
             f"answer (receive -> send): p99.9 {fmt(ans['p999_ms'] or 0)} ms, late {c['late_answers']}",
             f"missed cycles {c['missed_cycles']}, stale datagrams dropped {c['stale_dropped']}, unparsable "
             f"{c['unparsable']}, controller Delay {c['controller_delay']}; priority: {s['priority']}"]
    clamps = [e for e in s["events"] if e["kind"] == "clamp"]
    if clamps:
        lines.append(f"clamped cycles: {len(clamps)} (first at cycle {clamps[0]['cycle']})")
    for e in s["events"]:
        if e["kind"] in ("washout", "input", "controller"):
            lines.append(f"event: {e}")
    return "\n".join(lines)


def cmd_robot_sim(args: argparse.Namespace) -> int:
    from live.robot_sim import run_robot_sim

    start = tuple(float(v) for v in args.start_axes.split(",")) if args.start_axes else None
    if start is not None and len(start) != 6:
        raise InputError("--start-axes: expected 6 comma-separated angles A1..A6 in deg")
    kwargs = {"start_axes": start} if start else {}
    res = run_robot_sim(args.host, args.port, cycle=args.cycle, max_late=args.max_late,
                        max_cycles=args.max_cycles, first_answer_timeout=args.wait, **kwargs)
    if args.log:
        res.write(args.log)
    summary = res.summary()
    if args.json:
        print(dump_json(summary))
    else:
        lat = summary["latency"]
        print(f"robot-sim: {summary['cycles']} cycles at {summary['cycle_ms']:g} ms, {summary['answered']} "
              f"answered; late or missing {summary['late_before_end']} during the ride (+"
              f"{res.trailing_silence} after its end), wrong IPOC {res.wrong_ipoc}, unparsable "
              f"{res.unparsable}; stopped: {res.stop_reason}")
        if lat["n"]:
            print(f"answer latency: p50 {lat['p50_ms']:.3f} ms, p99 {lat['p99_ms']:.3f} ms, p99.9 "
                  f"{lat['p999_ms']:.3f} ms, max {lat['max_ms']:.3f} ms")
        if args.log:
            print(f"log of commanded axes written to {args.log}")
    return 0 if summary["answered"] else 1


def cmd_rides(args: argparse.Namespace) -> int:
    from studies import rides

    store = _store(args)
    if args.action == "list":
        rows = rides.list_rides(store)
        if args.json:
            print(dump_json(rows))
            return 0
        for r in rows:
            c = r["counts"] or {}
            print(f"{r['id'][:8]}  {r['created_at']:%Y-%m-%d %H:%M}  {r['status']:<9} {r['mca']:<8} "
                  f"{r['cycle_ms']:>4g} ms  {r['input']:<16} cycles {r['cycles']}  late "
                  f"{c.get('late_answers')}  compute p99.9 {r['compute_p999_ms']} ms")
        if not rows:
            print("no rides recorded yet (mcatune ride)")
        return 0
    ride_id = rides.find_ride(store, args.id)
    row = rides.get_ride(store, ride_id, arrays=args.action == "export")
    if args.action == "show":
        if args.json or not row["summary"].get("counts"):  # a running ride has no counts yet
            print(dump_json(row))
        else:
            print(_ride_text(row["summary"], ride_id))
        return 0
    arrays = row["arrays"]
    if arrays is None:
        raise InputError(f"ride {ride_id[:8]} has no recorded cycles yet (still running?)")
    out = Path(args.out)
    if out.suffix == ".json":
        out.write_text(json.dumps({**row["summary"], "id": ride_id,
                                   **{k: v.tolist() for k, v in arrays.items()}}, default=str))
    else:
        from live.cycle import PHASES

        with out.open("w") as fh:
            fh.write("cycle,ipoc,phase,compute_ms,answer_ms,A1,A2,A3,A4,A5,A6\n")
            for j in range(arrays["axes"].shape[0]):
                axes = ",".join(f"{a:.10f}" for a in arrays["axes"][j])
                fh.write(f"{j},{arrays['ipoc'][j]},{PHASES[arrays['phases'][j]]},"
                         f"{arrays['compute_ns'][j] / 1e6:.6f},{arrays['answer_ns'][j] / 1e6:.6f},{axes}\n")
    print(f"ride {ride_id[:8]} written to {out}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser("ride", help="the trajectory PC: the MCA live over KUKA RSI (UDP)",
                       description="Bind a UDP port, wait for the robot controller's <Rob> datagrams and "
                                   "answer each cycle with the MCA's axis corrections (<Sen> AK + echoed "
                                   "IPOC): ramp in, ride, wash out, ramp back. Causal MCAs run live; a "
                                   "non-causal one plays its precomputed ride. The ride is recorded in the "
                                   "store.")
    r.add_argument("--study", default=None, metavar="ID", help="ride a tuned study's best trial")
    r.add_argument("--mca", default=None, help="MCA name (without --study)")
    r.add_argument("--preset", default=None, help="parameter preset (default: 'default')")
    r.add_argument("--params", default=None, metavar="FILE", help="YAML/JSON file of parameters")
    r.add_argument("--scale", type=float, default=None, help="outer scale factor k (default: the study's, "
                                                             "else 0.4)")
    r.add_argument("--track", default=None, help="built-in track or CSV, played in real time (default: the "
                                                 "study's, else s-curve)")
    r.add_argument("--input", default=None, metavar="udp:PORT",
                   help="a live vehicle stream instead of a track (packet format: docs/INTERFACES.md)")
    r.add_argument("--input-lag", type=float, default=0.03, metavar="S",
                   help="how far the ride plays behind the vehicle stream (s, default 0.03)")
    r.add_argument("--plant", default=None, metavar="FILE", help="plant profile YAML")
    r.add_argument("--host", default="127.0.0.1", help="address to bind (default loopback; a lab network "
                                                       "deliberately)")
    r.add_argument("--port", type=int, default=DEFAULT_RSI_PORT,
                   help=f"UDP port (default {DEFAULT_RSI_PORT})")
    r.add_argument("--cycle", type=_cycle, default=0.012, help="RSI cycle in s: 0.012 (default) or 0.004")
    r.add_argument("--max-cycles", type=int, default=None, help="end the ride after this many ride cycles")
    r.add_argument("--wait", type=float, default=60.0, help="seconds to wait for the controller (default 60)")
    r.add_argument("--db", default=None, help="store URL (default MCATUNE_DB or sqlite:///mcatune.db)")
    r.add_argument("--no-store", action="store_true", help="do not record the ride")
    r.add_argument("--json", action="store_true", help="the ride's summary as JSON")
    r.set_defaults(func=cmd_ride)

    s = sub.add_parser("robot-sim", help="the robot controller's side of RSI, to rehearse a ride",
                       description="Send <Rob> every cycle to the trajectory PC, apply its AK corrections, "
                                   "count late or wrong-IPOC answers (Delay), stop after --max-late of them "
                                   "in a row and log the commanded axes.")
    s.add_argument("--host", default="127.0.0.1", help="the trajectory PC's address (default loopback)")
    s.add_argument("--port", type=int, default=DEFAULT_RSI_PORT,
                   help=f"its UDP port (default {DEFAULT_RSI_PORT})")
    s.add_argument("--cycle", type=_cycle, default=0.012, help="RSI cycle in s: 0.012 (default) or 0.004")
    s.add_argument("--max-late", type=int, default=100, help="late cycles in a row that stop the robot")
    s.add_argument("--max-cycles", type=int, default=1_000_000, help="stop after this many cycles")
    s.add_argument("--start-axes", default=None, metavar="A1,..,A6", help="axes at RSI start in deg "
                                                                          "(default eq. 3.1)")
    s.add_argument("--wait", type=float, default=30.0, help="seconds to wait for a first answer")
    s.add_argument("--log", default=None, metavar="OUT.csv|OUT.json", help="write the commanded axes")
    s.add_argument("--json", action="store_true", help="the summary as JSON")
    s.set_defaults(func=cmd_robot_sim)

    rides = sub.add_parser("rides", help="recorded live rides: list, show, export")
    what = rides.add_subparsers(dest="action", required=True, metavar="ACTION")
    for name, helptext in (("list", "the newest rides"), ("show", "one ride's summary"),
                           ("export", "one ride's cycles as CSV or JSON")):
        a = what.add_parser(name, help=helptext)
        if name != "list":
            a.add_argument("id", help="ride id (a unique prefix)")
        if name == "export":
            a.add_argument("--out", required=True, metavar="OUT.csv|OUT.json")
        a.add_argument("--db", default=None, help="store URL")
        a.add_argument("--json", action="store_true")
        a.set_defaults(func=cmd_rides)
