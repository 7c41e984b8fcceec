# Google Benchmark micro-benchmarks of the hot kernels (not tests: speed is measured, not asserted).
add_executable(qsc_kernels_benchmark kernels_benchmark.cpp)
target_link_libraries(qsc_kernels_benchmark PRIVATE qsc::synth benchmark::benchmark)
target_compile_definitions(qsc_kernels_benchmark PRIVATE QSC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
