#!/usr/bin/env bash
# Bakes every glTF/GLB/VRM under an asset tree again and again and counts
# every nonzero exit of a bake that succeeded once as a failure: a crash at
# exit after the output was written is still a failed bake for a CI job.
#
#   repeat_bake.sh TOONBAKE ASSETS_DIR OUT_DIR RUNS [SHARD/SHARDS]
#
# An asset whose first bake exits 1 (refused with an error line) is not
# loadable and is skipped; a first bake that exits with anything else (a
# crash, a signal, a usage error) is a failure too. Assets are split into
# shards by their position in the sorted list (shard K of N takes every Nth).
# Prints one line per failure and a summary; exits 1 when anything failed.
set -uo pipefail
toonbake=$1 assets=$2 out=$3 runs=$4 shard=${5:-1/1}
k=${shard%/*} n=${shard#*/}
mkdir -p "$out"

mapfile -t files < <(cd "$assets" && find . -type f \( -name '*.gltf' -o -name '*.glb' -o -name '*.vrm' \) | LC_ALL=C sort)
loadable=0 refused=0 bakes=0 failures=0 index=0
for f in "${files[@]}"; do
  index=$((index + 1))
  (((index - 1) % n == k - 1)) || continue
  target="$out/asset-$index.glb"
  "$toonbake" bake "$assets/$f" -o "$target" -q >/dev/null 2>"$out/err.txt"
  rc=$?
  bakes=$((bakes + 1))
  if ((rc == 1)); then
    refused=$((refused + 1))
    continue
  fi
  if ((rc != 0)); then
    failures=$((failures + 1))
    echo "FAIL $f: first bake exited $rc: $(head -c 300 "$out/err.txt")"
    continue
  fi
  loadable=$((loadable + 1))
  first=$(sha256sum <"$target")
  for ((r = 2; r <= runs; r++)); do
    # Thread counts 1, 2 and all cores in turn: the bytes may not depend on them.
    "$toonbake" bake "$assets/$f" -o "$target" -q --threads $((r % 3)) >/dev/null 2>"$out/err.txt"
    rc=$?
    bakes=$((bakes + 1))
    if ((rc != 0)); then
      failures=$((failures + 1))
      echo "FAIL $f: bake $r of $runs exited $rc: $(head -c 300 "$out/err.txt")"
    elif [[ "$(sha256sum <"$target")" != "$first" ]]; then
      failures=$((failures + 1))
      echo "FAIL $f: bake $r of $runs (--threads $((r % 3))) wrote other bytes than bake 1"
    fi
  done
  rm -f "$target"
done
echo "repeat_bake shard $shard: $loadable loadable assets x $runs runs, $refused refused, $bakes bakes, $failures failures"
((failures == 0))
