#!/usr/bin/env bash
# include_check.sh compiles|fails HEADER CXX -I... : a file that includes HEADER, compiled with the
# include folders a component sees (its own and those of the components it uses). `fails` passes
# only when the compiler stops because it cannot find HEADER, not for any other error.
set -uo pipefail
export LC_ALL=C
expect=$1 header=$2 cxx=$3
shift 3
out=$(printf '#include "%s"\n' "$header" | "$cxx" -std=c++20 -fsyntax-only -x c++ - "$@" 2>&1)
rc=$?
if [ "$expect" = compiles ]; then
  [ $rc = 0 ] || { echo "$header does not compile with the component's include folders:"; head -20 <<< "$out"; exit 1; }
else
  [ $rc != 0 ] || { echo "$header compiles: the component can use what it may not (or qsc is installed in a system include folder)"; exit 1; }
  grep -qE "$header: No such file or directory|'$header' file not found" <<< "$out" ||
    { echo "the include of $header failed, but not for want of the header:"; head -20 <<< "$out"; exit 1; }
fi
echo "$header $expect"
