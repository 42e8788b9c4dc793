#!/usr/bin/env bash
# Runs the fuzz targets (cargo-fuzz / libFuzzer, nightly), one after the
# other, each until N executions or T seconds, whichever comes first, on
# its corpus in fuzz/corpus/<target>/ (new inputs are added there, so the
# next run starts deeper), and prints executions and coverage per target.
#
#   fuzz/run.sh [run] [-n RUNS] [-t SECONDS] [TARGET...]   default 1000000 runs / 600 s, every target
#   fuzz/run.sh smoke [-t SECONDS] [TARGET...]             a few seconds each (CI; default 5 s)
#   fuzz/run.sh cmin [TARGET...]                           minimize the corpora in place
#   fuzz/run.sh seed [DATA]                                add seeds made from the real files
#                                                          (../shared/data; fuzz/make_seeds.py)
#
# Needs `rustup toolchain install nightly` and `cargo install cargo-fuzz`.
# Crashes are written to fuzz/artifacts/<target>/; replay one with
# `cargo +nightly fuzz run -s none -O -a TARGET FILE`, and on stable with
# `cargo test --test fuzz_corpus` once it is in fuzz/regressions/<target>/.
# Environment: NICE (default 15), RSS_MB (default 2048: -rss_limit_mb and
# -malloc_limit_mb).
set -euo pipefail
cd "$(dirname "$0")"

TARGETS_ALL=(reader_bgeo reader_vtk reader_vtu reader_ply reader_text discover preset scene_json state_file)
mode=run
case "${1:-}" in run|smoke|cmin|seed) mode=$1; shift ;; esac
runs=1000000
seconds=600
[ "$mode" = smoke ] && seconds=5
while [ $# -gt 0 ]; do
    case "$1" in
        -n) runs=$2; shift 2 ;;
        -t) seconds=$2; shift 2 ;;
        -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
        *) break ;;
    esac
done
if [ "$mode" = seed ]; then
    data=${1:-../../shared/data}
    out=$(mktemp -d)
    exe=""
    if [ -x ../target/release/kanagawa ]; then exe=$(realpath ../target/release/kanagawa); fi
    KANAGAWA=$exe python3 make_seeds.py "$out/seeds" "$data"
    for d in "$out"/seeds/*/; do
        t=$(basename "$d")
        mkdir -p "corpus/$t"
        cp -n "$d"* "corpus/$t/"
    done
    rm -rf "$out"
    echo "seeds added to fuzz/corpus/; minimize with: fuzz/run.sh cmin"
    exit 0
fi
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${TARGETS_ALL[@]}")

NICE=${NICE:-15}
RSS_MB=${RSS_MB:-2048}
FUZZ=(nice -n "$NICE" cargo +nightly fuzz)
# No sanitizer (safe Rust; 2-3x the executions), optimized, with debug
# assertions and overflow checks.
BUILD=(-s none -O -a)

"${FUZZ[@]}" build "${BUILD[@]}" >/dev/null

mkdir -p logs
if [ "$mode" = cmin ]; then
    for t in "${targets[@]}"; do
        before=$(ls "corpus/$t" | wc -l)
        "${FUZZ[@]}" cmin "${BUILD[@]}" "$t" "corpus/$t" -- -rss_limit_mb="$RSS_MB" -timeout=60 >"logs/cmin-$t.log" 2>&1
        echo "$t: $before -> $(ls "corpus/$t" | wc -l) files, $(du -sh --apparent-size "corpus/$t" | cut -f1)"
    done
    exit 0
fi

mkdir -p logs
printf '%-12s %10s %8s %8s %8s %8s %7s %s\n' target execs seconds cov ft corpus crashes log
status=0
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "artifacts/$t"
    log="logs/$t.log"
    start=$(date +%s)
    set +e
    "${FUZZ[@]}" run "${BUILD[@]}" "$t" "corpus/$t" -- \
        -runs="$runs" -max_total_time="$seconds" \
        -rss_limit_mb="$RSS_MB" -malloc_limit_mb="$RSS_MB" -timeout=60 \
        -artifact_prefix="artifacts/$t/" -print_final_stats=1 >"$log" 2>&1
    rc=$?
    set -e
    elapsed=$(( $(date +%s) - start ))
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || true)
    last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
    cov=$(grep -o 'cov: [0-9]*' <<<"$last" | grep -o '[0-9]*' || true)
    ft=$(grep -o 'ft: [0-9]*' <<<"$last" | grep -o '[0-9]*' || true)
    # Crashes, timeouts, out-of-memory and leaks; not slow-unit-* (inputs
    # that took over 10 s, written for a look, which fail nothing).
    crashes=$(ls "artifacts/$t" 2>/dev/null | grep -cv '^slow-unit-' || true)
    printf '%-12s %10s %8s %8s %8s %8s %7s %s\n' "$t" "${execs:-?}" "$elapsed" "${cov:-?}" "${ft:-?}" \
        "$(ls "corpus/$t" | wc -l)" "$crashes" "fuzz/$log"
    if [ $rc -ne 0 ]; then
        status=1
        grep -E 'panicked|ERROR|SUMMARY|Test unit written' "$log" | head -5 | sed 's/^/    /'
    fi
done
exit $status
