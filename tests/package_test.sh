#!/usr/bin/env bash
# cpack -G DEB in a temporary directory, then the package unpacked (dpkg-deb -x) into a temporary
# root: its files are where a Debian system expects them, and its commands and module run.
# Usage: package_test.sh CPACK BUILD_DIR VERSION SPEC (a spec the unpacked Python module reads, when
# QSC_PYTHON names an interpreter)
set -euo pipefail
cpack=$1 build=$2 version=$3 spec=$4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$cpack" -G DEB --config "$build/CPackConfig.cmake" -B "$work/out" > "$work/cpack.log" 2>&1 || { cat "$work/cpack.log"; exit 1; }
deb="$work/out/qsc_${version}_$(dpkg --print-architecture).deb"
[ -f "$deb" ] || { echo "no $deb:"; ls "$work/out"; exit 1; }
# (Outputs are kept whole before grep -q: with pipefail, a writer cut off by grep's early exit
# would fail the pipeline.)
info=$(dpkg-deb --info "$deb")
grep -q "Package: qsc" <<< "$info" || { echo "not the package qsc:"; echo "$info"; exit 1; }
grep -q "Depends: .*libgmp" <<< "$info" || { echo "no dependency on libgmp:"; echo "$info"; exit 1; }
dpkg-deb -x "$deb" "$work/root"
root="$work/root/usr"
for f in bin/qsc-synth bin/qsc-run include/qsc/synth/synthesis.hpp include/qsc/runtime/table.hpp; do
  [ -e "$root/$f" ] || { echo "missing /usr/$f; the package holds:"; dpkg-deb -c "$deb"; exit 1; }
done
# The library directory is lib/ or lib/<multiarch>/ (GNUInstallDirs, by the configured prefix).
for f in cmake/qsc/qscConfig.cmake cmake/qsc/qscTargets.cmake libqsc_synth.a libqsc_runtime.a; do
  found=$(find "$root/lib" -path "*/$f" | head -1)
  [ -n "$found" ] || { echo "missing lib/.../$f; the package holds:"; dpkg-deb -c "$deb"; exit 1; }
done
help=$("$root/bin/qsc-synth" --help)
grep -q "synth" <<< "$help" || { echo "qsc-synth --help says nothing of synth"; exit 1; }
help=$("$root/bin/qsc-run" --help)
grep -q "simulate" <<< "$help" || { echo "qsc-run --help says nothing of simulate"; exit 1; }
if [ -n "${QSC_PYTHON:-}" ]; then
  module=$(ls "$root"/lib/python3/dist-packages/qsc*.so)
  n=$(PYTHONPATH="$root/lib/python3/dist-packages" "$QSC_PYTHON" -c \
    "import qsc, sys; assert qsc.__file__ == sys.argv[1], qsc.__file__; print(qsc.read_spec(sys.argv[2]).n)" \
    "$module" "$spec")
  [ "$n" = 1 ] || { echo "the unpacked module read n = $n"; exit 1; }
fi
echo "$(basename "$deb"): $(dpkg-deb -c "$deb" | wc -l) entries; the unpacked commands run"
