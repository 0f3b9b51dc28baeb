#!/usr/bin/env bash
# Reproduces the four published experiments (model section 9) with the
# scenarios' replications, and the experiments beyond the published model,
# and draws their figures and index.html pages:
#   results/{baseline,range,scale,imbalance}/  (baseline also compares range)
#   results/{failures,lossy}/                  (sweeps)
# and the workload example, results/realtasks/ (docs/scenarios.md, "A real task set")
#   and results/mobility/ (robots moving by random waypoint, docs/model.md "Movement")
# and the GPU experiment, results/gpu/ (docs/results.md, "GPU"),
# and the claims: results/published-claims/, results/published-sensitivity/
# (docs/reproduction.md, regenerated with its figures) and results/results-claims/.
# About an hour on 2 cores, most of it the sensitivity analysis's 64 readings.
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
for experiment in baseline range scale imbalance realtasks mobility gpu; do
  echo "== $experiment"
  "$tool" run "scenarios/$experiment.toml" --out "$out/$experiment"
done
"$tool" report "$out/baseline" --compare "$out/range"
for experiment in range scale imbalance realtasks mobility gpu; do
  "$tool" report "$out/$experiment"
done
# Beyond the published model (issue 14): sweeps of the robot failures'
# MTBF and of the message loss, drawn against the varied key.
"$tool" sweep scenarios/failures.toml --vary faults.mtbf=25,50,100,200,400,800 \
  --out "$out/failures"
"$tool" report "$out/failures"
"$tool" sweep scenarios/lossy.toml --vary messages.loss=0,0.05,0.1,0.2,0.3 --out "$out/lossy"
"$tool" report "$out/lossy"
# Claims (issue 15, docs/claims.md): the published study's conclusions under
# the specification, then at every combination of six documented choices
# the paper leaves open (the specification's value first; 64 readings), and
# docs/reproduction.md with its figures from both. Then the comparisons
# docs/results.md reports as undecided.
"$tool" claims studies/published.toml --out "$out/published-claims"
"$tool" report "$out/published-claims"
"$tool" claims studies/published.toml --out "$out/published-sensitivity" \
  --vary transfer.at_deadline=true,false \
  --vary pauction.valid_bids=any_branch,above_sentinel \
  --vary preemption.evicted=restart,resume \
  --vary pauction.run_fitting_first=true,false \
  --vary dqn.alpha2=0.3,1 --vary dqn.alpha3=0.05,1 --zip dqn.alpha2,dqn.alpha3 \
  --vary dqn.epsilon_decay=0.995,0.999
"$tool" report "$out/published-sensitivity"
"${MRTASIM_PYTHON:-/usr/bin/python3}" tools/reproduction.py "$out/published-claims" \
  "$out/published-sensitivity" docs/reproduction.md docs/reproduction
"$tool" claims studies/results.toml --out "$out/results-claims"
echo "open $out/*/index.html"
