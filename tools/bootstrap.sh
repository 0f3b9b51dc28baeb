#!/usr/bin/env bash
# The README's first command: install the Debian packages, build the release
# preset, and run the published baseline experiment into results/baseline.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
cmake --preset release
cmake --build --preset release
./build/release/bin/mrtasim run scenarios/baseline.toml --out results/baseline
