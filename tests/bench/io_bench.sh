#!/usr/bin/env bash
# io_bench.sh — load + write throughput of toonbake against its peers, side by side in one run.
#
#   bash tests/bench/io_bench.sh TOONBAKE_BIN INPUT.glb [RUNS=5] [--json PATH]
#
# Times, RUNS times each and interleaved (A B C A B C ...), in a fresh temporary directory:
#   A  TOONBAKE_BIN bake INPUT -o out_toonbake.glb -q --no-toon-materials --outline-normals none
#   B  gltf-transform copy INPUT out_gt.glb          (tests/node_modules/.bin, node)
#   C  gltfpack -noq -i INPUT -o out_gp.glb          (tests/node_modules/.bin, node + wasm)
# and, the same way, each tool's no-op start-up (`--version` / `-v`), so that process and
# node start-up can be told apart from the work itself. One unrecorded warm-up round runs
# first (page cache, node's compile cache). Peak RSS comes from GNU time (`%M`); wall time
# from bash's EPOCHREALTIME around the call (GNU time's `%e` has only 10 ms resolution; it is
# kept in the JSON as a cross-check).
#
# Prints a markdown table; with --json PATH also writes the figures as JSON to PATH
# (conventionally tests/bench/results/io_bench.json).
# Exit: 0 all runs succeeded, 1 some tool failed, 2 usage error or missing prerequisite.
set -u -o pipefail
export LC_ALL=C # EPOCHREALTIME and printf must use '.' as the decimal point

usage() {
  [ $# -gt 0 ] && echo "io_bench.sh: $*" >&2
  echo "usage: bash tests/bench/io_bench.sh TOONBAKE_BIN INPUT.glb [RUNS=5] [--json PATH]" >&2
  exit 2
}

JSON_OUT=""
POS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --json) [ $# -ge 2 ] || usage "--json needs a path"; JSON_OUT="$2"; shift 2 ;;
    --json=*) JSON_OUT="${1#--json=}"; shift ;;
    -h|--help) usage ;;
    --) shift; POS+=("$@"); break ;;
    -*) usage "unknown option $1" ;;
    *) POS+=("$1"); shift ;;
  esac
done
if [ ${#POS[@]} -lt 2 ] || [ ${#POS[@]} -gt 3 ]; then usage "need TOONBAKE_BIN and INPUT"; fi
TOONBAKE="${POS[0]}"
INPUT="${POS[1]}"
RUNS="${POS[2]:-5}"
[[ "$RUNS" =~ ^[1-9][0-9]*$ ]] || usage "RUNS must be a positive integer, got '$RUNS'"

# --- prerequisites ---------------------------------------------------------------------------
if [ ! -x /usr/bin/time ]; then
  echo "io_bench.sh: /usr/bin/time (GNU time) is missing; install the Debian package 'time'" \
       "(apt-get install -y time)" >&2
  exit 2
fi
if [ -z "${EPOCHREALTIME:-}" ]; then
  echo "io_bench.sh: needs bash >= 5 (EPOCHREALTIME)" >&2
  exit 2
fi
command -v node >/dev/null || { echo "io_bench.sh: node is missing" >&2; exit 2; }

SCRIPT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
TESTS_DIR="$(dirname "$SCRIPT_DIR")"
NODE_BIN="$TESTS_DIR/node_modules/.bin"
for t in gltf-transform gltfpack; do
  if [ ! -x "$NODE_BIN/$t" ]; then
    echo "io_bench.sh: $NODE_BIN/$t not found; run 'npm ci' in $TESTS_DIR first" >&2
    exit 2
  fi
done

if [ "${TOONBAKE#*/}" != "$TOONBAKE" ]; then # a path: make it absolute (we cd below)
  [ -x "$TOONBAKE" ] || usage "TOONBAKE_BIN '$TOONBAKE' is not an executable file"
  TOONBAKE="$(cd "$(dirname "$TOONBAKE")" && pwd)/$(basename "$TOONBAKE")"
else
  TOONBAKE="$(command -v "$TOONBAKE")" || usage "TOONBAKE_BIN '${POS[0]}' not found in PATH"
fi
[ -f "$INPUT" ] || usage "INPUT '$INPUT' is not a file"
INPUT="$(cd "$(dirname "$INPUT")" && pwd)/$(basename "$INPUT")"
if [ -n "$JSON_OUT" ]; then
  mkdir -p "$(dirname "$JSON_OUT")" || exit 2
  JSON_OUT="$(cd "$(dirname "$JSON_OUT")" && pwd)/$(basename "$JSON_OUT")"
fi

WORK="$(mktemp -d "${TMPDIR:-/tmp}/io_bench.XXXXXX")" || exit 2
trap 'rm -rf "$WORK"' EXIT
cd "$WORK" || exit 2

# --- the tools -------------------------------------------------------------------------------
NAMES=("toonbake bake" "gltf-transform copy" "gltfpack -noq")
# Load + write only: the baking passes off, so all three tools do the same job (a copy).
TB_FLAGS=(-q --no-toon-materials --outline-normals none)
OUTS=("out_toonbake.glb" "out_gt.glb" "out_gp.glb")
work_cmd() {
  case "$1" in
    0) echo "$TOONBAKE bake $INPUT -o $WORK/${OUTS[0]} ${TB_FLAGS[*]}" ;;
    1) echo "$NODE_BIN/gltf-transform copy $INPUT $WORK/${OUTS[1]}" ;;
    2) echo "$NODE_BIN/gltfpack -noq -i $INPUT -o $WORK/${OUTS[2]}" ;;
  esac
}
STARTUP_ARGS=("--version" "--version" "-v")
STARTUP_BINS=("$TOONBAKE" "$NODE_BIN/gltf-transform" "$NODE_BIN/gltfpack")

RAW="$WORK/raw.tsv" # tool kind run rc t0 t1 time_e time_maxrss_kib
: >"$RAW"

# measure TOOL KIND RUN CMD...: run CMD under GNU time, append one row to $RAW.
measure() {
  local tool="$1" kind="$2" run="$3"; shift 3
  local tf="$WORK/time.out" log="$WORK/log.$tool.$kind"
  local t0 t1 rc last e m
  t0=$EPOCHREALTIME
  /usr/bin/time -f '%e %M' -o "$tf" "$@" >"$log" 2>&1
  rc=$?
  t1=$EPOCHREALTIME
  last="$(tail -n 1 "$tf" 2>/dev/null)"
  read -r e m <<<"$last"
  [[ "$e" =~ ^[0-9.]+$ ]] || e=nan
  [[ "$m" =~ ^[0-9]+$ ]] || m=0
  [ "$run" -gt 0 ] && printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' \
    "$tool" "$kind" "$run" "$rc" "$t0" "$t1" "$e" "$m" >>"$RAW"
  if [ "$rc" -ne 0 ] && [ ! -e "$log.reported" ]; then # tell the first failure of each step
    : >"$log.reported"
    echo "io_bench.sh: ${NAMES[$tool]} ($kind, run $run) exited $rc; last output:" >&2
    tail -n 5 "$log" | sed 's/^/    /' >&2
  fi
  return 0
}

# round RUN: one interleaved round of work, then of start-up (RUN 0 = warm-up, not recorded).
round() {
  local i
  for i in 0 1 2; do
    rm -f "$WORK/${OUTS[$i]}" # a failed run must not leave an earlier run's output behind
    case "$i" in
      0) measure 0 work "$1" "$TOONBAKE" bake "$INPUT" -o "$WORK/${OUTS[0]}" "${TB_FLAGS[@]}" ;;
      1) measure 1 work "$1" "$NODE_BIN/gltf-transform" copy "$INPUT" "$WORK/${OUTS[1]}" ;;
      2) measure 2 work "$1" "$NODE_BIN/gltfpack" -noq -i "$INPUT" -o "$WORK/${OUTS[2]}" ;;
    esac
  done
  for i in 0 1 2; do measure "$i" startup "$1" "${STARTUP_BINS[$i]}" "${STARTUP_ARGS[$i]}"; done
}

echo "io_bench: $(basename "$INPUT"), $RUNS runs + 1 warm-up, interleaved; $(nproc) cores (shared)" >&2
round 0
for ((r = 1; r <= RUNS; r++)); do
  echo "io_bench: run $r/$RUNS" >&2
  round "$r"
done

OUT_SIZES=()
for i in 0 1 2; do
  if [ -f "$WORK/${OUTS[$i]}" ]; then OUT_SIZES+=("$(stat -c %s "$WORK/${OUTS[$i]}")"); else OUT_SIZES+=(-1); fi
done

# --- statistics, table, JSON -----------------------------------------------------------------
node - "$RAW" "$INPUT" "$(stat -c %s "$INPUT")" "$RUNS" "$JSON_OUT" \
  "${NAMES[0]}" "${NAMES[1]}" "${NAMES[2]}" \
  "$(work_cmd 0)" "$(work_cmd 1)" "$(work_cmd 2)" \
  "${OUT_SIZES[0]}" "${OUT_SIZES[1]}" "${OUT_SIZES[2]}" \
  "${STARTUP_BINS[0]} ${STARTUP_ARGS[0]}" "${STARTUP_BINS[1]} ${STARTUP_ARGS[1]}" \
  "${STARTUP_BINS[2]} ${STARTUP_ARGS[2]}" "$(nproc)" <<'EOF'
const fs = require('fs');
const a = process.argv.slice(2);
const [rawPath, input, inputBytesS, runsS, jsonOut] = a;
const names = a.slice(5, 8), cmds = a.slice(8, 11), outSizes = a.slice(11, 14).map(Number);
const startupCmds = a.slice(14, 17), cores = Number(a[17]);
const inputBytes = Number(inputBytesS), MiB = 1024 * 1024;
const rows = fs.readFileSync(rawPath, 'utf8').split('\n').filter(Boolean).map((l) => {
  const [tool, kind, run, rc, t0, t1, e, m] = l.split('\t');
  return { tool: +tool, kind, run: +run, rc: +rc, wall: +t1 - +t0, e: +e, rssKiB: +m };
});
const median = (xs) => {
  if (!xs.length) return NaN;
  const s = [...xs].sort((x, y) => x - y), h = s.length >> 1;
  return s.length % 2 ? s[h] : (s[h - 1] + s[h]) / 2;
};
const round = (x, d) => (Number.isFinite(x) ? Number(x.toFixed(d)) : null);
const tools = names.map((name, i) => {
  const w = rows.filter((r) => r.tool === i && r.kind === 'work');
  const s = rows.filter((r) => r.tool === i && r.kind === 'startup');
  const failed = w.filter((r) => r.rc !== 0);
  const ok = w.length > 0 && failed.length === 0;
  const walls = w.map((r) => r.wall), rss = w.map((r) => r.rssKiB / 1024);
  const sOk = s.filter((r) => r.rc === 0);
  return {
    name, command: cmds[i], ok, failed_runs: failed.length,
    exit_codes: w.map((r) => r.rc),
    wall_s: walls.map((x) => round(x, 4)),
    gnu_time_e_s: w.map((r) => r.e),
    peak_rss_mib: rss.map((x) => round(x, 2)),
    median_s: median(walls), min_s: Math.min(...walls), max_s: Math.max(...walls),
    median_rss_mib: median(rss),
    startup_command: startupCmds[i],
    startup_median_s: sOk.length === s.length && s.length ? median(sOk.map((r) => r.wall)) : NaN,
    startup_median_rss_mib: sOk.length ? median(sOk.map((r) => r.rssKiB / 1024)) : NaN,
    output_bytes: outSizes[i] >= 0 ? outSizes[i] : null,
  };
});
const base = tools[0].ok ? tools[0].median_s : NaN;
for (const t of tools) {
  t.ratio_vs_toonbake = t.ok && base > 0 ? t.median_s / base : NaN;
  t.rss_per_input = t.ok && inputBytes > 0 ? (t.median_rss_mib * MiB) / inputBytes : NaN;
}
const f = (x, d) => (Number.isFinite(x) ? x.toFixed(d) : 'n/a');
const inMiB = inputBytes / MiB;
const lines = [];
lines.push(`Input: \`${input}\` (${f(inMiB, 2)} MiB), ${runsS} runs each, interleaved, after 1 warm-up; ` +
  `${cores} cores (shared). Start-up = median of a no-op run (\`--version\` / \`-v\`).`);
lines.push('');
lines.push('| tool | median wall s | min s | max s | start-up s | median peak RSS MiB | input MiB | output MiB | time vs toonbake | RSS / input |');
lines.push('|---|---:|---:|---:|---:|---:|---:|---:|---|---:|');
for (const [i, t] of tools.entries()) {
  const ratio = !t.ok ? `FAILED (${t.failed_runs}/${t.exit_codes.length} runs)`
    : i === 0 ? '1.0× (baseline)'
    : Number.isFinite(t.ratio_vs_toonbake) ? `${t.name} is ${f(t.ratio_vs_toonbake, 1)}× toonbake` : 'n/a';
  const g = (x, d) => (t.ok ? f(x, d) : 'n/a'); // a failed tool's timings mean nothing
  const perInput = Number.isFinite(t.rss_per_input) ? `${f(t.rss_per_input, 1)}×` : 'n/a';
  lines.push(`| ${t.name} | ${g(t.median_s, 3)} | ${g(t.min_s, 3)} | ${g(t.max_s, 3)} | ` +
    `${f(t.startup_median_s, 3)} | ${g(t.median_rss_mib, 1)} | ${f(inMiB, 2)} | ` +
    `${t.output_bytes == null ? 'n/a' : f(t.output_bytes / MiB, 2)} | ${ratio} | ${perInput} |`);
}
process.stdout.write(lines.join('\n') + '\n');
if (jsonOut) {
  const clean = (o) => JSON.parse(JSON.stringify(o, (k, v) => (typeof v === 'number' && !Number.isFinite(v) ? null : v)));
  const doc = {
    benchmark: 'io_bench', date: new Date().toISOString(), cores,
    input, input_bytes: inputBytes, input_mib: inMiB, runs: Number(runsS), warmup_runs: 1,
    order: 'interleaved: per round A B C (work) then A B C (start-up)',
    wall_clock: 'bash EPOCHREALTIME around /usr/bin/time; gnu_time_e_s is GNU time %e (10 ms resolution)',
    tools: tools.map((t) => ({ ...t, median_s: round(t.median_s, 4), min_s: round(t.min_s, 4),
      max_s: round(t.max_s, 4), median_rss_mib: round(t.median_rss_mib, 2),
      startup_median_s: round(t.startup_median_s, 4),
      startup_median_rss_mib: round(t.startup_median_rss_mib, 2),
      ratio_vs_toonbake: round(t.ratio_vs_toonbake, 3), rss_per_input: round(t.rss_per_input, 3) })),
    markdown: lines.join('\n'),
  };
  fs.writeFileSync(jsonOut, JSON.stringify(clean(doc), null, 2) + '\n');
  process.stderr.write(`io_bench: wrote ${jsonOut}\n`);
}
process.exitCode = tools.every((t) => t.ok) ? 0 : 1;
EOF
