#!/usr/bin/env bash
# Writes the generated seeds of the trace and model-file fuzzers with a
# built tool (the files in corpus/ were made so; rerun after a format change):
#
#   bash tests/fuzz/make_seeds.sh build/release/bin/mrtasim
#
# corpus/trace/seed-N.csv: `mrtasim trace` of trace_scenario.toml for seeds 1..3.
# corpus/model_file/*.dqn: models the dqn plugin saves after short runs.
set -euo pipefail
tool=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

for seed in 1 2 3; do
  "$tool" trace "$here/trace_scenario.toml" --seed "$seed" --out "$here/corpus/trace/seed-$seed.csv"
done

# model ROBOTS HIDDEN LAYERS NAME: the model of a short dqn run.
model() {
  cat >"$work/$4.toml" <<TOML
cycles = 30
warmup = 0
robots = $1
allocators = ["dqn"]
[dqn]
hidden = $2
hidden_layers = $3
save = "$4.dqn"
TOML
  "$tool" run "$work/$4.toml" --no-timing --quiet --out "$work/out-$4" >/dev/null
  cp "$work/$4.dqn" "$here/corpus/model_file/$4.dqn"
}
model 2 4 1 two-robots-9-4-3
model 1 3 2 one-robot-9-3-3-3
model 3 2 1 three-robots-9-2-3
