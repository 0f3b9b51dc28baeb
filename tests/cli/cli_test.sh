#!/usr/bin/env bash
# Command-line tests of the mrtasim tool, one case per CTest test:
#
#   cli_test.sh TOOL CASE [ARGS...]
#
# Each case checks exit codes AND messages; it prints what it saw and fails
# (exit 1) on the first mismatch. Work happens in a fresh temporary
# directory that is removed afterwards.
set -u

tool=$1
case_name=$2
shift 2
# shellcheck source=harness.sh
source "$(dirname "$0")/harness.sh"

case $case_name in
  help)
    # Global and per-command help exit 0 and print the usage.
    run 0 "$tool" --help
    has out "usage: mrtasim <command> [options]"
    has out "plugins"
    run 0 "$tool" run --help
    has out "usage: mrtasim run SCENARIO"
    has out "--no-timing"
    has out "--in-process"
    ;;

  version)
    # --version names the tool version and the policy ABI it speaks.
    run 0 "$tool" --version
    matches out '^mrtasim [0-9]+\.[0-9]+\.[0-9]+ \(policy ABI [0-9]+\)$'
    ;;

  usage_errors)
    # No command, `run` without a scenario and an unknown command are bad
    # input (exit 2) with a message pointing at the usage.
    run 2 "$tool"
    has out "usage: mrtasim <command>"
    run 2 "$tool" run
    has err "mrtasim run: the option '--scenario' is required"
    has err "see 'mrtasim run --help'"
    run 2 "$tool" frobnicate
    has err "unknown command 'frobnicate'"
    run 2 "$tool" run "$baseline" --no-such-option
    has err "--no-such-option"
    ;;

  check_baseline)
    # The published baseline validates, with its plugins.
    run 0 "$tool" check "$baseline"
    has out "baseline.toml: ok (7 robots, 3 areas, 800 cycles, allocators: local, auction, pauction, central, dqn)"
    ;;

  bad)
    # A bad scenario: check and run both exit 2 with the message given in the
    # file's "# expect:" line (file:line:col: key: reason), and run writes
    # nothing into --out.
    file=$1
    expect=$(sed -n 's/^# expect: //p' "$file")
    [[ -n $expect ]] || fail "$file has no '# expect:' line"
    cd "$(dirname "$file")" || fail "cannot cd"
    name=$(basename "$file")
    run 2 "$tool" check "$name"
    has err "mrtasim: $expect"
    run 2 "$tool" run "$name" --out "$work/results"
    has err "mrtasim: $expect"
    [[ ! -e $work/results ]] || fail "run wrote $work/results for bad input"
    ;;

  set_invalid)
    # Bad --set overrides are bad input naming --set; nothing is written.
    run 2 "$tool" check "$baseline" --set robots=abc
    has err "mrtasim: --set: robots: expected a count or a table, got a string"
    run 2 "$tool" check "$baseline" --set robots
    has err "--set robots: expected KEY=VALUE"
    run 2 "$tool" run "$baseline" --set cycles=0 --out "$work/results"
    has err "mrtasim: --set: cycles: 0 is out of range"
    [[ ! -e $work/results ]] || fail "run wrote $work/results for a bad --set"
    # A valid override is applied.
    run 0 "$tool" check "$baseline" --set robots=3 --set cycles=50 --set warmup=10
    has out "ok (3 robots, 3 areas, 50 cycles"
    ;;

  trace_roundtrip)
    # `trace` writes the environment trace; a scenario reading it back with
    # `trace = "..."` gives the same results as generating it.
    run 0 "$tool" trace "$baseline" --out "$work/trace.csv"
    [[ -s $work/trace.csv ]] || fail "no trace written"
    head -n 1 "$work/trace.csv" | grep -q '^# mrtasim trace' || fail "trace has no version line"
    { echo 'trace = "trace.csv"'; cat "$baseline"; } >"$work/replay.toml"
    run 0 "$tool" check "$work/replay.toml"
    classic=(--allocators local,auction,pauction,central --replications 1 --no-timing --quiet)
    run 0 "$tool" run "$baseline" "${classic[@]}" --out "$work/generated"
    run 0 "$tool" run "$work/replay.toml" "${classic[@]}" --out "$work/replayed"
    [[ ! -s $work/out ]] || fail "--quiet printed something"
    cmp "$work/generated/summary.json" "$work/replayed/summary.json" ||
      fail "summary.json differs between generated and replayed trace"
    cmp "$work/generated/cycles.csv" "$work/replayed/cycles.csv" ||
      fail "cycles.csv differs between generated and replayed trace"
    # The trace goes to standard output without --out, byte for byte.
    "$tool" trace "$baseline" >"$work/stdout.csv" || fail "trace to stdout failed"
    cmp "$work/trace.csv" "$work/stdout.csv" || fail "trace --out and stdout differ"
    ;;

  determinism)
    # Two runs without timing are byte-identical; another seed is not. The
    # whole baseline for the classic allocators, a shortened one for dqn
    # (whose full run is slow under the sanitizers).
    classic=(--allocators local,auction,pauction,central --replications 3 --no-timing)
    run 0 "$tool" run "$baseline" "${classic[@]}" --out "$work/a"
    has out "wrote "
    run 0 "$tool" run "$baseline" "${classic[@]}" --out "$work/b"
    learner=(--allocators dqn --set cycles=150 --set warmup=50 --replications 2 --no-timing -q)
    run 0 "$tool" run "$baseline" "${learner[@]}" --out "$work/dqn_a"
    run 0 "$tool" run "$baseline" "${learner[@]}" --out "$work/dqn_b"
    for f in summary.json cycles.csv; do
      [[ -s $work/a/$f && -s $work/dqn_a/$f ]] || fail "run wrote no $f"
      cmp "$work/a/$f" "$work/b/$f" || fail "$f differs between two identical runs"
      cmp "$work/dqn_a/$f" "$work/dqn_b/$f" || fail "dqn: $f differs between two identical runs"
    done
    run 0 "$tool" run "$baseline" "${classic[@]}" --seed 2 --out "$work/c"
    if cmp -s "$work/a/cycles.csv" "$work/c/cycles.csv"; then
      fail "cycles.csv is the same for seeds 1 and 2"
    fi
    ;;

  plugins)
    # The listing shows `local` with its version and the host's ABI version.
    run 0 "$tool" --version
    abi=$(sed -n 's/.*(policy ABI \([0-9]*\)).*/\1/p' "$work/out")
    run 0 "$tool" plugins
    matches out "^local [^ ]+ \\(ABI $abi\\) — "
    has out "capabilities: robot turn"
    ;;

  replications)
    # N replications: runs.csv has a row per (replication, allocator),
    # aggregate.csv one per (allocator, metric), paired.csv one per
    # (pair, metric); summary.json and cycles.csv keep replication 0 and add
    # the aggregate; cycles_all.csv has every replication.
    small=(--allocators local,auction,pauction,central --set cycles=60 --set warmup=10 --no-timing)
    run 0 "$tool" run "$baseline" "${small[@]}" --replications 3 --jobs 2 --out "$work/r3"
    has out "3 replications from seed 1; mean ± 95% CI half width"
    has out "local - auction"
    header="scenario,seed,replication,mrtasim_version,allocator,arrived,completed,failed,pending_at_end,completed_1,completed_2,completed_3,failed_1,failed_2,failed_3,completed_window,failed_window,cpu_payload,cpu_overhead,mem_payload,mem_overhead,transfers_succeeded,transfers_failed,own_wins,preemptions,messages,invalid_actions,decision_mean_us,decision_p99_us"
    [[ $(head -n 1 "$work/r3/runs.csv") == "$header" ]] || fail "runs.csv header: $(head -n 1 "$work/r3/runs.csv")"
    [[ $(wc -l <"$work/r3/runs.csv") -eq 13 ]] || fail "runs.csv has $(wc -l <"$work/r3/runs.csv") lines, expected 1 + 3 x 4"
    # (replication, allocator) in list order; replication 0 has the scenario's
    # seed, the others derived seeds that differ from it and each other.
    order=$(tail -n +2 "$work/r3/runs.csv" | cut -d, -f3,5 | tr '\n' ' ')
    [[ $order == "0,local 0,auction 0,pauction 0,central 1,local 1,auction 1,pauction 1,central 2,local 2,auction 2,pauction 2,central " ]] ||
      fail "runs.csv order: $order"
    seeds=$(tail -n +2 "$work/r3/runs.csv" | cut -d, -f2 | uniq | tr '\n' ' ')
    [[ $seeds =~ ^1\ ([0-9]+)\ ([0-9]+)\ $ && ${BASH_REMATCH[1]} != 1 && ${BASH_REMATCH[1]} != "${BASH_REMATCH[2]}" ]] ||
      fail "replication seeds: $seeds"
    [[ $(head -n 1 "$work/r3/aggregate.csv") == "scenario,allocator,metric,n,mean,sd,ci95_low,ci95_high" ]] ||
      fail "aggregate.csv header"
    [[ $(wc -l <"$work/r3/aggregate.csv") -eq 97 ]] || fail "aggregate.csv: expected 1 + 4 x 24 lines"
    [[ $(head -n 1 "$work/r3/paired.csv") == "scenario,allocator_a,allocator_b,metric,n,mean_diff,sd_diff,ci95_low,ci95_high,welch_ci95_low,welch_ci95_high" ]] ||
      fail "paired.csv header"
    [[ $(wc -l <"$work/r3/paired.csv") -eq 145 ]] || fail "paired.csv: expected 1 + 6 x 24 lines"
    # The aggregate is the mean of the runs: local's completed_window (column 16).
    want=$(awk -F, '$5 == "local" {s += $16; n++} END {printf "3,%.6f", s / n}' "$work/r3/runs.csv")
    got=$(awk -F, '$2 == "local" && $3 == "completed_window" {print $4 "," $5}' "$work/r3/aggregate.csv")
    [[ $got == "$want" ]] || fail "aggregate of local completed_window is $got, runs.csv gives $want"
    # Paired difference local - auction of completed_window: mean of the differences.
    want=$(awk -F, '$5 == "local" {a[$3] = $16} $5 == "auction" {b[$3] = $16}
      END {for (r in a) s += a[r] - b[r]; printf "3,%.6f", s / 3}' "$work/r3/runs.csv")
    got=$(awk -F, '$2 == "local" && $3 == "auction" && $4 == "completed_window" {print $5 "," $6}' "$work/r3/paired.csv")
    [[ $got == "$want" ]] || fail "paired local - auction completed_window is $got, runs.csv gives $want"
    # Untimed runs have no decision-time values.
    grep -q '^baseline,local,decision_mean_us,0,,,,$' "$work/r3/aggregate.csv" ||
      fail "aggregate.csv has decision times of an untimed run"
    for key in '"replications": 3,' '"aggregate": {' '"paired": {' '"completed_window": {"n": 3, "mean": '; do
      grep -qF -- "$key" "$work/r3/summary.json" || fail "summary.json lacks $key"
    done
    # Replication 0 is exactly the plain run: cycles.csv and its rows of
    # runs.csv and cycles_all.csv.
    run 0 "$tool" run "$baseline" "${small[@]}" --replications 1 --out "$work/r1"
    cmp "$work/r1/cycles.csv" "$work/r3/cycles.csv" || fail "cycles.csv differs from the single run"
    [[ ! -e $work/r1/cycles_all.csv ]] || fail "a single replication wrote cycles_all.csv"
    if grep -q '"aggregate"' "$work/r1/summary.json"; then fail "a single run has an aggregate block"; fi
    cmp <(head -n 5 "$work/r1/runs.csv") <(head -n 5 "$work/r3/runs.csv") ||
      fail "replication 0 of runs.csv differs from the single run"
    [[ $(wc -l <"$work/r3/cycles_all.csv") -eq $((1 + 3 * 4 * 60)) ]] || fail "cycles_all.csv: expected 1 + 3 x 4 x 60 lines"
    cmp <(grep '^0,' "$work/r3/cycles_all.csv" | cut -d, -f2-) <(tail -n +2 "$work/r3/cycles.csv") ||
      fail "replication 0 of cycles_all.csv differs from cycles.csv"
    # The scenario key gives the same; --replications overrides it.
    sed 's/^replications = 30$/replications = 3/' "$baseline" >"$work/three.toml"
    run 0 "$tool" run "$work/three.toml" "${small[@]}" --quiet --out "$work/key"
    [[ ! -s $work/out && ! -s $work/err ]] || fail "--quiet printed something"
    cmp "$work/r3/runs.csv" "$work/key/runs.csv" || fail "replications = 3 differs from --replications 3"
    run 0 "$tool" run "$work/three.toml" "${small[@]}" --replications 2 --quiet --out "$work/two"
    [[ $(wc -l <"$work/two/runs.csv") -eq 9 ]] || fail "--replications 2 did not override the key"
    ;;

  jobs_invariance)
    # The results do not depend on the number of threads.
    # dqn included: its learners must not share state across threads.
    small=(--set cycles=60 --set warmup=20 --no-timing --quiet --replications 4)
    run 0 "$tool" run "$baseline" "${small[@]}" --jobs 1 --out "$work/j1"
    run 0 "$tool" run "$baseline" "${small[@]}" --jobs 2 --out "$work/j2"
    run 0 "$tool" run "$baseline" "${small[@]}" --jobs 5 --out "$work/j5"
    for f in runs.csv aggregate.csv paired.csv summary.json cycles.csv cycles_all.csv; do
      [[ -s $work/j1/$f ]] || fail "no $f written"
      cmp "$work/j1/$f" "$work/j2/$f" || fail "$f differs between --jobs 1 and --jobs 2"
      cmp "$work/j1/$f" "$work/j5/$f" || fail "$f differs between --jobs 1 and --jobs 5"
    done
    ;;

  replications_bad)
    # Zero replications (option or key) and zero jobs are bad input naming
    # the option or key; nothing is written.
    run 2 "$tool" run "$baseline" --replications 0 --out "$work/results"
    has err "mrtasim: --replications: 0 is out of range (must be >= 1)"
    run 2 "$tool" run "$baseline" --jobs 0 --out "$work/results"
    has err "mrtasim: --jobs: 0 is out of range (must be >= 1)"
    sed 's/^replications = 30$/replications = 0/' "$baseline" >"$work/zero.toml"
    line=$(grep -n '^replications = 0$' "$work/zero.toml" | cut -d: -f1)
    [[ -n $line ]] || fail "the baseline scenario has no 'replications = 30' line to change"
    run 2 "$tool" run "$work/zero.toml" --out "$work/results"
    has err "zero.toml:$line:16: replications: 0 is out of range (must be >= 1)"
    run 2 "$tool" check "$work/zero.toml"
    has err "zero.toml:$line:16: replications: 0 is out of range (must be >= 1)"
    sed 's/^replications = 30$/replications = "three"/' "$baseline" >"$work/text.toml"
    run 2 "$tool" check "$work/text.toml"
    has err "text.toml:$line:16: replications: expected an integer, got a string"
    [[ ! -e $work/results ]] || fail "a bad replication count wrote $work/results"
    ;;

  run_failed)
    # A plugin that reports an error: exit 1 with its message on stderr; the
    # other allocators' results are still written.
    plugin=$1
    failing_scenario "$plugin" "$work/failing.toml"
    run 1 "$tool" run "$work/failing.toml" --no-timing --out "$work/results"
    has err "mrtasim: allocator 'failing' at cycle 3: robot_turn failed: failing fixture: deliberate error at cycle 3"
    [[ -s $work/results/summary.json ]] || fail "no summary.json after a failed allocator"
    grep -q '"local"' "$work/results/summary.json" || fail "summary.json lacks local's results"
    ;;

  run_crash)
    # A plugin that crashes, aborts or calls exit() fails its own run: exit
    # 1, the message names the signal (or exit), the allocator, the cycle and
    # the robot, and the other allocators' results are written, the same as
    # those of a run without the broken one.
    plugin=$1
    crash_reference "$work/reference.toml"
    run 0 "$tool" run "$work/reference.toml" --no-timing --out "$work/reference"
    ref=$work/reference
    for entry in "segv:robot_turn of robot 1 crashed: SIGSEGV (segmentation fault)" \
      "abort:robot_turn of robot 1 crashed: SIGABRT (aborted)" \
      "exit0:robot_turn of robot 1 called exit(0)" \
      "exit3:robot_turn of robot 1 called exit(3)"; do
      how=${entry%%:*}
      crash_scenario "$plugin" "$how" "$work/$how.toml"
      run 1 "$tool" run "$work/$how.toml" --no-timing --out "$work/$how"
      has err "mrtasim: allocator 'crash' at cycle 5: ${entry#*:} (to debug it: --in-process"
      got=$work/$how
      for f in cycles.csv runs.csv; do
        cmp -s "$ref/$f" "$got/$f" || fail "$how: $f differs from the run without crash"
      done
      for f in aggregate.csv paired.csv; do
        diff <(grep -v ',crash,' "$got/$f") "$ref/$f" >/dev/null ||
          fail "$how: $f (without crash's rows) differs from the run without crash"
      done
      # summary.json: the same, and crash under "errors".
      lines=$(wc -l <"$ref/summary.json")
      diff <(sed '$d' "$ref/summary.json") \
        <(head -n $((lines - 1)) "$got/summary.json" | sed '$s/},$/}/') >/dev/null ||
        fail "$how: summary.json differs from the run without crash"
      grep -qF '"crash": "allocator '"'crash'"' at cycle 5: robot_turn of robot 1' "$got/summary.json" ||
        fail "$how: summary.json does not list crash's error"
    done
    # A crash in `answer` names the robot answering and the one offering.
    crash_scenario "$plugin" answer_segv "$work/answer.toml"
    run 1 "$tool" run "$work/answer.toml" --no-timing --out "$work/answer"
    matches err "^mrtasim: allocator 'crash' at cycle [0-9]+: answer of robot 1 to an offer of robot [02] crashed: SIGSEGV \(segmentation fault\)"
    cmp -s "$ref/runs.csv" "$work/answer/runs.csv" || fail "answer: runs.csv differs"
    # With replications, the failing replication is named too.
    run 1 "$tool" run "$work/segv.toml" --no-timing -r 2 -j 2 --out "$work/replicated"
    has err "mrtasim: replication 1 (seed "
    has err "): allocator 'crash' at cycle 5: robot_turn of robot 1 crashed: SIGSEGV"
    [[ $(grep -c ',local,' "$work/replicated/runs.csv") -eq 2 ]] || fail "local's runs are missing"
    ;;

  run_in_process)
    # --in-process runs in mrtasim's own process, as before: a plugin's
    # abort() ends mrtasim (SIGABRT, 128 + 6) and nothing is written.
    plugin=$1
    crash_scenario "$plugin" abort "$work/abort.toml"
    run 134 "$tool" run "$work/abort.toml" --no-timing --in-process --out "$work/results"
    [[ ! -e $work/results/summary.json ]] || fail "a run that died wrote summary.json"
    ;;

  isolation_identical)
    # A run in child processes gives the bytes of one in mrtasim's own
    # process, every file, whatever --jobs.
    run 0 "$tool" run "$baseline" --no-timing -q -r 2 -j 2 --out "$work/child"
    run 0 "$tool" run "$baseline" --no-timing -q -r 2 -j 1 --in-process --out "$work/inside"
    for f in "$work/inside"/*; do
      cmp -s "$f" "$work/child/${f##*/}" || fail "${f##*/} differs with --in-process"
    done
    [[ $(ls "$work/child" | wc -l) -eq $(ls "$work/inside" | wc -l) ]] ||
      fail "not the same files with --in-process"
    ;;

  invalid_actions)
    # Refused requests do not fail a run, but the tool warns about them.
    plugin=$1
    cat >"$work/impossible.toml" <<EOF
cycles = 10
warmup = 0
robots = 2
allocators = ["impossible"]
[impossible]
plugin = "$plugin"
EOF
    run 0 "$tool" run "$work/impossible.toml" --no-timing --out "$work/results"
    matches out "^warning: allocator 'impossible' made [1-9][0-9]* requests the host refused$"
    ;;

  plugin_errors)
    # Broken plugins are bad input at load time (exit 2), naming file and reason.
    fixtures=$1
    suffix=$2
    for entry in "wrong_abi:built for policy ABI version 99" \
      "no_entry:no entry point 'mrta_policy_entry'" \
      "garbage:cannot load the library" \
      "small_table:policy table of 8 bytes is smaller than the"; do
      name=${entry%%:*}
      cat >"$work/broken.toml" <<EOF
cycles = 10
warmup = 0
allocators = ["b"]
[b]
plugin = "$fixtures/mrta_$name$suffix"
EOF
      run 2 "$tool" check "$work/broken.toml"
      has err "broken.toml:5:10: b.plugin: $fixtures/mrta_$name$suffix: ${entry#*:}"
    done
    # `plugins` lists what it finds on MRTASIM_PLUGIN_PATH, broken ones as unusable.
    MRTASIM_PLUGIN_PATH=$fixtures run 0 "$tool" plugins
    has out "unusable: $fixtures/mrta_wrong_abi$suffix: built for policy ABI version 99"
    matches out "^params 2\\.5 \\(ABI [0-9]+\\) — echoes its parameters$"
    has out "  count (int, default 3): an integer"
    ;;

  external_plugin)
    # Install this build into a temporary prefix, build the out-of-tree
    # plugin against the installed package only, and run the installed tool.
    build_dir=$1
    cmake=$2
    generator=$3
    cxx=$4
    prefix=$work/prefix
    run 0 "$cmake" --install "$build_dir" --prefix "$prefix"
    installed=$prefix/bin/mrtasim
    [[ -x $installed ]] || fail "no installed mrtasim at $installed"
    [[ -f $prefix/include/mrta/policy.h && -f $prefix/include/mrta/policy.hpp ]] ||
      fail "policy headers not installed"
    run 0 "$cmake" -S "$root/tests/external_plugin" -B "$work/ext" -G "$generator" \
      -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$prefix"
    run 0 "$cmake" --build "$work/ext"
    plugin=$work/ext/mrta_external.so
    [[ -f $plugin ]] || fail "the external build made no $plugin"
    # Only the entry point is exported.
    if command -v nm >/dev/null; then
      exported=$(nm -D --defined-only "$plugin" | awk '$2 ~ /^[TDBRVW]$/ {print $3}' | sort -u)
      [[ $exported == mrta_policy_entry ]] || fail "exports more than the entry point: $exported"
    fi
    cat >"$work/external.toml" <<EOF
name = "external"
cycles = 40
warmup = 10
robots = 4
allocators = ["local", "ext"]
[ext]
plugin = "$plugin"
largest_first = true
EOF
    # The installed tool finds `local` in <prefix>/lib/mrtasim/plugins.
    run 0 "$installed" check "$work/external.toml"
    has out "ok (4 robots, 3 areas, 40 cycles, allocators: local, ext)"
    run 0 "$installed" run "$work/external.toml" --no-timing --out "$work/results"
    has out "ext"
    grep -q '"ext"' "$work/results/summary.json" || fail "summary.json lacks the ext results"
    # A wrongly typed parameter of the external plugin is caught by the host.
    sed -i 's/largest_first = true/largest_first = 1/' "$work/external.toml"
    run 2 "$installed" check "$work/external.toml"
    has err "external.toml:8:17: ext.largest_first: expected a boolean"
    MRTASIM_PLUGIN_PATH=$work/ext run 0 "$installed" plugins
    matches out "^local "
    matches out "^external 0\\.1 \\(ABI [0-9]+\\) — smallest tasks first$"
    ;;

  report)
    # `mrtasim report DIR` draws the figures and index.html of a run, and a
    # missing directory is bad input (exit 2) named in the message.
    python=${MRTASIM_PYTHON:-/usr/bin/python3}
    if ! "$python" -c 'import matplotlib' 2>/dev/null; then
      echo "skipped: $python has no matplotlib (python3-matplotlib)"
      exit 77
    fi
    run 0 "$tool" run "$baseline" --allocators local,auction --replications 1 --set cycles=60 --set warmup=10 \
      --no-timing --quiet --out "$work/results"
    [[ -f $work/results/scenario.toml ]] || fail "run did not copy the scenario"
    has_file() { [[ -s $work/results/$1 ]] || fail "report did not write $1"; }
    run 0 "$tool" report "$work/results"
    for figure in completed failed load transfers_time learning; do
      has_file "$figure.png"
      has_file "$figure.svg"
    done
    has_file index.html
    grep -q 'completed.png' "$work/results/index.html" || fail "index.html lacks the figures"
    run 2 "$tool" report "$work/nowhere"
    has err "nowhere"
    ;;

  *)
    fail "unknown case '$case_name'"
    ;;
esac
echo "ok [$case_name]"
