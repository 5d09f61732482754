#!/usr/bin/env bash
# The real-client test (docs/testing.md#real-client-test): the files of
# tests/browser/real_client_cases.json, original and default bake, loaded by three.js r187's
# GLTFLoader with and without @pixiv/three-vrm 3.5.5's VRMLoaderPlugin in Debian's headless
# Chromium, each rendered from the camera `toonbake render --stats` frames the original with.
#   real_client_test.sh run TOONBAKE NODE ASSETS_DIR WORK_DIR
#       bake, render, write WORK_DIR/report.json and WORK_DIR/screenshots/*.png; fails only
#       when no report could be made (the checks below judge it)
#   real_client_test.sh check KIND NODE WORK_DIR     KIND: errors | draws | colours | fixture-colours
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
step=${1:?usage: real_client_test.sh run TOONBAKE NODE ASSETS WORK | check KIND NODE WORK}
case "$step" in
  run)
    cli=$2 node=$3 assets=$4 work=$5
    chromium=/usr/bin/chromium
    if [ ! -x "$chromium" ]; then
      echo "real_client_test.sh: $chromium absent: install Debian's chromium package (bash .ci/setup does)" >&2
      exit 1
    fi
    for m in three @pixiv/three-vrm puppeteer-core; do
      if [ ! -d "$here/../node_modules/$m" ]; then
        echo "real_client_test.sh: tests/node_modules/$m absent: run npm ci in tests/ (bash .ci/setup does)" >&2
        exit 1
      fi
    done
    rm -rf "$work/screenshots" "$work/report.json"
    mkdir -p "$work"
    "$node" "$here/real_client.mjs" prepare "$cli" "$assets" "$work"
    "$node" "$here/serve_and_render.mjs" "$work/job.json" "$work/report.json"
    ;;
  check)
    kind=$2 node=$3 work=$4
    exec "$node" "$here/real_client.mjs" check "$kind" "$work"
    ;;
  *)
    echo "real_client_test.sh: unknown step $step" >&2
    exit 2
    ;;
esac
