#!/usr/bin/env bash
# cpack -G DEB in a temporary directory, then the package unpacked (dpkg-deb -x) into a temporary
# root: its files are where a Debian system expects them, and its commands and module run.
# Usage: package_test.sh CPACK BUILD_DIR VERSION SPEC CMAKE CXX CXX_FLAGS LINKER_FLAGS: SPEC is a spec
# that a find_package(qsc) program built against the unpacked package synthesizes (with CMAKE, and
# CXX and the flags the package was built with: a sanitized build's libraries need its flags), and
# that the unpacked Python module reads when QSC_PYTHON names an interpreter.
set -euo pipefail
cpack=$1 build=$2 version=$3 spec=$4 cmake=$5 cxx=$6 cxx_flags=$7 linker_flags=$8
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
for f in bin/qsc-synth bin/qsc-run include/qsc/synth/pipeline/synthesis.hpp include/qsc/runtime/tables/table.hpp; do
  [ -e "$root/$f" ] || { echo "missing /usr/$f; the package holds:"; dpkg-deb -c "$deb"; exit 1; }
done
# The library directory is lib/ or lib/<multiarch>/ (GNUInstallDirs, by the configured prefix).
for f in cmake/qsc/qscConfig.cmake cmake/qsc/qscTargets.cmake libqsc_synth_pipeline.a libqsc_synth_certificate.a libqsc_runtime_tables.a; do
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
# find_package(qsc) from the unpacked package: a program built against qsc::synth runs a synthesis.
mkdir "$work/consumer"
cp "$(dirname "$0")/../../examples/synthesize_in_code/main.cpp" "$work/consumer/"
cat > "$work/consumer/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.20)
project(consumer CXX)
find_package(qsc REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE qsc::synth)
CMAKE
"$cmake" -S "$work/consumer" -B "$work/consumer/build" -DCMAKE_PREFIX_PATH="$root" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS="$cxx_flags" -DCMAKE_EXE_LINKER_FLAGS="$linker_flags" > "$work/consumer.log" 2>&1 &&
  "$cmake" --build "$work/consumer/build" >> "$work/consumer.log" 2>&1 || { cat "$work/consumer.log"; exit 1; }
run=$("$work/consumer/build/consumer" "$spec")
grep -q "certified: true" <<< "$run" || { echo "the find_package(qsc) consumer printed:"; echo "$run"; exit 1; }
echo "$(basename "$deb"): $(dpkg-deb -c "$deb" | wc -l) entries; the unpacked commands run"
