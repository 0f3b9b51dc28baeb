#!/usr/bin/env bash
# Tests of `mrtasim claims` written from docs/claims.md alone, one case per
# CTest test:
#
#   claims_spec_test.sh TOOL CASE
#
# The claims file is small: short runs of local and auction on the baseline,
# 3 replications. Each case checks exit codes, messages and files, and
# fails (exit 1) on the first mismatch. Work happens in a fresh temporary
# directory that is removed afterwards.
set -u

tool=$1
case_name=$2
shift 2
# shellcheck source=harness.sh
source "$(dirname "$0")/harness.sh"

# claims_file FILE EXPR: a one-claim file on the short baseline.
claims_file() {
  cat >"$1" <<EOF
[study]
replications = 3

[scenarios.base]
file = "$baseline"
set = ["cycles=60", "warmup=20", "allocators=[\"local\", \"auction\"]"]

[[claim]]
id = "auction-transfers"
text = "Auction makes at least as many successful transfers as local"
expr = "$2"
EOF
}

# The claims.csv header of docs/claims.md "Output" (no varied keys).
header="point,claim,verdict,n,comparison,relation,estimate,ci_low,ci_high,threshold,level,p_value,replications_needed,note,text"

# mtimes DIR: every run file of the sweep directory with its modification
# time (nanoseconds), one per line.
mtimes() {
  (cd "$1/runs" && stat -c '%n %.9Y' -- *.run)
}

case $case_name in
  help)
    run 0 "$tool" claims --help
    has out "--replications"
    has out "--vary"
    has out "--out"
    ;;

  end_to_end)
    # local never transfers in the baseline; auction does in every
    # replication (91, 115 and 94 with these settings), so the claim holds.
    claims_file "$work/study.toml" \
      "transfers_succeeded[auction] >= transfers_succeeded[local]"
    run 0 "$tool" claims "$work/study.toml" --out "$work/res"
    [[ -f $work/res/claims.csv ]] || fail "no claims.csv"
    got=$(head -1 "$work/res/claims.csv")
    [[ $got == "$header" ]] || fail "claims.csv header is '$got'"
    [[ $(wc -l <"$work/res/claims.csv") -eq 2 ]] || fail "claims.csv is not one row"
    row=$(sed -n 2p "$work/res/claims.csv")
    IFS=, read -r point claim verdict n comparison relation _ <<<"$row"
    [[ $point == 0 ]] || fail "point is '$point'"
    [[ $claim == auction-transfers ]] || fail "claim is '$claim'"
    [[ $verdict == holds ]] || fail "verdict is '$verdict' in: $row"
    [[ $n == 3 ]] || fail "n is '$n'"
    [[ $comparison == "transfers_succeeded[auction] >= transfers_succeeded[local]" ]] ||
      fail "comparison is '$comparison'"
    [[ $relation == ">=" ]] || fail "relation is '$relation'"
    # The claims file as given, and the scenario's sweep directory.
    cmp -s "$work/study.toml" "$work/res/claims.toml" || fail "claims.toml is not the file given"
    [[ -f $work/res/base/sweep.toml ]] || fail "no sweep directory for scenario base"
    runs=$(find "$work/res/base/runs" -maxdepth 1 -name '*.run' | wc -l)
    [[ $runs -eq 3 ]] || fail "expected 3 run files (1 point x 3 replications), got $runs"
    # The console shows the verdict too.
    has out "auction-transfers"
    has out "holds"

    # Again: every run is reused (no run file rewritten), same verdicts.
    mtimes "$work/res/base" >"$work/before"
    cp "$work/res/claims.csv" "$work/first.csv"
    sleep 1
    run 0 "$tool" claims "$work/study.toml" --out "$work/res"
    mtimes "$work/res/base" >"$work/after"
    cmp -s "$work/before" "$work/after" || fail "the second run rewrote run files: $(diff "$work/before" "$work/after")"
    cmp -s "$work/first.csv" "$work/res/claims.csv" || fail "claims.csv differs on the second run"
    ;;

  bad_expression)
    # An unknown metric on line 11, column 9 + 32 = 41 (`expr = "` is 8
    # characters): refused (exit 2) before anything runs.
    claims_file "$work/bad.toml" "transfers_succeeded[auction] >= transfers_succeded[local]"
    run 2 "$tool" claims "$work/bad.toml" --out "$work/res"
    has err "bad.toml:11:41:"
    has err "transfers_succeded"
    ls "$work/res/base/runs/"*.run >/dev/null 2>&1 && fail "a run was made for a bad claims file"
    # An unbalanced parenthesis: the ")" at offset 58, column 67.
    claims_file "$work/paren.toml" "transfers_succeeded[auction] >= transfers_succeeded[local])"
    run 2 "$tool" claims "$work/paren.toml" --out "$work/res"
    has err "paren.toml:11:67:"
    # An allocator the scenario does not run (offset 20, column 29).
    claims_file "$work/alloc.toml" "transfers_succeeded[pauction] >= transfers_succeeded[local]"
    run 2 "$tool" claims "$work/alloc.toml" --out "$work/res"
    has err "alloc.toml:11:29:"
    has err "pauction"
    ls "$work/res/base/runs/"*.run >/dev/null 2>&1 && fail "a run was made for a bad claims file"
    true
    ;;

  bad_file)
    # An unknown key (line 12, its value at column 10) and a bad margin.
    claims_file "$work/key.toml" "transfers_succeeded[auction] >= transfers_succeeded[local]"
    echo 'colour = "red"' >>"$work/key.toml"
    run 2 "$tool" claims "$work/key.toml" --out "$work/res"
    matches err "key\.toml:12:(1|10):"
    has err "colour"
    claims_file "$work/margin.toml" "transfers_succeeded[auction] >= transfers_succeeded[local]"
    echo 'margin = "1x%"' >>"$work/margin.toml"
    run 2 "$tool" claims "$work/margin.toml" --out "$work/res"
    matches err "margin\.toml:12:(1|10):"
    has err "margin"
    ls "$work/res/base/runs/"*.run >/dev/null 2>&1 && fail "a run was made for a bad claims file"
    true
    ;;

  *)
    echo "unknown case $case_name" >&2
    exit 2
    ;;
esac
echo "ok [$case_name]"
