#!/usr/bin/env bash
# The playback page in a real browser (Debian's Chromium via playwright-core, opened from
# file://): see browser.mjs. Artifacts (the pages, the screenshots) stay in OUT_DIR.
# view.mjs checks what the 3D view shows (both bodies in view, more than the grid drawn; the
# estimate hidden where an estimate_nan fault made it NaN).
#   browser_test.sh CONI OUT_DIR ONBOARD_LOG
set -euo pipefail
coni=$1
out=$2
onboard_log=$3
source=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$out"
mkdir -p "$out"
work=$out
. "$source/playback/test/flight.sh"
fly -o "$work/flight.csv" --playback "$work/flight.html" || true
fly -o "$work/flight-seed2.csv" --seed 2 || true
# Two faults (an estimate dropout, IMU outliers): the plots shade their windows.
fly -o "$work/fault.csv" --playback "$work/fault.html" --set faults.estimate_dropout.start_s=2 --set faults.estimate_dropout.duration_s=0.6 \
  --set faults.imu_outlier.start_s=4 --set faults.imu_outlier.duration_s=0.3 || true
"$coni" playback "$work/flight.csv" "$work/flight-seed2.csv" --ref "$work/figure8.csv" \
  --scene "$source/trajectories/rings.yaml" -o "$work/compare.html" >/dev/null
# A landing without a scene: the stand-in vehicle, the height plot with the touchdown.
"$coni" author "$source/trajectories/landing.yaml" -o "$work/landing.csv" >/dev/null
"$coni" fly --ref "$work/landing.csv" --motion circle --v 1 --omega 0.31 --duration 2 --playback "$work/landing.html" >/dev/null || true  # 2 s: no touchdown, a failed landing
[ -s "$work/landing.html" ]
# A landing on the pad of a scene (the vehicle, the pad, a ring it need not cross): the
# touchdown on the landing target is no contact and no failure.
printf '%s\n' 'name: pad' 'rings:' '  - {name: side, centre_N_m: [0.0, 2.0, 1.0], normal_N: [0, 1, 0], required: false}' 'boxes:' \
  '  - {name: vehicle, centre_N_m: [0.0, 0.0, -0.2], size_m: [1.0, 0.7, 0.4]}' \
  '  - {name: pad, centre_N_m: [0.0, 0.0, 0.005], size_m: [0.5, 0.5, 0.01], landing_target: true}' >"$work/pad.yaml"
"$coni" fly --ref "$work/landing.csv" --motion circle --v 1 --omega 0.31 --scene "$work/pad.yaml" --playback "$work/landing-pad.html" >/dev/null
"$coni" check "$work/flight.csv" --scene "$source/trajectories/rings.yaml" --json >"$work/check.json" || true
# A real flight's log (no truth group) for the plots: what they offer without the truth.
"$onboard_log" "$work/landing.csv" "$work/real-plots.csv"
"$coni" playback "$work/real-plots.csv" -o "$work/real-plots.html" >/dev/null
status=0  # both browser tests run, whichever fails
"${CONI_NODE:-node}" "$source/playback/test/browser.mjs" "$out" "$work/flight.html" "$work/flight.csv" \
  "$source/trajectories/rings.yaml" "$work/compare.html" "$work/check.json" "$work/landing.html" "$work/landing-pad.html" \
  "$work/fault.html" "$work/fault.csv" "$work/real-plots.html" "$work/real-plots.csv" || status=1
# What the view shows: a 24 s figure-8 over a vehicle circling at v 1 m/s, omega 0.31 rad/s
# (it turns 7.4 rad: every heading), the whole landing (as scripts/demo flies it) and a real
# flight's log (the landing written without the truth group by the library's writer).
"$coni" fly --ref "$work/figure8.csv" --motion circle --v 1 --omega 0.31 --duration 24 -o "$work/long.csv" \
  --playback "$work/long.html" >/dev/null
"$coni" fly --ref "$work/landing.csv" --motion circle --v 1 --omega 0.31 -o "$work/landing-full.csv" \
  --playback "$work/landing-full.html" >/dev/null
"$onboard_log" "$work/landing.csv" "$work/real.csv"
"$coni" playback "$work/real.csv" -o "$work/real.html" >/dev/null
"$coni" playback "$work/landing-full.csv" "$work/real.csv" -o "$work/mixed.html" >/dev/null
# An estimate_nan fault from 2 to 2.5 s on the baseline preset (it flies on the measurement):
# the estimate is NaN in the window, the estimate's cross hidden there.
fly -o "$work/nan.csv" --playback "$work/nan.html" --controller baseline --set faults.estimate_nan.start_s=2 \
  --set faults.estimate_nan.duration_s=0.5 || true
"${CONI_NODE:-node}" "$source/playback/test/view.mjs" "$out" "$work/long.html" "$work/long.csv" \
  "$work/landing-full.html" "$work/landing-full.csv" "$work/real.html" "$work/real.csv" "$work/mixed.html" \
  "$work/nan.html" "$work/nan.csv" || status=1
exit $status
