#!/usr/bin/env bash
# Soak: `toonbake batch` over a whole asset tree again and again for a while,
# without and with the cache (docs/reliability.md). For every run it records
# the run's own report (open file descriptors at its start and end, peak RSS)
# and samples the process's RSS once a second from outside. Fails when a run
# exits with anything but 0 or 1 (1: some assets are refused, which is their
# verdict, and must be the same count every run), when a run ends with more
# open descriptors than it started with, or when the peak RSS of the last
# run of a mode is more than 10% above the first's.
#
#   soak.sh TOONBAKE ASSETS_DIR WORK_DIR SECONDS [JOBS]
#
# Prints one line per run and a summary; exits 1 when anything failed.
set -uo pipefail
toonbake=$(realpath "$1") assets=$(realpath "$2") work=$3 seconds=$4 jobs=${5:-2}
rm -rf "$work" && mkdir -p "$work" && work=$(realpath "$work")
failures=0
fail() {
  failures=$((failures + 1))
  echo "FAIL $*"
}
field() { grep -o "\"$2\": *[0-9]*" "$1" | head -n 1 | grep -o '[0-9]*$'; }

end=$(($(date +%s) + seconds))
run=0 refused="" first_peak_off="" first_peak_on="" last_peak_off="" last_peak_on=""
printf '%-4s %-10s %8s %6s %6s %6s %12s %12s %16s\n' run mode seconds baked cached failed fds_start fds_end "peak_rss_MiB(max_sampled)"
while (($(date +%s) < end)) || ((run < 2)); do
  run=$((run + 1))
  # off, on (cold: bakes and stores), on (warm: restores), off, on, ...
  case $(((run - 1) % 3)) in
    0) mode=no-cache args=() ;;
    1) mode=cache args=(--cache "$work/cache") ;;
    2) mode=cache-warm args=(--cache "$work/cache") ;;
  esac
  rm -rf "$work/out"
  start=$(date +%s.%N)
  "$toonbake" batch "$assets" -o "$work/out" -q -j "$jobs" --report "$work/report.json" "${args[@]}" >/dev/null 2>"$work/err.txt" &
  pid=$!
  : >"$work/rss.txt"
  while kill -0 "$pid" 2>/dev/null; do
    awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status" >>"$work/rss.txt" 2>/dev/null
    sleep 1
  done
  wait "$pid"
  rc=$?
  took=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  if ((rc != 0 && rc != 1)); then
    fail "run $run ($mode): exited $rc: $(head -c 300 "$work/err.txt")"
    continue
  fi
  r="$work/report.json"
  failed=$(field "$r" failed) fd0=$(field "$r" openFilesAtStart) fd1=$(field "$r" openFilesAtEnd)
  peak=$(($(field "$r" peakResidentBytes) / 1048576))
  sampled=$(($(sort -n "$work/rss.txt" | tail -n 1) / 1024))
  printf '%-4s %-10s %8s %6s %6s %6s %12s %12s %10s(%s)\n' "$run" "$mode" "$took" "$(field "$r" baked)" \
    "$(field "$r" cached)" "$failed" "$fd0" "$fd1" "$peak" "$sampled"
  [ -z "$refused" ] && refused=$failed
  [ "$failed" = "$refused" ] || fail "run $run ($mode): $failed assets failed, the first run $refused"
  ((fd1 <= fd0)) || fail "run $run ($mode): $fd0 open descriptors at the start, $fd1 at the end"
  if [ "$mode" = no-cache ]; then
    first_peak_off=${first_peak_off:-$peak} last_peak_off=$peak
  elif [ "$mode" = cache-warm ]; then
    first_peak_on=${first_peak_on:-$peak} last_peak_on=$peak
  fi
done
for pair in "no-cache $first_peak_off $last_peak_off" "cache-warm $first_peak_on $last_peak_on"; do
  set -- $pair
  [ -n "${2:-}" ] && (($3 * 10 > $2 * 11)) && fail "$1: peak RSS grew from $2 MiB to $3 MiB"
done
echo "soak: $run runs in $seconds s, $failures failures"
((failures == 0))
