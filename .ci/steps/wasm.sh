#!/usr/bin/env bash
# CI step of the WASM package (helper `wasm`, issue 16):
#   1. std-adapters/wasm/build.sh: both .wasm variants, wasm-bindgen, wasm-opt -Oz, npm pack;
#   2. the tarball's file list and the gzipped size of each .wasm (printed; over 30 KB is
#      reported, and fails only with WASM_SIZE_STRICT=1, see the README's WASM section);
#   3. the node tests over the PACKED package: the tarball installed into a temp dir;
#   4. the Chromium test of the demo page (Debian's chromium, playwright-core from npm),
#      serving the installed package; prints fps, ratios and sizes.
# Cost on 2 cores: wasm-bindgen-cli compile ~6-25 min the first time (cached in ~/.cargo/bin
# after), two release builds of the crate ~2-4 min each, node tests ~1 min, Chromium ~1 min.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
CRATE="$ROOT/std-adapters/wasm"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo

step() { printf '\n==> wasm: %s (%s)\n' "$*" "$(date -u +%H:%M:%S)"; }

step "build the package"
bash "$CRATE/build.sh"
TARBALL="$(ls "$ROOT"/target/wasm-pkg/slicemask-wasm-*.tgz)"

step "tarball contents"
listing="$(tar -tzf "$TARBALL" | sort)"
echo "$listing"
expected="package/README.md
package/dist/baseline/slicemask.js
package/dist/baseline/slicemask_bg.wasm
package/dist/simd128/slicemask.js
package/dist/simd128/slicemask_bg.wasm
package/index.d.ts
package/index.js
package/package.json"
if [ "$listing" != "$expected" ]; then
    echo "unexpected tarball contents; expected:" >&2
    echo "$expected" >&2
    exit 1
fi

step "sizes"
LIMIT=$((30 * 1024))
over=0
for variant in baseline simd128; do
    wasm="package/dist/$variant/slicemask_bg.wasm"
    raw=$(tar -xzOf "$TARBALL" "$wasm" | wc -c)
    gz=$(tar -xzOf "$TARBALL" "$wasm" | gzip -9 | wc -c)
    verdict=ok
    if [ "$gz" -gt "$LIMIT" ]; then
        verdict="OVER the 30 KB target"
        over=1
    fi
    echo "size $variant: $raw bytes, $gz bytes gzipped ($verdict)"
done
if [ "$over" = 1 ] && [ "${WASM_SIZE_STRICT:-0}" = 1 ]; then
    exit 1
fi

step "node tests over the packed package"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
(cd "$WORK" && npm init -y >/dev/null && npm install --no-audit --no-fund "$TARBALL")
cp -r "$CRATE/npm/test" "$WORK/test"
(cd "$WORK" && node --test test/*.test.mjs)

step "chromium test of the demo page"
if ! command -v chromium >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get install -y chromium || { $SUDO apt-get update && $SUDO apt-get install -y chromium; }
fi
(cd "$CRATE/browser-test" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund)
SLICEMASK_WASM_PKG="$WORK/node_modules/slicemask-wasm" \
    node --test "$CRATE/browser-test/browser.test.mjs"
