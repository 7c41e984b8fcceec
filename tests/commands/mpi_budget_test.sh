#!/usr/bin/env bash
# --max-memory is per rank: a spec refused (exit 65) by one process is accepted by four, whose
# slabs each need less; and a budget too small for every slab is refused on four ranks too, with
# nothing written.
# Usage: mpi_budget_test.sh MPIEXEC QSC_SYNTH SPEC BUDGET_FOR_FOUR TOO_SMALL
set -euo pipefail
mpiexec=$1 synth=$2 spec=$3 budget=$4 too_small=$5
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
code=0
"$synth" synth "$spec" -o "$work/one" --max-memory "$budget" > "$work/one.txt" 2>&1 || code=$?
[ "$code" = 65 ] || { echo "one process with --max-memory $budget: exit $code, not 65"; cat "$work/one.txt"; exit 1; }
code=0
"$mpiexec" --oversubscribe -np 4 "$synth" synth "$spec" -o "$work/four" --max-memory "$budget" > "$work/four.txt" 2>&1 || code=$?
[ "$code" = 0 ] || { echo "four ranks with --max-memory $budget: exit $code, not 0 (the spec is realizable)"; cat "$work/four.txt"; exit 1; }
[ -f "$work/four/controller.json" ] || { echo "four ranks wrote no controller.json"; exit 1; }
code=0
"$mpiexec" --oversubscribe -np 4 "$synth" synth "$spec" -o "$work/small" --max-memory "$too_small" > "$work/small.txt" 2>&1 || code=$?
[ "$code" = 65 ] || { echo "four ranks with --max-memory $too_small: exit $code, not 65"; cat "$work/small.txt"; exit 1; }
grep -q "refused for its size: \$.sets.K: rank [0-3] of 4" "$work/small.txt" || { echo "the refusal names no rank:"; cat "$work/small.txt"; exit 1; }
[ "$(grep -c "refused for its size" "$work/small.txt")" = 1 ] || { echo "the refusal is said more than once:"; cat "$work/small.txt"; exit 1; }
[ ! -e "$work/small" ] || [ -z "$(ls -A "$work/small")" ] || { echo "a refused run wrote:"; ls "$work/small"; exit 1; }
echo "refused by one, accepted by four at $budget; refused by four at $too_small"
