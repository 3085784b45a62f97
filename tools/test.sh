#!/usr/bin/env bash
# Set up everything the tests need on a Debian machine (Debian packages, the project, its test dependencies),
# then run the whole test suite. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
DEBIAN_PACKAGES="libtbb12 gcc valgrind"  # ecos (ecospy) links against oneTBB; gcc builds the C test FMU;
# valgrind sees pythonfmu's exit-time access to freed memory (tests/test_pythonfmu_processes_exit_cleanly.py)
if ! dpkg -s $DEBIAN_PACKAGES >/dev/null 2>&1; then
    $SUDO apt-get update -qq
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $DEBIAN_PACKAGES
fi

python3 -m pip install --quiet --disable-pip-version-check ".[test]"
python3 -m pytest "$@"
