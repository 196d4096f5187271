#!/usr/bin/python3
"""Two builds' benchmarks compared in one interleaved run (docs/performance.md, "Two trees
compared").

On a shared machine the wall clock of one benchmark moves by a factor of two with the load, so
two separate runs cannot compare versions; instruction counts can, but an instruction count is
not CPU time (a `rep movsq` counts once per word moved, a cache miss not at all). This runs the
coni_bench of one tree (--base) and of another (--new) in turn, --rounds times, the order
swapped every round so that a drift in the load falls on both alike, each run with the same
--benchmark_filter. Per benchmark it prints, as JSON: each program's runs (a step-timed
benchmark's median_us, otherwise its CPU time, in us; a counter NAME_median_us, a part's median,
as the row "benchmark:NAME_median_us"), their least and their median, and the
new over the base by the least (the runs the machine disturbed least), by the median, and as
the median of the rounds' own ratios. A benchmark that one program lacks has null ratios.

Exit 0; 1 when a run fails; 2 for a usage error.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

TO_US = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}


def usage_error(message):
    sys.stderr.write("compare.py: %s\n" % message)
    sys.exit(2)


def run_once(program, benchmark_filter):
    """{benchmark name: us} of one run of PROGRAM."""
    command = [program, "--benchmark_filter=" + benchmark_filter, "--benchmark_format=json"]
    run = subprocess.run(command, capture_output=True, text=True)
    if run.returncode != 0:
        sys.stderr.write(run.stderr)
        sys.stderr.write("compare.py: %s exited with %d\n" % (program, run.returncode))
        sys.exit(1)
    try:
        report = json.loads(run.stdout)
    except json.JSONDecodeError as error:
        sys.stderr.write("compare.py: %s printed no benchmark JSON (%s)\n" % (program, error))
        sys.exit(1)
    values = {}
    for row in report.get("benchmarks", []):
        if row.get("run_type", "iteration") != "iteration":
            continue
        name = row["name"]
        if "median_us" in row:  # bench/step_timer.hpp: the iterations' median CPU time
            values[name] = float(row["median_us"])
        else:
            values[name] = float(row["cpu_time"]) * TO_US[row.get("time_unit", "ns")]
        for counter, value in row.items():  # a part's median, e.g. the period's input_median_us
            if counter.endswith("_median_us") and not counter.startswith("goal_"):
                values[name + ":" + counter] = float(value)
    return values


def summary(runs):
    if not runs:
        return None
    return {"runs_us": runs, "least_us": min(runs), "median_us": statistics.median(runs)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", required=True, help="the coni_bench of the tree to compare against")
    parser.add_argument("--new", required=True, help="the coni_bench of the tree compared")
    parser.add_argument("--benchmark_filter", default="Flight/fixed_point_20s/default|Onboard/default_period|Machine/fixed_work",
                        help="coni_bench's filter, the same for both (default: %(default)s)")
    parser.add_argument("--rounds", type=int, default=16, help="runs of each program (default: %(default)s)")
    args = parser.parse_args()
    for option, program in (("--base", args.base), ("--new", args.new)):
        if not (os.path.isfile(program) and os.access(program, os.X_OK)):
            usage_error("%s %s: not an executable file" % (option, program))
    if args.rounds < 1:
        usage_error("--rounds %d: must be at least 1" % args.rounds)

    runs = {"base": {}, "new": {}}
    paired = {}
    for round_index in range(args.rounds):
        order = ("base", "new") if round_index % 2 == 0 else ("new", "base")
        this_round = {}
        for side in order:
            this_round[side] = run_once(args.base if side == "base" else args.new, args.benchmark_filter)
            for name, value in this_round[side].items():
                runs[side].setdefault(name, []).append(value)
        for name in set(this_round["base"]) & set(this_round["new"]):
            paired.setdefault(name, []).append(this_round["new"][name] / this_round["base"][name])

    benchmarks = []
    for name in sorted(set(runs["base"]) | set(runs["new"])):
        base, new = summary(runs["base"].get(name, [])), summary(runs["new"].get(name, []))
        both = base is not None and new is not None
        benchmarks.append({
            "name": name,
            "base": base,
            "new": new,
            "new_over_base_least": new["least_us"] / base["least_us"] if both else None,
            "new_over_base_median": new["median_us"] / base["median_us"] if both else None,
            "new_over_base_paired_median": statistics.median(paired[name]) if name in paired else None,
        })
    json.dump({"base": args.base, "new": args.new, "benchmark_filter": args.benchmark_filter,
               "rounds": args.rounds, "benchmarks": benchmarks}, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
