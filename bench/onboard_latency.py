#!/usr/bin/env python3
"""The onboard loop's real-time figures over a 60 s hold (docs/performance.md): coni onboard
against coni vehicle-sim on loopback, the realistic profile over a circling target, and what
coni onboard reports of its periods: the input-to-setpoint latency (median, p99, max), deadline
misses (overruns), the CPU time of each period and of its controller step.

Usage: bench/onboard_latency.py CONI [SECONDS] [--realtime]
(--realtime asks for SCHED_FIFO and locked memory, as a flight would; it needs the rights.)"""
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

coni = sys.argv[1]
seconds = float(next((a for a in sys.argv[2:] if not a.startswith("--")), 60))
realtime = "--realtime" in sys.argv
with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
motion = ["--profile", "realistic", "--motion", "circle", "--v", "1", "--omega", "0.5"]
with tempfile.TemporaryDirectory() as work:
    sim = subprocess.Popen([coni, "vehicle-sim", "--link", f"udpin://127.0.0.1:{port}", "--start", "-1,0,2", "--duration",
                            str(seconds + 60), "--json"] + motion, stdout=open(os.path.join(work, "sim.json"), "w"))
    time.sleep(0.3)
    onboard = subprocess.run([coni, "onboard", "--point", "-1,0,2", "--vehicle", "realistic", "--link", f"udpout://127.0.0.1:{port}",
                              "--arm", "--duration", str(seconds), "--json", "--set", f"runtime.realtime={'true' if realtime else 'false'}"],
                             capture_output=True, text=True)
    sim.send_signal(signal.SIGTERM)
    sim.wait()
    report = json.loads(onboard.stdout)
steps = report["steps"]
print(f"coni onboard, {seconds:.0f} s hold (realistic profile, circling target), {report['outcome']}, {steps} control periods")
for key, name in [("latency_us", "input-to-setpoint latency"), ("cpu_per_period_us", "CPU per period"), ("step_time_us", "controller step")]:
    d = report[key]
    print(f"  {name:26s} median {d['median']:8.0f} us   p99 {d['p99']:8.0f} us   max {d['max']:8.0f} us")
print(f"  deadline misses            {report['overruns']} of {steps}")
rt = report["realtime"]
print(f"  SCHED_FIFO {'granted' if rt['scheduling'] else 'not granted (' + rt['scheduling_note'] + ')'}, "
      f"memory {'locked' if rt['memory_locked'] else 'not locked (' + rt['memory_lock_note'] + ')'}")
