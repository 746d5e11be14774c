#!/usr/bin/env bash
# The long, coverage-guided campaign (docs/fuzzing.md): every target (or
# those named) under AFL++ through cargo-afl, SECONDS each (default 3600),
# one after the other on one core, with debug assertions and overflow
# checks on (cargo-afl's default), a 2 s hang limit and the 1 GiB memory
# guard of fuzz/src/guard.rs. Findings land in fuzz/out/afl/TARGET/default/
# {crashes,hangs}; the figures are appended to fuzz/out/campaign.tsv.
#
#   fuzz/campaign.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-3600}
shift || true

command -v cargo-afl >/dev/null || cargo install cargo-afl --locked --version 0.18.2
# Builds AFL++ and its runtime for this rustc once (an error when built).
cargo afl config --build >/dev/null 2>&1 || true
# Its own target folder: other RUSTFLAGS would rebuild target/release.
cargo afl build --release -p rayshade-fuzz --no-default-features --features afl --target-dir target/afl
cargo build --release -p rayshade-fuzz --bin rayshade-fuzz

export AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_UI=1
export AFL_NO_AFFINITY=1
# The coverage map the instrumented binary needs (about 208 K edges).
# (it exits 255 after printing it).
AFL_MAP_SIZE=$(AFL_DUMP_MAP_SIZE=1 target/afl/release/rayshade-fuzz-afl ray </dev/null || true)
export AFL_MAP_SIZE
mkdir -p fuzz/out/afl
./target/release/rayshade-fuzz list | while read -r name corpus dict; do
    if [ "$#" -gt 0 ] && [[ " $* " != *" $name "* ]]; then
        continue
    fi
    out=fuzz/out/afl/$name
    rm -rf "$out"
    # -m none: the guard allocator is the memory limit (AFL's RLIMIT_AS
    # would count the address space rayon and the allocator reserve).
    cargo afl fuzz -V "$seconds" -t 2000 -m none -i "fuzz/corpus/$corpus" -x "fuzz/dict/$dict" \
        -o "$out" -- target/afl/release/rayshade-fuzz-afl "$name" </dev/null >"$out.log" 2>&1 || true
    stats=$out/default/fuzzer_stats
    get() { awk -F' *: *' -v k="$1" '$1 == k { print $2 }' "$stats"; }
    if [ -f "$stats" ]; then
        printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -u +%FT%TZ)" "$name" "$(get execs_done)" \
            "$(get run_time)" "$(get saved_crashes)" "$(get saved_hangs)" | tee -a fuzz/out/campaign.tsv
    else
        echo "$name: AFL++ did not start; see $out.log" >&2
    fi
done
