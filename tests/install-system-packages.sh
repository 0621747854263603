#!/bin/sh
# The system packages the test suite needs and pip cannot install. The README's test command
# and .ci/run both start with this script, so a new machine runs the same tests as CI.
#   libtbb12                                      ecos (ecospy), a test importer, loads libtbb.so.12
#   gcc-mingw-w64-x86-64                          the FMUs' Windows x86-64 binaries (tests/fmus/test_cross.py)
#   gcc-aarch64-linux-gnu, libc6-dev-arm64-cross  the FMUs' Linux aarch64 binaries
#   qemu-user                                     runs the aarch64 test program (qemu-aarch64)
#   wine64                                        runs the Windows test program (wine)
#   chromium                                      the browser that opens the built manual
#                                                 (tests/project/test_manual_browser.py, Playwright)
# The missing ones are installed with apt-get, as root or through sudo. Where that cannot be
# done, the script names them: outside CI the tests that need them skip with the reason; in CI
# (CI=true) it fails, as those tests would.
set -e
PACKAGES="libtbb12 gcc-mingw-w64-x86-64 gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user wine64 chromium"
NAME="tests/install-system-packages.sh"

missing=""
for p in $PACKAGES; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -n "$missing" ] || exit 0

cannot() {
    echo "$NAME: $1; missing:$missing (the ecos, cross and manual browser tests need them)" >&2
    [ "${CI:-}" = "true" ] && exit 1
    exit 0
}
command -v apt-get >/dev/null 2>&1 || cannot "no apt-get here, install the equivalents by hand"
if [ "$(id -u)" -eq 0 ]; then
    SUDO=""
elif command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
else
    cannot "not root and no sudo; as root run: apt-get install$missing"
fi
echo "$NAME: installing$missing" >&2
$SUDO apt-get update -q
# shellcheck disable=SC2086  # the package list is meant to split
$SUDO apt-get install -y -q $missing
