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
    # A bad scenario: check, run, trace and sweep all exit 2 with the message
    # given in the file's "# expect:" line (file:line:col: key: reason; sweep
    # names the point first), and none writes anything into --out.
    file=$1
    expect=$(sed -n 's/^# expect: //p' "$file")
    [[ -n $expect ]] || fail "$file has no '# expect:' line"
    cd "$(dirname "$file")" || fail "cannot cd"
    name=$(basename "$file")
    run 2 "$tool" check "$name"
    has err "mrtasim: $expect"
    run 2 "$tool" run "$name" --out "$work/results"
    has err "mrtasim: $expect"
    run 2 "$tool" trace "$name" --out "$work/results"
    has err "mrtasim: $expect"
    run 2 "$tool" sweep "$name" --vary seed=1,2 --out "$work/results"
    has err "$expect"
    [[ ! -e $work/results ]] || fail "a command wrote $work/results for bad input"
    ;;

  mobility)
    # scenarios/mobility.toml validates (its areas are the 2 x 2 grid's 4
    # cells); `trace` refuses it (trace files carry no positions); runs with
    # hold_range on and off keep the invariants, and the same seed gives the
    # same results twice (the positions come from their own stream).
    mobility=$root/scenarios/mobility.toml
    run 0 "$tool" check "$mobility"
    has out "mobility.toml: ok (20 robots, 4 areas, 800 cycles"
    run 2 "$tool" trace "$mobility" --out "$work/trace.csv"
    has err "mobility.enabled: a trace file carries no positions"
    [[ ! -e $work/trace.csv ]] || fail "trace wrote a file with mobility on"
    for hold in false true; do
      for n in 1 2; do
        run 0 "$tool" run "$mobility" -r 2 --no-timing -q --check-invariants --set cycles=200 \
          --set warmup=50 --set mobility.hold_range=$hold --out "$work/m$n"
      done
      diff -r "$work/m1" "$work/m2" >/dev/null || fail "two runs with hold_range=$hold differ"
      rm -rf "$work/m1" "$work/m2"
    done
    run 0 "$tool" run "$mobility" -r 1 --no-timing -q --set cycles=100 --set warmup=0 \
      --set 'transfer.range="12.5 m"' --allocators auction --out "$work/r"
    ;;

  allocator_names)
    # An allocator named like a scenario key or section is bad input for
    # every command (it used to crash them), from the file or --allocators.
    echo 'allocators = ["allocators"]' >"$work/one.toml"
    for command in check "run --out $work/results" "trace --out $work/results" \
      "sweep --vary seed=1,2 --out $work/results"; do
      # shellcheck disable=SC2086
      run 2 "$tool" $command "$work/one.toml"
      has err "one.toml:1:15: allocators: 'allocators' is a key of the scenario, not an allocator name"
    done
    run 2 "$tool" check "$baseline" --allocators local,seed
    has err "mrtasim: --set: allocators: 'seed' is a key of the scenario, not an allocator name"
    run 2 "$tool" run "$baseline" --allocators robots --out "$work/results"
    has err "'robots' is a key of the scenario"
    [[ ! -e $work/results ]] || fail "a refused allocator name wrote $work/results"
    # A name with a quote reaches the scenario as that name.
    run 2 "$tool" check "$baseline" --allocators 'lo"cal'
    has err "no plugin 'lo\"cal' found"
    ;;

  input_files)
    # A scenario or trace file that is not a regular file is bad input for
    # every command, naming the file (`check .` said ok, `check /dev/zero`
    # never ended); an oversized one (sparse here) is refused unread.
    mkfifo "$work/fifo.toml" || fail "cannot make a FIFO"
    truncate -s 65M "$work/big.toml" || fail "cannot make a sparse file"
    for entry in ".:a directory" "/dev/zero:a character device" "$work/fifo.toml:a FIFO"; do
      file=${entry%%:*}
      for command in check "run --out $work/results" "trace --out $work/results" \
        "sweep --vary seed=1,2 --out $work/results"; do
        # shellcheck disable=SC2086
        run 2 timeout 60 "$tool" $command "$file"
        has err "mrtasim: $file: the scenario file is ${entry#*:}, not a regular file"
      done
    done
    run 2 "$tool" check "$work/big.toml"
    has err "big.toml: the scenario file is 68157440 bytes, more than the limit of 64 MiB"
    { echo 'trace = "."'; echo 'cycles = 10'; echo 'warmup = 0'; } >"$work/dirtrace.toml"
    for command in check "run --out $work/results" "trace --out $work/results"; do
      # shellcheck disable=SC2086
      run 2 timeout 60 "$tool" $command "$work/dirtrace.toml"
      has err "mrtasim: $work/.: the trace file is a directory, not a regular file"
    done
    [[ ! -e $work/results ]] || fail "a refused input file wrote $work/results"
    ;;

  seeds)
    # Replication seeds are 64-bit; one from 2^63 up (they used to be
    # refused) reruns that replication alone with --seed, is written by
    # `trace --seed`, and goes through a sweep and its manifest.
    small=(--allocators local,auction --set cycles=40 --set warmup=5 --no-timing --quiet)
    run 0 "$tool" run "$baseline" "${small[@]}" -r 4 --out "$work/r4"
    small+=(-r 1)
    big=
    while IFS=, read -r seed replication; do
      if [[ ${#seed} -eq 20 || (${#seed} -eq 19 && $seed > 9223372036854775807) ]]; then
        big=$seed
        big_replication=$replication
        break
      fi
    done < <(tail -n +2 "$work/r4/runs.csv" | cut -d, -f2,3)
    [[ -n $big ]] || fail "no replication seed >= 2^63 in runs.csv (the test needs one)"
    run 0 "$tool" run "$baseline" "${small[@]}" --seed "$big" --out "$work/alone"
    # The same rows, but for the replication column.
    cmp <(awk -F, -v r="$big_replication" '$3 == r' "$work/r4/runs.csv" | cut -d, -f1,2,4-) \
      <(tail -n +2 "$work/alone/runs.csv" | cut -d, -f1,2,4-) ||
      fail "--seed $big does not rerun replication $big_replication"
    grep -qF "\"seed\": $big," "$work/alone/summary.json" || fail "summary.json lacks seed $big"
    run 0 "$tool" trace "$baseline" --set cycles=40 --set warmup=5 --seed "$big" --out "$work/big.csv"
    { echo 'trace = "big.csv"'; cat "$baseline"; } >"$work/replay.toml"
    run 0 "$tool" run "$work/replay.toml" "${small[@]}" --seed "$big" --out "$work/replayed"
    cmp "$work/alone/cycles.csv" "$work/replayed/cycles.csv" ||
      fail "the trace written with --seed $big does not replay its run"
    # The same seed from the file (a decimal string) and from --set.
    sed "s/^seed = 1\$/seed = \"$big\"/" "$baseline" >"$work/string.toml"
    grep -q "^seed = \"$big\"$" "$work/string.toml" || fail "the baseline has no 'seed = 1' line"
    run 0 "$tool" run "$work/string.toml" "${small[@]}" --out "$work/string"
    cmp "$work/alone/runs.csv" "$work/string/runs.csv" || fail "seed = \"$big\" differs from --seed"
    run 0 "$tool" run "$baseline" "${small[@]}" --set "seed=$big" --out "$work/set"
    cmp "$work/alone/runs.csv" "$work/set/runs.csv" || fail "--set seed=$big differs from --seed"
    # A sweep over it, and its manifest read back by --collect.
    run 0 "$tool" sweep "$baseline" --allocators local,auction --set cycles=40 --set warmup=5 \
      --quiet -r 1 --vary "seed=1,$big" --out "$work/sweep"
    grep -q "^baseline,1,$big,0,$big,[^,]*,local," "$work/sweep/runs.csv" || fail "sweep runs.csv lacks seed $big"
    cp "$work/sweep/runs.csv" "$work/sweep_runs.csv"
    run 0 "$tool" sweep --collect "$work/sweep" --quiet
    cmp "$work/sweep/runs.csv" "$work/sweep_runs.csv" || fail "--collect changed runs.csv"
    # Negative and too large seeds stay refused, wherever they come from.
    run 2 "$tool" check "$baseline" --seed -1
    has err "mrtasim: --seed -1: expected an integer 0..18446744073709551615"
    run 2 "$tool" check "$baseline" --seed 18446744073709551616
    has err "--seed 18446744073709551616: expected an integer 0..18446744073709551615"
    run 2 "$tool" check "$baseline" --set seed=-1
    has err "mrtasim: --set: seed: -1 is out of range (must be >= 0)"
    run 2 "$tool" check "$baseline" --set seed=18446744073709551616
    has err "mrtasim: --set: seed: '18446744073709551616' is not a decimal integer 0..18446744073709551615"
    ;;

  names)
    # `name = "../x"` put the default result directory outside results/:
    # refused, and nothing is made, by run or sweep.
    mkdir "$work/here"
    cd "$work/here" || fail "cannot cd"
    { echo 'name = "../x"'; echo 'cycles = 10'; echo 'warmup = 0'; } >"$work/here/up.toml"
    run 2 "$tool" run up.toml
    has err "mrtasim: up.toml:1:8: name: '../x' contains a path separator"
    run 2 "$tool" sweep up.toml --vary seed=1,2
    has err "up.toml:1:8: name: '../x' contains a path separator"
    [[ ! -e $work/here/results && ! -e $work/x && ! -e $work/x-sweep ]] || fail "a refused name made a directory"
    run 2 "$tool" run "$baseline" --set name=.. --out "$work/results"
    has err "mrtasim: --set: name: '..' is not a directory name"
    # A carriage return in a name is refused (it broke runs.csv).
    run 2 "$tool" check "$baseline" --set "name=\"a\\rb\""
    has err "mrtasim: --set: name: 'a\\x0Db' contains a control character (U+000D)"
    [[ ! -e $work/results ]] || fail "a refused name wrote $work/results"
    ;;

  unlisted_tables)
    # The table of an allocator left out by --allocators is still checked
    # (by every command), and one naming its plugin is accepted unlisted.
    run 2 "$tool" check "$baseline" --allocators local --set dqn.learn=3
    has err "mrtasim: --set: dqn.learn: expected a boolean"
    run 2 "$tool" run "$baseline" --allocators local --set dqn.speed=1 --out "$work/results"
    has err "mrtasim: --set: dqn.speed: unknown parameter of allocator 'dqn'"
    run 2 "$tool" trace "$baseline" --allocators local --set dqn.learn=3 --out "$work/results"
    has err "mrtasim: --set: dqn.learn: expected a boolean"
    run 2 "$tool" sweep "$baseline" --allocators local --set dqn.learn=3 --vary seed=1,2 --out "$work/results"
    has err "--set: dqn.learn: expected a boolean"
    [[ ! -e $work/results ]] || fail "a bad unlisted table wrote $work/results"
    { echo 'allocators = ["local", "fast"]'; echo '[fast]'; echo 'plugin = "local"'; } >"$work/fast.toml"
    run 0 "$tool" check "$work/fast.toml" --allocators local
    has out "allocators: local)"
    echo 'speed = 2' >>"$work/fast.toml"
    run 2 "$tool" check "$work/fast.toml" --allocators local
    has err "fast.toml:4:9: fast.speed: unknown parameter of allocator 'local'"
    ;;

  memory)
    # Sizes that pass every range check but would exhaust the memory are bad
    # input naming the key, what the run would need and the limit; nothing
    # is written and no result directory is made (cycles = 1e9 ended in
    # std::bad_alloc and left an empty folder; replications = 1e12 grew
    # until the machine ran out).
    mkdir "$work/here"
    cd "$work/here" || fail "cannot cd"
    printf 'name = "huge"\ncycles = 1000000000\n' >huge.toml
    for command in check run trace "sweep --vary seed=1,2"; do
      # shellcheck disable=SC2086
      run 2 "$tool" $command huge.toml
      matches err "^mrtasim: (sweep point 0 \(seed=1\): )?huge.toml:2:10: cycles: 1000000000 would make the (run|trace|sweep) need about [0-9.]+ [KMGTPE]iB of memory, more than the limit of [0-9.]+ [KMGTPE]iB \(--max-memory\)$"
    done
    printf 'name = "many"\nreplications = 1000000000000\n' >many.toml
    run 2 "$tool" run many.toml
    matches err "^mrtasim: many.toml:2:16: replications: 1000000000000 would make the run need about [0-9.]+ PiB"
    run 2 "$tool" run "$baseline" --replications 1000000000000 --allocators local
    has err "mrtasim: --replications: replications: 1000000000000 would make the run need about"
    [[ ! -e $work/here/results ]] || fail "a refused run made $work/here/results"
    # --max-memory sets the limit.
    run 2 "$tool" run "$baseline" --max-memory 1M --out "$work/results"
    matches err "baseline.toml:11:16: replications: 30 would make the run need about [0-9.]+ MiB of memory, more than the limit of 1 MiB \(--max-memory\)$"
    run 2 "$tool" run "$baseline" --max-memory lots --out "$work/results"
    has err "--max-memory lots: expected a size such as 8G, 512M or 1048576 (bytes)"
    [[ ! -e $work/results ]] || fail "a refused run wrote $work/results"
    run 0 "$tool" run "$baseline" --allocators local -r 2 --set cycles=50 --set warmup=5 \
      --max-memory 64M -q --out "$work/results"
    # Out of memory all the same (an address-space limit below the estimate
    # that passed): exit 2, and the directory it made is removed again.
    if ! ldd "$tool" 2>/dev/null | grep -q libasan; then
      (ulimit -v 400000 && exec "$tool" run huge.toml --allocators local --set cycles=30000000 \
        --max-memory 1T --out "$work/nested/out") >"$work/out" 2>"$work/err"
      [[ $? -eq 3 ]] || fail "running out of memory did not exit 3"
      has err "mrtasim: out of memory"
      [[ ! -e $work/nested ]] || fail "running out of memory left $work/nested"
    fi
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

  gpu)
    # scenarios/gpu.toml (docs/model.md, "Heterogeneous processors"): its
    # trace is the one of the same scenario without the GPU keys, byte for
    # byte (a trace carries no GPU columns); read back, it gives the run of
    # the generated trace (its type column finds the GPU needs); and the
    # run keeps every invariant, the GPU's among them.
    gpu=$root/scenarios/gpu.toml
    sed -e '/^gpu/d' -e 's/, gpu = [^}]*}/}/' "$gpu" >"$work/nogpu.toml"
    grep -Eq '^[^#]*(gpu =|gpu_)' "$work/nogpu.toml" && fail "the GPU keys were not all taken out"
    short=(--set cycles=300 --set warmup=50)
    run 0 "$tool" trace "$gpu" "${short[@]}" --out "$work/gpu.csv"
    run 0 "$tool" trace "$work/nogpu.toml" "${short[@]}" --out "$work/nogpu.csv"
    cmp "$work/gpu.csv" "$work/nogpu.csv" || fail "the GPU keys changed the trace"
    { echo 'trace = "gpu.csv"'; cat "$gpu"; } >"$work/replay.toml"
    classic=(--allocators local,auction,pauction,central --replications 1 --no-timing --quiet
      --check-invariants "${short[@]}")
    run 0 "$tool" run "$gpu" "${classic[@]}" --out "$work/generated"
    run 0 "$tool" run "$work/replay.toml" "${classic[@]}" --out "$work/replayed"
    cmp "$work/generated/summary.json" "$work/replayed/summary.json" ||
      fail "summary.json differs between the generated and the replayed GPU trace"
    # The GPU changes the outcome: the same trace without the GPU keys differs.
    run 0 "$tool" run "$work/nogpu.toml" "${classic[@]}" --out "$work/nogpu"
    cmp -s "$work/generated/summary.json" "$work/nogpu/summary.json" &&
      fail "the GPU keys changed nothing"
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

  param_limits)
    # Every allocator parameter is checked against the range or choices its
    # plugin declares, like a scenario key: check and run exit 2 naming the
    # key with file:line:col, and run writes nothing. A number must be finite.
    # (Each entry: allocator|key|value|message after "key: ".)
    cases=(
      'dqn|batch|0|0 is out of range (must be 1..65536)'
      'dqn|batch|70000|70000 is out of range (must be 1..65536)'
      'dqn|replay_capacity|0|0 is out of range (must be 1..16777216)'
      'dqn|hidden|0|0 is out of range (must be 1..4096)'
      'dqn|hidden_layers|17|17 is out of range (must be 1..16)'
      'dqn|target_sync|0|0 is out of range (must be 1..2147483647)'
      'dqn|learning_rate|nan|nan is not a finite number'
      'dqn|learning_rate|0.0|0 is out of range (must be in [1e-12, 1000000])'
      'dqn|learning_rate|-1|-1 is out of range (must be in [1e-12, 1000000])'
      'dqn|gamma|1.5|1.5 is out of range (must be in [0, 1])'
      'dqn|gamma|-inf|-inf is not a finite number'
      'dqn|adam_beta1|1|1 is out of range (must be in [0, 0.999999999])'
      'dqn|adam_beta2|-0.5|-0.5 is out of range (must be in [0, 0.999999999])'
      'dqn|adam_epsilon|0|0 is out of range (must be in [1e-30, 1])'
      'dqn|loss|"l1"|"l1" is not a choice (must be "mse" or "huber")'
      'dqn|huber_delta|0|0 is out of range (must be in [1e-12, 1000000000000])'
      'dqn|epsilon_start|2|2 is out of range (must be in [0, 1])'
      'dqn|epsilon_min|-0.01|-0.01 is out of range (must be in [0, 1])'
      'dqn|epsilon_decay|0|0 is out of range (must be in [1e-12, 1])'
      'dqn|epsilon_eval|1.5|1.5 is out of range (must be in [0, 1])'
      'dqn|alpha1|inf|inf is not a finite number'
      'dqn|alpha2|1e13|10000000000000 is out of range (must be in [-1000000000000, 1000000000000])'
      'dqn|beta|nan|nan is not a finite number'
      'auction|valid_bids|"x"|"x" is not a choice (must be "any_branch" or "above_sentinel")'
      'pauction|valid_bids|""|"" is not a choice (must be "any_branch" or "above_sentinel")'
      'pauction|run_fitting_first|"no"|expected a boolean'
    )
    for entry in "${cases[@]}"; do
      IFS='|' read -r alloc key value message <<<"$entry"
      printf 'cycles = 20\nwarmup = 0\nrobots = 2\nallocators = ["local", "%s"]\n[%s]\n%s = %s\n' \
        "$alloc" "$alloc" "$key" "$value" >"$work/limits.toml"
      column=$((${#key} + 4))
      run 2 "$tool" check "$work/limits.toml"
      has err "mrtasim: $work/limits.toml:6:$column: $alloc.$key: $message"
      run 2 "$tool" run "$work/limits.toml" --out "$work/results"
      has err "mrtasim: $work/limits.toml:6:$column: $alloc.$key: $message"
      [[ ! -e $work/results ]] || fail "run wrote $work/results for $alloc.$key = $value"
    done
    # The same through --set, and in every point of a sweep (before it runs).
    run 2 "$tool" check "$baseline" --set dqn.batch=0
    has err "mrtasim: --set: dqn.batch: 0 is out of range (must be 1..65536)"
    run 2 "$tool" check "$baseline" --set preemption.evicted=keep
    has err "mrtasim: --set: preemption.evicted: 'keep' is not \"restart\" or \"resume\""
    run 2 "$tool" sweep "$baseline" --vary dqn.gamma=0.5,2 --dry-run --out "$work/sweep"
    has err "sweep point 1 (dqn.gamma=2): --set: dqn.gamma: 2 is out of range (must be in [0, 1])"
    [[ ! -e $work/sweep ]] || fail "sweep --dry-run wrote $work/sweep"
    # The bounds themselves are accepted.
    printf 'cycles = 20\nwarmup = 0\nrobots = 2\nallocators = ["dqn", "auction"]\n[dqn]\nbatch = 1\nreplay_capacity = 1\ngamma = 1\nlearning_rate = 1e-12\nadam_beta1 = 0\nloss = "huber"\nepsilon_decay = 1\nhidden_layers = 16\nhidden = 4\n[auction]\nvalid_bids = "above_sentinel"\n' >"$work/edges.toml"
    run 0 "$tool" check "$work/edges.toml"
    # `plugins` lists the declared ranges and choices.
    run 0 "$tool" plugins
    has out "  batch (int, default 24, 1..65536): replay batch size"
    has out "  gamma (number, default 0.5, in [0, 1]): "
    has out '  loss (string, default mse, "mse" or "huber"): '
    has out '  valid_bids (string, default any_branch, "any_branch" or "above_sentinel"): '
    ;;

  allocator_probe)
    # check, run and sweep create (and destroy) every allocator once before
    # anything runs, so a plugin refusing its parameters in its constructor
    # is bad input: exit 2 naming the allocator and its table, nothing written.
    create_fails=$1
    printf 'cycles = 20\nwarmup = 0\nrobots = 2\nallocators = ["local", "dqn"]\n[dqn]\nreplay_capacity = 10\n' >"$work/probe.toml"
    expect="probe.toml:5:1: dqn: create failed: dqn: parameter 'replay_capacity' must be in batch..2^24 (got 10)"
    run 2 "$tool" check "$work/probe.toml"
    has err "$expect"
    run 2 "$tool" run "$work/probe.toml" --out "$work/results"
    has err "$expect"
    [[ ! -e $work/results ]] || fail "run wrote $work/results for an allocator that cannot start"
    run 2 "$tool" sweep "$work/probe.toml" --vary dqn.batch=8,24 --dry-run --out "$work/sweep"
    has err "sweep point 1 (dqn.batch=24): "
    has err "dqn: create failed: dqn: parameter 'replay_capacity' must be in batch..2^24 (got 10)"
    run 2 "$tool" sweep "$work/probe.toml" --vary dqn.batch=8,24 --out "$work/sweep"
    has err "sweep point 1 (dqn.batch=24): "
    [[ ! -e $work/sweep ]] || fail "sweep wrote $work/sweep for an allocator that cannot start"
    # A point where the plugin accepts its parameters runs.
    run 0 "$tool" sweep "$work/probe.toml" --vary dqn.batch=8,10 --dry-run --out "$work/sweep"
    # A raw C plugin whose create fails, named by its `plugin` key.
    printf 'cycles = 20\nwarmup = 0\nrobots = 2\nallocators = ["local", "c"]\n[c]\nplugin = "%s"\n' \
      "$create_fails" >"$work/c.toml"
    run 2 "$tool" check "$work/c.toml"
    has err "c.toml:6:10: c: create failed: create_fails fixture: cannot serve 2 robots"
    run 2 "$tool" run "$work/c.toml" --out "$work/results"
    has err "c.toml:6:10: c: create failed: create_fails fixture: cannot serve 2 robots"
    [[ ! -e $work/results ]] || fail "run wrote $work/results for an allocator that cannot start"
    ;;

  state_keys)
    # `load` and `save` problems are bad input found before anything runs
    # (check, run and sweep): exit 2 with the key's file:line:col, nothing
    # written. (Each entry: allocators|table lines|message after the location.)
    mkdir -p "$work/dir.dqn"
    echo "not a model" >"$work/garbage.dqn"
    echo "x" >"$work/some.state"
    cases=(
      'dqn|load = "missing.dqn"|6:8: dqn.load: '"$work"'/missing.dqn does not exist'
      'dqn|load = "dir.dqn"|6:8: dqn.load: '"$work"'/dir.dqn is a directory, not a file'
      'dqn|load = "garbage.dqn"|6:8: dqn.load: model file'
      'local|load = "some.state"|6:8: local.load: the plugin of allocator '"'local'"' cannot load state (it has no load_state)'
      'local|save = "some.state"|6:8: local.save: the plugin of allocator '"'local'"' cannot save state (it has no save_state)'
      'dqn|save = "nowhere/w.dqn"|6:8: dqn.save: the directory '"$work"'/nowhere does not exist'
      'dqn|save = "dir.dqn"|6:8: dqn.save: '"$work"'/dir.dqn is a directory, not a file'
      'dqn|save = "some.state/w.dqn"|6:8: dqn.save: '"$work"'/some.state is not a directory'
    )
    for entry in "${cases[@]}"; do
      IFS='|' read -r alloc line message <<<"$entry"
      printf 'cycles = 20\nwarmup = 0\nrobots = 2\nallocators = ["%s"]\n[%s]\n%s\n' \
        "$alloc" "$alloc" "$line" >"$work/state.toml"
      run 2 "$tool" check "$work/state.toml"
      has err "mrtasim: $work/state.toml:$message"
      run 2 "$tool" run "$work/state.toml" --out "$work/results"
      has err "mrtasim: $work/state.toml:$message"
      [[ ! -e $work/results ]] || fail "run wrote $work/results for '$line'"
      if [[ $line == load* ]]; then
        run 2 "$tool" sweep "$work/state.toml" --vary seed=1,2 --dry-run --out "$work/sweep"
        has err "sweep point 0 (seed=1): $work/state.toml:$message"
      fi
    done
    # A sweep ignores `save`, so a bad one does not stop it.
    printf 'cycles = 20\nwarmup = 0\nrobots = 2\nallocators = ["local"]\n[local]\nsave = "x"\n' >"$work/save.toml"
    run 0 "$tool" sweep "$work/save.toml" --vary seed=1,2 --dry-run --out "$work/sweep"
    # load = save: fine for one replication, refused (at `save`) for more.
    printf 'cycles = 20\nwarmup = 0\nrobots = 2\nallocators = ["dqn"]\n[dqn]\nsave = "w.dqn"\n' >"$work/train.toml"
    run 0 "$tool" run "$work/train.toml" --replications 1 --no-timing -q --out "$work/train"
    [[ -s $work/w.dqn ]] || fail "the dqn run saved no state"
    printf 'cycles = 20\nwarmup = 0\nrobots = 2\nallocators = ["dqn"]\n[dqn]\nload = "w.dqn"\nsave = "./w.dqn"\n' >"$work/same.toml"
    run 0 "$tool" check "$work/same.toml"
    run 2 "$tool" run "$work/same.toml" --replications 2 --out "$work/results"
    has err "mrtasim: $work/same.toml:7:8: dqn.save: \`load\` and \`save\` name the same file, which replication 0 would write while the other replications read it"
    [[ ! -e $work/results ]] || fail "run wrote $work/results for load = save"
    sed -i '1i replications = 3' "$work/same.toml"
    run 2 "$tool" check "$work/same.toml"
    has err "mrtasim: $work/same.toml:8:8: dqn.save: \`load\` and \`save\` name the same file"
    run 0 "$tool" run "$work/same.toml" --replications 1 --no-timing -q --out "$work/once"
    # A state file of another fleet size is refused before the run too.
    printf 'cycles = 20\nwarmup = 0\nrobots = 3\nallocators = ["dqn"]\n[dqn]\nload = "w.dqn"\n' >"$work/bigger.toml"
    run 2 "$tool" check "$work/bigger.toml"
    has err "bigger.toml:6:8: dqn.load: model file"
    run 2 "$tool" run "$work/bigger.toml" --out "$work/results"
    [[ ! -e $work/results ]] || fail "run wrote $work/results for a state file of another fleet"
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

  probe_crash)
    # A plugin that crashes or calls exit() while it is created is refused
    # by the probe before anything runs (exit 2, nothing written), in check,
    # run and sweep; it never ends mrtasim or passes as a success.
    plugin=$1
    for entry in "create_segv:create crashed: SIGSEGV (segmentation fault)" \
      "create_exit0:the plugin called exit(0) during create"; do
      how=${entry%%:*}
      crash_scenario "$plugin" "$how" "$work/$how.toml"
      run 2 "$tool" check "$work/$how.toml"
      has err "$how.toml:9:10: crash: ${entry#*:}"
      run 2 "$tool" run "$work/$how.toml" --out "$work/$how"
      has err "crash: ${entry#*:}"
      [[ ! -e $work/$how ]] || fail "$how: a refused run wrote $work/$how"
      run 2 "$tool" sweep "$work/$how.toml" --vary robots=2,3 --out "$work/$how-sweep"
      has err "crash: ${entry#*:}"
      [[ ! -e $work/$how-sweep ]] || fail "$how: a refused sweep wrote $work/$how-sweep"
    done
    ;;

  probe_static_state)
    # Two allocators of one library share its static state: the second's
    # create crashes unless the first's ran before it in the same process.
    # The probe gives each library's second allocator a child of its own,
    # so the crash is found before anything runs, as in separate children.
    plugin=$1
    # warm_cold_scenario WARM_PLUGIN COLD_PLUGIN FILE
    warm_cold_scenario() {
      cat >"$3" <<EOF
cycles = 12
warmup = 0
robots = 3
allocators = ["warm", "cold"]
[warm]
plugin = "$1"
how = "create_warm"
[cold]
plugin = "$2"
how = "create_cold"
EOF
    }
    warm_cold_scenario "$plugin" "$plugin" "$work/state.toml"
    run 2 "$tool" check "$work/state.toml"
    has err "cold: create crashed: SIGSEGV (segmentation fault)"
    run 2 "$tool" run "$work/state.toml" --out "$work/state"
    has err "cold: create crashed: SIGSEGV (segmentation fault)"
    [[ ! -e $work/state ]] || fail "a refused run wrote $work/state"
    # The same file named another way is the same library.
    dir=$(dirname "$plugin")
    warm_cold_scenario "$plugin" "$dir/../$(basename "$dir")/$(basename "$plugin")" \
      "$work/alias.toml"
    run 2 "$tool" check "$work/alias.toml"
    has err "cold: create crashed: SIGSEGV (segmentation fault)"
    ;;

  determinism_save)
    # check --determinism writes nothing: an allocator's `save` file stays
    # as it was.
    cat >"$work/save.toml" <<EOF
cycles = 40
warmup = 0
allocators = ["dqn"]
[dqn]
save = "model.dqn"
EOF
    echo "not a model" >"$work/model.dqn"
    run 0 "$tool" check "$work/save.toml" --determinism --determinism-cycles 20
    has out "determinism: dqn ok"
    [[ $(cat "$work/model.dqn") == "not a model" ]] || fail "check --determinism wrote the save file"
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
    # By status name with counts, and where the first one was (its first
    # request: postpone of an unknown id, tests/fixtures/impossible.cpp).
    matches out "^warning: allocator 'impossible' made [1-9][0-9]* requests the host refused \(MRTA_E_NO_FIT [1-9][0-9]*, MRTA_E_NOT_PENDING [1-9][0-9]*, MRTA_E_OUT_OF_RANGE [1-9][0-9]*, MRTA_E_NOT_ALLOWED [1-9][0-9]*, MRTA_E_NO_OFFER [1-9][0-9]*\); the first: postpone \(MRTA_E_NOT_PENDING\) in robot [01]'s turn at cycle 0$"
    # The counts by status add up to the total.
    total=$(sed -n "s/^warning: allocator 'impossible' made \([0-9]*\) requests.*/\1/p" "$work/out")
    sum=$(sed -n "s/^warning: allocator 'impossible' made [0-9]* requests the host refused (\([^)]*\)).*/\1/p" "$work/out" |
      tr ',' '\n' | awk '{s += $2} END {print s}')
    [[ -n $total && $sum == "$total" ]] || fail "the counts by status add up to $sum, not $total"
    # It offers but has no answer: no robot could ever bid.
    matches out "^warning: allocator 'impossible' offered [1-9][0-9]* tasks but has no answer: no robot can bid$"
    # Over replications: said so, and the replication of the first refusal.
    run 0 "$tool" run "$work/impossible.toml" --no-timing --replications 2 --out "$work/two"
    matches out "^warning: allocator 'impossible' made [1-9][0-9]* requests the host refused over 2 replications \(.*\); the first: postpone \(MRTA_E_NOT_PENDING\) in robot [01]'s turn at cycle 0 of replication 0$"
    # The diagnostics are no result: nothing of them in the result files.
    if grep -q 'MRTA_E_' "$work/results"/*; then
      fail "status names in the result files"
    fi
    # Allocators that neither refuse nor offer without answering: no warning.
    run 0 "$tool" run "$baseline" --allocators local,auction --replications 1 --set cycles=30 \
      --set warmup=5 --no-timing --out "$work/clean"
    if grep -q '^warning:' "$work/out"; then fail "warnings for local and auction"; fi
    ;;

  plugin_exceptions)
    # C++ exceptions thrown straight through the C ABI (throws_raw), and
    # exceptions in the C++ layer's event hooks (events_throw): that
    # allocator's error, exit 1, naming the allocator, cycle and call; the
    # other allocators' results are still written.
    fixtures=$1
    suffix=$2
    for entry in \
      "throws_raw|throw_in = \"robot_turn\"|allocator 'x' at cycle 2: robot_turn of robot [0-9]+ threw a C\+\+ exception through the C ABI: throws_raw fixture: robot_turn at cycle 2" \
      "throws_raw|throw_in = \"answer\"|allocator 'x' at cycle 2: answer of robot [0-9]+ threw a C\+\+ exception through the C ABI: throws_raw fixture: answer at cycle 2" \
      "events_throw|in = \"on_event\"|allocator 'x' at cycle 2: on_event failed: events_throw fixture: on_event at cycle 2" \
      "events_throw|in = \"end_cycle\"|allocator 'x' at cycle 2: end_cycle failed: events_throw fixture: end_cycle at cycle 2"; do
      IFS='|' read -r name setting expect <<<"$entry"
      cat >"$work/x.toml" <<EOF
cycles = 10
warmup = 0
robots = 3
allocators = ["local", "x"]
[areas]
count = 1
move_period = 0
[x]
plugin = "$fixtures/mrta_$name$suffix"
$setting
EOF
      rm -rf "$work/results"
      run 1 "$tool" run "$work/x.toml" --no-timing --out "$work/results"
      matches err "^mrtasim: $expect$"
      grep -q '"local"' "$work/results/summary.json" || fail "$name ($setting): local's results not written"
    done
    # A destroy that throws is found when the allocator is created and
    # destroyed once before anything runs (the probe): bad input, exit 2,
    # nothing written.
    sed -i -e 's/^in = .*/throw_in = "destroy"/' \
      -e 's|^plugin = .*|plugin = "'"$fixtures/mrta_throws_raw$suffix"'"|' "$work/x.toml"
    rm -rf "$work/results"
    run 2 "$tool" run "$work/x.toml" --no-timing --out "$work/results"
    matches err "^mrtasim: .*x.toml:9:10: x: destroy threw a C\+\+ exception through the C ABI: throws_raw fixture: destroy$"
    [[ ! -e $work/results ]] || fail "a refused run wrote $work/results"
    ;;

  stale_turn)
    # A plugin that keeps its turn (or an answer's) and uses it in its next
    # turn is stopped with an error naming it and the cycle; local's results
    # are still written.
    plugin=$1
    for keep in turn answer robot; do
      cat >"$work/stale.toml" <<EOF
cycles = 10
warmup = 0
robots = 3
allocators = ["local", "stale"]
[areas]
count = 1
move_period = 0
[stale]
plugin = "$plugin"
keep = "$keep"
EOF
      rm -rf "$work/results"
      run 1 "$tool" run "$work/stale.toml" --no-timing --out "$work/results"
      matches err "^mrtasim: allocator 'stale' at cycle 0: used a turn handle after its call returned, or one the host never gave it \(in robot [0-9]+'s turn\)$"
      grep -q '"local"' "$work/results/summary.json" || fail "keep=$keep: local's results not written"
    done
    ;;

  capability_signatures)
    # A member named like a capability with a signature policy.hpp does not
    # accept is a compile error that says the expected signature, not a
    # capability silently left out. tests/fixtures/signatures.cpp has every
    # member right (so it must compile cleanly) and one wrong per macro of
    # its "// expect MACRO: message" lines.
    cxx=$1
    include=$2
    source=$3
    flags=(-std=c++20 -fsyntax-only -Wall -Wextra -Wpedantic -Werror -I "$include")
    run 0 "$cxx" "${flags[@]}" "$source"
    cases=$(sed -n 's,^// expect \([A-Z_]*\): .*,\1,p' "$source")
    [[ $(wc -w <<<"$cases") -ge 10 ]] || fail "signatures.cpp has too few expect lines: $cases"
    for macro in $cases; do
      expect=$(sed -n "s,^// expect $macro: ,,p" "$source")
      run 1 "$cxx" "${flags[@]}" -D"$macro" "$source"
      has err "$expect"
    done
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
    # Configured as docs/plugin-guide.md says, without a build type: the
    # plugin is still built optimised (the Release flags of the compiler).
    run 0 "$cmake" -S "$root/tests/external_plugin" -B "$work/ext" -G "$generator" \
      -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON
    has out "building it optimised"
    release_flags=$(sed -n 's/^CMAKE_CXX_FLAGS_RELEASE:[A-Z]*=//p' "$work/ext/CMakeCache.txt")
    [[ $release_flags == *-O* ]] || fail "no optimisation in the Release flags: '$release_flags'"
    grep -F -- '"command"' "$work/ext/compile_commands.json" | grep -qF -- " $release_flags " ||
      fail "external.cpp is not compiled with '$release_flags': $(grep -F '"command"' "$work/ext/compile_commands.json")"
    # A build type the user chose is kept.
    run 0 "$cmake" -S "$root/tests/external_plugin" -B "$work/ext_debug" -G "$generator" \
      -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$prefix" \
      -DCMAKE_EXPORT_COMPILE_COMMANDS=ON
    if grep -qF -- "building it optimised" "$work/out" ||
      grep -F -- '"command"' "$work/ext_debug/compile_commands.json" | grep -qF -- " $release_flags "; then
      fail "a Debug build of the plugin got the Release flags"
    fi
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
    # A new plugin author's first check: no mutable global state.
    run 0 "$installed" check --determinism "$work/external.toml"
    has out "determinism: ext ok"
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

  determinism_check)
    # `check --determinism` passes the published plugins and catches a plugin
    # whose instances share a global counter (tests/fixtures/global_state.cpp).
    plugin=$1
    run 0 "$tool" check "$baseline" --allocators local,auction --determinism \
      --determinism-cycles 60
    has out "determinism: local ok (4 runs of 60 cycles"
    has out "determinism: auction ok"
    cat >"$work/global.toml" <<EOF
cycles = 40
warmup = 0
allocators = ["local", "global_state"]
[global_state]
plugin = "$plugin"
EOF
    run 0 "$tool" check "$work/global.toml"
    run 1 "$tool" check "$work/global.toml" --determinism
    has out "determinism: local ok"
    has out "determinism: global_state FAILED: a second run in the same process differs from the first at event"
    run 2 "$tool" check "$work/global.toml" --determinism --determinism-cycles 0
    has err "--determinism-cycles: 0 is out of range"
    ;;

  exit_codes)
    # One mapping for every command (README, "Exit status"): an output that
    # cannot be written is 3 from `run`, `sweep` and `trace` alike.
    touch "$work/file"
    run 3 "$tool" run "$baseline" --allocators local -r 1 --set cycles=20 --set warmup=0 \
      --quiet --out "$work/file/results"
    has err "mrtasim: "
    has err "$work/file/results"
    run 3 "$tool" sweep "$baseline" --allocators local --vary robots=3,4 -r 1 --set cycles=20 \
      --set warmup=0 --quiet --out "$work/file/sweep"
    has err "$work/file/sweep"
    run 3 "$tool" trace "$baseline" --set cycles=20 --set warmup=0 --out "$work/file/trace.csv"
    has err "$work/file/trace.csv"
    # Bad input stays 2, with nothing written.
    run 2 "$tool" run "$baseline" --set cycles=0 --out "$work/none"
    [[ ! -e $work/none ]] || fail "bad input wrote $work/none"
    ;;

  external_program)
    # docs/api.md's example, built against the installed package only
    # (find_package(mrtasim), no build-tree path), runs the baseline with two
    # allocators and three replications; its files are byte-identical to the
    # installed tool's for the same runs (one engine under every front end).
    build_dir=$1
    cmake=$2
    generator=$3
    cxx=$4
    prefix=$work/prefix
    run 0 "$cmake" --install "$build_dir" --prefix "$prefix"
    [[ -f $prefix/include/mrta/mrtasim.hpp && -f $prefix/include/mrta/version.hpp ]] ||
      fail "the library's headers are not installed"
    ls "$prefix"/lib*/libmrtasim.so* >/dev/null 2>&1 || ls "$prefix"/lib/*/libmrtasim.so* >/dev/null 2>&1 ||
      fail "libmrtasim is not installed"
    # The installed headers name no private header, toml++ or Boost.
    if grep -rhoE '#include [<"][^>"]+[>"]' "$prefix/include/mrta" | grep -vE '<mrta/|<[a-z_]+(\.h)?>'; then
      fail "an installed header includes something outside mrta/ and the standard library"
    fi
    # The example in docs/api.md is this program, verbatim.
    python3 - "$root/docs/api.md" "$root/tests/external_program/baseline_table.cpp" <<'PY' ||
import sys
doc, program = (open(p, encoding="utf-8").read() for p in sys.argv[1:])
sys.exit(0 if program in doc else 1)
PY
      fail "docs/api.md does not hold tests/external_program/baseline_table.cpp verbatim"
    # Away from the build tree, so only the installed package can be found.
    cp -r "$root/tests/external_program" "$work/program_src"
    sanitize=${5:-}
    flags=()
    if [[ -n $sanitize ]]; then
      flags=(-DCMAKE_CXX_FLAGS="-fsanitize=$sanitize -fno-omit-frame-pointer"
             -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=$sanitize")
    fi
    run 0 "$cmake" -S "$work/program_src" -B "$work/program" -G "$generator" \
      -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
      "${flags[@]}"
    run 0 "$cmake" --build "$work/program"
    (cd "$work" && env -u MRTASIM_PLUGIN_PATH "$work/program/baseline_table" \
      "$root/scenarios/baseline.toml" "$work/from_program" >"$work/out" 2>"$work/err")
    status=$?
    [[ $status -eq 0 ]] || fail "baseline_table exited $status: $(cat "$work/err")"
    has out "local"
    has out "auction"
    has out "completed in the window, 95% CI"
    has err "6/6 "
    run 0 "$prefix/bin/mrtasim" run "$root/scenarios/baseline.toml" --allocators local,auction \
      --replications 3 --no-timing --quiet --out "$work/from_tool"
    for file in summary.json cycles.csv runs.csv aggregate.csv paired.csv cycles_all.csv; do
      cmp -s "$work/from_program/$file" "$work/from_tool/$file" ||
        fail "$file of the library's example differs from the tool's"
    done
    echo "the installed example ran the baseline; its files equal the tool's"
    ;;

  runpath)
    # No built or installed program or library searches an empty or relative
    # RUNPATH entry (an empty one means the current directory): the loader
    # would try, and could load, a library planted in the working directory.
    build_dir=$1
    cmake=$2
    command -v readelf >/dev/null || fail "readelf (binutils) is needed"
    run 0 "$cmake" --install "$build_dir" --prefix "$work/prefix"
    checked=0
    while IFS= read -r -d '' file; do
      [[ $(head -c 4 "$file" | od -An -c | tr -d ' ') == 177ELF ]] || continue
      checked=$((checked + 1))
      paths=$(readelf -d "$file" | sed -n 's/.*(\(RUNPATH\|RPATH\)).*\[\(.*\)\]$/\2/p')
      [[ -z $paths ]] && continue
      # A trailing ':' or '::' is an empty entry.
      [[ $paths == *: || $paths == :* || $paths == *::* ]] &&
        fail "$file: RUNPATH '$paths' has an empty entry"
      IFS=: read -r -a entries <<<"$paths"
      for entry in "${entries[@]}"; do
        [[ $entry == /* || $entry == '$ORIGIN'* ]] ||
          fail "$file: RUNPATH entry '$entry' is relative to the working directory"
      done
    done < <(find "$build_dir/bin" "$build_dir/tests" "$work/prefix" -type f -print0)
    [[ $checked -gt 5 ]] || fail "found only $checked ELF files to check"
    echo "checked $checked ELF files"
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

  workload_sample)
    # The shipped sample scenarios/realtasks.csv is what the converter makes
    # of the synthetic stand-in table (seed 1): regenerated here and compared
    # byte for byte, so the sample, the converter and the generator agree.
    python=$(command -v python3) || exit 77
    "$python" "$root/tools/workload/synthetic_task_events.py" --seed 1 >"$work/task_events.csv" ||
      fail "the synthetic task_events generator failed"
    run 0 "$python" "$root/tools/workload/google_task_events.py" "$work/task_events.csv"
    cp "$work/out" "$work/converted.csv"
    has err "3189 tasks; left out: 7 outside the window, 305 lives ended by FAIL, KILL or LOST"
    cmp "$work/converted.csv" "$root/scenarios/realtasks.csv" ||
      fail "the converted sample differs from scenarios/realtasks.csv"
    # The same from a gzip-compressed part file, as the real trace ships.
    gzip -c "$work/task_events.csv" >"$work/part-00000-of-00500.csv.gz"
    run 0 "$python" "$root/tools/workload/google_task_events.py" "$work/part-00000-of-00500.csv.gz"
    cmp "$work/out" "$root/scenarios/realtasks.csv" || fail "the .gz input converts differently"
    ;;

  workload_run)
    # scenarios/realtasks.toml runs end to end, a few cycles, all five
    # allocators: every allocator sees exactly the file's tasks of those
    # cycles (arrival_us below 30 s), and the run is deterministic.
    scenario=$root/scenarios/realtasks.toml
    run 0 "$tool" check "$scenario"
    has out "realtasks.toml: ok (7 robots, 3 areas, 600 cycles, allocators: local, auction, pauction, central, dqn)"
    short=(--set cycles=30 --set warmup=5 --replications 2 --no-timing --quiet --check-invariants)
    run 0 "$tool" run "$scenario" "${short[@]}" --out "$work/a"
    run 0 "$tool" run "$scenario" "${short[@]}" --out "$work/b" --jobs 1
    cmp "$work/a/runs.csv" "$work/b/runs.csv" || fail "runs.csv depends on --jobs"
    tasks=$(awk -F, '!/^#/ && $1 ~ /^[0-9]+$/ && $1 < 30000000' "$root/scenarios/realtasks.csv" | wc -l)
    [[ $tasks -gt 100 ]] || fail "only $tasks tasks in the first 30 s of the sample"
    arrived=$(grep -c "\"arrived\": $tasks," "$work/a/summary.json")
    [[ $arrived -eq 5 ]] || fail "$arrived of 5 allocators saw the $tasks tasks of the file"
    # The environment written as a trace holds the same tasks.
    run 0 "$tool" trace "$scenario" --set cycles=30 --set warmup=5 --out "$work/trace.csv"
    [[ $(grep -c '^arrival,' "$work/trace.csv") -eq $tasks ]] || fail "the trace's arrivals differ"
    # A bad row is refused before anything runs, naming the file, line and column.
    { head -n 10 "$root/scenarios/realtasks.csv"; echo "9000000,0.05,0.1,-1,3,1"; } >"$work/bad.csv"
    sed 's/"realtasks.csv"/"bad.csv"/' "$scenario" >"$work/bad.toml"
    run 2 "$tool" run "$work/bad.toml" --out "$work/c"
    has err "bad.csv:11: column duration_us (workload.columns.duration): -1 is negative"
    [[ ! -e $work/c ]] || fail "a refused workload wrote $work/c"
    # A file that cannot be read names the key that gave it.
    run 2 "$tool" check "$work/bad.toml" --set workload.file='"missing.csv"'
    has err "mrtasim: --set: workload.file: $work/missing.csv: cannot open the workload file"
    sed 's/"realtasks.csv"/"missing.csv"/' "$scenario" >"$work/missing.toml"
    run 2 "$tool" run "$work/missing.toml" --out "$work/c"
    matches err "^mrtasim: $work/missing.toml:[0-9]+:8: workload.file: $work/missing.csv: cannot open"
    ;;

  *)
    fail "unknown case '$case_name'"
    ;;
esac
echo "ok [$case_name]"
