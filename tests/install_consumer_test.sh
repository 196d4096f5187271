#!/usr/bin/env bash
# coni as a library others use: install the build into a temporary prefix, check that the
# installed package needs neither GoogleTest nor Google Benchmark nor nlohmann-json (only
# common/src/json_read.cpp includes it), build tests/consumer against
# it with find_package(coni), run it, and run the installed coni on an installed spec; when the
# build has the Python module, import the installed one (not the build tree's) and fly with it.
set -euo pipefail
build=$1 source=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >"$work/install.log"
if grep -rqiE "gtest|benchmark|nlohmann" "$work/prefix/lib/cmake/coni"; then
  echo "FAIL: the installed package refers to GoogleTest, Google Benchmark or nlohmann-json:"
  grep -rliE "gtest|benchmark|nlohmann" "$work/prefix/lib/cmake/coni"
  exit 1
fi
cmake -S "$source/tests/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >"$work/configure.log" 2>&1 \
  || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/consumer" -j 2 >"$work/build.log" 2>&1 || { cat "$work/build.log"; exit 1; }
"$work/consumer/consumer"
# The installed command line finds its shipped specs beside itself.
"$work/prefix/bin/coni" author "$work/prefix/share/coni/trajectories/figure8.yaml" -o "$work/figure8.csv" >/dev/null
"$work/prefix/bin/coni" check "$work/figure8.csv" --scene "$work/prefix/share/coni/trajectories/rings.yaml" >/dev/null
if [ -f "$build/python/coni/__init__.py" ]; then
  extension=$(find "$work/prefix" -name '_coni*.so')
  [ -n "$extension" ] || { echo "FAIL: the build has the Python module, the install has no _coni*.so"; exit 1; }
  site=$(dirname "$(dirname "$extension")")
  # Outside the source and build trees, with only the installed site directory on the path.
  (cd "$work" && PYTHONPATH="$site" /usr/bin/python3 -c '
import sys, coni
assert coni.__file__.startswith(sys.argv[1]), coni.__file__
reference = coni.author(sys.argv[2])
flight = coni.fly(reference, duration=0.2)
assert flight.metrics["steps"] == 20 and len(flight.log) == 20
' "$site" "$work/prefix/share/coni/trajectories/figure8.yaml")
  echo "ok: the installed Python module imports from ${site#"$work/prefix/"} and flies"
fi
echo "ok: installed, consumed with find_package(coni), authored, checked and flown"
