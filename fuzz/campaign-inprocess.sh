#!/usr/bin/env bash
# The long in-process campaign (docs/fuzzing.md): the `rayshade-fuzz`
# runner built with the `fuzz` profile (optimised, with debug assertions
# and overflow checks), each target named in turn until EXECS mutants
# (default 10,000,000) have run or 4 hours have passed, one core. Its
# figures are appended to fuzz/out/campaign-inprocess.tsv: time, target,
# seed, execs, seconds, failed. Findings land in fuzz/out/findings/.
#
#   fuzz/campaign-inprocess.sh [EXECS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
execs=${1:-10000000}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(ray ray_raw obj gltf glb nff includes mtl)
cargo build --profile fuzz -p rayshade-fuzz --no-default-features --bin rayshade-fuzz
mkdir -p fuzz/out
seed=$(date +%s)
for name in "${targets[@]}"; do
    line=$(./target/fuzz/rayshade-fuzz run "$name" 14400 "$seed" "$execs" | grep '^run ' || true)
    # "run    NAME   EXECS execs in SECS s (RATE/s), FAILED failed, ..."
    read -r _ _ n _ _ secs _ _ failed _ <<<"$line"
    printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -u +%FT%TZ)" "$name" "$seed" "$n" "$secs" "$failed" \
        | tee -a fuzz/out/campaign-inprocess.tsv
done
