#!/usr/bin/env bash
# Faults while writing (docs/reliability.md): toonbake killed with SIGKILL at
# many points of `bake` and `batch`, a full disk, a read-only output folder, the
# output folder removed in the middle of a batch, corrupt and truncated cache
# entries, and two batch runs sharing one cache. After each fault:
#   - every output file is either the old file (as it was before the run) or
#     the complete new one, byte for byte; a .gltf and its .bin belong together;
#   - the next normal run completes with exactly the reference bytes and leaves
#     no temporary files (so the cache never served a wrong or truncated file);
#   - a run that fails exits 1 with "toonbake: error: <file>: ..." lines, never
#     a signal or an internal error.
#
#   write_faults.sh TOONBAKE ASSETS_DIR WORK_DIR [KILL_POINTS]
#
# KILL_POINTS (default 12) kill times per killed scenario, spread evenly from
# 5 ms to 200 ms past the reference run's duration. The full-disk and
# read-only cases mount a tmpfs / a read-only bind mount, so they need root
# (CAP_SYS_ADMIN); without it they fail unless WRITE_FAULTS_NO_MOUNTS=1.
# Prints one line per failure and a summary; exits 1 when anything failed.
set -uo pipefail
toonbake=$(realpath "$1") assets=$(realpath "$2") work=$3 points=${4:-12}
# A run that was stopped half-way may have left its mounts in place.
umount "$work/mounts/full" "$work/mounts/ro" 2>/dev/null
rm -rf "$work" && mkdir -p "$work" && work=$(realpath "$work")
trap 'umount "$work/mounts/full" "$work/mounts/ro" 2>/dev/null' EXIT

failures=0 tried=0 killed=0 survived=0 torn_pairs=0
fail() {
  failures=$((failures + 1))
  echo "FAIL $*"
}
same() { cmp -s "$1" "$2"; }
now_ms() { date +%s%3N; }
seconds() { printf '%d.%03d' $(($1 / 1000)) $(($1 % 1000)); }
# Runs the command and sends it SIGKILL after $1 ms unless it ended; returns its
# exit status (137 when killed). Not timeout(1): it signals its whole process
# group, dies with it and leaves the killed child unreaped for a while.
kill_after() { # ms command...
  local ms=$1
  shift
  "$@" &
  local pid=$!
  sleep "$(seconds "$ms")"
  kill -KILL "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
}
# Every file below a folder, hidden ones included, as sorted relative paths.
listing() { (cd "$1" && find . -mindepth 1 \( -type f -o -type l \) | LC_ALL=C sort); }
# The kill times for a run that takes $1 ms.
kill_times() {
  local d=$1 i
  for ((i = 0; i < points; i++)); do echo $((5 + i * (d + 195) / (points > 1 ? points - 1 : 1))); done
}
# A failed run must exit 1 and say why: "toonbake: error: <file>: ..." from
# bake, "FAILED <asset>: <file>: ..." per asset from batch; never an internal error.
check_error_exit() { # what rc stderr-file
  local what=$1 rc=$2 err=$3
  if ((rc != 1)); then
    fail "$what: exited $rc, expected 1: $(head -c 300 "$err")"
  elif grep -q "internal error" "$err"; then
    fail "$what: internal error: $(head -c 300 "$err")"
  elif ! grep -q -E "^(toonbake: error: |FAILED )" "$err"; then
    fail "$what: no error line: $(head -c 300 "$err")"
  fi
}

fixture="$work/in/level.glb"
mkdir -p "$work/in"
"$toonbake" fixture vr-level --scale 1 -o "$fixture" >/dev/null || {
  echo "write_faults: cannot make the fixture" >&2
  exit 2
}
helmet="$assets/gltf-transform/packages/view/assets/DamagedHelmet.glb"
[ -f "$helmet" ] || {
  echo "write_faults: $helmet is missing" >&2
  exit 2
}

# ---- bake, killed ---------------------------------------------------------
# Outputs: the fixture as .glb, the helmet as a .gltf + .bin pair. The old
# outputs are bakes with other options (--no-lod), so old and new differ.
kill_bake() { # input output-name
  local input=$1 name=$2 stem=${2%.*} ext=${2##*.}
  local ref="$work/bake-ref" old="$work/bake-old" dir="$work/bake-out"
  rm -rf "$ref" "$old" && mkdir -p "$ref" "$old"
  local t0 t1
  t0=$(now_ms)
  "$toonbake" bake -q "$input" -o "$ref/$name" >/dev/null || {
    fail "bake $name: the reference bake failed"
    return
  }
  t1=$(now_ms)
  "$toonbake" bake -q --max-texture-size 64 --no-lod "$input" -o "$old/$name" >/dev/null || fail "bake $name: the old bake failed"
  local files=("$name")
  [ "$ext" = gltf ] && files+=("$stem.bin")
  same "$ref/$name" "$old/$name" && fail "bake $name: old and new outputs are the same bytes"
  local ms
  for ms in $(kill_times $((t1 - t0))); do
    tried=$((tried + 1))
    rm -rf "$dir" && cp -a "$old" "$dir"
    kill_after "$ms" "$toonbake" bake -q "$input" -o "$dir/$name" >/dev/null 2>"$work/err.txt"
    local rc=$? ok=1 state="" f
    ((rc == 137)) && killed=$((killed + 1))
    if ((rc != 0 && rc != 137)); then
      fail "bake $name killed at $ms ms: exited $rc: $(head -c 300 "$work/err.txt")"
      ok=0
    fi
    # Each output is old or new, and a pair is old + old or new + new.
    for f in "${files[@]}"; do
      if same "$dir/$f" "$old/$f"; then state+="o"
      elif same "$dir/$f" "$ref/$f"; then state+="n"
      else
        fail "bake $name killed at $ms ms: $f is neither the old nor the new file"
        ok=0
      fi
    done
    if [[ "$state" == "on" || "$state" == "no" ]]; then
      torn_pairs=$((torn_pairs + 1)) # the µs between the two renames: the next run completes the pair
    fi
    if listing "$dir" | grep -v -q -E "^\./(\.$stem\.(gltf|bin|glb)\.tmp-[0-9]+-.{6}|$stem\.(gltf|bin|glb))$"; then
      fail "bake $name killed at $ms ms: unexpected files: $(listing "$dir" | tr '\n' ' ')"
      ok=0
    fi
    # The next bake completes and clears what the killed one left.
    if ! "$toonbake" bake -q "$input" -o "$dir/$name" >/dev/null 2>"$work/err.txt"; then
      fail "bake $name after a kill at $ms ms: $(head -c 300 "$work/err.txt")"
      ok=0
    fi
    for f in "${files[@]}"; do same "$dir/$f" "$ref/$f" || {
      fail "bake $name after a kill at $ms ms: $f differs from the reference"
      ok=0
    }; done
    [ "$(listing "$dir")" = "$(listing "$ref")" ] || {
      fail "bake $name after a kill at $ms ms: left $(listing "$dir" | tr '\n' ' ')"
      ok=0
    }
    survived=$((survived + ok))
  done
}
kill_bake "$fixture" level.glb
kill_bake "$helmet" helmet.gltf

# ---- batch, killed ----------------------------------------------------------
# A tree of 8 assets (fixture copies and real files), one cache kept across
# all kill points, so kills land while entries are being looked up, restored
# and stored. The output folder starts as an older run's outputs (other options).
tree="$work/tree"
mkdir -p "$tree/levels" "$tree/real"
for i in 1 2 3 4 5; do cp "$fixture" "$tree/levels/l$i.glb"; done
cp "$helmet" "$tree/real/helmet.glb"
for f in vrm-specification/samples/VRMC_materials_mtoon_UV_Animation_Test/vrm/VRMC_materials_mtoon_UV_Animation_Test.vrm \
  gltf-transform/packages/extensions/test/in/BoxMeshopt.glb; do
  cp "$assets/$f" "$tree/real/"
done
batch_ref="$work/batch-ref" batch_old="$work/batch-old" cache="$work/cache"
t0=$(now_ms)
"$toonbake" batch "$tree" -o "$batch_ref" -q -j 2 >/dev/null 2>&1 || fail "batch: the reference run failed"
t1=$(now_ms)
"$toonbake" batch "$tree" -o "$batch_old" -q -j 2 --max-texture-size 64 --no-lod >/dev/null 2>&1 || fail "batch: the old run failed"
mapfile -t outputs < <(cd "$batch_ref" && find . -type f | LC_ALL=C sort)
((${#outputs[@]} == 8)) || fail "batch: the reference run wrote ${#outputs[@]} files, expected 8"
# Every output of $1 is the reference's or the old run's ($2 = "exact": the reference's only).
check_batch_outputs() { # dir what [exact]
  local dir=$1 what=$2 exact=${3:-} f
  for f in "${outputs[@]}"; do
    [ -e "$dir/$f" ] || { [ -z "$exact" ] && continue; }
    same "$dir/$f" "$batch_ref/$f" && continue
    [ -z "$exact" ] && [ -e "$batch_old/$f" ] && same "$dir/$f" "$batch_old/$f" && continue
    if [ -n "$exact" ]; then fail "$what: $f is not the reference file"; else fail "$what: $f is neither the old nor the new file"; fi
    return 1
  done
  if [ -n "$exact" ] && [ "$(listing "$dir")" != "$(listing "$batch_ref")" ]; then
    fail "$what: left $(listing "$dir" | grep '/\.' | tr '\n' ' ')"
    return 1
  fi
  return 0
}
for ms in $(kill_times $((t1 - t0))); do
  tried=$((tried + 1))
  out="$work/batch-out"
  rm -rf "$out" && cp -a "$batch_old" "$out"
  kill_after "$ms" "$toonbake" batch "$tree" -o "$out" --cache "$cache" -q -j 2 >/dev/null 2>"$work/err.txt"
  rc=$? ok=1
  ((rc == 137)) && killed=$((killed + 1))
  if ((rc != 0 && rc != 137)); then
    fail "batch killed at $ms ms: exited $rc: $(head -c 300 "$work/err.txt")"
    ok=0
  fi
  check_batch_outputs "$out" "batch killed at $ms ms" || ok=0
  # The next run, from the same cache, must give exactly the reference.
  "$toonbake" batch "$tree" -o "$out" --cache "$cache" -q -j 2 >/dev/null 2>"$work/err.txt" || {
    fail "batch after a kill at $ms ms: $(head -c 300 "$work/err.txt")"
    ok=0
  }
  check_batch_outputs "$out" "batch after a kill at $ms ms" exact || ok=0
  survived=$((survived + ok))
done
ls "$cache"/tmp 2>/dev/null | grep -q . && fail "batch: the cache's tmp/ still holds $(ls "$cache/tmp" | tr '\n' ' ')"

# ---- the output folder removed in the middle of a batch ---------------------
for ms in $(((t1 - t0) / 3)) $(((t1 - t0) * 2 / 3)); do
  out="$work/removed"
  rm -rf "$out"
  "$toonbake" batch "$tree" -o "$out" -q -j 1 >/dev/null 2>"$work/err.txt" &
  pid=$!
  sleep "$(seconds "$ms")"
  rm -rf "$out"
  wait "$pid"
  rc=$?
  if ((rc != 0)); then check_error_exit "batch with its output folder removed at $ms ms" "$rc" "$work/err.txt"; fi
  [ -d "$out" ] && check_batch_outputs "$out" "batch with its output folder removed at $ms ms"
  [ -d "$out" ] && listing "$out" | grep -q '/\.' && fail "batch with its output folder removed: temporaries left"
done

# ---- corrupt and truncated cache entries --------------------------------------
# Four entries damaged four ways; the next run must rebuild exactly those.
out="$work/cache-damage"
rm -rf "$out"
"$toonbake" batch "$tree" -o "$out" --cache "$cache" -q >/dev/null 2>&1 || fail "cache damage: the warm-up run failed"
mapfile -t entries < <(find "$cache" -mindepth 2 -maxdepth 2 -type d -not -path "$cache/tmp*" | LC_ALL=C sort)
if ((${#entries[@]} < 4)); then
  fail "cache damage: ${#entries[@]} cache entries, expected 8"
else
  payload() { find "$1" -type f -not -name meta.json | LC_ALL=C sort | head -n 1; }
  p=$(payload "${entries[0]}") && truncate -s $(($(stat -c %s "$p") / 2)) "$p"            # truncated
  p=$(payload "${entries[1]}") && printf '\x5a' | dd of="$p" bs=1 seek=100 conv=notrunc status=none # one byte flipped
  truncate -s 10 "${entries[2]}/meta.json"                                                          # meta.json cut short
  p=$(payload "${entries[3]}") && rm -f "$p"                                                        # a file missing
  rm -rf "$out"
  "$toonbake" batch "$tree" -o "$out" --cache "$cache" -q --report "$work/report.json" >/dev/null 2>"$work/err.txt" ||
    fail "cache damage: the run failed: $(head -c 300 "$work/err.txt")"
  check_batch_outputs "$out" "cache damage" exact
  cached=$(grep -o '"cached": *[0-9]*' "$work/report.json" | grep -o '[0-9]*$')
  corrupt=$(grep -c '"cacheEntryWasCorrupt": *true' "$work/report.json")
  [ "$cached" = 4 ] && [ "$corrupt" = 4 ] ||
    fail "cache damage: $cached served from the cache and $corrupt found corrupt, expected 4 and 4"
fi

# ---- two batch runs on one cache at once -------------------------------------
for round in 1 2 3; do
  rm -rf "$work/shared-cache" "$work/concurrent1" "$work/concurrent2"
  "$toonbake" batch "$tree" -o "$work/concurrent1" --cache "$work/shared-cache" -q -j 1 >/dev/null 2>"$work/err1.txt" &
  first=$!
  "$toonbake" batch "$tree" -o "$work/concurrent2" --cache "$work/shared-cache" -q -j 1 >/dev/null 2>"$work/err2.txt"
  rc2=$?
  wait "$first"
  rc1=$?
  ((rc1 == 0 && rc2 == 0)) || fail "concurrent batch round $round: exited $rc1 and $rc2: $(head -c 300 "$work/err1.txt" "$work/err2.txt")"
  check_batch_outputs "$work/concurrent1" "concurrent batch round $round (first)" exact
  check_batch_outputs "$work/concurrent2" "concurrent batch round $round (second)" exact
  rm -rf "$work/concurrent1"
  "$toonbake" batch "$tree" -o "$work/concurrent1" --cache "$work/shared-cache" -q --report "$work/report.json" >/dev/null 2>&1 ||
    fail "concurrent batch round $round: the third run failed"
  check_batch_outputs "$work/concurrent1" "concurrent batch round $round (third, from the cache)" exact
  grep -q '"cached": *8' "$work/report.json" || fail "concurrent batch round $round: the third run did not serve all 8 from the cache"
done

# ---- a full disk and a read-only output folder ---------------------------------
mounts="$work/mounts"
mkdir -p "$mounts/full" "$mounts/ro"
if mount -t tmpfs -o size=2m tmpfs "$mounts/full" 2>/dev/null; then
  # The fixture's bake (11 MB) cannot fit in 2 MiB; an old output beside it must survive.
  printf 'old output' >"$mounts/full/level.glb"
  printf 'old document' >"$mounts/full/helmet.gltf"
  printf 'old binary' >"$mounts/full/helmet.bin"
  listing "$mounts/full" >"$work/before.txt"
  for case in "$fixture level.glb" "$helmet helmet.gltf"; do
    set -- $case
    "$toonbake" bake -q "$1" -o "$mounts/full/$2" >/dev/null 2>"$work/err.txt"
    check_error_exit "bake onto a full disk ($2)" $? "$work/err.txt"
    grep -q "No space left on device" "$work/err.txt" || fail "bake onto a full disk ($2): $(head -c 300 "$work/err.txt")"
  done
  [ "$(cat "$mounts/full/level.glb")$(cat "$mounts/full/helmet.gltf")$(cat "$mounts/full/helmet.bin")" = "old outputold documentold binary" ] ||
    fail "bake onto a full disk: an old output changed"
  [ "$(listing "$mounts/full")" = "$(cat "$work/before.txt")" ] || fail "bake onto a full disk: left $(listing "$mounts/full" | tr '\n' ' ')"
  rm -f "$mounts/full"/*
  "$toonbake" batch "$tree" -o "$mounts/full/out" -q -j 2 >/dev/null 2>"$work/err.txt"
  check_error_exit "batch onto a full disk" $? "$work/err.txt"
  check_batch_outputs "$mounts/full/out" "batch onto a full disk"
  listing "$mounts/full/out" | grep -q '/\.' && fail "batch onto a full disk: temporaries left"
  umount "$mounts/full"
else
  if [ "${WRITE_FAULTS_NO_MOUNTS:-0}" = 1 ]; then echo "SKIPPED the full-disk case: cannot mount a tmpfs here (not root, or no CAP_SYS_ADMIN)"
  else fail "cannot mount a tmpfs (not root?): the full-disk case did not run"; fi
fi
printf 'old output' >"$mounts/ro/level.glb"
if mount --bind "$mounts/ro" "$mounts/ro" 2>/dev/null && mount -o remount,bind,ro "$mounts/ro" 2>/dev/null; then
  "$toonbake" bake -q "$fixture" -o "$mounts/ro/level.glb" >/dev/null 2>"$work/err.txt"
  check_error_exit "bake into a read-only folder" $? "$work/err.txt"
  grep -q "Read-only file system" "$work/err.txt" || fail "bake into a read-only folder: $(head -c 300 "$work/err.txt")"
  [ "$(cat "$mounts/ro/level.glb")" = "old output" ] || fail "bake into a read-only folder: the old output changed"
  "$toonbake" batch "$tree" -o "$mounts/ro/out" -q >/dev/null 2>"$work/err.txt"
  rc=$?
  ((rc == 1 || rc == 2)) || fail "batch into a read-only folder: exited $rc"
  grep -q -E "^(toonbake: error: |FAILED ).*Read-only file system" "$work/err.txt" ||
    fail "batch into a read-only folder: $(head -c 300 "$work/err.txt")"
  umount "$mounts/ro"
else
  if [ "${WRITE_FAULTS_NO_MOUNTS:-0}" = 1 ]; then echo "SKIPPED the read-only case: cannot make a read-only bind mount here"
  else fail "cannot make a read-only bind mount (not root?): the read-only case did not run"; fi
fi

echo "write faults: $survived of $tried kill points survived ($killed landed before the run ended; $torn_pairs left a .gltf/.bin pair half renamed, completed by the next run), $failures failures"
((failures == 0))
