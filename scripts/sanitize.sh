#!/usr/bin/env bash
# The sanitizer and fuzzing stage of the test command (scripts/test.sh runs it after ctest).
# One clang build in build-fuzz/ with the libraries under ASan + UBSan (-O1, assertions on, any
# report fatal) serves both halves:
#   tests: the libraries' unit tests that start no DDS process, then one multi-process test
#          (transport_multiprocess_test: the player and a frame sink over real DDS);
#   fuzz:  every libFuzzer target of tests/fuzz for COGMAP_FUZZ_SECONDS (default 20) each, two
#          at a time, from the seeds in tests/fuzz/corpus (new inputs go to a temporary folder,
#          never into the source tree). A crash fails the stage and leaves the input in
#          build-fuzz/fuzz-crashes/.
# Usage: scripts/sanitize.sh [tests|fuzz|all]   (default all; COGMAP_SANITIZE=0 in test.sh skips)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="$ROOT/build-fuzz"
WHAT="${1:-all}"
SECONDS_EACH="${COGMAP_FUZZ_SECONDS:-20}"
UNIT_TESTS=(config_test io_test state_test calib_test hd_test dg_test convert_test
  checkpoint_test expmap_test)
# Not yet here (measured 2026-12-18 in this build): localview_test (ASan: a 4-byte read one past
# an upper-layer link list in Debian's hnswlib 0.6.2, the _mm_prefetch of the next candidate in
# searchBaseLayer, hnswalg.h:214, from TemplateIndex::Add; in the library's header, not ours),
# grid_test (over its 120 s timeout at -O1), bvc_test (passes, after the CellKey shift fix, but
# took 570 s on two busy cores).
# In-process DDS and one multi-process test; Fast DDS 2.9's own statistics reader is deleted
# through a base of another size (new-delete-type-mismatch inside libfastrtps), hence the option.
MP_TESTS=(transport_node_test transport_multiprocess_test)
FUZZ_TARGETS=(fuzz_kitti fuzz_config fuzz_state fuzz_region_state fuzz_msg fuzz_png)
# Seed folders of each target (relative to tests/fuzz/corpus).
declare -A SEEDS=([fuzz_kitti]="calib times" [fuzz_config]=config [fuzz_state]=state
  [fuzz_region_state]=region_state [fuzz_msg]=msg [fuzz_png]=png)

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

configure() {
  [ -f "$BUILD/build.ninja" ] && return 0
  cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOGMAP_ONLY= \
    -DCOGMAP_FUZZ=ON -DCOGMAP_BUILD_BENCHMARKS=OFF \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    "-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined,fuzzer-no-link -fno-omit-frame-pointer -fno-sanitize-recover=all" \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" >/dev/null
}

run_tests() {
  local t0=$SECONDS regex
  ninja -C "$BUILD" "${UNIT_TESTS[@]}" "${MP_TESTS[@]}" cogmap-player frame_sink
  echo "sanitize: built the unit tests in $((SECONDS - t0)) s"
  regex="^($(IFS='|'; echo "${UNIT_TESTS[*]}"))\$"
  t0=$SECONDS
  ctest --test-dir "$BUILD" --output-on-failure -j2 -R "$regex"
  regex="^($(IFS='|'; echo "${MP_TESTS[*]}"))\$"
  fastdds shm clean >/dev/null 2>&1 || true
  ASAN_OPTIONS="$ASAN_OPTIONS:new_delete_type_mismatch=0" \
    ctest --test-dir "$BUILD" --output-on-failure -R "$regex"
  echo "sanitize: ${#UNIT_TESTS[@]} unit + ${#MP_TESTS[@]} multi-process tests passed under" \
    "ASan + UBSan in $((SECONDS - t0)) s"
}

# fuzz_one TARGET: a bounded run; prints the executed inputs; returns non-zero on a crash.
fuzz_one() {
  local target="$1" work="$2" dirs=() d
  for d in ${SEEDS[$target]}; do dirs+=("$ROOT/tests/fuzz/corpus/$d"); done
  mkdir -p "$work/$target/new" "$BUILD/fuzz-crashes"
  # TMPDIR: the targets' scratch files (fuzz_kitti, fuzz_png) go where this stage cleans up.
  if ! TMPDIR="$work/$target" "$BUILD/bin/$target" "$work/$target/new" "${dirs[@]}" \
      -max_total_time="$SECONDS_EACH" -timeout=20 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$BUILD/fuzz-crashes/$target-" >"$work/$target.log" 2>&1; then
    echo "sanitize: $target FAILED (log and input below)"
    tail -40 "$work/$target.log"
    return 1
  fi
  echo "sanitize: $target: $(grep -m1 -o 'number_of_executed_units: [0-9]*' "$work/$target.log" \
    | cut -d' ' -f2) inputs in ${SECONDS_EACH} s, no crash"
}

run_fuzz() {
  local t0=$SECONDS work pids=() failed=0 i
  ninja -C "$BUILD" "${FUZZ_TARGETS[@]}"
  echo "sanitize: built the fuzz targets in $((SECONDS - t0)) s"
  work="$(mktemp -d)"
  t0=$SECONDS
  # Two at a time (the two cores); each pair finishes before the next starts.
  for ((i = 0; i < ${#FUZZ_TARGETS[@]}; i += 2)); do
    pids=()
    fuzz_one "${FUZZ_TARGETS[i]}" "$work" & pids+=($!)
    if ((i + 1 < ${#FUZZ_TARGETS[@]})); then fuzz_one "${FUZZ_TARGETS[i + 1]}" "$work" & pids+=($!); fi
    for p in "${pids[@]}"; do wait "$p" || failed=1; done
  done
  rm -rf "$work"
  [ "$failed" -eq 0 ] || { echo "sanitize: a fuzz target crashed"; return 1; }
  echo "sanitize: ${#FUZZ_TARGETS[@]} fuzz targets, no crash, in $((SECONDS - t0)) s"
}

configure
case "$WHAT" in
  tests) run_tests ;;
  fuzz) run_fuzz ;;
  all) run_tests && run_fuzz ;;
  *) echo "usage: $0 [tests|fuzz|all]" >&2; exit 2 ;;
esac
