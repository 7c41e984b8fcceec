# The fuzz targets' bodies are built with every build (the regression test replays the kept
# inputs through them); the libFuzzer harnesses only with QSC_BUILD_FUZZERS=ON and clang
# (tools/fuzz NAME SECONDS configures that build).
add_library(qsc_fuzz_targets STATIC targets.cpp)
target_include_directories(qsc_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(qsc_fuzz_targets PUBLIC qsc::synth)
# The .qsct checksum, to reseal mutated files (a private header of the runtime).
target_include_directories(qsc_fuzz_targets PRIVATE ${PROJECT_SOURCE_DIR}/runtime/tables/src)

if(QSC_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "QSC_BUILD_FUZZERS needs clang (libFuzzer): CC=clang CXX=clang++")
  endif()
  foreach(name IN ITEMS spec testbed_config controller_json controller_binary certify)
    add_executable(${name}_fuzzer harness.cpp)
    target_compile_definitions(${name}_fuzzer PRIVATE QSC_FUZZ_TARGET="${name}")
    target_link_libraries(${name}_fuzzer PRIVATE qsc_fuzz_targets)
    target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
