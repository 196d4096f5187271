#!/usr/bin/env bash
# coni sweep as a user meets it: exit codes and one-line errors, the --json summary, resume
# after a SIGKILL mid-sweep and after a torn row, merge's refusals, and the report's replay
# command flying the same run again.
set -u
coni=$1
failures=0
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect CODE DESCRIPTION -- ARGS...: the exit code, and for errors exactly one stderr line.
expect() {
  local code=$1 what=$2
  shift 3
  "$coni" "$@" >"$work/out" 2>"$work/err"
  local got=$?
  if [ "$got" != "$code" ]; then
    fail "$what: exit $got, expected $code ($(head -c 300 "$work/err"))"
  elif [ "$code" = 2 ] && [ "$(wc -l <"$work/err")" != 1 ]; then
    fail "$what: not one line on stderr: $(cat "$work/err")"
  else
    echo "ok: $what$( [ "$code" = 2 ] && echo ": $(cat "$work/err")")"
  fi
}

# 2 r x 3 v x 2 omega = 12 runs of 5 s (long enough that the SIGKILL below lands mid-sweep on
# a loaded machine: with 2 s runs a busy CI core once let all 12 finish before the kill).
cat >"$work/small.yaml" <<'YAML'
name: small
scheme: fixed-point
r_m: {from: 0.5, to: 1.0, step: 0.5}
v_mps: {from: 0.5, to: 1.5, step: 0.5}
omega_radps: {values: [0.31, 1.31]}
duration_s: 5
YAML

expect 0 "sweep --help" -- sweep --help
expect 2 "sweep without -o" -- sweep "$work/small.yaml"
expect 2 "sweep of a missing spec" -- sweep "$work/none.yaml" -o "$work/x.csv"
expect 2 "unknown sweep key" -- sweep "$work/small.yaml" -o "$work/x.csv" --set bogus_key.x=1
expect 2 "a bad shard" -- sweep "$work/small.yaml" -o "$work/x.csv" --shard 3/2
expect 2 "an unknown profile" -- sweep "$work/small.yaml" -o "$work/x.csv" --set profile=lunar
grep -q "profile" "$work/err" || fail "the profile error does not name the key"

expect 0 "the uninterrupted sweep, --json" -- sweep "$work/small.yaml" -o "$work/full.csv" --jobs 2 --json
for key in '"runs":12' '"skipped":0' '"flown":12' '"failed":' '"wall_s":' '"inputs":'; do
  grep -q "$key" "$work/out" || fail "sweep --json lacks $key: $(cat "$work/out")"
done
expect 0 "the same command again skips every run" -- sweep "$work/small.yaml" -o "$work/full.csv" --json
grep -q '"skipped":12' "$work/out" || fail "resume of a finished sweep: $(cat "$work/out")"
expect 2 "a changed spec against existing results" -- sweep "$work/small.yaml" -o "$work/full.csv" --set duration_s=3
grep -q "duration_s: 5 there, 3 here" "$work/err" || fail "the changed-spec error does not name the field"

# SIGKILL mid-sweep, then the same command: the result equals the uninterrupted one.
"$coni" sweep "$work/small.yaml" -o "$work/killed.csv" --jobs 1 --no-progress >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 400); do
  rows=$(grep -c '^[0-9]' "$work/killed.csv" 2>/dev/null || true)
  [ "${rows:-0}" -ge 3 ] && break
  sleep 0.02
done
kill -KILL "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
rows=$(grep -c '^[0-9]' "$work/killed.csv")
if [ "$rows" -ge 12 ]; then fail "the sweep finished before the kill ($rows rows): the kill test proves nothing"; fi
echo "ok: killed with $rows of 12 rows written"
expect 0 "resume after SIGKILL" -- sweep "$work/small.yaml" -o "$work/killed.csv" --json
grep -q "\"skipped\":$rows" "$work/out" || fail "resume did not skip the $rows rows written: $(cat "$work/out")"
expect 0 "the resumed result equals the uninterrupted one" -- sweep compare "$work/full.csv" "$work/killed.csv"

# A torn last row (half written) is dropped and flown again.
head -c -40 "$work/full.csv" >"$work/torn.csv"
expect 0 "resume after a torn row" -- sweep "$work/small.yaml" -o "$work/torn.csv" --json
grep -q '"dropped_torn_row":true' "$work/out" || fail "the torn row was not reported: $(cat "$work/out")"
grep -q '"flown":1' "$work/out" || fail "the torn run was not flown again"
expect 0 "the repaired result equals the uninterrupted one" -- sweep compare "$work/full.csv" "$work/torn.csv"

# Shards and merge.
for k in 1 2 3; do
  expect 0 "shard $k/3" -- sweep "$work/small.yaml" -o "$work/s$k.csv" --shard "$k/3" --no-progress
done
expect 0 "merge three shards" -- sweep merge "$work/s1.csv" "$work/s2.csv" "$work/s3.csv" -o "$work/merged.csv" --json
grep -q '"runs":12' "$work/out" || fail "merge --json: $(cat "$work/out")"
expect 0 "merged equals the single run" -- sweep compare "$work/full.csv" "$work/merged.csv"
expect 2 "merge with a shard missing" -- sweep merge "$work/s1.csv" "$work/s3.csv" -o "$work/bad.csv"
grep -q "missing" "$work/err" || fail "merge does not say what is missing"
expect 2 "merge with a shard doubled" -- sweep merge "$work/s1.csv" "$work/s2.csv" "$work/s3.csv" "$work/s2.csv" -o "$work/bad.csv"
[ -e "$work/bad.csv" ] && fail "a refused merge wrote its output"
expect 1 "compare finds a different row" -- sweep compare "$work/full.csv" "$work/s1.csv"

# The report, and its replay command flying the same run again.
expect 0 "report --no-figures --json" -- sweep report "$work/full.csv" -o "$work/report" --no-figures --json
grep -q '"success_fraction"' "$work/out" || fail "report --json lacks the success fraction"
[ -s "$work/report/index.html" ] || fail "no index.html"
template=$(grep -o '"replay":"[^"]*"' "$work/report/index.html" | head -1 | sed 's/^"replay":"//; s/"$//')
header=$(grep -v '^#' "$work/full.csv" | head -1)
row=$(grep '^5,' "$work/full.csv")
IFS=, read -r -a columns <<<"$header"
IFS=, read -r -a values <<<"$row"
command=$template
for i in "${!columns[@]}"; do command=${command//\{${columns[$i]}\}/${values[$i]}}; done
read -r -a replay <<<"${command#coni }"
expect 0 "the replay command: $command" -- "${replay[@]}" --json
e_row=${values[$(for i in "${!columns[@]}"; do [ "${columns[$i]}" = mean_error_m ] && echo "$i"; done)]}
grep -q "\"mean_error_m\":$e_row," "$work/out" || fail "replay: mean error $(grep -o '"mean_error_m":[^,]*' "$work/out"), the row says $e_row"

echo "sweep tests: $failures failed"
[ "$failures" = 0 ]
