#!/usr/bin/env bash
# `mpirun -np RANKS qsc-synth synth SPEC` against the single-process `qsc-synth synth SPEC`: the same
# exit code and verdict (the first line of standard output), byte-identical controller files (controller.json, .qsct, .h).
# Usage: mpi_synth_test.sh MPIEXEC QSC_SYNTH RANKS [--method METHOD] SPEC...
set -euo pipefail
mpiexec=$1 synth=$2 ranks=$3
shift 3
method=()
if [ "${1:-}" = --method ]; then
  method=(--method "$2")
  shift 2
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for spec in "$@"; do
  name=$(basename "$spec" .json)
  single_code=0 ranked_code=0
  "$synth" synth "$spec" "${method[@]}" -o "$work/$name.single" > "$work/$name.single.txt" 2> "$work/$name.single.err" || single_code=$?
  "$mpiexec" --oversubscribe -np "$ranks" "$synth" synth "$spec" "${method[@]}" -o "$work/$name.ranked" > "$work/$name.ranked.txt" 2> "$work/$name.ranked.err" || ranked_code=$?
  if [ "$single_code" != "$ranked_code" ]; then
    echo "$spec: exit $ranked_code on $ranks ranks, $single_code in one process:"
    cat "$work/$name.ranked.txt" "$work/$name.ranked.err"
    exit 1
  fi
  if [ "$(head -1 "$work/$name.single.txt")" != "$(head -1 "$work/$name.ranked.txt")" ]; then
    echo "$spec: the verdicts differ:"
    head -1 "$work/$name.single.txt" "$work/$name.ranked.txt"
    exit 1
  fi
  for file in controller.json controller.qsct controller.h; do
    [ -f "$work/$name.single/$file" ] || { echo "$spec: no $file in one process"; exit 1; }
    cmp "$work/$name.single/$file" "$work/$name.ranked/$file" || { echo "$spec: $file differs on $ranks ranks"; exit 1; }
  done
  echo "$spec: identical on $ranks ranks"
done
