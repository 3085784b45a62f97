#!/usr/bin/env bash
# Set up everything the tests need on a Debian machine (Debian packages, the project, its test dependencies),
# then run the whole test suite. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
# ecos (ecospy) links against oneTBB; gcc builds the C test FMUs and the native twins' linux64 binaries;
# gcc-mingw-w64-x86-64 their win64 DLLs; valgrind sees pythonfmu's exit-time access to freed memory
# (tests/platform/test_pythonfmu_processes_exit_cleanly.py)
DEBIAN_PACKAGES="libtbb12 gcc gcc-mingw-w64-x86-64 valgrind"
WINE_PACKAGES="wine64"  # runs the win64 DLLs in the tests (~100 MB download; without recommends: no GUI stack)
if ! dpkg -s $DEBIAN_PACKAGES $WINE_PACKAGES >/dev/null 2>&1; then
    $SUDO apt-get update -qq
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $DEBIAN_PACKAGES
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $WINE_PACKAGES
fi

python3 -m pip install --quiet --disable-pip-version-check ".[test]"
python3 -m pytest "$@"
