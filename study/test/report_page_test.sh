#!/usr/bin/env bash
# The sweep report's page: its script in Node with a stand-in DOM (report_page.mjs), on a
# small sweep of which one shard of two is flown, so that the page has cells run and cells
# not run; then the pages in a real browser (report_browser.mjs), on a small grid of uneven
# spacing and a dense one (21 values on r and omega), with one cell's replay flown again.
#   report_page_test.sh CONI [OUT_DIR]     (OUT_DIR keeps the screenshots; default: a temporary folder)
set -euo pipefail
coni=$1
source=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=${2:-$work/browser}
rm -rf "$out"
mkdir -p "$out"
cat >"$work/tiny.yaml" <<'YAML'
name: tiny
scheme: fixed-point
r_m: {values: [0.5, 1.0]}
v_mps: {values: [0.5, 1.0]}
omega_radps: {values: [0.31]}
duration_s: 0.5
YAML
"$coni" sweep "$work/tiny.yaml" -o "$work/tiny.csv" --shard 1/2 --no-progress >/dev/null
"$coni" sweep report "$work/tiny.csv" -o "$work/report" --no-figures >/dev/null
"${CONI_NODE:-node}" "$source/study/test/report_page.mjs" "$work/report/index.html" "$work/tiny.csv" "$source/study/web"

# The users' small custom grid: 3 r x 2 v x 4 omega, none of v on the paper's 0.3 and 0.7.
cat >"$work/small.yaml" <<'YAML'
name: small
scheme: fixed-point
r_m: {values: [0.3, 0.5, 1.0]}
v_mps: {values: [0.5, 1.0]}
omega_radps: {values: [0.11, 0.31, 0.71, 1.21]}
duration_s: 0.5
YAML
# 21 values on r and omega as in the paper's grids, 3 on v; flights of 5 steps (only the
# page's layout is under test here).
cat >"$work/dense.yaml" <<'YAML'
name: dense
scheme: fixed-point
r_m: {from: 0.0, to: 2.0, step: 0.1}
v_mps: {values: [0.0, 1.0, 2.0]}
omega_radps: {from: 0.01, to: 2.01, step: 0.1}
duration_s: 0.05
YAML
for grid in small dense; do
  "$coni" sweep "$work/$grid.yaml" -o "$work/$grid.csv" --jobs 2 --no-progress >/dev/null
  "$coni" sweep report "$work/$grid.csv" -o "$out/$grid" --no-figures >/dev/null
done
"${CONI_NODE:-node}" "$source/study/test/report_browser.mjs" "$out" "$coni" "$out/small/index.html" "$work/small.csv" \
  "$out/dense/index.html" "$work/dense.csv"
