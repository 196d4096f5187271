#!/usr/bin/python3
"""bench/compare.py against two stand-in benchmark programs whose numbers are known: the least,
the median and the three ratios computed by hand, the order swapped every round, CPU times
converted to us, a part's median counter compared as a row of its own, a benchmark one side lacks reported with null ratios, and bad input refused
(exit 2, one line) or a failing run reported (exit 1)."""
import json
import os
import subprocess
import sys
import tempfile

COMPARE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "compare.py")

# A stand-in for coni_bench: its Nth run prints the Nth of its values (Google Benchmark's JSON)
# and appends its side's name to a shared log, so that the order of the runs can be checked.
STAND_IN = r'''#!/usr/bin/python3
import json, os, sys
here = os.path.dirname(os.path.abspath(__file__))
side = os.path.basename(__file__)
counter = os.path.join(here, side + ".count")
n = int(open(counter).read()) if os.path.exists(counter) else 0
open(counter, "w").write(str(n + 1))
open(os.path.join(here, "order.log"), "a").write(side + "\n")
if "--benchmark_format=json" not in sys.argv or not any(a.startswith("--benchmark_filter=") for a in sys.argv):
    sys.exit(3)
values = json.load(open(os.path.join(here, side + ".json")))
if values.get("fail"):
    sys.stderr.write("stand-in failed\n")
    sys.exit(1)
rows = [{"name": "Flight/x/manual_time", "run_type": "iteration", "median_us": values["flight"][n],
         "input_median_us": values["flight"][n] / 10, "goal_median_us": 15, "p99_us": 1e9, "cpu_time": 1.0, "time_unit": "ms"},
        {"name": "Flight/x/manual_time_mean", "run_type": "aggregate", "median_us": 1e9},
        {"name": "Plain/y", "run_type": "iteration", "cpu_time": values["plain_ms"][n], "time_unit": "ms"}]
if "only" in values:
    rows.append({"name": "Only/base", "run_type": "iteration", "cpu_time": values["only"][n], "time_unit": "ns"})
print(json.dumps({"context": {}, "benchmarks": rows}))
'''


def make(folder, side, values):
    path = os.path.join(folder, side)
    with open(path, "w") as f:
        f.write(STAND_IN)
    os.chmod(path, 0o755)
    with open(path + ".json", "w") as f:
        json.dump(values, f)
    return path


def compare(*args):
    return subprocess.run([sys.executable, COMPARE, *args], capture_output=True, text=True)


def check(condition, what):
    if not condition:
        sys.exit("compare_test: " + what)


def close(a, b):
    return abs(a - b) <= 1e-12 * max(1.0, abs(b))


with tempfile.TemporaryDirectory(prefix="coni-compare-") as folder:
    base = make(folder, "base", {"flight": [130, 100, 110, 120], "plain_ms": [2, 4, 3, 5], "only": [7, 7, 7, 7]})
    new = make(folder, "new", {"flight": [80, 50, 60, 70], "plain_ms": [1, 1, 2, 2]})
    run = compare("--base", base, "--new", new, "--rounds", "4", "--benchmark_filter", "Flight|Plain|Only")
    check(run.returncode == 0, "exit %d: %s" % (run.returncode, run.stderr))
    report = json.loads(run.stdout)
    check(report["rounds"] == 4 and report["benchmark_filter"] == "Flight|Plain|Only" and report["base"] == base,
          "the report echoes its inputs")
    with open(os.path.join(folder, "order.log")) as f:
        order = f.read().split()
    check(order == ["base", "new", "new", "base", "base", "new", "new", "base"], "the order swaps every round: %s" % order)
    rows = {row["name"]: row for row in report["benchmarks"]}
    check(sorted(rows) == ["Flight/x/manual_time", "Flight/x/manual_time:input_median_us", "Only/base", "Plain/y"],
          "a part's median is a row; a goal, other counters and aggregates are not: %s" % sorted(rows))
    part = rows["Flight/x/manual_time:input_median_us"]
    check(part["base"]["runs_us"] == [13, 10, 11, 12] and close(part["new_over_base_least"], 0.5), "a part's median compared")

    flight = rows["Flight/x/manual_time"]
    check(flight["base"]["runs_us"] == [130, 100, 110, 120], "a step-timed row reads median_us, not cpu_time")
    check(flight["base"]["least_us"] == 100 and flight["new"]["least_us"] == 50, "the least")
    check(close(flight["base"]["median_us"], 115) and close(flight["new"]["median_us"], 65), "the median")
    check(close(flight["new_over_base_least"], 0.5), "new over base by the least")
    check(close(flight["new_over_base_median"], 65 / 115), "new over base by the median")
    # The rounds' own ratios: 80/130, 50/100, 60/110, 70/120; their median is the mean of the middle two.
    middle = sorted([50 / 100, 80 / 130, 60 / 110, 70 / 120])[1:3]
    check(close(flight["new_over_base_paired_median"], sum(middle) / 2), "the median of the rounds' ratios")

    plain = rows["Plain/y"]
    check(plain["base"]["runs_us"] == [2000, 4000, 3000, 5000], "CPU time in ms converted to us")
    check(close(plain["new_over_base_least"], 1000 / 2000) and close(plain["new_over_base_median"], 1500 / 3500),
          "ratios of a CPU-timed row")

    only = rows["Only/base"]
    check(only["new"] is None and only["new_over_base_least"] is None and only["new_over_base_median"] is None
          and only["new_over_base_paired_median"] is None, "a row one side lacks has null ratios")
    check(close(only["base"]["least_us"], 7e-3), "CPU time in ns converted to us")

    # Bad input: one line naming the option and its value, exit 2.
    for args, named in ((["--base", os.path.join(folder, "missing"), "--new", new], "--base"),
                        (["--base", base, "--new", new, "--rounds", "0"], "--rounds 0")):
        run = compare(*args)
        lines = run.stderr.strip().splitlines()
        check(run.returncode == 2 and len(lines) == 1 and named in lines[0], "refused: %s -> %d %r" % (args, run.returncode, run.stderr))

    failing = make(folder, "failing", {"fail": True})
    os.remove(os.path.join(folder, "base.count"))  # the base's values from its first again
    run = compare("--base", base, "--new", failing, "--rounds", "1")
    check(run.returncode == 1 and "failing exited with 1" in run.stderr and run.stdout == "",
          "a failing run: exit 1, said, no report: %d %r" % (run.returncode, run.stderr))

print("compare_test: passed")
