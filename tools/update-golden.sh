#!/usr/bin/env bash
# Rewrites the golden results from the release build. Only for a change that
# is meant to alter results: say why in the commit message.
set -euo pipefail
cd "$(dirname "$0")/.."
tool=build/release/bin/mrtasim
allocators=$(sed -n 's/^set(MRTASIM_GOLDEN_ALLOCATORS "\([^"]*\)".*/\1/p' tests/golden/CMakeLists.txt)
bash tests/golden/check.sh "$tool" . baseline "$allocators" tests/golden/baseline --update
