#!/usr/bin/env bash
# Round trips through the command line: what `coni sim-config` / `coni controller-config`
# print, read back as a file, prints the same; a reference authored with a name of quotes,
# commas and a backslash (a line break is refused: a header is one line) is read back by `coni check` and flown by `coni fly`; a flight log
# written by `coni fly -o` is read back by `coni check --scene`.
set -u
coni=$1
specs=$(cd "$(dirname "$0")/../trajectories" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
# The YAML file options are being renamed (--config: --sim-config / --controller-config).
option_of() { if "$coni" "$1" --help | grep -q -- "--$2 "; then echo "--$2"; else echo "--$3"; fi; }

for command in sim-config controller-config; do
  option=$(option_of "$command" "$command" config)
  "$coni" "$command" >"$work/$command.yaml" || fail "$command"
  "$coni" "$command" "$option" "$work/$command.yaml" >"$work/$command-again.yaml" || fail "$command reads its own output"
  cmp -s "$work/$command.yaml" "$work/$command-again.yaml" || fail "$command output read back differs: $(diff "$work/$command.yaml" "$work/$command-again.yaml" | head -5)"
done

printf 'name: '"'"'"quoted" first, commas, back\\slash'"'"'\nstart: {position: [-4, 0, 2]}\ngoal: {position: [0, 0, 0]}\nlimits: {max_speed_mps: 1.2, max_accel_mps2: 1.5}\n' >"$work/spec.yaml"
"$coni" author "$work/spec.yaml" -o "$work/ref.csv" >/dev/null || fail "author a spec with an awkward name"
grep -qxF '# name: "\"quoted\" first, commas, back\\slash"' "$work/ref.csv" || fail "the name is not escaped on its line: $(grep '^# name' "$work/ref.csv")"
"$coni" check "$work/ref.csv" >/dev/null || fail "check reads the reference back"
"$coni" fly --ref "$work/ref.csv" -o "$work/log.csv" >/dev/null || fail "fly reads the reference back and lands"
printf 'name: far\nboxes:\n  - {name: post, centre_N_m: [5, 5, 5], size_m: [1, 1, 1]}\n' >"$work/scene.yaml"
"$coni" check "$work/log.csv" --scene "$work/scene.yaml" >/dev/null || fail "check reads the flight log back"
ls -a "$work" | grep -q 'coni-tmp' && fail "a temporary file was left: $(ls -a "$work")"

if [ "$failures" -gt 0 ]; then
  echo "$failures round trip(s) failed"
  exit 1
fi
echo "all CLI round trips passed"
