#!/usr/bin/python3
"""The instruction-count gate (docs/performance.md, "Instruction counts").

Runs coni_instructions under callgrind (collection only inside the workloads' calls), reads
callgrind's per-workload dumps and prints, as JSON, each workload's instructions per call and
its count of calls, with the build they hold for. With --check CEILINGS it also holds every
count to its ceiling: more than 3 % above fails (a regression), and so does more than 10 %
below (an improvement not yet written into the file, which would otherwise let the next
regression through unseen); the verdicts go to stderr. Exit 0 when within, 1 when not, 2 for a usage error, 77 (skip)
when the ceilings do not apply to this build (another compiler, build type, flags or kernel
variant). Instruction counts do not move with the machine's load: wall-clock numbers do.
"""
import argparse
import glob
import json
import os
import re
import subprocess
import sys
import tempfile
import time

ABOVE = 0.03  # a count more than 3 % over its ceiling fails
BELOW = 0.10  # and one more than 10 % under it: update the file


def measure(program, valgrind, isa, only, everything):
    with tempfile.TemporaryDirectory(prefix="coni-instructions-") as folder:
        out = os.path.join(folder, "callgrind.out")
        command = [valgrind, "--tool=callgrind", "--collect-atstart=no", "--callgrind-out-file=" + out, program, "--isa=" + isa]
        if only:
            command.append("--only=" + only)
        if everything:
            command.append("--set=all")
        start = time.monotonic()
        run = subprocess.run(command, capture_output=True, text=True)
        seconds = time.monotonic() - start
        if run.returncode == 77:
            sys.stderr.write(run.stderr)
            sys.exit(77)
        if run.returncode != 0:
            sys.stderr.write(run.stdout + run.stderr)
            sys.exit("instructions.py: %s exited with %d" % (program, run.returncode))
        lines = [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]
        build, calls = lines[0], {line["workload"]: line["calls"] for line in lines[1:]}
        if not build.get("under_valgrind"):
            sys.exit("instructions.py: the program did not run under valgrind")
        counts = {}
        for dump in glob.glob(out + "*"):
            with open(dump) as f:
                text = f.read()
            trigger = re.search(r"^desc: Trigger: Client Request: (\S+)$", text, re.M)
            total = re.search(r"^(?:summary|totals): (\d+)", text, re.M)
            if trigger and total and trigger.group(1) in calls:
                counts[trigger.group(1)] = int(total.group(1))
    missing = sorted(set(calls) - set(counts))
    if missing:
        sys.exit("instructions.py: no callgrind dump for " + ", ".join(missing))
    workloads = {
        name: {"instructions_per_call": round(counts[name] / calls[name]), "calls": calls[name], "instructions": counts[name]}
        for name in calls
    }
    result = {"build": {k: build[k] for k in ("arch", "compiler", "build_type", "flags", "isa")}, "workloads": workloads}
    return result, seconds


def log(text):  # the verdicts go to stderr: stdout is the JSON alone
    print(text, file=sys.stderr, flush=True)


def compiler_major(text):  # "GNU 12.2.0" -> "GNU 12"
    match = re.match(r"(\S+) (\d+)", text)
    return match.group(0) if match else text


def check(result, ceilings_path, partial):
    with open(ceilings_path) as f:
        ceilings = json.load(f)
    build, held = result["build"], ceilings["build"]
    for key, same in (("arch", str.__eq__), ("compiler", lambda a, b: compiler_major(a) == compiler_major(b)), ("build_type", str.__eq__),
                      ("flags", str.__eq__), ("isa", str.__eq__)):
        if not same(build[key], held[key]):
            log("instructions.py: skipped: the ceilings hold for %s '%s', this build is '%s' (%s)" %
                  (key, held[key], build[key], ceilings_path))
            return 77
    failures = []
    for name, ceiling in sorted(ceilings["workloads"].items()):
        got = result["workloads"].get(name)
        if got is None:
            if partial or not ceiling.get("gate", True):
                continue  # --only, or a workload of --all alone (the 20 s flight)
            failures.append("%s: not measured" % name)
            continue
        if got["calls"] != ceiling["calls"]:
            failures.append("%s: %d calls, the ceiling is for %d" % (name, got["calls"], ceiling["calls"]))
            continue
        limit, count = ceiling["instructions_per_call"], got["instructions_per_call"]
        change = count / limit - 1.0
        verdict = "ok"
        if change > ABOVE:
            verdict = "ABOVE the ceiling by more than %.0f %%" % (100 * ABOVE)
        elif change < -BELOW:
            verdict = "BELOW the ceiling by more than %.0f %%: update %s" % (100 * BELOW, os.path.basename(ceilings_path))
        log("%-24s %14d instructions a call, ceiling %14d (%+.2f %%) %s" % (name, count, limit, 100 * change, verdict))
        if verdict != "ok":
            failures.append("%s: %d instructions a call against the ceiling %d (%+.2f %%)" % (name, count, limit, 100 * change))
    for name in sorted(set(result["workloads"]) - set(ceilings["workloads"])):
        failures.append("%s: measured, but has no ceiling in %s" % (name, ceilings_path))
    for failure in failures:
        log("instructions.py: " + failure)
    return 1 if failures else 0


def update(result, ceilings_path):
    """Writes the measured counts into the ceilings file (one line a workload), the rest kept."""
    with open(ceilings_path) as f:
        ceilings = json.load(f)
    ceilings["build"] = result["build"]
    for name, got in result["workloads"].items():
        entry = ceilings["workloads"].setdefault(name, {})
        entry["instructions_per_call"], entry["calls"] = got["instructions_per_call"], got["calls"]
    lines = ['  "%s": %s' % (name, json.dumps(entry)) for name, entry in ceilings["workloads"].items()]
    text = '{\n  "about": %s,\n  "build": %s,\n  "workloads": {\n  %s\n  }\n}\n' % (
        json.dumps(ceilings["about"]), json.dumps(ceilings["build"]), ",\n  ".join(lines))
    with open(ceilings_path + ".tmp", "w") as f:
        f.write(text)
    os.replace(ceilings_path + ".tmp", ceilings_path)
    log("instructions.py: wrote the measured counts into " + ceilings_path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--program", required=True, help="build/bench/coni_instructions")
    parser.add_argument("--valgrind", default="valgrind")
    parser.add_argument("--isa", default=None, help="the kernel variant (default: the ceilings' with --check, else avx2+fma)")
    parser.add_argument("--only", default=None, help="one workload")
    parser.add_argument("--all", action="store_true", help="the gate's workloads and the 20 s flight (half a minute more)")
    parser.add_argument("--check", metavar="CEILINGS", help="hold the counts to this ceilings file")
    parser.add_argument("--update", action="store_true", help="with --check: write the counts into it instead (a deliberate change)")
    args = parser.parse_args()
    isa = args.isa
    if isa is None:
        isa = "avx2+fma"
        if args.check:
            with open(args.check) as f:
                isa = json.load(f)["build"]["isa"]
    result, seconds = measure(args.program, args.valgrind, isa, args.only, args.all)
    result["valgrind_seconds"] = round(seconds, 2)
    print(json.dumps(result, indent=2))
    if args.check and args.update:
        update(result, args.check)
    elif args.check:
        sys.exit(check(result, args.check, args.only is not None))


if __name__ == "__main__":
    main()
