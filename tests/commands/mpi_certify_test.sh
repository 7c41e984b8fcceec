#!/usr/bin/env bash
# `mpirun -np RANKS qsc-synth certify SPEC TABLE` against the single-process `qsc-synth certify`:
# the same exit code and verdict on each spec's own table, on tables with one fault (a step count
# raised, an entry's input changed, an entry dropped; of a memory table, a node's step count
# raised, its input changed, a next entry dropped), and on a table that is not there. The ok
# line's counts of decided offsets are summed over the ranks, so they are left out of the
# comparison; of a refutation, the verdict's first words (the ranks may name another cell of the
# contradiction); of the errors, qsc-synth's lines (mpirun adds its own).
# Usage: mpi_certify_test.sh MPIEXEC QSC_SYNTH RANKS SPEC...
set -euo pipefail
mpiexec=$1 synth=$2 ranks=$3
shift 3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The table of $1 with fault $2 written to $3 (the middle entry or node: "steps", "input" or "drop").
fault() {
  python3 - "$1" "$2" "$3" <<'PY'
import json, sys
table = json.load(open(sys.argv[1]))
entries = table["cells"] if "cells" in table else table["nodes"]
e = entries[len(entries) // 2]
if sys.argv[2] == "steps":
    e["steps"] = (e["steps"] if e["steps"] is not None else 0) + 1
elif sys.argv[2] == "input":
    e["input"] = (e["input"] + 1) % len(table["inputs"])
elif "cells" in table:
    entries.remove(e)
else:
    e["next"] = e["next"][:-1]
json.dump(table, open(sys.argv[3], "w"))
PY
}

verdict() {  # the first line, without the counts that depend on the ranks
  head -1 "$1" | sed -e 's/[0-9]* offsets decided by the projected condition and //' \
                     -e 's/[0-9]* decided by LPs\( ([0-9]* of them from a floating-point answer checked exactly)\)\{0,1\}/…/' \
                     -e 's/^certificate FAILED: .*/certificate FAILED/'
}

compare() {  # spec, table, label
  local single_code=0 ranked_code=0
  "$synth" certify "$1" "$2" > "$work/single.txt" 2> "$work/single.err" || single_code=$?
  "$mpiexec" --oversubscribe -np "$ranks" "$synth" certify "$1" "$2" > "$work/ranked.txt" 2> "$work/ranked.err" || ranked_code=$?
  if [ "$single_code" != "$ranked_code" ] || [ "$(verdict "$work/single.txt")" != "$(verdict "$work/ranked.txt")" ] ||
     [ "$(grep '^qsc-synth' "$work/single.err" || true)" != "$(grep '^qsc-synth' "$work/ranked.err" || true)" ]; then
    echo "$1 ($3): exit $ranked_code on $ranks ranks, $single_code in one process:"
    cat "$work/single.txt" "$work/single.err" "$work/ranked.txt" "$work/ranked.err"
    exit 1
  fi
  echo "$1 ($3): exit $single_code on $ranks ranks as in one process: $(verdict "$work/single.txt")"
}

for spec in "$@"; do
  name=$(basename "$spec" .json)
  "$synth" synth "$spec" -o "$work/$name" > /dev/null || true
  table="$work/$name/controller.json"
  [ -f "$table" ] || { echo "$spec: no controller written"; exit 1; }
  compare "$spec" "$table" "its table"
  if [ "$(python3 -c 'import json, sys; t = json.load(open(sys.argv[1])); print(len(t.get("cells", t.get("nodes"))))' "$table")" -gt 1 ]; then
    for kind in steps input drop; do
      fault "$table" "$kind" "$work/$name.$kind.json"
      compare "$spec" "$work/$name.$kind.json" "one fault: $kind"
    done
  fi
done
compare "$1" "$work/missing.json" "no table"
