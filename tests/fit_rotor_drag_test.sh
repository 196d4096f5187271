#!/usr/bin/env bash
# scripts/fit-rotor-drag recovers the drag a simulated vehicle flew with: the realistic vehicle
# (rotor drag (0.544, 0.386, 0) 1/s, body drag 0.02 1/m) over a circling target, the wind off,
# fitted from its flight log alone (docs/vehicle-description.md).
# Usage: fit_rotor_drag_test.sh CONI SOURCE_DIR
set -euo pipefail
coni=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$coni" fly --point -1,0,1 --motion circle --v 2 --omega 0.71 --duration 20 --profile realistic \
  --set 'wind.mean_W_mps=[0,0,0]' --set 'wind.gust_sigma_W_mps=[0,0,0]' -o "$work/flight.csv" >/dev/null
/usr/bin/python3 "$source_dir/scripts/fit-rotor-drag" "$work/flight.csv" --json >"$work/fit.json"
/usr/bin/python3 - "$work/fit.json" <<'PY'
import json, sys
fit = json.load(open(sys.argv[1]))
kx, ky, _ = fit["rotor_drag_B_per_s"]
c = fit["body_drag_per_m"]
print(f"fit: kx {kx:.4f} (0.544), ky {ky:.4f} (0.386), c {c:.4f} (0.02), rms residual {fit['rms_residual_mps2']:.4f} m/s^2,"
      f" {fit['rows']} rows, air speed up to {fit['max_air_speed_mps']:.2f} m/s")
# Along x_B and y_B only drag acts besides gravity, so the fit is unbiased; what is left is the
# central difference of the 100 Hz velocity (its error is second order in 10 ms) and the two
# drags' overlap over a narrow band of air speeds: 3 % on k, 0.005 1/m on c (measured: 0.1 %
# and 0.0003).
ok = abs(kx - 0.544) <= 0.03 * 0.544 and abs(ky - 0.386) <= 0.03 * 0.386 and abs(c - 0.02) <= 0.005
sys.exit(0 if ok else 1)
PY
