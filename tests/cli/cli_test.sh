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
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
baseline=$root/scenarios/baseline.toml
work=$(mktemp -d "${TMPDIR:-/tmp}/mrtasim_cli.XXXXXX")
trap 'rm -rf "$work"' EXIT

fail() {
  echo "FAIL [$case_name]: $*" >&2
  for stream in out err; do
    if [[ -s $work/$stream ]]; then
      echo "--- std$stream:" >&2
      head -n 40 "$work/$stream" >&2
    fi
  done
  exit 1
}

# run EXPECTED_EXIT CMD...: runs CMD, output in $work/out and $work/err.
run() {
  local want=$1
  shift
  "$@" >"$work/out" 2>"$work/err"
  local got=$?
  if [[ $got -ne $want ]]; then
    fail "'$*' exited $got, expected $want"
  fi
}

# has STREAM TEXT: the stream (out|err) contains TEXT literally.
has() {
  grep -qF -- "$2" "$work/$1" || fail "std$1 does not contain: $2"
}
# matches STREAM ERE: some line of the stream matches the extended regex.
matches() {
  grep -qE -- "$2" "$work/$1" || fail "std$1 has no line matching: $2"
}

case $case_name in
  help)
    # Global and per-command help exit 0 and print the usage.
    run 0 "$tool" --help
    has out "usage: mrtasim <command> [options]"
    has out "plugins"
    run 0 "$tool" run --help
    has out "usage: mrtasim run SCENARIO"
    has out "--no-timing"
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
    has out "baseline.toml: ok (7 robots, 3 areas, 800 cycles, allocators: local)"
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
    run 0 "$tool" run "$baseline" --no-timing --quiet --out "$work/generated"
    run 0 "$tool" run "$work/replay.toml" --no-timing --quiet --out "$work/replayed"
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
    # Two runs without timing are byte-identical; another seed is not.
    run 0 "$tool" run "$baseline" --no-timing --out "$work/a"
    has out "wrote "
    run 0 "$tool" run "$baseline" --no-timing --out "$work/b"
    for f in summary.json cycles.csv; do
      [[ -s $work/a/$f ]] || fail "run wrote no $f"
      cmp "$work/a/$f" "$work/b/$f" || fail "$f differs between two identical runs"
    done
    run 0 "$tool" run "$baseline" --no-timing --seed 2 --out "$work/c"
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

  run_failed)
    # A plugin that reports an error: exit 1 with its message on stderr; the
    # other allocators' results are still written.
    plugin=$1
    cat >"$work/failing.toml" <<EOF
cycles = 10
warmup = 0
robots = 2
allocators = ["local", "failing"]
[failing]
plugin = "$plugin"
EOF
    run 1 "$tool" run "$work/failing.toml" --no-timing --out "$work/results"
    has err "mrtasim: allocator 'failing' at cycle 3: robot_turn failed: failing fixture: deliberate error at cycle 3"
    [[ -s $work/results/summary.json ]] || fail "no summary.json after a failed allocator"
    grep -q '"local"' "$work/results/summary.json" || fail "summary.json lacks local's results"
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

  *)
    fail "unknown case '$case_name'"
    ;;
esac
echo "ok [$case_name]"
