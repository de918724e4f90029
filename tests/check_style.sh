#!/bin/sh
# The house rules on the project's own sources: the layout of .clang-format (clang-format 14)
# and the checks of .clang-tidy (function size, moved-from and dangling objects, needless
# copies), on every unit of src/ as the release build compiles it.
#   sh tests/check_style.sh [BUILD_DIR]   (default build/release, which must be configured)
set -eu
cd "$(dirname "$0")/.."
build=${1:-build/release}
jobs=$(nproc)

sources=$(git ls-files 'src/*.cpp' 'src/*.hpp' 'include/*.hpp' 'identify/*.cpp' 'tests/*.cpp' 'tests/*.hpp' |
          grep -v '^src/report/web/')
echo "clang-format: $(echo "$sources" | wc -l) files"
# shellcheck disable=SC2086
clang-format --dry-run --Werror $sources

units=$(git ls-files 'src/*.cpp' | grep -v '^src/report/web/')
echo "clang-tidy: $(echo "$units" | wc -l) units, $jobs at once"
# The cli stage is compiled as one unity unit, so its files have no compile command of their
# own: the definition its target adds is given here.
echo "$units" | xargs -P "$jobs" -n 4 clang-tidy -p "$build" --quiet --extra-arg=-DIDENTIFY_VERSION=\"check\" 2>&1 |
  grep -v '^[0-9]* warnings\? generated\.$' | grep -v '^Suppressed [0-9]* warnings' |
  grep -v 'Use -header-filter=' > "$build/clang-tidy.log" || true
if grep -q 'error:\|warning:' "$build/clang-tidy.log"; then
  cat "$build/clang-tidy.log"
  echo "clang-tidy: findings above (.clang-tidy)"
  exit 1
fi
echo "house rules kept"
