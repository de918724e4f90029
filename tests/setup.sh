#!/bin/sh
# Sets up identify on a fresh Debian 12 machine (run as root): installs the Debian packages and
# the report's plotting libraries (npm), builds the optimised tool, and puts `identify` on the
# PATH. Safe to run again; each step is skipped when already done.
set -eu
cd "$(dirname "$0")/.."

# Debian packages the build, the tests and the reports need.
PACKAGES="build-essential cmake ninja-build pkg-config git
  libeigen3-dev libnlopt-cxx-dev libceres-dev nlohmann-json3-dev libcli11-dev libfmt-dev libmatio-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev clang-format clang-tidy
  chromium"
missing=""
for p in $PACKAGES; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if ! command -v npm >/dev/null 2>&1; then missing="$missing nodejs npm"; fi
if [ -n "$missing" ]; then
  echo "setup: installing Debian packages:$missing"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  # shellcheck disable=SC2086
  apt-get install -y -q --no-install-recommends $missing
fi

# The report's plotting libraries (plotly.js, three.js), pinned by package-lock.json.
if [ ! -f src/report/web/dist/versions.json ]; then
  echo "setup: installing the report's plotting libraries (npm ci)"
  (cd src/report/web && npm ci --no-audit --no-fund)
fi

# The optimised build: the tool, its tests and the benchmarks (tests/run.sh builds it as a stage
# of its own, IDENTIFY_SETUP_NO_BUILD=1, so that its time is reported apart).
if [ "${IDENTIFY_SETUP_NO_BUILD:-0}" = 1 ]; then echo "setup: packages and libraries done"; exit 0; fi
cmake --preset release >/dev/null
cmake --build --preset release
ln -sf "$(pwd)/build/release/bin/identify" /usr/local/bin/identify
echo "setup: done; identify is $(command -v identify)"
