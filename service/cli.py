"""The ``mcatune`` command line (SPEC §8).

Bad input (unknown MCA, scale outside (0, 1.5], bad CSV, unknown preset, bad
parameter file: a :class:`~mcas.errors.McatuneError`) exits with code 2 and a one-line message
naming the field. Any other exception is a bug: one line "internal error, please report it" with an
id, exit code 70 (``EX_SOFTWARE``), the traceback in a log file named there (and on stderr with
``MCATUNE_DEBUG=1``).
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from mcas.errors import McatuneError
from service import formatting
from service.cli_common import InputError, Interrupted, announce_compile, dump_json, rsi_cycle, writing


def cmd_simulate(args: argparse.Namespace) -> int:
    from mcas.registry import mca_names
    from service.simulation import other_scale_rule, score_ride

    if args.preset and args.params:
        raise InputError("--preset and --params are mutually exclusive")
    cycle = rsi_cycle(args.rsi_cycle, "--export", args.export)
    if args.tracks:
        from service.ride_set_cmd import simulate_rides
        return simulate_rides(args)
    names = mca_names() if args.mca.lower() == "all" else [args.mca]
    if len(names) > 1 and (args.plot or args.export or args.params):
        raise InputError("--plot, --export and --params need a single --mca")
    rides, not_run = [], {}
    for name in names:
        try:
            rides.append(score_ride(name, args.scale, preset=args.preset, params_file=args.params,
                                    track=args.track, plant=args.plant, profile=args.criteria,
                                    scale_criterion=args.scale_criterion, before_ride=announce_compile))
        except McatuneError as exc:
            if len(names) == 1:
                raise
            not_run[name] = str(exc).splitlines()[0]  # e.g. MPC's T_mpc on a 100 Hz ride
    if not rides:  # nothing ran: the input itself is bad, say it once
        raise InputError(next(iter(not_run.values())))
    if args.plot:
        from criteria import get_profile
        from service.plots import plot_ride
        r = rides[0]
        with writing(args.plot, "--plot"):
            plot_ride(r.motion, get_profile(args.criteria), args.plot,
                      title=f"{r.spec.name} on {r.track.name}, k = {r.k}, MF = {r.report.MF}")
    if args.export:
        from mcas.plant.rsi_export import write_rsi_csv
        with writing(args.export, "--export"):
            write_rsi_csv(rides[0].motion, args.export, cycle=cycle)
    others = [other_scale_rule(r, args.criteria) for r in rides]
    if args.json:
        payload = [{**r.as_dict(), "scale_criterion": args.scale_criterion, "other_scale_criterion": o}
                   for r, o in zip(rides, others, strict=True)]
        payload += [{"mca": m, "scale": args.scale, "error": e} for m, e in not_run.items()]
        print(dump_json(payload if len(names) > 1 else payload[0]))
    elif len(names) == 1:
        print(formatting.ride_report(rides[0], others[0]))
    else:
        print(formatting.comparison_table(rides, others))
        for name, error in not_run.items():
            print(f"not run: {name}: {error}")
        n = len({a for r in rides for a in r.as_dict()["assumptions"]})
        print(f"\n{n} assumptions in force for these rides (the decisions where the thesis is silent); "
              "--json lists them per MCA")
    for path, what in ((args.plot, "plot"), (args.export, "RSI trajectory")):
        if path and not args.json:
            print(f"{what} written to {path}")
    return 1 if not_run else 0


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mcatune")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mcatune",
        description="Simulate, score and auto-tune motion cueing algorithms for a KUKA Robocoaster.")
    parser.add_argument("--version", action="version", version=f"mcatune {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    sim = sub.add_parser("simulate", help="one ride: MCA + plant + criteria (Tab. B.11 table)",
                         description="Simulate one MCA on a track and print the well-tuned index MF "
                                     "with every C1*-C5* component bit (thesis Tab. B.11).")
    sim.add_argument("--mca", required=True, help="MCA name (case-insensitive) or 'all'")
    sim.add_argument("--scale", type=float, default=0.4, help="outer scale factor k, 0 < k <= 1.5 "
                                                              "(default 0.4)")
    sim.add_argument("--preset", default=None, help="parameter preset (default: 'default')")
    sim.add_argument("--params", default=None, metavar="FILE", help="YAML/JSON file of parameters")
    sim.add_argument("--track", default="s-curve", help="built-in track name or a CSV file "
                                                        "(default s-curve)")
    sim.add_argument("--tracks", default=None, metavar="A,B,C.csv",
                     help="score on several rides (comma-separated): a per-ride MF table; with a "
                          "--params file from `tune --tracks --json`, rides outside its tuning set are "
                          "marked held out")
    sim.add_argument("--plant", default=None, metavar="FILE", help="plant profile YAML "
                                                                   "(default: packaged Robocoaster)")
    sim.add_argument("--criteria", default="default", help="criteria profile (default: Tab. 5.9)")
    sim.add_argument("--scale-criterion", default="k_S1", choices=("k_S1", "k_S"),
                     help="what C4* judges: k_S1 = k_S/k in [0.9, 1], as mcatune table and every fixed-k "
                          "study (default), or k_S in [k_S_min, k_S_max] (Tab. 5.9); the output gives the "
                          "MF under the other one too")
    sim.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    sim.add_argument("--plot", default=None, metavar="OUT.png", help="write the Fig. 5.15 panels")
    sim.add_argument("--export", default=None, metavar="OUT.csv", help="write the EE trajectory at the "
                                                                       "KUKA RSI rate")
    sim.add_argument("--rsi-cycle", type=float, default=None, help="with --export: RSI cycle in s, 0.012 "
                                                                   "(default) or 0.004")
    sim.set_defaults(func=cmd_simulate)

    from service import analyze_cmd, mcas_cmd, ride_cmd, ride_set_cmd, serve_cmd, studies_cmd, validate_cmd

    mcas_cmd.register(sub)
    studies_cmd.register(sub)
    ride_set_cmd.register(sub)
    analyze_cmd.register(sub)
    validate_cmd.register(sub)
    serve_cmd.register(sub)
    ride_cmd.register(sub)
    return parser


def _raise_interrupt(signum: int, frame: object) -> None:
    from studies.runner import STOP_REQUESTED  # imported when the handler was installed

    STOP_REQUESTED.set()  # the batch hook raises again if library code swallows this one
    raise KeyboardInterrupt


class _DropInterruptLogs(logging.Filter):
    """Drops log records that carry a KeyboardInterrupt.

    An interrupt can land while SQLAlchemy's pool hands back a connection. The pool then logs
    "Exception during reset or similar" with a traceback, invalidates the connection and re-raises,
    and ``main`` reports the stop in one line. The record would only add a traceback to that line.
    """

    def filter(self, record: logging.LogRecord) -> bool:
        return not (record.exc_info and isinstance(record.exc_info[1], KeyboardInterrupt))


@contextmanager
def _interrupts_stop_the_run(enabled: bool) -> Iterator[None]:
    """SIGTERM (``kill``, a service manager stopping a worker) stops a run like Ctrl-C does. While the
    run lasts, library warnings go to stderr as ``mcatune: <logger>: message``, without the log
    records of an interrupt."""
    if not enabled or threading.current_thread() is not threading.main_thread():
        yield
        return
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("mcatune: %(name)s: %(message)s"))
    handler.addFilter(_DropInterruptLogs())
    root = logging.getLogger()
    root.addHandler(handler)
    from studies.runner import STOP_REQUESTED

    STOP_REQUESTED.clear()
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        root.removeHandler(handler)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with _interrupts_stop_the_run(args.command != "serve"):  # uvicorn has its own signals and logs
            return int(args.func(args) or 0)
    except Interrupted as exc:
        print(f"mcatune: interrupted: {exc}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("mcatune: interrupted", file=sys.stderr)
        return 130
    except McatuneError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        print(f"mcatune: error: {msg}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `mcatune ... | head`: the reader left; exit quietly like other CLI tools
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        return 141
    except Exception as exc:  # noqa: BLE001 - a bug: one line with an id, the traceback in a file
        return _internal_error(exc)


EX_SOFTWARE = 70
"""Exit code of an internal error (sysexits.h), distinct from bad input's 2."""


def _internal_error(exc: Exception) -> int:
    """Report a bug without a traceback on the terminal: an id, and where its traceback was logged."""
    import tempfile
    import traceback
    import uuid

    error_id = uuid.uuid4().hex[:12]
    text = "".join(traceback.format_exception(exc))
    where = Path(os.environ.get("MCATUNE_LOG_DIR") or tempfile.gettempdir()) / f"mcatune-error-{error_id}.log"
    try:
        where.write_text(f"mcatune {_version()} internal error {error_id}\n{text}")
        logged = f"traceback in {where}"
    except OSError:
        logged = "set MCATUNE_DEBUG=1 to see the traceback"
    if os.environ.get("MCATUNE_DEBUG"):
        print(text, file=sys.stderr, end="")
    print(f"mcatune: internal error, please report it (id {error_id}; {logged})", file=sys.stderr)
    return EX_SOFTWARE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
