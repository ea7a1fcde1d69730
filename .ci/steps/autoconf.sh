#!/usr/bin/env bash
# Automatic configuration (issue 13): the chooser's tests, then the `auto` bench in
# criterion's one-iteration mode (small scenes; checks every configuration answers alike,
# writes no tables). Cost on 2 cores: ~2 min for the tests (debug, proptests included),
# ~3-5 min for the bench build in release plus ~1-2 min to run it.
set -euo pipefail
cargo test -p slicemask-tests --test auto
cargo bench -p slicemask-benches --bench auto -- --test
