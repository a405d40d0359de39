"""The live ride on loopback against the robot simulator: equal to the offline export after the ramp-in
for every causal MCA at 12 and 4 ms; washout on a stopped input; bad datagrams and IPOCs; Ctrl-C."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from live.cycle import (
    PHASES,
    RIDE,
    WASHOUT,
    StreamInput,
    TrackInput,
    make_plan,
    make_playback,
    offline_axes,
    vehicle_packet,
)
from live.ride import RideServer, run_recorded
from live.robot_sim import run_robot_sim
from live.rsi import format_rob, format_sen, parse_sen
from live.safety import RANGE_MARGIN_DEG
from mcas.errors import FieldError
from mcas.motion import scale
from mcas.plant.robocoaster import default_plant_profile
from mcas.registry import MCAS, get_mca
from mcas.tracks import get_track
from tests.loopback import stop_process

ROOT = Path(__file__).resolve().parents[1]
CAUSAL = [name for name, spec in MCAS.items() if spec.causal]
K = 0.5
RIDE_CYCLES = 120


def _ride(plan, setup=None, store=None, max_late=8, during=None):
    """Ride ``plan`` against the simulator in this process; returns (record, sim result, ride id)."""
    server = RideServer(plan, setup or {"mca": "test", "source": "test", "input": "test"}, port=0,
                        first_timeout=20.0)
    out = {}

    def serve():
        out["rec"], out["id"] = run_recorded(server, store)

    th = threading.Thread(target=serve)
    th.start()
    if during is not None:
        during(server)
    sim = run_robot_sim(*server.address, cycle=plan.cycle, max_late=max_late, first_answer_timeout=20.0)
    th.join(30)
    return out["rec"], sim, out.get("id")


def _ride_index_by_ipoc(rec) -> dict[int, int]:
    rows = np.flatnonzero(rec.phases == RIDE)
    return {int(rec.ipoc[r]): j for j, r in enumerate(rows)}


def _assert_safe(sim, plan):
    lim = plan.limits
    assert np.all(sim.axes >= lim.q_min + RANGE_MARGIN_DEG - 1e-9)
    assert np.all(sim.axes <= lim.q_max - RANGE_MARGIN_DEG + 1e-9)
    assert np.all(sim.max_step() <= lim.qd_max * plan.cycle + 1e-9), sim.max_step()


@pytest.mark.parametrize("cycle", [0.012, 0.004])
@pytest.mark.parametrize("name", CAUSAL)
def test_simulator_axes_equal_the_offline_export(name, cycle):
    spec, plant, track = get_mca(name), default_plant_profile(), get_track("s-curve")
    params = spec.preset("default")
    plan = make_plan(spec, params, TrackInput(scale(track, K)), plant, cycle, max_cycles=RIDE_CYCLES)
    rec, sim, _ = _ride(plan)
    off = offline_axes(spec, params, track, K, plant, cycle)
    j_of = _ride_index_by_ipoc(rec)
    assert len(j_of) == RIDE_CYCLES
    cycle_ms = round(cycle * 1000)
    compared = [(c, j_of[c * cycle_ms]) for c in range(sim.cycles)
                if sim.answered[c] and c * cycle_ms in j_of]
    assert len(compared) >= 0.9 * RIDE_CYCLES  # the rest missed on a loaded box: held, never jumped
    cs, js = map(np.array, zip(*compared, strict=True))
    assert np.abs(sim.axes[cs] - off[js]).max() <= 1e-9
    assert np.abs(rec.axes[rec.phases == RIDE] - off[:RIDE_CYCLES]).max() <= 1e-9
    assert np.abs(sim.axes[-1] - np.array(sim.start_axes)).max() <= 1e-9  # ramped back to RSI start
    assert rec.counts["unparsable"] == 0 and not any(e["kind"] == "clamp" for e in rec.events)
    _assert_safe(sim, plan)


def test_a_non_causal_mca_plays_its_precomputed_ride():
    spec, plant, track = get_mca("ZyRo"), default_plant_profile(), get_track("s-curve")
    assert not spec.causal
    with pytest.raises(FieldError) as err:
        make_plan(spec, spec.preset("default"), TrackInput(scale(track, K)), plant, 0.012)
    assert err.value.field == "mca"
    plan = make_playback(spec, spec.preset("default"), track, K, plant, 0.012, max_cycles=RIDE_CYCLES)
    rec, sim, _ = _ride(plan)
    off = offline_axes(spec, spec.preset("default"), track, K, plant, 0.012)
    assert np.abs(rec.axes[rec.phases == RIDE] - off[:RIDE_CYCLES]).max() == 0.0
    _assert_safe(sim, plan)


def test_stopped_vehicle_stream_washes_out_to_the_start_pose():
    spec, plant, track = get_mca("CLRN"), default_plant_profile(), get_track("s-curve")
    target = scale(track, 1.0)
    vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    vehicle.bind(("127.0.0.1", 0))
    source = StreamInput(vehicle, target.Ts, 1.0, capacity=20_000, lag=0.03)
    plan = make_plan(spec, spec.preset("default"), source, plant, 0.012)
    start = int(np.argmax(np.abs(target.f_y) > 1.0))  # stream from where the vehicle turns

    def drive(server):
        def send():
            deadline = time.time() + 30
            while plan.phase != RIDE and time.time() < deadline:
                time.sleep(0.01)
            tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            t0 = time.perf_counter()
            for i, k in enumerate(range(start, start + int(1.5 / target.Ts))):  # 1.5 s, then silence
                packet = vehicle_packet(i, i * target.Ts, track.f_y[k], track.omega_x[k])
                tx.sendto(packet, vehicle.getsockname())
                time.sleep(max(0.0, t0 + (i + 1) * target.Ts - time.perf_counter()))
            tx.close()
        threading.Thread(target=send, daemon=True).start()

    rec, sim, _ = _ride(plan, during=drive)
    washouts = [e for e in rec.events if e["kind"] == "washout"]
    assert washouts and washouts[0]["reason"] == "input stopped"
    moved = np.abs(rec.axes[rec.phases == RIDE] - plan.q_start).max()
    assert moved > 0.05  # the ride was away from its start pose when the input stopped
    end_of_washout = np.flatnonzero(rec.phases == WASHOUT)[-1]
    assert np.abs(rec.axes[end_of_washout] - plan.q_start).max() <= 1e-9  # washed out to the start pose
    last_ride = np.flatnonzero(rec.phases == RIDE)[-1]
    first_washout = np.flatnonzero(rec.phases == WASHOUT)[0]
    v_ride = rec.axes[last_ride] - rec.axes[last_ride - 1]
    v_washout = rec.axes[first_washout] - rec.axes[last_ride]
    # it goes on at the speed it had (no freeze, no jerk): the step changes by one cycle's acceleration
    assert np.all(np.abs(v_washout - v_ride) <= plan.limits.qdd_max * plan.cycle**2 + 1e-9)
    assert np.abs(sim.axes[-1] - np.array(sim.start_axes)).max() <= 1e-9
    _assert_safe(sim, plan)


def _plan(cycle=0.012, max_cycles=None):
    spec = get_mca("CLRN")
    return make_plan(spec, spec.preset("default"), TrackInput(scale(get_track("s-curve"), K)),
                     default_plant_profile(), cycle, max_cycles=max_cycles)


def test_unparsable_and_non_advancing_datagrams_are_skipped():
    plan = _plan(max_cycles=5)
    server = RideServer(plan, {"mca": "CLRN", "source": "t", "input": "t"}, port=0, silence_timeout=0.5)
    out = {}
    th = threading.Thread(target=lambda: out.setdefault("rec", server.run()))
    th.start()
    q = (0.0, -21.37, -24.26, 0.0, 45.63, 0.0)
    c = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    c.settimeout(5.0)
    answers = []

    def exchange(data: bytes, expect_answer: bool):
        c.sendto(data, server.address)
        if expect_answer:
            answers.append(parse_sen(c.recv(4096)))
        else:
            c.settimeout(0.1)
            with pytest.raises(TimeoutError):
                c.recv(4096)
            c.settimeout(5.0)

    exchange(b"not xml at all", False)
    exchange(format_rob(q, q, 0, 12).replace(b"<IPOC>12</IPOC>", b""), False)  # missing IPOC
    exchange(format_rob(q, q, 0, 12), True)
    exchange(format_rob(q, q, 0, 12), False)   # the same IPOC again
    exchange(format_rob(q, q, 0, 0), False)    # going backwards
    exchange(b"<Rob TYPE='KUKA'><AIPos A1='x'/></Rob>", False)
    exchange(format_rob(q, q, 1, 36), True)    # one cycle (24) lost: counted, no jump
    c.close()
    th.join(5)
    rec = out["rec"]
    assert [ipoc for _, ipoc in answers] == [12, 36]
    assert rec.counts["unparsable"] == 3 and rec.counts["ipoc_not_advancing"] == 2
    assert rec.counts["missed_cycles"] == 1 and rec.counts["controller_delay"] == 1
    assert rec.status == "controller silent"
    step = np.abs(np.array(answers[1][0]) - np.array(answers[0][0]))
    assert np.all(step <= plan.limits.qd_max * plan.cycle)


def test_simulator_counts_wrong_ipoc_answers_and_stops():
    sensor = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sensor.bind(("127.0.0.1", 0))
    sensor.settimeout(5.0)

    def wrong_answers():
        try:
            while True:
                data, addr = sensor.recvfrom(4096)
                sensor.sendto(format_sen((5.0, 0, 0, 0, 0, 0), 999_999), addr)  # never this cycle's IPOC
        except (TimeoutError, OSError):
            pass

    th = threading.Thread(target=wrong_answers, daemon=True)
    th.start()
    sim = run_robot_sim(*sensor.getsockname(), cycle=0.004, max_late=5, first_answer_timeout=0.2)
    sensor.close()
    assert sim.answered.sum() == 0 and sim.wrong_ipoc >= 5
    assert sim.stop_reason == "no answer"
    assert np.all(sim.axes == np.array(sim.start_axes))  # a wrong answer never moves the robot


def test_ctrl_c_mid_ride_ramps_out_and_the_ride_is_stored(tmp_path):
    from studies import rides
    from studies.store import Store

    db = f"sqlite:///{tmp_path / 'rides.db'}"
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "service.cli", "ride", "--mca", "clrn", "--scale", "0.5",
                             "--port", str(port), "--db", db, "--json"], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(0.5)
        out = {}
        th = threading.Thread(target=lambda: out.setdefault("sim", run_robot_sim(
            "127.0.0.1", port, cycle=0.012, max_late=10, first_answer_timeout=60.0)))
        th.start()
        deadline = time.time() + 60
        while time.time() < deadline:  # Ctrl-C once the ride is on its way (ramp-in ~1 s)
            store = Store(db)
            listed = rides.list_rides(store)
            progress = rides.get_ride(store, listed[0]["id"])["progress"] if listed else None
            store.close()
            if progress and progress["phase"] == "ride" and progress["cycle"] > 200:
                break
            time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        th.join(60)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        stop_process(proc)
    assert proc.returncode == 0, stderr
    sim = out["sim"]
    assert np.abs(sim.axes[-1] - np.array(sim.start_axes)).max() <= 1e-9
    assert np.all(sim.max_step() <= _plan().limits.qd_max * 0.012 + 1e-9)
    store = Store(db)
    (row,) = rides.list_rides(store)
    ride = rides.get_ride(store, row["id"], arrays=True)
    assert ride["status"] == "stopped"
    washout = next(e for e in ride["summary"]["events"] if e["kind"] == "washout")
    assert washout["reason"] == "Ctrl-C" and washout["phase"] == "ride"
    phases = ride["arrays"]["phases"]
    assert PHASES[phases[-1]] == "done" and (phases == RIDE).sum() < 3719  # cut short, then ramped out
    assert ride["arrays"]["axes"].shape == (phases.size, 6)


def test_cli_says_a_non_causal_mca_plays_its_precomputed_ride(capsys):
    from service.cli import main

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    code = main(["ride", "--mca", "zyro", "--no-store", "--wait", "0.3", "--port", str(port), "--json"])
    err = capsys.readouterr().err
    assert code == 1  # no controller answered within --wait
    assert "ZyRo is not causal" in err and "precomputed ride" in err
    assert main(["ride", "--mca", "zyro", "--no-store", "--input", "udp:50999"]) == 2
    assert "--input: ZyRo is not causal" in capsys.readouterr().err


def test_rides_list_show_export(tmp_path, capsys):
    from service.cli import main
    from studies.store import Store

    db = f"sqlite:///{tmp_path / 'rides.db'}"
    store = Store(db)
    setup = {"mca": "CLRN", "source": "preset default", "input": "s-curve"}
    rec, _, ride_id = _ride(_plan(max_cycles=30), setup, store=store)
    store.close()
    assert main(["rides", "list", "--db", db]) == 0
    assert ride_id[:8] in capsys.readouterr().out
    assert main(["rides", "show", ride_id[:8], "--db", db]) == 0
    assert f"{rec.axes.shape[0]} cycles at 12 ms" in capsys.readouterr().out
    out = tmp_path / "ride.csv"
    assert main(["rides", "export", ride_id[:8], "--db", db, "--out", str(out)]) == 0
    rows = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert rows.size == rec.axes.shape[0]
    np.testing.assert_allclose(np.column_stack([rows[f"A{i}"] for i in range(1, 7)]), rec.axes, atol=1e-10)
    assert main(["rides", "show", "ffff", "--db", db]) == 2
