#!/usr/bin/env bash
# A spec (default P4) synthesized and certified in one process and on RANKS MPI processes: wall
# time, the certificate's seconds, peak resident memory per process (before the table is built),
# and the ratios to the single process. Speed is measured here, never asserted in tests.
# Usage: benchmarks/mpi_ranks.sh BUILD_DIR [SPEC] [RANKS]
set -euo pipefail
build=$1 spec=${2:-specs/bench/P4.json} ranks=${3:-2}
synth="$build/synth/qsc-synth"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

# One process: `bench` measures its child's wall time and peak RSS (wait4).
row=$("$synth" bench "$spec" -o "$work/single" | tail -1)
single_seconds=$(awk -F'|' '{gsub(/ /, "", $12); print $12}' <<< "$row")
single_mb=$(awk -F'|' '{gsub(/ /, "", $13); print $13}' <<< "$row")

start=$(date +%s.%N)
mpirun --oversubscribe -np "$ranks" "$synth" synth "$spec" -o "$work/ranked" > "$work/ranked.txt"
end=$(date +%s.%N)
ranked_seconds=$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')
cmp -s "$work/single/"*/controller.qsct "$work/ranked/controller.qsct" || { echo "the tables differ"; exit 1; }

certificate_seconds() { python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["certificate"]["seconds"])' "$1"; }
single_certificate=$(certificate_seconds "$work/single/"*/report.json)
ranked_certificate=$(certificate_seconds "$work/ranked/report.json")

printf '| processes | wall s | certificate s | peak MB per process | ratio to one process (time, memory) |\n|---|---|---|---|---|\n'
printf '| 1 | %.1f | %.1f | %s | 1, 1 |\n' "$single_seconds" "$single_certificate" "$single_mb"
peaks=$(grep -o 'peak [0-9]* MB' "$work/ranked.txt" | awk '{print $2}' | paste -sd/)
largest=$(tr / '\n' <<< "$peaks" | sort -n | tail -1)
printf '| %s | %.1f | %.1f | %s | %.2f, %.2f (largest) |\n' "$ranks" "$ranked_seconds" "$ranked_certificate" "$peaks" \
  "$(awk -v a="$ranked_seconds" -v b="$single_seconds" 'BEGIN { print a / b }')" \
  "$(awk -v a="$largest" -v b="$single_mb" 'BEGIN { print a / b }')"
grep '^rank ' "$work/ranked.txt"
