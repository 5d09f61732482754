#!/usr/bin/env bash
# Runs every fuzz target of a TOONBAKE_FUZZ build (docs/fuzzing.md):
#   (a) replays each committed regression input in tests/fuzz/regressions/<target>/
#       (each must run clean), then
#   (b) fuzzes for RUNS executions from the seed corpus, copied to a scratch
#       corpus first so that the seeds are never modified,
# and fails on the first crash, sanitizer report, timeout or OOM. Prints the
# executions and exec/s of every target.
#
#   tests/fuzz/run_fuzzers.sh BUILD_DIR RUNS
#
# The seeds come from BUILD_DIR/fuzz-seeds (made by seed_corpus.sh, which runs
# first when they are missing). Crash inputs land in BUILD_DIR/fuzz-artifacts/.
# Environment:
#   FUZZ_TARGETS="fuzz_glb ..."  only these targets
#   FUZZ_CORPUS_DIR=DIR          keep the corpus in DIR/<target> (seeded from
#                                the seeds when empty) instead of a scratch copy
#   FUZZ_EXTRA_ARGS="..."        more libFuzzer flags (e.g. -max_total_time=600
#                                with RUNS=-1 for a long run)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
BUILD_DIR="$(cd "${1:?usage: run_fuzzers.sh BUILD_DIR RUNS}" && pwd)"
RUNS="${2:?usage: run_fuzzers.sh BUILD_DIR RUNS}"
# shellcheck disable=SC2206 # split on purpose
TARGETS=(${FUZZ_TARGETS:-fuzz_glb fuzz_gltf fuzz_baked fuzz_toon_config fuzz_batch_manifest})
# shellcheck disable=SC2206 # split on purpose
EXTRA=(${FUZZ_EXTRA_ARGS:-})

max_len() {
  case "$1" in
    fuzz_toon_config | fuzz_batch_manifest) echo 4096 ;;
    fuzz_baked) echo 1048576 ;;
    *) echo 262144 ;;
  esac
}

dict() {
  case "$1" in
    fuzz_toon_config) echo "$here/toon_config.dict" ;;
    fuzz_batch_manifest) echo "$here/batch_manifest.dict" ;;
    *) echo "$here/gltf.dict" ;;
  esac
}

[ -d "$BUILD_DIR/fuzz-seeds" ] || "$here/seed_corpus.sh" "$BUILD_DIR"
artifacts="$BUILD_DIR/fuzz-artifacts"
mkdir -p "$artifacts"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# Errors a sanitizer finds abort the process (libFuzzer records the input);
# symbolized stacks need llvm-symbolizer (Debian: llvm-14).
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
if [ -z "${ASAN_SYMBOLIZER_PATH:-}" ] && ! command -v llvm-symbolizer >/dev/null; then
  for s in /usr/bin/llvm-symbolizer-14 /usr/lib/llvm-14/bin/llvm-symbolizer; do
    [ -x "$s" ] && export ASAN_SYMBOLIZER_PATH="$s" && break
  done
fi

status=0
summary=()
for t in "${TARGETS[@]}"; do
  bin="$BUILD_DIR/tests/fuzz/$t"
  [ -x "$bin" ] || { echo "run_fuzzers: $bin is missing (build the toonbake_fuzz target)" >&2; exit 2; }
  len=$(max_len "$t")

  # (a) The committed regressions: each input once.
  regressions=()
  if [ -d "$here/regressions/$t" ]; then
    while IFS= read -r -d '' f; do regressions+=("$f"); done < <(find "$here/regressions/$t" -type f -print0 | sort -z)
  fi
  if ((${#regressions[@]})); then
    if ! "$bin" -timeout=10 -rss_limit_mb=2048 "${regressions[@]}" >"$scratch/$t.replay.log" 2>&1; then
      echo "run_fuzzers: $t: a committed regression input fails:" >&2
      grep -E "Running:|ERROR|SUMMARY|==FUZZ==|runtime error" "$scratch/$t.replay.log" | tail -n 20 >&2
      status=1
      summary+=("$t: regression replay FAILED")
      continue
    fi
  fi

  # (b) Fuzzing from a copy of the seeds.
  if [ -n "${FUZZ_CORPUS_DIR:-}" ]; then
    corpus="$FUZZ_CORPUS_DIR/$t"
    mkdir -p "$corpus"
    [ -n "$(ls -A "$corpus")" ] || cp -r "$BUILD_DIR/fuzz-seeds/$t/." "$corpus/"
  else
    corpus="$scratch/$t"
    mkdir -p "$corpus"
    cp -r "$BUILD_DIR/fuzz-seeds/$t/." "$corpus/"
  fi
  log="$artifacts/$t.log"
  start=$(date +%s.%N)
  set +e
  "$bin" -runs="$RUNS" -seed=1 -max_len="$len" -timeout=10 -rss_limit_mb=2048 -dict="$(dict "$t")" -print_final_stats=1 \
    -artifact_prefix="$artifacts/$t-" "${EXTRA[@]}" "$corpus" >"$log" 2>&1
  rc=$?
  set -e
  seconds=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n1)
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+ corp: [0-9]+/[0-9]+[a-zA-Z]*' "$log" | tail -n1)
  line=$(printf '%-20s %10s execs %8s exec/s %7.1f s  %s' "$t" "${execs:-?}" "${rate:-?}" "$seconds" "$cov")
  if ((rc != 0)); then
    status=1
    line="$line  CRASH (exit $rc, log $log)"
    echo "run_fuzzers: $t found a crash:" >&2
    grep -E "ERROR|SUMMARY|==FUZZ==|runtime error|Test unit written|#[0-9]+ 0x" "$log" | head -n 40 >&2
  fi
  echo "$line"
  summary+=("$line")
done

echo
echo "run_fuzzers: summary (RUNS=$RUNS)"
printf '  %s\n' "${summary[@]}"
exit $status
