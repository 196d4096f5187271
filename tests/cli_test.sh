#!/usr/bin/env bash
# The coni command line as a user meets it: help, exit codes, one-line errors, --json.
set -u
coni=$1
failures=0
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# expect CODE DESCRIPTION -- ARGS...: the exit code, and for errors exactly one stderr line.
expect() {
  local code=$1 what=$2
  shift 3
  "$coni" "$@" >"$work/out" 2>"$work/err"
  local got=$?
  local lines
  lines=$(wc -l <"$work/err")
  if [ "$got" != "$code" ]; then
    echo "FAIL: $what: exit $got, expected $code ($(head -c 300 "$work/err"))"
    failures=$((failures + 1))
  elif [ "$code" = 2 ] && [ "$lines" != 1 ]; then
    echo "FAIL: $what: $lines lines on stderr, expected one: $(cat "$work/err")"
    failures=$((failures + 1))
  else
    echo "ok: $what${lines:+ }$( [ "$code" = 2 ] && cat "$work/err")"
  fi
}

expect 0 "coni --help" -- --help
expect 0 "model-check --help" -- model-check --help
expect 0 "sim-config prints the defaults" -- sim-config
expect 2 "no subcommand" --
expect 2 "unknown subcommand" -- fly-to-the-moon
expect 2 "unknown option" -- model-check --bogus
expect 2 "unknown motion" -- model-check --motion spiral
expect 2 "negative sigma" -- model-check --set localisation.position_m=-0.1
expect 2 "the renamed estimate section" -- fly --point -1,0,2 --duration 1 --set estimate.latency_s=0.1
expect 2 "negative seconds" -- model-check --seconds -1
expect 2 "not a number" -- model-check --v fast
expect 2 "missing file" -- model-check --sim-config "$work/none.yaml"
printf 'motion:\n  type: circle\n  speeed_mps: 1\n' >"$work/typo.yaml"
expect 2 "unknown YAML key" -- model-check --sim-config "$work/typo.yaml"
grep -q "typo.yaml:3: unknown key 'motion.speeed_mps'" "$work/err" || { echo "FAIL: message names file, line, key: $(cat "$work/err")"; failures=$((failures + 1)); }
printf 'motion: [1,\n' >"$work/broken.yaml"
expect 2 "malformed YAML" -- model-check --sim-config "$work/broken.yaml"

expect 0 "model-check --json on the deck" -- model-check --motion deck --seconds 2 --json
for key in max_position_error_m max_velocity_error_mps max_attitude_error_rad '"passed":true'; do
  grep -q "$key" "$work/out" || { echo "FAIL: --json lacks $key: $(cat "$work/out")"; failures=$((failures + 1)); }
done
[ "$(wc -l <"$work/out")" = 1 ] || { echo "FAIL: --json is not one line"; failures=$((failures + 1)); }
# A tolerance below round-off makes the check fail with exit 1: the exit code means something.
expect 1 "model-check fails below round-off" -- model-check --motion circle --seconds 1 --tolerance 1e-20

# Authoring and checking, and their errors.
specs=$(cd "$(dirname "$0")/../trajectories" && pwd)
expect 0 "author the landing" -- author "$specs/landing.yaml" -o "$work/landing.csv" --set "start.position=[-3.3,0,2]"
[ -s "$work/landing.csv" ] || { echo "FAIL: author wrote no file"; failures=$((failures + 1)); }
expect 0 "check the landing" -- check "$work/landing.csv" --json
grep -q '"feasible":true' "$work/out" || { echo "FAIL: check --json: $(cat "$work/out")"; failures=$((failures + 1)); }
for key in max_speed_mps max_accel_mps2 thrust_min_mps2 thrust_max_mps2 max_rate_xy_radps max_rate_z_radps violations; do
  grep -q "\"$key\"" "$work/out" || { echo "FAIL: check --json lacks $key"; failures=$((failures + 1)); }
done
expect 1 "check fails a speed limit below the reference's" -- check "$work/landing.csv" --max-speed 0.5
grep -q "violation: max_speed_mps" "$work/out" || { echo "FAIL: the violation is not named: $(cat "$work/out")"; failures=$((failures + 1)); }
expect 2 "author: fixed durations that do not match the waypoints" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set time.mode=fixed --set "time.durations_s=[3]"
expect 2 "author: a non-positive duration" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set time.mode=fixed --set "time.durations_s=[3,0]"
expect 2 "author: limits the start breaks" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set "start.velocity=[3,0,0]"
expect 2 "author: start equal to goal, zero time" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set "waypoints=[]" --set "goal.position=[-4,0,2]"
printf 'name: x\nstart: {position: [0, 0, 1}\n' >"$work/malformed.yaml"
expect 2 "author: malformed YAML" -- author "$work/malformed.yaml" -o "$work/bad.csv"
expect 2 "author: missing spec" -- author "$work/none.yaml" -o "$work/bad.csv"
[ -e "$work/bad.csv" ] && { echo "FAIL: a failed author left $work/bad.csv behind"; failures=$((failures + 1)); }
ls "$work" | grep -q '\.tmp\.' && { echo "FAIL: a temporary file was left behind"; failures=$((failures + 1)); }
head -c 5000 "$work/landing.csv" >"$work/cut.csv"
expect 2 "check: a reference cut off mid-row" -- check "$work/cut.csv"

# Authoring keeps every limit and says so honestly (issue 9), and refuses work over a budget (issue 13).
expect 0 "author the fast figure-8, converged" -- author "$specs/figure8.yaml" -o "$work/fast.csv" --set limits.max_speed_mps=3 --set limits.max_accel_mps2=6 --set time.rho=200 --json
grep -q '"converged":true' "$work/out" || { echo "FAIL: the fast figure-8 did not converge: $(cat "$work/out")"; failures=$((failures + 1)); }
grep -q '"binding":\[{"limit":"max_speed_mps","value":[0-9.e+-]*,"bound":3,"time_s":' "$work/out" || { echo "FAIL: the binding speed limit is not reported with where it binds: $(cat "$work/out")"; failures=$((failures + 1)); }
expect 0 "the fast figure-8 passes check with the controller's limits" -- check "$work/fast.csv"
# The issue's landing that faces the pad it lands on: its yaw stays continuous, and check,
# computing rates from the attitude column itself, finds it consistent and feasible.
expect 0 "author a landing facing the pad it reaches" -- author "$specs/landing.yaml" -o "$work/facing.csv" --set "yaw={mode: face-point, point_N_m: [0, 0, 0]}"
expect 0 "the landing facing its pad passes check" -- check "$work/facing.csv" --json
grep -q '"consistent":true' "$work/out" || { echo "FAIL: the landing facing its pad is inconsistent: $(cat "$work/out")"; failures=$((failures + 1)); }
printf 'name: pass\nstart: {position: [-2, 0, 1]}\ngoal: {position: [2, 0, 1]}\nlimits: {max_speed_mps: 1}\nyaw: {mode: face-point, point_N_m: [0, 0, 1]}\n' >"$work/pass.yaml"
expect 0 "author a pass right over the faced point" -- author "$work/pass.yaml" -o "$work/pass.csv"
expect 0 "its yaw turns within the limits and matches its attitude" -- check "$work/pass.csv" --json
grep -q '"consistent":true' "$work/out" || { echo "FAIL: the pass is inconsistent: $(cat "$work/out")"; failures=$((failures + 1)); }
expect 1 "an optimiser stopped early exits 1 and writes nothing" -- author "$specs/figure8.yaml" -o "$work/stopped.csv" --set max_iterations=3
grep -q "did not converge: iteration limit" "$work/err" || { echo "FAIL: the reason is not given: $(cat "$work/err")"; failures=$((failures + 1)); }
[ -e "$work/stopped.csv" ] && { echo "FAIL: an unconverged author wrote a file"; failures=$((failures + 1)); }
expect 0 "--accept-unconverged writes the iterate" -- author "$specs/figure8.yaml" -o "$work/stopped.csv" --set max_iterations=3 --accept-unconverged
expect 0 "the unconverged iterate is still feasible" -- check "$work/stopped.csv"
expect 2 "a total time too short names the shortest feasible one" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set time.mode=total --set time.total_s=1
grep -q "limits.max_speed_mps: .* at t = 0\.[0-9]* s exceeds 1.2 within time.total_s: the shortest feasible total time is about" "$work/err" || { echo "FAIL: $(cat "$work/err")"; failures=$((failures + 1)); }
expect 2 "fixed durations too short name the shortest feasible scaling" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set time.mode=fixed --set "time.durations_s=[0.5,0.5]"
grep -q "limits.max_speed_mps: .* at t = 0\.[0-9]* s exceeds 1.2 with the fixed durations: the shortest feasible total of these durations (scaled alike) is about" "$work/err" || { echo "FAIL: $(cat "$work/err")"; failures=$((failures + 1)); }
expect 0 "a very slow trajectory warns" -- author "$specs/landing.yaml" -o "$work/slow.csv" --set limits.max_speed_mps=0.01
grep -q "warning: the trajectory lasts .* at a mean speed" "$work/err" || { echo "FAIL: no warning: $(cat "$work/err")"; failures=$((failures + 1)); }
many=$(for i in $(seq 1 1000); do printf '[%d,0,1],' $((i % 7)); done)
expect 2 "1000 waypoints are over the budget" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set "waypoints=[${many%,}]"
expect 2 "sample_step_s 1e-12" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set sample_step_s=1e-12
expect 2 "coordinates of 1e150" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set "start.position=[1e150,0,2]"
expect 2 "a goal 1e6 m away" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set "goal.position=[1e6,0,0]"
expect 2 "max_speed 1e-6" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set limits.max_speed_mps=1e-6
expect 2 "durations of 1e6 s" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set time.mode=fixed --set "time.durations_s=[1e6,1e6]"
expect 2 "a name with a line break" -- author "$specs/landing.yaml" -o "$work/bad.csv" --set 'name="a\nb"'
[ -e "$work/bad.csv" ] && { echo "FAIL: a refused author left $work/bad.csv behind"; failures=$((failures + 1)); }
# The output does not depend on the folder coni runs in (no ipopt.opt, or anything else, is read there).
mkdir -p "$work/elsewhere" && printf 'max_iter 1\ntol 1e-1\nprint_level 12\n' >"$work/elsewhere/ipopt.opt"
(cd "$work/elsewhere" && "$coni" author "$specs/figure8.yaml" -o "$work/elsewhere/figure8.csv" >/dev/null 2>&1)
"$coni" author "$specs/figure8.yaml" -o "$work/figure8-here.csv" >/dev/null 2>&1
cmp -s "$work/elsewhere/figure8.csv" "$work/figure8-here.csv" || { echo "FAIL: an ipopt.opt in the working folder changed the authored file"; failures=$((failures + 1)); }
echo "ok: the authored file does not depend on the working folder"
expect 2 "check: --thrust-min above --thrust-max" -- check "$work/landing.csv" --thrust-min 30 --thrust-max 1
expect 2 "check: a negative speed limit" -- check "$work/landing.csv" --max-speed -1
expect 2 "check: a negative margin" -- check "$work/landing.csv" --margin -1 --scene "$specs/rings.yaml"
expect 0 "check --json echoes its inputs; no scene is null" -- check "$work/landing.csv" --json
for key in '"scene_passed":null' '"scene":null' '"limits":{"max_speed_mps":1.2,' '"thrust_min_mps2":2,' '"reference":' '"consistent":true'; do
  grep -q "$key" "$work/out" || { echo "FAIL: check --json lacks $key: $(cat "$work/out")"; failures=$((failures + 1)); }
done
awk -F, 'BEGIN{OFS=","} /^[0-9]/ {n++; if (n == 300) $2 = $2 + 1} {print}' "$work/landing.csv" >"$work/teleport.csv"
expect 1 "check: a row teleported by 1 m" -- check "$work/teleport.csv"
grep -q "inconsistent: the position columns disagree with the previous row at row 299" "$work/out" || { echo "FAIL: the teleport is not named: $(cat "$work/out")"; failures=$((failures + 1)); }
awk -F, 'BEGIN{OFS=","} /^[0-9]/ {n++; if (n == 300) $2 = "1e308"} {print}' "$work/landing.csv" >"$work/far.csv"
expect 2 "check: a row at px = 1e308, against a scene, refused when read" -- check "$work/far.csv" --scene "$specs/rings.yaml"

# Flying.
expect 0 "fly a fixed point over a circling target" -- fly --point -1,0,2 --motion circle --v 1 --omega 0.31 --duration 3 --json -o "$work/flight.csv"
for key in mean_error_m max_error_m mean_true_error_m solver_time_us median p99 preparation feedback status_counts; do
  grep -q "\"$key\"" "$work/out" || { echo "FAIL: fly --json lacks $key: $(cat "$work/out")"; failures=$((failures + 1)); }
done
for key in '"inputs":{"scheme":"fixed-point"' '"reference":null' '"point_N_m":[-1,0,2]' '"motion":"circle"' '"v_mps":1' '"omega_radps":0.31' '"seed":1' '"simulator":{' '"controller":{' '"touchdown":null'; do
  grep -qF "$key" "$work/out" || { echo "FAIL: fly --json does not echo $key: $(head -c 400 "$work/out")"; failures=$((failures + 1)); }
done
# Two header lines (format, run), the column row, 300 steps.
[ "$(wc -l <"$work/flight.csv")" = 303 ] || { echo "FAIL: the flight log has $(wc -l <"$work/flight.csv") lines, expected 303"; failures=$((failures + 1)); }
[ "$(head -1 "$work/flight.csv")" = "# format: coni-flight-log 2" ] || { echo "FAIL: flight log format line: $(head -1 "$work/flight.csv")"; failures=$((failures + 1)); }
sed -n 2p "$work/flight.csv" | grep -q '^# run: {"inputs":{"scheme":"fixed-point".*"mean_error_m"' || { echo "FAIL: flight log run line"; failures=$((failures + 1)); }
sed -n 3p "$work/flight.csv" | grep -q "quad_w_px.*rel_est_px.*ref_px.*cmd_thrust_mps2.*solver_status.*,e,e_true,est_stamp,faults,contact_force_n,wind_w_vx,wind_w_vy,wind_w_vz,cmd_delay_s,meas_px,meas_py,meas_pz,e_x0,input_time_us,step_time_us,est_n_bias_x_mps2,est_n_bias_y_mps2,est_n_bias_z_mps2,est_n_world_bias_x_mps2,est_n_world_bias_y_mps2,est_n_world_bias_z_mps2$" || { echo "FAIL: flight log columns"; failures=$((failures + 1)); }
expect 0 "fly the landing" -- fly --ref "$work/landing.csv" --motion still --json
grep -q '"touchdown":{"reached":true,"on_pad":true' "$work/out" || { echo "FAIL: no touchdown: $(cat "$work/out")"; failures=$((failures + 1)); }
grep -q '"outcome":{"status":"landed"' "$work/out" || { echo "FAIL: the landing's outcome: $(cat "$work/out")"; failures=$((failures + 1)); }
expect 1 "fly a landing over a fast circle: it does not land on the pad" -- fly --ref "$work/landing.csv" --motion circle --v 5 --omega 3
expect 2 "fly refuses a reference whose columns disagree" -- fly --ref "$work/teleport.csv"
grep -q "its position columns disagree" "$work/err" || { echo "FAIL: the inconsistency is not named: $(cat "$work/err")"; failures=$((failures + 1)); }
expect 2 "fly: both --ref and --point" -- fly --ref "$work/landing.csv" --point 0,0,1
expect 2 "fly: a malformed point" -- fly --point 1,2
expect 2 "fly: an unknown solver" -- fly --point -1,0,2 --set controller.solver=magic
expect 2 "fly: an unknown controller key" -- fly --point -1,0,2 --set controller.horizon=3
expect 2 "fly: a reference cut off mid-row" -- fly --ref "$work/cut.csv"
# Issue 13's edge cases: refused with the range named, never flown.
expect 2 "fly: a fourth coordinate" -- fly --point 1,2,3,4
expect 2 "fly: a point 1e308 away" -- fly --point 1e308,0,2
expect 2 "fly: v 1e9" -- fly --point -1,0,2 --motion circle --v 1e9
expect 2 "fly: omega 1e9" -- fly --point -1,0,2 --motion circle --omega 1e9
expect 2 "fly: less than one control step" -- fly --point -1,0,2 --duration 0.001
expect 2 "fly: a 1e-9 s step" -- fly --point -1,0,2 --set step_s=1e-9
expect 2 "fly: an absurd ramp" -- fly --point -1,0,2 --motion circle --set motion.ramp_s=1e308
expect 2 "fly: an IMU at 1e-300 Hz" -- fly --point -1,0,2 --set imu.rate_hz=1e-300
printf 'name: heavy\nmass_kg: 1e308\n' >"$work/heavy.yaml"
expect 2 "fly: a mass of 1e308" -- fly --point -1,0,2 --vehicle "$work/heavy.yaml"
expect 2 "fly: a deck rolling 0.9 rad" -- fly --point -1,0,2 --motion deck --set motion.deck.roll_amplitude_rad=0.9
printf 'name: weak\nthrust_to_weight: 1.2\n' >"$work/weak.yaml"
expect 2 "fly: a thrust bound the vehicle cannot give" -- fly --point -1,0,2 --vehicle "$work/weak.yaml"
expect 2 "fly: an unknown profile" -- fly --point -1,0,2 --profile heroic
expect 1 "fly: 0.3 s of estimate latency diverges the paper's controller" -- fly --point -1,0,2 --motion circle --set localisation.latency_s=0.3 --controller baseline
grep -q "outcome: diverged (FAILED)" "$work/out" || { echo "FAIL: the diverged flight does not say so: $(cat "$work/out")"; failures=$((failures + 1)); }
expect 1 "fly: --fail-above below the flight's error" -- fly --point -1,0,2 --duration 2 --fail-above 0.001
grep -q "FAILED: mean error e .* above --fail-above" "$work/out" || { echo "FAIL: --fail-above does not say so: $(cat "$work/out")"; failures=$((failures + 1)); }
expect 0 "fly the realistic profile" -- fly --point -1,0,1 --motion circle --v 1 --omega 0.31 --duration 3 --profile realistic --json
for key in '"profile":"realistic"' '"outcome":{"status":"completed"' '"faults":null' '"passed":true'; do
  grep -qF "$key" "$work/out" || { echo "FAIL: fly --profile --json lacks $key: $(head -c 300 "$work/out")"; failures=$((failures + 1)); }
done
expect 0 "sim-config prints the realistic profile" -- sim-config --profile realistic
grep -q "^vehicle: realistic" "$work/out" || { echo "FAIL: sim-config --profile realistic names no vehicle: $(grep vehicle "$work/out")"; failures=$((failures + 1)); }
expect 0 "vehicle prints the realistic vehicle" -- vehicle realistic
grep -q "rotor_drag_B_per_s: \[0.544, 0.386, 0\]" "$work/out" || { echo "FAIL: vehicle realistic: $(grep rotor_drag "$work/out")"; failures=$((failures + 1)); }
expect 2 "vehicle: an unknown one" -- vehicle zeppelin
# The controller models the vehicle it flies unless told otherwise, and says so.
expect 0 "fly a model error" -- fly --point -1,0,1 --duration 1 --profile realistic --set controller.model.vehicle=paper --json
for key in '"controller_model":{"vehicle":"paper","is_flown_vehicle":false,"rotor_drag_B_per_s":[0,0,0]' '"vehicle":{"name":"realistic"' '"onboard_time_us":{"input":{"median":' '"mean_x0_error_m":'; do
  grep -qF "$key" "$work/out" || { echo "FAIL: fly --json lacks $key: $(grep -o '"controller_model":{[^}]*}' "$work/out")"; failures=$((failures + 1)); }
done
expect 0 "fly the realistic vehicle on the paper profile" -- fly --point -1,0,1 --duration 1 --vehicle realistic
grep -q "^vehicle: realistic; the controller models it, rotor drag (0.544, 0.386, 0) 1/s" "$work/out" || { echo "FAIL: fly names no vehicle: $(head -2 "$work/out")"; failures=$((failures + 1)); }
expect 0 "fly a fault and recover" -- fly --point -1,0,2 --duration 6 --set faults.estimate_nan.start_s=2 --set faults.estimate_nan.duration_s=0.5 --json
grep -q '"faults":{"first_start_s":2,"last_end_s":2.5,"fault_steps":50' "$work/out" || { echo "FAIL: the fault is not reported: $(grep -o '"faults":{[^}]*}' "$work/out")"; failures=$((failures + 1)); }
expect 0 "controller-config prints the defaults" -- controller-config
expect 2 "controller-config: an unknown preset" -- controller-config --controller heroic
expect 2 "controller-config: an unknown key" -- controller-config --set estimator.enabld=true
expect 2 "controller-config: a bound out of range" -- controller-config --set vz_bound.max_mps=0
expect 0 "controller-config prints the baseline preset" -- controller-config --controller baseline
grep -A1 '^estimator:' "$work/out" | grep -q "^  enabled: false" || { echo "FAIL: the baseline preset's estimator is not off: $(grep -A1 '^estimator:' "$work/out")"; failures=$((failures + 1)); }
expect 2 "paper-table: --seeds 0" -- paper-table --seeds 0
# A tiny table: rows 1 and 8, two seeds, 3 s fixed points, in both profiles (the default).
expect 0 "paper-table" -- paper-table --json --seeds 2 --rows 1,8 --point-duration 3 --jobs 2
python3 - "$work/out" <<'PY' || failures=$((failures + 1))
import json, sys
t = json.load(open(sys.argv[1]))
keys = ["scheme", "r_m", "v_mps", "omega_radps", "z_m", "profile", "seeds", "paper_error_m", "mean_error_m", "mean_error_sd_m",
        "mean_true_error_m", "mean_true_error_sd_m", "baseline_mean_error_m", "baseline_mean_error_sd_m",
        "baseline_mean_true_error_m", "baseline_mean_true_error_sd_m"]
rows, problems = t["rows"], []
if [(r["profile"], r["scheme"], r["z_m"]) for r in rows] != [("realistic", "fixed-point", 1.0), ("realistic", "fixed-plan", 2.0),
                                                            ("paper", "fixed-point", 2.0), ("paper", "fixed-plan", 2.0)]:
    problems.append("rows: %s" % [(r["profile"], r["scheme"], r["z_m"]) for r in rows])
for r in rows:
    problems += ["%s lacks %s" % (r["profile"], k) for k in keys if k not in r]
    if r["seeds"] != 2: problems.append("seeds %s" % r["seeds"])
    real = r["profile"] == "realistic"
    if (r["paper_error_m"] is None) == real: problems.append("paper_error_m %s in %s" % (r["paper_error_m"], r["profile"]))
    if not all(isinstance(r[k], float) and r[k] >= 0 for k in keys[8:]): problems.append("a statistic is not a number: %s" % r)
    if (r["touchdown_error_m"] is None) != (r["scheme"] == "fixed-point"): problems.append("touchdown_error_m %s" % r["touchdown_error_m"])
i = t["inputs"]
if i["profiles"] != ["realistic", "paper"] or i["seeds"] != 2 or i["rows"] != [1, 8] or i["controller_preset"] != "default":
    problems.append("inputs: %s" % {k: i[k] for k in ("profiles", "seeds", "rows", "controller_preset")})
if sorted(i["simulator"]) != ["paper", "realistic"] or i["controller"]["estimator"]["enabled"] is not True \
        or i["baseline_controller"]["estimator"]["enabled"] is not False:
    problems.append("inputs do not echo both simulators and both controllers")
for p in problems: print("FAIL: paper-table --json:", p)
sys.exit(1 if problems else 0)
PY

# Rings and clearance.
expect 0 "author the figure-8" -- author "$specs/figure8.yaml" -o "$work/figure8.csv"
expect 0 "check the figure-8 against the rings" -- check "$work/figure8.csv" --scene "$specs/rings.yaml" --json
for key in '"crossed":true' min_clearance_m time_s contacts '"scene_passed":true'; do
  grep -q "$key" "$work/out" || { echo "FAIL: check --scene --json lacks $key"; failures=$((failures + 1)); }
done
expect 1 "a 12 cm margin fails the figure-8" -- check "$work/figure8.csv" --scene "$specs/rings.yaml" --margin 0.12
expect 1 "the landing misses every ring" -- check "$work/landing.csv" --scene "$specs/rings.yaml"
grep -q "ring front: not crossed" "$work/out" || { echo "FAIL: a missed ring is not named: $(cat "$work/out")"; failures=$((failures + 1)); }
expect 0 "fly the figure-8 over an S-curve through the rings" -- fly --ref "$work/figure8.csv" --motion s-curve --set motion.speed_mps=0.15 --set motion.s_curve.speed_amplitude_mps=0.19 --set motion.s_curve.speed_second_harmonic_mps=0.04 --scene "$specs/rings.yaml" -o "$work/rings-flight.csv" --json
grep -q '"laps":\[{"lap":1,"rings_crossed":4},{"lap":2,"rings_crossed":4},{"lap":3,"rings_crossed":4}\]' "$work/out" || { echo "FAIL: three laps through four rings: $(grep -o '"laps".*' "$work/out")"; failures=$((failures + 1)); }
grep -q '"contacts":\[\]' "$work/out" || { echo "FAIL: contacts in the ring flight"; failures=$((failures + 1)); }
expect 0 "check a flight log against the rings" -- check "$work/rings-flight.csv" --scene "$specs/rings.yaml"
expect 2 "check a flight log without a scene" -- check "$work/rings-flight.csv"
sed '7s/,-\{0,1\}[0-9.e-]*,/,nan,/' "$work/rings-flight.csv" >"$work/nan-flight.csv"
expect 2 "a NaN in a flight log" -- check "$work/nan-flight.csv" --scene "$specs/rings.yaml"
# A real flight's log: the ring flight's without the truth group (what the writer's onboard
# log is: RoundTrip.AFlightLogWithoutTruthReadsBackWithoutIt). The clearance check and the
# drag fit need the truth: each refuses it in one line naming the file and what it needs; the
# playback page draws what the log has (docs/playback.md#real-flights). A log with part of
# the group is refused naming its first missing column.
/usr/bin/python3 - "$work/rings-flight.csv" "$work/real-flight.csv" "$work/part-truth.csv" <<'PY'
import sys
def truth(name):
    return name.startswith(("target_w_", "quad_w_", "quad_b_", "rel_true_", "wind_w_")) or \
        name in ("quad_thrust_mps2", "e_true", "faults", "contact_force_n")
def write(path, drop):
    with open(sys.argv[1]) as f, open(path, "w") as out:
        keep = None
        for line in f:
            if line.startswith("#"):
                out.write(line)
                continue
            fields = line.rstrip("\n").split(",")
            if keep is None:
                keep = [i for i, name in enumerate(fields) if not drop(name)]
            out.write(",".join(fields[i] for i in keep) + "\n")
write(sys.argv[2], truth)
write(sys.argv[3], lambda name: name.startswith("wind_w_"))
PY
expect 2 "check a real flight's log (no truth) against the rings" -- check "$work/real-flight.csv" --scene "$specs/rings.yaml"
grep -qxF "coni check: $work/real-flight.csv: no truth columns (a real flight's log): the clearance check needs the true relative poses rel_true_p*, rel_true_q*" "$work/err" ||
  { echo "FAIL: the clearance check of a real flight's log: $(cat "$work/err")"; failures=$((failures + 1)); }
expect 0 "playback of a real flight's log (no truth)" -- playback "$work/real-flight.csv" --scene "$specs/rings.yaml" -o "$work/real-flight.html"
grep -qF '"truth":false' "$work/real-flight.html" ||
  { echo "FAIL: playback of a real flight's log: no page of a log without truth"; failures=$((failures + 1)); }
expect 2 "check a log with part of the truth group" -- check "$work/part-truth.csv" --scene "$specs/rings.yaml"
grep -qF "part-truth.csv:3: column 'wind_w_vx' is missing: a log has the truth group" "$work/err" ||
  { echo "FAIL: a part of the truth group: $(cat "$work/err")"; failures=$((failures + 1)); }
/usr/bin/python3 "$specs/../scripts/fit-rotor-drag" "$work/real-flight.csv" >"$work/out" 2>"$work/err"
if [ $? = 2 ] && [ "$(wc -l <"$work/err")" = 1 ] && grep -qF "$work/real-flight.csv: no truth columns (a real flight's log)" "$work/err"; then
  echo "ok: fit-rotor-drag of a real flight's log: $(cat "$work/err")"
else
  echo "FAIL: fit-rotor-drag of a real flight's log: $(cat "$work/err")"; failures=$((failures + 1))
fi
printf 'name: bad\nrings:\n  - {name: r, centre_N_m: [0, 0, 1], normal_N: [0, 0, 0]}\n' >"$work/bad-scene.yaml"
expect 2 "a ring with a zero normal" -- check "$work/figure8.csv" --scene "$work/bad-scene.yaml"
printf 'name: bad\nrings:\n  - {name: r, centre: [0, 0, 1]}\n' >"$work/typo-scene.yaml"
expect 2 "an unknown scene key" -- check "$work/figure8.csv" --scene "$work/typo-scene.yaml"

# Issue 19: the touchdown on the landing target is no contact; any other contact still fails.
printf '%s\n' 'name: pad' 'boxes:' '  - {name: vehicle, centre_N_m: [0.0, 0.0, -0.2], size_m: [1.0, 0.7, 0.4]}' \
  '  - {name: pad, centre_N_m: [0.0, 0.0, 0.005], size_m: [0.5, 0.5, 0.01], landing_target: true}' >"$work/pad.yaml"
expect 0 "fly a landing onto the scene's pad: the touchdown passes the scene" -- fly --ref "$work/landing.csv" --motion circle --v 1 --omega 0.31 --scene "$work/pad.yaml"
grep -q "^outcome: landed at" "$work/out" && grep -q "^  touchdown on pad at t = [0-9.]* s" "$work/out" && ! grep -q "FAILED" "$work/out" ||
  { echo "FAIL: the landing on the pad: $(cat "$work/out")"; failures=$((failures + 1)); }
expect 0 "check the landing against the pad" -- check "$work/landing.csv" --scene "$work/pad.yaml" --json
grep -q '"contacts":\[\],"touchdown":{"object":"pad","time_s":[0-9.]*,' "$work/out" && grep -q '"failures":\[\],"passed":true' "$work/out" ||
  { echo "FAIL: check --scene of the landing: $(grep -o '"scene":{.*' "$work/out")"; failures=$((failures + 1)); }
expect 1 "the landing still misses the rings of rings.yaml" -- check "$work/landing.csv" --scene "$specs/rings.yaml"
grep -q "ring front: not crossed" "$work/out" && ! grep -q "contact with pad" "$work/out" ||
  { echo "FAIL: the landing against the rings: $(cat "$work/out")"; failures=$((failures + 1)); }
# The pad moved off the landing's end: it comes down on the vehicle's top.
sed 's/centre_N_m: \[0.0, 0.0, 0.005\]/centre_N_m: [2.0, 0.0, 0.005]/' "$work/pad.yaml" >"$work/pad-aside.yaml"
expect 1 "fly a landing onto the vehicle beside the pad" -- fly --ref "$work/landing.csv" --scene "$work/pad-aside.yaml"
grep -q "FAILED: contact with vehicle" "$work/out" || { echo "FAIL: the vehicle contact: $(cat "$work/out")"; failures=$((failures + 1)); }
expect 1 "check a landing onto the vehicle" -- check "$work/landing.csv" --scene "$work/pad-aside.yaml"
grep -q "FAILED: contact with vehicle" "$work/out" || { echo "FAIL: the vehicle contact: $(cat "$work/out")"; failures=$((failures + 1)); }
# A ring across the final descent: its rim is hit on the way to the pad.
printf '%s\n' 'rings:' '  - {name: hoop, centre_N_m: [0.0, 0.0, 0.3], normal_N: [1, 0, 0], required: false}' >>"$work/pad.yaml"
expect 1 "check a landing through a ring's rim" -- check "$work/landing.csv" --scene "$work/pad.yaml"
grep -q "FAILED: contact with hoop" "$work/out" && ! grep -q "contact with pad" "$work/out" ||
  { echo "FAIL: the ring contact: $(cat "$work/out")"; failures=$((failures + 1)); }

# Issue 19: an option the target motion does not read is refused, not echoed as flown.
expect 2 "fly: --v for the random motion" -- fly --point -1,0,2 --motion random --v 1 --duration 1
grep -qF -- "--v: motion.speed_mps: not used by motion 'random'" "$work/err" || { echo "FAIL: $(cat "$work/err")"; failures=$((failures + 1)); }
expect 2 "fly: --omega for the s-curve" -- fly --point -1,0,2 --motion s-curve --omega 0.31 --duration 1
grep -qF -- "--omega: motion.yaw_rate_radps: not used by motion 's-curve'" "$work/err" || { echo "FAIL: $(cat "$work/err")"; failures=$((failures + 1)); }
expect 2 "fly: a deck key for the circle" -- fly --point -1,0,2 --motion circle --set motion.deck.roll_amplitude_rad=0.1 --duration 1
expect 2 "sim-config: a speed for the still target" -- sim-config --set motion.speed_mps=2
expect 2 "model-check: --v for the still target" -- model-check --motion still --seconds 1 --v 1
expect 0 "fly an s-curve: the JSON echoes no omega" -- fly --point -1,0,2 --motion s-curve --v 0.5 --duration 1 --json
grep -qF '"motion":"s-curve","v_mps":0.5,"omega_radps":null' "$work/out" || { echo "FAIL: $(head -c 300 "$work/out")"; failures=$((failures + 1)); }
expect 0 "fly the random motion: the JSON echoes neither v nor omega" -- fly --point -1,0,2 --motion random --duration 1 --json
grep -qF '"motion":"random","v_mps":null,"omega_radps":null' "$work/out" || { echo "FAIL: $(head -c 300 "$work/out")"; failures=$((failures + 1)); }

# coni onboard: bad input is one line and exit 2; a run whose inputs never come aborts, exit 1,
# with its JSON report (the closed-loop runs against coni vehicle-sim are their own test).
expect 2 "onboard: no link" -- onboard --point -1,0,1
expect 2 "onboard: a bad link URL" -- onboard --point -1,0,1 --link udp://127.0.0.1:1
expect 2 "onboard: both --ref and --point" -- onboard --point -1,0,1 --ref "$work/none.csv" --link udpin://127.0.0.1:0
expect 2 "onboard: a missing reference" -- onboard --ref "$work/none.csv" --link udpin://127.0.0.1:0
expect 2 "onboard: a runtime key out of range" -- onboard --point -1,0,1 --link udpin://127.0.0.1:0 --set runtime.stale.relative_state_s=0
expect 2 "onboard: a simulator key" -- onboard --point -1,0,1 --link udpin://127.0.0.1:0 --set motion.speed_mps=1
expect 1 "onboard: no inputs within the timeout aborts" -- onboard --point -1,0,1 --link udpin://127.0.0.1:0 --json \
  --set runtime.mission.wait_inputs_timeout_s=0.3 --set runtime.mission.abort_linger_s=0.1 --set runtime.realtime=false
grep -qE '"outcome":\{"status":"aborted","succeeded":false,"time_s":[0-9.e+-]+,"abort_reason":"no-inputs"\},"exit_code":1' "$work/out" || { echo "FAIL: $(head -c 300 "$work/out")"; failures=$((failures + 1)); }
grep -qF '"realtime":{"scheduling":false,"scheduling_note":"not tried (realtime: false)"' "$work/out" || { echo "FAIL: $(tail -c 300 "$work/out")"; failures=$((failures + 1)); }
# coni vehicle-sim: bad input is one line and exit 2; a short run reports what it saw.
expect 2 "vehicle-sim: no link" -- vehicle-sim --duration 0.1
expect 2 "vehicle-sim: a bad link URL" -- vehicle-sim --link tcp://127.0.0.1:1 --duration 0.1
expect 2 "vehicle-sim: an unknown injection" -- vehicle-sim --link udpout://127.0.0.1:9 --inject lightning:5 --duration 0.1
grep -qF "unknown kind in 'lightning:5'" "$work/err" || { echo "FAIL: $(cat "$work/err")"; failures=$((failures + 1)); }
expect 2 "vehicle-sim: a negative duration" -- vehicle-sim --link udpout://127.0.0.1:9 --duration -1
expect 2 "vehicle-sim: a failsafe timeout too short" -- vehicle-sim --link udpout://127.0.0.1:9 --offboard-loss-timeout 0.01 --duration 0.1
grep -qF "option '--offboard-loss-timeout': offboard_loss_timeout_s" "$work/err" || { echo "FAIL: $(cat "$work/err")"; failures=$((failures + 1)); }
expect 2 "vehicle-sim: --v for the still target" -- vehicle-sim --link udpout://127.0.0.1:9 --motion still --v 1 --duration 0.1
expect 0 "vehicle-sim: a short run" -- vehicle-sim --link udpout://127.0.0.1:9 --duration 0.3 --point -1,0,2 --json -o "$work/truth.csv"
for key in '"commands":[]' '"mode_history":[{' '"failsafe_after_setpoint_s":null' '"e_true":{"mean_m":null' '"touchdown":null'; do
  grep -qF "$key" "$work/out" || { echo "FAIL: vehicle-sim --json lacks $key: $(head -c 300 "$work/out")"; failures=$((failures + 1)); }
done
head -1 "$work/truth.csv" | grep -qx "# format: coni-vehicle-sim-truth 1" || { echo "FAIL: the truth log's format line: $(head -1 "$work/truth.csv")"; failures=$((failures + 1)); }

if [ "$failures" -gt 0 ]; then
  echo "$failures CLI check(s) failed"
  exit 1
fi
echo "all CLI checks passed"
