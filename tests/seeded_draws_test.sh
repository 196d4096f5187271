#!/usr/bin/env bash
# Every random draw comes from a seeded generator its caller can set: no source of the project
# draws from a global state (C++: std::rand, which Eigen's Random and setRandom use; JavaScript:
# Math.random; Python: numpy's and random's module-level draws) or seeds from the machine
# (std::random_device). A test drawing from a global state gets numbers that depend on which
# tests ran before it in the same process.
# Usage: seeded_draws_test.sh SOURCE_DIR
set -u
source_dir=$1
exclude=(--exclude-dir='build*' --exclude-dir=node_modules --exclude-dir=.git)
search() {  # PATTERN INCLUDE...: the matching lines that are not comments
  local pattern=$1
  shift
  grep -rnE "$@" "${exclude[@]}" "$pattern" "$source_dir" | grep -vE '^[^:]*:[0-9]*: *(//|#)'
}
hits=$(
  search '(::Random\(|\.setRandom\(|\bstd::rand\(|\bsrand\(|\brand\(\)|random_device|Math\.random\()' \
    --include='*.cpp' --include='*.hpp' --include='*.h' --include='*.c' --include='*.js' --include='*.mjs'
  search '(\bnp\.random\.|\bnumpy\.random\.|^ *import random|^ *from random import)' --include='*.py' | grep -vE 'default_rng\([^)]'
)
if [[ -n "$hits" ]]; then
  echo "seeded_draws_test: draws from a global or unseeded generator (C++: the caller's std::mt19937_64, in tests tests/support/uniform.hpp; Python: numpy.random.default_rng(seed)):"
  echo "$hits"
  exit 1
fi
count=$(grep -rlE --include='*.cpp' --include='*.hpp' --include='*.py' "${exclude[@]}" 'mt19937|default_rng' "$source_dir" | wc -l)
echo "seeded_draws_test: no global or unseeded draws; $count files draw from a seeded generator"
