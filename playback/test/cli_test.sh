#!/usr/bin/env bash
# coni playback as a user meets it: a page from a simulated flight, the same bytes twice and
# from fly --playback; a page that names its files as the user gave them (no folder of the
# machine); a real flight's log (no truth group, written by ONBOARD_LOG with the library's
# writer) drawn; a flight with an estimate_nan fault drawn, its NaN estimates explained by the
# fault its log records; bad input (a missing column, a NaN, a NaN estimate no fault explains,
# time that does not increase) is exit 2 with one line naming the file, the line and the
# column, and writes no page.
#   cli_test.sh CONI ONBOARD_LOG
set -u
coni=$1
onboard_log=$2
source=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}
. "$source/playback/test/flight.sh"
# fly exits 1 when the short flight misses rings it had no time to reach; the log is what matters.
fly -o "$work/flight.csv" --playback "$work/fly.html" || true
[ -s "$work/flight.csv" ] && [ -s "$work/fly.html" ] || { echo "FAIL: the test flight wrote no log or page"; exit 1; }

page() { "$coni" playback "$@" >"$work/out" 2>"$work/err"; }
page "$work/flight.csv" --ref "$work/figure8.csv" --scene "$source/trajectories/rings.yaml" -o "$work/a.html" || fail "playback: exit $? ($(cat "$work/err"))"
page "$work/flight.csv" --ref "$work/figure8.csv" --scene "$source/trajectories/rings.yaml" -o "$work/b.html" || fail "playback again: exit $?"
cmp -s "$work/a.html" "$work/b.html" && echo "ok: the same log gives the same bytes" || fail "two pages of one log differ"
cmp -s "$work/a.html" "$work/fly.html" && echo "ok: fly --playback writes the page coni playback makes of its log" || fail "fly --playback differs from coni playback"
grep -q "Content-Security-Policy" "$work/a.html" && echo "ok: the page forbids every request" || fail "no CSP"
page "$work/flight.csv" --json -o "$work/c.html" && grep -q '"rows":' "$work/out" && echo "ok: --json" || fail "--json: $(cat "$work/out")"

# A page fit to share: made with relative paths, it names the files as given and holds no
# absolute path of this machine (neither the working directory nor the repository).
mkdir -p "$work/share/logs" "$work/share/scenes"
cp "$source/trajectories/rings.yaml" "$work/share/scenes/rings.yaml"
cp "$work/figure8.csv" "$work/share/figure8.csv"
(cd "$work/share" && "$coni" fly --ref figure8.csv --scene scenes/rings.yaml --motion s-curve --duration 1 -o logs/rel.csv >/dev/null
 "$coni" playback logs/rel.csv --ref figure8.csv --scene scenes/rings.yaml -o rel.html >/dev/null
 "$coni" playback ../flight.csv --ref ../figure8.csv -o abs.html >/dev/null) || fail "the pages of relative paths: exit $?"
for name in '"source":"logs/rel.csv"' '"reference":"figure8.csv"' '"scene":"scenes/rings.yaml"'; do
  grep -qF "$name" "$work/share/rel.html" && echo "ok: the page names $name as given" || fail "the page does not name $name"
done
for page in rel abs; do
  if grep -qF -e "$work" -e "$source" "$work/share/$page.html"; then fail "$page.html holds an absolute path: $(grep -oF -e "$work" -e "$source" "$work/share/$page.html" | head -1)"
  else echo "ok: $page.html holds neither the working directory nor the repository's path"; fi
done
# The log flown with absolute paths: the page shows the --ref given here, the scene it was not
# given by its file name.
grep -qF '"reference":"../figure8.csv"' "$work/share/abs.html" && grep -qF '"scene":"rings.yaml"' "$work/share/abs.html" \
  && echo "ok: a run line's absolute paths shown as given (--ref) or by their file name" || fail "abs.html names its files otherwise"

# A real flight's log: the landing written without the truth group; drawn, deterministic.
"$coni" author "$source/trajectories/landing.yaml" -o "$work/landing.csv" >/dev/null
"$onboard_log" "$work/landing.csv" "$work/real.csv" || fail "playback_onboard_log: exit $?"
if grep -q rel_true_px "$work/real.csv"; then fail "the real flight's log has truth columns"; fi
page "$work/real.csv" -o "$work/real.html" && page "$work/real.csv" -o "$work/real2.html" || fail "playback of a real flight: exit $? ($(cat "$work/err"))"
cmp -s "$work/real.html" "$work/real2.html" && grep -qF '"truth":false' "$work/real.html" && ! grep -qF '"rel_true_px"' "$work/real.html" \
  && echo "ok: a real flight's page: drawn, without truth, the same bytes twice" || fail "a real flight's page"
# coni onboard's rows without a step (minimum thrust after touchdown) have no e, e_x0 or bias:
# NaN, drawn as gaps; e_true stays refused as NaN (checked below with the truth).
awk -F, -v OFS=, 'NR == 3 {for (i = 1; i <= NF; ++i) if ($i == "e" || $i == "e_x0" || $i ~ /^est_n_/) nan[i] = 1}
  NR > 3 && /^[0-9]/ && ++row > 600 {for (i in nan) $i = "nan"} {print}' "$work/real.csv" >"$work/real-rest.csv"
grep -q ',nan,' "$work/real-rest.csv" && page "$work/real-rest.csv" -o "$work/real-rest.html" \
  && echo "ok: a real flight whose last rows have no step (e, e_x0 and the bias NaN): drawn" || fail "a real flight with NaN e: $(cat "$work/err")"
page "$work/real.csv" --scene "$source/trajectories/rings.yaml" -o "$work/real3.html" && grep -qF '"clearance":null' "$work/real3.html" \
  && echo "ok: a real flight with a scene: the scene drawn, no clearance (that is of the true poses)" || fail "a real flight with a scene: $(cat "$work/err")"
"$coni" check "$work/real.csv" --scene "$source/trajectories/rings.yaml" >"$work/out" 2>"$work/err"
[ $? = 2 ] && [ "$(wc -l <"$work/err")" = 1 ] && grep -q "no truth columns (a real flight's log): the clearance check needs" "$work/err" \
  && echo "ok: coni check --scene still refuses it: $(cat "$work/err")" || fail "coni check of a real flight: $(cat "$work/err")"

# An estimate_nan fault: the flight's estimates are NaN from its window on (docs/flight-log.md),
# and the log says why (its run line turns the fault on, its faults column marks the window).
# The baseline preset flies on the measurement, so its x0 (rel_est_*) is NaN too; the default
# preset on the realistic profile keeps its estimator's prediction, and its NaN measurements
# arrive a latency after the window ends. Both logs make a page.
nan_fault=(--set faults.estimate_nan.start_s=2 --set faults.estimate_nan.duration_s=0.5 --duration 4)
"$coni" fly --point -1,0,2 --controller baseline "${nan_fault[@]}" -o "$work/nan-fault.csv" --playback "$work/nan-fault-fly.html" >/dev/null \
  || fail "fly with an estimate_nan fault: exit $?"
"$coni" fly --point -1,0,2 --profile realistic "${nan_fault[@]}" -o "$work/nan-late.csv" >/dev/null || fail "fly realistic with an estimate_nan fault: exit $?"
# column NAME LOG: the column's number in LOG's column row.
column_of() { grep -v '^#' "$2" | head -n 1 | tr ',' '\n' | grep -nx "$1" | cut -d: -f1; }
# NaN rows of rel_est_px and meas_px, each as "first last count", and the faults bit 2 rows.
nan_rows() {
  awk -F, -v est="$(column_of rel_est_px "$1")" -v meas="$(column_of meas_px "$1")" -v f="$(column_of faults "$1")" \
    '/^[0-9]/ {if ($est == "nan") {e++; if (!e0) e0 = $1; e1 = $1} if ($meas == "nan") {m++; if (!m0) m0 = $1; m1 = $1}
     if (int($f / 2) % 2) {w++; if (!w0) w0 = $1; w1 = $1}}
     END {printf "est %s %s %d; meas %s %s %d; fault %s %s %d\n", e0 ? e0 : "-", e1 ? e1 : "-", e, m0 ? m0 : "-", m1 ? m1 : "-", m,
       w0 ? w0 : "-", w1 ? w1 : "-", w}' "$1"
}
echo "estimate_nan, baseline: $(nan_rows "$work/nan-fault.csv"); realistic, default: $(nan_rows "$work/nan-late.csv")"
read -r e0 e1 en m0 m1 mn w0 w1 wn <<<"$(nan_rows "$work/nan-fault.csv" | tr -d ';a-z')"
[ "$en" = 50 ] && [ "$mn" = 50 ] && [ "$wn" = 50 ] && [ "$e0" = 2 ] && [ "$w0" = 2 ] \
  && echo "ok: the baseline's x0 and measurement are NaN on the fault's 50 rows from 2 s" || fail "the baseline's NaN rows: $(nan_rows "$work/nan-fault.csv")"
read -r e0 e1 en m0 m1 mn w0 w1 wn <<<"$(nan_rows "$work/nan-late.csv" | tr -d ';a-z')"
[ "$en" = 0 ] && [ "$mn" -gt 0 ] && awk -v a="$m1" -v b="$w1" 'BEGIN {exit !(a > b)}' \
  && echo "ok: the realistic default's measurement is NaN past the window's last row ($m1 s > $w1 s), its x0 never" \
  || fail "the realistic default's NaN rows: $(nan_rows "$work/nan-late.csv")"
page "$work/nan-fault.csv" -o "$work/nan-fault.html" && cmp -s "$work/nan-fault.html" "$work/nan-fault-fly.html" \
  && echo "ok: a flight with NaN estimates under its fault makes a page (the same from fly --playback)" \
  || fail "a page of NaN estimates under their fault: $(cat "$work/err")"
page "$work/nan-late.csv" -o "$work/nan-late.html" && echo "ok: NaN measurements arriving after the window: a page" \
  || fail "a page of late NaN measurements: $(cat "$work/err")"

# expect_error WHAT PATTERN ARGS...: exit 2, one line on stderr matching PATTERN, no page.
expect_error() {
  local what=$1 pattern=$2
  shift 2
  rm -f "$work/bad.html"
  "$coni" playback "$@" -o "$work/bad.html" >"$work/out" 2>"$work/err"
  local code=$? lines
  lines=$(wc -l <"$work/err")
  if [ $code != 2 ]; then fail "$what: exit $code, expected 2 ($(head -c 300 "$work/err"))"
  elif [ "$lines" != 1 ]; then fail "$what: $lines lines on stderr: $(cat "$work/err")"
  elif ! grep -qE "$pattern" "$work/err"; then fail "$what: '$(cat "$work/err")' does not match '$pattern'"
  elif [ -e "$work/bad.html" ] || ls "$work"/bad.html.tmp* >/dev/null 2>&1; then fail "$what: a page was written"
  else echo "ok: $what: $(cat "$work/err")"
  fi
}
log=$work/flight.csv
# Line 3 is the column row; data rows start on line 4.
drop=$(head -n 3 "$log" | tail -n 1 | tr ',' '\n' | grep -nx e_true | cut -d: -f1)
awk -F, -v OFS=, -v c="$drop" '/^#/ {print; next} {out = ""; for (i = 1; i <= NF; ++i) if (i != c) out = out (out == "" ? "" : ",") $i; print out}' "$log" >"$work/missing.csv"
expect_error "a missing column" "missing.csv:3: column 'e_true' is missing" "$work/missing.csv"
column=$(head -n 3 "$log" | tail -n 1 | tr ',' '\n' | grep -nx rel_true_py | cut -d: -f1)
awk -F, -v OFS=, -v c="$column" 'NR == 40 {$c = "nan"} {print}' "$log" >"$work/nan.csv"
expect_error "a NaN" "nan.csv:40: rel_true_py: expected a finite number, got 'nan'" "$work/nan.csv"
# A NaN estimate that no fault explains is refused: the fault's log with its run line's fault
# turned off, a NaN estimate before the fault's start, a real flight's log with one.
sed 's/"estimate_nan":{"start_s":2,"duration_s":0.5/"estimate_nan":{"start_s":2,"duration_s":0/' "$work/nan-fault.csv" >"$work/nan-unexplained.csv"
first=$(awk -F, -v c="$(column_of rel_est_px "$work/nan-fault.csv")" '$c == "nan" {print NR; exit}' "$work/nan-unexplained.csv")
expect_error "a NaN estimate whose fault the run line does not turn on" \
  "nan-unexplained.csv:$first: rel_est_px: expected a finite number, got 'nan' \(no estimate_nan fault in the log's run line explains a NaN estimate\)" \
  "$work/nan-unexplained.csv"
awk -F, -v OFS=, -v c="$(column_of meas_py "$work/nan-fault.csv")" 'NR == 30 {$c = "nan"} {print}' "$work/nan-fault.csv" >"$work/nan-early.csv"
expect_error "a NaN estimate before its fault" \
  "nan-early.csv:30: meas_py: expected a finite number, got 'nan' before the estimate_nan fault's start at 2 s" "$work/nan-early.csv"
awk -F, -v OFS=, -v c="$(column_of rel_est_pz "$work/real.csv")" 'NR == 40 {$c = "nan"} {print}' "$work/real.csv" >"$work/real-nan.csv"
expect_error "a real flight's NaN estimate" \
  "real-nan.csv:40: rel_est_pz: expected a finite number, got 'nan' \(a real flight's log: no simulated fault explains a NaN estimate\)" "$work/real-nan.csv"
awk -F, -v OFS=, 'NR == 50 {$1 = prev} /^[0-9]/ {prev = $1} {print}' "$log" >"$work/time.csv"
expect_error "time that does not increase" "time.csv:50: t: [0-9.]+ does not increase" "$work/time.csv"
head -c -7 "$log" >"$work/cut.csv"
expect_error "a log cut off mid-row" "cut.csv:[0-9]+: the last line has no line end" "$work/cut.csv"
expect_error "a reference file given as a log" "figure8.csv:1: expected '# format: coni-flight-log 2'" "$work/figure8.csv"
expect_error "no such log" "none.csv: cannot open file" "$work/none.csv"
expect_error "no log" "expected one or more flight logs"
printf 'name: typo\nringz: []\n' >"$work/typo.yaml"
expect_error "a scene with an unknown key" "typo.yaml:2: unknown key 'ringz'" "$log" --scene "$work/typo.yaml"
"$coni" playback "$log" >"$work/out" 2>"$work/err"
[ $? = 2 ] && grep -q "'-o FLIGHT.html' is required" "$work/err" && echo "ok: -o is required" || fail "no -o: $(cat "$work/err")"
"$coni" playback --help | grep -q "usage: coni playback" && echo "ok: --help" || fail "--help"

if [ $failures -gt 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "all playback CLI checks passed"
