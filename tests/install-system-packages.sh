#!/bin/sh
# The system packages the test suite needs and pip cannot install. The README's test command
# and .ci/run both start with this script, so a new machine runs the same tests as CI.
# Each line of PACKAGES is "<Debian package> <check>": the package is installed when its
# check fails.
#   libtbb12: ecos (ecospy, a test importer) loads libtbb.so.12
set -e
PATH="$PATH:/sbin:/usr/sbin"

PACKAGES='
libtbb12 ldconfig -p | grep -q "libtbb\.so\.12"
'

missing=""
while read -r package check; do
    [ -n "$package" ] || continue
    sh -c "$check" >/dev/null 2>&1 || missing="$missing $package"
done <<LIST
$PACKAGES
LIST

[ -n "$missing" ] || exit 0
echo "tests/install-system-packages.sh: installing$missing" >&2
if ! command -v apt-get >/dev/null 2>&1; then
    echo "tests/install-system-packages.sh: no apt-get here; install the equivalent of$missing by hand" >&2
    exit 1
fi
if [ "$(id -u)" -eq 0 ]; then
    SUDO=""
elif command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
else
    echo "tests/install-system-packages.sh: not root and no sudo; as root run: apt-get install$missing" >&2
    exit 1
fi
$SUDO apt-get update -q
# shellcheck disable=SC2086  # the package list is meant to split
$SUDO apt-get install -y -q $missing
