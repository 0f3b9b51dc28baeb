#!/usr/bin/env bash
# Reproduces the four published experiments (model section 9) with the
# scenarios' replications, and draws their figures and index.html pages:
#   results/{baseline,range,scale,imbalance}/  (baseline also compares range)
# and the GPU experiment, results/gpu/ (docs/results.md, "GPU").
# Usage: tools/reproduce.sh [OUT_DIR]   (default: results)
# Needs the release build (tools/bootstrap.sh makes it) and python3-matplotlib.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results}
tool=build/release/bin/mrtasim
if [[ ! -x $tool ]]; then
  cmake --preset release
  cmake --build --preset release
fi
for experiment in baseline range scale imbalance gpu; do
  echo "== $experiment"
  "$tool" run "scenarios/$experiment.toml" --out "$out/$experiment"
done
"$tool" report "$out/baseline" --compare "$out/range"
for experiment in range scale imbalance gpu; do
  "$tool" report "$out/$experiment"
done
echo "open $out/*/index.html"
