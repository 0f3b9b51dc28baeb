#!/usr/bin/env bash
# Golden-run test: a fixed scenario and seed must give byte-identical
# summary.json and cycles.csv to the committed ones.
# usage: check.sh MRTASIM SOURCE_DIR SCENARIO ALLOCATORS GOLDEN_DIR [--update]
set -euo pipefail
tool=$1 source=$2 scenario=$3 allocators=$4 golden=$5 mode=${6:-}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$tool" run "$source/scenarios/$scenario.toml" --allocators "$allocators" --replications 1 --no-timing --quiet \
  --check-invariants --out "$out"
if [ "$mode" = "--update" ]; then
  mkdir -p "$golden"
  cp "$out/summary.json" "$out/cycles.csv" "$golden/"
  echo "updated $golden"
  exit 0
fi
status=0
for file in summary.json cycles.csv; do
  if ! cmp -s "$golden/$file" "$out/$file"; then
    echo "golden mismatch in $file for $scenario ($allocators):"
    diff -u "$golden/$file" "$out/$file" | head -40 || true
    status=1
  fi
done
[ $status -eq 0 ] && echo "golden $scenario ($allocators): identical"
exit $status
