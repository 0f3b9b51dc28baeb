# The shared part of the command-line test scripts (cli_test.sh,
# sweep_test.sh, ../plot/plot_test.sh), sourced after they set $case_name: a fresh work directory
# removed on exit, and the checks. Each check prints what it saw and exits 1
# on a mismatch.
here=$(cd "$(dirname "${BASH_SOURCE[1]}")" && pwd)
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

# failing_scenario PLUGIN FILE: a short scenario running local beside the
# failing fixture plugin (tests/fixtures/failing.c, an error at cycle 3).
failing_scenario() {
  cat >"$2" <<EOF
cycles = 10
warmup = 0
robots = 2
allocators = ["local", "failing"]
[failing]
plugin = "$1"
EOF
}

# crash_scenario PLUGIN HOW FILE: local and auction beside the crash fixture
# (tests/fixtures/crash.c), which fails as HOW says from cycle 5 in robot 1's
# turn (or answer). Named "crash" whatever FILE is called, so its results
# compare with those of a run of local and auction alone (crash_reference).
crash_scenario() {
  cat >"$3" <<EOF2
name = "crash"
cycles = 12
warmup = 0
robots = 3
allocators = ["local", "auction", "crash"]
[transfer]
range = "all"
[crash]
plugin = "$1"
how = "$2"
robot = 1
EOF2
}
crash_reference() {
  cat >"$1" <<EOF2
name = "crash"
cycles = 12
warmup = 0
robots = 3
allocators = ["local", "auction"]
[transfer]
range = "all"
EOF2
}
