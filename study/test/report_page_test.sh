#!/usr/bin/env bash
# The sweep report's page script on a report coni writes (report_page.mjs): a small sweep of
# which one shard of two is flown, so that the page has cells run and cells not run.
#   report_page_test.sh CONI
set -euo pipefail
coni=$1
source=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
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
