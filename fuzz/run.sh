#!/usr/bin/env bash
# Fuzzes every target of the slicemask cargo-fuzz harness for a while, then reports.
#
#   fuzz/run.sh [SECONDS] [TARGET...]
#
# SECONDS per target (default 60); TARGETs default to all six: kernels, index_ops,
# hostile_input, scene_readers, rays and column_pairs. Installs the nightly toolchain and
# cargo-fuzz if missing.
# Corpora grow in fuzz/corpus/<target> (only the committed seed-* files are tracked);
# fuzz/seeds/<target> (committed: the corpora of the long runs, minimised, and past
# findings) is read as a second corpus and never written.
# findings land in fuzz/artifacts/<target>/ and fail the run. Builds go to fuzz/target.
# Prints, per target, exec/s, total execs and findings; exits 1 on any finding.
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
cd "$here"

seconds="${1:-60}"
if [ $# -gt 0 ]; then shift; fi
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(kernels index_ops hostile_input scene_readers rays column_pairs)
    build_all=1
fi
case "$seconds" in
    '' | *[!0-9]*) echo "usage: fuzz/run.sh [SECONDS] [TARGET...]" >&2; exit 2 ;;
esac

# The fuzz crate is its own workspace; keep its builds in fuzz/target.
unset CARGO_TARGET_DIR

if ! rustup toolchain list | grep -q '^nightly'; then
    rustup toolchain install nightly --profile minimal
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --locked
fi

logs="$here/target/fuzz-logs"
mkdir -p "$logs"

# One build of every target first, so each run's time is spent fuzzing.
if [ "${build_all:-0}" = 1 ]; then
    cargo +nightly fuzz build
else
    for t in "${targets[@]}"; do cargo +nightly fuzz build "$t"; done
fi

findings_of() {
    find "artifacts/$1" -maxdepth 1 -type f \
        \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) \
        2>/dev/null | sort
}

failed=0
summary=()
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "artifacts/$t"
    before="$(findings_of "$t")"
    log="$logs/$t.log"
    echo "=== $t: ${seconds}s (log: $log)"
    set +e
    corpora=("corpus/$t")
    if [ -d "seeds/$t" ]; then corpora+=("seeds/$t"); fi
    cargo +nightly fuzz run "$t" "${corpora[@]}" -- \
        -max_total_time="$seconds" -timeout=120 -print_final_stats=1 >"$log" 2>&1
    status=$?
    set -e
    execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n1)"
    rate="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n1)"
    if [ -z "$execs" ]; then
        # A crash ends the run before the final stats: take the last status line.
        last="$(grep -E '^#[0-9]+' "$log" | tail -n1 || true)"
        execs="$(sed -n 's/^#\([0-9]*\).*/\1/p' <<<"$last")"
        rate="$(sed -n 's/.*exec\/s: \([0-9]*\).*/\1/p' <<<"$last")"
    fi
    new="$(comm -13 <(printf '%s\n' "$before") <(findings_of "$t") | sed '/^$/d')"
    count="$(printf '%s' "$new" | grep -c . || true)"
    if [ "$status" -ne 0 ] || [ "$count" -gt 0 ]; then
        failed=1
        echo "!!! $t: exit status $status, $count new finding(s):"
        printf '    %s\n' $new
        grep -m1 -A4 'panicked at' "$log" | sed 's/^/    /' || true
        echo "    replay: cargo +nightly fuzz run $t <artifact>"
    fi
    summary+=("$(printf '%-14s %10s %12s %9s' "$t" "${rate:-?}" "${execs:-?}" "$count")")
done

echo
printf '%-14s %10s %12s %9s\n' target exec/s execs findings
printf '%s\n' "${summary[@]}"
if [ "$failed" -ne 0 ]; then
    echo "fuzzing found problems (see above)" >&2
    exit 1
fi
echo "no findings"
