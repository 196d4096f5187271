#!/usr/bin/env python3
"""coni onboard against coni vehicle-sim: two processes on real loopback sockets (and a serial
link through pseudo-terminals), each case a claim about the runtime as docs/onboard-runtime.md
and docs/vehicle.md state it, checked on what the vehicle simulator saw (its JSON report: the
world's side of the link) and what coni onboard reported.

  hold       20 s holding a point over a circling target: e_true close to coni fly's
  landing    the shipped landing onto the circling target: touchdown close to coni fly's
  kill       kill -9 of coni onboard while tracking: the vehicle simulator's failsafe within
             COM_OF_LOSS_T (1 s) plus one control period of the last setpoint
  stale-odometry, stale-imu
             the localisation's ODOMETRY or the target's IMU stops: the documented abort within
             its threshold, the stream stops with it, no command is sent, PX4's failsafe acts
  hostile    garbage, bad checksums, wrong system ids, stamps from the past and a flood on the
             link: counted and dropped, no missed deadline, the flight completes
  no-arm     without --arm: no COMMAND_LONG ever reaches the autopilot; a pilot engages
  serial     the hold over a serial link (two pseudo-terminals bridged by this script)

Usage: onboard_link_test.py CONI WORK_DIR [CASE ...]"""
import json
import os
import pty
import select
import signal
import socket
import subprocess
import sys
import threading
import time
import tty

coni, work = sys.argv[1], sys.argv[2]
wanted = sys.argv[3:]
source = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
os.makedirs(work, exist_ok=True)
failures = []
PERIOD_S = 0.01  # coni onboard's control period (runtime.control_period_s)
# Real-time scheduling off: on a shared CI machine a missed deadline is then the scheduler's as
# much as the code's (deadlines_met allows one period in a thousand for it).
ONBOARD = ["--set", "runtime.realtime=false"]
MOTION = ["--profile", "paper", "--motion", "circle", "--v", "1", "--omega", "0.5"]


def check(case, fact, ok, detail=""):
    print(f"{'ok  ' if ok else 'FAIL'} {case}: {fact}{': ' + detail if detail else ''}")
    if not ok:
        failures.append(f"{case}: {fact}")


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_pair(name, sim_args, onboard_args, kill_onboard_after_s=None, sim_link=None, onboard_link=None, sim_duration_s=60):
    """Starts coni vehicle-sim, then coni onboard; waits for onboard (or kills it with SIGKILL
    after kill_onboard_after_s), then stops the vehicle simulator with SIGTERM once it has run
    2 s more (for its failsafe to show). Returns (onboard exit code, onboard JSON, sim JSON)."""
    port = free_udp_port()
    sim_link = sim_link or f"udpin://127.0.0.1:{port}"
    onboard_link = onboard_link or f"udpout://127.0.0.1:{port}"
    sim_json, onboard_json = os.path.join(work, f"{name}-sim.json"), os.path.join(work, f"{name}-onboard.json")
    with open(sim_json, "w") as sim_out, open(os.path.join(work, f"{name}-sim.err"), "w") as sim_err:
        sim = subprocess.Popen([coni, "vehicle-sim", "--link", sim_link, "--duration", str(sim_duration_s), "--json",
                                "-o", os.path.join(work, f"{name}-truth.csv")] + sim_args, stdout=sim_out, stderr=sim_err)
        time.sleep(0.3)  # its socket open before coni onboard sends
        with open(onboard_json, "w") as ob_out, open(os.path.join(work, f"{name}-onboard.err"), "w") as ob_err:
            onboard = subprocess.Popen([coni, "onboard", "--link", onboard_link, "--json", "-o", os.path.join(work, f"{name}-log.csv")] +
                                       ONBOARD + onboard_args, stdout=ob_out, stderr=ob_err)
            try:
                if kill_onboard_after_s is not None:
                    time.sleep(kill_onboard_after_s)
                    onboard.send_signal(signal.SIGKILL)
                code = onboard.wait(timeout=120)
            except subprocess.TimeoutExpired:
                onboard.kill()
                code = onboard.wait()
        time.sleep(2.0)
        sim.send_signal(signal.SIGTERM)
        try:
            sim.wait(timeout=30)
        except subprocess.TimeoutExpired:
            sim.kill()
            sim.wait()
    def load(path):
        try:
            with open(path) as f:
                return json.load(f)
        except (OSError, ValueError):
            return None
    return code, load(onboard_json), load(sim_json)


def fly(args):
    out = subprocess.run([coni, "fly", "--json"] + MOTION + args, capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def link_delay_s(onboard, sim):
    """What the link adds to the loop that coni fly does not have: the transport, half the
    TIMESYNC round trip the vehicle simulator measured, and coni onboard's wait from an input's
    arrival to the setpoint it sends (coni fly steps on what has arrived at the tick)."""
    return sim["timesync"]["rtt_median_s"] / 2 + onboard["latency_us"]["median"] * 1e-6


def deadlines_met(case, ob):
    """No missed deadline when SCHED_FIFO was granted (what a flight runs with); without it the
    loop is preempted by whatever else the machine runs, and one period in a thousand may go."""
    granted = ob["realtime"]["scheduling"]
    allowed = 0 if granted else ob["steps"] // 1000
    check(case, "no missed deadline" + ("" if granted else " (SCHED_FIFO not granted: at most one in 1000)"),
          ob["overruns"] <= allowed, f"{ob['overruns']} overruns in {ob['steps']} periods")


def commands_after(sim, t_monotonic_s):
    return [c for c in sim["commands"] if c["t_monotonic_s"] > t_monotonic_s]


def text_arrival(sim, prefix):
    for t in sim["texts_received"]:
        if t["text"].startswith(prefix):
            return t["t_monotonic_s"]
    return None


def case_hold():
    code, ob, sim = run_pair("hold", MOTION + ["--start", "-1,0,2", "--point", "-1,0,2"], ["--point", "-1,0,2", "--arm", "--duration", "20"])
    check("hold", "coni onboard completed (exit 0)", code == 0 and ob and ob["outcome"]["status"] == "completed", f"exit {code}")
    if not (ob and sim):
        return
    reference = fly(["--point", "-1,0,2", "--duration", "20"])
    e_fly, e_link = reference["mean_true_error_m"], sim["e_true"]["mean_m"]
    delay = link_delay_s(ob, sim)
    # Two independent noise draws: seeds 1-5 of this flight give e_true 0.0090-0.0108 m, within
    # 10 % of their mean, so two differ by up to 20 %: 30 % of coni fly's; and a command late by
    # the link's delay while the frame carries the quadrotor at v = 1 m/s falls behind by v delay.
    tolerance = 0.3 * e_fly + 1.0 * delay
    check("hold", "20 s tracked", sim["e_true"]["steps"] >= 1990, f"{sim['e_true']['steps']} steps")
    check("hold", "e_true through the link close to coni fly's", abs(e_link - e_fly) <= tolerance,
          f"{e_link:.4f} m against {e_fly:.4f} m, tolerance {tolerance:.4f} m (link delay {delay * 1e3:.2f} ms)")
    deadlines_met("hold", ob)
    check("hold", "setpoints at the control rate", abs(sim["setpoints"]["rate_hz"] - 100.0) < 2.0, f"{sim['setpoints']['rate_hz']:.2f} Hz")
    check("hold", "landed on the pad after the hold", sim["touchdown"] is not None and sim["touchdown"]["on_pad"] and sim["touchdown"]["soft"])
    print(f"     hold: e_true {e_link:.4f} m (coni fly {e_fly:.4f} m), latency median {ob['latency_us']['median']:.0f} us "
          f"p99 {ob['latency_us']['p99']:.0f} us, TIMESYNC RTT median {sim['timesync']['rtt_median_s'] * 1e6:.0f} us")


def case_landing():
    reference = os.path.join(work, "landing.csv")
    subprocess.run([coni, "author", os.path.join(source, "trajectories", "landing.yaml"), "-o", reference], check=True, capture_output=True)
    code, ob, sim = run_pair("landing", MOTION + ["--start", "-4,0,2", "--ref", reference], ["--ref", reference, "--arm"])
    check("landing", "coni onboard completed (exit 0)", code == 0 and ob and ob["outcome"]["status"] == "completed", f"exit {code}")
    if not (ob and sim) or sim["touchdown"] is None:
        check("landing", "touched down", False)
        return
    flown = fly(["--ref", reference])["touchdown"]
    td = sim["touchdown"]
    delay = link_delay_s(ob, sim)
    check("landing", "on the pad, soft", td["on_pad"] and td["soft"], json.dumps(td))
    # The reference's time at touchdown: the same descent, the controller a link delay later, and
    # the touchdown seen by the simulator's 1 ms contact check; 0.1 s is ten control periods.
    check("landing", "touchdown at coni fly's time in the reference", abs(td["track_t_s"] - flown["time_s"]) <= 0.1 + delay,
          f"{td['track_t_s']:.3f} s against {flown['time_s']:.3f} s")
    # Speed and place: coni fly's touchdown varies by about 0.03 m/s and 1 cm over seeds; the
    # descent's speed at the deck is the reference's (about 0.1 m/s).
    check("landing", "touchdown speed close to coni fly's", abs(td["relative_speed_mps"] - flown["relative_speed_mps"]) <= 0.1,
          f"{td['relative_speed_mps']:.3f} m/s against {flown['relative_speed_mps']:.3f} m/s")
    check("landing", "touchdown place close to coni fly's", abs(td["position_error_m"] - flown["position_error_m"]) <= 0.05,
          f"{td['position_error_m']:.3f} m against {flown['position_error_m']:.3f} m")
    check("landing", "disarmed after the land detector agreed", ob["commands_sent"] >= 3 and not sim["final"]["armed"])


def case_kill():
    code, ob, sim = run_pair("kill", MOTION + ["--start", "-1,0,2"], ["--point", "-1,0,2", "--arm", "--duration", "20"],
                             kill_onboard_after_s=8.0)
    check("kill", "coni onboard was killed (SIGKILL)", code == -signal.SIGKILL, f"exit {code}")
    if not sim:
        return
    after = sim["failsafe_after_setpoint_s"]
    # PX4's rule: COM_OF_LOSS_T (1 s) without a setpoint; the simulator checks each 1 ms step,
    # and may run behind the clock by its report's max_behind_s on a loaded machine.
    bound = 1.0 + PERIOD_S + sim["clock"]["max_behind_s"]
    check("kill", "the failsafe engaged within 1 s plus one period of the last setpoint",
          after is not None and 1.0 <= after <= bound, f"{after} s (bound {bound:.4f} s)")


def case_stale(kind):
    option, reason, threshold_s = {"odometry": ("--stop-odometry-at", "stale-relative-state", 0.25),
                                   "imu": ("--stop-target-imu-at", "stale-target-imu", 0.1)}[kind]
    case = f"stale-{kind}"
    code, ob, sim = run_pair(case, MOTION + ["--start", "-1,0,2", option, "8"], ["--point", "-1,0,2", "--arm", "--duration", "20"])
    check(case, f"coni onboard aborted with {reason} (exit 1)", code == 1 and ob and ob["outcome"]["abort_reason"] == reason,
          f"exit {code}, {ob and ob['outcome']['abort_reason']}")
    if not (ob and sim):
        return
    stopped = sim["clock"]["start_monotonic_s"] + 8.0
    abort_seen = text_arrival(sim, "coni: abort")
    # The newest input then described a time up to its latency before the stop (paper profile:
    # the localisation 100 Hz, its latency within 20 ms; the IMU 200 Hz), and the abort is
    # decided at the next control tick.
    detected = abort_seen - stopped if abort_seen else None
    check(case, f"the abort within its threshold ({threshold_s} s) plus one period",
          detected is not None and detected <= threshold_s + PERIOD_S + 0.02, f"{detected} s after the stream stopped")
    last_setpoint = sim["setpoints"]["last_monotonic_s"]
    check(case, "the setpoint stream stopped with the abort", abort_seen is not None and last_setpoint <= abort_seen + PERIOD_S,
          f"last setpoint {last_setpoint - abort_seen if abort_seen else None} s after the abort's text")
    check(case, "no command after the abort", not commands_after(sim, abort_seen or 0.0))
    check(case, "PX4's failsafe took over", sim["failsafe_after_setpoint_s"] is not None)


def case_hostile():
    injections = ["--inject", "garbage:200", "--inject", "bad-checksum:100", "--inject", "wrong-system:100",
                  "--inject", "stale-stamp:50", "--inject", "flood:2000"]
    code, ob, sim = run_pair("hostile", MOTION + ["--start", "-1,0,2", "--point", "-1,0,2"] + injections,
                             ["--point", "-1,0,2", "--arm", "--duration", "8"])
    check("hostile", "coni onboard completed (exit 0)", code == 0 and ob and ob["outcome"]["status"] == "completed", f"exit {code}")
    if not (ob and sim):
        return
    parser = ob["links"][0]["parser"]
    check("hostile", "garbage counted and dropped", parser["garbage_bytes"] > 0, f"{parser['garbage_bytes']} bytes")
    check("hostile", "bad checksums counted and dropped", parser["bad_checksum"] > 0, f"{parser['bad_checksum']}")
    check("hostile", "wrong system ids refused", ob["refused"]["wrong-system"] > 0, f"{ob['refused']['wrong-system']}")
    stale = ob["refused"]["stamp-too-old"] + ob["refused"]["stamp-not-increasing"] + ob["refused"]["stamp-jump"]
    check("hostile", "stamps from the past refused", stale > 0, f"{stale}")
    deadlines_met("hostile", ob)
    check("hostile", "no non-finite setpoint reached the autopilot", sim["received"]["setpoints_non_finite"] == 0 and sim["received"]["setpoints"] > 0,
          f"{sim['received']['setpoints_non_finite']} of {sim['received']['setpoints']}")
    check("hostile", "the injections went out", all(v > 0 for v in sim["injected"].values()), json.dumps(sim["injected"]))
    check("hostile", "tracked (e_true within 0.05 m)", sim["e_true"]["mean_m"] is not None and sim["e_true"]["mean_m"] < 0.05,
          f"{sim['e_true']['mean_m']}")


def case_no_arm():
    code, ob, sim = run_pair("no-arm", MOTION + ["--start", "-1,0,2", "--pilot-offboard-at", "4"], ["--point", "-1,0,2", "--duration", "5"])
    check("no-arm", "coni onboard completed with the pilot engaging (exit 0)", code == 0 and ob and ob["outcome"]["status"] == "completed", f"exit {code}")
    if not (ob and sim):
        return
    check("no-arm", "no COMMAND_LONG reached the autopilot", sim["commands"] == [] and ob["commands_sent"] == 0,
          f"{len(sim['commands'])} received, {ob['commands_sent']} sent")
    check("no-arm", "still armed at the end (only the pilot disarms)", sim["final"]["armed"])


def bridge(a, b, stop):
    """Copies bytes both ways between two pseudo-terminal masters: a null-modem cable. The
    masters are non-blocking: once a process has exited, nothing reads its side, and bytes for
    it are dropped as a cable with nobody at its end would."""
    for fd in (a, b):
        os.set_blocking(fd, False)
    while not stop.is_set():
        ready, _, _ = select.select([a, b], [], [], 0.05)
        for fd in ready:
            try:
                data = os.read(fd, 65536)
                os.write(b if fd == a else a, data)
            except BlockingIOError:
                pass
            except OSError:
                return


def case_serial():
    ends = []
    for _ in range(2):
        master, slave = pty.openpty()
        tty.setraw(slave)
        ends.append((master, slave, os.ttyname(slave)))
    stop = threading.Event()
    thread = threading.Thread(target=bridge, args=(ends[0][0], ends[1][0], stop), daemon=True)
    thread.start()
    try:
        code, ob, sim = run_pair("serial", MOTION + ["--start", "-1,0,2", "--point", "-1,0,2"],
                                 ["--point", "-1,0,2", "--arm", "--duration", "5"],
                                 sim_link=f"serial://{ends[0][2]}:921600", onboard_link=f"serial://{ends[1][2]}:921600")
    finally:
        stop.set()
        thread.join()
        for master, slave, _ in ends:
            os.close(master)
            os.close(slave)
    check("serial", "coni onboard completed over the serial link (exit 0)", code == 0 and ob and ob["outcome"]["status"] == "completed", f"exit {code}")
    if ob and sim:
        check("serial", "tracked (e_true within 0.05 m)", sim["e_true"]["mean_m"] is not None and sim["e_true"]["mean_m"] < 0.05,
              f"{sim['e_true']['mean_m']}")
        check("serial", "no bad checksum on the line", ob["links"][0]["parser"]["bad_checksum"] == 0)


cases = {"hold": case_hold, "landing": case_landing, "kill": case_kill, "stale-odometry": lambda: case_stale("odometry"),
         "stale-imu": lambda: case_stale("imu"), "hostile": case_hostile, "no-arm": case_no_arm, "serial": case_serial}
selected = wanted or list(cases)
# Two pairs at a time: each takes a few percent of a core, and the checks are on deadlines.
threads = []
for name in selected:
    thread = threading.Thread(target=cases[name])
    thread.start()
    threads.append(thread)
    if len([t for t in threads if t.is_alive()]) >= 2:
        while len([t for t in threads if t.is_alive()]) >= 2:
            time.sleep(0.2)
for thread in threads:
    thread.join()
if failures:
    print(f"onboard_link_test: {len(failures)} failed:\n  " + "\n  ".join(failures))
    sys.exit(1)
print(f"onboard_link_test: all {len(selected)} cases passed")
