#!/usr/bin/env bash
# library_use_check.sh SOURCE_DIR: CGAL and Boost are included by the certificate's sources only
# (the runtime never uses them; the engine's components reach CGAL only through the certificate).
set -euo pipefail
cd "$1"
found=$(grep -rlE '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"](CGAL|boost)/' synth runtime --include='*.cpp' --include='*.hpp' |
        grep -v '^synth/certificate/src/' || true)
[ -z "$found" ] || { echo "CGAL or Boost included outside synth/certificate/src:"; echo "$found"; exit 1; }
used=$(grep -rlE '#include <(CGAL|boost)/' synth/certificate/src | wc -l)
[ "$used" -gt 0 ] || { echo "no certificate source includes CGAL or Boost: is the check looking in the right place?"; exit 1; }
echo "CGAL and Boost in $used certificate sources only"
