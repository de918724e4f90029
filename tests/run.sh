#!/bin/sh
# Everything a change must pass, in the order a failure is cheapest to see (run as root on a
# fresh Debian 12 machine; it sets the machine up first):
#   1. set-up and the optimised build (tests/setup.sh),
#   2. the house rules on the project's own sources (tests/check_style.sh: .clang-format and
#      .clang-tidy, on the release build's compile commands),
#   3. every unit, end-to-end, browser and figure test of the optimised build,
#   4. the same tests under AddressSanitizer and UndefinedBehaviorSanitizer (clang), but the
#      figures and the tests labelled `long` (tests/CMakeLists.txt): they repeat code the other
#      tests run, ten to thirty times slower under the sanitizers, and their numbers are the
#      release run's,
#   5. a short run of each libFuzzer target on its corpus (tests/fuzz), as many at once as there
#      are cores.
# Ends with one line per stage and its wall time, so that anyone sees where the time goes.
set -eu
cd "$(dirname "$0")/.."

stages=""
stage_start=0
begin() { stage_name=$1; stage_start=$(date +%s); echo "== $stage_name"; }
end() {
  t=$(( $(date +%s) - stage_start ))
  stages="$stages$(printf '  %-18s %4d min %02d s' "$stage_name" $((t / 60)) $((t % 60)))
"
}
summary() {
  echo "== time per stage"
  printf '%s' "$stages"
}
trap summary EXIT

begin "set-up"
IDENTIFY_SETUP_NO_BUILD=1 sh tests/setup.sh
end

begin "release build"
cmake --preset release >/dev/null
cmake --build --preset release
end

begin "house rules"
sh tests/check_style.sh build/release
end

begin "release tests"
ctest --preset release
end

begin "sanitizer build"
cmake --preset sanitize >/dev/null
cmake --build --preset sanitize
end

begin "sanitizer tests"
ctest --preset sanitize
end

if [ -f tests/fuzz/run_fuzzers.sh ]; then
  begin "fuzz build"
  cmake --preset fuzz >/dev/null
  cmake --build --preset fuzz
  end
  begin "fuzzing"
  sh tests/fuzz/run_fuzzers.sh "${IDENTIFY_FUZZ_SECONDS:-60}"
  end
fi
echo "== all passed"
