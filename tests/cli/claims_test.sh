#!/usr/bin/env bash
# Tests of `mrtasim claims`, one case per CTest test:
#
#   claims_test.sh TOOL CASE [ARGS...]
#
# The claims files are small (short runs of local and auction on the
# baseline) so the cases stay quick under the sanitizers. Each case checks
# exit codes, messages and files, and fails (exit 1) on the first mismatch.
set -u

tool=$1
case_name=$2
shift 2
# shellcheck source=harness.sh
source "$(dirname "$0")/harness.sh"

header='point,claim,verdict,n,comparison,relation,estimate,ci_low,ci_high,threshold,level,p_value,replications_needed,note,text'

# small_claims FILE [EXPR]: three replications of 120 cycles, local and
# auction, the baseline and its range = all variant. EXPR (the second
# claim's expression) is on line 21, from column 9.
small_claims() {
  cat >"$1" <<EOF
[study]
name = "small"
replications = 3

[scenarios.base]
file = "$baseline"
set = ["cycles=120", "warmup=40", "allocators=[\"local\", \"auction\"]"]

[scenarios.all]
file = "$baseline"
set = ["cycles=120", "warmup=40", "allocators=[\"local\", \"auction\"]", "transfer.range=\"all\""]

[[claim]]
id = "local-transfers-none"
text = "local transfers nothing, auction some, \"of course\" <always>"
scenario = "base"
expr = "transfers_succeeded[auction] > transfers_succeeded[local]"
[[claim]]
id = "impossible"
scenario = "base"
expr = "${2:-failed_window[local] == failed_window[local] + 1}"

[[claim]]
id = "range-more-transfers"
scenario = "base"
expr = "transfers_succeeded[auction]@all > transfers_succeeded[auction]"
EOF
}

# mtimes DIR: the run files and their modification times.
mtimes() {
  find "$1" -name '*.run' -printf '%p %T@\n' | sort
}

case $case_name in
  help)
    run 0 "$tool" claims --help
    has out "usage: mrtasim claims CLAIMS_FILE"
    has out "--vary"
    has out "--replications"
    has out "docs/claims.md"
    run 0 "$tool" --help
    has out "claims FILE"
    ;;

  run_and_reuse)
    small_claims "$work/small.toml"
    run 0 "$tool" claims "$work/small.toml" --out "$work/res" --jobs 2
    [[ $(head -n 1 "$work/res/claims.csv") == "$header" ]] ||
      fail "claims.csv header: $(head -n 1 "$work/res/claims.csv")"
    (($(wc -l <"$work/res/claims.csv") == 4)) || fail "claims.csv should have 3 claim rows"
    grep -q '^0,local-transfers-none,holds,3,' "$work/res/claims.csv" ||
      fail "local-transfers-none does not hold"
    # failed_window[local] == failed_window[local] + 1: every difference is -1, exactly.
    grep -q '^0,impossible,fails,3,' "$work/res/claims.csv" || fail "the impossible equality does not fail"
    grep -qF '"local transfers nothing, auction some, ""of course"" <always>"' "$work/res/claims.csv" ||
      fail "the claim text is not quoted as RFC 4180 says"
    has out "local-transfers-none"
    has out "holds"
    [[ -f $work/res/claims.toml && -f $work/res/base/sweep.toml && -f $work/res/all/runs.csv ]] ||
      fail "the result directory lacks claims.toml or a scenario's sweep directory"
    [[ ! -e $work/res/sensitivity.csv ]] || fail "sensitivity.csv without --vary"
    mtimes "$work/res" >"$work/before"
    cp "$work/res/claims.csv" "$work/claims_before.csv"
    sleep 1
    run 0 "$tool" claims "$work/small.toml" --out "$work/res" --jobs 1
    has err "0 runs to make, 3 reused"
    mtimes "$work/res" >"$work/after"
    cmp -s "$work/before" "$work/after" || fail "the second run rewrote run files"
    cmp -s "$work/claims_before.csv" "$work/res/claims.csv" || fail "claims.csv changed on reuse"
    # More replications reuse the three done.
    run 0 "$tool" claims "$work/small.toml" --out "$work/res" --jobs 2 --replications 4
    has err "1 runs to make, 3 reused"
    grep -q '^0,local-transfers-none,holds,4,' "$work/res/claims.csv" || fail "n is not 4"
    # A changed scenario input is refused, unless --force.
    sed -i 's/"cycles=120", "warmup=40", "allocators=\[\\"local\\", \\"auction\\"\]"\]$/"cycles=121", "warmup=40", "allocators=[\\"local\\", \\"auction\\"]"]/' \
      "$work/small.toml"
    grep -q 'cycles=121' "$work/small.toml" || fail "the test did not change the scenario"
    run 2 "$tool" claims "$work/small.toml" --out "$work/res" --jobs 1
    has err "--force"
    run 0 "$tool" claims "$work/small.toml" --out "$work/res" --jobs 2 --force --quiet
    ;;

  jobs_invariance)
    small_claims "$work/small.toml"
    run 0 "$tool" claims "$work/small.toml" --out "$work/one" --jobs 1 --quiet
    run 0 "$tool" claims "$work/small.toml" --out "$work/two" --jobs 2 --quiet
    cmp -s "$work/one/claims.csv" "$work/two/claims.csv" || fail "claims.csv depends on --jobs"
    ;;

  bad_input)
    small_claims "$work/small.toml" 'failed_window[local] > failed_window'
    run 2 "$tool" claims "$work/small.toml" --out "$work/res"
    has err "small.toml:21:32: claim.expr: metric 'failed_window' needs an allocator here"
    [[ ! -e $work/res ]] || fail "bad input created the result directory"
    small_claims "$work/small.toml" 'failed_window[dqn] > 0'
    run 2 "$tool" claims "$work/small.toml" --out "$work/res"
    has err "small.toml:21:23: claim.expr: allocator 'dqn' is not one of scenario 'base'"
    small_claims "$work/small.toml" 'completed_windw[local] > 0'
    run 2 "$tool" claims "$work/small.toml" --out "$work/res"
    has err "small.toml:21:9: claim.expr: unknown metric 'completed_windw' (did you mean 'completed_window'?)"
    small_claims "$work/small.toml" 'argmax(completed_window) > 3'
    run 2 "$tool" claims "$work/small.toml" --out "$work/res"
    has err "small.toml:21:34: claim.expr: argmax(...) is an allocator"
    small_claims "$work/small.toml" '(completed_window[local] > 3'
    run 2 "$tool" claims "$work/small.toml" --out "$work/res"
    has err "small.toml:21:37: claim.expr: expected ')'"
    small_claims "$work/small.toml"
    sed -i 's/^id = "impossible"$/id = "impossible"\nmystery = 1/' "$work/small.toml"
    run 2 "$tool" claims "$work/small.toml" --out "$work/res"
    has err "small.toml:20:11: claim.mystery: unknown key"
    small_claims "$work/small.toml"
    sed -i 's/^id = "impossible"$/id = "local-transfers-none"/' "$work/small.toml"
    run 2 "$tool" claims "$work/small.toml" --out "$work/res"
    has err "small.toml:19:6: claim.id: 'local-transfers-none' is the id of an earlier claim"
    run 2 "$tool" claims "$work/none.toml"
    has err "none.toml"
    # The sweep grammar's errors name the scenario of the claims file.
    small_claims "$work/small.toml"
    run 2 "$tool" claims "$work/small.toml" --out "$work/res" --where 'robots > 3'
    has err "small.toml: scenario all: --where 'robots > 3': 'robots' is not a varied key"
    run 2 "$tool" claims "$work/small.toml" --out "$work/res" --vary robots=x,7
    has err "small.toml: scenario all: sweep point 0 (robots=x): --set: robots:"
    [[ ! -e $work/res ]] || fail "bad --vary created the result directory"
    ;;

  vary)
    small_claims "$work/small.toml"
    run 0 "$tool" claims "$work/small.toml" --out "$work/res" --jobs 2 \
      --vary transfer.at_deadline=true,false --vary tasks.max_per_cycle=12,4
    has out "sensitivity over 4 readings"
    [[ $(head -n 1 "$work/res/claims.csv") == point,transfer.at_deadline,tasks.max_per_cycle,claim,* ]] ||
      fail "claims.csv lacks the varied keys"
    (($(wc -l <"$work/res/claims.csv") == 13)) || fail "claims.csv should have 4 x 3 rows"
    [[ $(head -n 1 "$work/res/sensitivity.csv") == "claim,reference,holds,fails,undecided,invalid,flipped_by,text" ]] ||
      fail "sensitivity.csv header"
    [[ $(sed -n 2p "$work/res/readings.csv") == 0,true,12,0,* ]] || fail "readings.csv point 0"
    [[ $(sed -n 5p "$work/res/readings.csv") == 3,false,4,2,* ]] || fail "readings.csv point 3 changes"
    # Without --vary again: the sensitivity files of the earlier reading go.
    run 0 "$tool" claims "$work/small.toml" --out "$work/res" --jobs 2
    [[ ! -e $work/res/sensitivity.csv && ! -e $work/res/readings.csv ]] ||
      fail "a stale sensitivity.csv stayed"
    ;;

  results_dir)
    run 0 "$tool" run "$baseline" --set cycles=120 --set warmup=40 --allocators local,auction \
      -r 3 --no-timing --quiet --out "$work/run"
    cat >"$work/saved.toml" <<EOF
[scenarios.saved]
results = "run"
[[claim]]
id = "auction-transfers"
expr = "transfers_succeeded[auction] > 0"
[[claim]]
id = "ratio"
expr = "transfers_succeeded[local] / transfers_failed[local] > 0"
EOF
    run 1 "$tool" claims "$work/saved.toml" --out "$work/res"
    grep -q '^0,auction-transfers,holds,3,' "$work/res/claims.csv" || fail "auction-transfers"
    grep -q '^0,ratio,invalid,' "$work/res/claims.csv" || fail "a division by zero is not invalid"
    grep -qF 'division by zero: transfers_failed[local] is 0 in replication 0' "$work/res/claims.csv" ||
      fail "the invalid claim's note"
    # --replications cannot change a result directory's runs: said, not ignored.
    run 1 "$tool" claims "$work/saved.toml" --out "$work/res" --replications 5
    has err "scenario saved reads the results in"
    has err "5 replications do not apply to it"
    run 2 "$tool" claims "$work/saved.toml" --out "$work/res" --vary robots=5,7
    has err "--vary needs scenarios that mrtasim claims runs"
    # CRLF line ends read the same; a run given twice is refused with its line.
    sed 's/$/\r/' "$work/run/runs.csv" >"$work/crlf.csv"
    mv "$work/crlf.csv" "$work/run/runs.csv"
    run 1 "$tool" claims "$work/saved.toml" --out "$work/crlf"
    cmp -s "$work/crlf/claims.csv" "$work/res/claims.csv" || fail "a CRLF runs.csv reads differently"
    tail -n 1 "$work/run/runs.csv" >>"$work/run/runs.csv"
    run 2 "$tool" claims "$work/saved.toml" --out "$work/res"
    matches err "runs.csv:8: a second row for point 0, replication 2, allocator auction"
    ;;

  interrupt)
    # SIGINT: no new run starts, those in progress finish, exit 130 and no
    # claim judged; the same command then judges every claim, reusing the
    # finished runs, and gives the claims.csv of an uninterrupted study.
    # An earlier study's verdicts in the directory must not survive as the new one's.
    small_claims "$work/small.toml"
    run 0 "$tool" claims "$work/small.toml" --out "$work/i" --jobs 2 --quiet
    small_claims "$work/long.toml"
    sed -i 's/replications = 3/replications = 60/; s/"cycles=120"/"cycles=2000"/' "$work/long.toml"
    "$tool" claims "$work/long.toml" --out "$work/i" --jobs 1 --force >"$work/out" 2>"$work/err" &
    pid=$!
    # Once the first scenario's runs have started (Ctrl-C is caught from
    # then on; a background job of a script ignores SIGINT before that).
    for _ in $(seq 1 2000); do
      grep -q 'runs to make' "$work/err" 2>/dev/null && break
      sleep 0.01
    done
    sleep 0.5
    kill -INT "$pid"
    wait "$pid"
    got=$?
    [[ $got -eq 130 ]] || fail "SIGINT: exit $got, expected 130"
    has err "stopping after the runs in progress"
    has err "no claim judged"
    [[ ! -e $work/i/claims.csv ]] || fail "an interrupted study left a claims.csv"
    # --force: scenario base still holds the earlier study's runs.
    run 0 "$tool" claims "$work/long.toml" --out "$work/i" --jobs 2 --force
    matches err "scenario (all|base): [0-9]+ runs to make, [1-9][0-9]* reused"
    run 0 "$tool" claims "$work/long.toml" --out "$work/ref" --jobs 2 --quiet
    cmp -s "$work/ref/claims.csv" "$work/i/claims.csv" || fail "the resumed claims.csv differs"
    ;;

  *)
    echo "unknown case $case_name" >&2
    exit 2
    ;;
esac
exit 0
