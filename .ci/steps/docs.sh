#!/usr/bin/env bash
# API docs of the whole workspace build without a single warning (broken or private links,
# missing docs). Cost: about 2 minutes on 2 cores after the test build (it reuses its
# dependencies' metadata; rustdoc runs on our 6 crates only).
set -euo pipefail
cd "$(dirname "$0")/../.."
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps
