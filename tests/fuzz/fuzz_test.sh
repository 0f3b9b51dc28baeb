#!/usr/bin/env bash
# The libFuzzer targets under CTest (label `fuzz`):
#
#   fuzz_test.sh build BUILD_DIR CMAKE GENERATOR CLANGXX
#       configure and build this directory's project with clang into BUILD_DIR;
#       skipped (77) when clang++ or its libFuzzer runtime is missing
#   fuzz_test.sh run BUILD_DIR TARGET RUNS SECONDS
#       run fuzz_TARGET over corpus/TARGET with dict/TARGET.dict for RUNS
#       inputs (at most SECONDS), from a fixed seed so that a run is repeatable
#
# A crash, a sanitizer report, an undocumented exception or a failed check
# of the target fails the test; libFuzzer's input is then kept in
# BUILD_DIR/artifacts/TARGET/ (rerun it with `BUILD_DIR/fuzz_TARGET FILE`).
# New inputs found on the way go to BUILD_DIR/new/TARGET/, never into the
# corpus in the tree.
set -u
here=$(cd "$(dirname "$0")" && pwd)
mode=$1
build_dir=$2
shift 2
skip_note=$build_dir/skipped

skip() {
  mkdir -p "$build_dir"
  echo "skipped: $1" | tee "$skip_note"
  exit 77
}

case $mode in
  build)
    cmake=$1
    generator=$2
    cxx=${3:-}
    if [[ -z $cxx || $cxx == *NOTFOUND || ! -x $cxx ]]; then
      skip "no clang++ to build the fuzzers with (Debian package clang)"
    fi
    mkdir -p "$build_dir"
    probe=$build_dir/probe
    printf '%s\n' '#include <cstddef>' '#include <cstdint>' \
      'extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }' \
      >"$probe.cpp"
    if ! "$cxx" -fsanitize=fuzzer,address,undefined "$probe.cpp" -o "$probe" 2>"$probe.log"; then
      cat "$probe.log"
      skip "$cxx cannot link -fsanitize=fuzzer (the libFuzzer runtime: Debian package libclang-rt-dev)"
    fi
    rm -f "$skip_note"
    "$cmake" -S "$here" -B "$build_dir" -G "$generator" -DCMAKE_CXX_COMPILER="$cxx" || exit 1
    "$cmake" --build "$build_dir" || exit 1
    ;;

  run)
    target=$1
    runs=$2
    seconds=$3
    if [[ -f $skip_note ]]; then
      cat "$skip_note"
      exit 77
    fi
    binary=$build_dir/fuzz_$target
    [[ -x $binary ]] || { echo "FAIL: no $binary (did fuzz.build run?)"; exit 1; }
    new=$build_dir/new/$target
    artifacts=$build_dir/artifacts/$target
    rm -rf "$new" "$artifacts"
    mkdir -p "$new" "$artifacts"
    log=$build_dir/$target.log
    # Where a UBSan report came from; ASan prints its stack anyway.
    export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
    "$binary" -seed=1 -runs="$runs" -max_total_time="$seconds" -timeout=25 -rss_limit_mb=2048 \
      -dict="$here/dict/$target.dict" -artifact_prefix="$artifacts/" -print_final_stats=1 \
      "$new" "$here/corpus/$target" >"$log" 2>&1
    status=$?
    if ((status != 0)); then
      tail -n 200 "$log"
      echo "FAIL: fuzz_$target found an input that breaks it (exit $status):"
      ls -l "$artifacts"
      echo "rerun with: $binary $artifacts/<file>"
      exit 1
    fi
    # The seed corpus was read (INITED) and the run ended normally (Done).
    grep -E '^#[0-9]+[[:space:]]+INITED' "$log" || { cat "$log"; echo "FAIL: no INITED line"; exit 1; }
    grep -E '^Done [0-9]+ runs' "$log" || { cat "$log"; echo "FAIL: no Done line"; exit 1; }
    grep -E '^stat::' "$log"
    ;;

  *)
    echo "usage: fuzz_test.sh build|run BUILD_DIR ..." >&2
    exit 2
    ;;
esac
