#!/usr/bin/env bash
# A spec (default P4) synthesized in one process and on RANKS MPI processes, without the
# certificate (it runs on rank 0 alone either way): wall time, peak resident memory per process,
# and the ratios to the single process. Speed is measured here, never asserted in tests.
# Usage: benchmarks/mpi_ranks.sh BUILD_DIR [SPEC] [RANKS]
set -euo pipefail
build=$1 spec=${2:-specs/bench/P4.json} ranks=${3:-2}
synth="$build/synth/qsc-synth"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

# One process: `bench` measures its child's wall time and peak RSS (wait4).
row=$("$synth" bench "$spec" --no-certify -o "$work/single" | tail -1)
single_seconds=$(awk -F'|' '{gsub(/ /, "", $12); print $12}' <<< "$row")
single_mb=$(awk -F'|' '{gsub(/ /, "", $13); print $13}' <<< "$row")

start=$(date +%s.%N)
mpirun --oversubscribe -np "$ranks" "$synth" synth "$spec" --no-certify -o "$work/ranked" > "$work/ranked.txt"
end=$(date +%s.%N)
ranked_seconds=$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')
cmp -s "$work/single/"*/controller.qsct "$work/ranked/controller.qsct" || { echo "the tables differ"; exit 1; }

printf '| processes | wall s | peak MB per process | ratio to one process (time, memory) |\n|---|---|---|---|\n'
printf '| 1 | %.1f | %s | 1, 1 |\n' "$single_seconds" "$single_mb"
peaks=$(grep -o 'peak [0-9]* MB' "$work/ranked.txt" | awk '{print $2}' | paste -sd/)
largest=$(tr / '\n' <<< "$peaks" | sort -n | tail -1)
printf '| %s | %.1f | %s | %.2f, %.2f (largest) |\n' "$ranks" "$ranked_seconds" "$peaks" \
  "$(awk -v a="$ranked_seconds" -v b="$single_seconds" 'BEGIN { print a / b }')" \
  "$(awk -v a="$largest" -v b="$single_mb" 'BEGIN { print a / b }')"
grep '^rank ' "$work/ranked.txt"
