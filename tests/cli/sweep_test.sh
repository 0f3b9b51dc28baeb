#!/usr/bin/env bash
# Tests of `mrtasim sweep`, one case per CTest test:
#
#   sweep_test.sh TOOL CASE [ARGS...]
#
# Campaigns are small (short runs of local and auction on the baseline) so
# the cases stay quick under the sanitizers. Each case checks exit codes,
# messages and files, and fails (exit 1) on the first mismatch; mpi is
# skipped (77) when the tool has no MPI or mpirun is missing. Work happens
# in a fresh temporary directory that is removed afterwards.
set -u

tool=$1
case_name=$2
shift 2
# shellcheck source=harness.sh
source "$(dirname "$0")/harness.sh"

# same_tables A B: the two sweep directories hold byte-identical tables,
# manifests and run files. (Temporary files a killed writer left are not
# results; they are removed only once an hour old.)
same_tables() {
  local f
  for f in runs.csv aggregate.csv paired.csv sweep.toml; do
    cmp -s "$1/$f" "$2/$f" || fail "$f differs between $1 and $2"
  done
  diff <(cd "$1/runs" && ls -- *.run) <(cd "$2/runs" && ls -- *.run) >/dev/null ||
    fail "the run files of $1 and $2 are not the same set"
  for f in "$1/runs"/*.run; do
    cmp -s "$f" "$2/runs/${f##*/}" || fail "run file ${f##*/} differs between $1 and $2"
  done
}

# wait_for_runs DIR N: until DIR/runs holds N finished run files (at most 20 s).
wait_for_runs() {
  local _
  for _ in $(seq 1 2000); do
    (($(ls "$1/runs" 2>/dev/null | grep -c '\.run$') >= $2)) && return 0
    sleep 0.01
  done
  return 0
}

# A 12-run campaign: 3 x 2 points, 2 replications, short runs.
campaign=("$baseline" --set cycles=120 --set warmup=40 --allocators local,auction
          --vary robots=4,7,10 --vary tasks.max_per_cycle=8..12:4 --replications 2 --quiet)

case $case_name in
  help)
    run 0 "$tool" sweep --help
    has out "usage: mrtasim sweep SCENARIO --vary KEY=VALUES"
    has out "--collect"
    has out "--shard"
    has out "--dry-run"
    has out "--in-process"
    run 0 "$tool" --help
    has out "sweep SCENARIO"
    ;;

  dry_run)
    # The points in order (first key outermost), the run count, nothing written.
    run 0 "$tool" sweep "${campaign[@]}" --where 'tasks.max_per_cycle >= robots' --dry-run \
      --out "$work/d"
    has out "5 points x 2 replications = 10 runs, each of 2 allocators (local, auction)"
    [[ $(sed -n 2p "$work/out") =~ ^\ +0\ +4\ +8$ ]] || fail "first point is not robots=4 max=8"
    grep -qE '^ +4 +10 +12$' "$work/out" || fail "point 4 is not robots=10 max=12"
    grep -qE ' 10 +8$' "$work/out" && fail "the --where filter kept robots=10 max=8"
    has out "0 of these runs are done, 10 to run"
    [[ -e $work/d ]] && fail "--dry-run wrote $work/d"
    true
    ;;

  grammar_errors)
    # Every bad expression is refused (exit 2) before anything runs, with a
    # message that names the argument and the problem.
    check() {
      local message=$1
      shift
      run 2 "$tool" sweep "$baseline" --out "$work/g" "$@"
      has err "$message"
      [[ -e $work/g ]] && fail "a refused sweep wrote $work/g"
      true
    }
    check "expected KEY=VALUES" --vary robots
    check "the step must be > 0" --vary tasks.max_per_cycle=8..20:0
    check "not a varied key" --vary robots=4,7 --where 'robot > 3'
    check "column" --vary robots=4,7 --where 'robots >= '
    check "leaves no point" --vary robots=4,7 --where 'robots > 100'
    check "give at least one --vary" --set cycles=10
    check "robots,nosuch" --vary robots=4,7 --zip robots,nosuch
    check "sweep point 1 (robots=0)" --vary robots=4,0
    check "robots" --vary robots=4,x7
    check "--shard '3/2'" --vary robots=4,7 --shard 3/2
    check "is out of range" --vary robots=4 --jobs 0
    check "more than the limit of 100000000 runs" --vary robots=4,5,6 -r 6148914691236517206
    ;;

  jobs_invariance)
    # --jobs 1 and --jobs 3 give byte-identical files.
    run 0 "$tool" sweep "${campaign[@]}" --jobs 1 --out "$work/j1"
    run 0 "$tool" sweep "${campaign[@]}" --jobs 3 --out "$work/j3"
    same_tables "$work/j1" "$work/j3"
    [[ $(ls "$work/j1/runs" | wc -l) -eq 12 ]] || fail "expected 12 run files"
    [[ $(wc -l <"$work/j1/runs.csv") -eq 25 ]] || fail "runs.csv should have 24 rows"
    # 6 points x 2 allocators x 24 metrics, plus the header.
    [[ $(wc -l <"$work/j1/aggregate.csv") -eq 289 ]] || fail "aggregate.csv has the wrong size"
    head -1 "$work/j1/aggregate.csv" | grep -qF \
      "scenario,point,robots,tasks.max_per_cycle,allocator,metric,n,mean,sd,ci95_low,ci95_high" ||
      fail "aggregate.csv header"
    ;;

  resume)
    # A campaign killed mid-way keeps every finished run intact; the same
    # command then runs only what is missing, and the tables equal those of
    # an uninterrupted campaign. A damaged run file is run again.
    long=("$baseline" --set cycles=400 --set warmup=100 --allocators local,auction
          --vary robots=4..12:1 --vary tasks.max_per_cycle=8,12 --jobs 1)
    run 0 "$tool" sweep "${long[@]}" -r 2 --quiet --out "$work/whole"
    total=$(ls "$work/whole/runs" | wc -l)
    [[ $total -eq 36 ]] || fail "expected 36 runs, got $total"
    "$tool" sweep "${long[@]}" -r 2 --quiet --out "$work/cut" >/dev/null 2>&1 &
    pid=$!
    wait_for_runs "$work/cut" 3
    kill -KILL "$pid"
    wait "$pid" 2>/dev/null
    kept=$(ls "$work/cut/runs" | grep -c '\.run$')
    ((kept >= 3 && kept < total)) || fail "the kill did not land mid-campaign ($kept of $total)"
    # Every file that exists is complete and equal to the uninterrupted one.
    for f in "$work/cut/runs"/*.run; do
      cmp -s "$f" "$work/whole/runs/$(basename "$f")" || fail "$(basename "$f") differs after kill"
    done
    # Damage one finished run and leave a stray temporary file behind.
    victim=$(ls "$work/cut/runs" | grep '\.run$' | head -1)
    head -c 100 "$work/whole/runs/$victim" >"$work/cut/runs/$victim"
    echo partial >"$work/cut/runs/.$victim.tmp.1.2.3"
    touch -d '2 hours ago' "$work/cut/runs/.$victim.tmp.1.2.3"
    # A young one may be another shard's write in progress: it stays.
    echo partial >"$work/cut/runs/.other.run.tmp.4.5.6"
    run 0 "$tool" sweep "${long[@]}" -r 2 --out "$work/cut"
    has err "is damaged"
    has out "runs done now, $((kept - 1)) were already done"
    [[ -e $work/cut/runs/.$victim.tmp.1.2.3 ]] && fail "an abandoned temporary file was left"
    [[ -e $work/cut/runs/.other.run.tmp.4.5.6 ]] || fail "a fresh temporary file was removed"
    rm "$work/cut/runs/.other.run.tmp.4.5.6"
    same_tables "$work/whole" "$work/cut"
    # Done: running it again runs nothing.
    run 0 "$tool" sweep "${long[@]}" -r 2 --out "$work/cut"
    has out "0 runs done now, 36 were already done"
    # More replications reuse the finished ones.
    run 0 "$tool" sweep "${long[@]}" -r 3 --out "$work/cut"
    has out "18 runs done now, 36 were already done"
    ;;

  interrupt)
    # SIGINT: no new run starts, those in progress finish, exit 130; the
    # same command then completes the campaign.
    long=("$baseline" --set cycles=400 --set warmup=100 --allocators local,auction
          --vary robots=4..12:1 --vary tasks.max_per_cycle=8,12 --replications 2 --jobs 1)
    "$tool" sweep "${long[@]}" --out "$work/i" >"$work/out" 2>"$work/err" &
    pid=$!
    wait_for_runs "$work/i" 2
    kill -INT "$pid"
    wait "$pid"
    got=$?
    n=$(ls "$work/i/runs" | grep -c '\.run$')
    [[ $got -eq 130 ]] || fail "SIGINT: exit $got, expected 130"
    has err "stopping after the runs in progress"
    has out "interrupted"
    # SIGTERM (a batch scheduler's stop) does the same.
    "$tool" sweep "${long[@]}" --out "$work/i" >"$work/out" 2>"$work/err" &
    pid=$!
    wait_for_runs "$work/i" $((n + 2))
    kill -TERM "$pid"
    wait "$pid"
    got=$?
    [[ $got -eq 130 ]] || fail "SIGTERM: exit $got, expected 130"
    run 0 "$tool" sweep "${long[@]}" --out "$work/i"
    run 0 "$tool" sweep "${long[@]}" --out "$work/ref"
    same_tables "$work/ref" "$work/i"
    ;;

  changed)
    # A changed scenario or other --set values are refused unless --force;
    # --force redoes the runs.
    cp "$baseline" "$work/s.toml"
    args=("$work/s.toml" --set cycles=120 --set warmup=40 --allocators local
          --vary robots=4,7 --replications 2)
    run 0 "$tool" sweep "${args[@]}" --out "$work/c"
    sed -i 's/^laxity = 5/laxity = 4/' "$work/s.toml"
    run 2 "$tool" sweep "${args[@]}" --out "$work/c"
    has err "sweep.toml: this campaign was made from other scenario inputs"
    has err "--force"
    run 2 "$tool" sweep "${args[@]}" --set tasks.laxity=3 --out "$work/c"
    has err "other scenario inputs"
    run 0 "$tool" sweep "${args[@]}" --force --out "$work/c"
    run 0 "$tool" sweep "${args[@]}" --out "$work/fresh"
    same_tables "$work/fresh" "$work/c"
    # An edited run file no longer matches its checksum: it is damaged, and
    # run again. (Intact files of another version are stale: a unit test.)
    f=$(ls "$work/c/runs" | head -1)
    sed -i 's/^version .*/version 0.0.0-old/' "$work/c/runs/$f"
    run 0 "$tool" sweep "${args[@]}" --out "$work/c"
    has err "is damaged (checksum mismatch)"
    same_tables "$work/fresh" "$work/c"
    # A trace file a point reads is part of its runs' inputs: after it
    # changes, those runs are refused (stale), and --force redoes them only.
    "$tool" trace "$work/s.toml" --set robots=3 --set cycles=120 --set warmup=40 --seed 5 --out "$work/a.csv" || fail "trace a"
    "$tool" trace "$work/s.toml" --set robots=3 --set cycles=120 --set warmup=40 --seed 6 --out "$work/b.csv" || fail "trace b"
    targs=("$work/s.toml" --set cycles=120 --set warmup=40 --set robots=3 --allocators local
           --vary "trace=a.csv,b.csv" --replications 2)
    run 0 "$tool" sweep "${targs[@]}" --out "$work/t"
    "$tool" trace "$work/s.toml" --set robots=3 --set cycles=120 --set warmup=40 --seed 7 --out "$work/b.csv" || fail "trace b again"
    run 0 "$tool" sweep "${targs[@]}" --dry-run --out "$work/t"
    has out "2 to run (2 of them made from other inputs"
    run 2 "$tool" sweep "${targs[@]}" --out "$work/t"
    has err "2 finished runs of this campaign were made from other inputs"
    run 0 "$tool" sweep "${targs[@]}" --force --out "$work/t"
    has out "2 runs done now, 2 were already done"
    run 0 "$tool" sweep "${targs[@]}" --out "$work/t-fresh"
    same_tables "$work/t-fresh" "$work/t"
    ;;

  two_campaigns)
    # Two different campaigns never share a directory: while one runs (it
    # holds DIR/sweep.running shared), another is refused even with --force;
    # a shard of the same campaign may join it.
    other=("$baseline" --set cycles=120 --set warmup=40 --allocators local,auction
           --vary robots=4,7,10 --vary tasks.max_per_cycle=8..12:4 --replications 2 --quiet
           --set seed=5)
    run 0 "$tool" sweep "${campaign[@]}" --out "$work/ref"
    run 0 "$tool" sweep "${campaign[@]}" --out "$work/d"
    flock -s "$work/d/sweep.running" sleep 30 &
    holder=$!
    sleep 0.3
    run 2 "$tool" sweep "${other[@]}" --force --out "$work/d"
    has err "another sweep of a different campaign is running into this directory"
    run 0 "$tool" sweep "${campaign[@]}" --shard 2/3 --out "$work/d"
    # Other points or replications of the same scenario are another
    # campaign too: its sweep.toml would replace the running one's.
    for changed in "--vary robots=4,7 --replications 2" "--vary robots=4,7,10 --replications 3"; do
      # shellcheck disable=SC2086 # the words of $changed are options
      run 2 "$tool" sweep "$baseline" --set cycles=120 --set warmup=40 --allocators local,auction \
        --vary tasks.max_per_cycle=8..12:4 $changed --quiet --out "$work/d"
      has err "another sweep of a different campaign is running into this directory"
    done
    kill "$holder"
    wait "$holder" 2>/dev/null
    same_tables "$work/ref" "$work/d"
    # Raced for real, three times: exactly one of two different campaigns
    # started at once runs (the other is refused: it is running, or it was
    # made from other inputs), and the directory holds the winner's tables.
    run 0 "$tool" sweep "${other[@]}" --out "$work/other_ref"
    for attempt in 1 2 3; do
      dir=$work/race$attempt
      "$tool" sweep "${campaign[@]}" --out "$dir" >"$work/a.out" 2>"$work/a.err" &
      a=$!
      "$tool" sweep "${other[@]}" --out "$dir" >"$work/b.out" 2>"$work/b.err" &
      b=$!
      wait "$a"
      a_status=$?
      wait "$b"
      b_status=$?
      if [[ $a_status -eq 0 && $b_status -eq 2 ]]; then
        same_tables "$work/ref" "$dir"
      elif [[ $a_status -eq 2 && $b_status -eq 0 ]]; then
        same_tables "$work/other_ref" "$dir"
      else
        fail "attempt $attempt: the two campaigns exited $a_status and $b_status: $(cat "$work/a.err" "$work/b.err")"
      fi
    done
    ;;

  shards)
    # N shards cover every run exactly once; shards into one directory and
    # --collect give the threaded campaign's tables; Slurm's array variables
    # pick the shard.
    run 0 "$tool" sweep "${campaign[@]}" --out "$work/ref"
    : >"$work/all"
    for k in 1 2 3 4 5; do
      run 0 "$tool" sweep "${campaign[@]}" --shard $k/5 --dry-run --out "$work/s"
      sed -n '/^runs of this shard/,$p' "$work/out" | tail -n +2 >>"$work/all"
    done
    [[ $(wc -l <"$work/all") -eq 12 ]] || fail "the shards list $(wc -l <"$work/all") runs, not 12"
    [[ $(sort -u "$work/all" | wc -l) -eq 12 ]] || fail "a run is in two shards"
    for p in 0 1 2 3 4 5; do
      for r in 0 1; do
        grep -qx "$p $r" "$work/all" || fail "run ($p, $r) is in no shard"
      done
    done
    # Three shards at once into one directory.
    pids=()
    for k in 1 2 3; do
      "$tool" sweep "${campaign[@]}" --shard $k/3 --out "$work/s" >"$work/shard$k" 2>&1 &
      pids+=($!)
    done
    for pid in "${pids[@]}"; do
      wait "$pid" || fail "a concurrent shard failed: $(cat "$work"/shard*)"
    done
    # Collect before the last shard: exit 1, tables of what is there.
    run 0 "$tool" sweep "${campaign[@]}" --shard 1/3 --out "$work/partial"
    run 1 "$tool" sweep --collect "$work/partial"
    has err "8 of 12 runs are not finished"
    run 0 "$tool" sweep --collect "$work/s"
    same_tables "$work/ref" "$work/s"
    # Slurm job array --array=3-9:3 (tasks 3, 6, 9): SLURM_ARRAY_TASK_ID=6 is
    # shard 2 of 3.
    run 0 env SLURM_ARRAY_TASK_ID=6 SLURM_ARRAY_TASK_COUNT=3 SLURM_ARRAY_TASK_MIN=3 \
      SLURM_ARRAY_TASK_STEP=3 "$tool" sweep "${campaign[@]}" --dry-run --out "$work/s2"
    has out "shard 2/3, from SLURM_ARRAY_TASK_ID=6"
    run 0 "$tool" sweep "${campaign[@]}" --dry-run --shard 2/3 --out "$work/s3"
    diff <(sed -n '/^runs of this shard/,$p' "$work/out") \
      <(env SLURM_ARRAY_TASK_ID=6 SLURM_ARRAY_TASK_COUNT=3 SLURM_ARRAY_TASK_MIN=3 \
        SLURM_ARRAY_TASK_STEP=3 "$tool" sweep "${campaign[@]}" --dry-run --out "$work/s2" |
        sed -n '/^runs of this shard/,$p') >/dev/null || fail "Slurm task 6 is not shard 2/3"
    run 2 env SLURM_ARRAY_TASK_ID=7 SLURM_ARRAY_TASK_COUNT=3 SLURM_ARRAY_TASK_MIN=3 \
      SLURM_ARRAY_TASK_STEP=3 "$tool" sweep "${campaign[@]}" --dry-run --out "$work/s2"
    has err "pass --shard K/N"
    run 2 "$tool" sweep --collect "$work/nowhere"
    has err "sweep.toml: no such file"
    ;;

  mpi)
    # Under mpirun -np 3, rank 0 deals the runs to two workers; the output is
    # the threaded one, byte for byte.
    # MRTASIM_REQUIRE_MPI=1 (set by CMake when the tool is built with MPI)
    # turns a missing mpirun into a failure instead of a skip.
    mpirun=${MRTASIM_MPIRUN:-$(command -v mpirun)}
    if [[ -z $mpirun ]]; then
      [[ ${MRTASIM_REQUIRE_MPI:-0} == 1 ]] && fail "the tool has MPI but mpirun is missing"
      echo "SKIP: no mpirun"
      exit 77
    fi
    run 0 "$tool" sweep "${campaign[@]}" --out "$work/threads"
    flags=(--oversubscribe)
    [[ $(id -u) -eq 0 ]] && flags+=(--allow-run-as-root)
    # Open MPI in a container may lack cross-memory attach; shared memory
    # without it is as correct.
    export OMPI_MCA_btl_vader_single_copy_mechanism=none
    # Open MPI's plugins leak at MPI_Finalize (and are unloaded, so the
    # frames cannot be suppressed by library); under AddressSanitizer the
    # ranks skip leak detection. The threaded cases check mrtasim's own code.
    export ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0
    "$mpirun" -np 3 "${flags[@]}" "$tool" sweep "${campaign[@]}" --out "$work/mpi" \
      >"$work/out" 2>"$work/err"
    got=$?
    if grep -q "built without MPI" "$work/err"; then
      [[ ${MRTASIM_REQUIRE_MPI:-0} == 1 ]] && fail "the tool was meant to be built with MPI"
      echo "SKIP: this mrtasim was built without MPI"
      exit 77
    fi
    [[ $got -eq 0 ]] || fail "mpirun -np 3 exited $got"
    same_tables "$work/threads" "$work/mpi"
    # Rank 0 leaving early (a dry run, a refusal) releases the workers.
    run 0 timeout 120 "$mpirun" -np 3 "${flags[@]}" "$tool" sweep "${campaign[@]}" --dry-run \
      --out "$work/mpi"
    has out "12 of these runs are done, 0 to run"
    run 2 timeout 120 "$mpirun" -np 3 "${flags[@]}" "$tool" sweep "${campaign[@]}" \
      --set tasks.laxity=3 --out "$work/mpi"
    has err "other scenario inputs"
    # Bad input under MPI: every rank stops, rank 0 says why.
    "$mpirun" -np 3 "${flags[@]}" "$tool" sweep "$baseline" --vary robots=4,0 --out "$work/bad" \
      >"$work/out" 2>"$work/err"
    got=$?
    [[ $got -ne 0 ]] || fail "a bad campaign under mpirun exited 0"
    has err "sweep point 1 (robots=0)"
    [[ -e $work/bad ]] && fail "a refused MPI sweep wrote $work/bad"
    # A plugin that crashes on a worker rank (in the rank's child process)
    # fails its outcome there; the run files are the threaded ones.
    if [[ $# -ge 1 ]]; then
      crash_scenario "$1" segv "$work/crash.toml"
      run 1 "$tool" sweep "$work/crash.toml" --vary robots=2,3 -q --out "$work/crash-threads"
      "$mpirun" -np 3 "${flags[@]}" "$tool" sweep "$work/crash.toml" --vary robots=2,3 \
        --out "$work/crash-mpi" >"$work/out" 2>"$work/err"
      got=$?
      [[ $got -ne 0 ]] || fail "an MPI sweep with a crashed run exited 0"
      has err "mrtasim: failed: point 1 (robots=3) replication 0: crash: allocator 'crash' at cycle 5: robot_turn of robot 1 crashed: SIGSEGV (segmentation fault)"
      same_tables "$work/crash-threads" "$work/crash-mpi"
    fi
    true
    ;;

  failed_run)
    # A failing allocator is recorded, reported and counted out of the
    # statistics; the others' results are kept; exit 1.
    plugin=$1
    failing_scenario "$plugin" "$work/failing.toml"
    run 1 "$tool" sweep "$work/failing.toml" --vary robots=2,3 --out "$work/f"
    has err "failed: point 0 (robots=2) replication 0: failing:"
    has err "deliberate error at cycle 3"
    [[ $(grep -c ',local,' "$work/f/runs.csv") -eq 2 ]] || fail "local's rows are missing"
    grep -q ',failing,' "$work/f/runs.csv" && fail "a failed run has a row in runs.csv"
    grep -q '^scenario,0,2,failing,completed,0,,,,$' "$work/f/aggregate.csv" ||
      grep -q ',failing,completed,0,,,,$' "$work/f/aggregate.csv" ||
      fail "aggregate.csv should have n = 0 for the failed allocator"
    # A failed run is a finished result: it is not run again.
    run 1 "$tool" sweep "$work/failing.toml" --vary robots=2,3 --out "$work/f"
    has out "0 runs done now, 2 were already done"
    ;;

  crashed_run)
    # A plugin that crashes is recorded as a failed run (the campaign goes
    # on); running again does not run it again. One killed from outside
    # (SIGKILL: out of memory, a user) is not a result: the sweep stops,
    # records nothing, and runs it when resumed.
    plugin=$1
    crash_scenario "$plugin" segv "$work/crash.toml"
    run 1 "$tool" sweep "$work/crash.toml" --vary robots=2,3 --out "$work/c"
    has err "mrtasim: failed: point 0 (robots=2) replication 0: crash: allocator 'crash' at cycle 5: robot_turn of robot 1 crashed: SIGSEGV (segmentation fault)"
    has err "mrtasim: failed: point 1 (robots=3) replication 0: crash: allocator 'crash' at cycle 5: robot_turn of robot 1 crashed: SIGSEGV (segmentation fault)"
    [[ $(grep -c ',local,' "$work/c/runs.csv") -eq 2 ]] || fail "local's rows are missing"
    [[ $(grep -c ',auction,' "$work/c/runs.csv") -eq 2 ]] || fail "auction's rows are missing"
    [[ $(grep -l '^failed crash$' "$work/c/runs/"*.run | wc -l) -eq 2 ]] ||
      fail "the run files do not record crash as failed"
    run 1 "$tool" sweep "$work/crash.toml" --vary robots=2,3 --out "$work/c"
    has out "0 runs done now, 2 were already done"
    has err "crashed: SIGSEGV (segmentation fault)"

    # A run killed from outside is no result: the campaign stops (exit 3, as
    # for any reason the campaign could not go on) and the run stays to do.
    crash_scenario "$plugin" kill "$work/kill.toml"
    run 3 "$tool" sweep "$work/kill.toml" --vary robots=2,3 --out "$work/k"
    has err "robot_turn of robot 1 was interrupted: its process was killed by SIGKILL"
    has err "they are kept: run the same command again to resume"
    ls "$work/k/runs/"*.run >/dev/null 2>&1 && fail "a killed run was recorded"
    run 0 "$tool" sweep "$work/kill.toml" --vary robots=2,3 --out "$work/k" --dry-run
    has out "0 of these runs are done, 2 to run"

    # --in-process: the crash ends the sweep itself, as before (134: SIGABRT).
    crash_scenario "$plugin" abort "$work/abort.toml"
    run 134 "$tool" sweep "$work/abort.toml" --vary robots=2 --in-process -q --out "$work/a"
    ;;

  *)
    echo "unknown case $case_name" >&2
    exit 2
    ;;
esac
echo "ok [$case_name]"
