#!/usr/bin/env bash
# The README's second command: the whole test suite through CTest, in the
# release build and in the AddressSanitizer + UBSan debug build.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --workflow --preset release
cmake --workflow --preset asan
