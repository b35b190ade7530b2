#!/usr/bin/env bash
# Runs one fuzz target for a while, one job at the lowest CPU priority, and prints what
# docs/RELIABILITY.md records: wall and CPU time, executions, corpus size, crashes.
#
#   scripts/fuzz-run.sh TARGET SECONDS [--tolerate-known]
#
# TARGET is load_gltf or load_glb. --tolerate-known lets the open findings listed in
# crates/lucent-scene/tests/fuzz_pipeline/mod.rs (KNOWN) pass, so that a run looks past
# them; without it every break is a crash. libFuzzer runs in fork mode (-fork=1) and keeps
# going after a crash, timeout or out-of-memory; each is written to fuzz/artifacts/TARGET/.
# The log goes to fuzz/logs/. Seed the corpus first with scripts/fuzz-seed.sh.
set -euo pipefail

if [ $# -lt 2 ]; then
    echo "usage: $0 TARGET SECONDS [--tolerate-known]" >&2
    exit 2
fi
target=$1
seconds=$2
tolerate=0
if [ "${3:-}" = "--tolerate-known" ]; then
    tolerate=1
fi

root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
if ! command -v cargo-fuzz > /dev/null; then
    echo "fuzz-run: cargo-fuzz is missing (cargo install cargo-fuzz --version 0.13.2)" >&2
    exit 1
fi
if [ ! -d "fuzz/corpus/$target" ]; then
    echo "fuzz-run: fuzz/corpus/$target is missing: run scripts/fuzz-seed.sh first" >&2
    exit 1
fi
mkdir -p fuzz/logs "fuzz/artifacts/$target"
stamp=$(date -u +%Y%m%dT%H%M%SZ)
log="fuzz/logs/$target-$stamp.log"
artifacts_before=$(ls "fuzz/artifacts/$target" | wc -l)

nice -n 19 cargo fuzz build -s none "$target" > /dev/null
export RAYON_NUM_THREADS=1 LUCENT_FUZZ_TOLERATE_KNOWN=$tolerate
TIMEFORMAT='%R %U %S'
times_file=$(mktemp)
# Every fuzzing process (one per fork-mode job) makes its pipeline folders under TMPDIR, and
# libFuzzer keeps its job files there: one folder for the run, removed at the end.
run_tmp=$(mktemp -d)
export TMPDIR=$run_tmp
{ time nice -n 19 cargo fuzz run -s none "$target" -- \
    -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
    -timeout=10 -rss_limit_mb=2048 -dict=fuzz/gltf.dict \
    -max_total_time="$seconds" > "$log" 2>&1; } 2> "$times_file" || true
read -r wall user sys < "$times_file"
rm -f "$times_file"
rm -rf "$run_tmp"

last=$(grep '^#[0-9]' "$log" | tail -1)
execs=$(echo "$last" | sed -E 's/^#([0-9]+):.*/\1/')
crashes=$(echo "$last" | sed -E 's/.*oom\/timeout\/crash: ([0-9\/]+).*/\1/')
corpus=$(ls "fuzz/corpus/$target" | wc -l)
artifacts_after=$(ls "fuzz/artifacts/$target" | wc -l)
cpu=$(echo "$user $sys" | awk '{printf "%.3f", ($1 + $2) / 3600}')
echo "fuzz-run: $target, $stamp, tolerate-known=$tolerate"
echo "fuzz-run:   wall ${wall}s, CPU ${cpu} h (user ${user}s, sys ${sys}s)"
echo "fuzz-run:   executions ${execs:-?}, oom/timeout/crash ${crashes:-?}, corpus $corpus files"
echo "fuzz-run:   new files in fuzz/artifacts/$target: $((artifacts_after - artifacts_before))"
echo "fuzz-run:   log $log"
