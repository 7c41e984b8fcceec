#!/usr/bin/env bash
# Ranks that read different files under one name stop before any work (exit 66, said once by
# rank 0, no output directory). /proc/self/stat differs from process to process.
# Usage: mpi_different_specs_test.sh MPIEXEC QSC_SYNTH
set -euo pipefail
mpiexec=$1 synth=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
code=0
"$mpiexec" --oversubscribe -np 3 "$synth" synth /proc/self/stat -o "$work/out" > "$work/out.txt" 2> "$work/err.txt" || code=$?
[ "$code" = 66 ] || { echo "exit $code, expected 66"; cat "$work/err.txt"; exit 1; }
said=$(grep -c '^qsc-synth: the ranks read different files at /proc/self/stat (every rank must read the same spec)$' "$work/err.txt" || true)
[ "$said" = 1 ] || { echo "said $said times:"; cat "$work/err.txt"; exit 1; }
[ ! -e "$work/out" ] || { echo "an output directory was made"; exit 1; }
echo "exit 66, said once, nothing written"
