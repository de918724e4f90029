#!/bin/sh
# Everything a change must pass, in the order a failure is cheapest to see (run as root on a
# fresh Debian 12 machine; it sets the machine up first):
#   1. set-up and the optimised build (tests/setup.sh),
#   2. every unit, end-to-end and browser test of the optimised build,
#   3. the same tests under AddressSanitizer and UndefinedBehaviorSanitizer (but the figures:
#      the same code as the unit tests, ten times slower, and their numbers are the release run's),
#   4. a short run of each libFuzzer target on its corpus (tests/fuzz).
set -eu
cd "$(dirname "$0")/.."
sh tests/setup.sh

echo "== tests (optimised build)"
ctest --preset release

echo "== tests under AddressSanitizer and UndefinedBehaviorSanitizer"
cmake --preset sanitize >/dev/null
cmake --build --preset sanitize
ctest --preset sanitize

if [ -f tests/fuzz/run_fuzzers.sh ]; then
  echo "== short fuzzing runs"
  sh tests/fuzz/run_fuzzers.sh "${IDENTIFY_FUZZ_SECONDS:-60}"
fi
echo "== all passed"
