#!/usr/bin/env bash
# Bakes every asset under ../shared/assets with `toonbake batch` (default passes plus the
# options given) and runs the Khronos validator on each output whose input is
# validator-clean: any error fails (tests/validate_pairs.mjs).
#   bash tests/bake_all_validate.sh TOONBAKE_BIN ASSETS_DIR OUT_DIR [BAKE OPTIONS...]
set -euo pipefail
toonbake=$1 assets=$2 out=$3
shift 3
[ -d "$assets" ] || { echo "bake_all_validate: no $assets: skipped"; exit 0; }
rm -rf "$out"
mkdir -p "$out"
# Exit 1 is expected: some third-party documents are refused (one error line each).
set +e
"$toonbake" batch "$assets" -o "$out/baked" -j 2 -q --report "$out/report.json" "$@" >"$out/batch.log" 2>&1
rc=$?
set -e
[ "$rc" -le 1 ] || { echo "bake_all_validate: batch exited $rc"; tail -5 "$out/batch.log"; exit 1; }
node -e '
  const fs = require("fs"), path = require("path");
  const r = JSON.parse(fs.readFileSync(process.argv[1]));
  const lines = r.results.filter(x => x.status === "baked")
    .map(x => path.resolve(process.argv[3], x.input) + "\t" + x.output);
  fs.writeFileSync(process.argv[2], lines.join("\n") + "\n");
  console.log(`bake_all_validate: ${r.baked} baked, ${r.failed} refused of ${r.assets}`);
  if (r.baked < 390) { console.error("fewer bakes than the 395 loadable assets"); process.exit(1); }
' "$out/report.json" "$out/manifest.tsv" "$PWD"
node "$(dirname "$0")/validate_pairs.mjs" "$out/manifest.tsv"
